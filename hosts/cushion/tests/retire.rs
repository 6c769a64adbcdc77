//! `numerics.retire_outside`: water thrown out of an open tank is retired when it leaves the
//! neighbour-search domain, counted in the summary, and the tank's water runs on; without the
//! option the same scene stops with the domain error.

mod common;

use std::path::{Path, PathBuf};
use std::process::Output;

/// Still water 0.3 m deep in an open 1 × 0.8 m tank, and a 0.2 × 0.04 m block (20 particles at
/// L0 = 0.02 m) thrown straight up at 20 m/s from 0.5 m: it leaves the domain (1.6 m above the
/// walls) after ≈ 0.1 s.
const THROWN: &str = r#"
name = "thrown"
description = "still water in an open tank and a block thrown up out of it"
dimension = 2
spacing = 0.02
end_time = 0.4
effects = ["gravity", "viscosity", "free-surface"]

[[phases]]
name = "water"
density = 1000.0
viscosity = 1.0e-3

[walls]
boxes = [{ min = [0.0, 0.0], max = [1.0, 0.8], open_top = true }]

[[fluid]]
phase = "water"
min = [0.0, 0.0]
max = [1.0, 0.3]

[[fluid]]
phase = "water"
min = [0.4, 0.5]
max = [0.6, 0.54]
velocity = [0.0, 20.0]

[[probes]]
kind = "pressure"
name = "bottom"
point = [0.5, 0.0]

[time_step]
rule = "courant"
max_dt = 1.0e-3
"#;

fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("scratch folder");
    d
}

fn run(dir: &Path, sets: &[&str]) -> (Output, serde_json::Value) {
    let scene = dir.join("thrown.toml");
    std::fs::write(&scene, THROWN).expect("scene written");
    common::run_scene(scene.to_str().expect("path"), &dir.join("out"), sets)
}

#[test]
fn thrown_water_is_retired_and_the_tank_runs_on() {
    let (o, s) = run(&scratch("retire_on"), &["numerics.retire_outside=true"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{text}");
    assert_eq!(s["status"], "completed");
    // Exactly the thrown block, nothing of the tank's water.
    assert_eq!(s["retired"]["water"]["particles"], 20, "{}", s["retired"]);
    assert_eq!(s["particles"]["water"], 750);
    let share = s["retired"]["water"]["share_of_initial"]
        .as_f64()
        .expect("share");
    assert!((share - 20.0 / 770.0).abs() < 1e-12, "share {share}");
    assert!(text.contains("retired (left the domain): water 20 particles"));
    // The tank's water stays still: bottom pressure near ρ g h = 2943 Pa at the end.
    let bottom = s["probes_last"]["bottom"].as_f64().expect("probe");
    println!("retired 20 of 770, bottom pressure {bottom:.0} Pa (ρgh 2943 Pa)");
    assert!((bottom / 2943.0 - 1.0).abs() < 0.05, "bottom {bottom} Pa");
}

#[test]
fn without_retirement_leaving_the_domain_stops_the_run() {
    let (o, s) = run(&scratch("retire_off"), &[]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(s["status"], "failed");
    let e = s["error"].as_str().expect("error");
    assert!(e.contains("outside the neighbour-search domain"), "{e}");
    assert!(s.get("retired").is_none(), "{}", s["retired"]);
}

/// A run that has retired particles resumes from its checkpoint bit for bit: the checkpoint
/// carries each particle's phase and the retired count, and the scene's particles are laid
/// out as the checkpoint's (a checkpoint with fewer particles than its scene used to be
/// refused). The thrown block comes first here, so retiring it moves the tank's last particles
/// into its slots: the checkpoint's order is not the scene's. (One phase here; with two, the
/// sealed sloshing tank's n = 1.2 run, 8 682 of 8 684 particles after two retired water
/// particles took the last, air, particles' slots, resumed to the same failing step and particle
/// by hand, issue 8's session-21 note.)
#[test]
fn a_run_with_retired_particles_resumes_bit_for_bit() {
    let dir = scratch("retire_resume");
    let tank = "[[fluid]]\nphase = \"water\"\nmin = [0.0, 0.0]\nmax = [1.0, 0.3]\n\n";
    let block = "[[fluid]]\nphase = \"water\"\nmin = [0.4, 0.5]\nmax = [0.6, 0.54]\nvelocity = [0.0, 20.0]\n\n";
    let pair = format!("{tank}{block}");
    assert!(THROWN.contains(&pair), "the scene's fluid regions");
    let scene = dir.join("thrown_first.toml");
    std::fs::write(&scene, THROWN.replace(&pair, &format!("{block}{tank}"))).expect("scene");
    let scene = scene.to_str().expect("path");
    let quiet = ["numerics.retire_outside=true", "output.frame_every=0"];
    let (o, whole) = common::run_scene(scene, &dir.join("whole"), &quiet);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    assert_eq!(whole["retired"]["water"]["particles"], 20);
    let probes = |d: &Path| std::fs::read_to_string(d.join("probes.csv")).expect("probes");

    let part = dir.join("part");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_cushion"))
        .args(["run", scene, "--out"])
        .arg(&part)
        .args([
            "--set",
            quiet[0],
            "--set",
            quiet[1],
            "--set",
            "end_time=0.3",
        ])
        .args(["--checkpoint-every", "0.3"])
        .output()
        .expect("cushion runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let checkpoint = part.join("checkpoint.json");
    let c: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&checkpoint).expect("checkpoint"))
            .expect("checkpoint is JSON");
    assert_eq!(
        c["phase"].as_array().expect("phases").len(),
        750,
        "after the retirement"
    );
    assert_eq!(c["retired"][0], 20);
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_cushion"))
        .arg("resume")
        .arg(&checkpoint)
        .args(["--set", "end_time=0.4"])
        .output()
        .expect("cushion runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        probes(&part),
        probes(&dir.join("whole")),
        "probes bit for bit"
    );
    let resumed: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(part.join("summary.json")).expect("s"))
            .expect("summary is JSON");
    assert_eq!(
        resumed["retired"], whole["retired"],
        "the whole run's retired count"
    );
    println!(
        "resumed at step {} with 750 of 770 particles, out of the scene's order: probes identical to the uninterrupted run",
        c["steps"]
    );
}
