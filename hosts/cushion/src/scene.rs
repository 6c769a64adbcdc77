//! Scene files: what a run simulates, in TOML, SI units throughout. The field-by-field
//! reference is `docs/scenes.md`; the built-in scenes in `hosts/cushion/scenes/` are worked
//! examples.
//!
//! Parsing (`Scene::parse`) checks syntax, types and unknown fields; `Scene::validate` checks
//! every value and their consistency and returns *all* problems, each naming the field, the
//! value and why it is refused.

use std::fmt;

use serde::{Deserialize, Serialize};

/// Most particles a scene may ask for (about 2 GB of state at ≈ 3 kB per particle).
pub const MAX_PARTICLES: usize = 1_000_000;

/// A whole scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Short name (output folder, plot titles).
    pub name: String,
    /// One line on what the scene is.
    #[serde(default)]
    pub description: String,
    /// 1 (a tube along x) or 2 (the x–y plane, y up).
    pub dimension: u8,
    /// Initial particle spacing L0 (m).
    pub spacing: f64,
    /// Simulated time at the end (s); every run starts at t = 0 (motion laws too).
    pub end_time: f64,
    /// The effects to simulate; everything not listed is off and costs nothing.
    pub effects: Vec<Effect>,
    /// Gravitational acceleration (m/s², one component per dimension). Default: 9.81 m/s²
    /// along −y in 2D, none in 1D. Used only with the `gravity` effect.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gravity: Option<Vec<f64>>,
    /// The fluids; a particle's phase is the index of its phase here.
    pub phases: Vec<Phase>,
    /// The solid walls.
    pub walls: Walls,
    /// The tank frame of a shake table: the walls stay fixed and the table's acceleration acts
    /// as a body force (needs the `frame-acceleration` effect).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frame: Option<TableFrame>,
    /// Where the free surface meets the atmosphere (needs the `free-surface` effect; default:
    /// everywhere).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub free_surface: Option<FreeSurface>,
    /// Fluid regions, filled on the lattice `min + (k + ½) L0`.
    pub fluid: Vec<FluidRegion>,
    /// What to measure.
    #[serde(default)]
    pub probes: Vec<Probe>,
    /// Δt rule.
    pub time_step: TimeStepRule,
    /// Linear solver of the pressure equation.
    #[serde(default)]
    pub solver: Solver,
    /// Method parameters (defaults: the kernel's).
    #[serde(default)]
    pub numerics: Numerics,
    /// What to write, and how often.
    #[serde(default)]
    pub output: Output,
    /// Reference values (analytic or published) the run's probes are compared with; the
    /// summary reports each value, reference and error.
    #[serde(default)]
    pub validation: Vec<Check>,
}

/// One validation metric: a probe statistic against a reference value.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Check {
    /// What is compared (free text, e.g. "mean air pressure at 3 s").
    pub metric: String,
    /// The probe's name.
    pub probe: String,
    /// `at` (the value at `time`, interpolated between steps), `max` or `min` (over the window
    /// `from` to `to`).
    pub statistic: Statistic,
    /// For `at`: the time (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time: Option<f64>,
    /// For `max`/`min`: the window start (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from: Option<f64>,
    /// For `max`/`min`: the window end (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to: Option<f64>,
    /// The reference value, in the probe's unit.
    pub reference: f64,
    /// Where the reference comes from (e.g. "Eq. 26 and Eq. 18").
    #[serde(default)]
    pub source: String,
}

/// A statistic of a probe's history.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Statistic {
    /// The value at a time.
    At,
    /// The largest value over a window.
    Max,
    /// The smallest value over a window.
    Min,
}

/// An effect a scene may switch on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Effect {
    /// Gravity (the `gravity` vector).
    Gravity,
    /// Viscous stress (each phase's `viscosity`; harmonic mean across phases, Eq. A11).
    Viscosity,
    /// More than one phase (the density-weighted operators of Eqs. 12–13).
    SecondPhase,
    /// Compressible gas phases (the polytropic law, Eqs. 17–24).
    Compressibility,
    /// Walls moved by a motion law (`walls.motions`).
    MovingWalls,
    /// Free-surface detection (the arc method) with the atmospheric pressure on it.
    FreeSurface,
    /// Fickian particle shifting (Lind et al. 2012).
    Shifting,
    /// The collision guard between approaching particles (Koshizuka et al. 1998).
    Collision,
    /// No tension in incompressible phases: pressures below the lowest ambient pressure (the
    /// atmosphere, or a gas below it) are raised to it.
    NoTension,
    /// The tank frame of a shake table (`[frame]`): body force `−ẍ_t(t)` on every particle.
    FrameAcceleration,
}

impl Effect {
    /// The name used in scene files.
    pub fn name(self) -> &'static str {
        match self {
            Effect::Gravity => "gravity",
            Effect::Viscosity => "viscosity",
            Effect::SecondPhase => "second-phase",
            Effect::Compressibility => "compressibility",
            Effect::MovingWalls => "moving-walls",
            Effect::FreeSurface => "free-surface",
            Effect::Shifting => "shifting",
            Effect::Collision => "collision",
            Effect::NoTension => "no-tension",
            Effect::FrameAcceleration => "frame-acceleration",
        }
    }
}

/// One fluid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Phase {
    /// Name, used by fluid regions and probes.
    pub name: String,
    /// Reference density ρ₀ (kg/m³).
    pub density: f64,
    /// Dynamic viscosity μ (Pa·s).
    #[serde(default)]
    pub viscosity: f64,
    /// A gas: compressible by the polytropic law. Absent: incompressible.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gas: Option<Gas>,
}

/// The polytropic law `p/ρⁿ = p₀/ρ₀ⁿ` of a gas phase.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gas {
    /// Polytropic index n (1.0 isothermal … 1.4 adiabatic air).
    pub index: f64,
    /// Absolute pressure p₀ at the reference density (Pa).
    #[serde(default = "atmosphere")]
    pub reference_pressure: f64,
}

fn atmosphere() -> f64 {
    101_325.0
}

/// Velocity condition on the walls.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SlipKind {
    /// No-slip (default).
    #[default]
    NoSlip,
    /// Free-slip.
    FreeSlip,
}

/// The walls: boxes and polylines in 2D, points in 1D.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Walls {
    /// Velocity condition (2D).
    #[serde(default)]
    pub slip: SlipKind,
    /// 2D rectangular tanks. Walls are numbered in the order added: a closed box adds bottom,
    /// right, top, left; an open one left, bottom, right.
    #[serde(default)]
    pub boxes: Vec<WallBox>,
    /// 2D polylines, fluid on the left of each segment.
    #[serde(default)]
    pub polylines: Vec<Polyline>,
    /// 1D walls (points), numbered in order.
    #[serde(default)]
    pub points: Vec<WallPoint>,
    /// Wall motions (needs the `moving-walls` effect).
    #[serde(default)]
    pub motions: Vec<Motion>,
    /// Keep particles at least this many L0 inside the walls (2D; a collision guard).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub guard: Option<f64>,
}

/// A rectangular tank.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallBox {
    /// Lower-left corner (m).
    pub min: Vec<f64>,
    /// Upper-right corner (m).
    pub max: Vec<f64>,
    /// No lid.
    #[serde(default)]
    pub open_top: bool,
}

/// Where the `free-surface` effect may flag particles.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FreeSurface {
    /// Boxes where the fluid may meet the atmosphere: a free-surface particle outside all of
    /// them bounds a cavity in a sealed container and takes the gas's mean pressure instead of
    /// the atmospheric. For a scene with an open tank and a sealed one: the open tank. At most
    /// 8; empty: the atmosphere everywhere.
    #[serde(default)]
    pub regions: Vec<Region>,
}

/// An axis-aligned box.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Region {
    /// Lower-left corner (m).
    pub min: Vec<f64>,
    /// Upper-right corner (m).
    pub max: Vec<f64>,
}

/// A chain of walls.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Polyline {
    /// Corner points (m).
    pub points: Vec<Vec<f64>>,
    /// Join the last point back to the first.
    #[serde(default)]
    pub closed: bool,
}

/// A 1D wall.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallPoint {
    /// Rest position (m).
    pub x: f64,
    /// Which side the fluid is on.
    pub fluid: Side,
}

/// Side of a 1D wall.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Side {
    /// Larger x.
    Right,
    /// Smaller x.
    Left,
}

/// A wall moved by a law.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Motion {
    /// Index of the wall (see [`Walls`] for the numbering).
    pub wall: usize,
    /// Direction of travel (2D; unit length not required). 1D walls move along x.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub direction: Option<Vec<f64>>,
    /// The displacement law.
    pub law: MotionLaw,
}

/// The motion of the table under a tank solved in its own frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableFrame {
    /// Direction of the table motion (one component per dimension).
    pub direction: Vec<f64>,
    /// The table's displacement law.
    pub law: MotionLaw,
}

