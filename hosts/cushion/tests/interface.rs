//! The two-phase interface switches (`numerics.shift_across_phases`, `cross_phase_radius`,
//! `phase_density`) on the smallest reproducer of the hard-cases issue: a 3 cm water step under
//! air collapsing in a closed 0.3 m box (density ratio 1000, viscosity ratio 50, 900 particles).
//! With the defaults it blows up at 0.075 s (air separates from the collapsing face and the gap
//! grows); with the switches it runs its 2 s. What it does not yet hold, printed here and in the
//! issue's note: the water's volume grows (≈ 1.7 % at 2 s) and the air, squeezed by it, reads
//! several kPa above its initial pressure. Also: the gas speed limit (`numerics.gas_speed_limit`)
//! acts on gas particles only and is counted, gas velocity smoothing (`numerics.gas_smoothing`)
//! changes only the gas's velocities, a lone drop (`numerics.droplet_below`) takes
//! the air's pressure and a lone air particle in water (`numerics.bubble_below`) the water's,
//! and a cavity's rim (`[free_surface] regions`) takes the pressure the issue's rules give it.

mod common;
// Only the simulation builder is used here.
#[allow(dead_code)]
mod sim;

use std::path::{Path, PathBuf};

/// The reproducer with the stabilisers and interface switches of the two-phase scenes.
const SWITCHES: [&str; 6] = [
    r#"effects=["gravity","viscosity","second-phase","compressibility","shifting","collision"]"#,
    "numerics.shift_gas=true",
    "walls.guard=0.5",
    "numerics.shift_across_phases=true",
    "numerics.cross_phase_radius=3.1",
    r#"numerics.phase_density="all-phases""#,
];

/// A file of docs/reproducers.
fn reproducer(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../docs/reproducers")
        .join(name)
}

/// A fresh output folder under the test target's scratch space.
fn scratch(name: &str) -> PathBuf {
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&out);
    out
}

/// Run `scene` (a path or a built-in name) with `sets` into a fresh scratch folder `tag`; the
/// run must complete. Returns the folder, the program's standard output and the summary.
fn run_completed(scene: &str, tag: &str, sets: &[&str]) -> (PathBuf, String, serde_json::Value) {
    let out = scratch(tag);
    let (o, summary) = common::run_scene(scene, &out, sets);
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    assert_eq!(summary["status"], "completed", "{text}");
    (out, text, summary)
}

/// The named arrays of the last ParaView frame of a run (ASCII VTK PolyData).
fn last_frame(out: &Path, names: &[&str]) -> Vec<Vec<f64>> {
    frame(out, true, names)
}

/// The named arrays of the first or (`last`) the last frame of a run.
fn frame(out: &Path, last: bool, names: &[&str]) -> Vec<Vec<f64>> {
    let mut frames: Vec<_> = std::fs::read_dir(out.join("frames"))
        .expect("frames")
        .map(|e| e.expect("entry").path())
        .collect();
    frames.sort();
    let path = if last { frames.last() } else { frames.first() };
    let vtp = std::fs::read_to_string(path.expect("a frame")).expect("frame");
    names
        .iter()
        .map(|name| {
            let start = vtp.find(&format!("Name=\"{name}\"")).expect("array");
            let body = &vtp[start..];
            let body = &body[body.find('>').expect("tag") + 1..];
            body[..body.find('<').expect("end")]
                .split_whitespace()
                .map(|v| v.parse().expect("number"))
                .collect()
        })
        .collect()
}

