//! no_std probe: exercises particle storage, neighbour search and the GFD operator on stack
//! storage, with no allocator and no `std`.
#![no_std]

use cushion_kernel::gfd::{GfdBuffers, GfdOperator, GfdSettings, StencilKind};
use cushion_kernel::particles::{NewParticle, ParticleBuffers, ParticleFlags, Particles, PhaseId};
use cushion_kernel::{Aabb, Slots, Vector};

const SIDE: usize = 12;
const N: usize = SIDE * SIDE;
const K: usize = 32;
const CELLS: usize = 128;

#[panic_handler]
fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
    loop {}
}

/// ∇²(x² + y²) at the centre of a 12 × 12 lattice (4 when the kernel works); NaN on any error.
#[unsafe(no_mangle)]
pub extern "C" fn cushion_probe_laplacian() -> f64 {
    run().unwrap_or(f64::NAN)
}

fn run() -> Option<f64> {
    let l0 = 0.05;
    let mut position = [Vector::<2>::zeros(); N];
    let mut velocity = [Vector::<2>::zeros(); N];
    let mut pressure = [0.0; N];
    let mut phase = [PhaseId::WATER; N];
    let mut rest_density = [0.0; N];
    let mut mass = [0.0; N];
    let mut number_density = [0.0; N];
    let mut flags = [ParticleFlags::default(); N];
    let mut particles = Particles::new(ParticleBuffers {
        position: Slots::Borrowed(&mut position),
        velocity: Slots::Borrowed(&mut velocity),
        pressure: Slots::Borrowed(&mut pressure),
        phase: Slots::Borrowed(&mut phase),
        rest_density: Slots::Borrowed(&mut rest_density),
        mass: Slots::Borrowed(&mut mass),
        number_density: Slots::Borrowed(&mut number_density),
        flags: Slots::Borrowed(&mut flags),
    })
    .ok()?;
    particles
        .extend((0..N).map(|k| NewParticle {
            position: Vector::<2>::new((k % SIDE) as f64 * l0, (k / SIDE) as f64 * l0),
            velocity: Vector::<2>::zeros(),
            phase: PhaseId::WATER,
            rest_density: 1000.0,
        }))
        .ok()?;

    let settings = GfdSettings::standard::<2>(l0);
    let domain = Aabb::around(particles.position())?.expanded(l0);
    let mut cell_start = [0u32; CELLS];
    let mut cell_entries = [0u32; N];
    let mut particle_cell = [0u32; N];
    let mut row_len = [0u16; N];
    let mut rows = [0u32; N * K];
    let mut gradient = [Vector::<2>::zeros(); N * K];
    let mut laplacian = [0.0; N * K];
    let mut kind = [StencilKind::default(); N];
    let mut support = [0.0; N];
    let mut gfd = GfdOperator::new(
        domain,
        settings,
        GfdBuffers {
            cell_start: Slots::Borrowed(&mut cell_start),
            cell_entries: Slots::Borrowed(&mut cell_entries),
            particle_cell: Slots::Borrowed(&mut particle_cell),
            row_len: Slots::Borrowed(&mut row_len),
            rows: Slots::Borrowed(&mut rows),
            gradient: Slots::Borrowed(&mut gradient),
            laplacian: Slots::Borrowed(&mut laplacian),
            kind: Slots::Borrowed(&mut kind),
            support: Slots::Borrowed(&mut support),
        },
    )
    .ok()?;
    gfd.update(particles.position(), particles.len()).ok()?;
    let p = particles.position();
    let mut f = [0.0; N];
    for (fk, pk) in f.iter_mut().zip(p) {
        *fk = pk.norm_squared();
    }
    Some(gfd.laplacian(SIDE * (SIDE / 2) + SIDE / 2, &f))
}

mod tank {
    use cushion_boundaries::{ArcFreeSurface, MirrorWalls, Slip};
    use cushion_kernel::linsolve::{Preconditioner, SolverSettings};
    use cushion_kernel::particles::{NewParticle, PhaseId};
    use cushion_kernel::settings::StepSettings;
    use cushion_kernel::storage::Storage;
    use cushion_kernel::{Aabb, Vector};

    const NX: usize = 10;
    const NY: usize = 8;
    const N: usize = NX * NY;

    /// Largest gauge pressure (Pa) after `steps` steps of a 0.2 × 0.16 m water tank at
    /// L0 = 0.02 m; NaN on any error.
    pub fn run(steps: u32) -> f64 {
        let l0 = 0.02;
        // Every buffer of the step in one value on the stack: N fluid, 3N points, 48
        // neighbours (49 matrix entries) per row, 256 cells.
        let mut storage = Storage::<2, N, { 3 * N }, 48, 49, 256>::new();
        let water = (0..N).map(|k| NewParticle {
            position: Vector::<2>::new(((k % NX) as f64 + 0.5) * l0, ((k / NX) as f64 + 0.5) * l0),
            velocity: Vector::<2>::zeros(),
            phase: PhaseId::WATER,
            rest_density: 1000.0,
        });
        let domain = Aabb::new(Vector::<2>::repeat(-0.1), Vector::<2>::new(0.3, 0.4));
        let settings = StepSettings::water(l0, Vector::<2>::new(0.0, -9.81), 1e-3);
        let Ok(mut sim) = storage.simulation(
            settings,
            water,
            domain,
            SolverSettings::default(),
            Preconditioner::Ilu0,
        ) else {
            return f64::NAN;
        };
        let Ok(walls) = MirrorWalls::open_tank(
            Vector::<2>::zeros(),
            Vector::<2>::new(NX as f64 * l0, 0.3),
            Slip::NoSlip,
        ) else {
            return f64::NAN;
        };
        let mut plugins = (walls, ArcFreeSurface::default());
        for _ in 0..steps {
            if sim.step(&mut plugins).is_err() {
                return f64::NAN;
            }
        }
        sim.particles()
            .pressure()
            .iter()
            .copied()
            .fold(f64::NAN, f64::max)
    }
}

/// Largest gauge pressure (Pa) after `steps` time steps of a small water tank (80 particles,
/// mirror walls, arc free surface, BiCGSTAB/ILU(0)), all on stack storage; NaN on any error.
#[unsafe(no_mangle)]
pub extern "C" fn cushion_probe_tank(steps: u32) -> f64 {
    tank::run(steps)
}
