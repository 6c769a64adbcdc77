//! Convergence of the sealed sloshing tank over its first 7 s (hard-cases issue; paper §5.4,
//! Figure 19): the built-in `sloshing-air` at L0 = 0.0025, 0.005 and 0.01 m, each run's P_A1 and
//! P_W2 (0.02 s running means) against the finest run's. The paper's finding, asserted: L0 =
//! 0.005 is closer to 0.0025 than 0.01 is. Measured (session 30, README's sealed section): the
//! RMS difference as a share of the fine run's RMS swing, P_A1 31.1 % (0.005) against 53.4 %
//! (0.01), P_W2 12.8 % against 30.6 %.
//!
//! Long (60 minutes here: the fine run on one thread, the other two after each other on
//! another), so ignored: `cargo test --release -p cushion --test convergence -- --ignored --nocapture`.
//! With `CUSHION_CONVERGENCE_RUNS=FINE,MIDDLE,COARSE` (output folders of runs made before, e.g.
//! by the README's commands) it compares those instead of running the three.

mod common;

use std::path::{Path, PathBuf};

use cushion::compare::{difference, history};
use cushion::sweep::running_mean;

/// The three runs, finest first: made here, each to 7 s, and checked to have completed.
fn runs() -> Vec<PathBuf> {
    if let Ok(list) = std::env::var("CUSHION_CONVERGENCE_RUNS") {
        return list.split(',').map(PathBuf::from).collect();
    }
    let root = Path::new(env!("CARGO_TARGET_TMPDIR")).join("sealed-convergence");
    let _ = std::fs::remove_dir_all(&root);
    // The scene's solver (BiCGSTAB with ILU(0)) but for the fine run's.
    let run = |l0: &str, solver: Option<&str>| {
        let out = root.join(l0);
        let spacing = format!("spacing={l0}");
        let mut sets = vec![spacing, "end_time=7".into(), "output.frame_every=0".into()];
        sets.extend(solver.map(|kind| format!("solver.kind={kind}")));
        let sets: Vec<&str> = sets.iter().map(String::as_str).collect();
        let (o, summary) = common::run_scene("sloshing-air", &out, &sets);
        assert_eq!(
            summary["status"],
            "completed",
            "L0 = {l0}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        out
    };
    // Two at a time: the fine run on one thread, the other two after each other on another.
    std::thread::scope(|s| {
        let fine = s.spawn(|| run("0.0025", Some("bicgstab-amg")));
        let middle = run("0.005", None);
        let coarse = run("0.01", None);
        vec![fine.join().expect("fine run"), middle, coarse]
    })
}

#[test]
#[ignore = "three runs of the sealed tank to 7 s, ≈ 60 minutes: run with --ignored"]
fn sealed_sloshing_converges_over_the_first_seven_seconds() {
    let runs = runs();
    assert_eq!(runs.len(), 3, "three runs, finest first");
    for probe in ["P_A1", "P_W2"] {
        let means: Vec<_> = runs
            .iter()
            .map(|r| running_mean(&history(r, probe).expect("probe history").1, 0.02))
            .collect();
        let share = |k: usize| {
            let d = difference(&means[0], &means[k], 0.0, 7.0).expect("overlapping spans");
            assert!(d.to > 6.99, "{probe}: run {k} compared only to {} s", d.to);
            100.0 * d.rms / d.swing
        };
        let (middle, coarse) = (share(1), share(2));
        println!(
            "{probe}: RMS difference from the L0 = 0.0025 run over 0–7 s, {middle:.1} % (0.005) \
             and {coarse:.1} % (0.01) of its swing"
        );
        assert!(
            middle < coarse,
            "{probe}: L0 = 0.005 is {middle:.1} % off the fine run, 0.01 {coarse:.1} %"
        );
    }
}
