//! A run's output folder: `trace.csv` row by row, then `summary.json` (when the run has a
//! summary) and `plot.png`, for `hillsim sim`, `hillsim demo` and `hillsim test` alike.
//!
//! Owns the files of a run's output folder, their names and the order they are written in:
//! the trace as it goes (buffered, so a run stopped early keeps its rows), the summary and the
//! plot at the end; the plot's series are the trace's rows, thinned to at most
//! [`MAX_PLOT_ROWS`] (every second row dropped each time it fills, the last row always drawn),
//! so that a long run's memory does not grow with it. It must not run anything nor decide
//! which steps become rows: offline, virtual-time and real-time runs all hand it their rows.

use std::fs::File;
use std::io::{self, BufWriter};
use std::path::{Path, PathBuf};

use crate::sim::Sample;

use super::plot::{write_fig4_png, Fig4Series, PlotError, PlotMarks};
use super::summary::{write_json, SummaryDoc};
use super::trace::TraceWriter;

/// Why a run's output folder could not be written.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The folder could not be created.
    #[error("cannot create output folder {}: {source}", dir.display())]
    Folder { dir: PathBuf, source: io::Error },
    /// A file could not be written.
    #[error("cannot write {}: {source}", path.display())]
    Write { path: PathBuf, source: io::Error },
    /// The plot could not be drawn or written.
    #[error(transparent)]
    Plot(#[from] PlotError),
}

impl RecordError {
    /// What went wrong, without the file it happened to.
    pub fn reason(&self) -> &dyn std::fmt::Display {
        match self {
            RecordError::Folder { source, .. } | RecordError::Write { source, .. } => source,
            RecordError::Plot(e) => e,
        }
    }
}

/// Most rows the plot keeps: far more than its width in pixels, and some 8 MB.
pub const MAX_PLOT_ROWS: usize = 200_000;

/// The plot's rows: every `stride`-th row of the trace, at most [`MAX_PLOT_ROWS`].
#[derive(Debug, Default)]
struct PlotRows {
    series: Fig4Series,
    /// Rows taken so far.
    seen: u64,
    /// Keep every this many rows (doubles each time the series fills).
    stride: u64,
    /// The last row taken, when the stride left it out.
    last: Option<Sample>,
}

/// Adds sample `s` to the plot's series: its Fig. 4 curves, brake and flags.
fn push_sample(series: &mut Fig4Series, s: &Sample) {
    let o = &s.out;
    series.push(o.t, o.m_k, o.m_fw, o.v, o.x, o.phase);
    series.push_brake(
        s.pressure_bar,
        o.m_tb,
        o.flags.creep_law_invalid,
        o.flags.adhesion_exceeded,
    );
}

impl PlotRows {
    fn push(&mut self, row: &Sample) {
        let stride = self.stride.max(1);
        if self.seen.is_multiple_of(stride) {
            let s = &mut self.series;
            push_sample(s, row);
            self.last = None;
            if s.len() >= MAX_PLOT_ROWS {
                keep_every_other(&mut s.t);
                keep_every_other(&mut s.mk);
                keep_every_other(&mut s.mfw);
                keep_every_other(&mut s.v);
                keep_every_other(&mut s.x);
                keep_every_other(&mut s.phase);
                keep_every_other(&mut s.pressure);
                keep_every_other(&mut s.m_tb);
                keep_every_other(&mut s.p8);
                keep_every_other(&mut s.p9);
                self.stride = stride * 2;
            }
        } else {
            self.last = Some(*row);
        }
        self.seen += 1;
    }

    /// The series, with the last row.
    fn finish(mut self) -> Fig4Series {
        if let Some(r) = self.last {
            push_sample(&mut self.series, &r);
        }
        self.series
    }
}

/// Keeps the first, third, fifth... entries of `v`.
fn keep_every_other<T>(v: &mut Vec<T>) {
    let mut i = 0;
    v.retain(|_| {
        i += 1;
        i % 2 == 1
    });
}

