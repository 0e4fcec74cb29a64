//! A run's output folder: `trace.csv` row by row, then `summary.json` (when the run has a
//! summary) and `plot.png`, for `hillsim sim`, `hillsim demo` and `hillsim test` alike.
//!
//! Owns the files of a run's output folder, their names and the order they are written in:
//! the trace as it goes (buffered, so a run stopped early keeps its rows), the summary and the
//! plot at the end; the plot's series are the trace's rows. It must not run anything nor
//! decide which steps become rows: offline, virtual-time and real-time runs all hand it their
//! rows.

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

/// Records a run into an output folder.
pub struct Recorder {
    dir: PathBuf,
    trace: TraceWriter<BufWriter<File>>,
    series: Fig4Series,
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
            series: Fig4Series::default(),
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

    /// Takes one row: a line of the trace and a point of the plot.
    pub fn row(&mut self, s: &Sample) {
        let o = &s.out;
        self.series.push(o.t, o.m_k, o.m_fw, o.v, o.x, o.phase);
        self.series.push_brake(
            s.pressure_bar,
            o.m_tb,
            o.flags.creep_law_invalid,
            o.flags.adhesion_exceeded,
        );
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
        write_fig4_png(&self.dir.join("plot.png"), title, &self.series, marks)?;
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
