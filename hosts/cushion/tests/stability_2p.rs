//! The stability suite's two-phase dam break (hard-cases issue; the other cases are in
//! `tests/tests/stability.rs`, whose watch this uses): the built-in `dam-break-2p` at the
//! paper's coarse L0 = 0.02 m (9 660 particles) through the plunge, to 1.8 s, watched after every
//! step: finite state, no particle outside the tank, no pair closer than 0.1 L0, the water's
//! volume within 1 %, the air's mass exact, the kinetic energy below the initial potential
//! energy, and the air's mean pressure within 5 % of the polytropic law of its volume (the
//! tank's area less the water's, the water's own change bounded by the 1 %).
//! About 3 minutes in release (164–229 s measured). Also an air pocket rising through still
//! water (`docs/reproducers/rising-pocket.toml`) to 0.3 s, about 10 s.

mod sim;

use cushion::builtin;
use cushion_cases::stability::{Watch, assert_stable};
use cushion_kernel::particles::PhaseId;

use sim::P0;

#[test]
fn the_two_phase_dam_break_through_the_plunge_at_l0_0_02() {
    let end = 1.8;
    let overrides = ["spacing=0.02".to_string(), format!("end_time={end}")];
    let scene =
        builtin::parse(builtin::get("dam-break-2p").expect("built-in"), &overrides).expect("scene");
    let l0 = scene.spacing;
    let (mut sim, mut plugins) = sim::simulation_2d(&scene);
    let (width, height) = (3.22, 1.2);
    let air = PhaseId(1);
    // Made after the first step (see `sim::watch`).
    let mut watch: Option<Watch<2>> = None;
    let start = std::time::Instant::now();
    let mut mean_air: (f64, f64) = (f64::INFINITY, f64::NEG_INFINITY);
    while sim.time() < end - 1e-9 {
        let t = sim.time();
        sim.step(&mut plugins)
            .unwrap_or_else(|e| panic!("step at t = {t:.4} s: {e}"));
        let p = sim.particles();
        let mean = sim::mean_pressure(p, air);
        mean_air = (mean_air.0.min(mean), mean_air.1.max(mean));
        let gfd = sim.gfd();
        let watch = watch.get_or_insert_with(|| sim::watch(p, l0));
        watch.step(
            p,
            &|i| gfd.neighbours(i),
            &|x| x[0] < -1e-9 || x[0] > width + 1e-9 || x[1] < -1e-9 || x[1] > height + 1e-9,
            0.0,
            // The water's volume is held within 1 % (checked), so the air's is the tank's less
            // the column's, V₀, within 0.25 %: the law p₀ (V₀/V)ⁿ is p₀ within 0.35 %.
            Some((mean, P0)),
        );
    }
    let watch = watch.expect("watched");
    let r = watch.report();
    println!(
        "2P dam break, L0 = 0.02 m, {} particles, to {end} s: {} steps in {:.0} s, air mean {:+.0} … {:+.0} Pa gauge",
        sim.particles().len(),
        sim.steps(),
        start.elapsed().as_secs_f64(),
        mean_air.0 - P0,
        mean_air.1 - P0,
    );
    assert_stable("2P dam break through the plunge", r);
}

/// The stability suite's air pocket under water (`docs/reproducers/rising-pocket.toml`: 64 air
/// particles in 0.3 m of water, out of balance at the start, with the 2P dam break's interface
/// set) rising through the water, watched every step to 0.3 s, before it reaches the surface
/// (where it bursts at 0.44 s): the invariants (the pocket's volume is not the tank's
/// less the water's here, so the polytropic check is left out) and, as a sanity check of the
/// buoyancy, its centroid higher by at least two spacings (measured: 9.4 cm by 0.3 s).
#[test]
fn an_air_pocket_rising_through_water() {
    let end = 0.3;
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../docs/reproducers/rising-pocket.toml"
    );
    let text = std::fs::read_to_string(path).expect("reproducer");
    let scene =
        cushion::scene::Scene::parse_with(&text, &[format!("end_time={end}")]).expect("scene");
    let l0 = scene.spacing;
    let (mut sim, mut plugins) = sim::simulation_2d(&scene);
    let air = PhaseId(1);
    let centroid = |p: &cushion_kernel::particles::Particles<'_, 2>| {
        let ys: Vec<f64> = (0..p.len())
            .filter(|&i| p.phase()[i] == air)
            .map(|i| p.position()[i][1])
            .collect();
        ys.iter().sum::<f64>() / ys.len() as f64
    };
    let y0 = centroid(sim.particles());
    let mut watch: Option<Watch<2>> = None;
    while sim.time() < end - 1e-9 {
        let t = sim.time();
        sim.step(&mut plugins)
            .unwrap_or_else(|e| panic!("step at t = {t:.4} s: {e}"));
        let p = sim.particles();
        let gfd = sim.gfd();
        let watch = watch.get_or_insert_with(|| sim::watch(p, l0));
        watch.step(
            p,
            &|i| gfd.neighbours(i),
            &|x| x[0] < -1e-9 || x[0] > 0.4 + 1e-9 || x[1] < -1e-9,
            0.0,
            None,
        );
    }
    let rise = centroid(sim.particles()) - y0;
    println!(
        "rising pocket to {end} s: {} steps, centroid {:.4} m higher",
        sim.steps(),
        rise
    );
    assert_stable("rising air pocket", watch.expect("watched").report());
    assert!(rise > 2.0 * l0, "the pocket rose {rise} m");
}
