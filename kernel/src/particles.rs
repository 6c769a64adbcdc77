//! Particle state as a structure of arrays, on caller-provided storage of fixed capacity.

use crate::error::KernelError;
use crate::geometry::{Matrix, Vector};
use crate::slots::Slots;

/// Which fluid a particle belongs to: an index into the scene's phase table (0 = water by
/// convention, 1 = air).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PhaseId(pub u8);

impl PhaseId {
    /// Water, the incompressible phase, by convention.
    pub const WATER: PhaseId = PhaseId(0);
    /// Air, the compressible phase, by convention.
    pub const AIR: PhaseId = PhaseId(1);
}

/// Per-particle status bits.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ParticleFlags(pub u8);

impl ParticleFlags {
    /// On the free surface (Dirichlet pressure).
    pub const FREE_SURFACE: ParticleFlags = ParticleFlags(1);
    /// A droplet: a liquid particle with fewer neighbours of its own phase than
    /// `StepSettings::droplet_below`, set at each step's stencils.
    pub const DROPLET: ParticleFlags = ParticleFlags(2);
    /// With [`ParticleFlags::FREE_SURFACE`]: the particle bounds a cavity inside a sealed
    /// container rather than the atmosphere. Its Dirichlet pressure (last step's pressures): the
    /// mean of its gas neighbours' if it has any (it faces the gas, and the void is the gas's);
    /// else the gas's mean gauge pressure (the pressure over the liquid it is in) where that is
    /// below atmospheric, else 0: a void inside the liquid held above the liquid round it is
    /// pushed open. Set by the surface plugin (`ArcFreeSurface::regions`).
    pub const CAVITY: ParticleFlags = ParticleFlags(4);
    /// A bubble: a gas particle with fewer neighbours of its own phase than
    /// `StepSettings::bubble_below`, set at each step's stencils.
    pub const BUBBLE: ParticleFlags = ParticleFlags(8);

    /// Whether every bit of `other` is set.
    pub fn contains(self, other: ParticleFlags) -> bool {
        self.0 & other.0 == other.0
    }

    /// Set or clear the bits of `other`.
    pub fn set(&mut self, other: ParticleFlags, on: bool) {
        if on {
            self.0 |= other.0;
        } else {
            self.0 &= !other.0;
        }
    }
}

/// A particle to add: where it is, how it moves, what it is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NewParticle<const D: usize> {
    /// Position (m).
    pub position: Vector<D>,
    /// Velocity (m/s).
    pub velocity: Vector<D>,
    /// Phase.
    pub phase: PhaseId,
    /// Reference density ρ₀ (kg/m³).
    pub rest_density: f64,
}

/// A ghost (mirror) particle: an image of a fluid particle (its owner) across a boundary, used as
/// a neighbour only. Its velocity and pressure follow the owner by the linear rules
/// `v = velocity_map · v_owner + velocity_offset` and `p = p_owner + pressure_offset`
/// (method notes §5), so the kernel can refresh them at any stage of a step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ghost<const D: usize> {
    /// Position of the image (m).
    pub position: Vector<D>,
    /// Index of the fluid particle it images.
    pub owner: u32,
    /// Linear part of the velocity rule (−I for no-slip, I − 2nnᵀ for free-slip).
    pub velocity_map: Matrix<D>,
    /// Constant part of the velocity rule (m/s): 2 v_wall for no-slip.
    pub velocity_offset: Vector<D>,
    /// Pressure of the image minus the owner's (Pa): ρ_o g_eff·(r_m − r_o) for a wall.
    pub pressure_offset: f64,
    /// Whether the image counts in the number density of Eq. 6 (false when its plugin adds
    /// the wall's density itself).
    pub in_density: bool,
}

/// Storage of the ghost rules; its length is the ghost capacity.
#[derive(Debug)]
pub struct GhostBuffers<'a, const D: usize> {
    /// Owner of each ghost.
    pub owner: Slots<'a, u32>,
    /// Velocity map of each ghost.
    pub velocity_map: Slots<'a, Matrix<D>>,
    /// Velocity offset of each ghost (m/s).
    pub velocity_offset: Slots<'a, Vector<D>>,
    /// Pressure offset of each ghost (Pa).
    pub pressure_offset: Slots<'a, f64>,
    /// Whether each ghost counts in the number density.
    pub in_density: Slots<'a, bool>,
}

