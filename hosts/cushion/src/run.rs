//! `cushion run`: step a scene to its end time, writing probes, ParaView frames, plots and a
//! summary. Every file is written atomically; an interrupted or failed run keeps everything
//! written so far and still writes its summary.

use std::collections::BTreeMap;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::time::Instant;

use cushion_kernel::boundary::Boundary;
use cushion_kernel::linsolve::{LinearSolver, Preconditioner, SolverSettings};
use cushion_kernel::particles::ParticleFlags;
use cushion_kernel::step::{STAGES, Simulation, Stage, StepReport};
use serde::Serialize;

use crate::build::{self, Setup};
use crate::output;
use crate::plot;
use crate::probes::{self, Resolved};
use crate::scene::{Check, Effect, Scene, SolverKind, Statistic};
use crate::vtk;
use crate::{Failure, STOP};

/// How a run ended.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// Reached the end time.
    Completed,
    /// Stopped by Ctrl-C, SIGTERM or SIGHUP after a step.
    Interrupted,
    /// A step failed (the kernel's error).
    Failed(String),
}

/// Live publishing of a run (`--publish`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Publish {
    /// Stream name (the iceoryx2 services are `NAME/frames` and `NAME/probes`).
    pub stream: String,
    /// Publish every k-th step (probes every step).
    pub every: u64,
}

/// Run `scene`, writing into `out`. `origin` says where the scene came from (summary).
pub fn run(scene: &Scene, origin: &str, out: &Path) -> Result<Outcome, Failure> {
    run_with(scene, origin, out, &RunOptions::default())
}

/// How a run is carried out besides its scene.
#[derive(Debug, Default)]
pub struct RunOptions {
    /// Publish live (`--publish`).
    pub publish: Option<Publish>,
    /// Write a restartable checkpoint every this many simulated seconds.
    pub checkpoint_every: Option<f64>,
    /// Continue from this checkpoint instead of the scene's initial state.
    pub resume: Option<Checkpoint>,
    /// No progress and no printed summary (the files are written as always).
    pub quiet: bool,
}

/// A restartable state (`checkpoint.json`): the scene as run, the kernel's step state and the
/// host's output state. Floats are written to round-trip exactly.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct Checkpoint {
    /// Format version.
    pub format: u32,
    /// The scene as run (TOML).
    pub scene: String,
    /// Where the scene came from.
    pub origin: String,
    /// Simulated time (s).
    pub time: f64,
    /// Steps taken.
    pub steps: u64,
    /// Kernel: masses and n₀ set.
    pub initialised: bool,
    /// Kernel: n₀.
    pub reference_number_density: f64,
    /// Kernel: the gas's initial total volume (`numerics.closed_gas_volume`), in particle
    /// volumes; absent in older checkpoints (the constraint then stays off).
    #[serde(default)]
    pub gas_volume: f64,
    /// Positions, D per particle.
    pub position: Vec<f64>,
    /// Velocities, D per particle.
    pub velocity: Vec<f64>,
    /// Gauge pressures.
    pub pressure: Vec<f64>,
    /// Masses.
    pub mass: Vec<f64>,
    /// Number densities.
    pub number_density: Vec<f64>,
    /// Flags.
    pub flags: Vec<u8>,
    /// Phases, one per particle: after `numerics.retire_outside` has removed particles the
    /// others are no longer in the scene's order. Absent in older checkpoints (their particles
    /// are then the scene's as built).
    #[serde(default)]
    pub phase: Vec<u8>,
    /// Particles retired so far, by phase index (the summary's `retired` counts the whole
    /// run); absent in older checkpoints.
    #[serde(default)]
    pub retired: Vec<usize>,
    /// Last corrector's ∇p/ρ, D per particle.
    pub old_gradient: Vec<f64>,
    /// The last step's predicted positions, D per particle.
    pub predicted: Vec<f64>,
    /// The last step's operator densities, per point (fluid then ghosts).
    pub density: Vec<f64>,
    /// The last step's mirror particles: positions (D each).
    pub ghost_position: Vec<f64>,
    /// … owners.
    pub ghost_owner: Vec<u32>,
    /// … velocity maps (D × D each, column-major).
    pub ghost_map: Vec<f64>,
    /// … velocity offsets (D each).
    pub ghost_offset: Vec<f64>,
    /// … pressure offsets.
    pub ghost_pressure: Vec<f64>,
    /// … whether each counts in the density.
    pub ghost_in_density: Vec<bool>,
    /// `numerics.bubble_after`: (particle, time in s since which the bubble rule has held
    /// for it) for the particles it holds for; absent in older checkpoints (every such time
    /// then starts again at the resumed step).
    #[serde(default)]
    pub bubble_since: Vec<(u32, f64)>,
    /// Probe rows so far, flat: t and the probes' values per row.
    pub probe_data: Vec<f64>,
    /// Frames so far (time, file).
    pub frames: Vec<(f64, String)>,
    /// Time of the next frame.
    pub next_frame: f64,
    /// Snapshots taken so far.
    pub snapshots_taken: usize,
}

/// Checkpoint format version.
pub const CHECKPOINT_FORMAT: u32 = 2;

/// [`run`] with options: live publishing, checkpoints, resuming.
pub fn run_with(
    scene: &Scene,
    origin: &str,
    out: &Path,
    opts: &RunOptions,
) -> Result<Outcome, Failure> {
    output::ensure_dir(out)?;
    output::ensure_dir(&out.join("frames"))?;
    output::write_atomic(&out.join("scene.toml"), scene.to_toml().as_bytes())?;
    if scene.solver.threads > 1 {
        // The kernel's parallel stages run on the current rayon pool: this one.
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(scene.solver.threads)
            .build()
            .map_err(|e| {
                Failure::input(format!("solver.threads: cannot start the threads: {e}"))
            })?;
        return pool.install(|| run_dimension(scene, origin, out, opts));
    }
    run_dimension(scene, origin, out, opts)
}

fn run_dimension(
    scene: &Scene,
    origin: &str,
    out: &Path,
    opts: &RunOptions,
) -> Result<Outcome, Failure> {
    match scene.dimension {
        1 => {
            let plugins = build::plugins_1d(scene).map_err(Failure::input)?;
            with_solver(scene, origin, out, opts, build::setup::<1>(scene), plugins)
        }
        _ => {
            let plugins = build::plugins_2d(scene).map_err(Failure::input)?;
            with_solver(scene, origin, out, opts, build::setup::<2>(scene), plugins)
        }
    }
}

fn with_solver<const D: usize, B: Boundary<D>>(
    scene: &Scene,
    origin: &str,
    out: &Path,
    opts: &RunOptions,
    setup: Setup<D>,
    plugins: B,
) -> Result<Outcome, Failure> {
    let solver = SolverSettings {
        tolerance: scene.solver.tolerance,
        max_iterations: scene.solver.max_iterations,
    };
    let built = |e: cushion_kernel::KernelError| {
        Failure::input(format!("cannot set the simulation up: {e}"))
    };
    let Setup {
        settings,
        particles,
        domain,
        capacity,
    } = setup;
    let ctx = Context {
        scene,
        origin,
        out,
        publish: opts.publish.as_ref(),
        checkpoint_every: opts.checkpoint_every,
        resume: opts.resume.as_ref(),
        quiet: opts.quiet,
    };
    match scene.solver.kind {
        SolverKind::BicgstabIlu0 | SolverKind::BicgstabJacobi => {
            let pre = if scene.solver.kind == SolverKind::BicgstabIlu0 {
                Preconditioner::Ilu0
            } else {
                Preconditioner::Jacobi
            };
            let sim = Simulation::boxed(settings, particles, domain, capacity, solver, pre)
                .map_err(built)?;
            drive(&ctx, sim, plugins)
        }
        SolverKind::FaerLu => {
            let sim = Simulation::boxed_with(
                settings,
                particles,
                domain,
                capacity,
                cushion_kernel::faer_lu::FaerLu::new(),
            )
            .map_err(built)?;
            drive(&ctx, sim, plugins)
        }
        SolverKind::BicgstabAmg => {
            let sim = Simulation::boxed_with(
                settings,
                particles,
                domain,
                capacity,
                cushion_kernel::amg::AmgBiCgStab::new(solver, Default::default()),
            )
            .map_err(built)?;
            drive(&ctx, sim, plugins)
        }
    }
}

