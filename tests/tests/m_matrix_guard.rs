//! The M-matrix guard of the PPE (`StepSettings::m_matrix_guard`, the scene's
//! `numerics.m_matrix_guard`): on disordered particles it replaces exactly the rows whose GFD
//! Laplacian has a negative weight, and nothing else changes.

use cushion_boundaries::{ArcFreeSurface, MirrorWalls, Slip};
use cushion_cases::tank::{G, water_block};
use cushion_kernel::gfd::StencilKind;
use cushion_kernel::linsolve::{Preconditioner, SolverSettings};
use cushion_kernel::particles::ParticleFlags;
use cushion_kernel::settings::StepSettings;
use cushion_kernel::step::{Capacity, Simulation, StepReport};
use cushion_kernel::{Aabb, Vector};

/// One step of a 0.4 × 0.3 m block at L0 = 0.02 m whose particles are moved off the lattice by
/// up to ±`JITTER`/2 L0 (a fixed pseudo-random pattern), with or without the guard. Returns the
/// report, the pressures, and (rows replaced without the guard, rows with a negative GFD
/// weight) counted from the step's own stencils.
/// Width of the displacement, in L0 (at 0.6 no row of this block has a negative weight).
const JITTER: f64 = 0.9;

fn one_step(guard: bool) -> (StepReport, Vec<f64>, usize, usize) {
    let l0 = 0.02;
    let mut water = water_block(0.0, 0.0, 0.4, 0.3, l0);
    let mut state: u64 = 0x2545_f491_4f6c_dd1d;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    for p in &mut water {
        p.position += Vector::<2>::new(JITTER * l0 * next(), JITTER * l0 * next());
        p.position[0] = p.position[0].clamp(0.3 * l0, 0.4 - 0.3 * l0);
        p.position[1] = p.position[1].max(0.3 * l0);
    }
    let n = water.len();
    let mut s = StepSettings::water(l0, Vector::<2>::new(0.0, -G), 1e-3);
    s.m_matrix_guard = guard;
    let mut sim = Simulation::boxed(
        s,
        water,
        Aabb::new(Vector::<2>::new(-0.1, -0.1), Vector::<2>::new(0.5, 0.6)),
        Capacity {
            fluid: n,
            ghosts: 2 * n,
            max_neighbours: 64,
        },
        SolverSettings::default(),
        Preconditioner::Ilu0,
    )
    .unwrap();
    let walls = MirrorWalls::open_tank(
        Vector::<2>::zeros(),
        Vector::<2>::new(0.4, 0.5),
        Slip::NoSlip,
    )
    .unwrap();
    let mut plugins = (walls, ArcFreeSurface::default());
    let report = sim.step(&mut plugins).unwrap();
    // The stencils and flags of the step just taken (nothing rebuilds them after it).
    let (gfd, flags) = (sim.gfd(), sim.particles().flags());
    let (mut first_order, mut negative) = (0, 0);
    for (i, flag) in flags.iter().enumerate().take(n) {
        let dirichlet = flag.contains(ParticleFlags::FREE_SURFACE)
            || gfd.neighbours(i).len() < sim.settings().ballistic_below
            || gfd.stencil_kind(i) == StencilKind::Degenerate;
        if dirichlet {
            continue;
        }
        if gfd.stencil_kind(i) == StencilKind::FirstOrder {
            first_order += 1;
        } else if gfd.laplacian_coefficients(i).iter().any(|c| *c < 0.0) {
            negative += 1;
        }
    }
    (
        report,
        sim.particles().pressure().to_vec(),
        first_order,
        negative,
    )
}

#[test]
fn guard_replaces_the_rows_with_negative_weights() {
    let (off, p_off, first_order, negative) = one_step(false);
    let (on, p_on, first_order_on, negative_on) = one_step(true);
    println!(
        "rows with a negative GFD weight {negative}, first-order rows {first_order}; \
         MPS rows without the guard {}, with it {}",
        off.replaced_rows, on.replaced_rows
    );
    // The same particles, the same stencils: the guard changes only the matrix.
    assert_eq!((first_order, negative), (first_order_on, negative_on));
    assert!(
        negative > 0,
        "the disordered block must have rows with negative weights"
    );
    assert_eq!(off.replaced_rows, first_order);
    assert_eq!(on.replaced_rows, first_order + negative);
    assert!(p_on.iter().all(|p| p.is_finite()));
    // The replaced rows change the pressure, and only by a fraction of the hydrostatic range
    // (ρ g H = 2.9 kPa): the MPS Laplacian is a consistent (if less accurate) operator.
    let largest = p_off
        .iter()
        .zip(&p_on)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    println!("largest pressure change from the guard {largest:.1} Pa");
    assert!(largest > 0.0 && largest < 0.5 * 1000.0 * G * 0.3);
}
