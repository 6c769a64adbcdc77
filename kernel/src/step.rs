//! The predictor–corrector time step of CPM (paper Eqs. 3–11, Fig. 1; method notes §3).
//!
//! One step, in order:
//! 1. Δt by the rule of the settings (fixed, or Courant Eq. 11).
//! 2. Predictor (Eqs. 3–4): `v* = v + Δt (viscous + g + body)`, `r* = r + Δt v*`. The viscous
//!    term uses the stencils of the previous step (built at its `r*`, within O(Δt²) of `r`).
//! 3. Ghosts (mirror particles) at `r*` from the plugins.
//! 4. Neighbours and GFD stencils at `r*`.
//! 5. Free-surface flags from the plugins.
//! 6. Density `ρ*` by Eq. 6 (sharp MPS weight for incompressible phases).
//! 7. PPE assembly in gauge pressure (method notes §3) and solve, warm-started.
//! 8. Corrector (Eqs. 9–10): `v = v* − Δt (∇p/ρ)` by Eq. 12, `r = r_old + Δt v`.
//! 9. Plugins constrain and observe; finite-value and speed checks.

use core::fmt;

use crate::boundary::{
    BeginContext, Boundary, Capabilities, ConstrainContext, DensityKernel, GhostContext,
    ObserveContext, PluginError, StepTime, SurfaceContext, WallDensityContext,
};
use crate::error::KernelError;
use crate::geometry::{Aabb, Point, Vector};
use crate::gfd::{GfdBuffers, GfdOperator, GfdReport};
use crate::linsolve::{Csr, CsrBuffers, LinearSolver, SolveError, SolveInfo};
use crate::particles::{ParticleFlags, Particles};
use crate::settings::{
    DensityEstimate, Effects, EosClosure, MAX_PHASES, PhaseDensity, PhaseModel, PpeSource,
    StepSettings, TimeStep,
};
use crate::slots::Slots;
use crate::weight;

/// The polytropic equation of state `ρ = ρ_ref (p/p_ref)^(1/n)` (paper Eq. 18), absolute `p`.
pub fn polytropic_density(rho_ref: f64, p_ref: f64, index: f64, p: f64) -> f64 {
    rho_ref * libm::pow(p / p_ref, 1.0 / index)
}

/// The distance from fluid particle `i` to the interface: its nearest neighbour of another
/// phase less half a spacing, at least 0.05 L0 (for [`StepSettings::interface_fraction`]).
fn interface_distance<const D: usize>(
    gfd: &GfdOperator<'_, D>,
    particles: &Particles<'_, D>,
    l0: f64,
    i: usize,
) -> f64 {
    let (p, ph) = (particles.position_all(), particles.phase_all());
    let mut d = f64::INFINITY;
    for &j in gfd.neighbours(i) {
        let j = j as usize;
        if ph[j] != ph[i] {
            d = d.min((p[j] - p[i]).norm());
        }
    }
    (d - 0.5 * l0).max(0.05 * l0)
}

/// ρ̄_ij of Eqs. 12–13: the mean `(ρ_i + ρ_j)/2`, or for a cross-phase pair with `weighted`
/// the spacing-weighted `(s_i ρ_i + s_j ρ_j)/(s_i + s_j)`, `s = (ρ₀/ρ)^(1/d)` (see
/// [`StepSettings::spacing_weighted_interface`]); with `fraction` (the fluid particles'
/// distances to the interface, and the particles for the ghosts' owners), the mean along the
/// segment (see [`StepSettings::interface_fraction`]).
#[allow(clippy::too_many_arguments)]
fn pair_density<const D: usize>(
    fraction: Option<(&[f64], &Particles<'_, D>)>,
    weighted: bool,
    rho: &[f64],
    rho0: &[f64],
    phase: &[crate::particles::PhaseId],
    i: usize,
    j: usize,
) -> f64 {
    let (ri, rj) = (rho[i], rho[j]);
    if phase[i] == phase[j] {
        return 0.5 * (ri + rj);
    }
    if let Some((distance, particles)) = fraction {
        // The share of the segment i–j on i's side of the interface, from each end's distance
        // to it (a ghost's is its owner's).
        let (hi, hj) = (distance[particles.owner(i)], distance[particles.owner(j)]);
        let theta = hi / (hi + hj);
        return theta * ri + (1.0 - theta) * rj;
    }
    if !weighted {
        return 0.5 * (ri + rj);
    }
    // The d-th root; sqrt and cbrt rather than pow (pow was 5 % of a two-phase step).
    let root = |x: f64| match D {
        1 => x,
        2 => libm::sqrt(x),
        _ => libm::cbrt(x),
    };
    let (si, sj) = (root(rho0[i] / ri), root(rho0[j] / rj));
    (si * ri + sj * rj) / (si + sj)
}

/// `Σ ρ₀ (|v|²/2 − g·r)` over the particles (J/m³ per particle, as the energies of
/// [`StepReport`]).
fn mechanical_energy<const D: usize>(
    position: &[Vector<D>],
    velocity: &[Vector<D>],
    rest_density: &[f64],
    gravity: Vector<D>,
) -> f64 {
    position
        .iter()
        .zip(velocity)
        .zip(rest_density)
        .map(|((r, v), rho0)| rho0 * (0.5 * v.norm_squared() - gravity.dot(r)))
        .sum()
}

/// The GFD neighbour selection of a step: cross-phase neighbours within `reach` only (method
/// notes §2), and gas rows with their own orthant tolerance.
/// With [`StepSettings::droplet_one_way`], a gas row leaves droplets and their images out.
struct PhaseSelection<'p, 'a, const D: usize> {
    phase: &'p [crate::particles::PhaseId],
    reach: Option<f64>,
    /// The gas rows' reach, where it differs from `reach`.
    gas_reach: Option<f64>,
    settings: &'p StepSettings<D>,
    particles: &'p Particles<'a, D>,
}

impl<const D: usize> crate::gfd::Selection for PhaseSelection<'_, '_, D> {
    fn keep(&self, i: usize, j: usize, r: f64) -> bool {
        if self.settings.droplet_one_way
            && self.phase[i] != self.phase[j]
            && is_droplet_of(self.particles, j)
            && is_gas_phase(self.settings.phase(self.phase[i]))
        {
            return false;
        }
        if self.phase[i] == self.phase[j] {
            return true;
        }
        let reach = match self.gas_reach {
            Some(gas) if is_gas_phase(self.settings.phase(self.phase[i])) => Some(gas),
            _ => self.reach,
        };
        reach.is_none_or(|reach| r <= reach)
    }

    fn orthant_tolerance(&self, i: usize) -> Option<f64> {
        self.settings
            .gas_orthant_tolerance
            .filter(|_| is_gas_phase(self.settings.phase(self.phase[i])))
    }
}

/// Whether fluid particle or ghost `j` is (an image of) a droplet (flag set by the stencils).
fn is_droplet_of<const D: usize>(particles: &Particles<'_, D>, j: usize) -> bool {
    particles.flags()[particles.owner(j)].contains(ParticleFlags::DROPLET)
}

/// Whether a phase is compressible (a gas).
fn is_gas_phase(phase: Option<&crate::settings::PhaseProperties>) -> bool {
    matches!(phase.map(|p| p.model), Some(PhaseModel::Polytropic { .. }))
}

/// The stages of a step, for per-stage timing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    /// Predictor (viscosity, gravity, body force, position prediction).
    Predictor = 0,
    /// Ghost (mirror) generation.
    Ghosts,
    /// Neighbour search (binning and neighbour lists).
    Neighbours,
    /// GFD fits (the Taylor-series stencils, Eqs. A1–A11).
    Stencils,
    /// Free-surface detection.
    FreeSurface,
    /// Density and PPE assembly.
    Assembly,
    /// Linear solve.
    Solve,
    /// Corrector and position update.
    Corrector,
    /// Plugin constrain and observe hooks, checks.
    Finish,
}

/// Number of [`Stage`]s.
pub const STAGES: usize = 9;

impl Stage {
    /// All stages in order.
    pub const ALL: [Stage; STAGES] = [
        Stage::Predictor,
        Stage::Ghosts,
        Stage::Neighbours,
        Stage::Stencils,
        Stage::FreeSurface,
        Stage::Assembly,
        Stage::Solve,
        Stage::Corrector,
        Stage::Finish,
    ];

    /// Short name.
    pub fn name(self) -> &'static str {
        match self {
            Stage::Predictor => "predictor",
            Stage::Ghosts => "ghosts",
            Stage::Neighbours => "neighbours",
            Stage::Stencils => "gfd",
            Stage::FreeSurface => "free surface",
            Stage::Assembly => "density+assembly",
            Stage::Solve => "solve",
            Stage::Corrector => "corrector",
            Stage::Finish => "plugins+checks",
        }
    }
}

/// A monotonic clock in nanoseconds, for per-stage timing; `()` is the clock that costs nothing
/// and reads 0 (no_std has no clock).
pub trait Clock {
    /// Nanoseconds since any fixed origin.
    fn now_ns(&mut self) -> u64;
}

impl Clock for () {
    fn now_ns(&mut self) -> u64 {
        0
    }
}

/// What one step did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct StepReport {
    /// Index of the step just taken.
    pub step: u64,
    /// Time at its end (s).
    pub time: f64,
    /// Its Δt (s).
    pub dt: f64,
    /// The pressure solve.
    pub solve: SolveInfo,
    /// Fluid particles on the free surface.
    pub free_surface: usize,
    /// Ghost particles generated.
    pub ghosts: usize,
    /// Stencil kinds (fallbacks included).
    pub stencils: GfdReport,
    /// Non-surface particles without a usable Laplacian, given `p = p_atm`.
    pub isolated: usize,
    /// Particles a plugin corrected after the update.
    pub constrained: usize,
    /// Particle pairs the collision guard acted on.
    pub collisions: usize,
    /// Fragments (fewer than `ballistic_below` neighbours) moved by gravity alone.
    pub ballistic: usize,
    /// PPE rows given the MPS Laplacian instead of the GFD one: interior particles whose
    /// stencil has no Laplacian, and (with the M-matrix guard) rows with a negative weight.
    pub replaced_rows: usize,
    /// Kinetic energy the pressure correction added in this step, summed over fluid particles
    /// as `ρ₀ (|v|² − |v*|²)/2` (J/m³ per particle; multiply by the particle volume for J). An
    /// exact projection never adds energy; a positive value measures how far the discrete one
    /// is from it.
    pub projection_energy: f64,
    /// The gas particles' share of [`StepReport::projection_energy`] (same units).
    pub projection_energy_gas: f64,
    /// Kinetic energy the collision guard changed, `Σ ρ₀ (|v|² − |v_before|²)/2` (J/m³ per
    /// particle, like [`StepReport::projection_energy`]; ≤ 0 for a restitution ≤ 1 between
    /// equal particles).
    pub collision_energy: f64,
    /// Kinetic energy the gas speed limit took out (same units, ≤ 0).
    pub speed_limit_energy: f64,
    /// Potential energy particle shifting gave the particles, `−Σ ρ₀ g·δr` with `g` the step's
    /// gravity and body force (same units; 0 without the `shifting` effect). Shifting moves
    /// particles, not the fluid: anything but ≈ 0 over a run is energy it made or destroyed.
    pub shifting_energy: f64,
    /// Mechanical energy (kinetic plus the potential energy of `g`, as for
    /// [`StepReport::shifting_energy`]) the plugins' `constrain` changed (same units; 0
    /// without a plugin that constrains). A wall guard that lifts a particle it finds too close
    /// to the floor adds potential energy.
    pub constraint_energy: f64,
    /// The uniform pressure shift (Pa) of [`StepSettings::closed_gas_volume`] this step.
    pub gas_level_shift: f64,
    /// Largest relative gap, over gas particles, between the density from the kernel sum
    /// (Eq. 6 with w₂) and the density of the solved pressure by the equation of state (Eq. 18):
    /// a consistency check of the compressible solve.
    pub max_eos_gap: f64,
    /// Largest speed at the end of the step (m/s).
    pub max_speed: f64,
    /// Largest |ρ* − ρ₀|/ρ₀ over incompressible, non-surface particles.
    pub max_density_error: f64,
    /// Fluid particles removed at the end of the step for leaving the domain, by phase index
    /// (with [`StepSettings::retire_outside`]).
    pub retired: [usize; MAX_PHASES],
    /// Gas particles slowed to [`StepSettings::gas_speed_limit`] in the step.
    pub speed_limited: usize,
    /// Liquid particles whose pressure row dropped its source as droplets
    /// ([`StepSettings::droplet_below`]).
    pub droplets: usize,
    /// Gas particles moved with the liquid around them as bubbles
    /// ([`StepSettings::bubble_below`]).
    pub bubbles: usize,
    /// Cavity rim particles ([`ParticleFlags::CAVITY`]) with no gas in their support, held at
    /// the cavity pressure (atmospheric, or the gas's mean where that is below it).
    pub cavity_rows: usize,
    /// The gas's mean gauge pressure less that cavity pressure (Pa) when `cavity_rows > 0`:
    /// the jump between such a void and the pocket (0 otherwise).
    pub cavity_gap: f64,
    /// Time spent per [`Stage`] (ns; zeros with the `()` clock).
    pub stage_ns: [u64; STAGES],
}

