//! The boundary-plugin interface: hooks the step calls, each with a no-op default.
//!
//! A plugin (walls, a moving piston, free-surface detection, a probe, …) implements
//! [`Boundary`] and says through [`Boundary::capabilities`] which hooks it uses: a stage no
//! plugin asked for is not run at all. Every hook receives a context struct, so new fields can be
//! added without breaking plugins. Several plugins combine as a tuple, `(walls, surface, probe)`,
//! called in order; `()` is the empty plugin. The built-in plugins and the guide to writing one
//! live in the `cushion-boundaries` crate, which re-exports this module.
//!
//! Stage order within one step (paper Fig. 1):
//! 1. [`begin_step`](Boundary::begin_step): time `t`, step size `Δt` known; move walls.
//! 2. [`body_acceleration`](Boundary::body_acceleration): a uniform acceleration added to
//!    gravity (a tank-frame inertial force), used in the predictor and in `g_eff`.
//! 3. predictor `v*`, `r*` (kernel).
//! 4. [`generate_ghosts`](Boundary::generate_ghosts): mirror particles at `r*`.
//! 5. neighbours and GFD stencils at `r*` (kernel).
//! 6. [`classify_surface`](Boundary::classify_surface): free-surface flags.
//! 7. density, PPE, solve, corrector, position update (kernel).
//! 8. [`constrain`](Boundary::constrain): positions and velocities after the update.
//! 9. [`observe`](Boundary::observe): read the finished step (probes, monitors).

use core::fmt;

use crate::error::KernelError;
use crate::geometry::Vector;
use crate::gfd::GfdOperator;
use crate::particles::{Ghost, ParticleFlags, Particles, PhaseId};

/// Which hooks a plugin uses (a bit set).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Capabilities(pub u16);

impl Capabilities {
    /// No hooks.
    pub const NONE: Capabilities = Capabilities(0);
    /// [`Boundary::begin_step`].
    pub const BEGIN_STEP: Capabilities = Capabilities(1);
    /// [`Boundary::body_acceleration`].
    pub const BODY_ACCELERATION: Capabilities = Capabilities(1 << 1);
    /// [`Boundary::generate_ghosts`].
    pub const GHOSTS: Capabilities = Capabilities(1 << 2);
    /// [`Boundary::classify_surface`].
    pub const FREE_SURFACE: Capabilities = Capabilities(1 << 3);
    /// [`Boundary::constrain`].
    pub const CONSTRAIN: Capabilities = Capabilities(1 << 4);
    /// [`Boundary::observe`].
    pub const OBSERVE: Capabilities = Capabilities(1 << 5);
    /// [`Boundary::wall_number_density`].
    pub const WALL_DENSITY: Capabilities = Capabilities(1 << 6);

    /// Whether every bit of `other` is set.
    pub const fn contains(self, other: Capabilities) -> bool {
        self.0 & other.0 == other.0
    }

    /// The union.
    pub const fn union(self, other: Capabilities) -> Capabilities {
        Capabilities(self.0 | other.0)
    }
}

impl core::ops::BitOr for Capabilities {
    type Output = Capabilities;
    fn bitor(self, rhs: Capabilities) -> Capabilities {
        self.union(rhs)
    }
}

/// An error a plugin reports; it becomes the step's error.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PluginError {
    /// The plugin's name.
    pub plugin: &'static str,
    /// What went wrong.
    pub reason: &'static str,
    /// The particle concerned, if any.
    pub particle: Option<usize>,
    /// A kernel error underneath, if any (ghost capacity, say).
    pub source: Option<KernelError>,
}

impl PluginError {
    /// An error of `plugin` for `reason`.
    pub const fn new(plugin: &'static str, reason: &'static str) -> Self {
        Self {
            plugin,
            reason,
            particle: None,
            source: None,
        }
    }

    /// The same error, about particle `i`.
    pub const fn at(mut self, i: usize) -> Self {
        self.particle = Some(i);
        self
    }

