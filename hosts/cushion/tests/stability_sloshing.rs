//! The stability suite's sealed sloshing tank (hard-cases issue), the built-in `sloshing-air` at
//! L0 = 0.01 m (2 171 particles): moving, through the first impacts (below), and at rest.
//!
//! **At rest**: the table switched off, for 6 s. Nothing drives the water, so
//! whatever moves it is the scheme's own: the watch of `cushion_cases::stability` after every
//! step (finite state, no particle outside the tanks or inside the block between them, no pair
//! closer than 0.1 L0, the water's volume within 1 %, the air's mass exact, the kinetic energy
//! below the initial potential energy, the pocket's mean pressure within 5 % of the polytropic
//! law of its volume, the volume from the right tank's water level).
//!
//! Before the scene turned on `density_filter` this tank at rest blew up at 3.99 s (its water's
//! largest speed 0.008 m/s at 1 s, 0.054 m/s at 3 s, growing at the channel's lips and along the
//! inner wall: the density term's wall instability of `StepSettings::density_filter`).
//! With the scene's free-slip walls and gas smoothing (session 12): closest pair 0.843 L0, water
//! volume 0.104 %, pocket within 0.00 % of the law, the water's largest speed 0.060 m/s, the
//! pocket −131 … +48 Pa gauge; with its wall guard at 0.3 L0 (session 17): closest pair
//! 0.894 L0, water volume 0.002 %, the water's largest speed 0.0071 m/s, the pocket −99 … 0 Pa
//! gauge; with the scene's interface set (session 21; measured in session 20 with the set written
//! into the scene, the same solver): closest pair 0.894 L0, water volume 0.002 %, pocket within
//! 0.00 %, the water's largest speed 0.0069 m/s, the pocket −98 … 0 Pa gauge; with the water's
//! shifting A = 6 and the gas's 2 (session 27): closest pair 0.932 L0, water volume 0.004 %,
//! pocket within 0.00 %, the water's largest speed 0.0097 m/s, the pocket −100 … 0 Pa gauge.
//! About 2–5 minutes in release.
//!
//! **Moving, through the first impacts**: the scene as it is, to 4.5 s, through the bore's first
//! impact on the left tank's right wall over the channel (P_W2 0.81 kPa at 3.25 s, 0.02 s
//! mean) and its first on the left wall (P_W3 2.2 kPa at 4.35 s), under the same watch, with the
//! energy the table's frame force puts in (Σ m (−a(t) d)·v Δt) added to the kinetic energy's
//! budget. Measured with the scene's wall guard at 0.3 L0 (session 17): water volume within
//! 0.80 %, closest pair 0.537 L0, pocket within 0.01 % of the law, kinetic energy ≤ 0.072 of the
//! budget; 9 000 steps, 165 s here with three other runs (to 3.5 s: 0.43 %, 0.647 L0). With the
//! guard at 0.5 L0 it held only to 3.5 s (0.74 %, 0.585 L0): the volume was 0.97 % off by
//! 4.0 s and 1.23 % by 4.375 s. With the scene's interface set (session 21): water volume
//! within 0.771 %, closest pair 0.554 L0, pocket within 0.02 %, kinetic energy ≤ 0.071 of the
//! budget; 9 000 steps, 284 s here among four runs. With the renormalised own-phase divergence
//! added (`phase_divergence` and `phase_divergence_renormalised`, session 23, which the scene
//! leaves off): water volume within 0.729 % (1.061 % with the plain own-phase sum), closest
//! pair 0.522 L0, pocket within 0.04 %; at rest 0.0070 m/s, volume 0.002 %. With the water's
//! shifting A = 6 and the gas's 2 (session 27, the scene since): water volume within 0.836 %,
//! closest pair 0.631 L0, pocket within 0.02 %, kinetic energy ≤ 0.069 of the budget; 9 000
//! steps, 306 s here among three runs (run on by hand in session 26: 1.13 % at 5.0 s, 1.97 % at
//! 5.5 s). The paper's violent impact at ≈ 6.4 s is not
//! reached in the suite: it stops where the volume still holds (below; with the set, run on by
//! hand in session 22: 0.891 % at 4.75 s, 1.39 % at 5.0 s, 3.04 % at 5.5 s). About 2–5 minutes
//! in release.
//!
//! The drift is the water's particles spreading, not the estimate: the volume grows (+1.49 %
//! at 4.5 s), and the mean ρ*/ρ₀ of the particles two neighbour layers from any free surface or
//! air is 0.9896 then (0.9978 at 2.0 s, 0.9945 at 3.5 s), while disorder alone would raise it
//! (a lattice jittered by ±0.1 / ±0.2 L0 at the same area per particle reads its MPS number
//! density +0.83 / +4.5 % high). With the density term's α at 0.05 instead of 0.01 the volume
//! is +0.79 % at 3.5 s and the run blows up before 4.0 s (session 16). It is not shifting's
//! push under the free surface (shifting that layer only along the surface: +3.87 % at
//! 4.5 s), the position update's time error (the trapezoidal rule: +1.77 %), the no-tension
//! floor (off: +1.43 %) or the collision guard (it never acts here); halving `max_dt` makes it
//! +2.04 % and the run blows up at 4.6 s, without `density_filter` it is +3.78 % by 4.25 s, with
//! α = 0.02 +1.24 %. The bulk thins in the left tank, the channel and the right tank alike
//! (session 17, issue 8's note).