/// Displacement x(t) of a moving wall (or table) from its rest position (m).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum MotionLaw {
    /// `x = velocity · t`.
    Linear {
        /// Velocity (m/s).
        velocity: f64,
    },
    /// `x = amplitude · sin(ω t)`.
    Sinusoid {
        /// Amplitude (m).
        amplitude: f64,
        /// Angular frequency ω (rad/s).
        omega: f64,
    },
    /// The paper's shake-table law `x = −A(t) sin ωt`, `A = amplitude · t / ramp` up to `ramp`,
    /// then `amplitude`.
    RampedSinusoid {
        /// Final amplitude A₀ (m).
        amplitude: f64,
        /// Angular frequency ω (rad/s).
        omega: f64,
        /// Ramp duration t_r (s).
        ramp: f64,
    },
    /// A displacement time series from a CSV file (columns t in s, x in m; a header line is
    /// allowed), through a natural cubic spline for smooth velocity and acceleration. A relative
    /// path is relative to the scene file's folder.
    Samples {
        /// The CSV file.
        file: String,
    },
}

/// A box of fluid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FluidRegion {
    /// Phase name.
    pub phase: String,
    /// Lower corner (m).
    pub min: Vec<f64>,
    /// Upper corner (m).
    pub max: Vec<f64>,
    /// Initial velocity at `min` (m/s); default at rest.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<Vec<f64>>,
    /// Initial velocity gradient G (1/s, one row per velocity component): the velocity at `x`
    /// is `velocity + G (x − min)` (a gas already compressing uniformly). Default: uniform.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity_gradient: Option<Vec<Vec<f64>>>,
}

/// A measurement, sampled after every step into `probes.csv`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Probe {
    /// Gauge pressure at a point (Pa), typically on a wall: the kernel-weighted average over
    /// particles within `radius` of each one's pressure extrapolated to the point with its GFD
    /// gradient; 0 when no particle is near (dry).
    Pressure {
        /// Column name.
        name: String,
        /// The point (m).
        point: Vec<f64>,
        /// Averaging radius (m); default 2.1 L0.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        radius: Option<f64>,
    },
    /// Mean gauge pressure (Pa) of the particles of `phase` inside the box `[min, max]` (an
    /// air pocket's area average); 0 when none is inside.
    PocketPressure {
        /// Column name.
        name: String,
        /// Phase name.
        phase: String,
        /// Lower corner (m).
        min: Vec<f64>,
        /// Upper corner (m).
        max: Vec<f64>,
    },
    /// The entrapped air pocket: the particles of the gas `phase` are split into connected
    /// regions (two particles are connected when closer than 1.5 L0, so a water layer one
    /// particle thick separates regions); the main body is the largest, a pocket any other
    /// region of at least 4 particles, enclosed by water and walls. Reads the largest pocket's
    /// mean gauge pressure (Pa) or its volume (m^d from the gas's state, `L0^d ρ₀/ρ` per
    /// particle); 0 while there is none.
    EntrappedAir {
        /// Column name.
        name: String,
        /// Phase name (a gas).
        phase: String,
        /// `pressure` or `volume`.
        quantity: PocketQuantity,
    },
    /// Mean absolute pressure (Pa) of every particle of `phase`.
    MeanPressure {
        /// Column name.
        name: String,
        /// Phase name.
        phase: String,
    },
    /// Energy of the particles of `phase` (J per metre of depth in 2D, J/m² in 1D, J in 3D),
    /// each particle's mass taken as ρ₀ L0^d: `kinetic`, Σ m|v|²/2, or `mechanical`, that plus
    /// the potential energy of gravity, −Σ m g·r (zero at the origin; none without the
    /// `gravity` effect). In the walls' frame: a frame acceleration's work is not counted.
    Energy {
        /// Column name.
        name: String,
        /// Phase name.
        phase: String,
        /// What is read.
        quantity: EnergyQuantity,
    },
    /// The front of `phase` along x (m): the largest x of its particles plus L0/2.
    Front {
        /// Column name.
        name: String,
        /// Phase name.
        phase: String,
    },
    /// Elevation of `phase` at `x` (m, 2D): the highest of its particles within L0 of x, plus
    /// L0/2; 0 when none.
    SurfaceElevation {
        /// Column name.
        name: String,
        /// Phase name.
        phase: String,
        /// Where (m).
        x: f64,
    },
}

/// What an [`Probe::Energy`] probe reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EnergyQuantity {
    /// Σ m|v|²/2.
    Kinetic,
    /// Kinetic plus gravity's potential, −Σ m g·r.
    Mechanical,
}

/// What an [`Probe::EntrappedAir`] probe reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PocketQuantity {
    /// Mean gauge pressure (Pa).
    Pressure,
    /// Volume (m^d) by the polytropic law: L0^d ρ₀/ρ per particle, ρ of its pressure.
    Volume,
    /// Volume (m^d) from the particles' spacing: L0^d ρ₀/ρ* per particle, ρ* = m n its kernel
    /// sum (Eq. 6) with its mass by Eq. 7; set against `volume` it tests the polytropic law.
    KernelVolume,
}

impl Probe {
    /// The column name.
    pub fn name(&self) -> &str {
        match self {
            Probe::Pressure { name, .. }
            | Probe::PocketPressure { name, .. }
            | Probe::EntrappedAir { name, .. }
            | Probe::MeanPressure { name, .. }
            | Probe::Energy { name, .. }
            | Probe::Front { name, .. }
            | Probe::SurfaceElevation { name, .. } => name,
        }
    }

    /// The phase it reads, if it reads one.
    pub fn phase(&self) -> Option<&str> {
        match self {
            Probe::Pressure { .. } => None,
            Probe::PocketPressure { phase, .. }
            | Probe::EntrappedAir { phase, .. }
            | Probe::MeanPressure { phase, .. }
            | Probe::Energy { phase, .. }
            | Probe::Front { phase, .. }
            | Probe::SurfaceElevation { phase, .. } => Some(phase),
        }
    }

    /// The unit of its values in a scene of `dimension` (a 2D volume is per metre of depth).
    pub fn unit(&self, dimension: u8) -> &'static str {
        match self {
            Probe::Pressure { .. } | Probe::PocketPressure { .. } => "Pa",
            // The one absolute pressure among the probes: its own unit, so that probes.csv's
            // header and the plots keep it apart from the gauge pressures.
            Probe::MeanPressure { .. } => "Pa absolute",
            Probe::EntrappedAir {
                quantity: PocketQuantity::Pressure,
                ..
            } => "Pa",
            Probe::EntrappedAir {
                quantity: PocketQuantity::Volume | PocketQuantity::KernelVolume,
                ..
            } => {
                if dimension == 2 {
                    "m²"
                } else {
                    "m"
                }
            }
            Probe::Front { .. } | Probe::SurfaceElevation { .. } => "m",
            Probe::Energy { .. } => energy_unit(dimension),
        }
    }
}

/// The unit of an energy in a scene of `dimension`: J per m² of cross-section in 1D, per metre
/// of depth in 2D, J in 3D.
pub fn energy_unit(dimension: u8) -> &'static str {
    match dimension {
        1 => "J/m²",
        2 => "J/m",
        _ => "J",
    }
}

/// How Δt is chosen.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "rule", rename_all = "kebab-case", deny_unknown_fields)]
pub enum TimeStepRule {
    /// A fixed Δt (s).
    Fixed {
        /// Δt (s).
        dt: f64,
    },
    /// `Δt = min(max_dt, courant · L0 / v_max)` (paper Eq. 11).
    Courant {
        /// Largest Δt (s).
        max_dt: f64,
        /// Courant number (default 0.2).
        #[serde(default = "courant")]
        courant: f64,
    },
}

fn courant() -> f64 {
    0.2
}

/// The pressure equation's linear solver.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Solver {
    /// Which solver.
    #[serde(default)]
    pub kind: SolverKind,
    /// Relative residual to stop at (Krylov solvers).
    #[serde(default = "tolerance")]
    pub tolerance: f64,
    /// Iterations before giving up (Krylov solvers).
    #[serde(default = "max_iterations")]
    pub max_iterations: u32,
    /// Threads of the GFD fits (default 1; the coefficients, hence the run, are bit-identical
    /// whatever the count).
    #[serde(default = "threads")]
    pub threads: usize,
}

fn threads() -> usize {
    1
}

fn tolerance() -> f64 {
    1e-8
}

fn max_iterations() -> u32 {
    2000
}

impl Default for Solver {
    fn default() -> Self {
        Self {
            kind: SolverKind::default(),
            tolerance: tolerance(),
            max_iterations: max_iterations(),
            threads: threads(),
        }
    }
}

/// Linear solvers.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SolverKind {
    /// The kernel's BiCGSTAB with ILU(0) (default).
    #[default]
    BicgstabIlu0,
    /// The kernel's BiCGSTAB with Jacobi.
    BicgstabJacobi,
    /// faer's sparse LU.
    FaerLu,
    /// BiCGSTAB preconditioned by a smoothed-aggregation algebraic multigrid V-cycle.
    BicgstabAmg,
}