#[test]
fn the_collapsing_step_under_air_runs_with_the_interface_switches() {
    let out = scratch("interface_step");
    let scene = reproducer("two-layer-step.toml");
    let mut sets = SWITCHES.to_vec();
    sets.push("output.frame_every=0");
    let (o, summary) = common::run_scene(scene.to_str().expect("path"), &out, &sets);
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

/// How many particles of phase `wanted` (by a frame's `phase` array) sit elsewhere in the
/// position arrays `a` and `b`, bit for bit.
fn moved_particles(phase: &[f64], a: &[f64], b: &[f64], wanted: f64) -> usize {
    let components = a.len() / phase.len();
    (0..phase.len())
        .filter(|&k| phase[k] == wanted)
        .filter(|&k| {
            let range = k * components..(k + 1) * components;
            a[range.clone()] != b[range]
        })
        .count()
}

/// One step (Δt = 1 ms) of the collapsing step with `sets` and `extra`: the named arrays of
/// the frame after it.
fn one_step(tag: &str, sets: &[&str], extra: Option<&str>, names: &[&str]) -> Vec<Vec<f64>> {
    let scene = reproducer("two-layer-step.toml");
    let mut all = sets.to_vec();
    all.extend([
        r#"time_step={rule="fixed",dt=1e-3}"#,
        "end_time=1e-3",
        "output.frame_every=1e-3",
    ]);
    all.extend(extra);
    let (out, _, _) = run_completed(scene.to_str().expect("path"), tag, &all);
    last_frame(&out, names)
}

/// `numerics.gas_smoothing` changes gas velocities only: one step of the collapsing step (no
/// across-phase shifting, so nothing the gas does reaches the water within the step) with and
/// without it leaves every water particle's velocity and position bit for bit the same, moves
/// the air's, and pulls each air particle toward its neighbours' velocity (the spread of the
/// air's velocities about their mean shrinks: the air starts at rest and is set moving by the
/// step's projection).
#[test]
fn gas_smoothing_changes_only_the_gas_and_evens_it() {
    let sets = [r#"effects=["gravity","viscosity","second-phase","compressibility"]"#];
    let run = |tag: &str, extra: Option<&str>| {
        one_step(tag, &sets, extra, &["velocity", "position", "phase"])
    };
    let plain = run("interface_smoothing_off", None);
    let smoothed = run("interface_smoothing_on", Some("numerics.gas_smoothing=0.5"));
    let phase = &plain[2];
    let components = plain[0].len() / phase.len();
    let (mut changed, mut spread) = (0, [0.0; 2]);
    let mut mean = [[0.0; 3]; 2];
    let air: Vec<usize> = (0..phase.len()).filter(|&k| phase[k] == 1.0).collect();
    for (run, m) in [&plain, &smoothed].iter().zip(mean.iter_mut()) {
        for &k in &air {
            for c in 0..components {
                m[c] += run[0][k * components + c] / air.len() as f64;
            }
        }
    }
    for (k, &ph) in phase.iter().enumerate() {
        let range = k * components..(k + 1) * components;
        if ph == 0.0 {
            assert_eq!(
                plain[0][range.clone()],
                smoothed[0][range.clone()],
                "water {k}"
            );
            assert_eq!(plain[1][range.clone()], smoothed[1][range], "water {k}");
        } else {
            changed += usize::from(plain[0][range.clone()] != smoothed[0][range.clone()]);
            for (s, (run, m)) in spread.iter_mut().zip([&plain, &smoothed].iter().zip(&mean)) {
                *s += range
                    .clone()
                    .map(|i| (run[0][i] - m[i % components]).powi(2))
                    .sum::<f64>();
            }
        }
    }
    let rms = spread.map(|s| (s / air.len() as f64).sqrt());
    println!(
        "gas smoothing 0.5, one step: {changed} of {} air velocities changed, their spread {:.3e} → {:.3e} m/s",
        air.len(),
        rms[0],
        rms[1]
    );
    assert!(changed > air.len() / 2, "{changed} of {}", air.len());
    assert!(rms[1] < rms[0], "{rms:?}");
}

/// `numerics.shift_gas_across_phases` shifts the gas particles as `shift_across_phases` does
/// and the water as without it: one step of the collapsing step with shifting (the gas shifted
/// too) leaves every water particle where it is without across-phase shifting, bit for bit,
/// and moves some air particle; full across-phase shifting moves water particles as well.
#[test]
fn gas_across_phase_shifting_moves_only_the_gas() {
    let sets = [
        r#"effects=["gravity","viscosity","second-phase","compressibility","shifting"]"#,
        "numerics.shift_gas=true",
        "numerics.cross_phase_radius=3.1",
    ];
    let run = |tag: &str, extra: Option<&str>| one_step(tag, &sets, extra, &["position", "phase"]);
    let own = run("interface_shift_own", None);
    let gas = run(
        "interface_shift_gas_across",
        Some("numerics.shift_gas_across_phases=true"),
    );
    let all = run(
        "interface_shift_all_across",
        Some("numerics.shift_across_phases=true"),
    );
    let phase = &own[1];
    let moved = |a: &[f64], b: &[f64], wanted: f64| moved_particles(phase, a, b, wanted);
    let (water_gas, air_gas) = (moved(&own[0], &gas[0], 0.0), moved(&own[0], &gas[0], 1.0));
    let water_all = moved(&own[0], &all[0], 0.0);
    println!(
        "moved against own-phase shifting: gas-only across {water_gas} water, {air_gas} air; across {water_all} water"
    );
    assert_eq!(water_gas, 0, "the water is shifted as without");
    assert!(air_gas > 0, "the air's shift counts the water");
    assert!(
        water_all > 0,
        "full across-phase shifting moves the water too"
    );
}

/// `numerics.gas_shifting_coefficient` sets the gas particles' shift apart from the water's:
/// one step of the collapsing step with shifting (the gas shifted too) and A = 6, with the
/// gas's A at 2, leaves every air particle where A = 2 for all puts it, bit for bit, and every
/// water particle where A = 6 for all does; the water moves differently from A = 2.
#[test]
fn the_gas_shifting_coefficient_sets_only_the_gas_apart() {
    let sets = [
        r#"effects=["gravity","viscosity","second-phase","compressibility","shifting"]"#,
        "numerics.shift_gas=true",
    ];
    let run = |tag: &str, extra: &[&str]| {
        let mut all = sets.to_vec();
        all.extend(extra);
        one_step(tag, &all, None, &["position", "phase"])
    };
    let two = run("interface_gas_a_2", &["numerics.shifting_coefficient=2"]);
    let six = run("interface_gas_a_6", &["numerics.shifting_coefficient=6"]);
    let apart = run(
        "interface_gas_a_6_2",
        &[
            "numerics.shifting_coefficient=6",
            "numerics.gas_shifting_coefficient=2",
        ],
    );
    let phase = &two[1];
    let moved = |a: &[f64], b: &[f64], wanted: f64| moved_particles(phase, a, b, wanted);
    let (air_vs_two, water_vs_six) = (
        moved(&apart[0], &two[0], 1.0),
        moved(&apart[0], &six[0], 0.0),
    );
    let water_vs_two = moved(&apart[0], &two[0], 0.0);
    let air_six_vs_two = moved(&six[0], &two[0], 1.0);
    println!(
        "A = 6, the gas's 2: {air_vs_two} air particles off A = 2's, {water_vs_six} water off A = 6's, {water_vs_two} water off A = 2's; A = 6 for all: {air_six_vs_two} air off A = 2's"
    );
    assert_eq!(air_vs_two, 0, "the air is shifted with A = 2");
    assert_eq!(water_vs_six, 0, "the water is shifted with A = 6");
    assert!(water_vs_two > 0, "A = 6 moves the water otherwise");
    assert!(air_six_vs_two > 0, "A = 6 for all moves the air otherwise");
}

/// `numerics.gas_cross_phase_radius` widens the gas rows' stencils only: one step of the
/// collapsing step (on the lattice) with it at 3.1 and `cross_phase_radius` at its 1.5 leaves
/// air rows fitted on water neighbours beyond 1.5 L0 and no water row on an air neighbour
/// beyond 1.5 L0 (a neighbour out of a fit has zero coefficients).
#[test]
fn the_gas_rows_own_cross_phase_radius_widens_only_theirs() {
    let text = std::fs::read_to_string(reproducer("two-layer-step.toml")).expect("reproducer");
    // Fitted pairs of different phases beyond 1.5 L0 after one step, by the row's phase
    // (water, air).
    let far = |extra: &[&str]| {
        let mut overrides = vec![r#"time_step={rule="fixed",dt=1e-3}"#.to_string()];
        overrides.extend(extra.iter().map(|s| s.to_string()));
        let scene = cushion::scene::Scene::parse_with(&text, &overrides).expect("scene");
        let l0 = scene.spacing;
        let (mut sim, mut plugins) = sim::simulation_2d(&scene);
        sim.step(&mut plugins).expect("one step");
        let (p, gfd) = (sim.particles(), sim.gfd());
        let (points, phase) = (p.position_all(), p.phase_all());
        let mut far = [0; 2];
        for i in 0..p.len() {
            let fitted = gfd.neighbours(i).iter().zip(gfd.gradient_coefficients(i));
            for (&j, g) in fitted {
                let j = j as usize;
                let r = (points[j] - points[i]).norm();
                if phase[j] != phase[i] && g.norm() > 0.0 && r > 1.5 * l0 {
                    far[phase[i].0 as usize] += 1;
                }
            }
        }
        far
    };
    let same = far(&[]);
    let gas = far(&["numerics.gas_cross_phase_radius=3.1"]);
    println!(
        "cross-phase pairs fitted beyond 1.5 L0: water rows {} / {}, air rows {} / {} \
         (the same radius / the gas rows' 3.1)",
        same[0], gas[0], same[1], gas[1]
    );
    assert_eq!(same, [0, 0], "1.5 L0 for every row");
    assert_eq!(gas[0], 0, "the water rows keep the first layer");
    assert!(gas[1] > 0, "the air rows reach the water beyond it");
}

/// `numerics.relaxation_time` sets each step's α to Δt/τ: with τ = 0.1 s, 3 ms of the
/// collapsing step (water and air, mixed source, the gas rows' pull included) at Δt = 1 ms give
/// the fixed α = 0.01's particles bit for bit, and at Δt = 0.5 ms α = 0.005's, not 0.01's.
#[test]
fn the_relaxation_time_sets_alpha_by_the_step() {
    let scene = reproducer("two-layer-step.toml");
    let run = |tag: &str, dt: &str, extra: &str| {
        let sets = [
            r#"effects=["gravity","viscosity","second-phase","compressibility"]"#.to_string(),
            format!(r#"time_step={{rule="fixed",dt={dt}}}"#),
            "end_time=3e-3".to_string(),
            "output.frame_every=3e-3".to_string(),
            extra.to_string(),
        ];
        let sets: Vec<&str> = sets.iter().map(String::as_str).collect();
        let (out, _, _) = run_completed(scene.to_str().expect("path"), tag, &sets);
        last_frame(&out, &["velocity", "position", "pressure"])
    };
    let tau = "numerics.relaxation_time=0.1";
    let (tau_half, fixed_half) = (
        run("interface_tau_half", "5e-4", tau),
        run("interface_alpha_half", "5e-4", "numerics.alpha=0.005"),
    );
    let other = run("interface_alpha_other", "5e-4", "numerics.alpha=0.01");
    assert_eq!(
        tau_half, fixed_half,
        "τ = 0.1 s at Δt = 0.5 ms is α = 0.005"
    );
    assert_ne!(tau_half, other, "and not α = 0.01");
    let (tau_one, fixed_one) = (
        run("interface_tau_one", "1e-3", tau),
        run("interface_alpha_one", "1e-3", "numerics.alpha=0.01"),
    );
    assert_eq!(tau_one, fixed_one, "τ = 0.1 s at Δt = 1 ms is α = 0.01");
    let moved = tau_half[2].iter().filter(|p| p.abs() > 0.0).count();
    println!(
        "relaxation time 0.1 s: the runs at 0.5 ms (α = 0.005) and 1 ms (α = 0.01) match the fixed α bit for bit; {moved} particles with pressure"
    );
}

/// `numerics.gas_speed_limit` slows gas particles only, and the summary counts it: the same
/// reproducer for 0.2 s with a limit (0.4 m/s) below the air's fastest there.
#[test]
fn the_gas_speed_limit_slows_only_the_gas_and_is_counted() {
    let out = scratch("interface_limit");
    let scene = reproducer("two-layer-step.toml");
    let limit = 0.4;
    let mut sets = SWITCHES.to_vec();
    sets.extend([
        "numerics.gas_speed_limit=0.4",
        "end_time=0.2",
        "output.frame_every=0.1",
    ]);
    let (o, summary) = common::run_scene(scene.to_str().expect("path"), &out, &sets);
    let text = String::from_utf8_lossy(&o.stdout);
    assert_eq!(summary["status"], "completed", "{text}");
    let limited = &summary["gas_speed_limited"];
    let count = limited["particle_steps"].as_u64().expect("count");
    println!("gas speed limit {limit} m/s: {limited}");
    assert!(count > 0 && limited["first_at_s"].is_number(), "{text}");
    assert!(text.contains("gas speed limit 0.4 m/s"), "{text}");
    // The energy budget: slowing particles and inelastic collisions only take energy out.
    let budget = &summary["energy_budget"];
    println!("energy budget: {budget}");
    let energy = |k: &str| budget[k].as_f64().expect("energy");
    assert!(energy("speed_limit_j") < 0.0, "{budget}");
    assert!(energy("collisions_j") <= 0.0, "{budget}");
    assert!(
        text.contains("energy budget: kinetic energy by the projection"),
        "{text}"
    );
    // The last frame: every air particle at most at the limit.
    let arrays = last_frame(&out, &["velocity", "phase"]);
    let (velocity, phase) = (&arrays[0], &arrays[1]);
    let components = velocity.len() / phase.len();
    let speed = |k: usize| {
        velocity[k * components..(k + 1) * components]
            .iter()
            .map(|v| v * v)
            .sum::<f64>()
            .sqrt()
    };
    let air = (0..phase.len()).filter(|&k| phase[k] != 0.0);
    let fastest_air = air.map(speed).fold(0.0, f64::max);
    let fastest_water = (0..phase.len())
        .filter(|&k| phase[k] == 0.0)
        .map(speed)
        .fold(0.0, f64::max);
    let largest = summary["largest_speed_m_per_s"].as_f64().expect("speed");
    println!(
        "last frame: fastest air {fastest_air:.4} m/s, fastest water {fastest_water:.4} m/s; \
         fastest particle of the run {largest:.4} m/s"
    );
    assert!(
        fastest_air <= limit * (1.0 + 1e-9),
        "air at {fastest_air} m/s"
    );
    // Some particle outran the limit during the run: a water particle (the water is not
    // limited), since every gas particle ends each step at most at the limit (the wall guard
    // after it only removes velocity toward a wall).
    assert!(largest > limit, "fastest particle {largest} m/s");
}

/// `numerics.droplet_below`: a lone water particle in air (docs/reproducers/drop-in-air.toml)
/// is a droplet, counted every step, and its pressure is the one the air around it gives (its
/// row keeps the Laplacian and drops the source); without it the drop's own divergence sets
/// its pressure apart from the air's.
#[test]
fn a_lone_drop_takes_the_pressure_of_the_air_around_it() {
    let scene = reproducer("drop-in-air.toml");
    let mut gaps = Vec::new();
    for below in [0, 3] {
        let out = scratch(&format!("interface_drop_{below}"));
        let set = format!("numerics.droplet_below={below}");
        let (o, summary) = common::run_scene(
            scene.to_str().expect("path"),
            &out,
            &[&set, "end_time=0.05", "output.frame_every=0.05"],
        );
        let text = String::from_utf8_lossy(&o.stdout);
        assert_eq!(summary["status"], "completed", "{text}");
        let arrays = last_frame(&out, &["pressure", "phase"]);
        let (pressure, phase) = (&arrays[0], &arrays[1]);
        let air: Vec<f64> = (0..phase.len())
            .filter(|&k| phase[k] != 0.0)
            .map(|k| pressure[k])
            .collect();
        let drop = (0..phase.len())
            .find(|&k| phase[k] == 0.0)
            .map(|k| pressure[k])
            .expect("the drop");
        let (lo, hi) = air
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(*p), b.max(*p)));
        println!(
            "droplet_below = {below}: drop {drop:.1} Pa, air {lo:.1}..{hi:.1} Pa, droplets {}",
            summary["droplets"]
        );
        gaps.push(if drop < lo {
            lo - drop
        } else {
            (drop - hi).max(0.0)
        });
        if below > 0 {
            assert_eq!(summary["droplets"]["mean_per_step"].as_f64(), Some(1.0));
        } else {
            assert!(summary.get("droplets").is_none());
        }
    }
    assert!(
        gaps[1] == 0.0,
        "the droplet's pressure outside the air's range by {} Pa",
        gaps[1]
    );
    assert!(
        gaps[0] > 0.0,
        "without the treatment the drop's pressure is its own"
    );
}

/// `numerics.droplet_cluster_below`: a square drop of four water particles in air
/// (docs/reproducers/square-drop-in-air.toml), each with three neighbours of its own phase, is
/// not a droplet by `droplet_below = 3` (none counted, the drop's pressure its own), and is one
/// by its cluster of four: every step four droplets, and their pressures inside the air's range.
#[test]
fn a_cluster_of_four_is_a_droplet_by_its_size() {
    let scene = reproducer("square-drop-in-air.toml");
    let mut gaps = Vec::new();
    for (tag, set) in [
        ("count", "numerics.droplet_below=3"),
        ("cluster", "numerics.droplet_cluster_below=5"),
    ] {
        let (out, _, summary) = run_completed(
            scene.to_str().expect("path"),
            &format!("interface_cluster_{tag}"),
            &[set, "end_time=0.05", "output.frame_every=0.05"],
        );
        let arrays = last_frame(&out, &["pressure", "phase"]);
        let (pressure, phase) = (&arrays[0], &arrays[1]);
        let range = |water: bool| {
            (0..phase.len())
                .filter(|&k| (phase[k] == 0.0) == water)
                .map(|k| pressure[k])
                .fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p), b.max(p)))
        };
        let ((dlo, dhi), (lo, hi)) = (range(true), range(false));
        println!(
            "{set}: drop {dlo:.1}..{dhi:.1} Pa, air {lo:.1}..{hi:.1} Pa, droplets {}",
            summary["droplets"]
        );
        gaps.push((lo - dlo).max(dhi - hi).max(0.0));
        let per_step = summary["droplets"]["mean_per_step"].as_f64();
        let expected = if tag == "cluster" { 4.0 } else { 0.0 };
        assert_eq!(per_step, Some(expected), "{set}");
    }
    assert!(
        gaps[0] > 0.0,
        "by its neighbour count the drop's pressure is its own"
    );
    assert!(
        gaps[1] == 0.0,
        "the cluster's pressures outside the air's range by {} Pa",
        gaps[1]
    );
}

