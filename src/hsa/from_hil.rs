//! Filling a [`TestRecord`] from a bus run: one sample per plant tick of `crate::hil`, and the
//! measured periods of the messages seen on the bus.
//!
//! Owns the mapping from the HIL loop's per-tick view (`hil::lockstep::TickView`: outputs,
//! received inputs, timeout flags) to a [`RecordSample`], and [`TimingCollector`], which turns
//! frame arrival times into [`MessageTiming`]s. It must not run the bus or apply faults: the
//! runner calls it from its tick callback and its log tap.

use super::record::{Direction, MessageTiming, RecordSample};
use crate::hil::lockstep::TickView;

/// The record sample of one tick: the plant's outputs, the brake pressure as the plant
/// received it (after faults), and the input-timeout flags.
pub fn sample_of_tick(view: &TickView) -> RecordSample {
    RecordSample::from_outputs(
        &view.snapshot.outputs,
        view.latest.brake_pressure,
        view.snapshot.timeouts.torque,
        view.snapshot.timeouts.brake,
    )
}

/// Arrival times of the watched messages, by CAN identifier.
#[derive(Debug, Clone, Default)]
pub struct TimingCollector {
    watched: Vec<Watched>,
}

#[derive(Debug, Clone)]
struct Watched {
    name: String,
    id: u32,
    direction: Direction,
    nominal_period_s: Option<f64>,
    arrivals_s: Vec<f64>,
}

impl TimingCollector {
    /// A collector watching nothing yet.
    pub fn new() -> Self {
        TimingCollector::default()
    }

    /// Watches message `name` with identifier `id`; `nominal_period_s` is its DBC cycle time
    /// (`None` or 0 for an event message).
    pub fn watch(
        &mut self,
        name: impl Into<String>,
        id: u32,
        direction: Direction,
        nominal_period_s: Option<f64>,
    ) {
        self.watched.push(Watched {
            name: name.into(),
            id,
            direction,
            nominal_period_s,
            arrivals_s: Vec::new(),
        });
    }

    /// Notes a frame with identifier `id` seen at `t_s` [s]; unwatched identifiers are ignored.
    pub fn seen(&mut self, id: u32, t_s: f64) {
        if let Some(w) = self.watched.iter_mut().find(|w| w.id == id) {
            w.arrivals_s.push(t_s);
        }
    }

    /// The timing of every watched message, in the order watched.
    pub fn finish(self) -> Vec<MessageTiming> {
        self.watched
            .into_iter()
            .map(|w| {
                MessageTiming::from_arrivals(
                    w.name,
                    w.id,
                    w.direction,
                    w.nominal_period_s,
                    &w.arrivals_s,
                )
            })
            .collect()
    }
}
