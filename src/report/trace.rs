//! `trace.csv`: one row per output interval (or per recorded step of a test), header first.
//!
//! Owns the column set and its formatting. It must not decide when rows are taken: the
//! recorder (`super::recorder`) hands it samples. Rows are written through a buffer and
//! flushed on [`TraceWriter::finish`] (and on drop), so a run that stops early keeps every row
//! it produced.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::Path;

use crate::sim::Sample;

/// The columns, in order. The first fifteen are the plant's outputs of SPEC section 3 that a
/// hill-start trace needs; the rest add what a bench user needs to read a run (pressure,
/// stuck flag, engine and clutch, the P8/P9 flags, and last the clutch slip speed
/// `omega_e - u_tr omega_kw`, 0 while locked by D11).
pub const COLUMNS: &[&str] = &[
    "t_s",
    "x_m",
    "v_mps",
    "a_mps2",
    "Mk_Nm",
    "Mfw_Nm",
    "Fh_N",
    "Mtb_Nm",
    "omega_front_radps",
    "omega_rear_radps",
    "rear_mode",
    "phase",
    "Rzw_N",
    "Rzh_N",
    "fkw",
    "p_bar",
    "stuck",
    "engine_rpm",
    "clutch_torque_Nm",
    "clutch_locked",
    "adhesion_exceeded",
    "creep_law_invalid",
    "clutch_slip_radps",
];

/// Writes `trace.csv`.
pub struct TraceWriter<W: Write> {
    out: W,
}

impl TraceWriter<BufWriter<File>> {
    /// Creates the file and writes the header.
    pub fn create(path: &Path) -> io::Result<Self> {
        TraceWriter::new(BufWriter::new(File::create(path)?))
    }
}

impl<W: Write> TraceWriter<W> {
    /// Wraps a writer and writes the header.
    pub fn new(mut out: W) -> io::Result<Self> {
        writeln!(out, "{}", COLUMNS.join(","))?;
        Ok(TraceWriter { out })
    }

    /// Writes one row.
    pub fn row(&mut self, s: &Sample) -> io::Result<()> {
        let o = &s.out;
        let b = |v: bool| u8::from(v);
        writeln!(
            self.out,
            "{:.6},{:.9},{:.9},{:.9},{:.4},{:.4},{:.3},{:.3},{:.6},{:.6},{},{},{:.3},{:.3},{:.6},{:.4},{},{:.2},{:.3},{},{},{},{:.6}",
            o.t,
            o.x,
            o.v,
            o.accel,
            o.m_k,
            o.m_fw,
            o.f_h,
            o.m_tb,
            o.omega_front,
            o.omega_rear,
            o.rear_mode.name(),
            o.phase.name(),
            o.r_zw,
            o.r_zh,
            o.f_kw,
            s.pressure_bar,
            b(o.stuck),
            o.engine_rpm,
            o.clutch_torque,
            b(o.clutch_locked),
            b(o.flags.adhesion_exceeded),
            b(o.flags.creep_law_invalid),
            o.clutch_slip,
        )
    }

    /// Flushes and returns the writer.
    pub fn finish(mut self) -> io::Result<W> {
        self.out.flush()?;
        Ok(self.out)
    }
}