/// `numerics.droplet_one_way`: the lone drop falls through the closed box of air for 0.12 s as
/// it would without air (v = −g t within 1 %), and the air keeps its initial pressure: its mean
/// stays within 1 Pa of its start, where with the drop displacing it (two-way) the mean has
/// risen by more than a kilopascal (the run blows up at 0.154 s).
#[test]
fn a_one_way_drop_falls_freely_and_leaves_the_air_as_it_was() {
    let scene = reproducer("drop-in-air.toml");
    let mut rise = Vec::new();
    for one_way in [false, true] {
        let set = format!("numerics.droplet_one_way={one_way}");
        let (out, _, summary) = run_completed(
            scene.to_str().expect("path"),
            &format!("interface_one_way_{one_way}"),
            &[
                "numerics.droplet_below=3",
                &set,
                "end_time=0.12",
                "output.frame_every=0.12",
            ],
        );
        let probes = std::fs::read_to_string(out.join("probes.csv")).expect("probes");
        let air_mean =
            |line: &str| -> f64 { line.split(',').nth(1).expect("column").parse().expect("Pa") };
        let mut lines = probes.lines().skip(1);
        let first = air_mean(lines.next().expect("first row"));
        let last = air_mean(probes.lines().last().expect("last row"));
        let arrays = last_frame(&out, &["velocity", "phase"]);
        let (velocity, phase) = (&arrays[0], &arrays[1]);
        let k = (0..phase.len())
            .find(|&k| phase[k] == 0.0)
            .expect("the drop");
        let vy = velocity[3 * k + 1];
        let t = summary["simulated_time_s"].as_f64().expect("time");
        println!(
            "one_way = {one_way}: air mean {first:.2} → {last:.2} Pa ({:+.2} Pa) by {t:.3} s, \
             drop vy {vy:.4} m/s against −g t = {:.4}",
            last - first,
            -9.81 * t
        );
        rise.push(last - first);
        if one_way {
            assert!(
                (vy + 9.81 * t).abs() < 0.01 * 9.81 * t,
                "the one-way drop falls at {vy} m/s, not −g t"
            );
        }
    }
    assert!(
        rise[1].abs() < 1.0,
        "one-way: the air moved by {} Pa",
        rise[1]
    );
    assert!(
        rise[0] > 100.0,
        "two-way: the air rose by only {} Pa",
        rise[0]
    );
}