struct Context<'a> {
    scene: &'a Scene,
    origin: &'a str,
    out: &'a Path,
    publish: Option<&'a Publish>,
    checkpoint_every: Option<f64>,
    resume: Option<&'a Checkpoint>,
    quiet: bool,
}

fn flatten<const D: usize>(v: &[cushion_kernel::Vector<D>]) -> Vec<f64> {
    v.iter().flat_map(|x| x.iter().copied()).collect()
}

fn unflatten<const D: usize>(v: &[f64]) -> Vec<cushion_kernel::Vector<D>> {
    v.chunks_exact(D)
        .map(cushion_kernel::Vector::<D>::from_column_slice)
        .collect()
}

fn checkpoint<const D: usize, S: LinearSolver>(
    ctx: &Context<'_>,
    sim: &Simulation<'_, D, S>,
    rows: &[f64],
    frames: &[(f64, String)],
    next_frame: f64,
    snapshots_taken: usize,
    retired: &[usize],
) -> Result<(), Failure> {
    let st = sim.state();
    let ghosts: Vec<cushion_kernel::particles::Ghost<D>> = sim.ghosts().collect();
    let c = Checkpoint {
        format: CHECKPOINT_FORMAT,
        scene: ctx.scene.to_toml(),
        origin: ctx.origin.to_string(),
        time: st.time,
        steps: st.steps,
        initialised: st.initialised,
        reference_number_density: st.reference_number_density,
        gas_volume: st.gas_volume,
        position: flatten(st.position),
        velocity: flatten(st.velocity),
        pressure: st.pressure.to_vec(),
        mass: st.mass.to_vec(),
        number_density: st.number_density.to_vec(),
        flags: st.flags.iter().map(|f| f.0).collect(),
        phase: sim.particles().phase().iter().map(|p| p.0).collect(),
        retired: retired.to_vec(),
        old_gradient: flatten(st.old_gradient),
        predicted: flatten(st.predicted),
        density: st.density.to_vec(),
        bubble_since: st
            .bubble_since
            .iter()
            .enumerate()
            .filter(|(_, t)| t.is_finite())
            .map(|(i, &t)| (i as u32, t))
            .collect(),
        ghost_position: ghosts
            .iter()
            .flat_map(|g| g.position.iter().copied().collect::<Vec<_>>())
            .collect(),
        ghost_owner: ghosts.iter().map(|g| g.owner).collect(),
        ghost_map: ghosts
            .iter()
            .flat_map(|g| g.velocity_map.iter().copied().collect::<Vec<_>>())
            .collect(),
        ghost_offset: ghosts
            .iter()
            .flat_map(|g| g.velocity_offset.iter().copied().collect::<Vec<_>>())
            .collect(),
        ghost_pressure: ghosts.iter().map(|g| g.pressure_offset).collect(),
        ghost_in_density: ghosts.iter().map(|g| g.in_density).collect(),
        probe_data: rows.to_vec(),
        frames: frames.to_vec(),
        next_frame,
        snapshots_taken,
    };
    // Streamed to the temporary file: no copy of the encoded checkpoint in memory.
    let path = ctx.out.join("checkpoint.json");
    let tmp = output::temporary(&path);
    let io = |e: std::io::Error| Failure::run(format!("cannot write {}: {e}", tmp.display()));
    let file = std::fs::File::create(&tmp).map_err(io)?;
    let mut w = std::io::BufWriter::new(file);
    serde_json::to_writer(&mut w, &c)
        .map_err(|e| Failure::run(format!("cannot encode the checkpoint: {e}")))?;
    let file = w.into_inner().map_err(|e| io(e.into_error()))?;
    file.sync_all().map_err(io)?;
    output::commit(&path)
}

/// Lay the scene's particles out as the checkpoint's: the count and each slot's phase (with
/// the phase's ρ₀) where retired particles changed them; positions, velocities and the rest
/// of the state are [`Simulation::restore`]'s (which checks their lengths).
fn match_particles<const D: usize, S: LinearSolver>(
    sim: &mut Simulation<'_, D, S>,
    c: &Checkpoint,
) -> Result<(), Failure> {
    let n = c.phase.len();
    let same = n == sim.particles().len()
        && c.phase
            .iter()
            .zip(sim.particles().phase())
            .all(|(a, b)| *a == b.0);
    if n == 0 || same {
        return Ok(());
    }
    if n > sim.particles().len() {
        return Err(Failure::input(format!(
            "the checkpoint has {n} particles, more than its scene's {}",
            sim.particles().len()
        )));
    }
    let phases = sim.settings().phases.clone();
    let particles = sim.particles_mut();
    particles.clear();
    for (i, &phase) in c.phase.iter().enumerate() {
        let rho0 = phases.get(phase as usize).map(|ph| ph.density).ok_or_else(|| {
            Failure::input(format!(
                "the checkpoint's particle {i} is of phase {phase}, which its scene does not have"
            ))
        })?;
        let p = cushion_kernel::particles::NewParticle {
            position: cushion_kernel::Vector::<D>::zeros(),
            velocity: cushion_kernel::Vector::<D>::zeros(),
            phase: cushion_kernel::particles::PhaseId(phase),
            rest_density: rho0,
        };
        particles
            .push(p)
            .map_err(|_| Failure::input("the checkpoint's particles exceed the capacity"))?;
    }
    Ok(())
}

fn restore<const D: usize, S: LinearSolver>(
    sim: &mut Simulation<'_, D, S>,
    c: &Checkpoint,
) -> Result<(), Failure> {
    match_particles(sim, c)?;
    let flags: Vec<ParticleFlags> = c.flags.iter().map(|&f| ParticleFlags(f)).collect();
    let (position, velocity, old_gradient, predicted) = (
        unflatten::<D>(&c.position),
        unflatten::<D>(&c.velocity),
        unflatten::<D>(&c.old_gradient),
        unflatten::<D>(&c.predicted),
    );
    let count = c.ghost_owner.len();
    let bad = || Failure::input("the checkpoint's ghost arrays do not agree in length");
    if c.ghost_position.len() != count * D
        || c.ghost_map.len() != count * D * D
        || c.ghost_offset.len() != count * D
        || c.ghost_pressure.len() != count
        || c.ghost_in_density.len() != count
    {
        return Err(bad());
    }
    let ghosts: Vec<cushion_kernel::particles::Ghost<D>> = (0..count)
        .map(|k| cushion_kernel::particles::Ghost {
            position: cushion_kernel::Vector::<D>::from_column_slice(
                &c.ghost_position[k * D..(k + 1) * D],
            ),
            owner: c.ghost_owner[k],
            velocity_map: cushion_kernel::Matrix::<D>::from_column_slice(
                &c.ghost_map[k * D * D..(k + 1) * D * D],
            ),
            velocity_offset: cushion_kernel::Vector::<D>::from_column_slice(
                &c.ghost_offset[k * D..(k + 1) * D],
            ),
            pressure_offset: c.ghost_pressure[k],
            in_density: c.ghost_in_density[k],
        })
        .collect();
    let mut bubble_since = vec![f64::INFINITY; c.mass.len()];
    for &(i, t) in &c.bubble_since {
        match bubble_since.get_mut(i as usize) {
            // A wait began at or after the start, and not after the checkpoint's time.
            Some(since) if (0.0..=c.time).contains(&t) => *since = t,
            _ => {
                return Err(Failure::input(format!(
                    "the checkpoint's bubble_since names particle {i} at {t} s: not a particle \
                     of the checkpoint, or not a time from 0 to the checkpoint's {} s",
                    c.time
                )));
            }
        }
    }
    let state = cushion_kernel::step::StepState {
        time: c.time,
        steps: c.steps,
        initialised: c.initialised,
        reference_number_density: c.reference_number_density,
        gas_volume: c.gas_volume,
        position: &position,
        velocity: &velocity,
        pressure: &c.pressure,
        mass: &c.mass,
        number_density: &c.number_density,
        flags: &flags,
        old_gradient: &old_gradient,
        predicted: &predicted,
        density: &c.density,
        bubble_since: &bubble_since,
    };
    sim.restore(&state, &ghosts).map_err(|e| {
        Failure::input(format!(
            "the checkpoint does not fit its scene (particles or dimension differ): {e}"
        ))
    })
}

