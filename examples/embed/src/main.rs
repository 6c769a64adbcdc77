//! Embedding Cushion in your own program: no CLI, no scene file, no serde, no heap. A 0.2 m wide
//! tank of still water 0.16 m deep is built in code on storage this program owns, stepped for
//! 0.2 s with mirror walls and the arc free surface, and its bottom pressure read by a small
//! probe plugin written here. Run: `cargo run --release -p cushion-embed-example`.

use cushion_boundaries::{ArcFreeSurface, Boundary, Capabilities, MirrorWalls, ObserveContext};
use cushion_boundaries::{PluginError, Slip};
use cushion_kernel::linsolve::{Preconditioner, SolverSettings};
use cushion_kernel::particles::{NewParticle, PhaseId};
use cushion_kernel::settings::StepSettings;
use cushion_kernel::storage::Storage;
use cushion_kernel::{Aabb, Vector};

/// Mean gauge pressure (Pa) of the particles in the bottom row, after every step.
struct BottomPressure(f64);

impl Boundary<2> for BottomPressure {
    fn capabilities(&self) -> Capabilities {
        Capabilities::OBSERVE
    }
    fn observe(&mut self, ctx: &ObserveContext<'_, '_, 2>) -> Result<(), PluginError> {
        let p = ctx.particles;
        let (sum, n) = p
            .position()
            .iter()
            .zip(p.pressure())
            .filter(|(x, _)| x[1] < L0)
            .fold((0.0, 0), |(s, n), (_, &pr)| (s + pr, n + 1));
        self.0 = sum / f64::from(n.max(1));
        Ok(())
    }
}

const L0: f64 = 0.02;
const NX: usize = 10;
const NY: usize = 8;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // 80 particles, 160 ghost slots, 48 neighbours (49 matrix entries) per row, 256 cells.
    let mut storage = Storage::<2, { NX * NY }, { 3 * NX * NY }, 48, 49, 256>::new();
    let water = (0..NX * NY).map(|k| NewParticle {
        position: Vector::<2>::new(((k % NX) as f64 + 0.5) * L0, ((k / NX) as f64 + 0.5) * L0),
        velocity: Vector::<2>::zeros(),
        phase: PhaseId::WATER,
        rest_density: 1000.0,
    });
    let settings = StepSettings::water(L0, Vector::<2>::new(0.0, -9.81), 1e-3);
    let domain = Aabb::new(Vector::<2>::new(-0.1, -0.1), Vector::<2>::new(0.3, 0.4));
    let mut sim = storage.simulation(
        settings,
        water,
        domain,
        SolverSettings::default(),
        Preconditioner::Ilu0,
    )?;
    let walls = MirrorWalls::open_tank(
        Vector::<2>::zeros(),
        Vector::<2>::new(0.2, 0.3),
        Slip::NoSlip,
    )?;
    let mut plugins = (walls, ArcFreeSurface::default(), BottomPressure(0.0));
    while sim.time() < 0.2 {
        sim.step(&mut plugins)?;
    }
    // The free-surface row (p = 0) and the bottom row are (NY − 1) L0 apart.
    let expected = 1000.0 * 9.81 * (NY as f64 - 1.0) * L0;
    println!(
        "t = {:.3} s after {} steps: bottom-row pressure {:.1} Pa (hydrostatic {expected:.1} Pa)",
        sim.time(),
        sim.steps(),
        plugins.2.0
    );
    Ok(())
}