/// The kinetic energy (J per metre of depth, at the initial density) and the closest pair
/// (m) of the last frame of a 2D run at spacing `l0`.
fn energy_and_closest(out: &Path, l0: f64, density: f64) -> (f64, f64) {
    let arrays = last_frame(out, &["velocity", "position"]);
    let (v, x) = (&arrays[0], &arrays[1]);
    let n = v.len() / 3;
    let energy = (0..n)
        .map(|k| 0.5 * density * l0 * l0 * (v[3 * k].powi(2) + v[3 * k + 1].powi(2)))
        .sum();
    let mut closest = f64::MAX;
    for a in 0..n {
        for b in a + 1..n {
            let d = ((x[3 * a] - x[3 * b]).powi(2) + (x[3 * a + 1] - x[3 * b + 1]).powi(2)).sqrt();
            closest = closest.min(d);
        }
    }
    (energy, closest)
}

/// `numerics.closed_gas_volume` on the gas alone in motion (docs/reproducers/air-vortex.toml:
/// a rotating core of air in a closed box of air): without it the air's pressure level drifts
/// up, uniformly (more than 100 Pa by 0.05 s); with it the level stays within 1 Pa of the
/// start, and the particles are where they are without it to within 1e-4 L0 (a uniform shift
/// changes no pressure difference).
#[test]
fn a_closed_gas_volume_holds_the_level_and_moves_nothing() {
    let scene = reproducer("air-vortex.toml");
    let mut runs = Vec::new();
    for closed in [false, true] {
        let set = format!("numerics.closed_gas_volume={closed}");
        let (out, _, summary) = run_completed(
            scene.to_str().expect("path"),
            &format!("interface_closed_{closed}"),
            &[&set, "end_time=0.05", "output.frame_every=0.05"],
        );
        let arrays = last_frame(&out, &["pressure", "position"]);
        let mean = arrays[0].iter().sum::<f64>() / arrays[0].len() as f64;
        println!(
            "closed_gas_volume = {closed}: mean gauge pressure {mean:.2} Pa at 0.05 s, shifts {}",
            summary["gas_level_shift"]
        );
        if closed {
            assert!(summary["gas_level_shift"]["total_pa"].as_f64().is_some());
        } else {
            assert!(summary.get("gas_level_shift").is_none());
        }
        runs.push((mean, arrays[1].clone()));
    }
    assert!(
        runs[0].0 > 100.0,
        "the open level rose by only {} Pa",
        runs[0].0
    );
    assert!(runs[1].0.abs() < 1.0, "the held level is {} Pa", runs[1].0);
    let moved = runs[0]
        .1
        .iter()
        .zip(&runs[1].1)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    println!("largest position difference {:.2e} L0", moved / 0.02);
    assert!(
        moved < 1e-4 * 0.02,
        "the shift moved a particle by {moved} m"
    );
}

