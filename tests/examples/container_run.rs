//! The connected-container sloshing tank (paper §5.4) in the tank frame:
//! `cargo run --release -p cushion-cases --example container_run -- [L0] [END_TIME] [N|vented]`
//! (env `FREESLIP`: free-slip walls).
use cushion_cases::container::{self, ContainerSettings, PROBES};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let d = ContainerSettings::default();
    let s = ContainerSettings {
        spacing: a.get(1).map_or(d.spacing, |x| x.parse().expect("L0 in m")),
        end_time: a
            .get(2)
            .map_or(d.end_time, |x| x.parse().expect("end time in s")),
        air_index: match a.get(3).map(String::as_str) {
            None => d.air_index,
            Some("vented") => None,
            Some(n) => Some(n.parse().expect("polytropic index or `vented`")),
        },
        slip: if std::env::var("FREESLIP").is_ok() {
            cushion_boundaries::Slip::FreeSlip
        } else {
            d.slip
        },
        ..d
    };
    match container::connected_container(&s) {
        Ok(r) => {
            if let Some(e) = &r.failure {
                println!("failed at {:.4} s: {e}", r.time);
            }
            println!(
                "{} water + {} air particles, {} steps to {:.3} s, {:.2} ms/step, {:.1} iterations/step, escaped {}, closest pair {:.2} L0",
                r.particles.0,
                r.particles.1,
                r.stats.steps,
                r.time,
                r.stats.ms_per_step(),
                r.stats.mean_iterations,
                r.escaped,
                r.closest_pair
            );
            println!("{}", r.stats.stage_table());
            for ((name, _), h) in PROBES.iter().zip(&r.probes) {
                let max = h.iter().map(|x| x.1).fold(f64::MIN, f64::max);
                let min = h.iter().map(|x| x.1).fold(f64::MAX, f64::min);
                let last = h.last().map_or(0.0, |x| x.1);
                println!("{name}: min {min:.1} Pa, max {max:.1} Pa, last {last:.1} Pa");
            }
        }
        Err(e) => println!("failed: {e}"),
    }
}
