//! `cushion bench-effects`: what each optional effect costs. The same built-in scene is run
//! with one effect switched on or off at a time; the table gives the median ms per step over
//! repeated runs and the per-stage times, so an effect that is off shows 0 ms in its stage.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::scene::{Effect, Scene};
use crate::{Failure, builtin, output, run};

/// Arguments of `bench-effects`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Runs per variant (the median is reported).
    #[arg(long, default_value_t = 3)]
    repeats: usize,
    /// Simulated time of each run (s).
    #[arg(long, default_value_t = 0.2)]
    time: f64,
    /// Output folder (default `out/bench-effects`).
    #[arg(long)]
    out: Option<PathBuf>,
}

type Edit = fn(&mut Scene);

fn without(s: &mut Scene, e: Effect) {
    s.effects.retain(|x| *x != e);
}

/// (built-in scene, variant, edit). Compressibility has no off variant: a sealed tank full of
/// incompressible fluids has no pressure level (its PPE is singular), and the gas rows of the
/// PPE differ from the water rows only in their diagonal and source, so they add no stage.
const VARIANTS: &[(&str, &str, Edit)] = &[
    (
        "two-layer-box",
        "as the scene (2P, compressible air)",
        |_| {},
    ),
    ("two-layer-box", "viscosity off", |s| {
        without(s, Effect::Viscosity)
    }),
    ("two-layer-box", "free-surface detection on", |s| {
        s.effects.push(Effect::FreeSurface)
    }),
    (
        "two-layer-box",
        "second phase off (water only, free surface)",
        |s| {
            without(s, Effect::SecondPhase);
            without(s, Effect::Compressibility);
            s.effects.push(Effect::FreeSurface);
            let water = s.phases[0].name.clone();
            s.fluid.retain(|r| r.phase == water);
            s.phases.truncate(1);
            s.probes.retain(|p| p.phase().is_none_or(|ph| ph == water));
            s.validation.clear();
        },
    ),
    (
        "two-layer-box",
        "own-phase clusters on (numerics.*_cluster_below = 5)",
        |s| {
            s.numerics.droplet_cluster_below = Some(5);
            s.numerics.bubble_cluster_below = Some(5);
        },
    ),
    (
        "two-layer-box",
        "gas smoothing 0.5 (numerics.gas_smoothing)",
        |s| s.numerics.gas_smoothing = Some(0.5),
    ),
    (
        "two-layer-box",
        "own-phase divergence, renormalised, with gas smoothing 0.5 (which it needs)",
        |s| {
            s.numerics.gas_smoothing = Some(0.5);
            s.numerics.phase_divergence = Some(true);
            s.numerics.phase_divergence_renormalised = Some(true);
        },
    ),
    // The interface set's switches (sloshing-air, dam-break-2p), one at a time.
    (
        "two-layer-box",
        "particle shifting on, the gas's too, across phases (numerics.shift_gas, shift_across_phases)",
        |s| {
            s.effects.push(Effect::Shifting);
            s.numerics.shift_gas = Some(true);
            s.numerics.shift_across_phases = Some(true);
        },
    ),
    (
        "two-layer-box",
        "density filter (numerics.density_filter)",
        |s| s.numerics.density_filter = Some(true),
    ),
    (
        "two-layer-box",
        "M-matrix guard (numerics.m_matrix_guard)",
        |s| s.numerics.m_matrix_guard = Some(true),
    ),
    (
        "two-layer-box",
        "gas rows reaching the water, 3.1 L0 (numerics.gas_cross_phase_radius)",
        |s| s.numerics.gas_cross_phase_radius = Some(3.1),
    ),
    ("injection-2d", "as the scene (moving wall)", |_| {}),
    ("injection-2d", "moving walls off", |s| {
        without(s, Effect::MovingWalls);
        s.walls.motions.clear();
    }),
];

/// One variant's result.
struct Row {
    scene: &'static str,
    variant: &'static str,
    particles: usize,
    steps: u64,
    ms: Vec<f64>,
    /// Per-stage ms per step of the median run.
    stages: Vec<(String, f64)>,
}