/// Why a step failed. The particle state is then that of the failed stage, not a valid step.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum StepError {
    /// The kernel refused (capacity, neighbour overflow, a particle outside the domain, …).
    Kernel(KernelError),
    /// The pressure solve failed.
    Solver(SolveError),
    /// A plugin failed.
    Plugin(PluginError),
    /// A value became NaN or infinite.
    NonFinite {
        /// Which quantity.
        quantity: &'static str,
        /// The particle.
        index: usize,
        /// Its position.
        position: Point,
    },
    /// A particle exceeded [`StepSettings::max_speed`].
    Runaway {
        /// The particle.
        index: usize,
        /// Its speed (m/s).
        speed: f64,
        /// Its position.
        position: Point,
    },
}

impl fmt::Display for StepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StepError::Kernel(e) => write!(f, "{e}"),
            StepError::Solver(e) => write!(f, "{e}"),
            StepError::Plugin(e) => write!(f, "{e}"),
            StepError::NonFinite {
                quantity,
                index,
                position,
            } => write!(f, "non-finite {quantity} at particle {index}, {position}"),
            StepError::Runaway {
                index,
                speed,
                position,
            } => write!(
                f,
                "particle {index} at {position} reached {speed:.3} m/s, above max_speed: the run is blowing up"
            ),
        }
    }
}

impl core::error::Error for StepError {}

impl From<KernelError> for StepError {
    fn from(e: KernelError) -> Self {
        StepError::Kernel(e)
    }
}

impl From<PluginError> for StepError {
    fn from(e: PluginError) -> Self {
        StepError::Plugin(e)
    }
}

/// The state that carries from one step to the next ([`Simulation::state`],
/// [`Simulation::restore`]): time, step count, the one-time initialisation (masses, n₀), and
/// the fluid particles' fields. Everything else is rebuilt every step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepState<'s, const D: usize> {
    /// Simulated time (s).
    pub time: f64,
    /// Steps taken.
    pub steps: u64,
    /// Whether the masses and n₀ have been set (after the first step).
    pub initialised: bool,
    /// n₀.
    pub reference_number_density: f64,
    /// The gas's total volume `Σ ρ₀/ρ(p)` at the start, in particle volumes (for
    /// [`StepSettings::closed_gas_volume`]).
    pub gas_volume: f64,
    /// Positions (m).
    pub position: &'s [Vector<D>],
    /// Velocities (m/s).
    pub velocity: &'s [Vector<D>],
    /// Gauge pressures (Pa).
    pub pressure: &'s [f64],
    /// Masses (Eq. 7).
    pub mass: &'s [f64],
    /// Number densities.
    pub number_density: &'s [f64],
    /// Flags.
    pub flags: &'s [ParticleFlags],
    /// `∇p/ρ` of the last corrector (for `pressure_theta` < 1).
    pub old_gradient: &'s [Vector<D>],
    /// The predicted positions of the last step (its stencils were built there).
    pub predicted: &'s [Vector<D>],
    /// The operators' density per point (fluid then ghosts) of the last step.
    pub density: &'s [f64],
    /// Per fluid particle, the time (s) since which the bubble rule has held for it without a
    /// break, `+∞` where it does not ([`StepSettings::bubble_after`]). Empty: none (a state
    /// from before this was kept).
    pub bubble_since: &'s [f64],
}

/// Scratch of the step, one entry per fluid particle unless said otherwise.
#[derive(Debug)]
pub struct WorkBuffers<'a, const D: usize> {
    /// Positions at the start of the step.
    pub old_position: Slots<'a, Vector<D>>,
    /// Density ρ used in the operators, per point (fluid and ghosts): the particle-buffer
    /// capacity.
    pub density: Slots<'a, f64>,
    /// PPE right-hand side.
    pub rhs: Slots<'a, f64>,
    /// PPE solution.
    pub solution: Slots<'a, f64>,
    /// Column-merge marker used in assembly.
    pub column_slot: Slots<'a, u32>,
    /// `∇p/ρ` of the last corrector, per fluid particle (for `pressure_theta` < 1).
    pub old_gradient: Slots<'a, Vector<D>>,
    /// Particle shifting: the concentration gradients (first `fluid` entries) and the shifts
    /// (the next `fluid`): twice the fluid capacity.
    pub shift: Slots<'a, Vector<D>>,
    /// The predicted positions r* the last stencils were built at (for checkpoints: the next
    /// step's predictor reads those stencils).
    pub predicted: Slots<'a, Vector<D>>,
    /// Each fluid particle's distance to the interface at the last stencils (with
    /// [`StepSettings::interface_fraction`]), read by every cross-phase pair it is in.
    pub interface_distance: Slots<'a, f64>,
    /// The own-phase clusters of [`StepSettings::droplet_cluster_below`] and
    /// [`StepSettings::bubble_cluster_below`]: each fluid particle's parent in the union–find
    /// (first `fluid` entries) and its cluster's size (the next `fluid`): twice the fluid
    /// capacity.
    pub cluster: Slots<'a, u32>,
    /// Per fluid particle, the time (s) since which the bubble rule has held for it without a
    /// break, `+∞` where it does not ([`StepSettings::bubble_after`]); carried from step to
    /// step.
    pub bubble_since: Slots<'a, f64>,
}

#[cfg(feature = "std")]
impl<const D: usize> WorkBuffers<'static, D> {
    /// Heap buffers for `fluid` fluid particles in particle buffers of `points` entries.
    pub fn boxed(fluid: usize, points: usize) -> Self {
        Self {
            old_position: Slots::boxed(fluid, Vector::<D>::zeros()),
            density: Slots::boxed(points, 0.0),
            rhs: Slots::boxed(fluid, 0.0),
            solution: Slots::boxed(fluid, 0.0),
            column_slot: Slots::boxed(fluid, u32::MAX),
            shift: Slots::boxed(2 * fluid, Vector::<D>::zeros()),
            old_gradient: Slots::boxed(fluid, Vector::<D>::zeros()),
            predicted: Slots::boxed(fluid, Vector::<D>::zeros()),
            interface_distance: Slots::boxed(fluid, 0.0),
            cluster: Slots::boxed(2 * fluid, 0),
            bubble_since: Slots::boxed(fluid, f64::INFINITY),
        }
    }
}

/// A particle simulation: state, stencils, PPE workspace and a linear solver.
#[derive(Debug)]
pub struct Simulation<'a, const D: usize, S> {
    settings: StepSettings<D>,
    particles: Particles<'a, D>,
    gfd: GfdOperator<'a, D>,
    matrix: Csr<'a>,
    work: WorkBuffers<'a, D>,
    solver: S,
    time: f64,
    steps: u64,
    initialised: bool,
    reference_number_density: f64,
    /// See [`StepState::gas_volume`].
    gas_volume: f64,
    gas_level_shift: f64,
    ballistic: usize,
    replaced_rows: usize,
    speed_limited: usize,
    droplets: usize,
    bubbles: usize,
    /// Set while stencils are rebuilt outside a step's own search (particles retired at its
    /// end, a restored state): the droplet and bubble marks and the bubble waits stay as the
    /// step left them, not re-read at other positions or another time.
    keep_marks: bool,
    /// See [`StepReport::cavity_rows`] and [`StepReport::cavity_gap`].
    cavity_rows: usize,
    cavity_gap: f64,
    projection_work: f64,
    /// The energy the collision guard, the speed limit and shifting changed this step (see
    /// [`StepReport`]), and the gas's share of the projection's.
    energy_changes: [f64; 4],
    /// 2d/(λ n₀) of the MPS Laplacian on the lattice.
    mps_laplacian: f64,
    /// The w₂ lattice table for the calibrated gas density, when it is on.
    gas_lattice: Option<crate::density::LatticeDensity>,
}

impl<'a, const D: usize, S: LinearSolver> Simulation<'a, D, S> {
    /// A simulation of `particles` (already filled) in `domain` (every point, ghosts included,
    /// must stay inside it).
    pub fn new(
        settings: StepSettings<D>,
        particles: Particles<'a, D>,
        domain: Aabb<D>,
        gfd: GfdBuffers<'a, D>,
        matrix: CsrBuffers<'a>,
        work: WorkBuffers<'a, D>,
        solver: S,
    ) -> Result<Self, KernelError> {
        settings.validate()?;
        let fluid_capacity = work.rhs.len();
        for (buffer, len, needed) in [
            ("work.old_position", work.old_position.len(), fluid_capacity),
            ("work.solution", work.solution.len(), fluid_capacity),
            ("work.column_slot", work.column_slot.len(), fluid_capacity),
            ("work.shift", work.shift.len(), 2 * fluid_capacity),
            ("work.old_gradient", work.old_gradient.len(), fluid_capacity),
            ("work.predicted", work.predicted.len(), fluid_capacity),
            (
                "work.interface_distance",
                work.interface_distance.len(),
                fluid_capacity,
            ),
            ("work.cluster", work.cluster.len(), 2 * fluid_capacity),
            ("work.bubble_since", work.bubble_since.len(), fluid_capacity),
            ("work.density", work.density.len(), particles.capacity()),
        ] {
            if len != needed {
                return Err(KernelError::BufferLength {
                    buffer,
                    len,
                    needed,
                });
            }
        }
        if particles.len() > fluid_capacity {
            return Err(KernelError::CapacityExceeded {
                capacity: fluid_capacity,
            });
        }
        for (i, ph) in particles.phase().iter().enumerate() {
            if settings.phase(*ph).is_none() {
                return Err(KernelError::UnknownPhase {
                    index: i,
                    phase: ph.0,
                    phases: settings.phases.len(),
                });
            }
        }
        let gfd = GfdOperator::new(domain, settings.gfd, gfd)?;
        let matrix = Csr::new(matrix)?;
        let (settings_gas_estimate, spacing, support) = (
            settings.gas_density,
            settings.spacing,
            settings.density_support,
        );
        Ok(Self {
            settings,
            particles,
            gfd,
            matrix,
            work,
            solver,
            time: 0.0,
            steps: 0,
            initialised: false,
            reference_number_density: 0.0,
            gas_volume: 0.0,
            gas_level_shift: 0.0,
            ballistic: 0,
            replaced_rows: 0,
            speed_limited: 0,
            droplets: 0,
            cavity_rows: 0,
            cavity_gap: 0.0,
            bubbles: 0,
            keep_marks: false,
            projection_work: 0.0,
            energy_changes: [0.0; 4],
            mps_laplacian: 0.0,
            gas_lattice: (settings_gas_estimate == DensityEstimate::Calibrated).then(|| {
                crate::density::LatticeDensity::new::<D>(DensityKernel::W2, spacing, support)
            }),
        }
        .with_mps_laplacian())
    }

    /// The MPS Laplacian constant 2d/(λ n₀) on the regular lattice of spacing L0 and support
    /// re (Koshizuka & Oka).
    fn with_mps_laplacian(mut self) -> Self {
        let re = self.settings.gfd.support;
        let (mut n0, mut wr2) = (0.0, 0.0);
        crate::density::for_each_lattice_point::<D>(self.settings.spacing, re, |r| {
            let w = weight::mps(r, re);
            n0 += w;
            wr2 += w * r * r;
        });
        let lambda = wr2 / n0;
        self.mps_laplacian = 2.0 * D as f64 / (lambda * n0);
        self
    }

    /// The settings.
    pub fn settings(&self) -> &StepSettings<D> {
        &self.settings
    }

