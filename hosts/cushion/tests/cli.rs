//! The `cushion` program end to end: built-in scenes check, short runs write every output with
//! the right columns, bad scenes are explained with exit code 2, a failing run exits 1 and keeps
//! its outputs, Ctrl-C stops cleanly.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn cushion(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cushion"))
        .args(args)
        .output()
        .expect("cushion runs")
}

/// `cushion run SCENE --out OUT --set S…` for each of `sets`.
fn run_scene(scene: &str, out: &Path, sets: &[&str]) -> Output {
    let out = out.to_str().expect("path");
    let mut args = vec!["run", scene, "--out", out];
    for s in sets {
        args.extend(["--set", s]);
    }
    cushion(&args)
}

fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("scratch folder");
    d
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

const NAMES: [&str; 12] = [
    "dam-break-2p",
    "dam-break-1p",
    "hydrostatic",
    "two-layer-box",
    "air-tube",
    "injection-1d",
    "injection-2d",
    "water-column",
    "sloshing-vented",
    "sloshing-air",
    "sloshing-air-n1.2",
    "sloshing-air-n1.0",
];

#[test]
fn no_argument_prints_help() {
    let o = cushion(&[]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("Usage"), "{}", text(&o));
}

#[test]
fn every_built_in_scene_is_listed_and_passes_check() {
    let list = text(&cushion(&["scenes"]));
    for name in NAMES {
        assert!(list.contains(name), "{name} missing from `cushion scenes`");
        let o = cushion(&["check", name]);
        assert!(o.status.success(), "{name}: {}", text(&o));
        assert!(text(&o).contains("OK"), "{}", text(&o));
    }
}

fn summary(dir: &Path) -> serde_json::Value {
    let s = std::fs::read_to_string(dir.join("summary.json")).expect("summary.json");
    serde_json::from_str(&s).expect("summary.json is JSON")
}

/// Check the probe CSV: header `t` then the named columns, one row per step, all numbers.
fn check_probes(dir: &Path, columns: &[&str], steps: u64) {
    let csv = std::fs::read_to_string(dir.join("probes.csv")).expect("probes.csv");
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    assert_eq!(header[0], "t");
    assert_eq!(&header[1..], columns);
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len() as u64, steps, "one row per step");
    for r in &rows {
        let v: Vec<f64> = r.split(',').map(|x| x.parse().expect("a number")).collect();
        assert_eq!(v.len(), columns.len() + 1);
    }
}

/// Every frame the `.pvd` lists exists and holds every particle and field.
fn check_frames(dir: &Path, particles: u64) -> usize {
    let pvd = std::fs::read_to_string(dir.join("frames.pvd")).expect("frames.pvd");
    let files: Vec<&str> = pvd
        .split("file=\"")
        .skip(1)
        .map(|s| s.split('"').next().expect("file name"))
        .collect();
    assert!(!files.is_empty());
    for f in &files {
        let vtp = std::fs::read_to_string(dir.join(f)).expect("frame file");
        assert!(
            vtp.contains(&format!("NumberOfPoints=\"{particles}\"")),
            "{f}"
        );
        for name in ["pressure", "velocity", "phase", "free_surface"] {
            assert!(vtp.contains(&format!("Name=\"{name}\"")), "{f}: {name}");
        }
        assert!(vtp.trim_end().ends_with("</VTKFile>"), "{f} is complete");
    }
    files.len()
}

