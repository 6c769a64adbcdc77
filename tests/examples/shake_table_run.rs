//! The shake-table tank in the lab and tank frames, compared at the right-wall probe:
//! `cargo run --release -p cushion-cases --example shake_table_run -- [L0] [END_TIME]` (env
//! `AMP`: the ramped amplitude in m, `RAMP`: the ramp in s).
use cushion_cases::slosh::{self, ShakeSettings};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let d = ShakeSettings::default();
    let s = ShakeSettings {
        spacing: a.get(1).map_or(d.spacing, |x| x.parse().expect("L0 in m")),
        end_time: a
            .get(2)
            .map_or(d.end_time, |x| x.parse().expect("end time in s")),
        motion: match std::env::var("AMP") {
            Ok(v) => cushion_boundaries::WallMotion::RampedSinusoid {
                amplitude: v.parse().expect("AMP in m"),
                omega: 3.6807,
                ramp: std::env::var("RAMP").map_or(2.0 * std::f64::consts::PI / 3.6807, |r| {
                    r.parse().expect("RAMP in s")
                }),
            },
            Err(_) => d.motion,
        },
        ..d
    };
    match slosh::compare_frames(&s) {
        Ok(c) => {
            println!("{}", c.report());
            let mut csv = String::from("t,lab,tank\n");
            for (x, y) in c.lab.pressure.iter().zip(&c.tank.pressure) {
                csv.push_str(&format!("{},{},{}\n", y.0, x.1, y.1));
            }
            std::fs::write("shake_table.csv", csv).expect("write shake_table.csv");
        }
        Err(e) => {
            println!("failed: {e}");
            for f in [slosh::Frame::Lab, slosh::Frame::Tank] {
                match slosh::shake_table(&s, f) {
                    Ok(r) => println!("{f:?}: ran, escaped {}", r.escaped),
                    Err(e) => println!("{f:?}: {e}"),
                }
            }
        }
    }
}
