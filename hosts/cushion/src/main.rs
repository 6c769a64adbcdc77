//! `cushion`: the desktop runner of Cushion.
//!
//! It wraps the kernel and the boundary plugins and holds no physics of its own. Commands:
//!
//! - `cushion run <scene file | built-in> [--out DIR] [--set key=value ...]`: run a scene,
//!   writing `probes.csv`, ParaView frames (`frames.pvd`), PNG plots and `summary.json`;
//! - `cushion scenes`: the built-in scenes;
//! - `cushion check <scene>`: validate a scene without running it;
//! - `cushion show <scene>`: particle counts and a PNG of the initial layout;
//! - `cushion laplacian-study`: paper §4.1 / Figure 3, the accuracy of the CPM, MPS and ISPH
//!   Laplacians on irregular particles;
//! - `cushion sweep <case>`: what accuracy costs: a validation case at halving spacings and
//!   solver tolerances, error beside wall time and particles, observed order (CSV, PNG);
//! - `cushion bench-effects`: ms per step with each optional effect on and off;
//! - `cushion bench-scaling [scene]`: ms per step and bytes per particle against N;
//! - `cushion compare RUN… --probe NAME`: a probe's history from several runs on one plot.
//!
//! Exit codes: 0 success, 1 a run that failed (solver, blow-up, I/O), 2 bad input (scene,
//! arguments), 130 interrupted by Ctrl-C, SIGTERM or SIGHUP (outputs written so far are kept, the
//! summary says `interrupted`; a run killed outright leaves a summary saying `running`).

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::Ordering;

use clap::{Parser, Subcommand};

use cushion::scene::Scene;
use cushion::{Failure, STOP, bench, build, builtin, compare, output, run, study, sweep};