mod sim;

use cushion::builtin;
use cushion::scene::{Effect, Scene};
use cushion_cases::stability::{Watch, assert_stable};
use cushion_kernel::Vector;
use cushion_kernel::particles::{Particles, PhaseId};

use sim::P0;

/// Whether a point is outside the water and air's space: the two tanks, the channel under the
/// block, the left tank open up to its walls' top at 1.0 m.
fn outside(x: &Vector<2>) -> bool {
    let (x, y) = (x[0], x[1]);
    let eps = 1e-9;
    let in_left = (-eps..=1.0 + eps).contains(&x) && (-eps..=1.0 + eps).contains(&y);
    let in_channel = (1.0..=1.15).contains(&x) && (-eps..=0.09 + eps).contains(&y);
    let in_right = (1.15 - eps..=1.22 + eps).contains(&x) && (-eps..=0.48 + eps).contains(&y);
    !(in_left || in_channel || in_right)
}

/// The right tank's water level (m): the mean over its columns of the top water particle, plus
/// half a spacing.
fn right_level(p: &Particles<'_, 2>, water: PhaseId, l0: f64) -> f64 {
    let columns = ((1.22 - 1.15) / l0).round() as usize;
    let mut top = vec![f64::NEG_INFINITY; columns];
    for i in 0..p.len() {
        let x = p.position()[i];
        if p.phase()[i] == water && x[0] > 1.15 {
            let k = (((x[0] - 1.15) / l0) as usize).min(columns - 1);
            top[k] = top[k].max(x[1]);
        }
    }
    top.iter().sum::<f64>() / columns as f64 + 0.5 * l0
}

/// The pocket's (mean absolute pressure, the polytropic law's pressure of its volume from the
/// right tank's water level).
fn pocket(p: &Particles<'_, 2>, n: f64, l0: f64) -> (f64, f64) {
    let width = 1.22 - 1.15;
    let volume = width * (0.48 - right_level(p, PhaseId(0), l0));
    let law = P0 * (width * (0.48 - 0.17) / volume).powf(n);
    (sim::mean_pressure(p, PhaseId(1)), law)
}

/// The built-in `sloshing-air` at L0 = 0.01 m to `end`, and its air's polytropic index.
fn sealed_tank(end: f64) -> (Scene, f64) {
    let overrides = ["spacing=0.01".to_string(), format!("end_time={end}")];
    let scene =
        builtin::parse(builtin::get("sloshing-air").expect("built-in"), &overrides).expect("scene");
    let n = scene.phases[1]
        .gas
        .as_ref()
        .expect("the air is a gas")
        .index;
    (scene, n)
}

