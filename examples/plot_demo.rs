//! Renders a synthetic Fig. 4-like trace with `hillsim::report::plot` to show what the picture
//! looks like: `cargo run --example plot_demo -- OUT.png`.
//!
//! The curves are made-up shapes (torque ramp, elastic zone, roll-away), not a simulation.

use std::path::PathBuf;

use hillsim::plant::Phase;
use hillsim::report::plot::{write_fig4_png, Axis, Fig4Series, Mark, PlotMarks};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .init();
    let out = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("plot_demo.png"));
    let mut s = Fig4Series::default();
    let e = 0.00809;
    let (mut x, mut v) = (0.0f64, 0.0f64);
    let dt = 0.01;
    for i in 0..=1000 {
        let t = i as f64 * dt;
        let mk = (9000.0 * (t - 0.2) / 2.0).clamp(0.0, 9000.0);
        let phase = if mk < 185.0 {
            Phase::Stationary
        } else if x < e {
            Phase::Elastic
        } else if v < 0.0 {
            Phase::Rollback
        } else {
            Phase::Rolling
        };
        let a = match phase {
            Phase::Stationary => 0.0,
            Phase::Elastic => 0.02 * (mk / 8100.0),
            _ => (mk - 8100.0) / 8100.0 * 0.5 - 0.03,
        };
        let mfw = if phase == Phase::Stationary {
            mk
        } else {
            mk - 1.1 * 9500.0 * 0.475 * a
        };
        s.push(t, mk, mfw, v, x, phase);
        v += a * dt;
        x += v * dt;
    }
    let marks = PlotMarks {
        hlines: vec![Mark::new(8100.0, Axis::Torque, "M_k,roll = 8100 N m")],
        vlines: vec![Mark::new(2.2, Axis::Time, "clutch at full capacity")],
    };
    write_fig4_png(
        &out,
        "demo: synthetic hill start (not a simulation)",
        &s,
        &marks,
    )?;
    println!("wrote {}", out.display());
    Ok(())
}
