//! A run being recorded: rows into `trace.csv`, the series for `plot.png`, and the analysis
//! for `summary.json`, fed one step at a time and written at the end.
//!
//! Owns the files of a run's output folder and the order they are written in: the trace as it
//! goes (buffered, so a run stopped early keeps its rows), the summary and the plot at the end.
//! It must not run anything: offline, virtual-time and real-time runs all feed it.

use std::io;
use std::path::{Path, PathBuf};

use crate::plant::{EnergyLedger, Event, Outputs};
use crate::sim::analysis::{Analysis, Summary};
use crate::sim::Sample;

use super::plot::{write_fig4_png, Fig4Series, PlotMarks};
use super::trace::TraceWriter;

/// Records a run into an output folder.
pub struct Recorder {
    dir: PathBuf,
    trace: Option<TraceWriter<io::BufWriter<std::fs::File>>>,
    series: Fig4Series,
    analysis: Analysis,
    every: u64,
    seen: u64,
    error: Option<io::Error>,
}

impl Recorder {
    /// Creates `dir` and its `trace.csv`; a row every `every` steps, the analysis every step.
    pub fn create(
        dir: &Path,
        e: f64,
        m_k_roll: f64,
        initial: &Outputs,
        every: u64,
    ) -> io::Result<Self> {
        std::fs::create_dir_all(dir)?;
        let trace = TraceWriter::create(&dir.join("trace.csv"))?;
        let mut r = Recorder {
            dir: dir.to_path_buf(),
            trace: Some(trace),
            series: Fig4Series::default(),
            analysis: Analysis::new(e, m_k_roll, initial),
            every: every.max(1),
            seen: 0,
            error: None,
        };
        r.row(&Sample {
            out: *initial,
            pressure_bar: 0.0,
        });
        Ok(r)
    }

    /// The output folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    fn row(&mut self, s: &Sample) {
        let o = &s.out;
        self.series.push(o.t, o.m_k, o.m_fw, o.v, o.x, o.phase);
        if let (Some(t), None) = (&mut self.trace, &self.error) {
            self.error = t.row(s).err();
        }
    }

    /// Takes one step's sample and events.
    pub fn observe(&mut self, s: &Sample, events: &[Event]) {
        self.analysis.observe(&s.out, events);
        self.seen += 1;
        if self.seen.is_multiple_of(self.every) {
            self.row(s);
        }
    }

    /// Writes the trace's last buffer, `summary.json` (with `doc` around the summary) and
    /// `plot.png` titled `title`; returns the summary.
    pub fn finish(
        mut self,
        ledger: EnergyLedger,
        title: &str,
        write_summary: impl FnOnce(&Path, &Summary) -> io::Result<()>,
    ) -> io::Result<Summary> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        if let Some(t) = self.trace.take() {
            t.finish()?;
        }
        let summary = self.analysis.finish(ledger);
        write_summary(&self.dir.join("summary.json"), &summary)?;
        write_fig4_png(
            &self.dir.join("plot.png"),
            title,
            &self.series,
            &PlotMarks::default(),
        )
        .map_err(io::Error::other)?;
        Ok(summary)
    }
}
