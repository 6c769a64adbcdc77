//! Water injection into a closed air tube (paper §5.1) in a narrow 2D tube:
//! `cargo run --release -p cushion-cases --example injection_2d_run -- [SOURCE] [END_TIME]`
//! (env `NOSHIFT`: particle shifting off; `DT`: the fixed Δt in s; `GAS_ALPHA`: α of the gas
//! rows); `THETA` (the pressure's time weight); `WIDTH` (m); `NOSLIP`: no-slip tube walls.
use cushion_cases::layers::{self, Injection2dSettings};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let d = Injection2dSettings::default();
    let s = Injection2dSettings {
        source: a
            .get(1)
            .map(|w| {
                cushion_cases::parse_source(w).expect("source: density, div, mixedA or relaxedA")
            })
            .unwrap_or(d.source),
        shifting: std::env::var("NOSHIFT").is_err(),
        dt: std::env::var("DT").map_or(d.dt, |v| v.parse().expect("DT")),
        pressure_theta: std::env::var("THETA").map_or(1.0, |v| v.parse().expect("THETA")),
        gas_alpha: std::env::var("GAS_ALPHA")
            .ok()
            .map(|v| v.parse().expect("GAS_ALPHA")),
        width: std::env::var("WIDTH").map_or(d.width, |v| v.parse().expect("WIDTH")),
        walls: if std::env::var("NOSLIP").is_ok() {
            cushion_boundaries::Slip::NoSlip
        } else {
            d.walls
        },
        ..d
    };
    let end: f64 = a.get(2).map_or(3.0, |x| x.parse().expect("end time in s"));
    let times: Vec<f64> = (1..=(end * 4.0).round() as u32)
        .map(|k| f64::from(k) * 0.25)
        .collect();
    let line = |x: &layers::Injection2dSample| println!("{}", x.summary());
    match layers::injection_2d_with(&s, &times, line) {
        Ok((_, stats)) => {
            println!(
                "{} steps, {:.2} ms/step, {:.1} iterations/step",
                stats.steps,
                stats.ms_per_step(),
                stats.mean_iterations
            );
        }
        Err(e) => println!("failed: {e}"),
    }
}