/// The live stream of a run, when it publishes.
#[cfg(feature = "stream")]
struct Live {
    publisher: cushion_stream::Publisher,
    every: u64,
    payload: Vec<f64>,
    probes: Vec<f64>,
    name: String,
}

#[cfg(feature = "stream")]
impl Live {
    fn new(p: &Publish, particles: usize, names: &[String]) -> Result<Self, Failure> {
        let publisher =
            cushion_stream::Publisher::new(&p.stream, particles, names).map_err(|e| match e {
                cushion_stream::StreamError::AlreadyPublished(_)
                | cushion_stream::StreamError::Name(_) => Failure::input(e.to_string()),
                _ => Failure::run(e.to_string()),
            })?;
        Ok(Self {
            publisher,
            every: p.every.max(1),
            payload: Vec::new(),
            probes: Vec::new(),
            name: p.stream.clone(),
        })
    }

    /// Publish the state after a step (every k-th, and always the last with `flags`).
    fn publish<const D: usize, S: LinearSolver>(
        &mut self,
        sim: &Simulation<'_, D, S>,
        report: Option<&StepReport>,
        probes: Option<(f64, &[f64])>,
        flags: u32,
    ) -> Result<(), Failure> {
        let failure = |e: cushion_stream::StreamError| Failure::run(e.to_string());
        if let Some((t, values)) = probes {
            self.probes.clear();
            self.probes.push(t);
            self.probes.extend_from_slice(values);
            self.publisher
                .probes(sim.steps(), &self.probes)
                .map_err(failure)?;
        }
        if flags == 0 && sim.steps() % self.every != 0 {
            return Ok(());
        }
        let p = sim.particles();
        let n = p.len();
        let layout = cushion_stream::FrameLayout::new(n);
        self.payload.clear();
        self.payload.resize(layout.len(), 0.0);
        for i in 0..n {
            let (x, v) = (padded(&p.position()[i]), padded(&p.velocity()[i]));
            self.payload[3 * i..3 * i + 3].copy_from_slice(&x);
            self.payload[3 * n + 3 * i..3 * n + 3 * i + 3].copy_from_slice(&v);
            self.payload[6 * n + i] = p.pressure()[i];
            self.payload[7 * n + i] = f64::from(p.phase()[i].0);
            self.payload[8 * n + i] =
                f64::from(u8::from(p.flags()[i].contains(ParticleFlags::FREE_SURFACE)));
            self.payload[9 * n + i] = p.mass()[i];
        }
        let mut per_phase = [0u32; cushion_stream::MAX_PHASES];
        for q in p.phase() {
            per_phase[(q.0 as usize).min(cushion_stream::MAX_PHASES - 1)] += 1;
        }
        let header = cushion_stream::FrameHeader {
            dimension: D as u32,
            step: sim.steps(),
            time: sim.time(),
            dt: report.map_or(0.0, |r| r.dt),
            residual: report.map_or(0.0, |r| r.solve.residual),
            particles: n as u32,
            phases: sim.settings().phases.len() as u32,
            per_phase,
            solver_iterations: report.map_or(0, |r| r.solve.iterations),
            flags,
            ..Default::default()
        };
        self.publisher.frame(header, &self.payload).map_err(failure)
    }
}

/// A wall clock for the kernel's per-stage timing.
struct WallClock(Instant);

impl cushion_kernel::step::Clock for WallClock {
    fn now_ns(&mut self) -> u64 {
        self.0.elapsed().as_nanos() as u64
    }
}

/// Probe samples: one row per step, kept flat (t and the values, `8 (1 + probes)` bytes per
/// step) for the plots, the validation metrics and checkpoints.
struct ProbeTable {
    names: Vec<String>,
    units: Vec<&'static str>,
    data: Vec<f64>,
}

impl ProbeTable {
    fn width(&self) -> usize {
        1 + self.names.len()
    }

    fn len(&self) -> usize {
        self.data.len() / self.width()
    }

    fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    fn push(&mut self, t: f64, values: &[f64]) {
        self.data.push(t);
        self.data.extend_from_slice(values);
    }

    /// Row k: (t, values).
    fn row(&self, k: usize) -> (f64, &[f64]) {
        let w = self.width();
        let r = &self.data[k * w..(k + 1) * w];
        (r[0], &r[1..])
    }

    fn rows(&self) -> impl Iterator<Item = (f64, &[f64])> + '_ {
        self.data
            .chunks_exact(self.width())
            .map(|r| (r[0], &r[1..]))
    }

    fn last(&self) -> Option<(f64, &[f64])> {
        (!self.is_empty()).then(|| self.row(self.len() - 1))
    }

    /// Write `probes.csv` atomically, streamed (no copy of the table in memory).
    fn write_csv(&self, path: &Path) -> Result<(), Failure> {
        use std::io::Write as _;
        let tmp = output::temporary(path);
        let io = |e: std::io::Error| Failure::run(format!("cannot write {}: {e}", tmp.display()));
        let file = std::fs::File::create(&tmp).map_err(io)?;
        let mut w = std::io::BufWriter::new(file);
        write!(w, "t").map_err(io)?;
        for (n, u) in self.names.iter().zip(&self.units) {
            write!(w, ",{n} ({u})").map_err(io)?;
        }
        writeln!(w).map_err(io)?;
        for (t, v) in self.rows() {
            write!(w, "{t:.9}").map_err(io)?;
            for x in v {
                write!(w, ",{x:.9e}").map_err(io)?;
            }
            writeln!(w).map_err(io)?;
        }
        let file = w.into_inner().map_err(|e| io(e.into_error()))?;
        file.sync_all().map_err(io)?;
        output::commit(path)
    }
}

#[derive(Serialize)]
struct StageTime {
    stage: &'static str,
    ms_per_step: f64,
    share: f64,
}

#[derive(Serialize)]
struct SolverSummary {
    kind: SolverKind,
    mean_iterations: f64,
    max_iterations: u32,
    max_residual: f64,
}

/// Particles of one phase retired for leaving the domain.
#[derive(Serialize)]
struct Retired {
    particles: usize,
    /// Retired over the phase's particles at the start (its mass lost, particles being of
    /// equal volume at the start).
    share_of_initial: f64,
}

#[derive(Serialize)]
struct ResumedFrom {
    time_s: f64,
    step: u64,
}