/// Method parameters; each defaults to the kernel's `StepSettings::water`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Numerics {
    /// Source of the pressure equation: `mixed` (default), `divergence`, `density` (the
    /// paper's Eq. 5) or `relaxed-density`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<SourceKind>,
    /// α of the `mixed` and `relaxed-density` sources (default 0.01).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha: Option<f64>,
    /// α of the gas rows' pull toward the kernel-sum density (default: `alpha`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gas_alpha: Option<f64>,
    /// Relaxation time τ (s) of the `mixed` and `relaxed-density` sources' density term: each
    /// step's α is Δt/τ (at most 1), for the gas rows' pull too, instead of the fixed `alpha`
    /// (`StepSettings::relaxation_time`; not with `gas_alpha`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub relaxation_time: Option<f64>,
    /// EOS closure of the gas rows: `tangent` (default) or `linearised` (the paper's Eq. 21).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub closure: Option<ClosureKind>,
    /// Time weight θ of the pressure in (0, 1] (default 1, the paper's scheme).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pressure_theta: Option<f64>,
    /// Shift gas particles too (with the `shifting` effect).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shift_gas: Option<bool>,
    /// The PPE source's velocity divergence over neighbours of the particle's own phase only
    /// (default false; see `StepSettings::phase_divergence`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phase_divergence: Option<bool>,
    /// With `phase_divergence`: the own-phase sum renormalised to be exact for a linear
    /// velocity field (default false; see `StepSettings::phase_divergence_renormalised`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phase_divergence_renormalised: Option<bool>,
    /// Filter the density error of the PPE's density term over the neighbours (default false;
    /// see `StepSettings::density_filter`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub density_filter: Option<bool>,
    /// A particle faster than this stops the run as blowing up (m/s; default 100).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_speed: Option<f64>,
    /// Retire particles that leave the neighbour-search domain (spray thrown over an open
    /// tank's wall) instead of stopping the run; the summary counts them by phase (default
    /// false: leaving the domain is an error). See `StepSettings::retire_outside`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub retire_outside: Option<bool>,
    /// Neighbours per particle the buffers hold (default 64 in 2D, 24 in 1D).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_neighbours: Option<usize>,
    /// Offset (L0) below which a GFD neighbour counts as on an axis in the orthant test
    /// (default 0.5; see `GfdSettings::orthant_tolerance`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orthant_tolerance: Option<f64>,
    /// Distance (L0) below which a GFD neighbour's least-squares weight is held at its value
    /// there (default 0: off; see `GfdSettings::weight_floor`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weight_floor: Option<f64>,
    /// The orthant tolerance of gas rows (L0) where it differs from `orthant_tolerance`
    /// (default 1e-9; see `StepSettings::gas_orthant_tolerance`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gas_orthant_tolerance: Option<f64>,
    /// Order of the particles in memory at the start: `regions` (default: region by region,
    /// row by row) or `z-order` (along a Morton curve over the whole scene, so that particles
    /// near in space are near in memory).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub order: Option<ParticleOrder>,
    /// Neighbours of another phase are kept only within this radius (L0; default 1.5, the
    /// first layer); 3.1 (the largest support an ill-conditioned stencil is enlarged to) or
    /// more keeps every neighbour, as the paper's Eqs. 12–13 (see
    /// `StepSettings::cross_phase_radius`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cross_phase_radius: Option<f64>,
    /// The gas rows' cross-phase radius in L0, where it differs from `cross_phase_radius`
    /// (then the liquid rows' only); 3.1 or more keeps every neighbour (default: the same;
    /// see `StepSettings::gas_cross_phase_radius`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gas_cross_phase_radius: Option<f64>,
    /// Which neighbours the density sum of Eq. 6 counts: `own-phase-liquids` (default),
    /// `all-phases` (the paper's Eq. 6) or `own-phase` (see `StepSettings::phase_density`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phase_density: Option<PhaseDensityKind>,
    /// With the `shifting` effect: count every phase in the concentration and shift particles
    /// next to another phase freely, so gaps opening between the phases close (default false;
    /// see `Shifting::across_phases`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shift_across_phases: Option<bool>,
    /// `shift_across_phases` for the gas particles only (with `shift_gas`): a gas particle
    /// counts every phase and is shifted freely next to the liquid; the liquid keeps to its own
    /// (default false; see `Shifting::gas_across_phases`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shift_gas_across_phases: Option<bool>,
    /// With the `shifting` effect: the coefficient A of the shift `D = A h |v| Δt` (default 2,
    /// Lind et al. use 1–6; at most 10; see `Shifting::coefficient`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shifting_coefficient: Option<f64>,
    /// The gas particles' own coefficient A (with `shift_gas`; default: `shifting_coefficient`;
    /// at most 10; see `Shifting::gas_coefficient`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gas_shifting_coefficient: Option<f64>,
    /// Replace a PPE row whose GFD Laplacian has a negative weight by the MPS Laplacian, whose
    /// weights are all positive (default false; see `StepSettings::m_matrix_guard`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub m_matrix_guard: Option<bool>,
    /// Speed limit of gas particles (m/s; default none): a faster gas particle is slowed to it
    /// after the projection, and the summary counts how often (see
    /// `StepSettings::gas_speed_limit`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gas_speed_limit: Option<f64>,
    /// Gas velocity smoothing ε in [0, 1] (default none; 0 is none, so a scene's smoothing
    /// can be switched off with `--set numerics.gas_smoothing=0`): after the projection each
    /// gas particle's velocity moves the fraction ε toward the kernel-weighted mean of its
    /// neighbours' (see `StepSettings::gas_smoothing`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gas_smoothing: Option<f64>,
    /// A liquid particle with fewer neighbours of its own phase than this is a droplet in
    /// another phase: its pressure row drops the source (default 0, off; see
    /// `StepSettings::droplet_below`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub droplet_below: Option<usize>,
    /// A gas particle with fewer neighbours of its own phase than this is a bubble, carried by
    /// the liquid around it (default 0, off; see `StepSettings::bubble_below`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bubble_below: Option<usize>,
    /// A liquid particle in a connected cluster of its phase of fewer particles than this is a
    /// droplet, as by `droplet_below` (default 0, off; see
    /// `StepSettings::droplet_cluster_below`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub droplet_cluster_below: Option<usize>,
    /// A gas particle in a connected cluster of its phase of fewer particles than this is a
    /// bubble, as by `bubble_below` (default 0, off; see
    /// `StepSettings::bubble_cluster_below`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bubble_cluster_below: Option<usize>,
    /// A gas particle becomes a bubble only once `bubble_below` or `bubble_cluster_below` has
    /// held for it this long, in s (default 0, at once; see `StepSettings::bubble_after`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bubble_after: Option<f64>,
    /// A gas particle within one spacing of a wall is never a bubble (default false; see
    /// `StepSettings::bubble_off_walls`). Needs `bubble_below` or `bubble_cluster_below`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bubble_off_walls: Option<bool>,
    /// A bubble's pressure row keeps the liquid's divergence source (default false; see
    /// `StepSettings::bubble_divergence`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bubble_divergence: Option<bool>,
    /// Droplets are carried by the gas around them but do not displace it (default false; see
    /// `StepSettings::droplet_one_way`). Needs `droplet_below` or `droplet_cluster_below`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub droplet_one_way: Option<bool>,
    /// The gas fills what the liquid leaves of a closed, rigid container: its total volume is
    /// held by a uniform pressure shift after each solve (default false; see
    /// `StepSettings::closed_gas_volume`). Not with a free surface, moving walls or
    /// `retire_outside`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub closed_gas_volume: Option<bool>,
    /// A cross-phase pair's density as the mean along the segment between them (default
    /// false; see `StepSettings::interface_fraction`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub interface_fraction: Option<bool>,
}

/// Which neighbours the density sum counts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PhaseDensityKind {
    /// Every neighbour (the paper's Eq. 6).
    AllPhases,
    /// Liquids their own phase, gases every phase.
    OwnPhaseLiquids,
    /// Every particle its own phase.
    OwnPhase,
}

/// Order of the particles in memory at the start.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ParticleOrder {
    /// Region by region, row by row.
    Regions,
    /// Along a Morton (z-order) curve.
    ZOrder,
}

/// PPE sources.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SourceKind {
    /// Divergence plus relaxed density.
    Mixed,
    /// Velocity divergence.
    Divergence,
    /// The paper's density source.
    Density,
    /// Relaxed density.
    RelaxedDensity,
}

/// EOS closures.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ClosureKind {
    /// Tangent at the current pressure.
    Tangent,
    /// The paper's linearisation about the initial state.
    Linearised,
}

/// Output cadence.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Output {
    /// Simulated time between ParaView frames (s); 0: no frames. Default: 1/50 of the run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frame_every: Option<f64>,
    /// Simulated time of the first ParaView frame (s): frames every `frame_every` from then on,
    /// none before (default 0: from the start), for a close look at a late event without
    /// writing the whole run at that rate.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frames_from: Option<f64>,
    /// Times (s) of PNG particle snapshots coloured by phase and pressure.
    #[serde(default)]
    pub snapshots: Vec<f64>,
}

/// One problem in a scene: the field, its value, and why it is refused.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SceneError {
    /// Dotted path of the field (`fluid[1].min`).
    pub field: String,
    /// The value as written.
    pub value: String,
    /// Why it is refused.
    pub problem: String,
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} = {}: {}", self.field, self.value, self.problem)
    }
}

