//! Checkpoint and resume (the robustness issue): a run writes `checkpoint.json` atomically; a
//! resumed run continues from it (same step count, the probe history before the checkpoint
//! kept) to the end.
//!
//! KNOWN SHORTFALL: the resumed run is not bit-identical to the uninterrupted one. The
//! predictor's viscous term reads the previous step's GFD stencils (built at that step's
//! predicted positions, with its mirror particles), which the checkpoint does not hold; the
//! first resumed step then differs at the solver-tolerance level (pressure 1e-6 relative) and
//! the dam break's water front is 4e-4 relative off after 200 more steps. The test prints the
//! gap and does not claim bit identity.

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
    assert!(
        b.last().expect("rows")[0] >= 0.3 - 1e-9,
        "resumed to the end"
    );
    assert_eq!(
        &a[..at],
        &b[..at],
        "the history before the checkpoint is kept"
    );
    let gap = a
        .iter()
        .zip(&b)
        .flat_map(|(x, y)| x.iter().zip(y).skip(1))
        .map(|(u, v)| (u - v).abs() / u.abs().max(v.abs()).max(1e-300))
        .fold(0.0, f64::max);
    println!(
        "resumed at step {at}: {} and {} probe rows; largest relative probe difference to the uninterrupted run {gap:.2e} (not bit-identical, see the module doc)",
        a.len(),
        b.len()
    );
}