    /// The particles (fluid, and the last step's ghosts).
    pub fn particles(&self) -> &Particles<'a, D> {
        &self.particles
    }

    /// The particles, to edit between steps. The next step initialises again: ghosts,
    /// stencils, and masses by Eq. 7 from the particles as they then are.
    /// Every bubble's wait ([`StepSettings::bubble_after`]) starts again.
    pub fn particles_mut(&mut self) -> &mut Particles<'a, D> {
        self.initialised = false;
        &mut self.particles
    }

    /// The stencils of the last step.
    pub fn gfd(&self) -> &GfdOperator<'a, D> {
        &self.gfd
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The linear solver.
    pub fn solver_mut(&mut self) -> &mut S {
        &mut self.solver
    }

    /// The largest initial number density (an interior particle's n₀), after the first step.
    pub fn reference_number_density(&self) -> f64 {
        self.reference_number_density
    }

    /// Everything that carries from one step to the next, for a checkpoint: restoring it into
    /// a simulation built the same way continues the run bit for bit.
    pub fn state(&self) -> StepState<'_, D> {
        let n = self.particles.len();
        StepState {
            time: self.time,
            steps: self.steps,
            initialised: self.initialised,
            reference_number_density: self.reference_number_density,
            gas_volume: self.gas_volume,
            position: self.particles.position(),
            velocity: self.particles.velocity(),
            pressure: self.particles.pressure(),
            mass: self.particles.mass(),
            number_density: self.particles.number_density(),
            flags: self.particles.flags(),
            old_gradient: &self.work.old_gradient[..n],
            predicted: &self.work.predicted[..n],
            density: &self.work.density[..self.particles.total()],
            bubble_since: &self.work.bubble_since[..n],
        }
    }

    /// The mirror particles of the last step (with [`Simulation::state`], for checkpoints).
    pub fn ghosts(&self) -> impl Iterator<Item = crate::particles::Ghost<D>> + '_ {
        (0..self.particles.ghost_count()).map(|k| self.particles.ghost(k))
    }

    /// Restore a [`StepState`] and the last step's mirror particles ([`Simulation::ghosts`])
    /// taken from a simulation with the same settings, particles (count, phases, rest
    /// densities) and buffers; the stencils are rebuilt where the last step built them.
    pub fn restore(
        &mut self,
        state: &StepState<'_, D>,
        ghosts: &[crate::particles::Ghost<D>],
    ) -> Result<(), KernelError> {
        let n = self.particles.len();
        for (buffer, len) in [
            ("state.position", state.position.len()),
            ("state.velocity", state.velocity.len()),
            ("state.pressure", state.pressure.len()),
            ("state.mass", state.mass.len()),
            ("state.number_density", state.number_density.len()),
            ("state.flags", state.flags.len()),
            ("state.old_gradient", state.old_gradient.len()),
            ("state.predicted", state.predicted.len()),
            // Empty: no wait carried (StepState::bubble_since).
            (
                "state.bubble_since",
                if state.bubble_since.is_empty() {
                    n
                } else {
                    state.bubble_since.len()
                },
            ),
        ] {
            if len != n {
                return Err(KernelError::BufferLength {
                    buffer,
                    len,
                    needed: n,
                });
            }
        }
        self.particles
            .position_mut()
            .copy_from_slice(state.position);
        self.particles
            .velocity_mut()
            .copy_from_slice(state.velocity);
        self.particles
            .pressure_mut()
            .copy_from_slice(state.pressure);
        self.particles.mass_mut().copy_from_slice(state.mass);
        self.particles
            .number_density_mut()
            .copy_from_slice(state.number_density);
        self.particles.flags_mut().copy_from_slice(state.flags);
        self.work.old_gradient[..n].copy_from_slice(state.old_gradient);
        self.work.predicted[..n].copy_from_slice(state.predicted);
        if state.bubble_since.is_empty() {
            self.work.bubble_since[..n].fill(f64::INFINITY);
        } else {
            self.work.bubble_since[..n].copy_from_slice(state.bubble_since);
        }
        if state.initialised {
            // The last step's stencils: its ghosts at its predicted positions, with the
            // state's droplet and bubble marks (the last step's).
            self.particles.clear_ghosts();
            self.particles
                .position_mut()
                .copy_from_slice(state.predicted);
            for g in ghosts {
                self.particles.push_ghost(*g)?;
            }
            self.stencils_keeping_marks()?;
            self.particles
                .position_mut()
                .copy_from_slice(state.position);
            let total = self.particles.total();
            if state.density.len() != total {
                return Err(KernelError::BufferLength {
                    buffer: "state.density",
                    len: state.density.len(),
                    needed: total,
                });
            }
            self.work.density[..total].copy_from_slice(state.density);
        }
        self.time = state.time;
        self.steps = state.steps;
        self.initialised = state.initialised;
        self.reference_number_density = state.reference_number_density;
        self.gas_volume = state.gas_volume;
        Ok(())
    }

    fn effects(&self) -> Effects {
        self.settings.effects
    }

    fn begin_context(&self, dt: f64) -> BeginContext {
        BeginContext {
            time: StepTime {
                time: self.time,
                dt,
                step: self.steps,
            },
        }
    }

    fn make_ghosts<B: Boundary<D>>(
        &mut self,
        boundary: &mut B,
        time: StepTime,
        gravity: Vector<D>,
    ) -> Result<(), StepError> {
        self.particles.clear_ghosts();
        if boundary.capabilities().contains(Capabilities::GHOSTS) {
            let mut ctx = GhostContext {
                time,
                support: self.settings.gfd.support,
                spacing: self.settings.spacing,
                gravity,
                particles: &mut self.particles,
            };
            boundary.generate_ghosts(&mut ctx)?;
        }
        if self.settings.gas_ghost_density {
            // The images' Neumann offset ρ_o g_eff·(r_m − r_o) was given with the owner's rest
            // density; a gas's hydrostatic gradient is that of its current density.
            for k in 0..self.particles.ghost_count() {
                let o = self.particles.ghost_owner(k);
                if let Some(rho) = self.gas_state_density(o) {
                    let f = rho / self.particles.rest_density()[o];
                    self.particles.scale_ghost_pressure_offset(k, f);
                }
            }
        }
        Ok(())
    }

    fn classify<B: Boundary<D>>(&mut self, boundary: &mut B) -> Result<usize, StepError> {
        let enabled = self.effects().contains(Effects::FREE_SURFACE);
        let f = self.particles.fields_mut();
        for fl in f.flags.iter_mut() {
            fl.set(ParticleFlags::FREE_SURFACE, false);
            fl.set(ParticleFlags::CAVITY, false);
        }
        if !enabled {
            return Ok(0);
        }
        let mut ctx = SurfaceContext {
            spacing: self.settings.spacing,
            positions: f.position,
            phases: f.phase,
            gfd: &self.gfd,
            flags: f.flags,
        };
        boundary.classify_surface(&mut ctx)?;
        Ok(ctx
            .flags
            .iter()
            .filter(|f| f.contains(ParticleFlags::FREE_SURFACE))
            .count())
    }

    /// Σ_j w(r_ij) over the neighbour row of `i`, within the density support (Eq. 6): fluid
    /// neighbours and the ghosts that count in the density, plus the walls' own contribution
    /// from plugins that provide one (fixed dummy particles behind a wall, at time `t`).
    fn number_density<B: Boundary<D>>(&self, i: usize, boundary: &B, t: f64) -> f64 {
        let re = self.settings.density_support;
        let p = self.particles.position_all();
        let n_fluid = self.particles.len();
        let kernel = if self
            .settings
            .phase(self.particles.phase()[i])
            .is_none_or(|ph| ph.model == PhaseModel::Incompressible)
        {
            DensityKernel::Sharp
        } else {
            DensityKernel::W2
        };
        let mut n = 0.0;
        // Rows list every neighbour within the support, whatever the cross-phase selection
        // of the stencils.
        let phase = self.particles.phase_all();
        let own_phase = match self.settings.phase_density {
            PhaseDensity::AllPhases => false,
            PhaseDensity::OwnPhaseLiquids => kernel == DensityKernel::Sharp,
            PhaseDensity::OwnPhase => true,
        };
        // A gas particle counts a liquid neighbour as the number of its own particles that
        // would fill that neighbour's volume: the gas's compression ratio ρ/ρ₀ (both started at
        // the spacing L0; see `StepSettings::gas_volume_weighting`).
        let compression = if self.settings.gas_volume_weighting && kernel == DensityKernel::W2 {
            self.gas_state_density(i)
                .map(|rho| rho / self.particles.rest_density()[i])
        } else {
            None
        };
        let models = &self.settings.phases;
        let bubbles = self.settings.marks_bubbles();
        for &j in self.gfd.neighbours(i) {
            let j = j as usize;
            // A liquid counts a bubble in it as its own (the bubble fills its volume).
            let bubble_in_liquid = bubbles
                && kernel == DensityKernel::Sharp
                && self.particles.flags()[self.particles.owner(j)].contains(ParticleFlags::BUBBLE);
            if own_phase && phase[j] != phase[i] && !bubble_in_liquid
                || kernel == DensityKernel::W2 && self.one_way_pair(i, j)
            {
                continue;
            }
            if j < n_fluid || self.particles.ghost_in_density(j - n_fluid) {
                let w = kernel.weight((p[j] - p[i]).norm(), re);
                n += match compression {
                    Some(c)
                        if phase[j] != phase[i]
                            && models
                                .get(phase[j].0 as usize)
                                .is_some_and(|m| m.model == PhaseModel::Incompressible) =>
                    {
                        w * c
                    }
                    _ => w,
                };
            }
        }
        if boundary.capabilities().contains(Capabilities::WALL_DENSITY) {
            let ctx = WallDensityContext {
                time: t,
                spacing: self.settings.spacing,
                support: re,
                kernel,
            };
            n += boundary.wall_number_density(&ctx, &p[i]);
        }
        n
    }

    /// Ghosts, stencils and surface at the initial positions; masses by Eq. 7,
    /// `m_i = ρ₀_i / Σ_j w(r_ij)` over the initial neighbours (ghosts included), so every
    /// particle starts at `ρ* = ρ₀`, also those near the free surface whose sums are short.
    fn initialise<B: Boundary<D>>(&mut self, boundary: &mut B) -> Result<(), StepError> {
        let ctx = self.begin_context(0.0);
        let gravity = self.gravity(boundary, &ctx);
        self.make_ghosts(boundary, ctx.time, gravity)?;
        let n = self.particles.len();
        self.work.bubble_since[..n].fill(f64::INFINITY);
        self.stencils()?;
        self.classify(boundary)?;
        let mut n0: f64 = 0.0;
        for i in 0..n {
            let ni = self.number_density(i, boundary, 0.0);
            if ni.is_nan() || ni <= 0.0 {
                return Err(StepError::Kernel(KernelError::NoNeighbours {
                    index: i,
                    position: Point::from_vector(&self.particles.position()[i]),
                }));
            }
            let f = self.particles.fields_mut();
            f.number_density[i] = ni;
            f.mass[i] = f.rest_density[i] / ni; // Eq. 7
            n0 = n0.max(ni);
        }
        self.reference_number_density = n0;
        self.gas_volume = self.gas_volume_and_slope(0.0).0;
        self.initialised = true;
        Ok(())
    }

    /// Neighbours and GFD stencils at the current positions, with the cross-phase selection of
    /// [`StepSettings::cross_phase_radius`]: all same-phase neighbours within re, and neighbours
    /// of another phase only within that radius (method notes §2, "adaptive particle
    /// selection").
    fn stencils(&mut self) -> Result<GfdReport, KernelError> {
        let n = self.particles.len();
        self.gfd
            .search_neighbours(self.particles.position_all(), n)?;
        self.fits()
    }

    /// [`Self::stencils`] outside a step's own search (particles retired at its end, a
    /// restored state): the droplet and bubble marks and the bubble waits stay the step's.
    fn stencils_keeping_marks(&mut self) -> Result<GfdReport, KernelError> {
        self.keep_marks = true;
        let stencils = self.stencils();
        self.keep_marks = false;
        stencils
    }

    /// The GFD fits on the neighbour lists just searched.
    fn fits(&mut self) -> Result<GfdReport, KernelError> {
        self.mark_droplets();
        let phase = self.particles.phase_all();
        let points = self.particles.position_all();
        let reach = self
            .settings
            .cross_phase_radius
            .map(|radius| radius * self.settings.spacing);
        let gas_reach = self
            .settings
            .gas_cross_phase_radius
            .map(|radius| radius * self.settings.spacing);
        let select = PhaseSelection {
            phase,
            reach,
            gas_reach,
            settings: &self.settings,
            particles: &self.particles,
        };
        let report = self.gfd.fit_with(points, self.particles.len(), select)?;
        if self.settings.interface_fraction {
            let l0 = self.settings.spacing;
            for i in 0..self.particles.len() {
                self.work.interface_distance[i] =
                    interface_distance(&self.gfd, &self.particles, l0, i);
            }
        }
        Ok(report)
    }

    fn gravity<B: Boundary<D>>(&self, boundary: &mut B, ctx: &BeginContext) -> Vector<D> {
        let mut g = Vector::<D>::zeros();
        if self.effects().contains(Effects::GRAVITY) {
            g += self.settings.gravity;
        }
        if self.effects().contains(Effects::BODY_FORCE)
            && boundary
                .capabilities()
                .contains(Capabilities::BODY_ACCELERATION)
        {
            g += boundary.body_acceleration(ctx);
        }
        g
    }

    fn next_dt(&self) -> f64 {
        match self.settings.time_step {
            TimeStep::Fixed { dt } => dt,
            TimeStep::Courant { max_dt, courant } => {
                let vmax = self
                    .particles
                    .velocity()
                    .iter()
                    .map(|v| v.norm())
                    .fold(0.0, f64::max);
                if vmax > 0.0 {
                    max_dt.min(courant * self.settings.spacing / vmax)
                } else {
                    max_dt
                }
            }
        }
    }

    /// Advance one step with no clock.
    pub fn step<B: Boundary<D>>(&mut self, boundary: &mut B) -> Result<StepReport, StepError> {
        self.step_timed(boundary, &mut ())
    }

    /// Advance one step, timing each stage with `clock`.
    pub fn step_timed<B: Boundary<D>, C: Clock>(
        &mut self,
        boundary: &mut B,
        clock: &mut C,
    ) -> Result<StepReport, StepError> {
        let caps = boundary.capabilities();
        if self.effects().contains(Effects::FREE_SURFACE)
            && !caps.contains(Capabilities::FREE_SURFACE)
        {
            return Err(StepError::Kernel(KernelError::InvalidSetting {
                field: "effects.free_surface",
                value: 1.0,
                expected: "a boundary plugin that classifies the free surface",
            }));
        }
        if !self.initialised {
            self.initialise(boundary)?;
        }
        let mut report = StepReport {
            step: self.steps,
            ..StepReport::default()
        };
        let mut t0 = clock.now_ns();
        let mut lap = |stage: Stage, clock: &mut C, report: &mut StepReport| {
            let t = clock.now_ns();
            report.stage_ns[stage as usize] += t.saturating_sub(t0);
            t0 = t;
        };

        // 1. Δt, plugins' start of step.
        let dt = self.next_dt();
        let ctx = self.begin_context(dt);
        if caps.contains(Capabilities::BEGIN_STEP) {
            boundary.begin_step(&ctx)?;
        }
        let gravity = self.gravity(boundary, &ctx);
        report.dt = dt;

        // 2. Predictor, Eqs. 3–4.
        self.predictor(dt, gravity);
        lap(Stage::Predictor, clock, &mut report);

        // 3. Ghosts at r*. Their velocity rule applies to the velocity relative to the uniform
        // acceleration of this step (gravity and body force act on images as on particles),
        // so a fluid at rest under gravity has no spurious divergence at walls.
        self.make_ghosts(boundary, ctx.time, gravity)?;
        self.particles
            .refresh_ghost_velocities_in_frame(&(gravity * dt));
        report.ghosts = self.particles.ghost_count();
        lap(Stage::Ghosts, clock, &mut report);

        // 4. Neighbours and stencils at r*.
        let n = self.particles.len();
        self.gfd
            .search_neighbours(self.particles.position_all(), n)?;
        lap(Stage::Neighbours, clock, &mut report);
        report.stencils = self.fits()?;
        self.work.predicted[..n].copy_from_slice(self.particles.position());
        lap(Stage::Stencils, clock, &mut report);

        // 5. Free surface.
        report.free_surface = self.classify(boundary)?;
        lap(Stage::FreeSurface, clock, &mut report);

        // 6–7. Density and PPE.
        let (isolated, density_error) = self.assemble(boundary, ctx.time.time + dt, dt)?;
        report.isolated = isolated;
        report.max_density_error = density_error;
        lap(Stage::Assembly, clock, &mut report);
        report.solve = self.solve()?;
        report.max_eos_gap = self.eos_gap();
        lap(Stage::Solve, clock, &mut report);

        // 8. Corrector, Eqs. 9–10.
        report.collisions = self.corrector(dt, gravity);
        report.ballistic = self.ballistic;
        report.replaced_rows = self.replaced_rows;
        report.speed_limited = self.speed_limited;
        report.droplets = self.droplets;
        report.cavity_rows = self.cavity_rows;
        report.cavity_gap = self.cavity_gap;
        report.bubbles = self.bubbles;
        report.projection_energy = self.projection_work;
        report.projection_energy_gas = self.energy_changes[0];
        report.collision_energy = self.energy_changes[1];
        report.speed_limit_energy = self.energy_changes[2];
        report.shifting_energy = self.energy_changes[3];
        report.gas_level_shift = self.gas_level_shift;
        lap(Stage::Corrector, clock, &mut report);

        // 9. Plugins, checks.
        if caps.contains(Capabilities::CONSTRAIN) {
            let n = self.particles.len();
            let (old, f) = (&self.work.old_position[..n], self.particles.fields_mut());
            let mut c = ConstrainContext {
                time: ctx.time,
                spacing: self.settings.spacing,
                old_positions: old,
                positions: &mut f.position[..n],
                velocities: &mut f.velocity[..n],
            };
            let before = mechanical_energy(c.positions, c.velocities, f.rest_density, gravity);
            report.constrained = boundary.constrain(&mut c)?;
            report.constraint_energy =
                mechanical_energy(c.positions, c.velocities, f.rest_density, gravity) - before;
        }
        report.max_speed = self.check()?;
        self.time += dt;
        self.steps += 1;
        report.time = self.time;
        if self.settings.retire_outside {
            report.retired = self.retire_outside(boundary)?;
        }
        if caps.contains(Capabilities::OBSERVE) {
            boundary.observe(&ObserveContext {
                time: ctx.time,
                gravity,
                particles: &self.particles,
                gfd: &self.gfd,
            })?;
        }
        lap(Stage::Finish, clock, &mut report);
        Ok(report)
    }

    /// Remove the fluid particles less than one L0 inside the domain's edge (see
    /// [`StepSettings::retire_outside`]); if any were, rebuild ghosts and stencils at the
    /// current positions, which the next predictor's viscous term reads.
    fn retire_outside<B: Boundary<D>>(
        &mut self,
        boundary: &mut B,
    ) -> Result<[usize; MAX_PHASES], StepError> {
        let mut retired = [0; MAX_PHASES];
        let l0 = self.settings.spacing;
        let domain = *self.gfd.search().domain();
        let inside = |p: &Vector<D>| {
            (0..D).all(|k| p[k] >= domain.min[k] + l0 && p[k] <= domain.max[k] - l0)
        };
        let mut i = 0;
        while i < self.particles.len() {
            if inside(&self.particles.position()[i]) {
                i += 1;
                continue;
            }
            // The last particle moves into slot i: so do its per-particle work entries.
            let last = self.particles.len() - 1;
            self.work.density.swap(i, last);
            self.work.old_gradient.swap(i, last);
            self.work.bubble_since.swap(i, last);
            if let Some(p) = self.particles.swap_remove(i)
                && let Some(count) = retired.get_mut(p.phase.0 as usize)
            {
                *count += 1;
            }
        }
        if retired.iter().any(|&c| c > 0) {
            let ctx = self.begin_context(0.0);
            let gravity = self.gravity(boundary, &ctx);
            self.make_ghosts(boundary, ctx.time, gravity)?;
            // The marks stay the step's: read again here, at the step's end time, they would
            // break a bubble's wait that the next step's search finds unbroken.
            self.stencils_keeping_marks()?;
            let n = self.particles.len();
            self.work.predicted[..n].copy_from_slice(self.particles.position());
        }
        Ok(retired)
    }

    /// Eqs. 3–4 with the viscous term of Eq. A11: `v* = v + Δt (ν∇²v + g)`, `r* = r + Δt v*`.
    fn predictor(&mut self, dt: f64, gravity: Vector<D>) {
        let n = self.particles.len();
        let viscous = self.effects().contains(Effects::VISCOSITY) && self.gfd.search().rows() == n;
        if viscous {
            self.particles.refresh_ghost_velocities();
        }
        let phases = &self.settings.phases;
        let f = self.particles.fields_mut();
        let (pos, vel, phase, rho0) = (f.position, f.velocity, f.phase, f.rest_density);
        // Viscous accelerations first (they read every velocity), kept in `old_position`
        // until the velocities are updated.
        let acc = &mut self.work.old_position[..n];
        let density = &self.work.density;
        for (i, a) in acc.iter_mut().enumerate() {
            *a = gravity;
            if viscous {
                let mu_i = phases[phase[i].0 as usize].viscosity;
                let mut lap = Vector::<D>::zeros();
                for (&j, c) in self
                    .gfd
                    .neighbours(i)
                    .iter()
                    .zip(self.gfd.laplacian_coefficients(i))
                {
                    let j = j as usize;
                    let mu_j = phases[phase[j].0 as usize].viscosity;
                    let mu = if mu_i + mu_j > 0.0 {
                        2.0 * mu_i * mu_j / (mu_i + mu_j) // Eq. A11
                    } else {
                        0.0
                    };
                    lap += (vel[j] - vel[i]) * (mu * c);
                }
                // The density of the particle: ρ₀ for a liquid, the last step's state for a gas.
                let rho_i = if density[i] > 0.0 {
                    density[i]
                } else {
                    rho0[i]
                };
                *a += lap / rho_i;
            }
        }
        // The old part of the pressure gradient (θ < 1), and v^k kept for the gas rows'
        // continuity.
        let theta = self.settings.pressure_theta;
        if theta < 1.0 {
            for (i, a) in acc.iter_mut().enumerate() {
                self.work.shift[i] = vel[i];
                *a -= self.work.old_gradient[i] * (1.0 - theta);
            }
        }
        for ((a, v), r) in acc.iter_mut().zip(vel.iter_mut()).zip(pos.iter_mut()) {
            *v += *a * dt;
            *a = *r; // now the start-of-step position r^k
            *r += *v * dt;
        }
    }

    /// Density ρ* (Eq. 6) and the PPE rows in gauge pressure (method notes §3).
    /// Returns (isolated rows, largest incompressible density error).
    fn assemble<B: Boundary<D>>(
        &mut self,
        boundary: &B,
        t: f64,
        dt: f64,
    ) -> Result<(usize, f64), StepError> {
        let n = self.particles.len();
        let total = self.particles.total();
        let source = self.step_source(dt);
        // Density used in ρ̄_ij: the reference density for incompressible phases.
        for k in 0..total {
            self.work.density[k] = self.particles.rest_density_all()[k];
        }
        let mut density_error: f64 = 0.0;
        // ρ* of every fluid particle (Eq. 6) into `rhs` for now; compressible phases use it in
        // ρ̄_ij too, and their ghosts take their owner's.
        for i in 0..n {
            let ni = self.number_density(i, boundary, t);
            self.particles.number_density_mut()[i] = ni;
            let mut rho_star = self.particles.mass()[i] * ni;
            if let Some(t) = &self.gas_lattice
                && self.is_gas(i)
            {
                rho_star = t.calibrated::<D>(self.particles.rest_density()[i], rho_star);
            }
            self.work.rhs[i] = rho_star;
            if let Some(rho_state) = self.gas_density(i, rho_star) {
                self.work.density[i] = rho_state;
            }
        }
        // A bubble stands for the liquid around it in ρ̄_ij.
        for i in 0..n {
            if self.is_bubble(i)
                && let Some(rho) = self.surrounding_liquid_density(i)
            {
                self.work.density[i] = rho;
            }
        }
        for k in n..total {
            let o = self.particles.ghost_owner(k - n);
            self.work.density[k] = self.work.density[o];
        }
        if self.settings.density_filter {
            self.filter_density_error();
        }
        self.matrix.clear();
        self.replaced_rows = 0;
        self.droplets = 0;
        self.cavity_rows = 0;
        self.cavity_gap = 0.0;
        let mut isolated = 0;
        let cavity_pressure = self.cavity_pressure();
        let ghosts_owner_offset = |k: usize| k - n;
        let few = self.settings.ballistic_below;
        for i in 0..n {
            let surface = self.particles.flags()[i].contains(ParticleFlags::FREE_SURFACE)
                || self.is_fragment(i, few);
            let rho0 = self.particles.rest_density()[i];
            let rho_star = self.work.rhs[i];
            // Divergence of v* by the GFD gradient (ghost velocities follow v*); with
            // `phase_divergence`, over neighbours of the particle's own phase only.
            let div = match source {
                PpeSource::Divergence | PpeSource::Mixed { .. } => {
                    let v = self.particles.velocity_all();
                    self.divergence(i, self.settings.phase_divergence, |j| v[j])
                }
                _ => 0.0,
            };
            let theta = self.settings.pressure_theta;
            // ∇·v^k of a gas particle for the θ-weighted continuity (θ < 1), with the ghosts'
            // velocities taken from their owners' v^k.
            let div_old = if theta < 1.0 && self.is_gas(i) {
                let vn = &self.work.shift;
                self.divergence(i, false, |j| {
                    if j < n {
                        vn[j]
                    } else {
                        let k = j - n;
                        self.particles
                            .ghost_velocity_for(k, &vn[self.particles.ghost_owner(k)])
                    }
                })
            } else {
                0.0
            };
            // A bubble keeps the Laplacian only: the liquid around it gives its pressure; with
            // `bubble_divergence` the liquid's divergence source too (every neighbour's
            // velocity), so that the liquid does not open round it.
            let gas = if self.is_bubble(i) {
                if self.settings.bubble_divergence {
                    let v = self.particles.velocity_all();
                    Some((-self.divergence(i, false, |j| v[j]) / dt, 0.0))
                } else {
                    Some((0.0, 0.0))
                }
            } else {
                self.gas_row(i, rho_star, div, div_old, dt)
            };
            let droplet = gas.is_none() && self.is_droplet(i);
            if droplet {
                self.droplets += 1;
            }
            if !surface && gas.is_none() && !droplet {
                density_error = density_error.max(libm::fabs(rho_star - rho0) / rho0);
            }
            let (b, beta) = match (gas, source) {
                (Some(row), _) => row,
                (None, _) if droplet => (0.0, 0.0),
                (None, s) => (
                    Self::water_source(s, self.settings.predicted_pull, rho_star, rho0, div, dt),
                    0.0,
                ),
            };
            let rho = &self.work.density;
            let gfd = &self.gfd;
            let particles = &self.particles;
            let (weighted, rho0_all, phase_all) = (
                self.settings.spacing_weighted_interface,
                self.particles.rest_density_all(),
                self.particles.phase_all(),
            );
            let fraction = self
                .settings
                .interface_fraction
                .then_some((&self.work.interface_distance[..n], particles));
            let pair_density = |i: usize, j: usize| {
                pair_density::<D>(fraction, weighted, rho, rho0_all, phase_all, i, j)
            };
            let mps_laplacian = self.mps_laplacian;
            let guard = self.settings.m_matrix_guard;
            let re = self.settings.gfd.support;
            let replaced = &mut self.replaced_rows;
            let slot = &mut self.work.column_slot;
            let mut rhs_i = b;
            let mut dirichlet = surface;
            let taper = match (self.settings.surface_taper, gas) {
                (Some((lo, hi)), None) => {
                    // Number density against the particle's own initial one (ρ₀ / m).
                    let ratio = rho_star / rho0;
                    let x = ((ratio - lo) / (hi - lo)).clamp(0.0, 1.0);
                    0.5 * (1.0 - libm::cos(core::f64::consts::PI * x))
                }
                _ => 1.0,
            };
            self.matrix.push_row(|cols, vals| {
                if dirichlet {
                    cols[0] = i as u32;
                    vals[0] = 1.0;
                    return Ok(1);
                }
                let cap = cols.len();
                let mut len = 0usize;
                // Put (column, value) into the row, merging repeated columns through `slot`.
                let mut add = |c: usize, v: f64, len: &mut usize| -> Result<(), KernelError> {
                    let s = slot[c] as usize;
                    if s < *len && cols[s] as usize == c {
                        vals[s] += v;
                    } else {
                        if *len == cap {
                            return Err(KernelError::CapacityExceeded { capacity: cap });
                        }
                        cols[*len] = c as u32;
                        vals[*len] = v;
                        slot[c] = *len as u32;
                        *len += 1;
                    }
                    Ok(())
                };
                add(i, 0.0, &mut len)?;
                let mut diag = 0.0;
                // The MPS Laplacian (2d/(λ n₀)) w(r_ij), all weights positive, replaces the GFD
                // row (a) for a particle inside the fluid whose stencil fell back to first
                // order (no Laplacian: a particle below a step of the free surface, whose
                // upper quadrant is empty), and (b) with the M-matrix guard, for a GFD row with a
                // negative weight.
                let pts = particles.position_all();
                let no_laplacian = matches!(
                    gfd.stencil_kind(i),
                    crate::gfd::StencilKind::FirstOrder | crate::gfd::StencilKind::Degenerate
                );
                let mps_row = no_laplacian
                    || (guard && gfd.laplacian_coefficients(i).iter().any(|c| *c < 0.0));
                if mps_row {
                    *replaced += 1;
                }
                for (&j, lap) in gfd.neighbours(i).iter().zip(gfd.laplacian_coefficients(i)) {
                    let j = j as usize;
                    let lap = if mps_row {
                        mps_laplacian * weight::mps((pts[j] - pts[i]).norm(), re)
                    } else {
                        *lap
                    };
                    let c = lap / pair_density(i, j); // Eq. 13
                    if c == 0.0 {
                        continue; // a neighbour outside the stencil (cross-phase selection)
                    }
                    diag += c;
                    if j < n {
                        add(j, -c, &mut len)?;
                    } else {
                        // Ghost: p_m = p_o + q (method notes §3), folded into the owner.
                        let k = ghosts_owner_offset(j);
                        let o = particles.ghost_owner(k);
                        add(o, -c, &mut len)?;
                        rhs_i += c * theta * particles.ghost_pressure_offset(k);
                    }
                }
                vals[0] += diag;
                // The diagonal after folding: a row without a usable Laplacian (a first-order or
                // degenerate stencil, or one whose only neighbours are its own images) is an
                // isolated particle; give it the atmospheric pressure (unless it is a gas, whose
                // equation of state still closes the row).
                let usable = vals[0] > 1e-12 * libm::fabs(diag) && diag > 0.0;
                vals[0] += beta; // Eq. 24: the compressible diagonal term
                if !usable && beta == 0.0 {
                    dirichlet = true;
                    cols[0] = i as u32;
                    vals[0] = 1.0;
                    return Ok(1);
                }
                // Surface taper: off-diagonal entries and the source scaled by τ, the diagonal
                // kept, so the pressure blends to atmospheric toward the surface.
                if taper < 1.0 {
                    for v in &mut vals[1..len] {
                        *v *= taper;
                    }
                    rhs_i *= taper;
                }
                Ok(len)
            })?;
            if dirichlet {
                rhs_i = 0.0;
                if surface && self.particles.flags()[i].contains(ParticleFlags::CAVITY) {
                    rhs_i = self.gas_pressure_around(i).unwrap_or_else(|| {
                        self.cavity_rows += 1;
                        cavity_pressure
                    });
                }
                if !surface {
                    isolated += 1;
                }
            }
            self.work.rhs[i] = rhs_i;
            // Reset the merge markers of this row's columns.
            let (cols, _) = self.matrix.view().row(i);
            for &c in cols {
                self.work.column_slot[c as usize] = u32::MAX;
            }
        }
        if self.cavity_rows > 0 {
            self.cavity_gap = self.gas_mean_pressure().unwrap_or(0.0) - cavity_pressure;
        }
        Ok((isolated, density_error))
    }

    /// The Dirichlet pressure of a cavity's surface ([`ParticleFlags::CAVITY`]) that faces no
    /// gas (see [`Self::gas_pressure_around`] for one that does): the mean gauge
    /// pressure of the gas particles at the last step where that is below atmospheric, else
    /// atmospheric (0 without gas or without a cavity; no pass at all without the free surface,
    /// one over the flags without a cavity).
    ///
    /// A cavity opens inside the liquid, where the flow separates at a corner; it is a void, not
    /// the pocket. Held at a pressure above the liquid's around it, it is pushed open step
    /// after step: with the gas's mean alone, the sloshing tank's pocket at +10 … +17 kPa (its
    /// water driven into the right tank) held a void opening at the channel's lips at that
    /// pressure and it grew from the lips into the channel and the left tank in 0.15 s
    /// (L0 = 0.01, 5.30 → 5.45 s) until the run blew up. Below atmospheric the gas's mean is
    /// the lower bound the cavity needs (the no-tension floor under a pocket below atmospheric).
    fn cavity_pressure(&self) -> f64 {
        if !self.effects().contains(Effects::FREE_SURFACE)
            || !self
                .particles
                .flags()
                .iter()
                .any(|f| f.contains(ParticleFlags::CAVITY))
        {
            return 0.0;
        }
        self.gas_mean_pressure().map_or(0.0, |p| p.min(0.0))
    }

    /// The mean gauge pressure (at the last step) of the gas particles, bubbles left out, if
    /// there are any.
    fn gas_mean_pressure(&self) -> Option<f64> {
        let (mut sum, mut count) = (0.0, 0usize);
        for (k, p) in self.particles.pressure().iter().enumerate() {
            if self.is_gas(k) && !self.is_bubble(k) {
                sum += p;
                count += 1;
            }
        }
        (count > 0).then(|| sum / count as f64)
    }

    /// The Wendland-weighted mean gauge pressure (at the last step) of `i`'s gas neighbours,
    /// bubbles left out and images included, if it has any: the Dirichlet pressure of a cavity's
    /// rim particle that faces the gas, whose void is then the gas's (an opening in the gas's
    /// particles at the interface, not a void in the liquid). An image reads its owner's. Held at atmospheric instead while
    /// the sealed sloshing tank's pocket was at +1.3 … +4.7 kPa, 1–9 such particles a step at
    /// the pocket's interface made a pressure step of that size across one spacing, which drew
    /// the air into the water until the run blew up (L0 = 0.01, 6.60 → 6.67 s).
    fn gas_pressure_around(&self, i: usize) -> Option<f64> {
        let h = 0.5 * self.settings.gfd.support;
        let (x, p) = (self.particles.position_all(), self.particles.pressure());
        let (mut sum, mut total) = (0.0, 0.0);
        for &j in self.gfd.neighbours(i) {
            let j = j as usize;
            let o = self.particles.owner(j);
            if self.is_gas(o) && !self.is_bubble(o) {
                let w = weight::wendland::<D>((x[j] - x[i]).norm(), h);
                sum += p[o] * w;
                total += w;
            }
        }
        (total > 0.0).then(|| sum / total)
    }

    /// See [`StepSettings::density_filter`]: replace ρ* of every incompressible, non-surface
    /// particle (in `work.rhs`) by `ρ₀ (1 + ē)`, with ē the Wendland-weighted mean of the
    /// relative density errors `ρ*/ρ₀ − 1` of itself and its incompressible, non-surface
    /// neighbours of its phase (an image counts with its owner's error).
    fn filter_density_error(&mut self) {
        let n = self.particles.len();
        let h = 0.5 * self.settings.density_support;
        let few = self.settings.ballistic_below;
        // The raw errors, in `solution` (free until the solve); NaN marks a particle that
        // neither is filtered nor counts (gas, surface, fragment).
        for i in 0..n {
            let skip = self.is_gas(i)
                || self.particles.flags()[i].contains(ParticleFlags::FREE_SURFACE)
                || self.is_fragment(i, few);
            self.work.solution[i] = if skip {
                f64::NAN
            } else {
                self.work.rhs[i] / self.particles.rest_density()[i] - 1.0
            };
        }
        let p = self.particles.position_all();
        let phase = self.particles.phase_all();
        let rho0 = self.particles.rest_density();
        let w0 = weight::wendland::<D>(0.0, h);
        for i in 0..n {
            let ei = self.work.solution[i];
            if ei.is_nan() {
                continue;
            }
            let (mut sum, mut wsum) = (w0 * ei, w0);
            for &j in self.gfd.neighbours(i) {
                let j = j as usize;
                let o = self.particles.owner(j);
                let eo = self.work.solution[o];
                if phase[o] != phase[i] || eo.is_nan() {
                    continue;
                }
                let w = weight::wendland::<D>((p[j] - p[i]).norm(), h);
                sum += w * eo;
                wsum += w;
            }
            self.work.rhs[i] = rho0[i] * (1.0 + sum / wsum);
        }
    }

    /// `∇·v` at particle `i` by the GFD gradient of Eq. 12, `Σ_j C_j·(v_j − v_i)`, with `velocity(j)`
    /// the velocity of neighbour `j` (fluid or ghost); with `own_phase`, over neighbours of the
    /// particle's own phase only.
    fn divergence(&self, i: usize, own_phase: bool, velocity: impl Fn(usize) -> Vector<D>) -> f64 {
        let ph = self.particles.phase_all();
        if own_phase && self.settings.phase_divergence_renormalised {
            // StepSettings::phase_divergence_renormalised.
            let x = self.particles.position_all();
            return self
                .gfd
                .renormalised_divergence(i, x, &velocity, |j| ph[j] == ph[i]);
        }
        let vi = velocity(i);
        let mut d = 0.0;
        for (&j, g) in self
            .gfd
            .neighbours(i)
            .iter()
            .zip(self.gfd.gradient_coefficients(i))
        {
            let j = j as usize;
            if own_phase && ph[j] != ph[i] {
                continue;
            }
            d += g.dot(&(velocity(j) - vi));
        }
        d
    }

    /// ρ̄_ij of Eqs. 12–13 (see [`StepSettings::spacing_weighted_interface`]).
    fn pair_density(&self, i: usize, j: usize) -> f64 {
        pair_density::<D>(
            self.settings.interface_fraction.then_some((
                &self.work.interface_distance[..self.particles.len()],
                &self.particles,
            )),
            self.settings.spacing_weighted_interface,
            &self.work.density,
            self.particles.rest_density_all(),
            self.particles.phase_all(),
            i,
            j,
        )
    }

    /// Right-hand side of an incompressible row for `source` (method notes §3).
    fn water_source(
        source: PpeSource,
        predicted: bool,
        rho_star: f64,
        rho0: f64,
        div: f64,
        dt: f64,
    ) -> f64 {
        let compression = (rho_star - rho0) / rho0 / (dt * dt);
        match source {
            PpeSource::Density => compression, // Eq. 5 with ρ^(k+1) = ρ₀
            PpeSource::RelaxedDensity { alpha } => alpha * compression,
            PpeSource::Divergence => -div / dt,
            PpeSource::Mixed { alpha } => {
                if predicted {
                    -(1.0 - alpha) * div / dt + alpha * compression
                } else {
                    -div / dt + alpha * compression
                }
            }
        }
    }

    /// The source of this step's rows: the settings' own, with the density term's α set to
    /// `min(Δt/τ, 1)` under [`StepSettings::relaxation_time`].
    fn step_source(&self, dt: f64) -> PpeSource {
        match (self.settings.source, self.settings.relaxation_time) {
            (PpeSource::Mixed { .. }, Some(tau)) => PpeSource::Mixed {
                alpha: (dt / tau).min(1.0),
            },
            (PpeSource::RelaxedDensity { .. }, Some(tau)) => PpeSource::RelaxedDensity {
                alpha: (dt / tau).min(1.0),
            },
            (source, _) => source,
        }
    }

    /// Whether particle `i` belongs to a compressible phase.
    fn is_gas(&self, i: usize) -> bool {
        is_gas_phase(self.settings.phase(self.particles.phase()[i]))
    }

    /// The density of gas particle `i` by the equation of state at its current pressure;
    /// `None` for an incompressible particle.
    fn gas_state_density(&self, i: usize) -> Option<f64> {
        let phase = self.settings.phase(self.particles.phase()[i])?;
        let PhaseModel::Polytropic {
            index,
            reference_pressure,
        } = phase.model
        else {
            return None;
        };
        let p = (self.settings.atmospheric_pressure + self.particles.pressure()[i])
            .max(1e-6 * reference_pressure);
        Some(polytropic_density(
            phase.density,
            reference_pressure,
            index,
            p,
        ))
    }

    /// See [`StepReport::max_eos_gap`].
    fn eos_gap(&self) -> f64 {
        let p_atm = self.settings.atmospheric_pressure;
        let mut gap: f64 = 0.0;
        for i in 0..self.particles.len() {
            let Some(phase) = self.settings.phase(self.particles.phase()[i]) else {
                continue;
            };
            if self.is_bubble(i) {
                continue; // its density in the operators is the liquid's
            }
            if let PhaseModel::Polytropic {
                index,
                reference_pressure,
            } = phase.model
            {
                let rho_star = self.work.density[i];
                let p = (p_atm + self.particles.pressure()[i]).max(0.0);
                let rho_eos = polytropic_density(phase.density, reference_pressure, index, p);
                gap = gap.max(libm::fabs(rho_star - rho_eos) / rho_star);
            }
        }
        gap
    }

    /// The density of gas particle `i` used in the operators (ρ̄_ij of Eqs. 12–13): the kernel
    /// sum ρ* with the paper's density source; with the divergence sources, whose state is
    /// carried by the pressure, the density of the current pressure by the equation of state.
    /// `None` for an incompressible particle.
    fn gas_density(&self, i: usize, rho_star: f64) -> Option<f64> {
        let phase = self.settings.phase(self.particles.phase()[i])?;
        let PhaseModel::Polytropic {
            index,
            reference_pressure,
        } = phase.model
        else {
            return None;
        };
        Some(match self.settings.source {
            PpeSource::Density | PpeSource::RelaxedDensity { .. } => rho_star,
            PpeSource::Divergence | PpeSource::Mixed { .. } => {
                let p = (self.settings.atmospheric_pressure + self.particles.pressure()[i])
                    .max(1e-6 * reference_pressure);
                polytropic_density(phase.density, reference_pressure, index, p)
            }
        })
    }

    /// For a gas particle, the (right-hand side, diagonal term) of its row, in gauge form
    /// `Σ a_ij (p̃_i − p̃_j) + β p̃_i = b`. The new density is closed by the polytropic law,
    /// linearised as `ρ^(k+1) = ρ_c + s (p̃^(k+1) − p̃_c)`: about the reference state (the paper's
    /// Eq. 21) or about the current pressure (the tangent), see [`EosClosure`].
    ///
    /// With the paper's density source ([`PpeSource::Density`] or
    /// [`PpeSource::RelaxedDensity`]) the row is Eq. 23–24: `b = (ρ* − ρ^(k+1))/(Δt² ρ*)`, the
    /// new density measured against the kernel sum ρ*. With the divergence sources the change
    /// of density comes from continuity instead, `(ρ^(k+1) − ρ_c)/(Δt ρ_c) = −∇·v^(k+1)`, and the
    /// row is `−∇·(∇p/ρ) + s p̃/(Δt² ρ_c) = −∇·v*/Δt + s p̃_c/(Δt² ρ_c)` (plus, for
    /// [`PpeSource::Mixed`], `α (ρ* − ρ_c)/(Δt² ρ*)` pulling the state toward the kernel sum).
    fn gas_row(
        &self,
        i: usize,
        rho_star: f64,
        div: f64,
        div_old: f64,
        dt: f64,
    ) -> Option<(f64, f64)> {
        let phase = self.settings.phase(self.particles.phase()[i])?;
        let PhaseModel::Polytropic {
            index,
            reference_pressure,
        } = phase.model
        else {
            return None;
        };
        let p_atm = self.settings.atmospheric_pressure;
        let rho_a0 = phase.density;
        let p_gauge = self.particles.pressure()[i];
        let (rho_c, slope, p_c) = match self.settings.closure {
            EosClosure::Linearised => {
                let s0 = rho_a0 / (index * reference_pressure);
                match self.settings.source {
                    // Eq. 21 about the reference state.
                    PpeSource::Density | PpeSource::RelaxedDensity { .. } => {
                        (rho_a0, s0, reference_pressure - p_atm)
                    }
                    // The same straight line, evaluated at the current pressure.
                    _ => (
                        rho_a0 + s0 * (p_atm + p_gauge - reference_pressure),
                        s0,
                        p_gauge,
                    ),
                }
            }
            EosClosure::Tangent => {
                let p_abs = (p_atm + p_gauge).max(1e-6 * reference_pressure);
                let rho = polytropic_density(rho_a0, reference_pressure, index, p_abs);
                (rho, rho / (index * p_abs), p_gauge)
            }
        };
        let inv_dt2 = 1.0 / (dt * dt);
        Some(match self.settings.source {
            PpeSource::Density | PpeSource::RelaxedDensity { .. } => (
                (rho_star - rho_c + slope * p_c) * inv_dt2 / rho_star, // Eq. 23
                slope * inv_dt2 / rho_star,                            // Eq. 24
            ),
            PpeSource::Divergence | PpeSource::Mixed { .. } => {
                let alpha = match (self.step_source(dt), self.settings.gas_alpha) {
                    (PpeSource::Mixed { .. }, Some(a)) => a,
                    (PpeSource::Mixed { alpha }, None) => alpha,
                    _ => 0.0,
                };
                let rho_pulled = if self.settings.predicted_pull {
                    rho_c * (1.0 - dt * div)
                } else {
                    rho_c
                };
                // In the unknown q = θ p^(k+1) (θ = 1: the plain implicit row).
                let theta = self.settings.pressure_theta;
                (
                    -div / dt - (1.0 - theta) * div_old / (theta * dt)
                        + slope * p_c * inv_dt2 / (theta * rho_c)
                        + alpha * (rho_star - rho_pulled) * inv_dt2 / rho_star,
                    slope * inv_dt2 / (theta * theta * rho_c),
                )
            }
        })
    }

    fn solve(&mut self) -> Result<SolveInfo, StepError> {
        let n = self.particles.len();
        let x = &mut self.work.solution[..n];
        // The unknown is q = θ p^(k+1) (see `StepSettings::pressure_theta`).
        let theta = self.settings.pressure_theta;
        x.copy_from_slice(&self.particles.pressure()[..n]);
        if theta < 1.0 {
            x.iter_mut().for_each(|q| *q *= theta);
        }
        let info = self
            .solver
            .solve(self.matrix.view(), &self.work.rhs[..n], x)
            .map_err(StepError::Solver)?;
        for (i, p) in x.iter().enumerate() {
            if !p.is_finite() {
                return Err(StepError::NonFinite {
                    quantity: "pressure",
                    index: i,
                    position: Point::from_vector(&self.particles.position()[i]),
                });
            }
        }
        if theta < 1.0 {
            x.iter_mut().for_each(|q| *q /= theta);
        }
        self.particles.pressure_mut().copy_from_slice(x);
        self.gas_level_shift = if self.settings.closed_gas_volume {
            self.hold_gas_volume()
        } else {
            0.0
        };
        if self.effects().contains(Effects::NO_TENSION) {
            let phases = &self.settings.phases;
            let f = self.particles.fields_mut();
            let liquid = |ph: &crate::particles::PhaseId| {
                phases[ph.0 as usize].model == PhaseModel::Incompressible
            };
            // The lowest ambient pressure: the atmosphere's, or a gas's below it (a bubble's
            // is the liquid's around it, not an ambient one).
            let floor = f
                .pressure
                .iter()
                .zip(f.phase.iter())
                .zip(f.flags.iter())
                .take(n)
                .filter(|((_, ph), fl)| !liquid(ph) && !fl.contains(ParticleFlags::BUBBLE))
                .fold(0.0, |m: f64, ((p, _), _)| m.min(*p));
            for (p, ph) in f.pressure.iter_mut().zip(f.phase.iter()).take(n) {
                if *p < floor && liquid(ph) {
                    *p = floor;
                }
            }
        }
        self.particles.refresh_ghost_pressures();
        Ok(info)
    }

    /// The gas's total volume in particle volumes, `Σ ρ₀/ρ(p + shift)` over the gas particles
    /// (ρ by the polytropic law, Eq. 18), and its derivative with respect to the shift.
    fn gas_volume_and_slope(&self, shift: f64) -> (f64, f64) {
        let p_atm = self.settings.atmospheric_pressure;
        let (mut volume, mut slope) = (0.0, 0.0);
        for (p, ph) in self.particles.pressure().iter().zip(self.particles.phase()) {
            let Some(PhaseModel::Polytropic {
                index,
                reference_pressure,
            }) = self.settings.phase(*ph).map(|ph| ph.model)
            else {
                continue;
            };
            let p_abs = (p_atm + p + shift).max(1e-6 * reference_pressure);
            let v = libm::pow(p_abs / reference_pressure, -1.0 / index);
            volume += v;
            slope -= v / (index * p_abs);
        }
        (volume, slope)
    }

    /// See [`StepSettings::closed_gas_volume`]: the uniform shift that gives the gas its
    /// initial total volume (Newton on the one unknown; the volume is smooth and monotone in
    /// it), applied to every fluid particle's pressure. Returns the shift (Pa).
    fn hold_gas_volume(&mut self) -> f64 {
        if self.gas_volume <= 0.0 {
            return 0.0;
        }
        let mut shift = 0.0;
        for _ in 0..8 {
            let (v, dv) = self.gas_volume_and_slope(shift);
            if dv == 0.0 {
                return 0.0;
            }
            let step = (v - self.gas_volume) / dv;
            shift -= step;
            if libm::fabs(step) < 1e-9 * self.settings.atmospheric_pressure {
                break;
            }
        }
        for p in self.particles.pressure_mut() {
            *p += shift;
        }
        shift
    }

    /// Eqs. 9–10: `v = v* − Δt (∇p/ρ)` (Eq. 12), then the collision guard if it is on, then
    /// `r = r_old + Δt v`. Returns the number of colliding pairs.
    fn corrector(&mut self, dt: f64, gravity: Vector<D>) -> usize {
        let n = self.particles.len();
        let rho = &self.work.density;
        let few = self.settings.ballistic_below;
        let mut ballistic = 0;
        let (mut work, mut gas_work) = (0.0, 0.0);
        for i in 0..n {
            if self.is_fragment(i, few) {
                ballistic += 1;
                self.work.old_gradient[i] = Vector::<D>::zeros();
                continue; // v = v*: gravity only
            }
            if self.is_bubble(i) {
                // Its velocity is the liquid's around it, set below.
                self.work.old_gradient[i] = Vector::<D>::zeros();
                continue;
            }
            let g = if self.settings.spacing_weighted_interface {
                let p = self.particles.pressure_all();
                let mut g = Vector::<D>::zeros();
                for (&j, c) in self
                    .gfd
                    .neighbours(i)
                    .iter()
                    .zip(self.gfd.gradient_coefficients(i))
                {
                    let j = j as usize;
                    g += c * ((p[j] - p[i]) / self.pair_density(i, j));
                }
                g
            } else {
                self.gfd
                    .gradient_over_density(i, self.particles.pressure_all(), rho)
            };
            let v_star = self.particles.velocity()[i];
            self.work.old_gradient[i] = g;
            let v = v_star - g * (self.settings.pressure_theta * dt);
            // Kinetic energy the projection added, per unit volume: ρ₀ (|v|² − |v*|²)/2.
            let w =
                0.5 * self.particles.rest_density()[i] * (v.norm_squared() - v_star.norm_squared());
            work += w;
            if self.is_gas(i) {
                gas_work += w;
            }
            self.particles.velocity_mut()[i] = v;
        }
        self.projection_work = work;
        self.energy_changes[0] = gas_work;
        if let Some(eps) = self.settings.gas_smoothing {
            self.smooth_gas_velocities(eps);
        }
        if self.bubbles > 0 {
            self.carry_bubbles();
        }
        let kinetic = |p: &Particles<'a, D>| {
            mechanical_energy(
                p.position(),
                p.velocity(),
                p.rest_density(),
                Vector::zeros(),
            )
        };
        self.ballistic = ballistic;
        // The guard's and the limit's energy changes, summed only when they are on.
        let collisions = if self.effects().contains(Effects::COLLISION) {
            let before = kinetic(&self.particles);
            let pairs = self.collide();
            self.energy_changes[1] = kinetic(&self.particles) - before;
            pairs
        } else {
            self.energy_changes[1] = 0.0;
            0
        };
        self.energy_changes[2] = 0.0;
        if let Some(limit) = self.settings.gas_speed_limit {
            let before = kinetic(&self.particles);
            self.speed_limited = self.limit_gas_speed(limit);
            if self.speed_limited > 0 {
                self.energy_changes[2] = kinetic(&self.particles) - before;
            }
        } else {
            self.speed_limited = 0;
        }
        let f = self.particles.fields_mut();
        for i in 0..n {
            f.position[i] = self.work.old_position[i] + f.velocity[i] * dt;
        }
        self.energy_changes[3] = 0.0;
        if self.effects().contains(Effects::SHIFTING) {
            self.shift(dt, gravity);
        }
        collisions
    }

    /// See [`StepSettings::gas_smoothing`]: XSPH on the gas particles, on the rows built at
    /// `r*` (images' velocities by their rule from the projected velocities). The increments
    /// go through `work.shift` (free until shifting) so every particle reads the same
    /// velocities.
    fn smooth_gas_velocities(&mut self, eps: f64) {
        let n = self.particles.len();
        let h = 0.5 * self.settings.gfd.support;
        self.particles.refresh_ghost_velocities();
        let p = self.particles.position_all();
        let v = self.particles.velocity_all();
        for i in 0..n {
            let mut dv = Vector::<D>::zeros();
            if self.is_gas(i) {
                let (mut sum, mut total) = (Vector::<D>::zeros(), 0.0);
                for &j in self.gfd.neighbours(i) {
                    let j = j as usize;
                    let w = weight::wendland::<D>((p[j] - p[i]).norm(), h);
                    sum += (v[j] - v[i]) * w;
                    total += w;
                }
                if total > 0.0 {
                    dv = sum * (eps / total);
                }
            }
            self.work.shift[i] = dv;
        }
        for (v, dv) in self
            .particles
            .velocity_mut()
            .iter_mut()
            .zip(&self.work.shift[..n])
        {
            *v += dv;
        }
    }

    /// See [`StepSettings::bubble_below`]: a bubble takes the Wendland-weighted mean velocity of
    /// its liquid neighbours (images by their rule from the projected velocities), through
    /// `work.shift` (free until shifting); one without a liquid neighbour keeps its own.
    fn carry_bubbles(&mut self) {
        let n = self.particles.len();
        let h = 0.5 * self.settings.gfd.support;
        self.particles.refresh_ghost_velocities();
        let p = self.particles.position_all();
        let v = self.particles.velocity_all();
        let phase = self.particles.phase_all();
        let phases = &self.settings.phases;
        let liquid = |j: usize| phases[phase[j].0 as usize].model == PhaseModel::Incompressible;
        for i in 0..n {
            let mut vi = v[i];
            if self.is_bubble(i) {
                let (mut sum, mut total) = (Vector::<D>::zeros(), 0.0);
                for &j in self.gfd.neighbours(i) {
                    let j = j as usize;
                    if liquid(j) {
                        let w = weight::wendland::<D>((p[j] - p[i]).norm(), h);
                        sum += v[j] * w;
                        total += w;
                    }
                }
                if total > 0.0 {
                    vi = sum / total;
                }
            }
            self.work.shift[i] = vi;
        }
        let carried = &self.work.shift[..n];
        self.particles.velocity_mut().copy_from_slice(carried);
    }

    /// See [`StepSettings::gas_speed_limit`]; returns the number of gas particles slowed.
    fn limit_gas_speed(&mut self, limit: f64) -> usize {
        let mut limited = 0;
        for i in 0..self.particles.len() {
            if !self.is_gas(i) {
                continue;
            }
            let v = self.particles.velocity()[i];
            let speed = v.norm();
            if speed > limit {
                self.particles.velocity_mut()[i] = v * (limit / speed);
                limited += 1;
            }
        }
        limited
    }

    /// Particle shifting of [`Shifting`](crate::settings::Shifting), on the rows built at `r*`
    /// (ghosts stay at `r*`; the fluid has moved by `Δt² ∇p/ρ` since, a small fraction of L0).
    /// Only incompressible particles move (a gas's spacing is its density) unless
    /// `Shifting::gas` is set; the concentration
    /// counts neighbours of the particle's own phase, and a particle next to another phase is
    /// treated like a free-surface particle (its shift is kept along the interface), unless
    /// `Shifting::across_phases` is set (every phase counts, only the free surface bounds), or
    /// for a gas particle `Shifting::gas_across_phases`.
    /// Pass 1 puts ∇C of every particle in the first half of `work.shift`; pass 2 turns it into
    /// the shift, in the second half; pass 3 applies it. `old_position` keeps `r^k` for the
    /// plugins' `constrain`.
    fn shift(&mut self, dt: f64, gravity: Vector<D>) {
        let n = self.particles.len();
        let l0 = self.settings.spacing;
        let h = 0.5 * self.settings.gfd.support;
        let sh = self.settings.shifting;
        let volume = libm::pow(l0, D as f64);
        let w_l0 = weight::wendland::<D>(l0, h);
        let few = self.settings.ballistic_below;
        let n_cap = self.work.shift.len() / 2;
        let p = self.particles.position_all();
        let phase = self.particles.phase_all();
        // Whether i counts every phase and is shifted freely next to another.
        let gas_across = sh.gas_across_phases && sh.gas;
        let settings = &self.settings;
        let across =
            |i: usize| sh.across_phases || gas_across && is_gas_phase(settings.phase(phase[i]));
        // Whether j counts in i's concentration (and its bounding normal).
        let one_way = self.settings.droplet_one_way;
        let particles = &self.particles;
        let counts = |i: usize, j: usize| {
            phase[j] == phase[i]
                || across(i)
                    && !(one_way && (is_droplet_of(particles, i) || is_droplet_of(particles, j)))
        };
        for i in 0..n {
            let mut grad = Vector::<D>::zeros();
            for &j in self.gfd.neighbours(i) {
                let j = j as usize;
                if !counts(i, j) {
                    continue;
                }
                let rij = p[i] - p[j];
                let r = rij.norm();
                if r > 1e-9 * l0 && r < 2.0 * h {
                    let ratio = weight::wendland::<D>(r, h) / w_l0;
                    let ratio2 = ratio * ratio;
                    // ∇_i W_ij = W'(r) r_ij / r.
                    grad += rij
                        * (volume
                            * (1.0 + sh.clustering * ratio2 * ratio2)
                            * weight::wendland_slope::<D>(r, h)
                            / r);
                }
            }
            self.work.shift[i] = grad;
        }
        let flags = self.particles.flags();
        let v = self.particles.velocity();
        let cap = sh.max_shift * l0;
        // On the free surface or (unless shifted across phases) next to another phase.
        let bounding = |i: usize| {
            flags[i].contains(ParticleFlags::FREE_SURFACE)
                || !across(i)
                    && self
                        .gfd
                        .neighbours(i)
                        .iter()
                        .any(|&j| phase[j as usize] != phase[i])
        };
        for (i, vi) in v.iter().enumerate() {
            let mut d = Vector::<D>::zeros();
            if !self.is_fragment(i, few)
                && (sh.gas || !self.is_gas(i))
                && (!one_way || !self.is_droplet(i))
                && !self.is_bubble(i)
            {
                let grad = self.work.shift[i];
                let a = match sh.gas_coefficient {
                    Some(a) if self.is_gas(i) => a,
                    _ => sh.coefficient,
                };
                let mut shift = -grad * (a * h * vi.norm() * dt);
                if bounding(i) {
                    // Normal: the summed ∇C of the bounding particles around (it points into
                    // the fluid; only its line matters).
                    let mut normal = grad;
                    for &j in self.gfd.neighbours(i) {
                        let j = j as usize;
                        if j < n && counts(i, j) && bounding(j) {
                            normal += self.work.shift[j];
                        }
                    }
                    let len = normal.norm();
                    if len > 0.0 {
                        let normal = normal / len;
                        shift -= normal * shift.dot(&normal);
                    } else {
                        shift = Vector::<D>::zeros();
                    }
                }
                let len = shift.norm();
                d = if len > cap {
                    shift * (cap / len)
                } else {
                    shift
                };
            }
            self.work.shift[n_cap + i] = d;
        }
        let f = self.particles.fields_mut();
        let mut potential = 0.0;
        for i in 0..n {
            let d = self.work.shift[n_cap + i];
            potential -= f.rest_density[i] * gravity.dot(&d);
            f.position[i] += d;
        }
        self.energy_changes[3] = potential;
    }

    /// The collision guard of [`Collision`](crate::settings::Collision) on the fluid pairs of the
    /// neighbour rows, at the predicted positions.
    fn collide(&mut self) -> usize {
        let n = self.particles.len();
        let c = self.settings.collision;
        let reach = c.distance * self.settings.spacing;
        let factor = 0.5 * (1.0 + c.restitution);
        let mut pairs = 0;
        // Whether the pair is a one-way droplet and the gas (tested before the velocities are
        // borrowed for writing).
        let one_way = |i: usize, j: usize, f: &crate::particles::FieldsMut<'_, D>| {
            self.settings.droplet_one_way
                && f.phase[i] != f.phase[j]
                && (f.flags[i].contains(ParticleFlags::DROPLET)
                    || f.flags[j].contains(ParticleFlags::DROPLET))
        };
        let f = self.particles.fields_mut();
        for i in 0..n {
            for &j in self.gfd.neighbours(i) {
                let j = j as usize;
                if j <= i || j >= n {
                    continue;
                }
                let d = f.position[j] - f.position[i];
                let r = d.norm();
                if r >= reach || r == 0.0 {
                    continue;
                }
                let normal = d / r;
                let approach = (f.velocity[j] - f.velocity[i]).dot(&normal);
                if approach < 0.0 {
                    if one_way(i, j, &f) {
                        // A one-way droplet is an obstacle the gas bounces off (the mass
                        // ratio's limit): the gas particle takes the whole change.
                        let dv = normal * ((1.0 + c.restitution) * approach);
                        if f.flags[i].contains(ParticleFlags::DROPLET) {
                            f.velocity[j] -= dv;
                        } else {
                            f.velocity[i] += dv;
                        }
                    } else {
                        let dv = normal * (factor * approach);
                        f.velocity[i] += dv;
                        f.velocity[j] -= dv;
                    }
                    pairs += 1;
                }
            }
        }
        pairs
    }

    /// See [`StepSettings::droplet_below`]: flag set by [`Self::mark_droplets`].
    fn is_droplet(&self, i: usize) -> bool {
        self.particles.flags()[i].contains(ParticleFlags::DROPLET)
    }

    /// See [`StepSettings::bubble_below`]: flag set by [`Self::mark_droplets`].
    fn is_bubble(&self, i: usize) -> bool {
        self.particles.flags()[i].contains(ParticleFlags::BUBBLE)
    }

    /// Flag the droplets of [`StepSettings::droplet_below`] and the bubbles of
    /// [`StepSettings::bubble_below`] on the neighbour lists just searched: liquid (gas)
    /// particles with fewer neighbours of their own phase than that (their own images not
    /// counted; every neighbour within the support, whatever the stencils keep).
    fn mark_droplets(&mut self) {
        let n = self.particles.len();
        if self.keep_marks {
            let flags = &self.particles.flags()[..n];
            self.bubbles = flags
                .iter()
                .filter(|f| f.contains(ParticleFlags::BUBBLE))
                .count();
            return;
        }
        let few = self.settings.droplet_below;
        let few_gas = self.settings.bubble_below;
        self.bubbles = 0;
        // A one-way droplet that another phase has come closer to than the collision distance
        // stays one until that particle has gone: rejoining the liquid would put the pair into
        // each other's stencils at a fraction of L0.
        let close = self.settings.collision.distance * self.settings.spacing;
        if self.settings.droplet_cluster_below > 0 || self.settings.bubble_cluster_below > 0 {
            self.find_clusters();
        }
        for i in 0..n {
            let was = self.particles.flags()[i].contains(ParticleFlags::DROPLET);
            let overlapped = self.settings.droplet_one_way && was && {
                let (phase, p) = (self.particles.phase_all(), self.particles.position_all());
                self.gfd.neighbours(i).iter().any(|&j| {
                    phase[j as usize] != phase[i] && (p[j as usize] - p[i]).norm() < close
                })
            };
            let gas = self.is_gas(i);
            let small = |below: usize| below > 0 && self.cluster_size(i) < below;
            // An overlapped one-way droplet stays one, whichever rule made it.
            let droplet = !gas
                && (overlapped
                    || few > 0 && self.own_phase_neighbours(i) < few
                    || small(self.settings.droplet_cluster_below));
            let rule = gas
                && (few_gas > 0 && self.own_phase_neighbours(i) < few_gas
                    || small(self.settings.bubble_cluster_below))
                && !(self.settings.bubble_off_walls && self.on_a_wall(i));
            // How long the rule has held (StepSettings::bubble_after).
            let since = &mut self.work.bubble_since[i];
            if !rule {
                *since = f64::INFINITY;
            } else if *since > self.time {
                *since = self.time;
            }
            // Held for bubble_after, up to the rounding of the time as a sum of steps (below
            // 1e-9 of it for a million steps).
            let held = self.time - *since;
            let bubble = rule && held >= self.settings.bubble_after - 1e-9 * self.time.abs();
            self.bubbles += usize::from(bubble);
            let flags = &mut self.particles.fields_mut().flags[i];
            flags.set(ParticleFlags::DROPLET, droplet);
            flags.set(ParticleFlags::BUBBLE, bubble);
        }
    }

    /// The own-phase clusters of [`StepSettings::droplet_cluster_below`] on the neighbour lists
    /// just searched: fluid particles of one phase linked through neighbours within the support
    /// (images not counted), by union–find with path halving in `work.cluster`. Afterwards each
    /// particle's entry in the first half is its cluster's root and the root's entry in the
    /// second half the cluster's size.
    fn find_clusters(&mut self) {
        let n = self.particles.len();
        let half = self.work.cluster.len() / 2;
        let phase = self.particles.phase_all();
        let (parent, size) = self.work.cluster.split_at_mut(half);
        fn root(parent: &mut [u32], mut i: usize) -> usize {
            while parent[i] as usize != i {
                let up = parent[parent[i] as usize];
                parent[i] = up;
                i = up as usize;
            }
            i
        }
        for (i, p) in parent[..n].iter_mut().enumerate() {
            *p = i as u32;
        }
        for i in 0..n {
            for &j in self.gfd.neighbours(i) {
                let j = j as usize;
                if j < n && j != i && phase[j] == phase[i] {
                    let (a, b) = (root(parent, i), root(parent, j));
                    if a != b {
                        // The smaller index becomes the root: a deterministic labelling.
                        parent[a.max(b)] = a.min(b) as u32;
                    }
                }
            }
        }
        size[..n].fill(0);
        for i in 0..n {
            let r = root(parent, i);
            parent[i] = r as u32;
            size[r] += 1;
        }
    }

    /// Whether `i`'s own mirror image is among its neighbours closer than 2 L0: `i` is within
    /// one spacing of a wall ([`StepSettings::bubble_off_walls`]).
    fn on_a_wall(&self, i: usize) -> bool {
        let n = self.particles.len();
        let p = self.particles.position_all();
        let reach = 2.0 * self.settings.spacing;
        self.gfd.neighbours(i).iter().any(|&j| {
            let j = j as usize;
            j >= n && self.particles.ghost_owner(j - n) == i && (p[j] - p[i]).norm() < reach
        })
    }

    /// The size of `i`'s own-phase cluster (after [`Self::find_clusters`]).
    fn cluster_size(&self, i: usize) -> usize {
        let half = self.work.cluster.len() / 2;
        let root = self.work.cluster[i] as usize;
        self.work.cluster[half + root] as usize
    }

    /// The Wendland-weighted mean rest density of `i`'s liquid neighbours (images included),
    /// if it has any.
    fn surrounding_liquid_density(&self, i: usize) -> Option<f64> {
        let h = 0.5 * self.settings.gfd.support;
        let (p, phase) = (self.particles.position_all(), self.particles.phase_all());
        let rho0 = self.particles.rest_density_all();
        let (mut sum, mut total) = (0.0, 0.0);
        for &j in self.gfd.neighbours(i) {
            let j = j as usize;
            if self.settings.phases[phase[j].0 as usize].model == PhaseModel::Incompressible {
                let w = weight::wendland::<D>((p[j] - p[i]).norm(), h);
                sum += rho0[j] * w;
                total += w;
            }
        }
        (total > 0.0).then(|| sum / total)
    }

    /// Neighbours of `i`'s own phase within the support, `i`'s own images not counted.
    fn own_phase_neighbours(&self, i: usize) -> usize {
        let n = self.particles.len();
        let phase = self.particles.phase_all();
        self.gfd
            .neighbours(i)
            .iter()
            .map(|&j| j as usize)
            .filter(|&j| phase[j] == phase[i] && (j < n || self.particles.ghost_owner(j - n) != i))
            .count()
    }

    /// With [`StepSettings::droplet_one_way`], whether `i` and `j` are a droplet (or its image)
    /// and a particle of another phase, which do not act on each other.
    fn one_way_pair(&self, i: usize, j: usize) -> bool {
        self.settings.droplet_one_way
            && self.particles.phase_all()[i] != self.particles.phase_all()[j]
            && (is_droplet_of(&self.particles, i) || is_droplet_of(&self.particles, j))
    }

    /// Whether particle `i` is a fragment: fewer than `few` neighbours (ghosts included) or a
    /// degenerate stencil. Fragments get `p = p_atm` and move ballistically.
    fn is_fragment(&self, i: usize, few: usize) -> bool {
        self.gfd.neighbours(i).len() < few
            || self.gfd.stencil_kind(i) == crate::gfd::StencilKind::Degenerate
    }

    /// Finite and speed checks; returns the largest speed.
    fn check(&self) -> Result<f64, StepError> {
        let mut vmax: f64 = 0.0;
        for (i, (p, v)) in self
            .particles
            .position()
            .iter()
            .zip(self.particles.velocity())
            .enumerate()
        {
            let speed = v.norm();
            if !(speed.is_finite() && p.iter().all(|c| c.is_finite())) {
                return Err(StepError::NonFinite {
                    quantity: if speed.is_finite() {
                        "position"
                    } else {
                        "velocity"
                    },
                    index: i,
                    position: Point::from_vector(p),
                });
            }
            if speed > self.settings.max_speed {
                return Err(StepError::Runaway {
                    index: i,
                    speed,
                    position: Point::from_vector(p),
                });
            }
            vmax = vmax.max(speed);
        }
        Ok(vmax)
    }
}

