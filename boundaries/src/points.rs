//! Walls in one dimension: points with mirror particles, fixed or moving (method notes §5).

use cushion_kernel::particles::Ghost;
use cushion_kernel::{Matrix, Vector};

use crate::{Boundary, Capabilities, GhostContext, PluginError, WallDensityContext, WallMotion};

/// Most walls one [`MirrorPoints`] holds.
pub const MAX_POINTS: usize = 8;

#[derive(Clone, Copy, Debug, PartialEq)]
struct Point {
    rest: f64,
    /// +1 when the fluid lies at larger x than the wall, −1 otherwise.
    side: f64,
    motion: WallMotion,
}

/// How the walls enter the number density of Eq. 6.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum WallDensity {
    /// The mirror images count (default): a particle approaching a wall sees its image
    /// approach at twice its speed, which doubles the near-wall density response (method
    /// notes §3), but the images are as compressed as the gas they mirror. Measured with the
    /// mixed source: compressed air column at 3 s +0.04 % in pressure (dummies −0.97 %), 1D
    /// injection −0.69 % (−1.22 %); air tube front +0.35 % (+0.21 %), amplitude +1.41 % (+0.41 %).
    #[default]
    Mirrors,
    /// Fixed dummy particles behind the wall, at `(k + ½) L0`, moving with the wall, count
    /// instead: the response is that of the interior, but the dummies keep the rest spacing
    /// L0, so next to compressed gas they read a density too low.
    Dummies,
}

/// Walls of a one-dimensional tube: points with mirror particles.
///
/// A fluid particle at `x_o` within `re` of a wall at `x_w` (velocity `v_w`, acceleration
/// `a_w`) gets the image `x_m = 2 x_w − x_o`, `v_m = 2 v_w − v_o`, and
/// `p_m = p_o + ρ_o (g_eff − a_w)(x_m − x_o)` (method notes §5: the 1D piston). Walls are placed
/// where they are at the end of the step, `t + Δt`, the time of the predicted positions.
#[derive(Clone, Debug, PartialEq)]
pub struct MirrorPoints {
    points: heapless::Vec<Point, MAX_POINTS>,
    /// How the walls enter the number density.
    pub density: WallDensity,
}

const NAME: &str = "mirror-points";

impl MirrorPoints {
    /// No walls yet.
    pub fn new() -> Self {
        Self {
            points: heapless::Vec::new(),
            density: WallDensity::default(),
        }
    }

    /// Add a wall at rest position `x` (m) with the fluid on the side of `fluid_side` (> 0:
    /// larger x), moving by `motion`.
    pub fn add(&mut self, x: f64, fluid_side: f64, motion: WallMotion) -> Result<(), PluginError> {
        if !(x.is_finite() && fluid_side != 0.0 && fluid_side.is_finite()) {
            return Err(PluginError::new(
                NAME,
                "a wall needs a finite position and a side",
            ));
        }
        self.points
            .push(Point {
                rest: x,
                side: fluid_side.signum(),
                motion,
            })
            .map_err(|_| PluginError::new(NAME, "more than MAX_POINTS walls"))
    }

    /// A tube `[x0, x1]` closed at both ends, the left end moving by `left`.
    pub fn tube(x0: f64, x1: f64, left: WallMotion) -> Result<Self, PluginError> {
        let mut w = Self::new();
        w.add(x0, 1.0, left)?;
        w.add(x1, -1.0, WallMotion::Fixed)?;
        Ok(w)
    }

    /// Position of wall `k` at time `t` (m).
    pub fn position(&self, k: usize, t: f64) -> Option<f64> {
        self.points
            .get(k)
            .map(|p| p.rest + p.motion.kinematics(t).0)
    }
}

impl Default for MirrorPoints {
    fn default() -> Self {
        Self::new()
    }
}

impl Boundary<1> for MirrorPoints {
    fn capabilities(&self) -> Capabilities {
        match self.density {
            WallDensity::Mirrors => Capabilities::GHOSTS,
            WallDensity::Dummies => Capabilities::GHOSTS | Capabilities::WALL_DENSITY,
        }
    }

    fn wall_number_density(&self, ctx: &WallDensityContext, position: &Vector<1>) -> f64 {
        let mut n = 0.0;
        for w in &self.points {
            let xw = w.rest + w.motion.kinematics(ctx.time).0;
            let d = w.side * (position[0] - xw);
            let mut k = 0.5;
            while d + k * ctx.spacing < ctx.support {
                n += ctx.weight((d + k * ctx.spacing).abs());
                k += 1.0;
            }
        }
        n
    }

    fn generate_ghosts(&mut self, ctx: &mut GhostContext<'_, '_, 1>) -> Result<(), PluginError> {
        let re = ctx.support;
        let t = ctx.time.time + ctx.time.dt;
        let g = ctx.gravity[0];
        for w in &self.points {
            // Positions where the predicted particles are (the end of the step); the velocity
            // of the start of the step, the frame the predicted velocities live in: a fluid
            // moving with an accelerating wall then has no divergence against its images, and
            // the pressure offset's `g − a_w` supplies the acceleration (images of the wall's
            // end-of-step velocity would add a spurious `2 a_w Δt`).
            let (dx, _, aw) = w.motion.kinematics(t);
            let (_, vw, _) = w.motion.kinematics(ctx.time.time);
            let xw = w.rest + dx;
            for o in 0..ctx.fluid_len() {
                let x = ctx.positions()[o][0];
                let d = w.side * (x - xw);
                if d < 0.0 {
                    return Err(PluginError::new(NAME, "a particle is behind a wall").at(o));
                }
                if d < re {
                    let xm = 2.0 * xw - x;
                    let rho = ctx.rest_densities()[o];
                    ctx.push(Ghost {
                        position: Vector::<1>::new(xm),
                        owner: o as u32,
                        velocity_map: -Matrix::<1>::identity(),
                        velocity_offset: Vector::<1>::new(2.0 * vw),
                        pressure_offset: rho * (g - aw) * (xm - x),
                        in_density: self.density == WallDensity::Mirrors,
                    })
                    .map_err(|e| PluginError::kernel(NAME, e).at(o))?;
                }
            }
        }
        Ok(())
    }
}
