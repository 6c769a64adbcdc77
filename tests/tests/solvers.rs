//! The kernel's BiCGSTAB (ILU(0) and Jacobi) and faer's sparse LU solve the same PPE: a few steps
//! of a small tank give the same pressures.

use cushion_boundaries::{ArcFreeSurface, MirrorWalls, Slip};
use cushion_cases::tank::{G, water_block};
use cushion_kernel::amg::{AmgBiCgStab, AmgSettings};
use cushion_kernel::faer_lu::FaerLu;
use cushion_kernel::linsolve::{LinearSolver, Preconditioner, SolverSettings};
use cushion_kernel::settings::StepSettings;
use cushion_kernel::step::{Capacity, Simulation};
use cushion_kernel::{Aabb, Vector};

fn run<S: LinearSolver>(sim: &mut Simulation<'static, 2, S>) -> Vec<f64> {
    let walls = MirrorWalls::open_tank(
        Vector::<2>::zeros(),
        Vector::<2>::new(0.4, 0.5),
        Slip::NoSlip,
    )
    .unwrap();
    let mut plugins = (walls, ArcFreeSurface::default());
    for _ in 0..10 {
        sim.step(&mut plugins).unwrap();
    }
    sim.particles().pressure().to_vec()
}

#[test]
fn iterative_and_direct_solvers_agree() {
    let l0 = 0.02;
    let water = || water_block(0.0, 0.0, 0.4, 0.3, l0);
    let n = water().len();
    let settings = StepSettings::water(l0, Vector::<2>::new(0.0, -G), 1e-3);
    let domain = Aabb::new(Vector::<2>::repeat(-0.1), Vector::<2>::new(0.5, 0.6));
    let cap = Capacity {
        fluid: n,
        ghosts: n,
        max_neighbours: 48,
    };
    let tight = SolverSettings {
        tolerance: 1e-12,
        max_iterations: 2000,
    };
    let mut ilu = Simulation::boxed(
        settings.clone(),
        water(),
        domain,
        cap,
        tight,
        Preconditioner::Ilu0,
    )
    .unwrap();
    let mut jacobi = Simulation::boxed(
        settings.clone(),
        water(),
        domain,
        cap,
        tight,
        Preconditioner::Jacobi,
    )
    .unwrap();
    let amg = AmgBiCgStab::new(tight, AmgSettings::default());
    let mut amg = Simulation::boxed_with(settings.clone(), water(), domain, cap, amg).unwrap();
    let mut lu = Simulation::boxed_with(settings, water(), domain, cap, FaerLu::new()).unwrap();
    let (a, b, c) = (run(&mut ilu), run(&mut jacobi), run(&mut lu));
    let m = run(&mut amg);
    let scale = c.iter().fold(0.0f64, |m, p| m.max(p.abs()));
    let diff = |x: &[f64], y: &[f64]| {
        x.iter()
            .zip(y)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max)
    };
    let (analysed, reused) = (lu.solver_mut().analysed, lu.solver_mut().reused);
    println!(
        "max |p| {scale:.1} Pa; ILU vs LU {:.2e} Pa, Jacobi vs LU {:.2e} Pa, AMG vs LU {:.2e} Pa \
         (levels {:?}); faer analyses {analysed} reused {reused}",
        diff(&a, &c),
        diff(&b, &c),
        diff(&m, &c),
        amg.solver_mut().level_sizes()
    );
    assert!(scale > 1000.0);
    assert!(diff(&a, &c) < 1e-6 * scale);
    assert!(diff(&b, &c) < 1e-6 * scale);
    assert!(diff(&m, &c) < 1e-6 * scale);
}

/// The GFD fits on two threads give the same run, bit for bit, as on one.
#[test]
fn parallel_fits_are_bit_identical() {
    let l0 = 0.005;
    let water = || water_block(0.0, 0.0, 0.4, 0.3, l0);
    let n = water().len();
    let mut settings = StepSettings::water(l0, Vector::<2>::new(0.0, -G), 1e-3);
    let domain = Aabb::new(Vector::<2>::repeat(-0.1), Vector::<2>::new(0.5, 0.6));
    let cap = Capacity {
        fluid: n,
        ghosts: n,
        max_neighbours: 48,
    };
    let solve = SolverSettings::default();
    let mut serial = Simulation::boxed(
        settings.clone(),
        water(),
        domain,
        cap,
        solve,
        Preconditioner::Ilu0,
    )
    .unwrap();
    settings.gfd.parallel = true;
    let mut parallel =
        Simulation::boxed(settings, water(), domain, cap, solve, Preconditioner::Ilu0).unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let a = run(&mut serial);
    let b = pool.install(|| run(&mut parallel));
    println!("{n} particles, 10 steps: serial and two-thread pressures compared bitwise");
    assert!(n > 4 * 512, "big enough to split the fits");
    assert_eq!(a.len(), b.len());
    for (i, (p, q)) in a.iter().zip(&b).enumerate() {
        assert_eq!(p.to_bits(), q.to_bits(), "pressure of particle {i}");
    }
    let (ra, rb) = (
        serial.particles().position(),
        parallel.particles().position(),
    );
    for (i, (p, q)) in ra.iter().zip(rb).enumerate() {
        assert!(
            p.iter()
                .zip(q.iter())
                .all(|(x, y)| x.to_bits() == y.to_bits()),
            "position of particle {i}"
        );
    }
}