#[cfg(feature = "std")]
impl<const D: usize> GhostBuffers<'static, D> {
    /// Heap buffers for `capacity` ghosts (allocates once, here).
    pub fn boxed(capacity: usize) -> Self {
        Self {
            owner: Slots::boxed(capacity, 0),
            velocity_map: Slots::boxed(capacity, Matrix::<D>::identity()),
            velocity_offset: Slots::boxed(capacity, Vector::<D>::zeros()),
            pressure_offset: Slots::boxed(capacity, 0.0),
            in_density: Slots::boxed(capacity, true),
        }
    }
}

/// Mutable views of every field at once (fluid particles first, then ghosts), so a stage can
/// read one field while writing another.
#[derive(Debug)]
pub struct FieldsMut<'s, const D: usize> {
    /// Number of fluid particles; entries past it are ghosts.
    pub fluid: usize,
    /// Positions (m).
    pub position: &'s mut [Vector<D>],
    /// Velocities (m/s).
    pub velocity: &'s mut [Vector<D>],
    /// Gauge pressures (Pa).
    pub pressure: &'s mut [f64],
    /// Phases.
    pub phase: &'s mut [PhaseId],
    /// Reference densities (kg/m³).
    pub rest_density: &'s mut [f64],
    /// Masses (fluid only).
    pub mass: &'s mut [f64],
    /// Number densities (fluid only).
    pub number_density: &'s mut [f64],
    /// Status bits (fluid only).
    pub flags: &'s mut [ParticleFlags],
}

/// The buffers particle state lives in; every one has the same length, the capacity (fluid
/// particles plus ghosts).
#[derive(Debug)]
pub struct ParticleBuffers<'a, const D: usize> {
    /// Positions r (m).
    pub position: Slots<'a, Vector<D>>,
    /// Velocities v (m/s).
    pub velocity: Slots<'a, Vector<D>>,
    /// Pressures p (Pa).
    pub pressure: Slots<'a, f64>,
    /// Phases.
    pub phase: Slots<'a, PhaseId>,
    /// Reference densities ρ₀ (kg/m³).
    pub rest_density: Slots<'a, f64>,
    /// Masses m of paper Eq. 7 (kg per unit weight sum).
    pub mass: Slots<'a, f64>,
    /// Number densities Σ w (dimensionless).
    pub number_density: Slots<'a, f64>,
    /// Status bits.
    pub flags: Slots<'a, ParticleFlags>,
}

#[cfg(feature = "std")]
impl<const D: usize> ParticleBuffers<'static, D> {
    /// Heap buffers for `capacity` particles (allocates once, here).
    pub fn boxed(capacity: usize) -> Self {
        Self {
            position: Slots::boxed(capacity, Vector::<D>::zeros()),
            velocity: Slots::boxed(capacity, Vector::<D>::zeros()),
            pressure: Slots::boxed(capacity, 0.0),
            phase: Slots::boxed(capacity, PhaseId::WATER),
            rest_density: Slots::boxed(capacity, 0.0),
            mass: Slots::boxed(capacity, 0.0),
            number_density: Slots::boxed(capacity, 0.0),
            flags: Slots::boxed(capacity, ParticleFlags::default()),
        }
    }
}

/// Particle state: `len` fluid particles followed by `ghosts` ghost particles, in storage of
/// fixed capacity.
#[derive(Debug)]
pub struct Particles<'a, const D: usize> {
    len: usize,
    ghosts: usize,
    b: ParticleBuffers<'a, D>,
    g: GhostBuffers<'a, D>,
}

