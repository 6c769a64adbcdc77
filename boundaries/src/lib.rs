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
//! ## Writing a plugin
//! Implement [`Boundary`]: return from [`Boundary::capabilities`] the hooks you use (others are
//! never called, and a stage no plugin uses is skipped), and override those hooks. Combine
//! plugins as a tuple: `(walls, surface, my_probe)`; they run in order. Report failures as a
//! [`PluginError`]; it becomes the step's error.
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

pub use arc::ArcFreeSurface;
pub use cushion_kernel::boundary::{
    BeginContext, Boundary, Capabilities, ConstrainContext, DensityKernel, GhostContext,
    ObserveContext, PluginError, StepTime, SurfaceContext, WallDensityContext,
};
pub use frame::TankFrame;
pub use motion::{Knot, WallMotion, natural_spline};
pub use points::{MAX_POINTS, MirrorPoints, WallDensity};
pub use walls::{MAX_WALLS, MirrorWalls, Slip};