impl Scene {
    /// Parse a scene from TOML text (syntax, types, unknown fields).
    pub fn parse(text: &str) -> Result<Scene, SceneError> {
        toml::from_str(text).map_err(|e| syntax_error(&e, text))
    }

    /// Parse TOML text, applying `key=value` overrides (dotted paths, array items by index:
    /// `time_step.max_dt=5e-4`, `probes.0.point=[3.22, 0.2]`) before reading it.
    pub fn parse_with(text: &str, overrides: &[String]) -> Result<Scene, SceneError> {
        let mut table: toml::Table = text.parse().map_err(|e| syntax_error(&e, text))?;
        for o in overrides {
            apply_override(&mut table, o)?;
        }
        let text = toml::to_string(&table).map_err(|e| SceneError {
            field: "--set".into(),
            value: overrides.join(" "),
            problem: e.to_string(),
        })?;
        Scene::parse(&text)
    }

    /// The scene as TOML.
    pub fn to_toml(&self) -> String {
        // Every field is a plain value, map or sequence: serialisation cannot fail.
        toml::to_string(self).unwrap_or_default()
    }

    /// Make the sample files' relative paths relative to `folder` (the scene file's).
    pub fn resolve_paths(&mut self, folder: &std::path::Path) {
        let fix = |law: &mut MotionLaw| {
            if let MotionLaw::Samples { file } = law {
                let p = std::path::Path::new(file.as_str());
                if p.is_relative() {
                    *file = folder.join(p).display().to_string();
                }
            }
        };
        for m in &mut self.walls.motions {
            fix(&mut m.law);
        }
        if let Some(f) = &mut self.frame {
            fix(&mut f.law);
        }
    }

    /// Whether `effect` is on.
    pub fn has(&self, effect: Effect) -> bool {
        self.effects.contains(&effect)
    }

    /// The index of the phase called `name`.
    pub fn phase_index(&self, name: &str) -> Option<usize> {
        self.phases.iter().position(|p| p.name == name)
    }

    /// The gravity vector (m/s²).
    pub fn gravity_vector(&self) -> Vec<f64> {
        match &self.gravity {
            Some(g) => g.clone(),
            None if self.dimension == 2 => vec![0.0, -9.81],
            None => vec![0.0; self.dimension as usize],
        }
    }

    /// The number of lattice sites of each fluid region (the particles it will hold).
    pub fn region_counts(&self) -> Vec<usize> {
        // In floating point, saturating: a huge region (or a tiny spacing) must read as huge,
        // not wrap around.
        self.fluid
            .iter()
            .map(|r| {
                let n: f64 = r
                    .min
                    .iter()
                    .zip(&r.max)
                    .map(|(a, b)| ((b - a) / self.spacing).round().max(0.0))
                    .product();
                if n.is_nan() {
                    0
                } else {
                    n.min(usize::MAX as f64) as usize
                }
            })
            .collect()
    }