#[derive(Serialize)]
struct Summary<'a> {
    scene: &'a str,
    description: &'a str,
    origin: &'a str,
    dimension: u8,
    spacing_m: f64,
    status: &'static str,
    error: Option<String>,
    particles: BTreeMap<String, usize>,
    /// Particles retired for leaving the domain (`numerics.retire_outside`), by phase.
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    retired: BTreeMap<String, Retired>,
    particles_total: usize,
    effects: Vec<&'static str>,
    /// Set for a run resumed from a checkpoint: the steps, wall time, per-step figures and
    /// counts below are the resumed part's (from this time and step on), the probes the
    /// whole run's.
    #[serde(skip_serializing_if = "Option::is_none")]
    resumed_from: Option<ResumedFrom>,
    steps: u64,
    simulated_time_s: f64,
    end_time_s: f64,
    wall_time_s: f64,
    ms_per_step: f64,
    stages: Vec<StageTime>,
    solver: SolverSummary,
    largest_speed_m_per_s: f64,
    largest_eos_gap: f64,
    /// Pressure rows given the MPS Laplacian instead of the GFD one (a stencil without a
    /// Laplacian, or a negative weight with `numerics.m_matrix_guard`), per step.
    mps_rows: PerStep,
    /// Liquid particles treated as droplets in another phase (`numerics.droplet_below` or
    /// `numerics.droplet_cluster_below`), per step, when either is set.
    #[serde(skip_serializing_if = "Option::is_none")]
    droplets: Option<PerStep>,
    /// Gas particles carried by the liquid as bubbles (`numerics.bubble_below` or
    /// `numerics.bubble_cluster_below`), per step, when either is set.
    #[serde(skip_serializing_if = "Option::is_none")]
    bubbles: Option<PerStep>,
    /// Gas particles slowed to `numerics.gas_speed_limit`, when it is set.
    #[serde(skip_serializing_if = "Option::is_none")]
    gas_speed_limited: Option<SpeedLimited>,
    /// Particles the wall guard (`walls.guard`) put back to its gap, when it is set.
    #[serde(skip_serializing_if = "Option::is_none")]
    wall_guard: Option<WallGuarded>,
    /// Cavity rim particles with no gas in their support held at the cavity pressure, with the
    /// `free-surface` effect and a gas phase.
    #[serde(skip_serializing_if = "Option::is_none")]
    cavity_rim: Option<CavityRim>,
    /// The energy the corrector's stages, shifting and the constraints changed over the run.
    energy_budget: EnergyBudget,
    /// The pressure level shifts of `numerics.closed_gas_volume`, when it is set.
    #[serde(skip_serializing_if = "Option::is_none")]
    gas_level_shift: Option<LevelShift>,
    probes_last: BTreeMap<String, f64>,
    frames: usize,
    outputs: Vec<String>,
    validation: Vec<CheckResult>,
    stream: Option<StreamSummary>,
    memory: Option<MemorySummary>,
}

/// Particles a rule acted on over the run: particle-steps in all, steps in which it acted on
/// any, and the first time it did.
#[derive(Clone, Copy, Default, Serialize)]
struct Counted {
    particle_steps: u64,
    steps: u64,
    first_at_s: Option<f64>,
}

impl Counted {
    /// `count` particles at step time `t`.
    fn add(&mut self, count: usize, t: f64) {
        if count > 0 {
            self.particle_steps += count as u64;
            self.steps += 1;
            self.first_at_s.get_or_insert(t);
        }
    }

    /// "N particle-steps {what} in M of `steps` steps, the first at t = … s".
    fn describe(&self, what: &str, steps: u64) -> String {
        format!(
            "{} particle-steps {what} in {} of {steps} steps{}",
            self.particle_steps,
            self.steps,
            self.first_at_s
                .map(|t| format!(", the first at t = {t:.4} s"))
                .unwrap_or_default()
        )
    }
}

/// Gas particles slowed to the speed limit.
#[derive(Serialize)]
struct SpeedLimited {
    limit_m_per_s: f64,
    #[serde(flatten)]
    counted: Counted,
}

/// Cavity rim particles that faced no gas, held at the cavity pressure (`StepReport::
/// cavity_rows`): particle-steps, steps, the first time, and the largest jump between the
/// gas's mean pressure and that cavity pressure in such a step (Pa).
#[derive(Serialize)]
struct CavityRim {
    #[serde(flatten)]
    counted: Counted,
    largest_gap_pa: f64,
}

/// Particles the wall guard put back to `gap_l0 · L0` from a wall: particle-steps in all, steps
/// in which any was, and the first time one was.
#[derive(Serialize)]
struct WallGuarded {
    gap_l0: f64,
    #[serde(flatten)]
    counted: Counted,
}

/// Kinetic energy changed by the corrector's stages, and the mechanical energy changed by
/// shifting (potential energy) and by the plugins' constraints (a wall guard), summed over the
/// run, with each particle's mass taken as ρ₀ L0^d: in J per metre of depth in 2D (J per m² in
/// 1D, J in 3D). An exact projection only removes energy; `projection_added_steps` counts the
/// steps in which the discrete one added some (liquids and gases together).
#[derive(Serialize)]
struct EnergyBudget {
    projection_liquid_j: f64,
    projection_gas_j: f64,
    collisions_j: f64,
    speed_limit_j: f64,
    shifting_j: f64,
    constraints_j: f64,
    projection_added_steps: u64,
}

/// The uniform pressure shifts that held the gas's total volume: their sum (the drift of the
/// gas's pressure level they removed) and the largest in one step.
#[derive(Serialize)]
struct LevelShift {
    total_pa: f64,
    largest_step_pa: f64,
}

/// A count per step: its mean and largest.
#[derive(Serialize)]
struct PerStep {
    mean_per_step: f64,
    max_per_step: usize,
}

/// Sums a count over the steps for [`PerStep`].
#[derive(Default)]
struct PerStepCount {
    total: u64,
    max: usize,
}

impl PerStepCount {
    fn add(&mut self, k: usize) {
        self.total += k as u64;
        self.max = self.max.max(k);
    }

    fn per_step(&self, steps: f64) -> PerStep {
        PerStep {
            mean_per_step: self.total as f64 / steps,
            max_per_step: self.max,
        }
    }
}

/// Resident memory over the run (bytes; Linux only): after the first step, at the end, the
/// peak, and the peak per particle. `memory.csv` has the samples (one per frame).
#[derive(Serialize)]
struct MemorySummary {
    rss_first_step_bytes: u64,
    rss_end_bytes: u64,
    peak_rss_bytes: u64,
    peak_bytes_per_particle: f64,
}

/// Resident-memory samples: (simulated s, wall s, bytes).
#[derive(Default)]
struct MemoryTrace(Vec<(f64, f64, crate::memory::Resident)>);

impl MemoryTrace {
    fn sample(&mut self, t: f64, wall: f64) {
        if let Some(r) = crate::memory::resident() {
            self.0.push((t, wall, r));
        }
    }

    fn csv(&self) -> String {
        let mut s = String::from("t (s),wall (s),rss (bytes),peak rss (bytes)\n");
        for (t, w, r) in &self.0 {
            s.push_str(&format!("{t:.6},{w:.3},{},{}\n", r.now, r.peak));
        }
        s
    }

    fn summary(&self, particles: usize) -> Option<MemorySummary> {
        let first = self.0.first()?.2;
        let last = self.0.last()?.2;
        Some(MemorySummary {
            rss_first_step_bytes: first.now,
            rss_end_bytes: last.now,
            peak_rss_bytes: last.peak,
            peak_bytes_per_particle: last.peak as f64 / particles.max(1) as f64,
        })
    }
}

#[derive(Serialize)]
struct StreamSummary {
    name: String,
    every: u64,
    frames_published: u64,
    frames_no_subscriber_received: u64,
}

#[derive(Serialize)]
struct CheckResult {
    metric: String,
    probe: String,
    value: Option<f64>,
    reference: f64,
    relative_error: Option<f64>,
    source: String,
}

