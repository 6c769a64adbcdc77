//! Kernel faults are errors, not crashes (the robustness issue): each fault is injected through
//! the scene, and the host stops cleanly, writes a final frame marked failed and the summary
//! with the error, and exits 1.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Run `scene` with `sets`; check the clean failure and that the error says `needle`.
fn fault(name: &str, scene: &str, sets: &[&str], needle: &str) {
    let out = scratch(&format!("fault_{name}"));
    let (o, summary) = common::run_scene(scene, &out, sets);
    let text = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{name}: {text}");
    assert!(text.contains(needle), "{name}: `{needle}` not in {text}");
    assert_eq!(summary["status"], "failed", "{name}");
    assert!(
        summary["error"].as_str().expect("error").contains(needle),
        "{name}"
    );
    let pvd = std::fs::read_to_string(out.join("frames.pvd")).expect("frames.pvd");
    let last = pvd
        .lines()
        .rfind(|l| l.contains("<DataSet"))
        .expect("a frame");
    assert!(
        last.contains("_failed.vtp"),
        "{name}: the last frame is marked failed"
    );
    let file = last
        .split("file=\"")
        .nth(1)
        .and_then(|s| s.split('"').next())
        .expect("file");
    let vtp = std::fs::read_to_string(out.join(file)).expect("failed frame");
    assert!(
        vtp.contains("Name=\"failed\" NumberOfTuples=\"1\" format=\"ascii\">1<"),
        "{name}"
    );
    println!("{name}: {}", summary["error"]);
}

#[test]
fn neighbour_list_overflow() {
    fault(
        "neighbours",
        "two-layer-box",
        &["numerics.max_neighbours=8", "end_time=0.05"],
        "neighbours; its row holds 8",
    );
}

#[test]
fn solver_non_convergence() {
    fault(
        "solver",
        "two-layer-box",
        &["solver.max_iterations=1", "end_time=0.05"],
        "did not converge",
    );
}

#[test]
fn non_finite_state_names_the_particle() {
    fault(
        "non_finite",
        "two-layer-box",
        &["phases.0.viscosity=1e308", "end_time=0.05"],
        "particle 0 has a non-finite position",
    );
}

#[test]
fn particle_leaving_the_domain() {
    fault(
        "domain",
        "hydrostatic",
        &[
            // Thrown up out of the open tank (an upward gravity is refused: the scene check
            // sees the water drain out of the open top).
            "fluid.0.velocity=[0.0, 50.0]",
            "numerics.max_speed=1e9",
            // Big steps (1 L0 a step): the water leaves the domain (2 m above it) before the
            // thrown block breaks up and blows up.
            "time_step.courant=1.0",
            "end_time=0.5",
        ],
        "outside the neighbour-search domain",
    );
}

#[test]
fn plugin_error_surfaces() {
    fault(
        "plugin",
        "injection-1d",
        &["walls.motions.0.law.velocity=1000", "end_time=0.05"],
        "boundary plugin `mirror-points`: a particle is behind a wall",
    );
}

#[test]
fn runaway_particle() {
    fault(
        "runaway",
        "injection-1d",
        &["numerics.max_speed=0.01", "end_time=0.05"],
        "above max_speed",
    );
}

#[test]
fn sigkill_mid_run_leaves_every_written_file_complete() {
    let out = scratch("sigkill");
    let mut child = Command::new(env!("CARGO_BIN_EXE_cushion"))
        .args(["run", "dam-break-1p", "--out", out.to_str().expect("path")])
        .args([
            "--set",
            "output.frame_every=0.01",
            "--set",
            "output.snapshots=[0.05, 0.1]",
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("cushion runs");
    // Kill it (no chance to clean up) once it has written a few frames and a snapshot.
    let t0 = std::time::Instant::now();
    while !out.join("snapshot_t0.100s.png").exists() && t0.elapsed().as_secs() < 120 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::thread::sleep(std::time::Duration::from_millis(150));
    child.kill().expect("SIGKILL");
    let _ = child.wait();
    // Every output file (not a `.partial` temporary) is complete.
    let mut checked = 0;
    let mut files: Vec<PathBuf> = std::fs::read_dir(&out)
        .expect("out")
        .map(|e| e.expect("e").path())
        .collect();
    files.extend(
        std::fs::read_dir(out.join("frames"))
            .expect("frames")
            .map(|e| e.expect("e").path()),
    );
    for f in files.iter().filter(|f| f.is_file()) {
        let name = f.file_name().expect("name").to_string_lossy().to_string();
        if name.contains(".partial") {
            continue;
        }
        let bytes = std::fs::read(f).expect("readable");
        if name.ends_with(".vtp") || name.ends_with(".pvd") {
            let text = String::from_utf8(bytes).expect("utf-8");
            assert!(text.trim_end().ends_with("</VTKFile>"), "{name} is cut");
        } else if name.ends_with(".png") {
            assert_eq!(&bytes[1..4], b"PNG", "{name}");
            assert_eq!(
                &bytes[bytes.len() - 8..bytes.len() - 4],
                b"IEND",
                "{name} is cut"
            );
        } else if name == "probes.csv" {
            let text = String::from_utf8(bytes).expect("utf-8");
            let columns = text.lines().next().expect("header").split(',').count();
            assert!(text.ends_with('\n'), "probes.csv is cut");
            for line in text.lines().skip(1) {
                assert_eq!(line.split(',').count(), columns, "probes.csv line {line}");
            }
        } else if name.ends_with(".toml") {
            let text = String::from_utf8(bytes).expect("utf-8");
            cushion::scene::Scene::parse(&text).expect("scene.toml parses");
        }
        checked += 1;
    }
    // The summary says the run was under way, and how far it got: not `completed`, and at
    // least as far as the last frame before the 0.1 s snapshot.
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary"))
            .expect("summary parses");
    assert_eq!(summary["status"], "running", "{summary}");
    let t = summary["simulated_time_s"].as_f64().expect("t");
    assert!(
        t >= 0.09 && summary["steps"].as_u64().expect("steps") > 0,
        "{summary}"
    );
    // Every frame the index lists exists.
    let pvd = std::fs::read_to_string(out.join("frames.pvd")).expect("pvd");
    for file in pvd
        .split("file=\"")
        .skip(1)
        .map(|s| s.split('"').next().expect("f"))
    {
        assert!(out.join(file).is_file(), "{file} listed but missing");
    }
    assert!(
        out.join("probes.csv").is_file(),
        "the probes so far are kept"
    );
    println!("{checked} files complete after SIGKILL");
    assert!(checked >= 5);
}
