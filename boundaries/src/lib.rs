//! # cushion-boundaries
//!
//! Boundary conditions for Cushion as plugins: each implements the kernel's
//! [`Boundary`] trait (re-exported here with its context types) and only that, so
//! anything a built-in does, a plugin in your own crate can do too.
//!
//! Built-ins:
//! - [`MirrorWalls`]: static straight walls by mirror particles (no-slip or free-slip,
//!   Neumann pressure with the hydrostatic term, concave and convex corners).
//! - [`ArcFreeSurface`]: free-surface detection by the arc method (Dilts 2000).
//! - [`MirrorPoints`]: walls of a 1D tube, fixed or moving ([`WallMotion`]: the paper's piston).
//!
//! - [`TankFrame`]: the tank frame of a shake table, the table's acceleration as a body force.
//!
//! Motion laws for moving walls and tables: [`WallMotion`] (linear, sinusoid, the paper's ramped
//! sinusoid, or a sampled time series through [`natural_spline`]).
//!
//! ## Writing a plugin
//!
//! A plugin is any type implementing [`Boundary<D>`](Boundary). The kernel calls it at fixed
//! stages of every step; each hook gets a context struct saying what it may read and write
//! (new fields may be added to contexts without breaking plugins):
//!
//! | stage (order) | hook | reads | writes |
//! |---|---|---|---|
//! | 1 start of step | [`begin_step`](Boundary::begin_step) | time `t`, `Δt`, step number ([`BeginContext`]) | the plugin's own state (move a wall) |
//! | 2 body force | [`body_acceleration`](Boundary::body_acceleration) | [`BeginContext`] | returns an acceleration added to gravity (needs `Effects::BODY_FORCE`) |
//! | 3 ghosts | [`generate_ghosts`](Boundary::generate_ghosts) | predicted positions, velocities, pressures, phases, rest densities, support, gravity ([`GhostContext`]) | pushes mirror particles ([`Ghost`]): position, owner, velocity map and offset, pressure offset |
//! | 4 free surface | [`classify_surface`](Boundary::classify_surface) | positions (fluid then ghosts), phases, neighbour rows ([`SurfaceContext`]) | the fluid particles' [`ParticleFlags::FREE_SURFACE`] (atmospheric pressure) and [`ParticleFlags::CAVITY`] (with it: the gas's mean pressure instead) |
//! | 5 after the update | [`constrain`](Boundary::constrain) | old positions ([`ConstrainContext`]) | positions and velocities; returns how many it corrected |
//! | 6 end of step | [`observe`](Boundary::observe) | the finished state: particles, GFD operator, gravity ([`ObserveContext`]) | the plugin's own state (probes, monitors) |
//! | density sum | [`wall_number_density`](Boundary::wall_number_density) | a position ([`WallDensityContext`]) | returns the walls' share of the number density (fixed dummies) |
//!
//! **What it costs.** [`Boundary::capabilities`] returns the hooks the plugin implements; the
//! kernel calls no other, and a stage no plugin asks for is skipped. `Option<P>` is a plugin
//! too: `None` has no capabilities, so a plugin a scene switches off costs nothing.
//!
//! **Combining.** A tuple `(walls, surface, probe)` (up to six, nested for more), a fixed
//! array `[probe_a, probe_b]` of one type, `Option<P>`, or `&mut P`; all call their members in
//! order, with no allocation. Ghosts from every member are pushed into the same list.
//!
//! **Errors.** A hook returns [`PluginError`]: `PluginError::new("my-plugin", "what went
//! wrong")`, `.at(particle)` to name the particle, [`PluginError::kernel`] to wrap a kernel
//! error (a full ghost buffer). It stops the step and becomes `StepError::Plugin`, which
//! the caller handles (the `cushion` host writes a final frame marked failed and the summary).
//!
//! **Outside this crate.** Everything a built-in uses is public here: the built-ins are
//! implemented only through this API, and `examples/vented-lid` is a plugin in its own crate
//! (a lid open to the atmosphere through vents), with its tests. The smallest plugin, a monitor:
//!
//! ```
//! use cushion_boundaries::{Boundary, Capabilities, ObserveContext, PluginError};
//!
//! /// Records the largest pressure seen by any particle.
//! #[derive(Default)]
//! struct PeakPressure(f64);
//!
//! impl Boundary<2> for PeakPressure {
//!     fn capabilities(&self) -> Capabilities {
//!         Capabilities::OBSERVE
//!     }
//!     fn observe(&mut self, ctx: &ObserveContext<'_, '_, 2>) -> Result<(), PluginError> {
//!         for &p in ctx.particles.pressure() {
//!             self.0 = self.0.max(p);
//!         }
//!         Ok(())
//!     }
//! }
//! ```
//!
//! A plugin that changes the flow, a sponge layer damping the velocity near an outlet:
//!
//! ```
//! use cushion_boundaries::{Boundary, Capabilities, ConstrainContext, PluginError};
//!
//! /// Damps velocities by `rate` (1/s) for particles beyond `x_start` (m).
//! struct Sponge {
//!     x_start: f64,
//!     rate: f64,
//! }
//!
//! impl Boundary<2> for Sponge {
//!     fn capabilities(&self) -> Capabilities {
//!         Capabilities::CONSTRAIN
//!     }
//!     fn constrain(&mut self, ctx: &mut ConstrainContext<'_, 2>) -> Result<usize, PluginError> {
//!         if !(self.rate >= 0.0) {
//!             return Err(PluginError::new("sponge", "the damping rate must be >= 0"));
//!         }
//!         let keep = 1.0 / (1.0 + self.rate * ctx.time.dt);
//!         let mut n = 0;
//!         for (x, v) in ctx.positions.iter().zip(ctx.velocities.iter_mut()) {
//!             if x[0] > self.x_start {
//!                 *v *= keep;
//!                 n += 1;
//!             }
//!         }
//!         Ok(n)
//!     }
//! }
//! ```
#![cfg_attr(not(feature = "std"), no_std)]
#![deny(unsafe_code)]
#![deny(missing_docs)]
#![warn(clippy::std_instead_of_core, clippy::alloc_instead_of_core)]

#[cfg(test)]
extern crate std;

mod arc;
mod frame;
mod motion;
mod points;
mod walls;

pub use arc::{ArcFreeSurface, MAX_SURFACE_REGIONS};
pub use cushion_kernel::boundary::{
    BeginContext, Boundary, Capabilities, ConstrainContext, DensityKernel, GhostContext,
    ObserveContext, PluginError, StepTime, SurfaceContext, WallDensityContext,
};
pub use cushion_kernel::particles::{Ghost, ParticleFlags, PhaseId};
pub use cushion_kernel::{Matrix, Vector};
pub use frame::TankFrame;
pub use motion::{Knot, WallMotion, natural_spline};
pub use points::{MAX_POINTS, MirrorPoints, WallDensity};
pub use walls::{MAX_WALLS, MirrorWalls, Slip};