    /// Wrap a kernel error met by `plugin`.
    pub const fn kernel(plugin: &'static str, e: KernelError) -> Self {
        Self {
            plugin,
            reason: "kernel refused",
            particle: None,
            source: Some(e),
        }
    }
}

impl fmt::Display for PluginError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "boundary plugin `{}`: {}", self.plugin, self.reason)?;
        if let Some(i) = self.particle {
            write!(f, " (particle {i})")?;
        }
        if let Some(e) = &self.source {
            write!(f, ": {e}")?;
        }
        Ok(())
    }
}

impl core::error::Error for PluginError {}

/// Time of the step being taken.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepTime {
    /// Time at the start of the step (s).
    pub time: f64,
    /// Step size Δt (s).
    pub dt: f64,
    /// Index of the step (0 for the first).
    pub step: u64,
}

/// Context of [`Boundary::begin_step`] and [`Boundary::body_acceleration`].
#[derive(Clone, Copy, Debug)]
pub struct BeginContext {
    /// The step's time.
    pub time: StepTime,
}

/// Context of [`Boundary::generate_ghosts`]: the fluid at the predicted positions `r*`, and a
/// way to add ghosts.
#[derive(Debug)]
pub struct GhostContext<'c, 'a, const D: usize> {
    /// The step's time; the positions are the predictions for `time + dt`.
    pub time: StepTime,
    /// Support radius re (m): ghosts farther than this from their owner's neighbours are useless.
    pub support: f64,
    /// Particle spacing L0 (m).
    pub spacing: f64,
    /// Gravity plus every plugin's body acceleration (m/s²).
    pub gravity: Vector<D>,
    pub(crate) particles: &'c mut Particles<'a, D>,
}

impl<const D: usize> GhostContext<'_, '_, D> {
    /// Number of fluid particles.
    pub fn fluid_len(&self) -> usize {
        self.particles.len()
    }

    /// Fluid positions (m).
    pub fn positions(&self) -> &[Vector<D>] {
        self.particles.position()
    }

    /// Fluid velocities (m/s).
    pub fn velocities(&self) -> &[Vector<D>] {
        self.particles.velocity()
    }

    /// Fluid reference densities (kg/m³).
    pub fn rest_densities(&self) -> &[f64] {
        self.particles.rest_density()
    }

    /// Fluid phases.
    pub fn phases(&self) -> &[PhaseId] {
        self.particles.phase()
    }

    /// Add a ghost.
    pub fn push(&mut self, ghost: Ghost<D>) -> Result<usize, KernelError> {
        self.particles.push_ghost(ghost)
    }
}

/// The weight of the number-density sum (paper Eqs. 6, 8).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DensityKernel {
    /// The sharp MPS weight `re/r − 1` (incompressible phases).
    Sharp,
    /// The slow-slope `w₂` of Eq. 8 (compressible phases).
    W2,
}

impl DensityKernel {
    /// The weight at distance `r` for support `re`.
    pub fn weight(self, r: f64, re: f64) -> f64 {
        match self {
            DensityKernel::Sharp => crate::weight::mps(r, re),
            DensityKernel::W2 => crate::weight::w2(r, re),
        }
    }
}

/// Context of [`Boundary::wall_number_density`].
#[derive(Clone, Copy, Debug)]
pub struct WallDensityContext {
    /// Time the positions belong to (s).
    pub time: f64,
    /// Particle spacing L0 (m).
    pub spacing: f64,
    /// Density support radius (m).
    pub support: f64,
    /// The weight to sum.
    pub kernel: DensityKernel,
}

impl WallDensityContext {
    /// The weight at distance `r`.
    pub fn weight(&self, r: f64) -> f64 {
        self.kernel.weight(r, self.support)
    }
}

/// Context of [`Boundary::classify_surface`].
#[derive(Debug)]
pub struct SurfaceContext<'c, 'a, const D: usize> {
    /// Particle spacing L0 (m).
    pub spacing: f64,
    /// Positions of fluid particles then ghosts (m).
    pub positions: &'c [Vector<D>],
    /// Phases of fluid particles then ghosts.
    pub phases: &'c [PhaseId],
    /// Neighbour rows and stencils (one row per fluid particle).
    pub gfd: &'c GfdOperator<'a, D>,
    /// Flags of the fluid particles; [`ParticleFlags::FREE_SURFACE`] and
    /// [`ParticleFlags::CAVITY`] are cleared before the hook runs.
    pub flags: &'c mut [ParticleFlags],
}