#[test]
fn the_sealed_sloshing_tank_through_the_first_impacts() {
    let end = 4.5;
    let (scene, n) = sealed_tank(end);
    let l0 = scene.spacing;
    let (mut sim, mut plugins) = sim::simulation_2d(&scene);
    let motion = plugins.2.as_ref().expect("the scene's tank frame").motion;
    let d = &scene.frame.as_ref().expect("a table").direction;
    let d = Vector::<2>::new(d[0], d[1]).normalize();
    // Σ m v·d, the momentum along the table's direction (per unit depth).
    let momentum = |p: &Particles<'_, 2>| -> f64 {
        (0..p.len())
            .map(|i| p.rest_density()[i] * l0 * l0 * p.velocity()[i].dot(&d))
            .sum()
    };
    let mut watch: Option<Watch<2>> = None;
    let start = std::time::Instant::now();
    let (mut swing, mut work) = ((f64::INFINITY, f64::NEG_INFINITY), 0.0);
    // The momentum at the step's start: the previous step's end.
    let mut before = momentum(sim.particles());
    while sim.time() < end - 1e-9 {
        let t = sim.time();
        sim.step(&mut plugins)
            .unwrap_or_else(|e| panic!("step at t = {t:.4} s: {e}"));
        let dt = sim.time() - t;
        // The frame force −a d per unit mass at the step's middle, as the plugin applies it,
        // on the step's mean momentum.
        let a = motion.kinematics(t + 0.5 * dt).2;
        let after = momentum(sim.particles());
        let step_work = -a * 0.5 * (before + after) * dt;
        before = after;
        work += step_work;
        let (mean, law) = pocket(sim.particles(), n, l0);
        swing = (swing.0.min(mean - P0), swing.1.max(mean - P0));
        let p = sim.particles();
        let gfd = sim.gfd();
        let watch = watch.get_or_insert_with(|| sim::watch(p, l0));
        watch.step(
            p,
            &|i| gfd.neighbours(i),
            &outside,
            step_work,
            Some((mean, law)),
        );
    }
    let watch = watch.expect("watched");
    println!(
        "sealed sloshing tank moving, L0 = 0.01 m, {} particles, to {end} s: {} steps in {:.0} s, \
         the frame force's work {work:+.1} J/m, pocket {:+.0} … {:+.0} Pa gauge",
        sim.particles().len(),
        sim.steps(),
        start.elapsed().as_secs_f64(),
        swing.0,
        swing.1,
    );
    assert_stable(
        "sealed sloshing tank through the first impacts",
        watch.report(),
    );
}

#[test]
fn the_sealed_sloshing_tank_at_rest_stays_at_rest() {
    let end = 6.0;
    let (mut scene, n) = sealed_tank(end);
    scene.frame = None;
    scene.effects.retain(|e| *e != Effect::FrameAcceleration);
    let l0 = scene.spacing;
    let (mut sim, mut plugins) = sim::simulation_2d(&scene);
    let water = PhaseId(0);
    // Made after the first step (see `sim::watch`).
    let mut watch: Option<Watch<2>> = None;
    let start = std::time::Instant::now();
    let mut fastest: f64 = 0.0;
    let mut swing: (f64, f64) = (f64::INFINITY, f64::NEG_INFINITY);
    while sim.time() < end - 1e-9 {
        let t = sim.time();
        sim.step(&mut plugins)
            .unwrap_or_else(|e| panic!("step at t = {t:.4} s: {e}"));
        let (mean, law) = pocket(sim.particles(), n, l0);
        swing = (swing.0.min(mean - P0), swing.1.max(mean - P0));
        let p = sim.particles();
        fastest = (0..p.len())
            .filter(|&i| p.phase()[i] == water)
            .map(|i| p.velocity()[i].norm())
            .fold(fastest, f64::max);
        let gfd = sim.gfd();
        let watch = watch.get_or_insert_with(|| sim::watch(p, l0));
        watch.step(p, &|i| gfd.neighbours(i), &outside, 0.0, Some((mean, law)));
    }
    let watch = watch.expect("watched");
    println!(
        "sloshing tank at rest, L0 = 0.01 m, {} particles, to {end} s: {} steps in {:.0} s, \
         water's largest speed {fastest:.4} m/s, pocket {:+.0} … {:+.0} Pa gauge",
        sim.particles().len(),
        sim.steps(),
        start.elapsed().as_secs_f64(),
        swing.0,
        swing.1,
    );
    assert_stable("sealed sloshing tank at rest", watch.report());
}
