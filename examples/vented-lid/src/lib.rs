//! # cushion-vented-lid
//!
//! A boundary plugin written outside Cushion, through the public plugin API of
//! `cushion-boundaries` only: a **vented lid**. A stretch of a tank's lid is open to the
//! atmosphere through vents (a porous plate, a slot): the liquid touching it is held at
//! atmospheric pressure, as at a free surface, while the lid's mirror walls still keep it in.
//! The sloshing experiment of the paper's §5.4 without its air pocket is this case.
//!
//! The plugin uses one hook, `classify_surface`: it flags the liquid particles within `depth`
//! below the vented stretch as free-surface, which the kernel gives the atmospheric pressure
//! (a Dirichlet row). Combine it with the walls in a tuple, after them:
//! `(walls, VentedLid::new(...)?)`. The kernel runs its free-surface stage only when the
//! scene has `Effects::FREE_SURFACE`.
#![no_std]

use cushion_boundaries::{Boundary, Capabilities, PluginError, SurfaceContext};

const NAME: &str = "vented-lid";

/// A horizontal vented stretch of a lid at height `y`, from `x0` to `x1` (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VentedLid {
    y: f64,
    x0: f64,
    x1: f64,
    depth: f64,
    phase_is_liquid: [bool; 4],
}

impl VentedLid {
    /// The vent at height `y` (m) over `x0 ≤ x ≤ x1` (m); liquid particles closer than
    /// `depth` (in units of L0; 1 takes the row touching the lid) below it are held at the
    /// atmospheric pressure. `liquids` lists the phase indices that count (a gas under the
    /// lid would escape through the vents: not modelled).
    pub fn new(y: f64, x0: f64, x1: f64, depth: f64, liquids: &[u8]) -> Result<Self, PluginError> {
        if !(y.is_finite() && x0.is_finite() && x1.is_finite() && x1 > x0) {
            return Err(PluginError::new(
                NAME,
                "a vent needs a finite height and x0 < x1",
            ));
        }
        if !(depth.is_finite() && depth > 0.0 && depth <= 3.0) {
            return Err(PluginError::new(
                NAME,
                "the vent depth must be in (0, 3] L0",
            ));
        }
        let mut phase_is_liquid = [false; 4];
        for &p in liquids {
            *phase_is_liquid
                .get_mut(p as usize)
                .ok_or_else(|| PluginError::new(NAME, "a phase index is above 3"))? = true;
        }
        Ok(Self {
            y,
            x0,
            x1,
            depth,
            phase_is_liquid,
        })
    }
}

impl Boundary<2> for VentedLid {
    fn capabilities(&self) -> Capabilities {
        Capabilities::FREE_SURFACE
    }

    fn classify_surface(&mut self, ctx: &mut SurfaceContext<'_, '_, 2>) -> Result<(), PluginError> {
        let reach = self.depth * ctx.spacing;
        // Fluid particles only: `positions` continues with the ghosts, `flags` does not.
        let fluid = ctx.flags.len();
        for (i, r) in ctx.positions[..fluid].iter().enumerate() {
            let liquid = self
                .phase_is_liquid
                .get(ctx.phases[i].0 as usize)
                .copied()
                .unwrap_or(false);
            if !liquid || r[0] < self.x0 || r[0] > self.x1 {
                continue;
            }
            let below = self.y - r[1];
            if below < 0.0 {
                return Err(PluginError::new(NAME, "a particle is above the lid").at(i));
            }
            if below < reach {
                ctx.flags[i].set(cushion_boundaries::ParticleFlags::FREE_SURFACE, true);
            }
        }
        Ok(())
    }
}
