//! The connected-container sloshing tank of the paper's §5.4 (geometry derived in method notes
//! §6): an open left tank 1.00 m long, a channel 0.15 m long and 0.09 m high under a solid
//! block, and a closed right tank 0.07 m wide and 0.48 m high holding an air pocket above
//! 0.17 m of water. The table moves the whole container by `x = −A(t) sin ωt`.

use std::time::Instant;

use cushion_boundaries::{ArcFreeSurface, MirrorWalls, Slip, TankFrame, WallMotion};
use cushion_kernel::linsolve::{Preconditioner, SolverSettings};
use cushion_kernel::particles::PhaseId;
use cushion_kernel::settings::{Effects, PhaseModel, PhaseProperties, StepSettings};
use cushion_kernel::step::{Capacity, Simulation, StepError};
use cushion_kernel::{Aabb, Vector};

use crate::probe::PressureProbe;
use crate::tank::{G, RunStats, WallClock, water_block};

/// Left tank length (m).
pub const LEFT: f64 = 1.00;
/// Channel end / right tank start (m).
pub const CHANNEL_END: f64 = 1.15;
/// Right tank end (m).
pub const RIGHT_END: f64 = 1.22;
/// Channel height (m).
pub const CHANNEL_TOP: f64 = 0.09;
/// Wall height of both tanks (m).
pub const HEIGHT: f64 = 0.48;
/// Still water depth (m).
pub const DEPTH: f64 = 0.17;

/// The probes of the experiment: (name, point).
pub const PROBES: [(&str, (f64, f64)); 4] = [
    ("P_A1", (1.185, 0.48)),
    ("P_W1", (1.22, 0.06)),
    ("P_W2", (1.00, 0.145)),
    ("P_W3", (0.0, 0.03)),
];

/// The container's walls as one open polyline, the fluid on its left: down the left tank's
/// left wall, along the floor, up the right tank, across its lid, down its left wall, along
/// the channel's ceiling and up the left tank's right wall (the left tank is open on top).
/// Two convex corners: the channel's lips at (1.00, 0.09) and (1.15, 0.09).
pub fn outline() -> [Vector<2>; 8] {
    [
        Vector::<2>::new(0.0, HEIGHT),
        Vector::<2>::new(0.0, 0.0),
        Vector::<2>::new(RIGHT_END, 0.0),
        Vector::<2>::new(RIGHT_END, HEIGHT),
        Vector::<2>::new(CHANNEL_END, HEIGHT),
        Vector::<2>::new(CHANNEL_END, CHANNEL_TOP),
        Vector::<2>::new(LEFT, CHANNEL_TOP),
        Vector::<2>::new(LEFT, HEIGHT),
    ]
}

/// Whether `p` (container frame) lies in the fluid space: either tank (the left one up to any
/// height) or the channel.
pub fn inside(p: &Vector<2>) -> bool {
    let (x, y) = (p[0], p[1]);
    if y < 0.0 || !(0.0..=RIGHT_END).contains(&x) {
        return false;
    }
    if x <= LEFT {
        return true;
    }
    if x < CHANNEL_END {
        return y <= CHANNEL_TOP;
    }
    y <= HEIGHT
}

/// The connected-container run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContainerSettings {
    /// Spacing L0 (m).
    pub spacing: f64,
    /// Simulated time (s).
    pub end_time: f64,
    /// Largest Δt (s) (Courant 0.2 below it).
    pub max_dt: f64,
    /// Polytropic index of the air pocket; `None`: a vented lid, single phase.
    pub air_index: Option<f64>,
    /// Table motion along x (the paper's: A₀ = 0.0412 m, ω = 3.6807 rad/s, t_r = 5 s).
    pub motion: WallMotion,
    /// Velocity condition of the walls.
    pub slip: Slip,
}

impl Default for ContainerSettings {
    fn default() -> Self {
        Self {
            spacing: 0.01,
            end_time: 2.0,
            max_dt: 5e-4,
            air_index: Some(1.4),
            motion: WallMotion::RampedSinusoid {
                amplitude: 0.0412,
                omega: 3.6807,
                ramp: 5.0,
            },
            slip: Slip::NoSlip,
        }
    }
}