/// A probe statistic over the recorded history; `None` if the run did not reach it.
fn statistic(table: &ProbeTable, column: usize, c: &Check) -> Option<f64> {
    match c.statistic {
        Statistic::At => {
            let time = c.time?;
            let k = table.rows().position(|(t, _)| t >= time - 1e-12)?;
            if k == 0 {
                return Some(table.row(0).1[column]);
            }
            let ((t0, a), (t1, b)) = (table.row(k - 1), table.row(k));
            let f = (time - t0) / (t1 - t0);
            Some(a[column] + f * (b[column] - a[column]))
        }
        Statistic::Max | Statistic::Min => {
            let (from, to) = (c.from?, c.to?);
            if table.last().is_none_or(|(t, _)| t < to - 1e-9) {
                return None;
            }
            let window = table
                .rows()
                .filter(|(t, _)| *t >= from && *t <= to)
                .map(|(_, v)| v[column]);
            if c.statistic == Statistic::Max {
                window.reduce(f64::max)
            } else {
                window.reduce(f64::min)
            }
        }
    }
}

#[derive(Default)]
struct Totals {
    steps: u64,
    iterations: u64,
    max_iterations: u32,
    max_residual: f64,
    stage_ns: [u64; STAGES],
    /// Host time per step outside the kernel: probes, frames, CSV, plots, checkpoints, stream.
    output_ns: u64,
    max_speed: f64,
    max_eos_gap: f64,
    mps_rows: PerStepCount,
    droplets: PerStepCount,
    bubbles: PerStepCount,
    limited: Counted,
    constrained: Counted,
    cavity_rows: Counted,
    largest_cavity_gap: f64,
    level_shift: f64,
    largest_level_shift: f64,
    /// Energy changes (J/m³ per particle, summed over steps): projection of the liquids, of the
    /// gases, the collision guard, the speed limit, shifting, the constraints; and the steps in
    /// which the projection added energy.
    energy: [f64; 6],
    projection_added_steps: u64,
    /// Particles retired for leaving the domain, by phase index.
    retired: [usize; cushion_kernel::settings::MAX_PHASES],
}

impl Totals {
    fn add(&mut self, r: &StepReport) {
        self.steps += 1;
        self.iterations += u64::from(r.solve.iterations);
        self.max_iterations = self.max_iterations.max(r.solve.iterations);
        self.max_residual = self.max_residual.max(r.solve.residual);
        for (t, s) in self.stage_ns.iter_mut().zip(r.stage_ns) {
            *t += s;
        }
        self.max_speed = self.max_speed.max(r.max_speed);
        self.max_eos_gap = self.max_eos_gap.max(r.max_eos_gap);
        self.mps_rows.add(r.replaced_rows);
        self.droplets.add(r.droplets);
        self.bubbles.add(r.bubbles);
        self.limited.add(r.speed_limited, r.time);
        self.constrained.add(r.constrained, r.time);
        self.cavity_rows.add(r.cavity_rows, r.time);
        if r.cavity_rows > 0 {
            self.largest_cavity_gap = self.largest_cavity_gap.max(r.cavity_gap);
        }
        let liquid = r.projection_energy - r.projection_energy_gas;
        for (t, e) in self.energy.iter_mut().zip([
            liquid,
            r.projection_energy_gas,
            r.collision_energy,
            r.speed_limit_energy,
            r.shifting_energy,
            r.constraint_energy,
        ]) {
            *t += e;
        }
        if r.projection_energy > 0.0 {
            self.projection_added_steps += 1;
        }
        self.level_shift += r.gas_level_shift;
        if r.gas_level_shift.abs() > self.largest_level_shift.abs() {
            self.largest_level_shift = r.gas_level_shift;
        }
        for (t, k) in self.retired.iter_mut().zip(r.retired) {
            *t += k;
        }
    }
}

/// Wall time left (s) at simulated time `t` of a run from `start` to `end` that took `elapsed`
/// since `start`, at the rate so far.
fn time_left(start: f64, end: f64, t: f64, elapsed: std::time::Duration) -> f64 {
    (end - t) / (t - start).max(1e-12) * elapsed.as_secs_f64()
}

/// Progress on stderr: a bar on a terminal, plain lines otherwise.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    quiet: bool,
    /// The simulated time the run (or the resume) started from (s).
    start: f64,
    end: f64,
    last_line: Instant,
    started: Instant,
}

impl Progress {
    fn new(end: f64, quiet: bool) -> Self {
        let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
            let b = indicatif::ProgressBar::new(1000);
            if let Ok(style) = indicatif::ProgressStyle::with_template(
                "{bar:40.cyan/blue} {percent:>3}% {msg} [{elapsed_precise}, ETA {eta}]",
            ) {
                b.set_style(style);
            }
            b
        });
        Self {
            bar,
            quiet,
            start: 0.0,
            end,
            last_line: Instant::now(),
            started: Instant::now(),
        }
    }

    /// A resume starts at `t`: the bar starts there and the time left is measured from it.
    fn start_at(&mut self, t: f64) {
        self.start = t;
        if let Some(b) = &self.bar {
            b.set_position((1000.0 * t / self.end).clamp(0.0, 1000.0) as u64);
            b.reset_eta();
        }
        self.started = Instant::now();
    }

    fn update(&mut self, t: f64, steps: u64) {
        let rate = steps as f64 / self.started.elapsed().as_secs_f64().max(1e-9);
        let msg = format!(
            "t = {t:.4} / {:.4} s, {steps} steps, {rate:.1} steps/s",
            self.end
        );
        match &self.bar {
            Some(b) => {
                b.set_position((1000.0 * t / self.end).clamp(0.0, 1000.0) as u64);
                b.set_message(msg);
            }
            None => {
                if !self.quiet && self.last_line.elapsed().as_secs_f64() >= 10.0 {
                    let left = time_left(self.start, self.end, t, self.started.elapsed());
                    eprintln!("{msg}, about {left:.0} s left");
                    self.last_line = Instant::now();
                }
            }
        }
    }

    /// A line on stderr that does not break the bar.
    fn note(&self, line: &str) {
        if self.quiet {
            return;
        }
        match &self.bar {
            Some(b) => b.println(line),
            None => eprintln!("{line}"),
        }
    }

    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

fn padded<const D: usize>(v: &cushion_kernel::Vector<D>) -> [f64; 3] {
    let mut p = [0.0; 3];
    for (k, x) in p.iter_mut().enumerate().take(D) {
        *x = v[k];
    }
    p
}

struct Writer<'a> {
    out: &'a Path,
    frames: Vec<(f64, String)>,
    outputs: Vec<String>,
}

impl Writer<'_> {
    fn frame<const D: usize, S: LinearSolver>(
        &mut self,
        sim: &Simulation<'_, D, S>,
        failed: bool,
    ) -> Result<(), Failure> {
        let p = sim.particles();
        let position: Vec<[f64; 3]> = p.position().iter().map(padded).collect();
        let velocity: Vec<[f64; 3]> = p.velocity().iter().map(padded).collect();
        let phase: Vec<u8> = p.phase().iter().map(|q| q.0).collect();
        let free: Vec<bool> = p
            .flags()
            .iter()
            .map(|f| f.contains(ParticleFlags::FREE_SURFACE))
            .collect();
        // ρ*/ρ₀ = m n / ρ₀ (Eqs. 6–7): 1 where a particle's kernel sum is its initial one.
        let density_ratio: Vec<f64> = p
            .mass()
            .iter()
            .zip(p.number_density())
            .zip(p.rest_density())
            .map(|((m, n), rho0)| m * n / rho0)
            .collect();
        let k = self.frames.len();
        let name = if failed {
            format!("frames/frame_{k:06}_failed.vtp")
        } else {
            format!("frames/frame_{k:06}.vtp")
        };
        let text = vtk::vtp(&vtk::Frame {
            time: sim.time(),
            step: sim.steps(),
            failed,
            position: &position,
            velocity: &velocity,
            pressure: p.pressure(),
            phase: &phase,
            free_surface: &free,
            density_ratio: &density_ratio,
        });
        output::write_atomic(&self.out.join(&name), text.as_bytes())?;
        self.frames.push((sim.time(), name));
        output::write_atomic(
            &self.out.join("frames.pvd"),
            vtk::pvd(&self.frames).as_bytes(),
        )
    }

    fn snapshot<const D: usize, S: LinearSolver>(
        &mut self,
        scene: &Scene,
        sim: &Simulation<'_, D, S>,
        file: &str,
    ) -> Result<(), Failure> {
        let p = sim.particles();
        let position: Vec<[f64; 2]> = p
            .position()
            .iter()
            .map(|v| {
                let q = padded(v);
                [q[0], q[1]]
            })
            .collect();
        let phase: Vec<u8> = p.phase().iter().map(|q| q.0).collect();
        let title = format!(
            "{}, t = {:.3} s (blue water, orange air)",
            scene.name,
            sim.time()
        );
        draw_layout(
            scene,
            &self.out.join(file),
            &title,
            &position,
            &phase,
            p.pressure(),
            true,
        )?;
        self.outputs.push(file.to_string());
        Ok(())
    }
}