fn read_summary(out: &Path) -> Result<serde_json::Value, Failure> {
    let text = std::fs::read_to_string(out.join("summary.json"))
        .map_err(|e| Failure::run(format!("cannot read the run's summary: {e}")))?;
    serde_json::from_str(&text).map_err(|e| Failure::run(format!("bad summary: {e}")))
}

fn ms_of(v: &serde_json::Value) -> f64 {
    v["ms_per_step"].as_f64().unwrap_or(f64::NAN)
}

/// Run `scene` `repeats` times quietly into `prefix-K` folders; their summaries, fastest first.
fn repeated(
    scene: &Scene,
    origin: &str,
    prefix: &Path,
    repeats: usize,
    what: &str,
) -> Result<Vec<serde_json::Value>, Failure> {
    let mut runs = Vec::new();
    for k in 0..repeats {
        let dir = PathBuf::from(format!("{}-{k}", prefix.display()));
        let opts = run::RunOptions {
            quiet: true,
            ..run::RunOptions::default()
        };
        let outcome = run::run_with(scene, origin, &dir, &opts)?;
        if outcome != run::Outcome::Completed {
            return Err(Failure::run(format!(
                "{what} did not complete: {outcome:?}"
            )));
        }
        runs.push(read_summary(&dir)?);
    }
    runs.sort_by(|a, b| ms_of(a).total_cmp(&ms_of(b)));
    Ok(runs)
}

/// Run every variant, print the table, write `effects.csv` and `effects.md`.
pub fn run(args: &Args) -> Result<(), Failure> {
    if args.repeats == 0 {
        return Err(Failure::input("--repeats must be at least 1"));
    }
    if !(args.time.is_finite() && args.time > 0.0) {
        return Err(Failure::input(format!(
            "--time {} must be a simulated time > 0 s",
            args.time
        )));
    }
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| crate::default_out("bench-effects"));
    output::ensure_dir(&out)?;
    let mut rows = Vec::new();
    for &(name, variant, edit) in VARIANTS {
        let b = builtin::get(name).ok_or_else(|| Failure::run(format!("no built-in {name}")))?;
        let mut scene = builtin::parse(b, &[]).map_err(|e| Failure::run(e.to_string()))?;
        edit(&mut scene);
        scene.end_time = args.time;
        scene.output.frame_every = Some(0.0);
        scene.output.snapshots.clear();
        scene.validation.clear();
        let problems = scene.validate();
        if !problems.is_empty() {
            return Err(Failure::run(format!(
                "variant `{variant}` of {name} is not a valid scene: {}",
                problems
                    .iter()
                    .map(|p| p.to_string())
                    .collect::<Vec<_>>()
                    .join("; ")
            )));
        }
        eprintln!("{name}: {variant} …");
        let runs = repeated(
            &scene,
            name,
            &out.join(format!("runs/{name}-{}", rows.len())),
            args.repeats,
            &format!("variant `{variant}` of {name}"),
        )?;
        let median = &runs[runs.len() / 2];
        let stages = median["stages"]
            .as_array()
            .map(|a| {
                a.iter()
                    .map(|s| {
                        (
                            s["stage"].as_str().unwrap_or("?").to_string(),
                            s["ms_per_step"].as_f64().unwrap_or(f64::NAN),
                        )
                    })
                    .collect()
            })
            .unwrap_or_default();
        rows.push(Row {
            scene: name,
            variant,
            particles: median["particles_total"].as_u64().unwrap_or(0) as usize,
            steps: median["steps"].as_u64().unwrap_or(0),
            ms: runs.iter().map(ms_of).collect(),
            stages,
        });
    }

    let stage_names: Vec<String> = rows
        .first()
        .map(|r| r.stages.iter().map(|s| s.0.clone()).collect())
        .unwrap_or_default();
    let mut md = String::new();
    let _ = writeln!(
        md,
        "| scene | variant | particles | steps | ms/step (median of {}) | min–max | µs per particle-step | {} |",
        args.repeats,
        stage_names.join(" | ")
    );
    let _ = writeln!(md, "|{}", "---|".repeat(7 + stage_names.len()));
    // The variants' names have commas in them: the csv writer quotes them.
    let mut csv = csv::Writer::from_writer(Vec::new());
    let mut header: Vec<String> = [
        "scene",
        "variant",
        "particles",
        "steps",
        "ms_per_step_median",
        "ms_per_step_min",
        "ms_per_step_max",
    ]
    .map(String::from)
    .to_vec();
    header.extend(
        stage_names
            .iter()
            .map(|s| format!("{}_ms", s.replace([' ', '+'], "_"))),
    );
    let csv_failure = |e: csv::Error| Failure::run(format!("effects.csv: {e}"));
    csv.write_record(&header).map_err(csv_failure)?;
    for r in &rows {
        let median = r.ms[r.ms.len() / 2];
        let (lo, hi) = (r.ms[0], r.ms[r.ms.len() - 1]);
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {:.3} | {:.3}–{:.3} | {:.2} | {} |",
            r.scene,
            r.variant,
            r.particles,
            r.steps,
            median,
            lo,
            hi,
            1e3 * median / r.particles.max(1) as f64,
            r.stages
                .iter()
                .map(|s| format!("{:.3}", s.1))
                .collect::<Vec<_>>()
                .join(" | ")
        );
        let mut record = vec![
            r.scene.to_string(),
            r.variant.to_string(),
            r.particles.to_string(),
            r.steps.to_string(),
            format!("{median:.4}"),
            format!("{lo:.4}"),
            format!("{hi:.4}"),
        ];
        record.extend(r.stages.iter().map(|s| format!("{:.4}", s.1)));
        csv.write_record(&record).map_err(csv_failure)?;
    }
    print!("{md}");
    let csv = csv
        .into_inner()
        .map_err(|e| Failure::run(format!("effects.csv: {e}")))?;
    output::write_atomic(&out.join("effects.csv"), &csv)?;
    output::write_atomic(&out.join("effects.md"), md.as_bytes())?;
    println!("written: {} (effects.csv, effects.md)", out.display());
    Ok(())
}