/// What the run measured.
#[derive(Clone, Debug, PartialEq)]
pub struct ContainerResult {
    /// Water and air particles.
    pub particles: (usize, usize),
    /// Probe histories (s, gauge Pa), in [`PROBES`] order.
    pub probes: Vec<Vec<(f64, f64)>>,
    /// Particle-steps found outside the fluid space.
    pub escaped: usize,
    /// Closest pair of fluid particles at the end, in L0.
    pub closest_pair: f64,
    /// Run statistics.
    pub stats: RunStats,
    /// Simulated time reached (s).
    pub time: f64,
    /// The step error that stopped the run early, if any.
    pub failure: Option<StepError>,
}

/// Run the connected container in the tank frame (fixed walls, body force `g − ẍ_t`). A step
/// that fails ends the run early: the result holds the error and what was measured until then.
pub fn connected_container(s: &ContainerSettings) -> Result<ContainerResult, StepError> {
    let l0 = s.spacing;
    let mut particles = water_block(0.0, 0.0, LEFT, DEPTH, l0);
    particles.extend(water_block(LEFT, 0.0, CHANNEL_END, CHANNEL_TOP, l0));
    particles.extend(water_block(CHANNEL_END, 0.0, RIGHT_END, DEPTH, l0));
    let n_water = particles.len();
    let mut settings = StepSettings::water(l0, Vector::<2>::new(0.0, -G), s.max_dt);
    settings.effects = settings.effects
        | Effects::SHIFTING
        | Effects::COLLISION
        | Effects::NO_TENSION
        | Effects::BODY_FORCE;
    if let Some(index) = s.air_index {
        let air = PhaseProperties {
            model: PhaseModel::Polytropic {
                index,
                reference_pressure: 101_325.0,
            },
            ..PhaseProperties::AIR
        };
        let _ = settings.phases.push(air);
        settings.shifting.gas = true;
        particles.extend(
            water_block(CHANNEL_END, DEPTH, RIGHT_END, HEIGHT, l0)
                .into_iter()
                .map(|mut p| {
                    p.phase = PhaseId(1);
                    p.rest_density = air.density;
                    p
                }),
        );
    }
    let n = particles.len();
    let domain = Aabb::new(
        Vector::<2>::new(-0.1, -0.1),
        Vector::<2>::new(RIGHT_END + 0.1, HEIGHT + 0.3),
    );
    let mut sim = Simulation::boxed(
        settings,
        particles,
        domain,
        Capacity {
            fluid: n,
            ghosts: 2 * n,
            max_neighbours: 64,
        },
        SolverSettings::default(),
        Preconditioner::Ilu0,
    )?;
    let mut walls = MirrorWalls::new(s.slip);
    walls
        .polyline(&outline(), false)
        .map_err(StepError::Plugin)?;
    let walls = walls.with_guard(0.5);
    let probes =
        PROBES.map(|(name, (x, y))| PressureProbe::new(name, Vector::<2>::new(x, y), 2.1 * l0));
    let frame = TankFrame::new(Vector::<2>::new(1.0, 0.0), s.motion);
    let mut plugins = (walls, ArcFreeSurface::default(), frame, probes);
    let mut stats = RunStats::default();
    let mut escaped = 0;
    let start = Instant::now();
    let mut clock = WallClock::default();
    let mut failure = None;
    while sim.time() < s.end_time - 1e-12 {
        match sim.step_timed(&mut plugins, &mut clock) {
            Ok(r) => stats.add(&r),
            Err(e) => {
                failure = Some(e);
                break;
            }
        }
        escaped += sim
            .particles()
            .position()
            .iter()
            .filter(|p| !inside(p))
            .count();
    }
    stats.wall_seconds = start.elapsed().as_secs_f64();
    let x = sim.particles().position();
    let mut closest = f64::INFINITY;
    for i in 0..x.len() {
        for j in i + 1..x.len() {
            let d = (x[i] - x[j]).norm();
            closest = closest.min(d);
        }
    }
    Ok(ContainerResult {
        particles: (n_water, n - n_water),
        probes: plugins
            .3
            .iter_mut()
            .map(|p| std::mem::take(&mut p.history))
            .collect(),
        escaped,
        closest_pair: closest / l0,
        stats,
        time: sim.time(),
        failure,
    })
}