    /// The bounding box of the walls at rest (m), per axis; `None` without walls.
    pub fn wall_bounds(&self) -> Option<(Vec<f64>, Vec<f64>)> {
        let d = self.dimension as usize;
        let mut lo = vec![f64::INFINITY; d];
        let mut hi = vec![f64::NEG_INFINITY; d];
        let mut visit = |p: &[f64]| {
            for k in 0..d.min(p.len()) {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        };
        for b in &self.walls.boxes {
            visit(&b.min);
            visit(&b.max);
        }
        for l in &self.walls.polylines {
            l.points.iter().for_each(|p| visit(p));
        }
        for p in &self.walls.points {
            visit(&[p.x]);
        }
        lo.iter().all(|v| v.is_finite()).then_some((lo, hi))
    }

    /// Every problem with the scene's values (empty: the scene is good).
    pub fn validate(&self) -> Vec<SceneError> {
        let mut e = Errors::default();
        let d = self.dimension as usize;
        if !(d == 1 || d == 2) {
            e.add("dimension", self.dimension, "must be 1 or 2");
            return e.0;
        }
        if self.name.trim().is_empty() {
            e.add("name", "\"\"", "must not be empty");
        }
        e.positive("spacing", self.spacing);
        if !(self.end_time.is_finite() && self.end_time > 0.0) {
            e.add(
                "end_time",
                self.end_time,
                "must be a finite time after the start (runs start at t = 0 s)",
            );
        }
        if let Some(g) = &self.gravity {
            e.vector("gravity", g, d);
        }
        for (k, eff) in self.effects.iter().enumerate() {
            if self.effects[..k].contains(eff) {
                e.add(&format!("effects[{k}]"), eff.name(), "listed twice");
            }
        }
        self.validate_phases(&mut e);
        self.validate_walls(&mut e, d);
        self.validate_frame(&mut e, d);
        self.validate_free_surface(&mut e, d);
        self.validate_fluid(&mut e, d);
        // The enclosure needs walls and regions that passed their own checks.
        if e.0.is_empty() {
            for o in crate::enclosure::openings(self) {
                let r = &self.fluid[o.region];
                e.add(
                    "walls",
                    format!("open near {}", fmt_vec(&o.near)),
                    &format!(
                        "fluid[{}] (phase \"{}\", {} to {}) can leave the tank: {}",
                        o.region,
                        r.phase,
                        fmt_vec(&r.min),
                        fmt_vec(&r.max),
                        o.reason
                    ),
                );
            }
        }
        self.validate_probes(&mut e, d);
        match self.time_step {
            TimeStepRule::Fixed { dt } => e.positive("time_step.dt", dt),
            TimeStepRule::Courant { max_dt, courant } => {
                e.positive("time_step.max_dt", max_dt);
                if !(courant > 0.0 && courant <= 1.0) {
                    e.add("time_step.courant", courant, "must be in (0, 1]");
                }
            }
        }
        if !(self.solver.tolerance > 0.0 && self.solver.tolerance < 1.0) {
            e.add(
                "solver.tolerance",
                self.solver.tolerance,
                "must be in (0, 1)",
            );
        }
        if !(1..=256).contains(&self.solver.threads) {
            e.add("solver.threads", self.solver.threads, "must be in 1..=256");
        }
        if self.solver.max_iterations == 0 {
            e.add("solver.max_iterations", 0, "must be at least 1");
        }
        self.validate_numerics(&mut e);
        for (k, c) in self.validation.iter().enumerate() {
            let f = |name: &str| format!("validation[{k}].{name}");
            if !self.probes.iter().any(|p| p.name() == c.probe) {
                e.add(&f("probe"), &c.probe, "no probe has this name");
            }
            e.finite(&f("reference"), c.reference);
            // Beyond the end time is allowed (a shortened run reports it as not reached).
            let within = |t: f64| t.is_finite() && t >= 0.0;
            match (c.statistic, c.time, c.from, c.to) {
                (Statistic::At, Some(t), None, None) => {
                    if !within(t) {
                        e.add(&f("time"), t, "must be a finite time ≥ 0 s");
                    }
                }
                (Statistic::Max | Statistic::Min, None, Some(a), Some(b)) => {
                    if !(within(a) && within(b) && a < b) {
                        e.add(
                            &f("from"),
                            format!("{a} to {b}"),
                            "must be a window of finite times ≥ 0 s, from < to",
                        );
                    }
                }
                (Statistic::At, ..) => {
                    e.add(&f("statistic"), "at", "needs `time` (and no `from`/`to`)")
                }
                _ => e.add(
                    &f("statistic"),
                    "max/min",
                    "needs `from` and `to` (and no `time`)",
                ),
            }
        }
        if let Some(f) = self.output.frame_every
            && !(f.is_finite() && f >= 0.0)
        {
            e.add(
                "output.frame_every",
                f,
                "must be a time ≥ 0 s (0: no frames)",
            );
        }
        if let Some(f) = self.output.frames_from
            && !(f.is_finite() && f >= 0.0)
        {
            e.add("output.frames_from", f, "must be a time ≥ 0 s");
        }
        for (k, &t) in self.output.snapshots.iter().enumerate() {
            // Beyond the end time is allowed: a shortened run does not take it.
            if !(t.is_finite() && t >= 0.0) {
                e.add(
                    &format!("output.snapshots[{k}]"),
                    t,
                    "must be a finite time ≥ 0 s",
                );
            }
        }
        e.0
    }

    fn validate_phases(&self, e: &mut Errors) {
        if self.phases.is_empty() {
            e.add("phases", "[]", "a scene needs at least one phase");
        }
        if self.phases.len() > cushion_kernel::settings::MAX_PHASES {
            e.add(
                "phases",
                self.phases.len(),
                &format!(
                    "at most {} phases are supported",
                    cushion_kernel::settings::MAX_PHASES
                ),
            );
        }
        for (k, p) in self.phases.iter().enumerate() {
            let f = |name: &str| format!("phases[{k}].{name}");
            if self.phases[..k].iter().any(|q| q.name == p.name) {
                e.add(&f("name"), &p.name, "another phase has this name");
            }
            e.positive(&f("density"), p.density);
            if !(p.viscosity.is_finite() && p.viscosity >= 0.0) {
                e.add(&f("viscosity"), p.viscosity, "must be ≥ 0 Pa·s");
            }
            if let Some(g) = p.gas {
                if !(g.index >= 1.0 && g.index <= 1.67) {
                    e.add(
                        &f("gas.index"),
                        g.index,
                        "the polytropic index n must be in [1, 1.67] (1 isothermal, 1.4 adiabatic air)",
                    );
                }
                e.positive(&f("gas.reference_pressure"), g.reference_pressure);
            }
        }
        let gases = self.phases.iter().filter(|p| p.gas.is_some()).count();
        match (self.phases.len() > 1, self.has(Effect::SecondPhase)) {
            (true, false) => e.add(
                "effects",
                self.effect_list(),
                &format!(
                    "{} phases are listed but `second-phase` is off",
                    self.phases.len()
                ),
            ),
            (false, true) => e.add(
                "effects",
                self.effect_list(),
                "`second-phase` is on but only one phase is listed",
            ),
            _ => {}
        }
        match (gases > 0, self.has(Effect::Compressibility)) {
            (true, false) => e.add(
                "effects",
                self.effect_list(),
                "a gas phase is listed but `compressibility` is off",
            ),
            (false, true) => e.add(
                "effects",
                self.effect_list(),
                "`compressibility` is on but no phase has a `gas` table",
            ),
            _ => {}
        }
        if self.has(Effect::Viscosity) && self.phases.iter().all(|p| p.viscosity == 0.0) {
            e.add(
                "effects",
                self.effect_list(),
                "`viscosity` is on but every phase has viscosity 0",
            );
        }
    }

    fn validate_walls(&self, e: &mut Errors, d: usize) {
        let w = &self.walls;
        if d == 1 {
            for (name, n) in [
                ("walls.boxes", w.boxes.len()),
                ("walls.polylines", w.polylines.len()),
            ] {
                if n > 0 {
                    e.add(name, n, "1D scenes have wall `points` only");
                }
            }
            if w.points.is_empty() {
                e.add("walls.points", "[]", "a 1D tube needs its end walls");
            }
            for (k, p) in w.points.iter().enumerate() {
                e.finite(&format!("walls.points[{k}].x"), p.x);
            }
        } else {
            if !w.points.is_empty() {
                e.add(
                    "walls.points",
                    w.points.len(),
                    "2D scenes have boxes and polylines",
                );
            }
            if w.boxes.is_empty() && w.polylines.is_empty() {
                e.add("walls", "{}", "a 2D scene needs walls (boxes or polylines)");
            }
            for (k, b) in w.boxes.iter().enumerate() {
                e.aabb(&format!("walls.boxes[{k}]"), &b.min, &b.max, 2);
            }
            for (k, l) in w.polylines.iter().enumerate() {
                if l.points.len() < 2 {
                    e.add(
                        &format!("walls.polylines[{k}].points"),
                        l.points.len(),
                        "a polyline needs at least two points",
                    );
                }
                for (j, p) in l.points.iter().enumerate() {
                    e.vector(&format!("walls.polylines[{k}].points[{j}]"), p, 2);
                }
            }
            if let Some(g) = w.guard
                && !(g.is_finite() && g > 0.0 && g < 1.0)
            {
                e.add("walls.guard", g, "must be a gap in (0, 1) L0");
            }
        }
        let walls = self.wall_count();
        for (k, m) in w.motions.iter().enumerate() {
            let f = |name: &str| format!("walls.motions[{k}].{name}");
            if m.wall >= walls {
                e.add(
                    &f("wall"),
                    m.wall,
                    &format!("the scene has {walls} walls (numbered from 0)"),
                );
            }
            if w.motions[..k].iter().any(|o| o.wall == m.wall) {
                e.add(&f("wall"), m.wall, "this wall already has a motion");
            }
            if d == 2 {
                match &m.direction {
                    None => e.add(
                        &f("direction"),
                        "(missing)",
                        "a 2D wall motion needs a direction",
                    ),
                    Some(v) => {
                        if e.vector(&f("direction"), v, 2) && v.iter().all(|c| *c == 0.0) {
                            e.add(&f("direction"), fmt_vec(v), "must not be zero");
                        }
                    }
                }
            }
            validate_law(e, &f("law"), &m.law);
        }
        match (!w.motions.is_empty(), self.has(Effect::MovingWalls)) {
            (true, false) => e.add(
                "effects",
                self.effect_list(),
                "walls.motions are given but `moving-walls` is off",
            ),
            (false, true) => e.add(
                "effects",
                self.effect_list(),
                "`moving-walls` is on but no wall has a motion",
            ),
            _ => {}
        }
    }

    fn validate_frame(&self, e: &mut Errors, d: usize) {
        match (&self.frame, self.has(Effect::FrameAcceleration)) {
            (Some(fr), true) => {
                if e.vector("frame.direction", &fr.direction, d)
                    && fr.direction.iter().all(|c| *c == 0.0)
                {
                    e.add(
                        "frame.direction",
                        fmt_vec(&fr.direction),
                        "must not be zero",
                    );
                }
                validate_law(e, "frame.law", &fr.law);
            }
            (Some(_), false) => e.add(
                "effects",
                self.effect_list(),
                "a [frame] is given but `frame-acceleration` is off",
            ),
            (None, true) => e.add(
                "effects",
                self.effect_list(),
                "`frame-acceleration` is on but the scene has no [frame]",
            ),
            (None, false) => {}
        }
    }

    fn validate_free_surface(&self, e: &mut Errors, d: usize) {
        let Some(fs) = &self.free_surface else {
            return;
        };
        if !self.has(Effect::FreeSurface) {
            e.add(
                "effects",
                self.effect_list(),
                "a [free_surface] is given but `free-surface` is off",
            );
        }
        let most = cushion_boundaries::MAX_SURFACE_REGIONS;
        if fs.regions.len() > most {
            e.add(
                "free_surface.regions",
                format!("{} boxes", fs.regions.len()),
                &format!("at most {most}"),
            );
        }
        if d != 2 && !fs.regions.is_empty() {
            e.add(
                "free_surface.regions",
                format!("{} boxes", fs.regions.len()),
                "only in 2D (the arc method is a 2D test)",
            );
            return;
        }
        for (k, r) in fs.regions.iter().enumerate() {
            e.aabb(&format!("free_surface.regions[{k}]"), &r.min, &r.max, d);
        }
    }

    /// The number of walls (2D segments or 1D points), in the numbering of [`Walls`].
    pub fn wall_count(&self) -> usize {
        let w = &self.walls;
        let boxes: usize = w.boxes.iter().map(|b| if b.open_top { 3 } else { 4 }).sum();
        let lines: usize = w
            .polylines
            .iter()
            .map(|l| {
                if l.closed {
                    l.points.len()
                } else {
                    l.points.len().saturating_sub(1)
                }
            })
            .sum();
        boxes + lines + w.points.len()
    }

    fn validate_fluid(&self, e: &mut Errors, d: usize) {
        if self.fluid.is_empty() {
            e.add("fluid", "[]", "a scene needs at least one fluid region");
        }
        let bounds = self.wall_bounds();
        let mut good = Vec::new();
        for (k, r) in self.fluid.iter().enumerate() {
            let f = |name: &str| format!("fluid[{k}].{name}");
            if self.phase_index(&r.phase).is_none() {
                e.add(
                    &f("phase"),
                    &r.phase,
                    &format!("no phase has this name ({})", self.phase_names()),
                );
            }
            let ok = e.aabb(&format!("fluid[{k}]"), &r.min, &r.max, d);
            if let Some(v) = &r.velocity {
                e.vector(&f("velocity"), v, d);
            }
            if let Some(g) = &r.velocity_gradient {
                if g.len() != d {
                    e.add(
                        &f("velocity_gradient"),
                        g.len(),
                        &format!("needs {d} rows (the scene is {d}D)"),
                    );
                }
                for (j, row) in g.iter().enumerate() {
                    e.vector(&format!("fluid[{k}].velocity_gradient[{j}]"), row, d);
                }
            }
            if !ok {
                continue;
            }
            if self.spacing > 0.0
                && (0..d).any(|a| ((r.max[a] - r.min[a]) / self.spacing).round() < 1.0)
            {
                e.add(
                    &f("max"),
                    fmt_vec(&r.max),
                    &format!(
                        "the region is thinner than one spacing L0 = {} m: it holds no particle",
                        self.spacing
                    ),
                );
                continue;
            }
            if let Some((lo, hi)) = &bounds {
                let tol = 1e-9;
                if (0..d).any(|a| r.min[a] < lo[a] - tol || r.max[a] > hi[a] + tol) {
                    e.add(
                        &f("min"),
                        format!("{} to {}", fmt_vec(&r.min), fmt_vec(&r.max)),
                        &format!(
                            "the region leaves the walls' extent {} to {}",
                            fmt_vec(lo),
                            fmt_vec(hi)
                        ),
                    );
                }
            }
            for &j in &good {
                let o: &FluidRegion = &self.fluid[j];
                if (0..d).all(|a| r.min[a] < o.max[a] - 1e-12 && o.min[a] < r.max[a] - 1e-12) {
                    e.add(
                        &format!("fluid[{k}]"),
                        format!("{} to {}", fmt_vec(&r.min), fmt_vec(&r.max)),
                        &format!(
                            "overlaps fluid[{j}] ({} to {})",
                            fmt_vec(&o.min),
                            fmt_vec(&o.max)
                        ),
                    );
                }
            }
            good.push(k);
        }
        if self.spacing > 0.0 && self.spacing.is_finite() {
            let total = self
                .region_counts()
                .iter()
                .fold(0usize, |a, &b| a.saturating_add(b));
            if total > MAX_PARTICLES {
                e.add(
                    "spacing",
                    self.spacing,
                    &format!(
                        "the fluid regions would hold {total} particles, more than the {MAX_PARTICLES} this host allows"
                    ),
                );
            }
        }
    }

    fn validate_probes(&self, e: &mut Errors, d: usize) {
        let bounds = self.wall_bounds();
        let inside = |p: &[f64]| match &bounds {
            Some((lo, hi)) => (0..d).all(|a| p[a] >= lo[a] - 1e-9 && p[a] <= hi[a] + 1e-9),
            None => true,
        };
        let extent = bounds
            .as_ref()
            .map(|(lo, hi)| format!("{} to {}", fmt_vec(lo), fmt_vec(hi)))
            .unwrap_or_default();
        let phase = |e: &mut Errors, f: String, name: &str| {
            if self.phase_index(name).is_none() {
                e.add(
                    &f,
                    name,
                    &format!("no phase has this name ({})", self.phase_names()),
                );
            }
        };
        for (k, p) in self.probes.iter().enumerate() {
            let f = |name: &str| format!("probes[{k}].{name}");
            if p.name().is_empty() || p.name().contains([',', '"', '\n']) {
                e.add(
                    &f("name"),
                    p.name(),
                    "must be non-empty, without commas, quotes or newlines",
                );
            }
            if self.probes[..k].iter().any(|q| q.name() == p.name()) || p.name() == "t" {
                e.add(&f("name"), p.name(), "another column has this name");
            }
            match p {
                Probe::Pressure { point, radius, .. } => {
                    if e.vector(&f("point"), point, d) && !inside(point) {
                        e.add(
                            &f("point"),
                            fmt_vec(point),
                            &format!("lies outside the walls' extent {extent}"),
                        );
                    }
                    if let Some(r) = radius {
                        e.positive(&f("radius"), *r);
                    }
                }
                Probe::PocketPressure {
                    phase: ph,
                    min,
                    max,
                    ..
                } => {
                    phase(e, f("phase"), ph);
                    let ok = e.vector(&f("min"), min, d) & e.vector(&f("max"), max, d);
                    if ok && (0..d).any(|a| max[a] <= min[a]) {
                        e.add(
                            &f("max"),
                            fmt_vec(max),
                            &format!("must exceed min {}", fmt_vec(min)),
                        );
                    }
                }
                Probe::MeanPressure { phase: ph, .. }
                | Probe::Energy { phase: ph, .. }
                | Probe::Front { phase: ph, .. } => phase(e, f("phase"), ph),
                Probe::EntrappedAir { phase: ph, .. } => {
                    phase(e, f("phase"), ph);
                    if let Some(k) = self.phase_index(ph)
                        && self.phases[k].gas.is_none()
                    {
                        e.add(&f("phase"), ph, "entrapped air needs a gas phase");
                    }
                }
                Probe::SurfaceElevation { phase: ph, x, .. } => {
                    phase(e, f("phase"), ph);
                    if d != 2 {
                        e.add(&f("kind"), "surface-elevation", "needs a 2D scene");
                    } else if !x.is_finite()
                        || !inside(&[*x, bounds.as_ref().map_or(0.0, |b| b.0[1])])
                    {
                        e.add(
                            &f("x"),
                            x,
                            &format!("lies outside the walls' extent {extent}"),
                        );
                    }
                }
            }
        }
    }

    fn validate_numerics(&self, e: &mut Errors) {
        let n = &self.numerics;
        for (name, v) in [
            ("numerics.alpha", n.alpha),
            ("numerics.gas_alpha", n.gas_alpha),
        ] {
            if let Some(a) = v
                && !(a.is_finite() && (0.0..=1.0).contains(&a))
            {
                e.add(name, a, "must be in [0, 1]");
            }
        }
        if let Some(tau) = n.relaxation_time {
            e.positive("numerics.relaxation_time", tau);
            if matches!(
                n.source,
                Some(SourceKind::Divergence) | Some(SourceKind::Density)
            ) {
                e.add(
                    "numerics.relaxation_time",
                    tau,
                    "needs the mixed or relaxed-density source (the others have no α)",
                );
            }
            if let Some(a) = n.gas_alpha {
                e.add(
                    "numerics.gas_alpha",
                    a,
                    "must be unset with numerics.relaxation_time (it sets the gas rows' α)",
                );
            }
        }
        if let Some(t) = n.pressure_theta
            && !(t > 0.0 && t <= 1.0)
        {
            e.add("numerics.pressure_theta", t, "must be in (0, 1]");
        }
        if let Some(v) = n.max_speed {
            e.positive("numerics.max_speed", v);
        }
        if let Some(v) = n.gas_speed_limit {
            e.positive("numerics.gas_speed_limit", v);
        }
        if let Some(v) = n.gas_smoothing
            && !(0.0..=1.0).contains(&v)
        {
            e.add("numerics.gas_smoothing", v, "must be in [0, 1] (0: off)");
        }
        if let Some(k) = n.droplet_below
            && k > 64
        {
            e.add("numerics.droplet_below", k, "must be in 0..=64 neighbours");
        }
        if let Some(k) = n.bubble_below
            && k > 64
        {
            e.add("numerics.bubble_below", k, "must be in 0..=64 neighbours");
        }
        for (field, k) in [
            ("numerics.droplet_cluster_below", n.droplet_cluster_below),
            ("numerics.bubble_cluster_below", n.bubble_cluster_below),
        ] {
            if let Some(k) = k
                && k > 1000
            {
                e.add(field, k, "must be in 0..=1000 particles");
            }
        }
        let no_bubbles =
            n.bubble_below.unwrap_or(0) == 0 && n.bubble_cluster_below.unwrap_or(0) == 0;
        if let Some(t) = n.bubble_after {
            if !(t.is_finite() && t >= 0.0) {
                e.add("numerics.bubble_after", t, "must be a finite time >= 0 s");
            } else if t > 0.0 && no_bubbles {
                e.add(
                    "numerics.bubble_after",
                    t,
                    "needs numerics.bubble_below or numerics.bubble_cluster_below > 0 (which \
                     particles are bubbles)",
                );
            }
        }
        for (field, on) in [
            ("numerics.bubble_off_walls", n.bubble_off_walls),
            ("numerics.bubble_divergence", n.bubble_divergence),
        ] {
            if on == Some(true) && no_bubbles {
                e.add(
                    field,
                    true,
                    "needs numerics.bubble_below or numerics.bubble_cluster_below > 0 (which \
                     particles are bubbles)",
                );
            }
        }
        if n.droplet_one_way == Some(true)
            && n.droplet_below.unwrap_or(0) == 0
            && n.droplet_cluster_below.unwrap_or(0) == 0
        {
            e.add(
                "numerics.droplet_one_way",
                true,
                "needs numerics.droplet_below or numerics.droplet_cluster_below > 0 (which \
                 particles are droplets)",
            );
        }
        if n.phase_divergence_renormalised == Some(true) && n.phase_divergence != Some(true) {
            e.add(
                "numerics.phase_divergence_renormalised",
                true,
                "needs numerics.phase_divergence = true (it renormalises the own-phase sum)",
            );
        }
        if n.closed_gas_volume == Some(true) {
            let open = [
                (
                    Effect::FreeSurface,
                    "a free surface (the gas meets an atmosphere)",
                ),
                (
                    Effect::MovingWalls,
                    "moving walls (the container's volume changes)",
                ),
            ];
            for (effect, why) in open {
                if self.effects.contains(&effect) {
                    e.add(
                        "numerics.closed_gas_volume",
                        true,
                        &format!("is for a closed, rigid container: not with {why}"),
                    );
                }
            }
            if n.retire_outside == Some(true) {
                e.add(
                    "numerics.closed_gas_volume",
                    true,
                    "is for a closed container: not with numerics.retire_outside",
                );
            }
        }
        if let Some(m) = n.max_neighbours
            && !(8..=512).contains(&m)
        {
            e.add("numerics.max_neighbours", m, "must be in 8..=512");
        }
        if let Some(a) = n.shifting_coefficient
            && !(a.is_finite() && (0.0..=10.0).contains(&a))
        {
            e.add("numerics.shifting_coefficient", a, "must be in [0, 10]");
        }
        if let Some(a) = n.gas_shifting_coefficient
            && !(a.is_finite() && (0.0..=10.0).contains(&a))
        {
            e.add("numerics.gas_shifting_coefficient", a, "must be in [0, 10]");
        }
        for (name, radius) in [
            ("numerics.cross_phase_radius", n.cross_phase_radius),
            ("numerics.gas_cross_phase_radius", n.gas_cross_phase_radius),
        ] {
            if let Some(r) = radius
                && !(r.is_finite() && (1.0..=10.0).contains(&r))
            {
                e.add(
                    name,
                    r,
                    "must be in [1, 10] L0 (3.1 or more keeps every neighbour)",
                );
            }
        }
        for (name, v) in [
            ("numerics.orthant_tolerance", n.orthant_tolerance),
            ("numerics.gas_orthant_tolerance", n.gas_orthant_tolerance),
            ("numerics.weight_floor", n.weight_floor),
        ] {
            if let Some(t) = v
                && !(t.is_finite() && (0.0..1.0).contains(&t))
            {
                e.add(name, t, "must be in [0, 1) L0");
            }
        }
    }

    fn effect_list(&self) -> String {
        format!(
            "[{}]",
            self.effects
                .iter()
                .map(|e| format!("\"{}\"", e.name()))
                .collect::<Vec<_>>()
                .join(", ")
        )
    }

    fn phase_names(&self) -> String {
        let names: Vec<&str> = self.phases.iter().map(|p| p.name.as_str()).collect();
        format!("phases: {}", names.join(", "))
    }
}

fn validate_law(e: &mut Errors, field: &str, law: &MotionLaw) {
    match law {
        MotionLaw::Linear { velocity } => e.finite(&format!("{field}.velocity"), *velocity),
        MotionLaw::Sinusoid { amplitude, omega } => {
            e.finite(&format!("{field}.amplitude"), *amplitude);
            e.finite(&format!("{field}.omega"), *omega);
        }
        MotionLaw::RampedSinusoid {
            amplitude,
            omega,
            ramp,
        } => {
            e.finite(&format!("{field}.amplitude"), *amplitude);
            e.finite(&format!("{field}.omega"), *omega);
            e.positive(&format!("{field}.ramp"), *ramp);
        }
        MotionLaw::Samples { file } => {
            if let Err(why) = crate::build::samples(file) {
                e.add(&format!("{field}.file"), file, &why);
            }
        }
    }
}

/// A vector as written in a scene.
pub fn fmt_vec(v: &[f64]) -> String {
    format!(
        "[{}]",
        v.iter()
            .map(|x| x.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    )
}

#[derive(Default)]
struct Errors(Vec<SceneError>);

impl Errors {
    fn add(&mut self, field: &str, value: impl fmt::Display, problem: &str) {
        self.0.push(SceneError {
            field: field.to_string(),
            value: value.to_string(),
            problem: problem.to_string(),
        });
    }

    fn finite(&mut self, field: &str, v: f64) {
        if !v.is_finite() {
            self.add(field, v, "must be a finite number");
        }
    }

    fn positive(&mut self, field: &str, v: f64) {
        if !(v.is_finite() && v > 0.0) {
            self.add(field, v, "must be a finite number > 0");
        }
    }

    /// Whether `prefix.min` and `prefix.max` are a box: `d` finite components each, `max` above
    /// `min` on every axis (adds the errors if not).
    fn aabb(&mut self, prefix: &str, min: &[f64], max: &[f64], d: usize) -> bool {
        let ok = self.vector(&format!("{prefix}.min"), min, d)
            & self.vector(&format!("{prefix}.max"), max, d);
        if ok && (0..d).any(|a| max[a] <= min[a]) {
            self.add(
                &format!("{prefix}.max"),
                fmt_vec(max),
                &format!("must exceed min {} on every axis", fmt_vec(min)),
            );
            return false;
        }
        ok
    }

    /// Whether `v` has `d` finite components (adds the error if not).
    fn vector(&mut self, field: &str, v: &[f64], d: usize) -> bool {
        if v.len() != d {
            self.add(
                field,
                fmt_vec(v),
                &format!("needs {d} components (the scene is {d}D)"),
            );
            false
        } else if v.iter().any(|x| !x.is_finite()) {
            self.add(field, fmt_vec(v), "every component must be finite");
            false
        } else {
            true
        }
    }
}

fn syntax_error(e: &toml::de::Error, text: &str) -> SceneError {
    // Where: the line number and the line itself (which names the key).
    let value = e.span().map_or_else(String::new, |span| {
        let start = span.start.min(text.len());
        let line = text[..start].matches('\n').count() + 1;
        let source = text.lines().nth(line - 1).unwrap_or("").trim();
        format!("line {line}: `{source}`")
    });
    SceneError {
        field: "(file)".into(),
        value,
        problem: e.message().trim().to_string(),
    }
}

fn apply_override(table: &mut toml::Table, o: &str) -> Result<(), SceneError> {
    let mut root = toml::Value::Table(std::mem::take(table));
    let result = set_path(&mut root, o);
    if let toml::Value::Table(t) = root {
        *table = t;
    }
    result
}

fn set_path(root: &mut toml::Value, o: &str) -> Result<(), SceneError> {
    let bad = |problem: &str| SceneError {
        field: "--set".into(),
        value: o.to_string(),
        problem: problem.to_string(),
    };
    let (key, value) = o
        .split_once('=')
        .ok_or_else(|| bad("expected key=value, e.g. spacing=0.01"))?;
    let value: toml::Value = format!("v = {value}")
        .parse::<toml::Table>()
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(value.to_string()));
    let parts: Vec<&str> = key.trim().split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(bad("empty key"));
    }
    let mut at = root;
    let mut value = Some(value);
    for (k, part) in parts.iter().enumerate() {
        let last = k + 1 == parts.len();
        at = match at {
            toml::Value::Table(t) => {
                if last {
                    t.insert(
                        part.to_string(),
                        value.take().unwrap_or(toml::Value::Boolean(false)),
                    );
                    return Ok(());
                }
                t.entry(part.to_string())
                    .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            }
            toml::Value::Array(a) => {
                let i: usize = part
                    .parse()
                    .map_err(|_| bad(&format!("`{part}` must be an index into the array")))?;
                let len = a.len();
                let slot = a
                    .get_mut(i)
                    .ok_or_else(|| bad(&format!("index {i} is past the array's {len} items")))?;
                if last {
                    *slot = value.take().unwrap_or(toml::Value::Boolean(false));
                    return Ok(());
                }
                slot
            }
            _ => {
                return Err(bad(&format!(
                    "`{part}` is inside a value that is not a table"
                )));
            }
        };
    }
    Err(bad("empty key"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn built_in_scenes_round_trip_and_validate() {
        for b in crate::builtin::SCENES {
            let name = b.name;
            let a = crate::builtin::parse(b, &[]).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(a.name, name);
            assert!(a.validate().is_empty(), "{name}: {:?}", a.validate());
            let b = Scene::parse(&a.to_toml()).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(a, b, "{name} survives parse → serialise → parse");
        }
    }

    #[test]
    fn overrides_reach_nested_fields_and_array_items() {
        let text = crate::builtin::get("dam-break-1p").expect("built-in").text;
        let s = Scene::parse_with(
            text,
            &[
                "spacing=0.04".into(),
                "time_step.max_dt=5e-4".into(),
                "probes.0.point=[3.22, 0.2]".into(),
                "name=coarse".into(),
            ],
        )
        .expect("parses");
        assert_eq!(s.spacing, 0.04);
        assert_eq!(s.name, "coarse");
        assert!(matches!(s.time_step, TimeStepRule::Courant { max_dt, .. } if max_dt == 5e-4));
        assert!(matches!(&s.probes[0], Probe::Pressure { point, .. } if point == &[3.22, 0.2]));
        let e = Scene::parse_with(text, &["spacing".into()]).expect_err("no value");
        assert_eq!(e.field, "--set");
    }

    #[test]
    fn every_problem_is_reported_at_once() {
        let text = crate::builtin::get("two-layer-box").expect("built-in").text;
        let s = Scene::parse_with(
            text,
            &[
                "spacing=nan".into(),
                "phases.0.density=0".into(),
                "fluid.0.phase=\"oil\"".into(),
            ],
        )
        .expect("parses");
        let fields: Vec<String> = s.validate().into_iter().map(|e| e.field).collect();
        for f in ["spacing", "phases[0].density", "fluid[0].phase"] {
            assert!(fields.iter().any(|x| x == f), "{f} in {fields:?}");
        }
    }
    #[test]
    fn a_closed_gas_volume_is_for_a_closed_rigid_container() {
        for (scene, sets, bad) in [
            ("dam-break-2p", vec![], false),
            ("dam-break-2p", vec!["numerics.retire_outside=true"], true),
            (
                "two-layer-box",
                vec![r#"effects=["gravity","free-surface"]"#],
                true,
            ),
        ] {
            let text = crate::builtin::get(scene).expect("built-in").text;
            let mut sets: Vec<String> = sets.into_iter().map(String::from).collect();
            sets.push("numerics.closed_gas_volume=true".into());
            let s = Scene::parse_with(text, &sets).expect("parses");
            let errors = s.validate();
            let named = errors
                .iter()
                .find(|e| e.field == "numerics.closed_gas_volume");
            assert_eq!(named.is_some(), bad, "{scene} {sets:?}: {errors:?}");
        }
    }

    #[test]
    fn a_relaxation_time_is_positive_and_alone_with_a_density_term() {
        let text = crate::builtin::get("two-layer-box").expect("built-in").text;
        for (sets, bad) in [
            (vec!["numerics.relaxation_time=0.05"], None),
            (
                vec!["numerics.relaxation_time=0"],
                Some("numerics.relaxation_time"),
            ),
            (
                vec!["numerics.relaxation_time=-1"],
                Some("numerics.relaxation_time"),
            ),
            (
                vec![
                    "numerics.relaxation_time=0.05",
                    r#"numerics.source="divergence""#,
                ],
                Some("numerics.relaxation_time"),
            ),
            (
                vec!["numerics.relaxation_time=0.05", "numerics.gas_alpha=0.01"],
                Some("numerics.gas_alpha"),
            ),
        ] {
            let sets: Vec<String> = sets.into_iter().map(String::from).collect();
            let s = Scene::parse_with(text, &sets).expect("parses");
            let errors = s.validate();
            let named: Vec<_> = errors.iter().map(|e| e.field.as_str()).collect();
            match bad {
                None => assert!(errors.is_empty(), "{sets:?}: {errors:?}"),
                Some(f) => assert!(named.contains(&f), "{sets:?}: {errors:?}"),
            }
        }
    }

    #[test]
    fn a_weight_floor_is_a_distance_below_one_spacing() {
        let text = crate::builtin::get("two-layer-box").expect("built-in").text;
        for (set, bad) in [
            ("numerics.weight_floor=0.5", false),
            ("numerics.weight_floor=0", false),
            ("numerics.weight_floor=1", true),
            ("numerics.weight_floor=-0.1", true),
            ("numerics.weight_floor=nan", true),
        ] {
            let s = Scene::parse_with(text, &[set.to_string()]).expect("parses");
            let errors = s.validate();
            if bad {
                let e = errors
                    .iter()
                    .find(|e| e.field == "numerics.weight_floor")
                    .unwrap_or_else(|| panic!("{set}: {errors:?}"));
                assert!(e.to_string().contains("[0, 1) L0"), "{e}");
            } else {
                assert!(errors.is_empty(), "{set}: {errors:?}");
            }
        }
    }

    #[test]
    fn one_way_droplets_need_a_droplet_count() {
        let text = crate::builtin::get("two-layer-box").expect("built-in").text;
        for (sets, bad) in [
            (vec!["numerics.droplet_one_way=true"], true),
            (
                vec!["numerics.droplet_one_way=true", "numerics.droplet_below=0"],
                true,
            ),
            (
                vec!["numerics.droplet_one_way=true", "numerics.droplet_below=3"],
                false,
            ),
            (
                vec![
                    "numerics.droplet_one_way=true",
                    "numerics.droplet_cluster_below=5",
                ],
                false,
            ),
        ] {
            let sets: Vec<String> = sets.into_iter().map(String::from).collect();
            let s = Scene::parse_with(text, &sets).expect("parses");
            let errors = s.validate();
            let named = errors
                .iter()
                .find(|e| e.field == "numerics.droplet_one_way");
            assert_eq!(named.is_some(), bad, "{sets:?}: {errors:?}");
            if let Some(e) = named {
                assert!(e.problem.contains("droplet_below"), "{}", e.problem);
            }
        }
    }

    #[test]
    fn the_renormalised_divergence_needs_the_own_phase_divergence_and_reaches_the_kernel() {
        let text = crate::builtin::get("two-layer-box").expect("built-in").text;
        let field = "numerics.phase_divergence_renormalised";
        for (sets, bad) in [
            (vec!["numerics.phase_divergence_renormalised=true"], true),
            (
                vec![
                    "numerics.phase_divergence=false",
                    "numerics.phase_divergence_renormalised=true",
                ],
                true,
            ),
            (
                vec![
                    "numerics.phase_divergence=true",
                    "numerics.phase_divergence_renormalised=true",
                ],
                false,
            ),
        ] {
            let sets: Vec<String> = sets.into_iter().map(String::from).collect();
            let s = Scene::parse_with(text, &sets).expect("parses");
            let errors = s.validate();
            let named = errors.iter().find(|e| e.field == field);
            assert_eq!(named.is_some(), bad, "{sets:?}: {errors:?}");
            if !bad {
                let k = crate::build::settings::<2>(&s);
                assert!(k.phase_divergence && k.phase_divergence_renormalised);
            }
        }
    }

    #[test]
    fn cluster_sizes_past_a_thousand_are_refused_by_name() {
        let text = crate::builtin::get("two-layer-box").expect("built-in").text;
        for field in [
            "numerics.droplet_cluster_below",
            "numerics.bubble_cluster_below",
        ] {
            for (k, bad) in [(0, false), (6, false), (1000, false), (1001, true)] {
                let s = Scene::parse_with(text, &[format!("{field}={k}")]).expect("parses");
                let errors = s.validate();
                let named = errors.iter().find(|e| e.field == field);
                assert_eq!(named.is_some(), bad, "{field}={k}: {errors:?}");
                if let Some(e) = named {
                    assert!(e.to_string().contains("1001"), "{e}");
                }
            }
        }
    }

    #[test]
    fn bubble_after_is_a_time_and_needs_a_bubble_rule() {
        let text = crate::builtin::get("two-layer-box").expect("built-in").text;
        for (sets, bad) in [
            (vec!["numerics.bubble_after=0.0"], false),
            (vec!["numerics.bubble_after=0.01"], true),
            (
                vec![
                    "numerics.bubble_after=0.01",
                    "numerics.bubble_cluster_below=6",
                ],
                false,
            ),
            (
                vec!["numerics.bubble_after=0.01", "numerics.bubble_below=3"],
                false,
            ),
            (
                vec!["numerics.bubble_after=-0.01", "numerics.bubble_below=3"],
                true,
            ),
        ] {
            let sets: Vec<String> = sets.into_iter().map(String::from).collect();
            let s = Scene::parse_with(text, &sets).expect("parses");
            let errors = s.validate();
            let named = errors.iter().find(|e| e.field == "numerics.bubble_after");
            assert_eq!(named.is_some(), bad, "{sets:?}: {errors:?}");
            if !bad {
                let k = crate::build::settings::<2>(&s);
                let t: f64 = sets[0]
                    .rsplit('=')
                    .next()
                    .expect("value")
                    .parse()
                    .expect("t");
                assert_eq!(k.bubble_after, t);
            }
        }
    }

    #[test]
    fn bubble_switches_need_a_bubble_rule() {
        let text = crate::builtin::get("two-layer-box").expect("built-in").text;
        for field in ["numerics.bubble_off_walls", "numerics.bubble_divergence"] {
            for (rule, bad) in [
                (None, true),
                (Some("numerics.bubble_below=3"), false),
                (Some("numerics.bubble_cluster_below=6"), false),
            ] {
                let mut sets = vec![format!("{field}=true")];
                sets.extend(rule.map(String::from));
                let s = Scene::parse_with(text, &sets).expect("parses");
                let errors = s.validate();
                let named = errors.iter().find(|e| e.field == field);
                assert_eq!(named.is_some(), bad, "{sets:?}: {errors:?}");
                let k = crate::build::settings::<2>(&s);
                let on = if field.ends_with("walls") {
                    k.bubble_off_walls
                } else {
                    k.bubble_divergence
                };
                assert!(on, "{field}");
            }
        }
    }

    #[test]
    fn free_surface_regions_need_the_effect_and_boxes() {
        let text = crate::builtin::get("sloshing-air").expect("built-in").text;
        let region = |r: &str| format!("free_surface={{regions=[{r}]}}");
        for (sets, field) in [
            (vec![], None),
            (
                vec![
                    r#"effects=["gravity","second-phase","compressibility","frame-acceleration"]"#
                        .to_string(),
                ],
                Some("effects"),
            ),
            (
                vec![region("{min=[1.0,0.0],max=[0.5,1.0]}")],
                Some("free_surface.regions[0].max"),
            ),
            (
                vec![region("{min=[0.0],max=[0.5,1.0]}")],
                Some("free_surface.regions[0].min"),
            ),
            (
                vec![region(&["{min=[0.0,0.0],max=[1.0,1.0]}"; 9].join(","))],
                Some("free_surface.regions"),
            ),
        ] {
            let s = Scene::parse_with(text, &sets).expect("parses");
            let errors = s.validate();
            let fields: Vec<&str> = errors.iter().map(|e| e.field.as_str()).collect();
            match field {
                None => assert!(errors.is_empty(), "{sets:?}: {errors:?}"),
                Some(f) => assert!(fields.contains(&f), "{sets:?}: {errors:?}"),
            }
            if field == Some("effects") {
                let e = errors.iter().find(|e| e.field == "effects").expect("named");
                assert!(e.problem.contains("[free_surface]"), "{}", e.problem);
            }
        }
    }
}