/// The gas alone in motion stays stable with gas shifting (issue 8's stability criteria): the
/// rotating core of docs/reproducers/air-vortex.toml at L0 = 0.01 m (400 particles) for 0.3 s
/// keeps its kinetic energy below the initial and no pair closer than 0.5 L0 (without shifting
/// the pairs close to 0.22 L0 and the run blows up at 0.167 s, see the scene's header).
#[test]
fn the_gas_in_motion_keeps_its_spacing_and_energy_with_gas_shifting() {
    let scene = reproducer("air-vortex.toml");
    let l0 = 0.01;
    let (out, _, _) = run_completed(
        scene.to_str().expect("path"),
        "interface_vortex_shifting",
        &[
            "spacing=0.01",
            r#"effects=["viscosity","compressibility","shifting"]"#,
            "numerics.shift_gas=true",
            "output.frame_every=0.3",
        ],
    );
    // The initial energy from the first frame's velocities (the core's solid rotation).
    let first: f64 = frame(&out, false, &["velocity"])[0]
        .chunks(3)
        .map(|c| 0.5 * 1.204 * l0 * l0 * (c[0] * c[0] + c[1] * c[1]))
        .sum();
    let (energy, closest) = energy_and_closest(&out, l0, 1.204);
    println!(
        "kinetic energy {energy:.3e} J/m of {first:.3e} at the start ({:.3}), closest pair {:.2} L0",
        energy / first,
        closest / l0
    );
    assert!(
        energy > 0.0 && energy < first,
        "energy {energy} against {first}"
    );
    assert!(closest > 0.5 * l0, "closest pair {} L0", closest / l0);
}

/// `numerics.interface_fraction` with every cross-phase neighbour in the stencils
/// (`cross_phase_radius = 3.1`, as the 2P dam break has it): water under air at rest
/// (the built-in two-layer-box, 0.15 m of water, L0 = 0.01 m) stays at rest with the bottom at
/// its hydrostatic pressure within 0.5 %. With the paper's mean ρ̄ a pair two spacings apart
/// across the interface reads a third of its pressure difference's share of the path, the air
/// drifts (+715 Pa in 0.5 s) and the bottom with it (+49 %).
#[test]
fn the_segment_density_keeps_water_under_air_at_rest() {
    let hydrostatic = 1000.0 * 9.81 * 0.15 + 1.204 * 9.81 * 0.15;
    let mut bottoms = Vec::new();
    for fraction in [false, true] {
        let set = format!("numerics.interface_fraction={fraction}");
        let (_, _, summary) = run_completed(
            "two-layer-box",
            &format!("interface_fraction_{fraction}"),
            &[
                "numerics.cross_phase_radius=3.1",
                &set,
                "end_time=0.5",
                "output.frame_every=0.5",
            ],
        );
        let bottom = summary["probes_last"]["bottom"]
            .as_f64()
            .expect("bottom probe");
        let speed = summary["largest_speed_m_per_s"].as_f64().expect("speed");
        println!(
            "interface_fraction = {fraction}: bottom {bottom:.1} Pa against {hydrostatic:.1} \
             ({:+.2} %), largest speed {speed:.2e} m/s",
            100.0 * (bottom / hydrostatic - 1.0)
        );
        bottoms.push((bottom, speed));
    }
    let (bottom, speed) = bottoms[1];
    assert!(
        (bottom / hydrostatic - 1.0).abs() < 0.005,
        "bottom {bottom} Pa against {hydrostatic}"
    );
    assert!(speed < 1e-3, "water under air moved at {speed} m/s");
    assert!(
        bottoms[0].0 > 1.1 * hydrostatic,
        "the mean ρ̄ kept the bottom at {} Pa",
        bottoms[0].0
    );
}

