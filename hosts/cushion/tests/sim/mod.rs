//! Shared by the host's stability cases: a simulation of a parsed built-in scene, its air's
//! mean pressure and the stability watch.

use cushion::build::{self, Plugins2, Setup};
use cushion::scene::Scene;
use cushion_cases::stability::Watch;
use cushion_kernel::Vector;
use cushion_kernel::linsolve::{BiCgStab, Preconditioner, SolverSettings};
use cushion_kernel::particles::{Particles, PhaseId};
use cushion_kernel::step::Simulation;

/// The simulation of a 2D `scene` with the kernel's BiCGSTAB/ILU(0) and the scene's tolerance,
/// and its plugins.
pub fn simulation_2d(scene: &Scene) -> (Simulation<'static, 2, BiCgStab<'static>>, Plugins2) {
    let plugins = build::plugins_2d(scene).expect("plugins");
    let Setup {
        settings,
        particles,
        domain,
        capacity,
    } = build::setup::<2>(scene);
    let solver = SolverSettings {
        tolerance: scene.solver.tolerance,
        max_iterations: scene.solver.max_iterations,
    };
    let sim = Simulation::boxed(
        settings,
        particles,
        domain,
        capacity,
        solver,
        Preconditioner::Ilu0,
    )
    .expect("simulation");
    (sim, plugins)
}

/// Absolute atmospheric pressure of the built-in scenes (Pa).
pub const P0: f64 = 101_325.0;

/// The mean absolute pressure of the `air` particles (Pa).
pub fn mean_pressure(p: &Particles<'_, 2>, air: PhaseId) -> f64 {
    let (sum, count) = (0..p.len())
        .filter(|&i| p.phase()[i] == air)
        .fold((0.0, 0usize), |(s, c), i| (s + p.pressure()[i], c + 1));
    P0 + sum / count.max(1) as f64
}

/// The stability watch of a water (phase 0) and air (phase 1) scene under g = 9.81 m/s² with
/// its floor at y = 0. Made after the first step, whose start fixes the particles' masses
/// (paper Eq. 7) that the water's volume is measured by.
pub fn watch(p: &Particles<'_, 2>, l0: f64) -> Watch<2> {
    Watch::new(
        p,
        l0,
        Vector::<2>::new(0.0, -9.81),
        0.0,
        Some(PhaseId(0)),
        Some(PhaseId(1)),
    )
}