/// Records a run into an output folder.
pub struct Recorder {
    dir: PathBuf,
    trace: TraceWriter<BufWriter<File>>,
    series: PlotRows,
    error: Option<io::Error>,
}

impl Recorder {
    /// Creates `dir` and its `trace.csv` (the header).
    pub fn create(dir: &Path) -> Result<Self, RecordError> {
        std::fs::create_dir_all(dir).map_err(|source| RecordError::Folder {
            dir: dir.to_path_buf(),
            source,
        })?;
        let path = dir.join("trace.csv");
        let trace =
            TraceWriter::create(&path).map_err(|source| RecordError::Write { path, source })?;
        Ok(Recorder {
            dir: dir.to_path_buf(),
            trace,
            series: PlotRows::default(),
            error: None,
        })
    }

    /// The output folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Where the trace goes.
    pub fn trace_path(&self) -> PathBuf {
        self.dir.join("trace.csv")
    }

    /// Where the summary goes.
    pub fn summary_path(&self) -> PathBuf {
        self.dir.join("summary.json")
    }

    /// Where the plot goes.
    pub fn plot_path(&self) -> PathBuf {
        self.dir.join("plot.png")
    }

    /// Takes one row: a line of the trace and (thinned, see [`MAX_PLOT_ROWS`]) a point of the
    /// plot.
    pub fn row(&mut self, s: &Sample) {
        self.series.push(s);
        if self.error.is_none() {
            self.error = self.trace.row(s).err();
        }
    }

    /// Writes the trace's last buffer, `summary.json` (when given) and `plot.png` titled
    /// `title` with `marks` drawn in.
    pub fn finish(
        self,
        title: &str,
        marks: &PlotMarks,
        summary: Option<&SummaryDoc>,
    ) -> Result<(), RecordError> {
        let path = self.trace_path();
        let written = match self.error {
            Some(e) => Err(e),
            None => self.trace.finish().map(drop),
        };
        written.map_err(|source| RecordError::Write { path, source })?;
        if let Some(doc) = summary {
            let path = self.dir.join("summary.json");
            write_json(&path, doc).map_err(|source| RecordError::Write { path, source })?;
        }
        let series = self.series.finish();
        write_fig4_png(&self.dir.join("plot.png"), title, &series, marks)?;
        Ok(())
    }
}

/// The plot's title for a run named `name`: `name: description`, or the name alone.
pub fn plot_title(name: &str, description: &str) -> String {
    if description.is_empty() {
        name.to_string()
    } else {
        format!("{name}: {description}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::{Plant, VehicleParams};

    #[test]
    fn the_plot_keeps_a_bounded_number_of_rows_and_the_last() {
        let mut out = *Plant::new(VehicleParams::default()).unwrap().outputs();
        let mut rows = PlotRows::default();
        let n = 5 * MAX_PLOT_ROWS + 7;
        for i in 0..n {
            out.t = i as f64;
            rows.push(&Sample::offline(out, 0.0));
            assert!(rows.series.len() < MAX_PLOT_ROWS);
        }
        let s = rows.finish();
        assert!(s.len() > MAX_PLOT_ROWS / 4, "{}", s.len());
        assert_eq!(s.t[0], 0.0);
        assert_eq!(*s.t.last().unwrap(), (n - 1) as f64);
        assert!(s.t.windows(2).all(|w| w[1] > w[0]));
        assert_eq!(
            s.pressure.len(),
            s.t.len(),
            "the brake series is thinned alike"
        );
        // Below the bound every row is kept.
        let mut few = PlotRows::default();
        for i in 0..1000 {
            out.t = i as f64;
            few.push(&Sample::offline(out, 0.0));
        }
        assert_eq!(few.finish().t, (0..1000).map(f64::from).collect::<Vec<_>>());
    }
}