/// Capacities of a simulation built by [`Simulation::boxed`].
#[cfg(feature = "std")]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Capacity {
    /// Fluid particles.
    pub fluid: usize,
    /// Ghost (mirror) particles.
    pub ghosts: usize,
    /// Neighbours per particle.
    pub max_neighbours: usize,
}

#[cfg(feature = "std")]
impl<const D: usize> Simulation<'static, D, crate::linsolve::BiCgStab<'static>> {
    /// A simulation on heap buffers (allocated here, once) with the kernel's BiCGSTAB solver.
    pub fn boxed<I: IntoIterator<Item = crate::particles::NewParticle<D>>>(
        settings: StepSettings<D>,
        particles: I,
        domain: Aabb<D>,
        capacity: Capacity,
        solver: crate::linsolve::SolverSettings,
        preconditioner: crate::linsolve::Preconditioner,
    ) -> Result<Self, KernelError> {
        use crate::linsolve::{BiCgStab, BiCgStabBuffers};
        let entries = capacity.fluid * (capacity.max_neighbours + 1);
        let solver = BiCgStab::new(
            solver,
            preconditioner,
            BiCgStabBuffers::boxed(capacity.fluid, entries),
        )?;
        Simulation::boxed_with(settings, particles, domain, capacity, solver)
    }
}

