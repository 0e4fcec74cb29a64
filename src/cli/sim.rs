//! `hillsim sim SCENARIO [--out DIR]`: an offline run, faster than real time, writing
//! `trace.csv`, `summary.json` and `plot.png`.
//!
//! Owns the command's arguments, its files and exit codes: 0 on success, 2 for a bad scenario
//! or vehicle (with file and line), 1 when an output file cannot be written. It must not
//! simulate itself: `hillsim::sim` does.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Args;

use hillsim::config::load_scenario;
use hillsim::report::plot::{write_fig4_png, Fig4Series, PlotMarks};
use hillsim::report::summary::{digest, write_json, SummaryDoc};
use hillsim::report::trace::TraceWriter;
use hillsim::sim::run_scenario;

/// Arguments of `hillsim sim`.
#[derive(Debug, Args)]
pub struct SimArgs {
    /// Scenario file (TOML), e.g. scenarios/paper-fig4a.toml.
    pub scenario: PathBuf,
    /// Output folder for trace.csv, summary.json and plot.png [default: out/<scenario name>].
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Runs the command.
pub fn run(args: &SimArgs) -> ExitCode {
    let scenario = match load_scenario(&args.scenario) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| Path::new("out").join(&scenario.name));
    if let Err(e) = std::fs::create_dir_all(&out) {
        eprintln!("error: cannot create output folder {}: {e}", out.display());
        return ExitCode::from(1);
    }
    let trace_path = out.join("trace.csv");
    let mut trace = match TraceWriter::create(&trace_path) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: cannot write {}: {e}", trace_path.display());
            return ExitCode::from(1);
        }
    };
    let mut write_error = None;
    let mut series = Fig4Series::default();
    let result = run_scenario(&scenario, |s| {
        if write_error.is_none() {
            write_error = trace.row(s).err();
        }
        let o = &s.out;
        series.push(o.t, o.m_k, o.m_fw, o.v, o.x, o.phase);
    });
    let result = match result {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {}: {e}", args.scenario.display());
            return ExitCode::from(2);
        }
    };
    if let Some(e) = write_error.or_else(|| trace.finish().err()) {
        eprintln!("error: cannot write {}: {e}", trace_path.display());
        return ExitCode::from(1);
    }
    let summary_path = out.join("summary.json");
    let doc = SummaryDoc {
        scenario: &scenario.name,
        scenario_file: scenario.path.display().to_string(),
        dt_s: scenario.dt_s,
        steps: result.steps,
        ended_by_stall: result.stalled,
        summary: &result.summary,
    };
    if let Err(e) = write_json(&summary_path, &doc) {
        eprintln!("error: cannot write {}: {e}", summary_path.display());
        return ExitCode::from(1);
    }
    let plot_path = out.join("plot.png");
    let title = if scenario.description.is_empty() {
        scenario.name.clone()
    } else {
        format!("{}: {}", scenario.name, scenario.description)
    };
    if let Err(e) = write_fig4_png(&plot_path, &title, &series, &PlotMarks::default()) {
        eprintln!("error: {e}");
        return ExitCode::from(1);
    }
    print!("{}", digest(&scenario.name, &result));
    println!(
        "  wrote {}, {} and {}",
        trace_path.display(),
        summary_path.display(),
        plot_path.display()
    );
    ExitCode::SUCCESS
}
