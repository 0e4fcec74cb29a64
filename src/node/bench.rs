//! The bench set-up shared by every way of running the plant on a bus: the DBC, the binding of
//! the plant's ports, the vehicle, and the input-timeout settings.
//!
//! Owns loading and checking these at start (a bad DBC, binding or vehicle is refused before
//! anything runs) and the list of transmitted messages with their periods. It must not run
//! anything.

use std::path::Path;

use crate::codec::{
    binding::BoundMessage, builtin_database, load_file, Binding, BindingSpec, Database,
    ResolvedBinding,
};
use crate::plant::VehicleParams;

use super::error::BenchError;
use super::timeouts::{TimeoutPolicy, DEFAULT_TIMEOUT_CYCLES};

/// Everything a plant node needs to know before it starts.
#[derive(Debug, Clone)]
pub struct Bench {
    /// The message set.
    pub db: Database,
    /// The plant's ports bound to its signals.
    pub binding: ResolvedBinding,
    /// The vehicle.
    pub vehicle: VehicleParams,
    /// Timeout of each input in its message's cycle times.
    pub timeout_cycles: f64,
    /// What a timed-out input feeds the plant.
    pub policy: TimeoutPolicy,
}

/// A transmitted message and its period.
#[derive(Debug, Clone)]
pub struct TxMessage {
    /// The message with its bound ports.
    pub bound: BoundMessage,
    /// Its `GenMsgCycleTime` [ns].
    pub period_ns: u64,
}

impl Bench {
    /// The built-in `dbc/hillsim.dbc` with its binding, and `vehicle`.
    pub fn builtin(vehicle: VehicleParams) -> Self {
        let db = builtin_database();
        let binding = Binding::resolve(&db, &BindingSpec::builtin())
            .expect("the built-in binding resolves against the built-in DBC (tested)");
        Bench {
            db,
            binding,
            vehicle,
            timeout_cycles: DEFAULT_TIMEOUT_CYCLES,
            policy: TimeoutPolicy::HoldLast,
        }
    }

    /// A user's DBC (and binding, which is required with a DBC of one's own), or the built-in
    /// set; errors name the file and what is wrong.
    pub fn load(
        dbc: Option<&Path>,
        binding: Option<&Path>,
        vehicle: VehicleParams,
    ) -> Result<Self, BenchError> {
        let mut bench = Bench::builtin(vehicle);
        let db = match dbc {
            Some(path) => load_file(path)?,
            None => bench.db.clone(),
        };
        let spec = match (binding, dbc) {
            (Some(path), _) => BindingSpec::from_file(path)?,
            (None, None) => BindingSpec::builtin(),
            (None, Some(path)) => {
                return Err(BenchError::MissingBinding {
                    dbc: path.to_path_buf(),
                })
            }
        };
        bench.binding = Binding::resolve(&db, &spec)?;
        bench.db = db;
        Ok(bench)
    }

    /// The transmitted messages that have a cycle time (others are never sent periodically).
    pub fn tx_messages(&self) -> Vec<TxMessage> {
        self.binding
            .output_messages()
            .iter()
            .filter_map(|b| {
                b.message()
                    .cycle_time_ms
                    .filter(|ms| *ms > 0)
                    .map(|ms| TxMessage {
                        bound: b.clone(),
                        period_ns: ms * 1_000_000,
                    })
            })
            .collect()
    }
}