/// Draw particles (a `show` layout or a run snapshot).
pub fn draw_layout(
    scene: &Scene,
    path: &Path,
    title: &str,
    position: &[[f64; 2]],
    phase: &[u8],
    pressure: &[f64],
    with_pressure: bool,
) -> Result<(), Failure> {
    let (lo, hi) = scene
        .wall_bounds()
        .unwrap_or((vec![0.0, 0.0], vec![1.0, 1.0]));
    let pad = 2.0 * scene.spacing;
    let extent = if scene.dimension == 1 {
        ([lo[0] - pad, 0.0], [hi[0] + pad, 1.0])
    } else {
        ([lo[0] - pad, lo[1] - pad], [hi[0] + pad, hi[1] + pad])
    };
    let walls = crate::enclosure::segments(scene);
    plot::snapshot(
        path,
        &plot::Snapshot {
            title,
            position,
            phase,
            pressure,
            extent,
            one_dimensional: scene.dimension == 1,
            with_pressure,
            walls: &walls,
        },
    )
}

fn drive<const D: usize, S: LinearSolver, B: Boundary<D>>(
    ctx: &Context<'_>,
    mut sim: Simulation<'static, D, S>,
    mut plugins: B,
) -> Result<Outcome, Failure> {
    let scene = ctx.scene;
    let probes: Vec<Resolved<D>> = probes::resolve::<D>(scene);
    let mut table = ProbeTable {
        names: scene.probes.iter().map(|p| p.name().to_string()).collect(),
        units: scene
            .probes
            .iter()
            .map(|p| p.unit(scene.dimension))
            .collect(),
        data: Vec::new(),
    };
    let frame_every = scene.output.frame_every.unwrap_or(scene.end_time / 50.0);
    let frames_from = scene.output.frames_from.unwrap_or(0.0);
    let mut next_frame = frames_from;
    let mut snapshots: Vec<f64> = scene.output.snapshots.clone();
    snapshots.sort_by(f64::total_cmp);
    let mut next_snapshot = 0;
    let mut writer = Writer {
        out: ctx.out,
        frames: Vec::new(),
        outputs: Vec::new(),
    };
    let l0 = scene.spacing;
    let p_atm = sim.settings().atmospheric_pressure;
    let mut totals = Totals::default();
    let mut progress = Progress::new(scene.end_time, ctx.quiet);
    let mut clock = WallClock(Instant::now());
    let started = Instant::now();
    let mut outcome = Outcome::Completed;
    let mut last_csv = Instant::now();
    let mut memory = MemoryTrace::default();
    let take_frames = frame_every > 0.0;
    if let Some(c) = ctx.resume {
        restore(&mut sim, c)?;
        for (total, &k) in totals.retired.iter_mut().zip(&c.retired) {
            *total = k;
        }
        progress.start_at(sim.time());
        if c.probe_data.len() % table.width() != 0 {
            return Err(Failure::input(format!(
                "the checkpoint's probe data ({} values) is not whole rows of {}",
                c.probe_data.len(),
                table.width()
            )));
        }
        table.data = c.probe_data.clone();
        writer.frames = c.frames.clone();
        next_frame = c.next_frame;
        // A resume asking for frames more often (`--set output.frame_every=…`) takes its
        // first frame one new interval after the checkpoint, not at the old schedule's next.
        if take_frames {
            let sooner = ((sim.time() / frame_every).floor() + 1.0) * frame_every;
            if sooner < next_frame - 1e-9 {
                next_frame = sooner;
            }
        }
        // And none before `frames_from`.
        next_frame = next_frame.max(frames_from);
        next_snapshot = c.snapshots_taken;
    } else if take_frames && frames_from <= 0.0 {
        writer.frame(&sim, false)?;
        next_frame += frame_every;
    }
    // Until the final summary replaces it, `summary.json` says the run is under way (and how far
    // it got): a run killed outright (SIGKILL, a lost machine) leaves that, not an earlier run's.
    write_running_summary(ctx.out, scene, sim.time(), totals.steps, 0.0)?;
    let mut next_checkpoint = ctx
        .checkpoint_every
        .map(|dt| (sim.time() / dt).floor() * dt + dt);
    #[cfg(feature = "stream")]
    let mut live = match ctx.publish {
        Some(p) => Some(Live::new(p, sim.particles().len(), &table.names)?),
        None => None,
    };
    #[cfg(not(feature = "stream"))]
    if ctx.publish.is_some() {
        return Err(Failure::input(
            "--publish needs the `stream` feature of the cushion host (built without it)",
        ));
    }
    while sim.time() < scene.end_time - 1e-12 {
        if STOP.load(Ordering::Relaxed) {
            outcome = Outcome::Interrupted;
            break;
        }
        let report = match sim.step_timed(&mut plugins, &mut clock) {
            Ok(r) => {
                if r.retired.iter().any(|&k| k > 0) && totals.retired.iter().all(|&k| k == 0) {
                    progress.note(&format!(
                        "t = {:.4} s: a particle left the domain and was retired (numerics.retire_outside); the summary counts them",
                        r.time
                    ));
                }
                if r.speed_limited > 0 && totals.limited.particle_steps == 0 {
                    progress.note(&format!(
                        "t = {:.4} s: {} gas particle(s) slowed to numerics.gas_speed_limit; the summary counts them",
                        r.time, r.speed_limited
                    ));
                }
                totals.add(&r);
                r
            }
            Err(e) => {
                outcome = Outcome::Failed(format!(
                    "step {} at t = {:.6} s failed: {e}",
                    sim.steps() + 1,
                    sim.time()
                ));
                writer.frame(&sim, true)?;
                #[cfg(feature = "stream")]
                if let Some(l) = live.as_mut() {
                    l.publish(
                        &sim,
                        None,
                        None,
                        cushion_stream::FLAG_LAST | cushion_stream::FLAG_FAILED,
                    )?;
                }
                break;
            }
        };
        let output_started = Instant::now();
        let t = sim.time();
        let values: Vec<f64> = probes
            .iter()
            .map(|p| probes::read(p, sim.particles(), sim.gfd(), l0, p_atm))
            .collect();
        #[cfg(feature = "stream")]
        if let Some(l) = live.as_mut() {
            let done = sim.time() >= scene.end_time - 1e-12;
            let flags = if done { cushion_stream::FLAG_LAST } else { 0 };
            l.publish(&sim, Some(&report), Some((t, &values)), flags)?;
        }
        let _ = &report;
        table.push(t, &values);
        if memory.0.is_empty() {
            memory.sample(t, started.elapsed().as_secs_f64());
        }
        if take_frames && t >= next_frame - 1e-9 {
            writer.frame(&sim, false)?;
            while next_frame <= t + 1e-9 {
                next_frame += frame_every;
            }
            // The probes so far, with each frame: a killed run keeps them.
            write_progress(ctx.out, scene, &table, totals.steps, started.elapsed())?;
            last_csv = Instant::now();
            memory.sample(t, started.elapsed().as_secs_f64());
            output::write_atomic(&ctx.out.join("memory.csv"), memory.csv().as_bytes())?;
        }
        while next_snapshot < snapshots.len() && t >= snapshots[next_snapshot] - 1e-9 {
            let file = format!("snapshot_t{:.3}s.png", snapshots[next_snapshot]);
            writer.snapshot(scene, &sim, &file)?;
            next_snapshot += 1;
        }
        if let (Some(every), Some(at)) = (ctx.checkpoint_every, next_checkpoint)
            && t >= at - 1e-9
        {
            checkpoint(
                ctx,
                &sim,
                &table.data,
                &writer.frames,
                next_frame,
                next_snapshot,
                &totals.retired,
            )?;
            next_checkpoint = Some((t / every).floor() * every + every);
        }
        // Keep the probe file current on long runs (rewritten atomically).
        if last_csv.elapsed().as_secs_f64() > 30.0 {
            write_progress(ctx.out, scene, &table, totals.steps, started.elapsed())?;
            last_csv = Instant::now();
        }
        progress.update(t, totals.steps);
        totals.output_ns += output_started.elapsed().as_nanos() as u64;
    }
    progress.finish();
    #[cfg(feature = "stream")]
    if outcome == Outcome::Interrupted
        && let Some(l) = live.as_mut()
    {
        l.publish(&sim, None, None, cushion_stream::FLAG_LAST)?;
    }
    #[cfg(feature = "stream")]
    let stream = live.as_ref().map(|l| StreamSummary {
        name: l.name.clone(),
        every: l.every,
        frames_published: l.publisher.stats().frames,
        frames_no_subscriber_received: l.publisher.stats().unreceived,
    });
    #[cfg(not(feature = "stream"))]
    let stream: Option<StreamSummary> = None;
    let wall = started.elapsed().as_secs_f64();
    table.write_csv(&ctx.out.join("probes.csv"))?;
    writer.outputs.push("probes.csv".into());
    memory.sample(sim.time(), wall);
    if !memory.0.is_empty() {
        output::write_atomic(&ctx.out.join("memory.csv"), memory.csv().as_bytes())?;
        writer.outputs.push("memory.csv".into());
    }
    if !writer.frames.is_empty() {
        writer.outputs.push("frames.pvd".into());
    }
    for (unit, file, label) in [
        ("Pa", "probes_pressure.png", "gauge pressure (Pa)"),
        (
            "Pa absolute",
            "probes_absolute_pressure.png",
            "absolute pressure (Pa)",
        ),
        ("m", "probes_position.png", "position (m)"),
        ("J/m²", "probes_energy.png", "energy (J/m²)"),
        ("J/m", "probes_energy.png", "energy (J per m of depth)"),
        ("J", "probes_energy.png", "energy (J)"),
    ] {
        let series: Vec<plot::Series<'_>> = table
            .names
            .iter()
            .enumerate()
            .filter(|(k, _)| table.units[*k] == unit)
            .map(|(k, name)| plot::Series {
                label: name,
                points: table.rows().map(|(t, v)| (t, v[k])).collect(),
            })
            .collect();
        if !series.is_empty() && !table.is_empty() {
            plot::lines_only(
                &ctx.out.join(file),
                &format!("{}: probes", scene.name),
                "t (s)",
                label,
                &series,
            )?;
            writer.outputs.push(file.into());
        }
    }
    let mut particles = BTreeMap::new();
    for (k, ph) in scene.phases.iter().enumerate() {
        let n = sim
            .particles()
            .phase()
            .iter()
            .filter(|q| q.0 as usize == k)
            .count();
        particles.insert(ph.name.clone(), n);
    }
    let retired: BTreeMap<String, Retired> = scene
        .phases
        .iter()
        .zip(totals.retired)
        .filter(|(_, k)| sim.settings().retire_outside || *k > 0)
        .map(|(ph, k)| {
            let now = particles.get(&ph.name).copied().unwrap_or(0);
            (
                ph.name.clone(),
                Retired {
                    particles: k,
                    share_of_initial: k as f64 / (now + k).max(1) as f64,
                },
            )
        })
        .collect();
    let stage_total: u64 = totals.stage_ns.iter().sum::<u64>() + totals.output_ns;
    let steps = totals.steps.max(1) as f64;
    let summary = Summary {
        scene: &scene.name,
        description: &scene.description,
        origin: ctx.origin,
        dimension: scene.dimension,
        spacing_m: l0,
        status: match outcome {
            Outcome::Completed => "completed",
            Outcome::Interrupted => "interrupted",
            Outcome::Failed(_) => "failed",
        },
        error: match &outcome {
            Outcome::Failed(e) => Some(e.clone()),
            _ => None,
        },
        particles_total: sim.particles().len(),
        particles,
        retired,
        effects: scene.effects.iter().map(|e| e.name()).collect(),
        resumed_from: ctx.resume.map(|c| ResumedFrom {
            time_s: c.time,
            step: c.steps,
        }),
        steps: totals.steps,
        simulated_time_s: sim.time(),
        end_time_s: scene.end_time,
        wall_time_s: wall,
        ms_per_step: 1e3 * wall / steps,
        stages: Stage::ALL
            .iter()
            .map(|s| s.name())
            .zip(totals.stage_ns)
            .chain([("output", totals.output_ns)])
            .map(|(stage, ns)| StageTime {
                stage,
                ms_per_step: ns as f64 * 1e-6 / steps,
                share: ns as f64 / stage_total.max(1) as f64,
            })
            .collect(),
        solver: SolverSummary {
            kind: scene.solver.kind,
            mean_iterations: totals.iterations as f64 / steps,
            max_iterations: totals.max_iterations,
            max_residual: totals.max_residual,
        },
        largest_speed_m_per_s: totals.max_speed,
        largest_eos_gap: totals.max_eos_gap,
        droplets: sim
            .settings()
            .marks_droplets()
            .then(|| totals.droplets.per_step(steps)),
        bubbles: sim
            .settings()
            .marks_bubbles()
            .then(|| totals.bubbles.per_step(steps)),
        gas_speed_limited: sim.settings().gas_speed_limit.map(|limit| SpeedLimited {
            limit_m_per_s: limit,
            counted: totals.limited,
        }),
        wall_guard: scene.walls.guard.map(|gap| WallGuarded {
            gap_l0: gap,
            counted: totals.constrained,
        }),
        cavity_rim: (scene.has(Effect::FreeSurface)
            && scene.phases.iter().any(|p| p.gas.is_some()))
        .then_some(CavityRim {
            counted: totals.cavity_rows,
            largest_gap_pa: totals.largest_cavity_gap,
        }),
        energy_budget: {
            let volume = l0.powi(D as i32);
            let [liquid, gas, collisions, limit, shifting, constraints] =
                totals.energy.map(|e| e * volume);
            EnergyBudget {
                projection_liquid_j: liquid,
                projection_gas_j: gas,
                collisions_j: collisions,
                speed_limit_j: limit,
                shifting_j: shifting,
                constraints_j: constraints,
                projection_added_steps: totals.projection_added_steps,
            }
        },
        gas_level_shift: sim.settings().closed_gas_volume.then_some(LevelShift {
            total_pa: totals.level_shift,
            largest_step_pa: totals.largest_level_shift,
        }),
        mps_rows: totals.mps_rows.per_step(steps),
        probes_last: table
            .names
            .iter()
            .enumerate()
            .filter_map(|(k, n)| table.last().map(|(_, v)| (n.clone(), v[k])))
            .collect(),
        frames: writer.frames.len(),
        outputs: writer.outputs.clone(),
        validation: scene
            .validation
            .iter()
            .map(|c| {
                let column = table.names.iter().position(|n| *n == c.probe);
                let value = column.and_then(|k| statistic(&table, k, c));
                CheckResult {
                    metric: c.metric.clone(),
                    probe: c.probe.clone(),
                    value,
                    reference: c.reference,
                    relative_error: value.map(|v| v / c.reference - 1.0),
                    source: c.source.clone(),
                }
            })
            .collect(),
        stream,
        memory: memory.summary(sim.particles().len()),
    };
    let json = serde_json::to_string_pretty(&summary)
        .map_err(|e| Failure::run(format!("cannot encode the summary: {e}")))?;
    output::write_atomic(&ctx.out.join("summary.json"), json.as_bytes())?;
    if !ctx.quiet {
        print_summary(&summary, ctx.out);
    }
    Ok(outcome)
}

