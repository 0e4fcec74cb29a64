//! The `hillsim` command line: a thin layer that parses arguments and calls the library.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "hillsim",
    version,
    about = "CAN-bus HIL plant simulator: a truck starting uphill"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// DBC files: check, decode and encode frames.
    Dbc(hillsim::cli::dbc::DbcArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Some(Command::Dbc(args)) => hillsim::cli::dbc::run(args),
        None => ExitCode::SUCCESS,
    }
}
