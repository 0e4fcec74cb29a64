//! `hillsim ecu --law paper|safe -i IFACE`: the reference brake ECU as a separate node that
//! only talks CAN. It reads EngineTorque and BodyMotion, runs a brake law of SPEC section 10a
//! and sends BrakePressure every 10 ms (see `hillsim::ecu::brake`; `examples/brake_ecu.rs` is
//! the same logic written out for copying).
//!
//! Owns the command's arguments and exit codes (0 after Ctrl-C, SIGTERM or `--duration`; 2 for
//! a bad vehicle file or an interface that cannot be opened). It must not hold the law itself.

use std::path::PathBuf;

use anyhow::Context;
use clap::{Args, ValueEnum};

use super::exit::{refused, Outcome};
use hillsim::bus::{socketcan_available, SocketCanBus, SocketCanConfig};
use hillsim::codec::builtin_database;
use hillsim::config::load_vehicle;
use hillsim::control::LawKind;
use hillsim::ecu::run_ecu;
use hillsim::ecu::BrakeEcu;
use hillsim::plant::VehicleParams;

/// Arguments of `hillsim ecu`.
#[derive(Debug, Args)]
pub struct EcuArgs {
    /// The brake law: paper (releases once x reaches e; unsafe, P10) or safe.
    #[arg(long, value_enum)]
    pub law: LawKind,
    /// CAN interface, e.g. vcan0.
    #[arg(short = 'i', long = "interface")]
    pub interface: String,
    /// Vehicle file the law is tuned for (default: the built-in truck).
    #[arg(long)]
    pub vehicle: Option<PathBuf>,
    /// Holding torque as a multiple of the grade torque G_a sin(alpha) r_dh.
    #[arg(long, default_value_t = 1.2)]
    pub hold_factor: f64,
    /// Stop after this many seconds (default: until Ctrl-C or SIGTERM).
    #[arg(long)]
    pub duration: Option<f64>,
}

/// Runs the command.
pub fn run(args: &EcuArgs) -> anyhow::Result<Outcome> {
    let vehicle = match &args.vehicle {
        Some(p) => load_vehicle(p)?,
        None => VehicleParams::default(),
    };
    if !(args.hold_factor > 0.0 && args.hold_factor.is_finite()) {
        return Err(refused("--hold-factor must be a positive number"));
    }
    if !socketcan_available() {
        return Err(refused(format!(
            "cannot open {}: this kernel has no SocketCAN (errno 97); see scripts/vcan-vm.sh",
            args.interface
        )));
    }
    let ecu =
        BrakeEcu::new(&builtin_database(), args.law, vehicle, args.hold_factor).map_err(refused)?;
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("cannot start the I/O runtime")?;
    runtime.block_on(async {
        let bus = SocketCanBus::open(SocketCanConfig::new(&args.interface))
            .map_err(|e| refused(format!("cannot open {}: {e}", args.interface)))?;
        let law = args
            .law
            .to_possible_value()
            .map_or_else(|| format!("{:?}", args.law), |v| v.get_name().to_string());
        eprintln!(
            "hillsim ecu: the {law} brake law (SPEC 10a) on {}",
            args.interface
        );
        let stop = hillsim::node::stop_signal(args.duration.map(hillsim::node::seconds));
        let ecu = run_ecu(ecu, bus, stop).await;
        eprintln!(
            "hillsim ecu: stopped; brake {}",
            if ecu.released() {
                "released"
            } else {
                "still holding"
            }
        );
        Ok(Outcome::Success)
    })
}
