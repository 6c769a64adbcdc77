//! Checkpoint and resume (the robustness issue): a run writes `checkpoint.json` atomically; a
//! resumed run continues from it and reproduces the uninterrupted run bit for bit (every probe
//! value and the final ParaView frame byte for byte). The checkpoint holds the kernel's step
//! state and the last step's predicted positions, mirror particles and densities, from which
//! the stencils the next predictor reads are rebuilt.

use std::path::{Path, PathBuf};
use std::process::Command;

fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn cushion(args: &[&str]) {
    let o = Command::new(env!("CARGO_BIN_EXE_cushion"))
        .args(args)
        .output()
        .expect("cushion runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn rows(dir: &Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(dir.join("probes.csv"))
        .expect("probes")
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().expect("number")).collect())
        .collect()
}

#[test]
fn resume_continues_a_run_from_its_checkpoint() {
    let (whole, part) = (scratch("ck_whole"), scratch("ck_part"));
    let p = |d: &Path| d.to_str().expect("path").to_string();
    cushion(&[
        "run",
        "dam-break-1p",
        "--set",
        "end_time=0.3",
        "--out",
        &p(&whole),
    ]);
    cushion(&[
        "run",
        "dam-break-1p",
        "--set",
        "end_time=0.15",
        "--checkpoint-every",
        "0.1",
        "--out",
        &p(&part),
    ]);
    let checkpoint = part.join("checkpoint.json");
    let c: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&checkpoint).expect("checkpoint"))
            .expect("checkpoint is JSON");
    let at = c["steps"].as_u64().expect("steps") as usize;
    assert_eq!(at, 100, "the checkpoint at t = 0.1 s");
    cushion(&["resume", &p(&checkpoint), "--set", "end_time=0.3"]);
    let (a, b) = (rows(&whole), rows(&part));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(part.join("summary.json")).expect("s"))
            .expect("json");
    assert_eq!(summary["status"], "completed");
    // It says where it was resumed, and its steps are the resumed part's (a probe row a step).
    assert_eq!(summary["resumed_from"]["step"], 100, "{summary}");
    assert!((summary["resumed_from"]["time_s"].as_f64().expect("t") - 0.1).abs() < 1e-9);
    assert_eq!(
        summary["steps"].as_u64().expect("steps") as usize,
        b.len() - at,
        "{summary}"
    );
    assert!(
        b.last().expect("rows")[0] >= 0.3 - 1e-9,
        "resumed to the end"
    );
    assert_eq!(
        &a[..at],
        &b[..at],
        "the history before the checkpoint is kept"
    );
    assert_eq!(a, b, "probes bit for bit");
    let last = |d: &Path| {
        let mut files: Vec<PathBuf> = std::fs::read_dir(d.join("frames"))
            .expect("frames")
            .map(|e| e.expect("e").path())
            .collect();
        files.sort();
        std::fs::read(files.last().expect("a frame")).expect("frame")
    };
    assert_eq!(last(&whole), last(&part), "the final frame byte for byte");
    println!(
        "resumed at step {at}: {} probe rows and the final frame identical to the uninterrupted run",
        b.len()
    );
}

#[test]
fn resume_is_bit_identical_for_compressed_air() {
    let (whole, part) = (scratch("ck2_whole"), scratch("ck2_part"));
    let p = |d: &Path| d.to_str().expect("path").to_string();
    let quiet = ["--set", "output.snapshots=[]"];
    cushion(
        &[
            &[
                "run",
                "injection-1d",
                "--set",
                "end_time=0.3",
                "--out",
                &p(&whole),
            ][..],
            &quiet,
        ]
        .concat(),
    );
    cushion(
        &[
            &[
                "run",
                "injection-1d",
                "--set",
                "end_time=0.15",
                "--checkpoint-every",
                "0.1",
                "--out",
                &p(&part),
            ][..],
            &quiet,
        ]
        .concat(),
    );
    cushion(&[
        "resume",
        &p(&part.join("checkpoint.json")),
        "--set",
        "end_time=0.3",
    ]);
    assert_eq!(rows(&whole), rows(&part), "probes bit for bit");
}

