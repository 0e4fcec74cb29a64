//! The `hillsim` command line: a thin layer that parses arguments and calls the library.

use clap::Parser;

#[derive(Parser)]
#[command(
    name = "hillsim",
    version,
    about = "CAN-bus HIL plant simulator: a truck starting uphill"
)]
struct Cli {}

fn main() {
    let _cli = Cli::parse();
}