/// The `energy` probe (built into the dam-break scenes): at the start it is the column's
/// potential energy, ρ g W H²/2 = 2 118.96 J/m for the 1.2 × 0.6 m column (the lattice's midpoint
/// sum is exact for a linear integrand); its value at 0.3 s is the kinetic plus potential
/// energy of the last frame's particles; and the collapse has gained less than 10 % of the
/// start (the discrete projection adds 38.5 J/m, 1.8 %, by 0.3 s at L0 = 0.04).
#[test]
fn the_energy_probe_reads_the_columns_potential_and_kinetic_energy() {
    let l0 = 0.04;
    let (out, _, _) = run_completed(
        "dam-break-1p",
        "interface_energy",
        &["spacing=0.04", "end_time=0.3", "output.frame_every=0.3"],
    );
    let probes = std::fs::read_to_string(out.join("probes.csv")).expect("probes");
    let header: Vec<&str> = probes.lines().next().expect("header").split(',').collect();
    let k = header
        .iter()
        .position(|h| *h == "water energy (J/m)")
        .expect("the energy column");
    let value = |line: &str| -> f64 {
        line.split(',')
            .nth(k)
            .expect("column")
            .parse()
            .expect("J/m")
    };
    let first = value(probes.lines().nth(1).expect("first row"));
    let last = value(probes.lines().last().expect("last row"));
    let start = 1000.0 * 9.81 * 1.2 * 0.6 * 0.6 / 2.0;
    let arrays = last_frame(&out, &["velocity", "position"]);
    let (v, x) = (&arrays[0], &arrays[1]);
    let m = 1000.0 * l0 * l0;
    let frame: f64 = (0..v.len() / 3)
        .map(|i| 0.5 * m * (v[3 * i].powi(2) + v[3 * i + 1].powi(2)) + m * 9.81 * x[3 * i + 1])
        .sum();
    println!(
        "water energy: {first:.2} J/m after the first step (column {start:.2}), {last:.2} J/m at \
         0.3 s (from the last frame {frame:.2})"
    );
    assert!(
        (first / start - 1.0).abs() < 1e-3,
        "{first} against {start}"
    );
    assert!((last / frame - 1.0).abs() < 1e-9, "{last} against {frame}");
    assert!(last < first + 0.1 * start, "{last} against {first}");
}

