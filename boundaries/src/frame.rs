//! The tank frame of a shake table: walls at rest, the table's acceleration as a body force.

use cushion_kernel::Vector;

use crate::{BeginContext, Boundary, Capabilities, WallMotion};

/// Solve a translating tank in its own frame (method notes §5): the walls stay fixed and every
/// particle feels the body force `g − ẍ_t(t) ê` of the table motion `x_t` along `direction`
/// (pure translation: no other fictitious forces). It is the same flow as moving every wall
/// by `x_t` in the lab frame; pressures agree, positions differ by `x_t ê`.
///
/// Needs the kernel's `Effects::BODY_FORCE`. The acceleration is taken at the middle of the
/// step, `t + Δt/2`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TankFrame<const D: usize> {
    /// Unit direction of the table motion.
    direction: Vector<D>,
    /// The table's displacement law.
    pub motion: WallMotion,
}

impl<const D: usize> TankFrame<D> {
    /// The frame of a table moving by `motion` along `direction` (normalised here; a zero or
    /// non-finite direction gives no force).
    pub fn new(direction: Vector<D>, motion: WallMotion) -> Self {
        let len = direction.norm();
        let direction = if len.is_finite() && len > 0.0 {
            direction / len
        } else {
            Vector::<D>::zeros()
        };
        Self { direction, motion }
    }

    /// The table's displacement (m) along the direction at time `t`, as a vector.
    pub fn displacement(&self, t: f64) -> Vector<D> {
        self.direction * self.motion.kinematics(t).0
    }
}

impl<const D: usize> Boundary<D> for TankFrame<D> {
    fn capabilities(&self) -> Capabilities {
        Capabilities::BODY_ACCELERATION
    }

    fn body_acceleration(&mut self, ctx: &BeginContext) -> Vector<D> {
        let (_, _, a) = self.motion.kinematics(ctx.time.time + 0.5 * ctx.time.dt);
        -self.direction * a
    }
}