/// Cushion: water–air flows with compressible air pockets (2P-CPM).
#[derive(Debug, Parser)]
#[command(version, about, arg_required_else_help = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, clap::Args)]
struct SceneArgs {
    /// A scene file (TOML) or the name of a built-in scene (`cushion scenes`).
    scene: String,
    /// Override a scene field before validation, e.g. `--set spacing=0.01`,
    /// `--set time_step.max_dt=5e-4`, `--set probes.0.point=[3.22,0.2]` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run a scene: probes, ParaView frames, plots and a summary in the output folder.
    Run {
        #[command(flatten)]
        scene: SceneArgs,
        /// Output folder (default `out/<scene name>`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Publish the run live over iceoryx2 shared memory under this stream name (services
        /// `NAME/frames` and `NAME/probes`; see the cushion-stream crate). The run never waits
        /// for a subscriber.
        #[arg(long, value_name = "NAME")]
        publish: Option<String>,
        /// With --publish: a particle frame every K steps (probes every step).
        #[arg(long, value_name = "K", default_value_t = 1)]
        publish_every: u64,
        /// Write a restartable `checkpoint.json` (atomically) every T simulated seconds.
        #[arg(long, value_name = "T")]
        checkpoint_every: Option<f64>,
    },
    /// Run a scene once per value of one field (by default the Courant number, 0.200 down to
    /// 0.195) and tabulate when each run ended. A blow-up time that moves by a second under
    /// such a nudge is chaotic: judge a change on the spread of an ensemble, not on one run.
    Ensemble {
        #[command(flatten)]
        scene: SceneArgs,
        /// The field to vary and its values, e.g. `time_step.courant=0.2,0.199,0.198` (default
        /// `time_step.courant=0.2,0.199,0.198,0.197,0.196,0.195`).
        #[arg(long, value_name = "KEY=V1,V2,…")]
        vary: Option<String>,
        /// Output folder (default `out/<scene name>-ensemble`); run k writes into `<out>/run_k`,
        /// the table into `<out>/ensemble.csv`.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Continue a run from its checkpoint; with the same settings it reproduces the
    /// uninterrupted run bit for bit (`--set end_time=…` runs it further).
    Resume {
        /// The `checkpoint.json` a run wrote.
        checkpoint: PathBuf,
        /// Output folder (default: the checkpoint's folder, continuing its outputs).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override a field of the checkpoint's scene (e.g. `end_time=2`).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Write checkpoints every T simulated seconds.
        #[arg(long, value_name = "T")]
        checkpoint_every: Option<f64>,
    },
    /// List the built-in scenes.
    Scenes,
    /// Validate a scene without running it; every problem names the field, value and why.
    Check {
        #[command(flatten)]
        scene: SceneArgs,
    },
    /// Print a scene's particle counts and draw its initial layout (PNG).
    Show {
        #[command(flatten)]
        scene: SceneArgs,
        /// Output folder (default `out/<scene name>`).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Accuracy of the Laplacian on irregular particles (paper §4.1, Figure 3).
    LaplacianStudy(study::Args),
    /// What accuracy costs: a validation case at halving spacings and several solver
    /// tolerances, error beside wall time and particle count, observed order, CSV and plots.
    Sweep(sweep::Args),
    /// What each optional effect costs: the same scene with one effect on or off at a time,
    /// median ms per step and per stage.
    BenchEffects(bench::Args),
    /// How the cost per step grows with the particle count: a scene at halving spacings for a
    /// few steps, median ms per step, the growth exponent and peak bytes per particle.
    BenchScaling(bench::ScalingArgs),
    /// One probe's history from several runs on one plot (1P against 2P, resolutions), with
    /// each run's largest value.
    Compare(compare::Args),
}

/// Read, parse and validate a scene; every problem in one message.
fn load(args: &SceneArgs) -> Result<(Scene, String), Failure> {
    let path = PathBuf::from(&args.scene);
    let (parsed, origin) = if path.is_file() {
        let text = std::fs::read_to_string(&path)
            .map_err(|e| Failure::input(format!("cannot read {}: {e}", path.display())))?;
        (
            Scene::parse_with(&text, &args.set),
            path.display().to_string(),
        )
    } else if let Some(b) = builtin::get(&args.scene) {
        (
            builtin::parse(b, &args.set),
            format!("built-in {}", args.scene),
        )
    } else {
        return Err(Failure::input(format!(
            "`{}` is neither a scene file nor a built-in scene ({})",
            args.scene,
            builtin::names()
        )));
    };
    let mut scene = parsed.map_err(|e| Failure::input(format!("scene {origin}: {e}")))?;
    if path.is_file() {
        scene.resolve_paths(path.parent().unwrap_or(std::path::Path::new(".")));
    }
    let problems = scene.validate();
    if !problems.is_empty() {
        let lines: Vec<String> = problems.iter().map(|p| format!("  {p}")).collect();
        return Err(Failure::input(format!(
            "scene {origin} has {} problem{}:\n{}",
            problems.len(),
            if problems.len() == 1 { "" } else { "s" },
            lines.join("\n")
        )));
    }
    Ok((scene, origin))
}

fn counts(scene: &Scene) -> String {
    let mut per_phase = vec![0usize; scene.phases.len()];
    for (r, n) in scene.fluid.iter().zip(scene.region_counts()) {
        if let Some(k) = scene.phase_index(&r.phase) {
            per_phase[k] += n;
        }
    }
    let total: usize = per_phase.iter().sum();
    let parts: Vec<String> = scene
        .phases
        .iter()
        .zip(&per_phase)
        .map(|(p, n)| format!("{} {n}", p.name))
        .collect();
    format!("{total} particles ({})", parts.join(", "))
}

fn execute(command: Command) -> Result<(), Failure> {
    match command {
        Command::LaplacianStudy(args) => study::run(&args),
        Command::Sweep(args) => sweep::run(&args),
        Command::BenchEffects(args) => bench::run(&args),
        Command::BenchScaling(args) => bench::scaling(&args),
        Command::Compare(args) => compare::run(&args),
        Command::Scenes => {
            for b in builtin::SCENES {
                let line = builtin::parse(b, &[])
                    .map(|s| s.description)
                    .unwrap_or_else(|e| format!("(does not parse: {e})"));
                println!("{:<18} {line}", b.name);
            }
            println!(
                "{:<18} the Laplacian accuracy study of §4.1 (a study, not a scene: `cushion laplacian-study`)",
                "laplacian"
            );
            Ok(())
        }
        Command::Check { scene } => {
            let (s, origin) = load(&scene)?;
            println!(
                "{origin}: OK — {}D, L0 = {} m, {}, {} walls, {} probes, to t = {} s",
                s.dimension,
                s.spacing,
                counts(&s),
                s.wall_count(),
                s.probes.len(),
                s.end_time
            );
            Ok(())
        }
        Command::Show { scene, out } => {
            let (s, origin) = load(&scene)?;
            println!(
                "{origin}: {}D, L0 = {} m, {}",
                s.dimension,
                s.spacing,
                counts(&s)
            );
            let out = out.unwrap_or_else(|| run::default_out(&s));
            output::ensure_dir(&out)?;
            let (position, phase) = initial_layout(&s);
            let file = out.join("layout.png");
            let zero = vec![0.0; phase.len()];
            run::draw_layout(
                &s,
                &file,
                &format!("{}: initial layout (colour = phase)", s.name),
                &position,
                &phase,
                &zero,
                false,
            )?;
            println!("layout: {}", file.display());
            Ok(())
        }
        Command::Resume {
            checkpoint,
            out,
            set,
            checkpoint_every,
        } => {
            let text = std::fs::read_to_string(&checkpoint).map_err(|e| {
                Failure::input(format!("cannot read {}: {e}", checkpoint.display()))
            })?;
            let c: run::Checkpoint = serde_json::from_str(&text).map_err(|e| {
                Failure::input(format!("{} is not a checkpoint: {e}", checkpoint.display()))
            })?;
            if c.format != run::CHECKPOINT_FORMAT {
                return Err(Failure::input(format!(
                    "checkpoint format {} (this cushion reads {})",
                    c.format,
                    run::CHECKPOINT_FORMAT
                )));
            }
            let s = Scene::parse_with(&c.scene, &set)
                .map_err(|e| Failure::input(format!("checkpoint scene: {e}")))?;
            let problems = s.validate();
            if let Some(p) = problems.first() {
                return Err(Failure::input(format!("checkpoint scene: {p}")));
            }
            let out = out.unwrap_or_else(|| {
                checkpoint
                    .parent()
                    .map_or_else(|| PathBuf::from("."), std::path::Path::to_path_buf)
            });
            let _ = ctrlc::set_handler(|| STOP.store(true, Ordering::Relaxed));
            eprintln!(
                "resuming {} at t = {} s (step {}), output in {}",
                c.origin,
                c.time,
                c.steps,
                out.display()
            );
            let origin = c.origin.clone();
            let opts = run::RunOptions {
                publish: None,
                checkpoint_every,
                resume: Some(c),
                quiet: false,
            };
            finish(run::run_with(&s, &origin, &out, &opts)?)
        }
        Command::Ensemble { scene, vary, out } => ensemble(&scene, vary.as_deref(), out),
        Command::Run {
            scene,
            out,
            publish,
            publish_every,
            checkpoint_every,
        } => {
            let (s, origin) = load(&scene)?;
            let out = out.unwrap_or_else(|| run::default_out(&s));
            // Ctrl-C, SIGTERM, SIGHUP: stop after the current step; a second one is not caught
            // specially.
            let _ = ctrlc::set_handler(|| STOP.store(true, Ordering::Relaxed));
            eprintln!(
                "running {origin}: {}, output in {}",
                counts(&s),
                out.display()
            );
            let publish = publish.map(|stream| run::Publish {
                stream,
                every: publish_every,
            });
            let opts = run::RunOptions {
                publish,
                checkpoint_every,
                resume: None,
                quiet: false,
            };
            finish(run::run_with(&s, &origin, &out, &opts)?)
        }
    }
}

/// `cushion ensemble`: the runs one after the other, quiet, each line printed as it ends.
fn ensemble(args: &SceneArgs, vary: Option<&str>, out: Option<PathBuf>) -> Result<(), Failure> {
    let vary = vary.unwrap_or("time_step.courant=0.2,0.199,0.198,0.197,0.196,0.195");
    let (key, values) = vary
        .split_once('=')
        .filter(|(k, v)| !k.trim().is_empty() && !v.trim().is_empty())
        .ok_or_else(|| {
            Failure::input(format!(
                "--vary `{vary}`: expected KEY=V1,V2,… (e.g. time_step.courant=0.2,0.199)"
            ))
        })?;
    let values: Vec<&str> = values.split(',').map(str::trim).collect();
    if let Some(empty) = values.iter().position(|v| v.is_empty()) {
        return Err(Failure::input(format!(
            "--vary `{vary}`: value {} is empty",
            empty + 1
        )));
    }
    // Every variant must be a valid scene before the first run starts.
    let mut scenes = Vec::with_capacity(values.len());
    for v in &values {
        let mut set = args.set.clone();
        set.push(format!("{}={v}", key.trim()));
        scenes.push(load(&SceneArgs {
            scene: args.scene.clone(),
            set,
        })?);
    }
    let out =
        out.unwrap_or_else(|| cushion::default_out(&format!("{}-ensemble", scenes[0].0.name)));
    let _ = ctrlc::set_handler(|| STOP.store(true, Ordering::Relaxed));
    eprintln!(
        "ensemble of {} runs of {} ({}), {key} = {}, output in {}",
        values.len(),
        scenes[0].1,
        counts(&scenes[0].0),
        values.join(", "),
        out.display()
    );
    println!(
        "{key:>24}  {:>9}  {:>11}  {:>7}  {:>9}",
        "status", "ended (s)", "steps", "wall (s)"
    );
    let mut csv = format!("{key},status,ended_s,steps,wall_s\n");
    let mut ended = Vec::with_capacity(values.len());
    let mut completed = 0;
    for (k, ((scene, origin), v)) in scenes.iter().zip(&values).enumerate() {
        let dir = out.join(format!("run_{k}"));
        let opts = run::RunOptions {
            quiet: true,
            ..run::RunOptions::default()
        };
        let outcome = run::run_with(scene, origin, &dir, &opts)?;
        let text = std::fs::read_to_string(dir.join("summary.json"))
            .map_err(|e| Failure::input(format!("{}: {e}", dir.join("summary.json").display())))?;
        let summary: serde_json::Value = serde_json::from_str(&text)
            .map_err(|e| Failure::input(format!("{}: {e}", dir.join("summary.json").display())))?;
        let status = summary["status"].as_str().unwrap_or("?").to_string();
        let t = summary["simulated_time_s"].as_f64().unwrap_or(f64::NAN);
        let steps = summary["steps"].as_u64().unwrap_or(0);
        let wall = summary["wall_time_s"].as_f64().unwrap_or(f64::NAN);
        println!("{v:>24}  {status:>9}  {t:>11.4}  {steps:>7}  {wall:>9.1}");
        csv += &format!("{v},{status},{t},{steps},{wall}\n");
        output::write_atomic(&out.join("ensemble.csv"), csv.as_bytes())?;
        ended.push(t);
        completed += usize::from(matches!(outcome, run::Outcome::Completed));
        if matches!(outcome, run::Outcome::Interrupted) {
            return Err(Failure {
                message: format!("interrupted after {} of {} runs", k + 1, values.len()),
                code: 130,
            });
        }
    }
    ended.sort_by(f64::total_cmp);
    let m = ended.len();
    let median = cushion_cases::median(ended.clone());
    println!(
        "ended at {:.4} / {:.4} / {:.4} s (min / median / max), {completed} of {m} completed; table in {}",
        ended[0],
        median,
        ended[m - 1],
        out.join("ensemble.csv").display()
    );
    Ok(())
}

fn finish(outcome: run::Outcome) -> Result<(), Failure> {
    match outcome {
        run::Outcome::Completed => Ok(()),
        run::Outcome::Interrupted => Err(Failure {
            message: "interrupted: outputs so far are kept".into(),
            code: 130,
        }),
        run::Outcome::Failed(e) => Err(Failure::run(format!(
            "the run failed: {e} (a final frame marked failed and the summary are written)"
        ))),
    }
}

/// The initial particle positions (2D plane; 1D at y = ½) and phases of a valid scene.
fn initial_layout(s: &Scene) -> (Vec<[f64; 2]>, Vec<u8>) {
    let (position, phase): (Vec<[f64; 2]>, Vec<u8>) = if s.dimension == 1 {
        build::setup::<1>(s)
            .particles
            .iter()
            .map(|p| ([p.position[0], 0.5], p.phase.0))
            .unzip()
    } else {
        build::setup::<2>(s)
            .particles
            .iter()
            .map(|p| ([p.position[0], p.position[1]], p.phase.0))
            .unzip()
    };
    (position, phase)
}

/// A reader that went away (`cushion scenes | head`) makes the next print to stdout fail with a
/// broken pipe, which `println!` turns into a panic: end quietly instead, with the shell's
/// status for a process killed by SIGPIPE (128 + 13). Files already written stay valid (they
/// are written atomically); a `run` writes its summary before it prints it.
fn quiet_broken_pipe() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let payload = info.payload();
        let message = payload
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| payload.downcast_ref::<&str>().copied())
            .unwrap_or("");
        if message.contains("failed printing to stdout") && message.contains("Broken pipe") {
            std::process::exit(141);
        }
        default(info);
    }));
}

fn main() -> ExitCode {
    quiet_broken_pipe();
    let cli = Cli::parse();
    match execute(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("error: {}", f.message);
            ExitCode::from(f.code)
        }
    }
}
