//! A closed box brim-full of water with its lid vented: the water under the lid is at
//! atmospheric pressure and the bottom reads the hydrostatic ρ g h below it.

use cushion_boundaries::{MirrorWalls, Slip, Vector};
use cushion_kernel::Aabb;
use cushion_kernel::linsolve::{Preconditioner, SolverSettings};
use cushion_kernel::particles::{NewParticle, PhaseId};
use cushion_kernel::settings::{Effects, StepSettings};
use cushion_kernel::step::{Capacity, Simulation, StepError};
use cushion_vented_lid::VentedLid;

const L0: f64 = 0.02;
const W: f64 = 0.2;
const H: f64 = 0.16;

fn bottom_pressure_after(seconds: f64, lid: VentedLid) -> Result<f64, StepError> {
    let (nx, ny) = ((W / L0) as usize, (H / L0) as usize);
    let water = (0..nx * ny).map(|k| NewParticle {
        position: Vector::<2>::new(((k % nx) as f64 + 0.5) * L0, ((k / nx) as f64 + 0.5) * L0),
        velocity: Vector::<2>::zeros(),
        phase: PhaseId::WATER,
        rest_density: 1000.0,
    });
    let mut settings = StepSettings::water(L0, Vector::<2>::new(0.0, -9.81), 1e-3);
    settings.effects = Effects::GRAVITY | Effects::VISCOSITY | Effects::FREE_SURFACE;
    let mut sim = Simulation::boxed(
        settings,
        water,
        Aabb::new(
            Vector::<2>::repeat(-0.1),
            Vector::<2>::new(W + 0.1, H + 0.1),
        ),
        Capacity {
            fluid: nx * ny,
            ghosts: 2 * nx * ny,
            max_neighbours: 48,
        },
        SolverSettings::default(),
        Preconditioner::Ilu0,
    )?;
    let walls = MirrorWalls::rectangle(Vector::<2>::zeros(), Vector::<2>::new(W, H), Slip::NoSlip)?;
    let mut plugins = (walls, lid);
    while sim.time() < seconds {
        sim.step(&mut plugins)?;
    }
    let p = sim.particles();
    let bottom: Vec<f64> = p
        .position()
        .iter()
        .zip(p.pressure())
        .filter(|(x, _)| x[1] < L0)
        .map(|(_, &q)| q)
        .collect();
    Ok(bottom.iter().sum::<f64>() / bottom.len() as f64)
}

#[test]
fn vented_lid_holds_the_water_under_it_at_atmospheric_pressure() {
    let lid = VentedLid::new(H, 0.0, W, 1.0, &[0]).expect("valid vent");
    let p = bottom_pressure_after(0.2, lid).expect("runs");
    // The vented row's centres sit L0/2 below the lid, the bottom row's L0/2 above the floor.
    let expected = 1000.0 * 9.81 * (H - L0);
    println!("bottom-row pressure {p:.1} Pa, hydrostatic below the vented row {expected:.1} Pa");
    assert!((p / expected - 1.0).abs() < 0.03, "{p} vs {expected}");
}

#[test]
fn bad_vents_are_refused_and_a_particle_above_the_lid_is_a_step_error() {
    assert!(VentedLid::new(H, 0.2, 0.1, 1.0, &[0]).is_err());
    assert!(VentedLid::new(H, 0.0, W, 0.0, &[0]).is_err());
    assert!(VentedLid::new(f64::NAN, 0.0, W, 1.0, &[0]).is_err());
    assert!(VentedLid::new(H, 0.0, W, 1.0, &[9]).is_err());
    // A vent placed below the water's top row: the plugin's error stops the step, typed.
    let low = VentedLid::new(H - 0.05, 0.0, W, 1.0, &[0]).expect("valid");
    match bottom_pressure_after(0.01, low) {
        Err(StepError::Plugin(e)) => {
            assert_eq!(e.plugin, "vented-lid");
            assert!(e.particle.is_some());
        }
        other => panic!("expected the plugin's error, got {other:?}"),
    }
}
