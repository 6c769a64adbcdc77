//! Fixed storage for one simulation, sized at compile time: the no-alloc way to own every
//! buffer the step needs, in one value the caller places where it likes (a `static`, a thread's
//! stack, a field of its own struct).

use crate::Slots;
use crate::error::KernelError;
use crate::geometry::Matrix;
use crate::geometry::{Aabb, Vector};
use crate::gfd::{GfdBuffers, StencilKind};
use crate::linsolve::{BiCgStab, BiCgStabBuffers, CsrBuffers, Preconditioner, SolverSettings};
use crate::particles::{
    GhostBuffers, NewParticle, ParticleBuffers, ParticleFlags, Particles, PhaseId,
};
use crate::settings::StepSettings;
use crate::step::{Simulation, WorkBuffers};

/// Every buffer of a simulation in dimension `D` with the kernel's BiCGSTAB solver:
///
/// - `N` fluid particles at most;
/// - `P` points, fluid and ghosts (mirror particles) together, `P > N`;
/// - `K` neighbours per particle, `E = K + 1` matrix entries per row (stable Rust cannot write
///   `K + 1` in a type, so both are given);
/// - `C` cells of the neighbour search over the domain (its extent divided into cubes of the
///   largest support; [`Storage::simulation`] reports a `BufferLength` error if too few).
///
/// It is large (a few kB per particle): build it in place, e.g. in a `static` behind a lock
/// or a `Box` on a host, or on a thread stack sized for it.
pub struct Storage<
    const D: usize,
    const N: usize,
    const P: usize,
    const K: usize,
    const E: usize,
    const C: usize,
> {
    position: [Vector<D>; P],
    velocity: [Vector<D>; P],
    pressure: [f64; P],
    phase: [PhaseId; P],
    rest_density: [f64; P],
    mass: [f64; P],
    number_density: [f64; P],
    flags: [ParticleFlags; P],
    ghost_owner: [u32; P],
    ghost_velocity_map: [Matrix<D>; P],
    ghost_velocity_offset: [Vector<D>; P],
    ghost_pressure_offset: [f64; P],
    ghost_in_density: [bool; P],
    cell_start: [u32; C],
    cell_entries: [u32; P],
    particle_cell: [u32; P],
    row_len: [u16; N],
    rows: [[u32; K]; N],
    gradient: [[Vector<D>; K]; N],
    laplacian: [[f64; K]; N],
    kind: [StencilKind; N],
    support: [f64; N],
    row_ptr: [u32; P],
    col: [[u32; E]; N],
    val: [[f64; E]; N],
    vectors: [[f64; 8]; N],
    factors: [[f64; E]; N],
    diagonal: [u32; N],
    old_position: [Vector<D>; N],
    shift: [[Vector<D>; 2]; N],
    old_gradient: [Vector<D>; N],
    predicted: [Vector<D>; N],
    density: [f64; P],
    rhs: [f64; N],
    solution: [f64; N],
    column_slot: [u32; N],
    interface_distance: [f64; N],
    cluster: [[u32; 2]; N],
    bubble_since: [f64; N],
}

impl<const D: usize, const N: usize, const P: usize, const K: usize, const E: usize, const C: usize>
    Default for Storage<D, N, P, K, E, C>
{
    fn default() -> Self {
        Self::new()
    }
}