/// The probes so far (`probes.csv`) and the summary of a run still going: `status = "running"`,
/// how far it got (t, steps, wall time). The readers of a summary (`compare`, `ensemble`) read
/// these fields of a finished one too.
fn write_progress(
    out: &Path,
    scene: &Scene,
    table: &ProbeTable,
    steps: u64,
    wall: std::time::Duration,
) -> Result<(), Failure> {
    table.write_csv(&out.join("probes.csv"))?;
    let t = table.last().map_or(0.0, |(t, _)| t);
    write_running_summary(out, scene, t, steps, wall.as_secs_f64())
}

/// `summary.json` saying the run is under way at `simulated_time_s`.
fn write_running_summary(
    out: &Path,
    scene: &Scene,
    simulated_time_s: f64,
    steps: u64,
    wall_time_s: f64,
) -> Result<(), Failure> {
    let json = serde_json::json!({
        "scene": scene.name,
        "description": scene.description,
        "dimension": scene.dimension,
        "spacing_m": scene.spacing,
        "status": "running",
        "steps": steps,
        "simulated_time_s": simulated_time_s,
        "end_time_s": scene.end_time,
        "wall_time_s": wall_time_s,
    });
    let text = serde_json::to_string_pretty(&json)
        .map_err(|e| Failure::run(format!("cannot encode the summary: {e}")))?;
    output::write_atomic(&out.join("summary.json"), text.as_bytes())
}

