//! Steps the plant a million times in one regime, for a profiler (`valgrind --tool=callgrind`).
//! Usage: `cargo run --release --example profile_steps -- hold|roll|stuck`.

use hillsim::plant::{Drive, Inputs, Plant, VehicleParams};

fn main() {
    let which = std::env::args().nth(1).unwrap_or_else(|| "roll".into());
    let inputs = match which.as_str() {
        "hold" => Inputs {
            drive: Drive::Wheel(4_500.0),
            brake_pressure_bar: 3.0,
        },
        "stuck" => Inputs {
            drive: Drive::Wheel(150.0),
            brake_pressure_bar: 3.0,
        },
        _ => Inputs {
            drive: Drive::Wheel(9_000.0),
            brake_pressure_bar: 0.0,
        },
    };
    let start = Plant::new(VehicleParams::default()).expect("default vehicle");
    let mut plant = start.clone();
    let t0 = std::time::Instant::now();
    let n = 1_000_000;
    for i in 0..n {
        if i % 256 == 0 {
            plant = start.clone();
        }
        std::hint::black_box(plant.step(std::hint::black_box(&inputs), 1e-3));
    }
    let ns = t0.elapsed().as_secs_f64() / n as f64 * 1e9;
    println!("{which}: {ns:.1} ns per step, x = {}", plant.outputs().x);
}