/// Context of [`Boundary::constrain`]: the fluid after the position update.
#[derive(Debug)]
pub struct ConstrainContext<'c, const D: usize> {
    /// The step's time (positions are at `time + dt`).
    pub time: StepTime,
    /// Particle spacing L0 (m).
    pub spacing: f64,
    /// Positions at the start of the step (m).
    pub old_positions: &'c [Vector<D>],
    /// Positions (m), to correct.
    pub positions: &'c mut [Vector<D>],
    /// Velocities (m/s), to correct.
    pub velocities: &'c mut [Vector<D>],
}

/// Context of [`Boundary::observe`]: the finished step.
#[derive(Debug)]
pub struct ObserveContext<'c, 'a, const D: usize> {
    /// The step just taken (time at its start).
    pub time: StepTime,
    /// Gravity plus body accelerations (m/s²).
    pub gravity: Vector<D>,
    /// Particles (fluid and the step's ghosts) at the end of the step.
    pub particles: &'c Particles<'a, D>,
    /// Neighbour rows and stencils of the step (built at `r*`).
    pub gfd: &'c GfdOperator<'a, D>,
}

/// A boundary plugin. Every hook defaults to doing nothing; declare the ones you implement in
/// [`capabilities`](Boundary::capabilities), or they are not called.
pub trait Boundary<const D: usize> {
    /// The hooks this plugin uses.
    fn capabilities(&self) -> Capabilities;

    /// Start of a step: `t` and `Δt` are known.
    fn begin_step(&mut self, _ctx: &BeginContext) -> Result<(), PluginError> {
        Ok(())
    }

    /// A uniform acceleration (m/s²) added to gravity for this step.
    fn body_acceleration(&mut self, _ctx: &BeginContext) -> Vector<D> {
        Vector::<D>::zeros()
    }

    /// Add ghost particles for the predicted positions.
    fn generate_ghosts(&mut self, _ctx: &mut GhostContext<'_, '_, D>) -> Result<(), PluginError> {
        Ok(())
    }

    /// Flag free-surface particles.
    fn classify_surface(
        &mut self,
        _ctx: &mut SurfaceContext<'_, '_, D>,
    ) -> Result<(), PluginError> {
        Ok(())
    }

    /// Correct positions and velocities after the update; return how many particles were
    /// corrected.
    fn constrain(&mut self, _ctx: &mut ConstrainContext<'_, D>) -> Result<usize, PluginError> {
        Ok(0)
    }

    /// Read the finished step.
    fn observe(&mut self, _ctx: &ObserveContext<'_, '_, D>) -> Result<(), PluginError> {
        Ok(())
    }

    /// The walls' contribution to the number density at `position` (Eq. 6): the sum of the
    /// weight over fixed dummy particles behind the walls. A plugin that provides it marks its
    /// ghosts as not counting in the density (see `Ghost::in_density`), so the image of a
    /// particle does not approach it at twice its speed.
    fn wall_number_density(&self, _ctx: &WallDensityContext, _position: &Vector<D>) -> f64 {
        0.0
    }
}

impl<const D: usize> Boundary<D> for () {
    fn capabilities(&self) -> Capabilities {
        Capabilities::NONE
    }
}