/// Arguments of `bench-scaling`.
#[derive(Debug, clap::Args)]
pub struct ScalingArgs {
    /// The scene (a built-in or a file), run at each spacing.
    #[arg(default_value = "dam-break-2p")]
    scene: String,
    /// Spacings L0 (m), comma-separated, coarse to fine (each run's peak memory is the
    /// process's, so they run from the smallest to the largest).
    #[arg(long, value_delimiter = ',', default_value = "0.02,0.01,0.005")]
    spacings: Vec<f64>,
    /// Steps per run (after the first, which sets the lattice up and is not counted).
    #[arg(long, default_value_t = 20)]
    steps: u64,
    /// Runs per spacing (the median is reported).
    #[arg(long, default_value_t = 3)]
    repeats: usize,
    /// Override a field of the scene, as `run --set` (e.g. `solver.kind="faer-lu"`).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Output folder (default `out/bench-scaling`).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Run the scene at each spacing for a few steps; print ms per step, its growth exponent
/// against N, the stage shares and the peak resident bytes per particle.
pub fn scaling(args: &ScalingArgs) -> Result<(), Failure> {
    if args.repeats == 0 || args.steps == 0 {
        return Err(Failure::input("--repeats and --steps must be at least 1"));
    }
    if let Some(h) = args.spacings.iter().find(|h| !(h.is_finite() && **h > 0.0)) {
        return Err(Failure::input(format!(
            "--spacings: {h} is not a spacing > 0 m"
        )));
    }
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| crate::default_out("bench-scaling"));
    output::ensure_dir(&out)?;
    let base = match builtin::get(&args.scene) {
        Some(b) => builtin::parse(b, &args.set),
        None => std::fs::read_to_string(&args.scene)
            .map_err(|e| Failure::input(format!("cannot read {}: {e}", args.scene)))
            .and_then(|t| {
                Scene::parse_with(&t, &args.set).map_err(|e| Failure::input(e.to_string()))
            })
            .map(Ok)?,
    }
    .map_err(|e| Failure::input(e.to_string()))?;
    let mut spacings = args.spacings.clone();
    spacings.sort_by(|a, b| b.total_cmp(a));
    struct Point {
        spacing: f64,
        particles: usize,
        ms: f64,
        stages: String,
        peak: Option<u64>,
    }
    let mut points: Vec<Point> = Vec::new();
    for &h in &spacings {
        let mut scene = base.clone();
        scene.spacing = h;
        scene.output.frame_every = Some(0.0);
        scene.output.snapshots.clear();
        scene.validation.clear();
        scene.time_step = crate::scene::TimeStepRule::Fixed { dt: 1e-4 };
        scene.end_time = 1e-4 * (args.steps + 1) as f64;
        let problems = scene.validate();
        if !problems.is_empty() {
            return Err(Failure::input(format!(
                "{} at L0 = {h} m: {}",
                args.scene,
                problems
                    .iter()
                    .map(|p| p.to_string())
                    .collect::<Vec<_>>()
                    .join("; ")
            )));
        }
        eprintln!("{} at L0 = {h} m …", args.scene);
        let runs = repeated(
            &scene,
            &args.scene,
            &out.join(format!("runs/{h}")),
            args.repeats,
            &format!("{} at L0 = {h} m", args.scene),
        )?;
        let m = &runs[runs.len() / 2];
        let stages = m["stages"]
            .as_array()
            .map(|a| {
                a.iter()
                    .filter(|s| s["share"].as_f64().unwrap_or(0.0) >= 0.05)
                    .map(|s| {
                        format!(
                            "{} {:.0} %",
                            s["stage"].as_str().unwrap_or("?"),
                            100.0 * s["share"].as_f64().unwrap_or(0.0)
                        )
                    })
                    .collect::<Vec<_>>()
                    .join(", ")
            })
            .unwrap_or_default();
        points.push(Point {
            spacing: h,
            particles: m["particles_total"].as_u64().unwrap_or(0) as usize,
            ms: ms_of(m),
            stages,
            peak: crate::memory::resident().map(|r| r.peak),
        });
    }
    let mut md = String::new();
    let _ = writeln!(
        md,
        "| L0 (m) | particles | ms/step (median of {}, {} steps) | exponent vs previous | peak RSS (MiB) | bytes per particle | stages ≥ 5 % |",
        args.repeats, args.steps
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|");
    let mut csv = String::from(
        "spacing_m,particles,ms_per_step,exponent,peak_rss_bytes,bytes_per_particle\n",
    );
    for (k, p) in points.iter().enumerate() {
        let exponent = (k > 0).then(|| {
            let q = &points[k - 1];
            (p.ms / q.ms).ln() / (p.particles as f64 / q.particles as f64).ln()
        });
        let per = p.peak.map(|b| b as f64 / p.particles.max(1) as f64);
        let _ = writeln!(
            md,
            "| {} | {} | {:.2} | {} | {} | {} | {} |",
            p.spacing,
            p.particles,
            p.ms,
            exponent.map_or("–".into(), |e| format!("{e:.3}")),
            p.peak
                .map_or("–".into(), |b| format!("{:.1}", b as f64 / 1048576.0)),
            per.map_or("–".into(), |b| format!("{b:.0}")),
            p.stages
        );
        let _ = writeln!(
            csv,
            "{},{},{:.4},{},{},{}",
            p.spacing,
            p.particles,
            p.ms,
            exponent.map_or(String::new(), |e| format!("{e:.4}")),
            p.peak.map_or(String::new(), |b| b.to_string()),
            per.map_or(String::new(), |b| format!("{b:.1}"))
        );
    }
    print!("{md}");
    output::write_atomic(&out.join("scaling.csv"), csv.as_bytes())?;
    output::write_atomic(&out.join("scaling.md"), md.as_bytes())?;
    println!("written: {} (scaling.csv, scaling.md)", out.display());
    Ok(())
}
