//! `hillsim sim SCENARIO [--out DIR]`: an offline run, faster than real time, writing
//! `trace.csv`, `summary.json` and `plot.png`.
//!
//! Owns the command's arguments and exit codes: 0 on success, 2 for a bad scenario or vehicle
//! (with file and line) or one that needs a bus (faults, an ECU outside hillsim), 1 when an
//! output file cannot be written, 3 when the simulation itself is not valid (a non-finite
//! output, or the energy ledger off by more than 0.1 %; the files are still written). It must
//! not simulate nor write files itself: `hillsim::sim`
//! runs, `hillsim::report::recorder` writes.

use std::path::{Path, PathBuf};

use clap::Args;

use super::exit::{refused, Outcome};
use super::progress::Progress;
use hillsim::config::load_scenario;
use hillsim::report::folder_name;
use hillsim::report::plot::PlotMarks;
use hillsim::report::{digest, SummaryDoc};
use hillsim::report::{plot_title, Recorder};
use hillsim::sim::run_scenario;

/// Arguments of `hillsim sim`.
#[derive(Debug, Args)]
pub struct SimArgs {
    /// Scenario file (TOML), e.g. scenarios/paper-fig4a.toml; a test scenario runs too when
    /// its ECU is built in and it has no faults (its assertions are not judged).
    pub scenario: PathBuf,
    /// Output folder for trace.csv, summary.json and plot.png [default: out/<scenario name>].
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Runs the command.
pub fn run(args: &SimArgs) -> anyhow::Result<Outcome> {
    let scenario = load_scenario(&args.scenario)?;
    let needs = scenario.needs_bus();
    if !needs.is_empty() {
        return Err(refused(format!(
            "{}: hillsim sim runs without a bus, and this scenario needs one: {} (run it with \
             hillsim test -i IFACE)",
            args.scenario.display(),
            needs.join("; ")
        )));
    }
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| Path::new("out").join(folder_name(&scenario.name)));
    let mut rec = Recorder::create(&out)?;
    let mut progress = Progress::new("simulating", (scenario.duration_s * 1e3) as u64);
    let result = run_scenario(&scenario, |s| {
        progress.set((s.out.t * 1e3) as u64);
        rec.row(s)
    })
    .map_err(|e| refused(format!("{}: {e}", args.scenario.display())))?;
    progress.finish();
    let doc = SummaryDoc {
        scenario: &scenario.name,
        scenario_file: scenario.path.display().to_string(),
        dt_s: scenario.dt_s,
        steps: result.steps,
        ended_by_stall: result.stalled,
        summary: &result.summary,
    };
    let (trace_path, summary_path, plot_path) =
        (rec.trace_path(), rec.summary_path(), rec.plot_path());
    let title = plot_title(&scenario.name, &scenario.description);
    rec.finish(&title, &PlotMarks::default(), Some(&doc))?;
    out!("{}", digest(&scenario.name, &result));
    outln!(
        "  wrote {}, {} and {}",
        trace_path.display(),
        summary_path.display(),
        plot_path.display()
    );
    if let Some(why) = result.summary.validity.problem() {
        eprintln!("error: {}: {why}", args.scenario.display());
        return Ok(Outcome::Invalid);
    }
    Ok(Outcome::Success)
}
