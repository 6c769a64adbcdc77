//! Shared by the host's stability cases: a simulation of a parsed built-in scene.

use cushion::build::{self, Plugins2, Setup};
use cushion::scene::Scene;
use cushion_kernel::linsolve::{BiCgStab, Preconditioner, SolverSettings};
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