#[cfg(feature = "std")]
impl<const D: usize, S: LinearSolver> Simulation<'static, D, S> {
    /// A simulation on heap buffers (allocated here, once) with the given solver.
    pub fn boxed_with<I: IntoIterator<Item = crate::particles::NewParticle<D>>>(
        settings: StepSettings<D>,
        particles: I,
        domain: Aabb<D>,
        capacity: Capacity,
        solver: S,
    ) -> Result<Self, KernelError> {
        use crate::particles::{GhostBuffers, ParticleBuffers};
        let points = capacity.fluid + capacity.ghosts;
        let mut p = Particles::with_ghosts(
            ParticleBuffers::boxed(points),
            GhostBuffers::boxed(capacity.ghosts),
        )?;
        p.extend(particles)?;
        if p.len() > capacity.fluid {
            return Err(KernelError::CapacityExceeded {
                capacity: capacity.fluid,
            });
        }
        let gfd_sizes =
            GfdBuffers::<D>::sizes(&domain, &settings.gfd, points, capacity.max_neighbours)?;
        let mut gfd = GfdBuffers::boxed(&gfd_sizes);
        // Rows only for fluid particles.
        let entries = capacity.fluid * capacity.max_neighbours;
        gfd.row_len = Slots::boxed(capacity.fluid, 0);
        gfd.rows = Slots::boxed(entries, 0);
        gfd.gradient = Slots::boxed(entries, Vector::<D>::zeros());
        gfd.laplacian = Slots::boxed(entries, 0.0);
        gfd.kind = Slots::boxed(capacity.fluid, Default::default());
        gfd.support = Slots::boxed(capacity.fluid, 0.0);
        Simulation::new(
            settings,
            p,
            domain,
            gfd,
            CsrBuffers::boxed(
                capacity.fluid,
                capacity.fluid * (capacity.max_neighbours + 1),
            ),
            WorkBuffers::boxed(capacity.fluid, points),
            solver,
        )
    }
}