/// A resume with a shorter frame interval than the run's takes its frames at the new interval
/// from the checkpoint on (it used to wait for the old schedule's next frame).
#[test]
fn resume_with_more_frames_starts_them_at_the_checkpoint() {
    let dir = scratch("ck_frames");
    let p = |d: &Path| d.to_str().expect("path").to_string();
    cushion(&[
        "run",
        "dam-break-1p",
        "--set",
        "end_time=0.12",
        "--set",
        "output.frame_every=0.1",
        "--checkpoint-every",
        "0.1",
        "--out",
        &p(&dir),
    ]);
    let checkpoint = dir.join("checkpoint.json");
    cushion(&[
        "resume",
        &p(&checkpoint),
        "--set",
        "end_time=0.2",
        "--set",
        "output.frame_every=0.02",
    ]);
    let pvd = std::fs::read_to_string(dir.join("frames.pvd")).expect("frames.pvd");
    let times: Vec<f64> = pvd
        .split("timestep=\"")
        .skip(1)
        .map(|s| s.split('"').next().expect("time").parse().expect("number"))
        .collect();
    println!("frame times {times:?}");
    // The run's frames at 0 and 0.1 s, then one every 0.02 s from the checkpoint (≈ 0.1 s) on.
    let after: Vec<f64> = times.iter().copied().filter(|t| *t > 0.101).collect();
    assert!(
        after.first().is_some_and(|t| *t < 0.1 + 0.02 + 0.002),
        "first frame after the checkpoint at {:?}",
        after.first()
    );
    assert!(
        after.len() >= 4,
        "{} frames after the checkpoint",
        after.len()
    );
    for w in after.windows(2) {
        assert!(
            w[1] - w[0] < 0.02 + 0.002,
            "frames {w:?} more than 0.02 s apart"
        );
    }
}

/// `numerics.bubble_after` keeps, per particle, the time since which the bubble rule has held:
/// a checkpoint taken while the one air particle of docs/reproducers/bubble-in-water.toml waits
/// to become a bubble carries that time, and the resumed run marks it at the same step as the
/// uninterrupted one (probes bit for bit).
#[test]
fn resume_carries_the_bubble_wait() {
    let (whole, part) = (scratch("ck_bubble_whole"), scratch("ck_bubble_part"));
    let p = |d: &Path| d.to_str().expect("path").to_string();
    let scene =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/reproducers/bubble-in-water.toml");
    let sets = [
        "--set",
        "numerics.bubble_below=3",
        "--set",
        "numerics.bubble_after=0.05",
        "--set",
        "output.frame_every=1",
    ];
    let run = |out: &Path, end: &str, extra: &[&str]| {
        let end = format!("end_time={end}");
        let out = p(out);
        let scene = p(&scene);
        let mut args = vec!["run", &scene, "--out", &out, "--set", &end];
        args.extend(sets);
        args.extend(extra);
        cushion(&args);
    };
    run(&whole, "0.1", &[]);
    run(&part, "0.03", &["--checkpoint-every", "0.03"]);
    let checkpoint = part.join("checkpoint.json");
    let text = std::fs::read_to_string(&checkpoint).expect("checkpoint");
    let c: serde_json::Value = serde_json::from_str(&text).expect("json");
    let waiting = c["bubble_since"].as_array().expect("bubble_since");
    assert_eq!(waiting.len(), 1, "the air particle waits: {waiting:?}");
    assert_eq!(waiting[0][1].as_f64(), Some(0.0), "since the start");
    // A wait said to begin after the checkpoint's time is refused as bad input, by name.
    let bad = scratch("ck_bubble_bad");
    std::fs::create_dir_all(&bad).expect("dir");
    let mut later = c.clone();
    later["bubble_since"][0][1] = serde_json::json!(1.0);
    let bad = bad.join("checkpoint.json");
    std::fs::write(&bad, later.to_string()).expect("write");
    let o = Command::new(env!("CARGO_BIN_EXE_cushion"))
        .args(["resume", &p(&bad)])
        .output()
        .expect("cushion runs");
    let err = String::from_utf8_lossy(&o.stderr);
    println!("a wait from 1.0 s: {err}");
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("bubble_since") && err.contains("1 s"), "{err}");
    cushion(&["resume", &p(&checkpoint), "--set", "end_time=0.1"]);
    let (a, b) = (rows(&whole), rows(&part));
    assert_eq!(a.len(), b.len());
    assert_eq!(a, b, "probes bit for bit");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(part.join("summary.json")).expect("summary"))
            .expect("json");
    let bubbles = summary["bubbles"]["mean_per_step"].as_f64().expect("mean");
    println!(
        "resumed at {} s: {bubbles} bubbles a step after it",
        c["time"]
    );
    assert!(bubbles > 0.5 && bubbles < 1.0, "{bubbles}");
}