impl<const D: usize, B: Boundary<D> + ?Sized> Boundary<D> for &mut B {
    fn capabilities(&self) -> Capabilities {
        (**self).capabilities()
    }
    fn begin_step(&mut self, ctx: &BeginContext) -> Result<(), PluginError> {
        (**self).begin_step(ctx)
    }
    fn body_acceleration(&mut self, ctx: &BeginContext) -> Vector<D> {
        (**self).body_acceleration(ctx)
    }
    fn generate_ghosts(&mut self, ctx: &mut GhostContext<'_, '_, D>) -> Result<(), PluginError> {
        (**self).generate_ghosts(ctx)
    }
    fn classify_surface(&mut self, ctx: &mut SurfaceContext<'_, '_, D>) -> Result<(), PluginError> {
        (**self).classify_surface(ctx)
    }
    fn constrain(&mut self, ctx: &mut ConstrainContext<'_, D>) -> Result<usize, PluginError> {
        (**self).constrain(ctx)
    }
    fn observe(&mut self, ctx: &ObserveContext<'_, '_, D>) -> Result<(), PluginError> {
        (**self).observe(ctx)
    }
    fn wall_number_density(&self, ctx: &WallDensityContext, position: &Vector<D>) -> f64 {
        (**self).wall_number_density(ctx, position)
    }
}

/// An optional plugin: `None` has no capabilities, so none of its stages run (a plugin a scene
/// switches off costs nothing).
impl<const D: usize, B: Boundary<D>> Boundary<D> for Option<B> {
    fn capabilities(&self) -> Capabilities {
        self.as_ref()
            .map_or(Capabilities::NONE, Boundary::capabilities)
    }
    fn begin_step(&mut self, ctx: &BeginContext) -> Result<(), PluginError> {
        self.as_mut().map_or(Ok(()), |b| b.begin_step(ctx))
    }
    fn body_acceleration(&mut self, ctx: &BeginContext) -> Vector<D> {
        self.as_mut()
            .map_or(Vector::<D>::zeros(), |b| b.body_acceleration(ctx))
    }
    fn generate_ghosts(&mut self, ctx: &mut GhostContext<'_, '_, D>) -> Result<(), PluginError> {
        self.as_mut().map_or(Ok(()), |b| b.generate_ghosts(ctx))
    }
    fn classify_surface(&mut self, ctx: &mut SurfaceContext<'_, '_, D>) -> Result<(), PluginError> {
        self.as_mut().map_or(Ok(()), |b| b.classify_surface(ctx))
    }
    fn constrain(&mut self, ctx: &mut ConstrainContext<'_, D>) -> Result<usize, PluginError> {
        self.as_mut().map_or(Ok(0), |b| b.constrain(ctx))
    }
    fn observe(&mut self, ctx: &ObserveContext<'_, '_, D>) -> Result<(), PluginError> {
        self.as_mut().map_or(Ok(()), |b| b.observe(ctx))
    }
    fn wall_number_density(&self, ctx: &WallDensityContext, position: &Vector<D>) -> f64 {
        self.as_ref()
            .map_or(0.0, |b| b.wall_number_density(ctx, position))
    }
}

/// A fixed list of plugins of one type (four probes, two pistons), called in order; no
/// allocation.
impl<const D: usize, B: Boundary<D>, const N: usize> Boundary<D> for [B; N] {
    fn capabilities(&self) -> Capabilities {
        self.iter()
            .fold(Capabilities::NONE, |c, b| c.union(b.capabilities()))
    }
    fn begin_step(&mut self, ctx: &BeginContext) -> Result<(), PluginError> {
        for b in self.iter_mut() {
            if b.capabilities().contains(Capabilities::BEGIN_STEP) {
                b.begin_step(ctx)?;
            }
        }
        Ok(())
    }
    fn body_acceleration(&mut self, ctx: &BeginContext) -> Vector<D> {
        let mut a = Vector::<D>::zeros();
        for b in self.iter_mut() {
            if b.capabilities().contains(Capabilities::BODY_ACCELERATION) {
                a += b.body_acceleration(ctx);
            }
        }
        a
    }
    fn generate_ghosts(&mut self, ctx: &mut GhostContext<'_, '_, D>) -> Result<(), PluginError> {
        for b in self.iter_mut() {
            if b.capabilities().contains(Capabilities::GHOSTS) {
                b.generate_ghosts(ctx)?;
            }
        }
        Ok(())
    }
    fn classify_surface(&mut self, ctx: &mut SurfaceContext<'_, '_, D>) -> Result<(), PluginError> {
        for b in self.iter_mut() {
            if b.capabilities().contains(Capabilities::FREE_SURFACE) {
                b.classify_surface(ctx)?;
            }
        }
        Ok(())
    }
    fn constrain(&mut self, ctx: &mut ConstrainContext<'_, D>) -> Result<usize, PluginError> {
        let mut n = 0;
        for b in self.iter_mut() {
            if b.capabilities().contains(Capabilities::CONSTRAIN) {
                n += b.constrain(ctx)?;
            }
        }
        Ok(n)
    }
    fn observe(&mut self, ctx: &ObserveContext<'_, '_, D>) -> Result<(), PluginError> {
        for b in self.iter_mut() {
            if b.capabilities().contains(Capabilities::OBSERVE) {
                b.observe(ctx)?;
            }
        }
        Ok(())
    }
    fn wall_number_density(&self, ctx: &WallDensityContext, position: &Vector<D>) -> f64 {
        self.iter()
            .filter(|b| b.capabilities().contains(Capabilities::WALL_DENSITY))
            .map(|b| b.wall_number_density(ctx, position))
            .sum()
    }
}

