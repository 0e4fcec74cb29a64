//! The `hillsim` command line: a thin layer that parses arguments and calls the library.

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use tracing_subscriber::EnvFilter;

/// CAN-bus hardware-in-the-loop plant simulator: a heavy truck starting uphill.
#[derive(Parser)]
#[command(name = "hillsim", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run an offline scenario faster than real time; write trace.csv, summary.json, plot.png.
    Sim(hillsim::cli::sim::SimArgs),
    /// The plant with a scripted engine and the paper's brake ECU on an in-process bus.
    Demo(hillsim::cli::demo::DemoArgs),
    /// DBC files: check, decode and encode frames.
    Dbc(hillsim::cli::dbc::DbcArgs),
}

fn main() -> ExitCode {
    tracing_subscriber::fmt()
        .with_env_filter(EnvFilter::try_from_env("HILLSIM_LOG").unwrap_or_else(|_| "warn".into()))
        .with_writer(std::io::stderr)
        .init();
    let cli = Cli::parse();
    match cli.command {
        Command::Sim(args) => hillsim::cli::sim::run(&args),
        Command::Dbc(args) => hillsim::cli::dbc::run(args),
        Command::Demo(args) => hillsim::cli::demo::run(&args),
    }
}