macro_rules! field_access {
    ($($(#[$doc:meta])* $name:ident, $name_mut:ident: $t:ty;)*) => {$(
        $(#[$doc])*
        pub fn $name(&self) -> &[$t] {
            &self.b.$name[..self.len]
        }
        $(#[$doc])*
        pub fn $name_mut(&mut self) -> &mut [$t] {
            &mut self.b.$name[..self.len]
        }
    )*};
}

impl<'a, const D: usize> Particles<'a, D> {
    /// Empty particle state over `buffers`, which must all have the same length, with no room
    /// for ghosts.
    pub fn new(buffers: ParticleBuffers<'a, D>) -> Result<Self, KernelError> {
        Self::with_ghosts(
            buffers,
            GhostBuffers {
                owner: Slots::Borrowed(&mut []),
                velocity_map: Slots::Borrowed(&mut []),
                velocity_offset: Slots::Borrowed(&mut []),
                pressure_offset: Slots::Borrowed(&mut []),
                in_density: Slots::Borrowed(&mut []),
            },
        )
    }

    /// Empty particle state over `buffers` with room for `ghosts.owner.len()` ghosts (which
    /// share the particle buffers: fluid plus ghosts must fit in them).
    pub fn with_ghosts(
        buffers: ParticleBuffers<'a, D>,
        ghosts: GhostBuffers<'a, D>,
    ) -> Result<Self, KernelError> {
        let capacity = buffers.position.len();
        let lens = [
            ("velocity", buffers.velocity.len()),
            ("pressure", buffers.pressure.len()),
            ("phase", buffers.phase.len()),
            ("rest_density", buffers.rest_density.len()),
            ("mass", buffers.mass.len()),
            ("number_density", buffers.number_density.len()),
            ("flags", buffers.flags.len()),
        ];
        for (buffer, len) in lens {
            if len != capacity {
                return Err(KernelError::BufferLength {
                    buffer,
                    len,
                    needed: capacity,
                });
            }
        }
        let g = ghosts.owner.len();
        for (buffer, len) in [
            ("velocity_map", ghosts.velocity_map.len()),
            ("velocity_offset", ghosts.velocity_offset.len()),
            ("pressure_offset", ghosts.pressure_offset.len()),
            ("in_density", ghosts.in_density.len()),
        ] {
            if len != g {
                return Err(KernelError::BufferLength {
                    buffer,
                    len,
                    needed: g,
                });
            }
        }
        Ok(Self {
            len: 0,
            ghosts: 0,
            b: buffers,
            g: ghosts,
        })
    }

    /// The fixed capacity.
    pub fn capacity(&self) -> usize {
        self.b.position.len()
    }

    /// Number of live particles.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Number of ghosts.
    pub fn ghost_count(&self) -> usize {
        self.ghosts
    }

    /// Fluid particles plus ghosts.
    pub fn total(&self) -> usize {
        self.len + self.ghosts
    }

    /// Room for ghosts.
    pub fn ghost_capacity(&self) -> usize {
        self.g.owner.len()
    }

    /// Remove every ghost.
    pub fn clear_ghosts(&mut self) {
        self.ghosts = 0;
    }

    /// Add a ghost; its phase, reference density, velocity and pressure follow its owner.
    pub fn push_ghost(&mut self, ghost: Ghost<D>) -> Result<usize, KernelError> {
        let k = self.ghosts;
        let i = self.len + k;
        let o = ghost.owner as usize;
        if o >= self.len {
            return Err(KernelError::InvalidSetting {
                field: "ghost.owner",
                value: o as f64,
                expected: "the index of a fluid particle",
            });
        }
        if k == self.g.owner.len() || i == self.capacity() {
            return Err(KernelError::GhostCapacityExceeded {
                capacity: self.g.owner.len().min(self.capacity() - self.len),
            });
        }
        self.g.owner[k] = ghost.owner;
        self.g.velocity_map[k] = ghost.velocity_map;
        self.g.velocity_offset[k] = ghost.velocity_offset;
        self.g.pressure_offset[k] = ghost.pressure_offset;
        self.g.in_density[k] = ghost.in_density;
        self.b.position[i] = ghost.position;
        self.b.phase[i] = self.b.phase[o];
        self.b.rest_density[i] = self.b.rest_density[o];
        self.b.velocity[i] = ghost.velocity_map * self.b.velocity[o] + ghost.velocity_offset;
        self.b.pressure[i] = self.b.pressure[o] + ghost.pressure_offset;
        self.ghosts += 1;
        Ok(i)
    }

    /// Ghost `k` as pushed (its rule and position).
    pub fn ghost(&self, k: usize) -> Ghost<D> {
        Ghost {
            position: self.b.position[self.len + k],
            owner: self.g.owner[k],
            velocity_map: self.g.velocity_map[k],
            velocity_offset: self.g.velocity_offset[k],
            pressure_offset: self.g.pressure_offset[k],
            in_density: self.g.in_density[k],
        }
    }

    /// Recompute every ghost's velocity from its owner's by its rule.
    pub fn refresh_ghost_velocities(&mut self) {
        for k in 0..self.ghosts {
            let o = self.g.owner[k] as usize;
            self.b.velocity[self.len + k] =
                self.g.velocity_map[k] * self.b.velocity[o] + self.g.velocity_offset[k];
        }
    }

    /// Recompute every ghost's velocity by its rule applied in a frame moving with velocity
    /// `w`: `v_m = A (v_o − w) + b + w`.
    pub fn refresh_ghost_velocities_in_frame(&mut self, w: &Vector<D>) {
        for k in 0..self.ghosts {
            let o = self.g.owner[k] as usize;
            self.b.velocity[self.len + k] =
                self.g.velocity_map[k] * (self.b.velocity[o] - w) + self.g.velocity_offset[k] + w;
        }
    }

    /// Recompute every ghost's pressure from its owner's by its rule.
    pub fn refresh_ghost_pressures(&mut self) {
        for k in 0..self.ghosts {
            let o = self.g.owner[k] as usize;
            self.b.pressure[self.len + k] = self.b.pressure[o] + self.g.pressure_offset[k];
        }
    }

    /// Owner of ghost `k` (counted from the first ghost).
    pub fn ghost_owner(&self, k: usize) -> usize {
        self.g.owner[k] as usize
    }

    /// The fluid particle point `k` stands for: itself, or for a ghost (`k` past the fluid
    /// particles) its owner.
    pub fn owner(&self, k: usize) -> usize {
        if k < self.len {
            k
        } else {
            self.ghost_owner(k - self.len)
        }
    }

    /// The velocity ghost `k` takes when its owner moves at `v_owner` (frame velocity zero).
    pub fn ghost_velocity_for(&self, k: usize, v_owner: &Vector<D>) -> Vector<D> {
        self.g.velocity_map[k] * v_owner + self.g.velocity_offset[k]
    }

    /// Whether ghost `k` counts in the number density.
    pub fn ghost_in_density(&self, k: usize) -> bool {
        self.g.in_density[k]
    }

    /// Pressure offset of ghost `k` (Pa).
    pub fn ghost_pressure_offset(&self, k: usize) -> f64 {
        self.g.pressure_offset[k]
    }

    /// Multiply the pressure offset of ghost `k` by `factor`.
    pub fn scale_ghost_pressure_offset(&mut self, k: usize, factor: f64) {
        self.g.pressure_offset[k] *= factor;
    }

    /// Positions of fluid particles and ghosts (m).
    pub fn position_all(&self) -> &[Vector<D>] {
        &self.b.position[..self.len + self.ghosts]
    }

    /// Velocities of fluid particles and ghosts (m/s).
    pub fn velocity_all(&self) -> &[Vector<D>] {
        &self.b.velocity[..self.len + self.ghosts]
    }

    /// Gauge pressures of fluid particles and ghosts (Pa).
    pub fn pressure_all(&self) -> &[f64] {
        &self.b.pressure[..self.len + self.ghosts]
    }

    /// Reference densities of fluid particles and ghosts (kg/m³).
    pub fn rest_density_all(&self) -> &[f64] {
        &self.b.rest_density[..self.len + self.ghosts]
    }

    /// Phases of fluid particles and ghosts.
    pub fn phase_all(&self) -> &[PhaseId] {
        &self.b.phase[..self.len + self.ghosts]
    }

    /// Every field at once, mutably: fluid particles then ghosts in the shared fields, fluid
    /// only in mass, number density and flags.
    pub fn fields_mut(&mut self) -> FieldsMut<'_, D> {
        let (n, t) = (self.len, self.len + self.ghosts);
        FieldsMut {
            fluid: n,
            position: &mut self.b.position[..t],
            velocity: &mut self.b.velocity[..t],
            pressure: &mut self.b.pressure[..t],
            phase: &mut self.b.phase[..t],
            rest_density: &mut self.b.rest_density[..t],
            mass: &mut self.b.mass[..n],
            number_density: &mut self.b.number_density[..n],
            flags: &mut self.b.flags[..n],
        }
    }

    /// Add a particle; returns its index. Past capacity, the particle is handed back. Ghosts are
    /// removed (they are regenerated every step).
    pub fn push(&mut self, p: NewParticle<D>) -> Result<usize, NewParticle<D>> {
        self.ghosts = 0;
        let i = self.len;
        if i == self.capacity() {
            return Err(p);
        }
        self.b.position[i] = p.position;
        self.b.velocity[i] = p.velocity;
        self.b.pressure[i] = 0.0;
        self.b.phase[i] = p.phase;
        self.b.rest_density[i] = p.rest_density;
        self.b.mass[i] = 0.0;
        self.b.number_density[i] = 0.0;
        self.b.flags[i] = ParticleFlags::default();
        self.len += 1;
        Ok(i)
    }

    /// Add every particle of `iter`, failing with [`KernelError::CapacityExceeded`] at the first
    /// that does not fit (those before it stay added).
    pub fn extend<I: IntoIterator<Item = NewParticle<D>>>(
        &mut self,
        iter: I,
    ) -> Result<(), KernelError> {
        for p in iter {
            self.push(p).map_err(|_| KernelError::CapacityExceeded {
                capacity: self.capacity(),
            })?;
        }
        Ok(())
    }

    /// Remove fluid particle `i`: the last fluid particle moves into its slot (every other
    /// keeps its index) and the ghosts are removed (they name their owners by index; the
    /// next step regenerates them). Returns the particle removed, `None` if `i` is not a
    /// fluid particle.
    pub fn swap_remove(&mut self, i: usize) -> Option<NewParticle<D>> {
        if i >= self.len {
            return None;
        }
        self.ghosts = 0;
        let removed = NewParticle {
            position: self.b.position[i],
            velocity: self.b.velocity[i],
            phase: self.b.phase[i],
            rest_density: self.b.rest_density[i],
        };
        let last = self.len - 1;
        self.b.position.swap(i, last);
        self.b.velocity.swap(i, last);
        self.b.pressure.swap(i, last);
        self.b.phase.swap(i, last);
        self.b.rest_density.swap(i, last);
        self.b.mass.swap(i, last);
        self.b.number_density.swap(i, last);
        self.b.flags.swap(i, last);
        self.len = last;
        Some(removed)
    }

    /// Remove every particle and ghost (capacity unchanged).
    pub fn clear(&mut self) {
        self.len = 0;
        self.ghosts = 0;
    }

    field_access! {
        /// Positions (m).
        position, position_mut: Vector<D>;
        /// Velocities (m/s).
        velocity, velocity_mut: Vector<D>;
        /// Pressures (Pa).
        pressure, pressure_mut: f64;
        /// Phases.
        phase, phase_mut: PhaseId;
        /// Reference densities (kg/m³).
        rest_density, rest_density_mut: f64;
        /// Masses of paper Eq. 7.
        mass, mass_mut: f64;
        /// Number densities.
        number_density, number_density_mut: f64;
        /// Status bits.
        flags, flags_mut: ParticleFlags;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Stack buffers for `N` particles.
    struct Stack<const N: usize> {
        pos: [Vector<2>; N],
        vel: [Vector<2>; N],
        p: [f64; N],
        ph: [PhaseId; N],
        rho: [f64; N],
        m: [f64; N],
        n: [f64; N],
        fl: [ParticleFlags; N],
    }

    impl<const N: usize> Stack<N> {
        fn new() -> Self {
            Self {
                pos: [Vector::<2>::zeros(); N],
                vel: [Vector::<2>::zeros(); N],
                p: [0.0; N],
                ph: [PhaseId::WATER; N],
                rho: [0.0; N],
                m: [0.0; N],
                n: [0.0; N],
                fl: [ParticleFlags::default(); N],
            }
        }

        fn particles(&mut self) -> Particles<'_, 2> {
            Particles::new(ParticleBuffers {
                position: (&mut self.pos).into(),
                velocity: (&mut self.vel).into(),
                pressure: (&mut self.p).into(),
                phase: (&mut self.ph).into(),
                rest_density: (&mut self.rho).into(),
                mass: (&mut self.m).into(),
                number_density: (&mut self.n).into(),
                flags: (&mut self.fl).into(),
            })
            .unwrap()
        }
    }

    #[test]
    fn push_past_capacity_hands_the_particle_back() {
        let mut stack = Stack::<2>::new();
        let mut parts = stack.particles();
        let np = NewParticle {
            position: Vector::<2>::new(1.0, 2.0),
            velocity: Vector::<2>::zeros(),
            phase: PhaseId::AIR,
            rest_density: 1.204,
        };
        assert_eq!(parts.push(np), Ok(0));
        assert_eq!(parts.push(np), Ok(1));
        assert_eq!(parts.push(np), Err(np));
        assert_eq!(
            parts.extend([np]),
            Err(KernelError::CapacityExceeded { capacity: 2 })
        );
        assert_eq!(parts.len(), 2);
        assert_eq!(parts.phase()[1], PhaseId::AIR);
    }

    #[test]
    fn swap_remove_moves_the_last_particle_into_the_slot() {
        let mut stack = Stack::<3>::new();
        let mut parts = stack.particles();
        for k in 0..3 {
            let x = k as f64;
            parts
                .push(NewParticle {
                    position: Vector::<2>::new(x, 0.0),
                    velocity: Vector::<2>::new(0.0, x),
                    phase: if k == 2 { PhaseId::AIR } else { PhaseId::WATER },
                    rest_density: 1000.0 + x,
                })
                .unwrap();
            let f = parts.fields_mut();
            f.pressure[k] = 10.0 * x;
            f.mass[k] = 100.0 * x;
        }
        let gone = parts.swap_remove(0).unwrap();
        assert_eq!(gone.position, Vector::<2>::new(0.0, 0.0));
        assert_eq!(gone.rest_density, 1000.0);
        assert_eq!(parts.len(), 2);
        // Slot 0 holds what was particle 2, every field of it; particle 1 is untouched.
        assert_eq!(parts.position()[0], Vector::<2>::new(2.0, 0.0));
        assert_eq!(parts.velocity()[0], Vector::<2>::new(0.0, 2.0));
        assert_eq!(parts.pressure()[0], 20.0);
        assert_eq!(parts.mass()[0], 200.0);
        assert_eq!(parts.phase()[0], PhaseId::AIR);
        assert_eq!(parts.rest_density()[0], 1002.0);
        assert_eq!(parts.position()[1], Vector::<2>::new(1.0, 0.0));
        assert_eq!(parts.swap_remove(2), None);
        assert_eq!(parts.swap_remove(1).map(|q| q.rest_density), Some(1001.0));
        assert_eq!(parts.len(), 1);
    }

    #[test]
    fn mismatched_buffers_are_named() {
        let mut pos = [Vector::<1>::zeros(); 3];
        let mut vel = [Vector::<1>::zeros(); 3];
        let mut p = [0.0; 2];
        let mut ph = [PhaseId::WATER; 3];
        let mut rho = [0.0; 3];
        let mut m = [0.0; 3];
        let mut n = [0.0; 3];
        let mut fl = [ParticleFlags::default(); 3];
        let err = Particles::new(ParticleBuffers {
            position: (&mut pos).into(),
            velocity: (&mut vel).into(),
            pressure: (&mut p).into(),
            phase: (&mut ph).into(),
            rest_density: (&mut rho).into(),
            mass: (&mut m).into(),
            number_density: (&mut n).into(),
            flags: (&mut fl).into(),
        })
        .unwrap_err();
        assert_eq!(
            err,
            KernelError::BufferLength {
                buffer: "pressure",
                len: 2,
                needed: 3
            }
        );
    }
}
