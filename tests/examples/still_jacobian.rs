//! Linear stability of the still open tank: runs a small tank to `T0`, then builds the
//! Jacobian of one step (positions and velocities of every particle) by central differences
//! and writes it to /tmp/jac.txt (rows of 4n numbers: x, y, vx, vy per particle), the base
//! state to /tmp/jac_state.txt. Env knobs as in `still_tank` (L0, WIDTH, DEPTH, DT, SOURCE,
//! SLIP, DUMMIES, FILTER), `T0` (1.0), `EPS` (1e-9 m; velocities EPS/DT).

use cushion_boundaries::{ArcFreeSurface, MirrorWalls, Slip, WallDensity};
use cushion_cases::tank::{G, water_block};
use cushion_kernel::linsolve::{Preconditioner, SolverSettings};
use cushion_kernel::settings::{Effects, StepSettings};
use cushion_kernel::step::{Capacity, Simulation, StepState};
use cushion_kernel::{Aabb, Vector};

fn env<T: std::str::FromStr>(k: &str, d: T) -> T {
    std::env::var(k)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(d)
}

fn main() {
    let l0: f64 = env("L0", 0.02);
    let width: f64 = env("WIDTH", 0.3);
    let depth: f64 = env("DEPTH", 0.2);
    let dt: f64 = env("DT", 1e-3);
    let t0: f64 = env("T0", 1.0);
    let eps: f64 = env("EPS", 1e-9);
    let water = water_block(0.0, 0.0, width, depth, l0);
    let n = water.len();
    let mut s = StepSettings::water(l0, Vector::<2>::new(0.0, -G), dt);
    s.effects = Effects::GRAVITY | Effects::FREE_SURFACE;
    if std::env::var("VISC").is_ok() {
        s.effects = s.effects | Effects::VISCOSITY;
    }
    s.density_filter = std::env::var("FILTER").is_ok();
    if let Ok(w) = std::env::var("SOURCE") {
        s.source = cushion_cases::parse_source(&w).expect("SOURCE");
    }
    let top = depth + 0.4;
    let domain = Aabb::new(
        Vector::<2>::new(-0.1, -0.1),
        Vector::<2>::new(width + 0.1, top + 0.1),
    );
    let mut sim = Simulation::boxed(
        s,
        water,
        domain,
        Capacity {
            fluid: n,
            ghosts: 2 * n,
            max_neighbours: 64,
        },
        SolverSettings {
            tolerance: 1e-14,
            max_iterations: 5000,
        },
        Preconditioner::Ilu0,
    )
    .unwrap();
    let slip = if std::env::var("SLIP").as_deref() == Ok("free") {
        Slip::FreeSlip
    } else {
        Slip::NoSlip
    };
    let mut walls =
        MirrorWalls::open_tank(Vector::<2>::zeros(), Vector::<2>::new(width, top), slip).unwrap();
    if std::env::var("DUMMIES").is_ok() {
        walls.density = WallDensity::Dummies;
    }
    let mut plugins = (walls, ArcFreeSurface::default());
    while sim.time() < t0 - 1e-12 {
        sim.step(&mut plugins).unwrap();
    }
    // The base state, owned.
    let st = sim.state();
    let (time, steps, init, n0) = (
        st.time,
        st.steps,
        st.initialised,
        st.reference_number_density,
    );
    let pos: Vec<_> = st.position.to_vec();
    let vel: Vec<_> = st.velocity.to_vec();
    let pre: Vec<_> = st.pressure.to_vec();
    let mass: Vec<_> = st.mass.to_vec();
    let nd: Vec<_> = st.number_density.to_vec();
    let flags: Vec<_> = st.flags.to_vec();
    let og: Vec<_> = st.old_gradient.to_vec();
    let pred: Vec<_> = st.predicted.to_vec();
    let dens: Vec<_> = st.density.to_vec();
    let ghosts: Vec<_> = sim.ghosts().collect();
    let mut base = String::new();
    for i in 0..n {
        base += &format!(
            "{} {} {} {} {}\n",
            pos[i][0], pos[i][1], vel[i][0], vel[i][1], pre[i]
        );
    }
    std::fs::write("/tmp/jac_state.txt", base).unwrap();
    let mut step_from = |dpos: &[Vector<2>], dvel: &[Vector<2>]| -> Vec<f64> {
        let p: Vec<_> = pos.iter().zip(dpos).map(|(a, b)| a + b).collect();
        let v: Vec<_> = vel.iter().zip(dvel).map(|(a, b)| a + b).collect();
        let state = StepState {
            time,
            steps,
            initialised: init,
            reference_number_density: n0,
            gas_volume: 0.0,
            position: &p,
            velocity: &v,
            pressure: &pre,
            mass: &mass,
            number_density: &nd,
            flags: &flags,
            old_gradient: &og,
            predicted: &pred,
            density: &dens,
            bubble_since: &[],
        };
        sim.restore(&state, &ghosts).unwrap();
        sim.step(&mut plugins).unwrap();
        let mut out = Vec::with_capacity(4 * n);
        for i in 0..n {
            let (x, u) = (sim.particles().position()[i], sim.particles().velocity()[i]);
            out.extend([x[0], x[1], u[0], u[1]]);
        }
        out
    };
    let zero = vec![Vector::<2>::zeros(); n];
    let mut jac = String::new();
    for k in 0..4 * n {
        let (i, c) = (k / 4, k % 4);
        let h = if c < 2 { eps } else { eps / dt };
        let mut col = [Vec::new(), Vec::new()];
        for (s, sign) in [1.0, -1.0].into_iter().enumerate() {
            let (mut dp, mut dv) = (zero.clone(), zero.clone());
            if c < 2 {
                dp[i][c] = sign * h;
            } else {
                dv[i][c - 2] = sign * h;
            }
            col[s] = step_from(&dp, &dv);
        }
        let line: Vec<String> = col[0]
            .iter()
            .zip(&col[1])
            .map(|(a, b)| format!("{:.10e}", (a - b) / (2.0 * h)))
            .collect();
        jac += &line.join(" ");
        jac += "\n";
    }
    std::fs::write("/tmp/jac.txt", jac).unwrap();
    println!("{n} particles, Jacobian of {} columns written", 4 * n);
}