#[test]
fn frames_start_at_frames_from() {
    let dir = scratch("frames_from");
    let o = run_scene(
        "two-layer-box",
        &dir,
        &[
            "end_time=0.05",
            "output.frame_every=0.01",
            "output.frames_from=0.03",
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(
        check_frames(&dir, 600),
        3,
        "frames at 0.03, 0.04, 0.05 s only"
    );
    let pvd = std::fs::read_to_string(dir.join("frames.pvd")).expect("frames.pvd");
    let first: f64 = pvd
        .split("timestep=\"")
        .nth(1)
        .and_then(|s| s.split('"').next())
        .expect("a timestep")
        .parse()
        .expect("a number");
    assert!((0.03..0.031).contains(&first), "first frame at {first} s");
    // Frames from after the end: none, and the summary does not send the user to them.
    let none = dir.join("none");
    let o = run_scene(
        "two-layer-box",
        &none,
        &["end_time=0.02", "output.frames_from=0.5"],
    );
    assert!(o.status.success(), "{}", text(&o));
    assert!(!none.join("frames.pvd").exists());
    assert!(!text(&o).contains("ParaView"), "{}", text(&o));
    let o = run_scene(
        "two-layer-box",
        &dir.join("bad"),
        &["output.frames_from=-1"],
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("output.frames_from"), "{}", text(&o));
}

#[test]
fn short_2d_run_writes_every_output() {
    let dir = scratch("run_two_layer");
    let o = run_scene(
        "two-layer-box",
        &dir,
        &[
            "end_time=0.05",
            "output.frame_every=0.01",
            "output.snapshots=[0.05]",
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    let s = summary(&dir);
    assert_eq!(s["status"], "completed");
    assert_eq!(s["particles"]["water"], 300);
    assert_eq!(s["particles"]["air"], 300);
    let steps = s["steps"].as_u64().expect("steps");
    assert!(steps >= 50);
    assert!(s["stages"].as_array().expect("stages").len() >= 8);
    assert!(s["ms_per_step"].as_f64().expect("ms") > 0.0);
    check_probes(&dir, &["bottom (Pa)", "air mean (Pa absolute)"], steps);
    let frames = check_frames(&dir, 600);
    assert_eq!(frames as u64, s["frames"].as_u64().expect("frames"));
    assert!(frames >= 6, "frames at 0, 0.01, …, 0.05 s");
    for png in ["probes_pressure.png", "snapshot_t0.050s.png"] {
        let b = std::fs::read(dir.join(png)).expect(png);
        assert_eq!(&b[1..4], b"PNG", "{png}");
    }
    // The bottom probe reads the hydrostatic pressure of 0.15 m of water.
    let last = s["probes_last"]["bottom"].as_f64().expect("bottom");
    assert!((last / (1000.0 * 9.81 * 0.15) - 1.0).abs() < 0.05, "{last}");
    // No partial files are left behind.
    let partial = std::fs::read_dir(&dir)
        .expect("dir")
        .filter_map(Result::ok)
        .any(|e| e.file_name().to_string_lossy().contains(".partial"));
    assert!(!partial);
}

/// The summary counts the particles the wall guard put back: at 0.5 L0 the first lattice row
/// sits on the guard's line (every step puts some back), at 0.3 L0 none comes that close in a
/// box at rest; without a guard there is no count.
#[test]
fn the_wall_guard_is_counted() {
    let mut counts = Vec::new();
    for guard in ["0.5", "0.3"] {
        let dir = scratch(&format!("guard_{guard}"));
        let o = run_scene(
            "two-layer-box",
            &dir,
            &[
                "end_time=0.02",
                "output.frame_every=0",
                &format!("walls.guard={guard}"),
            ],
        );
        assert!(o.status.success(), "{}", text(&o));
        assert!(
            text(&o).contains(&format!("wall guard {guard} L0:")),
            "{}",
            text(&o)
        );
        let s = summary(&dir);
        let g = &s["wall_guard"];
        assert_eq!(g["gap_l0"].as_f64(), guard.parse().ok(), "{s}");
        let (moved, steps) = (g["particle_steps"].as_u64(), g["steps"].as_u64());
        let (moved, steps) = (moved.expect("particle_steps"), steps.expect("steps"));
        assert!(
            steps <= s["steps"].as_u64().expect("steps") && moved >= steps,
            "{s}"
        );
        counts.push((moved, steps));
    }
    assert!(counts[0].1 > 0, "0.5 L0 holds the first row: {counts:?}");
    assert_eq!(
        counts[1],
        (0, 0),
        "nothing within 0.3 L0 at rest: {counts:?}"
    );
    let dir = scratch("guard_none");
    let o = run_scene(
        "two-layer-box",
        &dir,
        &["end_time=0.005", "output.frame_every=0"],
    );
    assert!(o.status.success(), "{}", text(&o));
    assert!(summary(&dir).get("wall_guard").is_none());
}

#[test]
fn short_1d_run_writes_every_output() {
    let dir = scratch("run_air_tube");
    let o = run_scene(
        "air-tube",
        &dir,
        &["end_time=0.005", "output.snapshots=[0.005]"],
    );
    assert!(o.status.success(), "{}", text(&o));
    let s = summary(&dir);
    assert_eq!(s["status"], "completed");
    assert_eq!(s["steps"], 200);
    check_probes(
        &dir,
        &["x = 5 m (Pa)", "x = 10 m (Pa)", "x = 20 m (Pa)"],
        200,
    );
    check_frames(&dir, 1250);
}

#[test]
fn show_draws_the_layout() {
    let dir = scratch("show");
    let o = cushion(&["show", "dam-break-2p", "--out", dir.to_str().expect("path")]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        text(&o).contains("2430 particles (water 450, air 1980)"),
        "{}",
        text(&o)
    );
    let b = std::fs::read(dir.join("layout.png")).expect("layout.png");
    assert_eq!(&b[1..4], b"PNG");
}

/// A scene file with `edit` applied to the two-layer box.
fn bad_scene(dir: &Path, name: &str, edit: impl Fn(String) -> String) -> PathBuf {
    let base = include_str!("../scenes/two-layer-box.toml").to_string();
    let edited = edit(base.clone());
    assert_ne!(edited, base, "{name}: the edit applies");
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, edited).expect("write scene");
    path
}

#[test]
fn bad_scenes_are_explained_with_exit_code_2() {
    let dir = scratch("bad");
    let cases: Vec<(&str, PathBuf, &[&str])> = vec![
        (
            "unknown field",
            bad_scene(&dir, "unknown", |s| {
                s.replace("end_time = 1.0", "end_time = 1.0\nend_tim = 2.0")
            }),
            &["unknown field", "end_tim"],
        ),
        (
            "negative L0",
            bad_scene(&dir, "spacing", |s| {
                s.replace("spacing = 0.01", "spacing = -0.01")
            }),
            &["spacing = -0.01", "> 0"],
        ),
        (
            "overlapping regions",
            bad_scene(&dir, "overlap", |s| {
                s.replace("min = [0.0, 0.15]", "min = [0.0, 0.1]")
            }),
            &["fluid[1]", "overlaps fluid[0]"],
        ),
        (
            "probe outside",
            bad_scene(&dir, "probe", |s| {
                s.replace("point = [0.1, 0.0]", "point = [0.5, 0.0]")
            }),
            &["probes[0].point = [0.5, 0]", "outside"],
        ),
        (
            "n ≤ 0",
            bad_scene(&dir, "index", |s| {
                s.replace("gas = { index = 1.4 }", "gas = { index = -1.0 }")
            }),
            &["phases[1].gas.index = -1", "polytropic index"],
        ),
        (
            "end before start",
            bad_scene(&dir, "end", |s| {
                s.replace("end_time = 1.0", "end_time = -0.5")
            }),
            &["end_time = -0.5", "after the start"],
        ),
        (
            "wrong type",
            bad_scene(&dir, "type", |s| {
                s.replace("spacing = 0.01", "spacing = \"fine\"")
            }),
            &["invalid type", "spacing"],
        ),
        (
            "effect missing",
            bad_scene(&dir, "effects", |s| s.replace(", \"compressibility\"", "")),
            &["effects", "compressibility"],
        ),
        (
            "walls not closing a tank that needs closing",
            bad_scene(&dir, "lid", |s| {
                s.replace(
                    "max = [0.2, 0.3] }]",
                    "max = [0.2, 0.3], open_top = true }]",
                )
            }),
            &["walls = open near", "phase \"air\"", "can leave the tank"],
        ),
        (
            "malformed TOML",
            bad_scene(&dir, "syntax", |s| s.replace("[walls]", "[walls")),
            &["(file)"],
        ),
    ];
    for (what, path, needles) in cases {
        let o = cushion(&["check", path.to_str().expect("path")]);
        let t = text(&o);
        assert_eq!(o.status.code(), Some(2), "{what}: {t}");
        for n in needles {
            assert!(t.contains(n), "{what}: `{n}` not in: {t}");
        }
        // `run` refuses the same scene before writing anything.
        let out = dir.join(format!(
            "out_{}",
            path.file_stem().unwrap().to_string_lossy()
        ));
        let o = run_scene(path.to_str().expect("path"), &out, &[]);
        assert_eq!(o.status.code(), Some(2), "{what}: {}", text(&o));
        assert!(!out.exists(), "{what}: nothing written");
    }
    let o = cushion(&["check", "no-such-scene"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("dam-break-1p"), "lists the built-ins");
    let o = cushion(&["check", "two-layer-box", "--set", "walls.boxes.3.min=[0,0]"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("past the array"), "{}", text(&o));
}

#[test]
fn a_failing_run_exits_1_and_keeps_its_outputs() {
    let dir = scratch("fail");
    // A blow-up guard far below the injection speed: the first step fails.
    let o = run_scene("injection-1d", &dir, &["numerics.max_speed=0.01"]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("above max_speed"), "{}", text(&o));
    let s = summary(&dir);
    assert_eq!(s["status"], "failed");
    assert!(s["error"].as_str().expect("error").contains("max_speed"));
    let pvd = std::fs::read_to_string(dir.join("frames.pvd")).expect("pvd");
    assert!(pvd.contains("_failed.vtp"), "{pvd}");
    check_frames(&dir, 120);
}

#[test]
fn ctrl_c_stops_cleanly_and_keeps_outputs() {
    interrupted_by("INT");
}

/// `kill` (SIGTERM) and a closed terminal (SIGHUP) stop a run as Ctrl-C does.
#[test]
fn sigterm_and_sighup_stop_cleanly_and_keep_outputs() {
    interrupted_by("TERM");
    interrupted_by("HUP");
}

fn interrupted_by(signal: &str) {
    let dir = scratch(&format!("interrupt_{signal}"));
    let child = Command::new(env!("CARGO_BIN_EXE_cushion"))
        .args([
            "run",
            "dam-break-1p",
            "--out",
            dir.to_str().expect("path"),
            "--set",
            "output.snapshots=[]",
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn");
    // Wait until the run is stepping (its first frame is written), then interrupt it.
    let t0 = std::time::Instant::now();
    while !dir.join("frames.pvd").exists() && t0.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    std::thread::sleep(std::time::Duration::from_millis(500));
    let killed = Command::new("kill")
        .args([&format!("-{signal}"), &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(killed.success());
    let o = child.wait_with_output().expect("wait");
    assert_eq!(o.status.code(), Some(130), "SIG{signal}: {}", text(&o));
    let s = summary(&dir);
    assert_eq!(s["status"], "interrupted", "SIG{signal}");
    let steps = s["steps"].as_u64().expect("steps");
    assert!(steps > 0 && s["simulated_time_s"].as_f64().expect("t") < 2.5);
    check_probes(&dir, &["P1 (Pa)", "front (m)", "water energy (J/m)"], steps);
    check_frames(&dir, 1800);
}

#[test]
fn validation_metrics_reach_the_summary() {
    let dir = scratch("validation");
    let o = cushion(&["run", "injection-1d", "--out", dir.to_str().expect("path")]);
    assert!(o.status.success(), "{}", text(&o));
    let s = summary(&dir);
    let checks = s["validation"].as_array().expect("validation");
    assert_eq!(checks.len(), 4);
    for c in &checks[..3] {
        // The water-injection tolerance of the two-phase issue: mean air pressure within 1 %.
        let e = c["relative_error"].as_f64().expect("reached");
        println!("{}: {:+.3} %", c["metric"], 100.0 * e);
        assert!(e.abs() <= 0.01, "{c}");
        assert!(c["value"].as_f64().is_some() && c["reference"].as_f64().is_some());
    }
    // A metric the run does not reach is null, not a made-up number.
    let dir = scratch("validation_short");
    let o = run_scene(
        "injection-1d",
        &dir,
        &["end_time=0.5", "output.snapshots=[]"],
    );
    assert!(o.status.success(), "{}", text(&o));
    let s = summary(&dir);
    assert!(s["validation"][2]["value"].is_null());
    assert!(text(&o).contains("not reached"));
}

#[test]
fn table_motion_from_a_csv_file_drives_the_tank_frame() {
    let dir = scratch("samples");
    // A sampled sinusoid for the table, and the vented connected container driven by it.
    let mut csv = String::from("t,x\n");
    for k in 0..=400 {
        let t = k as f64 * 0.005;
        csv.push_str(&format!("{t},{}\n", 0.01 * (3.68 * t).sin()));
    }
    std::fs::write(dir.join("table.csv"), csv).expect("write csv");
    let base = include_str!("../scenes/sloshing-vented.toml");
    let scene = base.replace(
        "law = { kind = \"ramped-sinusoid\", amplitude = 0.0412, omega = 3.6807, ramp = 5.0 }",
        "law = { kind = \"samples\", file = \"table.csv\" }",
    );
    assert_ne!(scene, base);
    std::fs::write(dir.join("scene.toml"), &scene).expect("write scene");
    let path = dir.join("scene.toml");
    let out = dir.join("out");
    let o = run_scene(
        path.to_str().expect("path"),
        &out,
        &["end_time=0.003", "spacing=0.01"],
    );
    assert!(o.status.success(), "{}", text(&o));
    let s = summary(&out);
    assert_eq!(s["status"], "completed");
    assert!(
        s["effects"]
            .as_array()
            .expect("effects")
            .iter()
            .any(|e| e == "frame-acceleration")
    );
    // A broken time series is refused with the field named.
    std::fs::write(dir.join("table.csv"), "t,x\n0,0\n0,1\n").expect("write csv");
    let o = cushion(&["check", path.to_str().expect("path")]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("frame.law.file"), "{}", text(&o));
    assert!(text(&o).contains("increase strictly"), "{}", text(&o));
}

#[test]
fn a_sweep_reports_error_cost_and_order() {
    let dir = scratch("sweep");
    let o = cushion(&[
        "sweep",
        "injection",
        "--spacings",
        "0.02,0.01,0.005",
        "--tolerances",
        "1e-8",
        "--out",
        dir.to_str().expect("path"),
    ]);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(0), "{t}");
    let csv = std::fs::read_to_string(dir.join("sweep.csv")).expect("sweep.csv");
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some(
            "case,spacing_m,tolerance,particles,steps,wall_s,ms_per_step,value,reference,error,order,failure"
        )
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 3);
    let particles: Vec<usize> = rows.iter().map(|r| r[3].parse().expect("count")).collect();
    assert_eq!(particles, [30, 60, 120]);
    let errors: Vec<f64> = rows.iter().map(|r| r[9].parse().expect("error")).collect();
    assert!(
        errors.windows(2).all(|w| w[1] < w[0]),
        "the density error falls as L0 halves: {errors:?}"
    );
    // The observed order of the finest pair, from the errors themselves.
    let order: f64 = rows[2][10].parse().expect("order");
    assert!(
        (order - (errors[1] / errors[2]).log2()).abs() < 1e-3,
        "{order}"
    );
    for png in ["sweep_error_time.png", "sweep_error_particles.png"] {
        let b = std::fs::read(dir.join(png)).expect(png);
        assert_eq!(&b[1..4], b"PNG");
    }
    let o = cushion(&["sweep", "injection", "--spacings=-0.01,0.005"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("--spacings: -0.01"), "{}", text(&o));
}

#[test]
fn the_effects_bench_shows_an_effect_that_is_off_at_zero() {
    let dir = scratch("bench");
    let o = cushion(&[
        "bench-effects",
        "--repeats",
        "1",
        "--time",
        "0.01",
        "--out",
        dir.to_str().expect("path"),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let csv = std::fs::read_to_string(dir.join("effects.csv")).expect("effects.csv");
    let mut reader = ::csv::Reader::from_reader(csv.as_bytes());
    let header = reader.headers().expect("header").clone();
    let column = |name: &str| header.iter().position(|h| h == name).expect(name);
    let (fs, pred) = (column("free_surface_ms"), column("predictor_ms"));
    let rows: Vec<::csv::StringRecord> = reader.records().map(|r| r.expect("row")).collect();
    // Every row has every column: a variant's name with commas in it is quoted, not split.
    assert!(rows.iter().all(|r| r.len() == header.len()), "{csv}");
    assert!(
        rows.iter().any(|r| r[1].contains(',')),
        "a variant with a comma in its name: {csv}"
    );
    let row = |variant: &str| {
        rows.iter()
            .find(|r| r[1].starts_with(variant))
            .unwrap_or_else(|| panic!("{variant} in {csv}"))
    };
    let ms = |r: &::csv::StringRecord, k: usize| r[k].parse::<f64>().expect("ms");
    // The closed two-layer box has no free surface: its detection stage is not run, what is
    // left is the stage clock's own reading (well under a microsecond); on, it is tens of µs.
    let off = ms(row("as the scene (2P"), fs);
    let on = ms(row("free-surface detection on"), fs);
    assert!(off < 1e-3, "free surface off: {off} ms/step");
    assert!(on > 50.0 * off.max(1e-4), "on {on} ms/step, off {off}");
    // With viscosity off the predictor is gravity alone: the row is there and timed. How much
    // cheaper it is, is the bench's table to show (1.25 against 0.0035 ms/step here): a single
    // repeat of ten steps on a shared machine is no measure of it (a stall in one step of the
    // variant failed a 0.5 ratio under load).
    let viscous_off = ms(row("viscosity off"), pred);
    assert!(
        viscous_off.is_finite() && viscous_off >= 0.0,
        "{viscous_off}"
    );
}

#[test]
fn an_entrapped_air_pocket_is_found_and_measured() {
    let dir = scratch("pocket");
    // Air sealed under a water layer, 0.2 × 0.04 m (32 particles), below the main air body.
    let scene = include_str!("../scenes/two-layer-box.toml")
        .replace(
            "[[fluid]]\nphase = \"water\"\nmin = [0.0, 0.0]\nmax = [0.2, 0.15]",
            "[[fluid]]\nphase = \"water\"\nmin = [0.0, 0.0]\nmax = [0.2, 0.1]\n\n\
             [[fluid]]\nphase = \"air\"\nmin = [0.0, 0.1]\nmax = [0.2, 0.14]\n\n\
             [[fluid]]\nphase = \"water\"\nmin = [0.0, 0.14]\nmax = [0.2, 0.15]",
        )
        .replace("end_time = 1.0", "end_time = 0.002")
        + "\n[[probes]]\nkind = \"entrapped-air\"\nname = \"pocket p\"\nphase = \"air\"\nquantity = \"pressure\"\n\
           \n[[probes]]\nkind = \"entrapped-air\"\nname = \"pocket V\"\nphase = \"air\"\nquantity = \"volume\"\n\
           \n[[probes]]\nkind = \"entrapped-air\"\nname = \"pocket kV\"\nphase = \"air\"\nquantity = \"kernel-volume\"\n\
           \n[[probes]]\nkind = \"pocket-pressure\"\nname = \"box\"\nphase = \"air\"\nmin = [0.0, 0.1]\nmax = [0.2, 0.14]\n";
    let path = dir.join("pocket.toml");
    std::fs::write(&path, scene).expect("scene");
    let out = dir.join("out");
    let o = run_scene(path.to_str().expect("path"), &out, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let csv = std::fs::read_to_string(out.join("probes.csv")).expect("probes");
    let header: Vec<&str> = csv.lines().next().expect("header").split(',').collect();
    let last: Vec<f64> = csv
        .lines()
        .last()
        .expect("row")
        .split(',')
        .map(|v| v.parse().expect("number"))
        .collect();
    let col = |name: &str| header.iter().position(|h| h.starts_with(name)).expect(name);
    let (p, v, boxed) = (
        last[col("pocket p")],
        last[col("pocket V")],
        last[col("box")],
    );
    // Found without being told where: the same particles as the box around it (the sealed gas
    // starts at p₀ and is compressed as the water above settles: not yet hydrostatic).
    assert!(
        p != 0.0 && (p - boxed).abs() < 1e-9 * boxed.abs(),
        "pocket {p} Pa, box {boxed} Pa"
    );
    assert!((v / 0.008 - 1.0).abs() < 1e-3, "pocket volume {v} m²");
    assert!(header[col("pocket V")].ends_with("(m²)"), "{header:?}");
    // From the spacing: the lattice the pocket starts on, 0.002 s in (masses by Eq. 7 make
    // every particle's kernel sum ρ₀ at the start).
    let kv = last[col("pocket kV")];
    println!("pocket volume {v:.6e} m² by the pressure, {kv:.6e} m² by the spacing");
    assert!(
        (kv / 0.008 - 1.0).abs() < 1e-3,
        "pocket kernel volume {kv} m²"
    );
    assert!(header[col("pocket kV")].ends_with("(m²)"), "{header:?}");
}

#[test]
fn compare_overlays_a_probe_of_several_runs() {
    let dir = scratch("compare");
    for (name, l0) in [("coarse", "0.04"), ("fine", "0.02")] {
        let o = run_scene(
            "hydrostatic",
            &dir.join(name),
            &[&format!("spacing={l0}"), "end_time=0.05"],
        );
        assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    }
    let png = dir.join("bottom.png");
    let o = cushion(&[
        "compare",
        dir.join("coarse").to_str().expect("p"),
        dir.join("fine").to_str().expect("p"),
        "--probe",
        "bottom",
        "--out",
        png.to_str().expect("p"),
    ]);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(0), "{t}");
    assert!(
        t.contains("coarse: hydrostatic L0 = 0.04 m: largest bottom"),
        "{t}"
    );
    // The finer run's difference from the first, over the time both cover.
    assert!(
        t.contains("fine: hydrostatic L0 = 0.02 m: against the first run, bottom over 0.0"),
        "{t}"
    );
    assert!(t.contains("RMS difference"), "{t}");
    assert_eq!(&std::fs::read(&png).expect("png")[1..4], b"PNG");
    // The fine run alone, with a probe and more arguments.
    let fine = dir.join("fine");
    let fine = fine.to_str().expect("p");
    let png = png.to_str().expect("p");
    let compare_fine = |probe: &str, more: &[&str]| {
        let mut args = vec!["compare", fine, "--probe", probe];
        args.extend_from_slice(more);
        cushion(&args)
    };
    let refused = |o: &Output, message: &str| {
        assert_eq!(o.status.code(), Some(2), "{}", text(o));
        assert!(text(o).contains(message), "{}", text(o));
    };
    refused(
        &compare_fine("P9", &[]),
        "no probe `P9` (columns: bottom (Pa)",
    );
    // The running mean: plotted and reported, and a bad window is named.
    let o = compare_fine("bottom", &["--mean", "0.01", "--out", png]);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(0), "{t}");
    assert!(t.contains("largest bottom (0.01 s running mean)"), "{t}");
    refused(
        &compare_fine("bottom", &["--mean=0"]),
        "--mean 0: the window must be",
    );
    // The strongest oscillation in a band, and a bad band named.
    let o = compare_fine("bottom", &["--band", "3,100", "--out", png]);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(0), "{t}");
    assert!(
        t.contains("strongest oscillation of bottom in 3–100 Hz: "),
        "{t}"
    );
    refused(
        &compare_fine("bottom", &["--band", "5,1"]),
        "--band 5,1: the band must be",
    );
}