macro_rules! tuple_boundary {
    ($($name:ident),+) => {
        #[allow(non_snake_case)]
        impl<const D: usize, $($name: Boundary<D>),+> Boundary<D> for ($($name,)+) {
            fn capabilities(&self) -> Capabilities {
                let ($($name,)+) = self;
                Capabilities::NONE $(.union($name.capabilities()))+
            }
            fn begin_step(&mut self, ctx: &BeginContext) -> Result<(), PluginError> {
                let ($($name,)+) = self;
                $(if $name.capabilities().contains(Capabilities::BEGIN_STEP) {
                    $name.begin_step(ctx)?;
                })+
                Ok(())
            }
            fn body_acceleration(&mut self, ctx: &BeginContext) -> Vector<D> {
                let ($($name,)+) = self;
                let mut a = Vector::<D>::zeros();
                $(if $name.capabilities().contains(Capabilities::BODY_ACCELERATION) {
                    a += $name.body_acceleration(ctx);
                })+
                a
            }
            fn generate_ghosts(&mut self, ctx: &mut GhostContext<'_, '_, D>) -> Result<(), PluginError> {
                let ($($name,)+) = self;
                $(if $name.capabilities().contains(Capabilities::GHOSTS) {
                    $name.generate_ghosts(ctx)?;
                })+
                Ok(())
            }
            fn classify_surface(&mut self, ctx: &mut SurfaceContext<'_, '_, D>) -> Result<(), PluginError> {
                let ($($name,)+) = self;
                $(if $name.capabilities().contains(Capabilities::FREE_SURFACE) {
                    $name.classify_surface(ctx)?;
                })+
                Ok(())
            }
            fn constrain(&mut self, ctx: &mut ConstrainContext<'_, D>) -> Result<usize, PluginError> {
                let ($($name,)+) = self;
                let mut n = 0;
                $(if $name.capabilities().contains(Capabilities::CONSTRAIN) {
                    n += $name.constrain(ctx)?;
                })+
                Ok(n)
            }
            fn observe(&mut self, ctx: &ObserveContext<'_, '_, D>) -> Result<(), PluginError> {
                let ($($name,)+) = self;
                $(if $name.capabilities().contains(Capabilities::OBSERVE) {
                    $name.observe(ctx)?;
                })+
                Ok(())
            }
            fn wall_number_density(&self, ctx: &WallDensityContext, position: &Vector<D>) -> f64 {
                let ($($name,)+) = self;
                let mut n = 0.0;
                $(if $name.capabilities().contains(Capabilities::WALL_DENSITY) {
                    n += $name.wall_number_density(ctx, position);
                })+
                n
            }
        }
    };
}

tuple_boundary!(A);
tuple_boundary!(A, B);
tuple_boundary!(A, B, C);
tuple_boundary!(A, B, C, E);
tuple_boundary!(A, B, C, E, F);
tuple_boundary!(A, B, C, E, F, G);