/// The energy budget's shifting and constraint terms (`shifting_j`, `constraints_j`): in the 1P
/// dam break at L0 = 0.04 to 0.3 s shifting pushes the floor row toward the floor (potential
/// energy out) and the wall guard, at 0.5 L0 where that row sits, lifts it back (potential
/// energy in); with the guard at 0.3 L0, below the row, the guard has next to nothing to do;
/// without the `shifting` effect shifting changes nothing (exactly 0).
#[test]
fn the_energy_budget_counts_what_shifting_and_the_wall_guard_move() {
    let budget = |tag: &str, extra: &[&str]| {
        let mut sets = vec!["spacing=0.04", "end_time=0.3", "output.frame_every=0"];
        sets.extend(extra);
        let (_, text, summary) = run_completed("dam-break-1p", tag, &sets);
        assert!(text.contains("potential energy by shifting"), "{text}");
        let b = &summary["energy_budget"];
        println!("{tag}: {b}");
        let e = |k: &str| b[k].as_f64().expect("energy");
        (e("shifting_j"), e("constraints_j"))
    };
    let (shifting, guard) = budget("interface_budget", &[]);
    assert!(shifting < -10.0, "shifting {shifting} J/m");
    assert!(guard > 10.0, "guard {guard} J/m");
    let (_, low_guard) = budget("interface_budget_low", &["walls.guard=0.3"]);
    assert!(
        low_guard.abs() < 0.1 * guard,
        "guard at 0.3 L0: {low_guard} J/m"
    );
    let (unshifted, _) = budget(
        "interface_budget_off",
        &[r#"effects=["gravity","viscosity","free-surface","collision","no-tension"]"#],
    );
    assert_eq!(unshifted, 0.0);
}

/// The pressures of a frame's surface particles (a cavity's rim) and the air's mean (Pa); the
/// first frame after the start, or the last.
fn cavity_rim(out: &Path, last: bool) -> (Vec<f64>, f64) {
    let arrays = frame(out, last, &["pressure", "free_surface", "phase"]);
    let (p, fs, phase) = (&arrays[0], &arrays[1], &arrays[2]);
    let air: Vec<f64> = (0..p.len())
        .filter(|&k| phase[k] != 0.0)
        .map(|k| p[k])
        .collect();
    let mean_air = air.iter().sum::<f64>() / air.len() as f64;
    let rim: Vec<f64> = (0..p.len())
        .filter(|&k| fs[k] != 0.0)
        .map(|k| p[k])
        .collect();
    (rim, mean_air)
}

/// `[free_surface] regions` with the air above atmospheric: the same hole in sealed water, the
/// air's reference state 10 kPa above atmospheric (the reproducer's raised by 20 kPa), so that
/// in the first steps the air rises to ≈ +300 Pa (the hole's closing then expands it below
/// atmospheric). While the air is above atmospheric the cavity's rim is held at atmospheric, not
/// at the air's mean: a void inside the water held above the water round it is pushed open (the
/// sloshing tank's pocket at +10 … +17 kPa inflated a void from the channel's lips until the run
/// blew up). The hole closes by 0.1 s.
#[test]
fn a_cavity_under_air_above_atmospheric_is_held_at_atmospheric_and_closes() {
    let scene = reproducer("sealed-cavity.toml");
    let scene = scene.to_str().expect("path");
    let gas = "phases.1.gas={ index = 1.4, reference_pressure = 111325.0 }";
    let sets = ["end_time=0.005", "output.frame_every=0.005", gas];
    let (out, _, summary) = run_completed(scene, "interface_cavity_above_p", &sets);
    let (rim_p, mean_air) = cavity_rim(&out, true);
    println!(
        "cavity rim at 0.005 s: {} particles at {rim_p:?} Pa, air {mean_air:.0} Pa",
        rim_p.len()
    );
    assert!(
        !rim_p.is_empty() && mean_air > 100.0,
        "{rim_p:?}, air {mean_air}"
    );
    assert!(rim_p.iter().all(|p| *p == 0.0), "{rim_p:?}");
    // The summary counts those rows and the jump from the air's mean down to them.
    let counted = &summary["cavity_rim"];
    println!("summary: {counted}");
    assert!(
        counted["particle_steps"].as_u64() >= Some(rim_p.len() as u64),
        "{counted}"
    );
    let gap = counted["largest_gap_pa"].as_f64().expect("gap");
    assert!(gap > 100.0, "{counted}");
    let sets = ["end_time=0.1", "output.frame_every=0.1", gas];
    let (out, _, _) = run_completed(scene, "interface_cavity_above", &sets);
    let (closed, _) = cavity_rim(&out, true);
    println!("rim particles at 0.1 s: {}", closed.len());
    assert!(closed.is_empty(), "the cavity is still open: {closed:?}");
}

/// `[free_surface] regions` with the air above atmospheric and a gap of one row between the water
/// and the air (the reproducer's water 1 cm lower): the water's top row is on the surface, faces
/// the air, and takes the air's pressure around it (the last step's; at 0.005 s 270 Pa under
/// air at 312 Pa), while the hole's rim, facing only water, stays at atmospheric. Held at
/// atmospheric, such a rim at the sealed sloshing tank's interface made a step of the pocket's
/// +1.3 … +4.7 kPa across one spacing and drew the air into the water.
#[test]
fn a_rim_facing_the_air_takes_the_airs_pressure() {
    let scene = reproducer("sealed-cavity.toml");
    let gas = "phases.1.gas={ index = 1.4, reference_pressure = 111325.0 }";
    let sets = [
        "end_time=0.005",
        "output.frame_every=0.005",
        gas,
        "fluid.3.max=[0.2,0.14]",
    ];
    let (out, _, _) = run_completed(scene.to_str().expect("path"), "interface_rim_gap", &sets);
    let arrays = last_frame(&out, &["pressure", "free_surface", "position"]);
    let (p, fs, x) = (&arrays[0], &arrays[1], &arrays[2]);
    let air = cavity_rim(&out, true).1;
    let rim = |top: bool| -> Vec<f64> {
        (0..p.len())
            .filter(|&k| fs[k] != 0.0 && (x[3 * k + 1] > 0.12) == top)
            .map(|k| p[k])
            .collect()
    };
    let (facing_air, hole) = (rim(true), rim(false));
    println!(
        "air {air:.1} Pa; top rim {} particles at {:.1}..{:.1} Pa; hole rim {} at {hole:?}",
        facing_air.len(),
        facing_air.iter().copied().fold(f64::MAX, f64::min),
        facing_air.iter().copied().fold(f64::MIN, f64::max),
        hole.len()
    );
    assert!(air > 100.0, "air {air} Pa");
    assert_eq!(
        facing_air.len(),
        20,
        "the top row (20 particles) is the rim"
    );
    for q in &facing_air {
        assert!((q / air - 1.0).abs() < 0.15, "rim {q} Pa, air {air} Pa");
    }
    assert_eq!(hole.len(), 16);
    assert!(hole.iter().all(|q| *q == 0.0), "{hole:?}");
}

/// `[free_surface] regions`: a hole in sealed water under air 10 kPa below atmospheric
/// (docs/reproducers/sealed-cavity.toml). With the atmosphere outside the box the hole's rim
/// bounds a cavity and takes the air's mean pressure (within 5 % at 0.04 s), and the hole
/// closes by 0.1 s; with the atmosphere everywhere the rim is held at 0 gauge and the hole grows.
#[test]
fn a_cavity_in_sealed_water_takes_the_airs_pressure_and_closes() {
    let scene = reproducer("sealed-cavity.toml");
    let scene = scene.to_str().expect("path");
    // The first frame after the start: the pressure the rim takes.
    let sets = ["end_time=0.04", "output.frame_every=0.04"];
    let (out, _, _) = run_completed(scene, "interface_cavity_p", &sets);
    let (rim_p, mean_air) = cavity_rim(&out, true);
    println!(
        "cavity rim at 0.04 s: {} particles at {rim_p:?} Pa, air {mean_air:.0} Pa",
        rim_p.len()
    );
    assert!(
        !rim_p.is_empty() && mean_air < -5e3,
        "{rim_p:?}, air {mean_air}"
    );
    for p in &rim_p {
        assert!(
            (p / mean_air - 1.0).abs() < 0.05,
            "rim {p} Pa, air {mean_air} Pa"
        );
    }
    let sets = ["end_time=0.1", "output.frame_every=0.1"];
    let (out, _, _) = run_completed(scene, "interface_cavity", &sets);
    let (start, _) = cavity_rim(&out, false);
    let (closed, _) = cavity_rim(&out, true);
    let open_sets = [
        "end_time=0.1",
        "output.frame_every=0.1",
        "free_surface={regions=[]}",
    ];
    let (out, _, _) = run_completed(scene, "interface_cavity_open", &open_sets);
    let (open, open_air) = cavity_rim(&out, true);
    println!(
        "rim particles at 0.1 s: {} as a cavity, {} at atmospheric pressure (air {open_air:.0} Pa)",
        closed.len(),
        open.len()
    );
    assert!(start.is_empty(), "no rim before the first step: {start:?}");
    assert!(closed.is_empty(), "the cavity is still open: {closed:?}");
    assert!(
        open.len() > 16,
        "the atmospheric hole did not grow: {}",
        open.len()
    );
    assert!(open.iter().all(|p| *p == 0.0), "{open:?}");
}

/// `numerics.bubble_below`: one air particle in still water (docs/reproducers/bubble-in-water.toml)
/// is a bubble, counted every step: it stays where it is at the water's hydrostatic pressure
/// (ρ g h to its depth under the top row, within 1 %) and the water stays at rest for 0.5 s.
/// As a gas particle (the rule off) it rises and the run blows up.
#[test]
fn a_bubble_moves_with_the_water_at_the_waters_pressure() {
    let scene = reproducer("bubble-in-water.toml");
    let scene = scene.to_str().expect("path");
    let (out, _, summary) =
        run_completed(scene, "interface_bubble_3", &["numerics.bubble_below=3"]);
    assert_eq!(summary["bubbles"]["mean_per_step"].as_f64(), Some(1.0));
    let arrays = last_frame(&out, &["pressure", "phase", "velocity", "position"]);
    let (pressure, phase, velocity, points) = (&arrays[0], &arrays[1], &arrays[2], &arrays[3]);
    let k = phase.iter().position(|&ph| ph != 0.0).expect("the bubble");
    let (x, y) = (points[3 * k], points[3 * k + 1]);
    // The top row of water at 0.145 m, the bubble set at 0.055 m.
    let hydrostatic = 1000.0 * 9.81 * (0.145 - y);
    let fastest = (0..phase.len())
        .map(|j| velocity[3 * j].hypot(velocity[3 * j + 1]))
        .fold(0.0, f64::max);
    println!(
        "bubble at ({x:.4}, {y:.4}) m: {:.1} Pa against ρ g h = {hydrostatic:.1} Pa; fastest {fastest:.2e} m/s",
        pressure[k]
    );
    assert!(
        (x - 0.105).abs() < 1e-3 && (y - 0.055).abs() < 1e-3,
        "the bubble moved"
    );
    assert!(
        (pressure[k] - hydrostatic).abs() < 0.01 * hydrostatic,
        "bubble pressure {} Pa against {hydrostatic} Pa",
        pressure[k]
    );
    assert!(fastest < 1e-3, "the water moves at {fastest} m/s");
    let off = scratch("interface_bubble_0");
    let (_, summary) = common::run_scene(scene, &off, &["numerics.bubble_below=0"]);
    println!("without the rule: {}", summary["status"]);
    assert_eq!(summary["status"], "failed", "the gas particle in water ran");
}

/// `numerics.bubble_after`: the same air particle in water becomes a bubble only once the rule
/// has held for it that long. With 0.02 s, the steps before 0.02 s count no bubble and every
/// step after it one; the summary's mean is that share of the steps.
#[test]
fn a_bubble_waits_for_bubble_after() {
    let scene = reproducer("bubble-in-water.toml");
    let scene = scene.to_str().expect("path");
    let sets = [
        "numerics.bubble_below=3",
        "numerics.bubble_after=0.02",
        "end_time=0.1",
    ];
    let (out, _, summary) = run_completed(scene, "interface_bubble_after", &sets);
    let steps = summary["steps"].as_f64().expect("steps");
    let mean = summary["bubbles"]["mean_per_step"].as_f64().expect("mean");
    // Each step marks at its start time; the probes' rows are at the ends of the steps.
    let probes = std::fs::read_to_string(out.join("probes.csv")).expect("probes");
    let ends: Vec<f64> = probes
        .lines()
        .skip(1)
        .filter_map(|l| l.split(',').next()?.parse().ok())
        .collect();
    let mut start = 0.0;
    let mut waited = 0;
    for &t in &ends {
        // The kernel's rule: held for 0.02 s up to 1e-9 of the time in rounding.
        waited += usize::from(start < 0.02 - 1e-9 * start);
        start = t;
    }
    let expected = (steps - waited as f64) / steps;
    println!(
        "{steps} steps, {waited} of them before 0.02 s: {mean} bubbles a step (expected {expected})"
    );
    assert!(waited > 0 && (waited as f64) < steps, "{waited} of {steps}");
    assert!((mean - expected).abs() < 1e-9, "{mean} against {expected}");
}

/// `numerics.bubble_off_walls`: the air particle on the floor of
/// docs/reproducers/bubble-on-floor.toml is a bubble every step by `bubble_below` alone and
/// never with the wall rule on; the air particle in the middle of bubble-in-water.toml, 5.5
/// spacings from the floor, is a bubble every step either way.
#[test]
fn a_gas_particle_on_a_wall_is_not_a_bubble() {
    let floor = reproducer("bubble-on-floor.toml");
    let middle = reproducer("bubble-in-water.toml");
    for (scene, off_walls, expected) in [
        (&floor, false, 1.0),
        (&floor, true, 0.0),
        (&middle, true, 1.0),
    ] {
        let name = scene.file_stem().expect("name").to_string_lossy();
        let tag = format!("interface_off_walls_{name}_{off_walls}");
        let walls = format!("numerics.bubble_off_walls={off_walls}");
        let sets = ["numerics.bubble_below=3", &walls, "end_time=0.02"];
        let (_, _, summary) = run_completed(scene.to_str().expect("path"), &tag, &sets);
        let mean = summary["bubbles"]["mean_per_step"].as_f64().expect("mean");
        println!("{name}, off walls {off_walls}: {mean} bubbles a step");
        assert_eq!(mean, expected, "{name}, off walls {off_walls}");
    }
}

/// `numerics.bubble_divergence`: in docs/reproducers/bubbly-mixture.toml (32 air particles
/// dispersed in still water, `bubble_cluster_below = 6`, 0.5 s) a bubble's row with the
/// Laplacian alone lets the projection add energy to the water (the water opens round the
/// bubbles and the level rises); with the liquid's divergence source in the bubbles' rows the
/// projection only removes energy, as an exact one does, and the water's energy grows less.
#[test]
fn a_bubbles_divergence_row_keeps_the_projection_from_adding_energy() {
    let scene = reproducer("bubbly-mixture.toml");
    let scene = scene.to_str().expect("path");
    let mut results = Vec::new();
    for on in [false, true] {
        let flag = format!("numerics.bubble_divergence={on}");
        let sets = [
            "numerics.bubble_cluster_below=6",
            &flag,
            "output.frame_every=1",
        ];
        let (out, _, summary) = run_completed(scene, &format!("interface_bubbly_{on}"), &sets);
        let projection = summary["energy_budget"]["projection_liquid_j"]
            .as_f64()
            .expect("projection");
        let probes = std::fs::read_to_string(out.join("probes.csv")).expect("probes");
        let energy: Vec<f64> = probes
            .lines()
            .skip(1)
            .filter_map(|l| l.split(',').nth(2)?.parse().ok())
            .collect();
        let gain = energy.last().expect("rows") - energy.first().expect("rows");
        println!(
            "bubble_divergence {on}: the projection {projection:+.3} J/m, the water's energy {gain:+.3} J/m over 0.5 s"
        );
        results.push((projection, gain));
    }
    let ((off_projection, off_gain), (on_projection, on_gain)) = (results[0], results[1]);
    assert!(off_projection > 0.0, "{off_projection}");
    assert!(on_projection < 0.0, "{on_projection}");
    assert!(on_gain < off_gain, "{on_gain} against {off_gain}");
}

/// Particle shifting holds disordered water to its volume: in docs/reproducers/sheared-water.toml
/// (water alone, its bottom rows sheared at ±0.1 m/s, 0.5 s) the level rises and the projection
/// adds energy; with `shifting_coefficient` 6 in place of 2 the level rises less and the
/// projection adds less (measured: 0.81 against 0.45 cm, +2.26 against +0.42 J/m).
#[test]
fn shifting_holds_sheared_water_to_its_volume() {
    let scene = reproducer("sheared-water.toml");
    let scene = scene.to_str().expect("path");
    let mut results = Vec::new();
    for a in [2, 6] {
        let coefficient = format!("numerics.shifting_coefficient={a}");
        let tag = format!("interface_sheared_{a}");
        let (out, _, summary) = run_completed(scene, &tag, &[&coefficient]);
        let projection = summary["energy_budget"]["projection_liquid_j"]
            .as_f64()
            .expect("projection");
        // The level: the mean height of the top 5 % of the particles.
        let level = |last: bool| {
            let position = &frame(&out, last, &["position"])[0];
            let mut y: Vec<f64> = position.chunks(3).map(|p| p[1]).collect();
            y.sort_by(f64::total_cmp);
            let top = &y[y.len() - y.len() / 20..];
            top.iter().sum::<f64>() / top.len() as f64
        };
        let rise = level(true) - level(false);
        println!("A = {a}: the level rises {rise:.4} m, the projection {projection:+.3} J/m");
        results.push((rise, projection));
    }
    let ((rise2, projection2), (rise6, projection6)) = (results[0], results[1]);
    assert!(rise2 > 0.0 && rise6 < rise2, "{rise6} against {rise2}");
    assert!(
        projection6 < projection2,
        "{projection6} against {projection2}"
    );
}