fn print_summary(s: &Summary<'_>, out: &Path) {
    println!(
        "{}: {} after {} steps, t = {:.4} s of {:.4} s, {} particles ({}), {:.1} s wall, {:.2} ms/step",
        s.scene,
        s.status,
        s.steps,
        s.simulated_time_s,
        s.end_time_s,
        s.particles_total,
        s.particles
            .iter()
            .map(|(k, v)| format!("{k} {v}"))
            .collect::<Vec<_>>()
            .join(", "),
        s.wall_time_s,
        s.ms_per_step
    );
    if let Some(r) = &s.resumed_from {
        println!(
            "resumed at t = {:.4} s (step {}): steps, wall time and the counts below are from there on",
            r.time_s, r.step
        );
    }
    if let Some(e) = &s.error {
        println!("error: {e}");
    }
    if let Some(l) = &s.gas_speed_limited {
        let counted = l.counted.describe("slowed", s.steps);
        println!("gas speed limit {} m/s: {counted}", l.limit_m_per_s);
    }
    if let Some(g) = &s.wall_guard {
        let counted = g.counted.describe("put back", s.steps);
        println!("wall guard {} L0: {counted}", g.gap_l0);
    }
    if let Some(c) = s
        .cavity_rim
        .as_ref()
        .filter(|c| c.counted.particle_steps > 0)
    {
        let counted = c.counted.describe("held at the cavity pressure", s.steps);
        println!(
            "cavity rims facing no gas: {counted}, at most {:.0} Pa under the gas's mean",
            c.largest_gap_pa
        );
    }
    let e = &s.energy_budget;
    println!(
        "energy budget: kinetic energy by the projection {:+.4e} (liquids) {:+.4e} (gases), \
         collisions {:+.4e}, speed limit {:+.4e}; potential energy by shifting {:+.4e}; \
         mechanical energy by constraints {:+.4e} {}; the projection added energy in {} of {} steps",
        e.projection_liquid_j,
        e.projection_gas_j,
        e.collisions_j,
        e.speed_limit_j,
        e.shifting_j,
        e.constraints_j,
        crate::scene::energy_unit(s.dimension),
        e.projection_added_steps,
        s.steps
    );
    if let Some(l) = &s.gas_level_shift {
        println!(
            "closed gas volume: pressure level shifted by {:+.1} Pa in all (largest step {:+.2} Pa)",
            l.total_pa, l.largest_step_pa
        );
    }
    for (phase, r) in &s.retired {
        println!(
            "retired (left the domain): {phase} {} particles, {:.3} % of its initial mass",
            r.particles,
            100.0 * r.share_of_initial
        );
    }
    let stages: Vec<String> = s
        .stages
        .iter()
        .map(|t| {
            format!(
                "{} {:.3} ms ({:.0} %)",
                t.stage,
                t.ms_per_step,
                100.0 * t.share
            )
        })
        .collect();
    println!("per stage: {}", stages.join(", "));
    println!(
        "solver: {:.1} iterations/step (max {}), largest residual {:.1e}",
        s.solver.mean_iterations, s.solver.max_iterations, s.solver.max_residual
    );
    for (k, v) in &s.probes_last {
        println!("probe {k} at the end: {v:.6e}");
    }
    for c in &s.validation {
        match (c.value, c.relative_error) {
            (Some(v), Some(e)) => println!(
                "validation: {}: {v:.6e} vs {:.6e} ({:+.3} %){}",
                c.metric,
                c.reference,
                100.0 * e,
                if c.source.is_empty() {
                    String::new()
                } else {
                    format!(", reference: {}", c.source)
                }
            ),
            _ => println!("validation: {}: not reached by the run", c.metric),
        }
    }
    if let Some(st) = &s.stream {
        println!(
            "stream `{}`: {} frames published (every {} steps), {} reached no subscriber",
            st.name, st.frames_published, st.every, st.frames_no_subscriber_received
        );
    }
    if let Some(m) = &s.memory {
        let mib = |b: u64| b as f64 / (1024.0 * 1024.0);
        println!(
            "memory: resident {:.1} MiB after the first step, {:.1} MiB at the end, peak {:.1} MiB ({:.0} bytes per particle)",
            mib(m.rss_first_step_bytes),
            mib(m.rss_end_bytes),
            mib(m.peak_rss_bytes),
            m.peak_bytes_per_particle
        );
    }
    let paraview = if s.outputs.iter().any(|o| o == "frames.pvd") {
        " (ParaView: open frames.pvd)"
    } else {
        ""
    };
    println!(
        "outputs in {}: {}{paraview}",
        out.display(),
        s.outputs.join(", ")
    );
}

/// The default output folder of a scene.
pub fn default_out(scene: &Scene) -> PathBuf {
    crate::default_out(&scene.name)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    /// A resume at 2.25 s of a 3 s run, 0.05 s simulated in 100 s of wall time: 0.7 s left at
    /// that rate is 1 400 s (measured from t = 0 it read 30 s).
    #[test]
    fn time_left_counts_from_where_the_run_started() {
        let left = time_left(2.25, 3.0, 2.3, Duration::from_secs(100));
        assert!((left - 1400.0).abs() < 1e-6, "{left}");
        let fresh = time_left(0.0, 3.0, 1.0, Duration::from_secs(10));
        assert!((fresh - 20.0).abs() < 1e-9, "{fresh}");
    }
}