impl<const D: usize, const N: usize, const P: usize, const K: usize, const E: usize, const C: usize>
    Storage<D, N, P, K, E, C>
{
    /// Zeroed storage.
    pub fn new() -> Self {
        let zero = Vector::<D>::zeros();
        Self {
            position: [zero; P],
            velocity: [zero; P],
            pressure: [0.0; P],
            phase: [PhaseId::WATER; P],
            rest_density: [0.0; P],
            mass: [0.0; P],
            number_density: [0.0; P],
            flags: [ParticleFlags::default(); P],
            ghost_owner: [0; P],
            ghost_velocity_map: [Matrix::<D>::identity(); P],
            ghost_velocity_offset: [zero; P],
            ghost_pressure_offset: [0.0; P],
            ghost_in_density: [true; P],
            cell_start: [0; C],
            cell_entries: [0; P],
            particle_cell: [0; P],
            row_len: [0; N],
            rows: [[0; K]; N],
            gradient: [[zero; K]; N],
            laplacian: [[0.0; K]; N],
            kind: [StencilKind::default(); N],
            support: [0.0; N],
            row_ptr: [0; P],
            col: [[0; E]; N],
            val: [[0.0; E]; N],
            vectors: [[0.0; 8]; N],
            factors: [[0.0; E]; N],
            diagonal: [0; N],
            old_position: [zero; N],
            shift: [[zero; 2]; N],
            old_gradient: [zero; N],
            predicted: [zero; N],
            density: [0.0; P],
            rhs: [0.0; N],
            solution: [0.0; N],
            column_slot: [u32::MAX; N],
            interface_distance: [0.0; N],
            cluster: [[0; 2]; N],
            bubble_since: [f64::INFINITY; N],
        }
    }

    /// A simulation of `particles` (at most `N`) in `domain` on this storage, with the
    /// kernel's BiCGSTAB solver.
    pub fn simulation<'s, I: IntoIterator<Item = NewParticle<D>>>(
        &'s mut self,
        settings: StepSettings<D>,
        particles: I,
        domain: Aabb<D>,
        solver: SolverSettings,
        preconditioner: Preconditioner,
    ) -> Result<Simulation<'s, D, BiCgStab<'s>>, KernelError> {
        if P <= N || E != K + 1 {
            return Err(KernelError::BufferLength {
                buffer: "storage (P > N and E = K + 1 required)",
                len: P,
                needed: N + 1,
            });
        }
        let ghosts = P - N;
        let mut p = Particles::with_ghosts(
            ParticleBuffers {
                position: Slots::Borrowed(&mut self.position),
                velocity: Slots::Borrowed(&mut self.velocity),
                pressure: Slots::Borrowed(&mut self.pressure),
                phase: Slots::Borrowed(&mut self.phase),
                rest_density: Slots::Borrowed(&mut self.rest_density),
                mass: Slots::Borrowed(&mut self.mass),
                number_density: Slots::Borrowed(&mut self.number_density),
                flags: Slots::Borrowed(&mut self.flags),
            },
            GhostBuffers {
                owner: Slots::Borrowed(&mut self.ghost_owner[..ghosts]),
                velocity_map: Slots::Borrowed(&mut self.ghost_velocity_map[..ghosts]),
                velocity_offset: Slots::Borrowed(&mut self.ghost_velocity_offset[..ghosts]),
                pressure_offset: Slots::Borrowed(&mut self.ghost_pressure_offset[..ghosts]),
                in_density: Slots::Borrowed(&mut self.ghost_in_density[..ghosts]),
            },
        )?;
        p.extend(particles)?;
        if p.len() > N {
            return Err(KernelError::CapacityExceeded { capacity: N });
        }
        let solver = BiCgStab::new(
            solver,
            preconditioner,
            BiCgStabBuffers {
                vectors: Slots::Borrowed(self.vectors.as_flattened_mut()),
                factors: Slots::Borrowed(self.factors.as_flattened_mut()),
                diagonal: Slots::Borrowed(&mut self.diagonal),
            },
        )?;
        Simulation::new(
            settings,
            p,
            domain,
            GfdBuffers {
                cell_start: Slots::Borrowed(&mut self.cell_start),
                cell_entries: Slots::Borrowed(&mut self.cell_entries),
                particle_cell: Slots::Borrowed(&mut self.particle_cell),
                row_len: Slots::Borrowed(&mut self.row_len),
                rows: Slots::Borrowed(self.rows.as_flattened_mut()),
                gradient: Slots::Borrowed(self.gradient.as_flattened_mut()),
                laplacian: Slots::Borrowed(self.laplacian.as_flattened_mut()),
                kind: Slots::Borrowed(&mut self.kind),
                support: Slots::Borrowed(&mut self.support),
            },
            CsrBuffers {
                row_ptr: Slots::Borrowed(&mut self.row_ptr[..N + 1]),
                col: Slots::Borrowed(self.col.as_flattened_mut()),
                val: Slots::Borrowed(self.val.as_flattened_mut()),
            },
            WorkBuffers {
                old_position: Slots::Borrowed(&mut self.old_position),
                shift: Slots::Borrowed(self.shift.as_flattened_mut()),
                old_gradient: Slots::Borrowed(&mut self.old_gradient),
                predicted: Slots::Borrowed(&mut self.predicted),
                density: Slots::Borrowed(&mut self.density),
                rhs: Slots::Borrowed(&mut self.rhs),
                solution: Slots::Borrowed(&mut self.solution),
                column_slot: Slots::Borrowed(&mut self.column_slot),
                interface_distance: Slots::Borrowed(&mut self.interface_distance),
                cluster: Slots::Borrowed(self.cluster.as_flattened_mut()),
                bubble_since: Slots::Borrowed(&mut self.bubble_since),
            },
            solver,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn water(n: usize) -> impl Iterator<Item = NewParticle<2>> {
        (0..n).map(|k| NewParticle {
            position: Vector::<2>::new(0.01 * k as f64, 0.0),
            velocity: Vector::<2>::zeros(),
            phase: PhaseId::WATER,
            rest_density: 1000.0,
        })
    }

    #[test]
    fn more_particles_than_the_storage_holds_is_a_typed_error() {
        let mut s = Storage::<2, 4, 12, 8, 9, 64>::new();
        let domain = Aabb::new(Vector::<2>::repeat(-0.1), Vector::<2>::repeat(0.2));
        let settings = StepSettings::water(0.01, Vector::<2>::zeros(), 1e-3);
        let r = s.simulation(
            settings,
            water(5),
            domain,
            SolverSettings::default(),
            Preconditioner::Ilu0,
        );
        assert!(
            matches!(r, Err(KernelError::CapacityExceeded { .. })),
            "{:?}",
            r.err()
        );
    }

    #[test]
    fn inconsistent_sizes_are_refused() {
        // E must be K + 1.
        let mut s = Storage::<2, 4, 12, 8, 8, 64>::new();
        let domain = Aabb::new(Vector::<2>::repeat(-0.1), Vector::<2>::repeat(0.2));
        let settings = StepSettings::water(0.01, Vector::<2>::zeros(), 1e-3);
        let r = s.simulation(
            settings,
            water(2),
            domain,
            SolverSettings::default(),
            Preconditioner::Ilu0,
        );
        assert!(matches!(r, Err(KernelError::BufferLength { .. })));
    }
}
