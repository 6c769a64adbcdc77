//! `cushion ensemble`: one run per value of a field, a table of when each ended, and typed
//! errors for a malformed `--vary` or an invalid value (before any run starts).

use std::path::Path;
use std::process::Command;

fn cushion(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_cushion"))
        .args(args)
        .output()
        .expect("cushion runs")
}

#[test]
fn an_ensemble_tabulates_each_run() {
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("ensemble_drop");
    let _ = std::fs::remove_dir_all(&out);
    let scene =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/reproducers/drop-in-air.toml");
    let o = cushion(&[
        "ensemble",
        scene.to_str().expect("path"),
        "--vary",
        "time_step.max_dt=1e-3,5e-4",
        "--set",
        "end_time=0.02",
        "--set",
        "output.frame_every=0",
        "--out",
        out.to_str().expect("path"),
    ]);
    let text = String::from_utf8_lossy(&o.stdout);
    println!("{text}");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(text.contains("2 of 2 completed"), "{text}");
    let csv = std::fs::read_to_string(out.join("ensemble.csv")).expect("table");
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows[0], "time_step.max_dt,status,ended_s,steps,wall_s");
    assert_eq!(rows.len(), 3, "{csv}");
    // Each run is a full run with its own summary; the smaller Δt took more steps.
    let steps: Vec<u64> = rows[1..]
        .iter()
        .map(|r| r.split(',').nth(3).expect("steps").parse().expect("number"))
        .collect();
    assert!(rows[1].starts_with("1e-3,completed,") && rows[2].starts_with("5e-4,completed,"));
    assert!(steps[1] > steps[0], "{steps:?}");
    for k in 0..2 {
        assert!(out.join(format!("run_{k}/summary.json")).is_file());
    }
}

#[test]
fn a_bad_vary_is_a_typed_error_before_any_run() {
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("ensemble_bad");
    let _ = std::fs::remove_dir_all(&out);
    for (vary, says) in [
        ("time_step.max_dt", "expected KEY=V1,V2"),
        ("time_step.max_dt=1e-3,,2e-4", "value 2 is empty"),
        ("time_step.max_dt=1e-3,-1", "time_step.max_dt = -1"),
    ] {
        let o = cushion(&[
            "ensemble",
            "hydrostatic",
            "--vary",
            vary,
            "--out",
            out.to_str().expect("path"),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{vary}: {err}");
        assert!(err.contains(says), "{vary}: {err}");
        assert!(!out.exists(), "{vary}: a run started");
    }
}
