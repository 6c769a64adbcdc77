//! The two-phase interface switches (`numerics.shift_across_phases`, `cross_phase_radius`,
//! `phase_density`) on the smallest reproducer of the hard-cases issue: a 3 cm water step under
//! air collapsing in a closed 0.3 m box (density ratio 1000, viscosity ratio 50, 900 particles).
//! With the defaults it blows up at 0.075 s (air separates from the collapsing face and the gap
//! grows); with the switches it runs its 2 s. What it does not yet hold, printed here and in the
//! issue's note: the water's volume grows (≈ 1.7 % at 2 s) and the air, squeezed by it, reads
//! several kPa above its initial pressure.

mod common;

use std::path::Path;

#[test]
fn the_collapsing_step_under_air_runs_with_the_interface_switches() {
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("interface_step");
    let _ = std::fs::remove_dir_all(&out);
    let scene =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/reproducers/two-layer-step.toml");
    let (o, summary) = common::run_scene(
        scene.to_str().expect("path"),
        &out,
        &[
            r#"effects=["gravity","viscosity","second-phase","compressibility","shifting","collision"]"#,
            "numerics.shift_gas=true",
            "walls.guard=0.5",
            "numerics.shift_across_phases=true",
            "numerics.cross_phase_radius=3.1",
            r#"numerics.phase_density="all-phases""#,
            "output.frame_every=0",
        ],
    );
    let text = String::from_utf8_lossy(&o.stdout);
    assert_eq!(summary["status"], "completed", "{text}");
    assert_eq!(o.status.code(), Some(0));
    let air = summary["probes_last"]["air mean"].as_f64().expect("probe");
    let speed = summary["largest_speed_m_per_s"].as_f64().expect("speed");
    println!(
        "two-layer step with the interface switches: 2 s completed, air mean {:+.0} Pa gauge at the end, largest speed {speed:.2} m/s",
        air - 101_325.0
    );
    // No particle faster than a fall through the whole box, √(2 g 0.3 m) = 2.43 m/s.
    let bound = (2.0f64 * 9.81 * 0.3).sqrt();
    assert!(
        air.is_finite() && speed.is_finite() && speed < bound,
        "{text}"
    );
}
