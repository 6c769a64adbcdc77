//! Stability suite of the hard-cases issue (quick resolutions, default suite): each case is
//! watched after every step by `cushion_cases::stability::Watch` and must keep every
//! invariant: finite state, no particle outside the fluid space, no pair closer than 0.1 L0,
//! water volume within 1 %, air mass exactly conserved, kinetic energy below the energy put in,
//! and (where the case has one) the air pocket's pressure within 5 % of the polytropic law of
//! its volume.
//!
//! Measured (this machine, release): squeeze to 30 %: closest pair 0.145 L0 (the two gas
//! particles next to the moving wall pair up), pocket within 0.43 % of the law; piston at twice
//! the amplitude: closest pair 0.141 L0, kinetic energy 0.48 of the acoustic energy put in; 2D
//! injection to 2 s: closest pair 0.80 L0, water volume 0.038 %, pocket within 0.07 %.
//! The 2P dam break through the plunge (built-in `dam-break-2p` at L0 = 0.02 m to 1.8 s, with
//! the gas velocity smoothing its scene now turns on) is in the host's tests,
//! `hosts/cushion/tests/stability_2p.rs`, as it builds the scene: closest pair 0.572 L0, water
//! volume 0.559 %, kinetic energy ≤ 0.508 of the initial potential energy, air mean within
//! 0.33 % of the law; 2 508 steps, ≈ 3 minutes.
//! The sealed sloshing tank (`sloshing-air` at L0 = 0.01 m) is in
//! `hosts/cushion/tests/stability_sloshing.rs`: at rest for 6 s (closest pair 0.894 L0, water
//! volume 0.002 %, pocket within 0.00 % of the law, the water's largest speed 0.0071 m/s;
//! ≈ 2 minutes) and moving through the bore's first impacts on both walls, to 4.5 s (water
//! volume 0.80 %, closest pair 0.537 L0, pocket within 0.01 %; ≈ 2–3 minutes).
//! Not in the suite because they do not run or do not hold the invariants (the hard-cases
//! issue's note): the moving sealed tank beyond 4.5 s (its water's volume +1.19 % at 4.75 s)
//! and through the ≈ 6.4 s impact (the scene ends at 6.74–7.80 s at
//! L0 = 0.01, four runs, in the pocket at its water surface), a moving
//! interface at density ratio 1000 / viscosity ratio 50 (a 3 cm water step under air: blows up
//! at 0.075 s with the defaults; runs 2 s with the interface switches, hosts/cushion/tests/
//! interface.rs, but its water volume grows 1.7 %, beyond the suite's 1 %).

use cushion_cases::stability::{Watch, assert_stable};
use cushion_cases::tube::{self, AirTubeSettings, CompressionSettings};
use cushion_kernel::Vector;
use cushion_kernel::particles::{Particles, PhaseId};

const P0: f64 = 101_325.0;

/// A watch on a weightless 1D gas column (phase 0).
fn gas_column_watch(p: &Particles<'_, 1>, l0: f64) -> Watch<1> {
    Watch::new(p, l0, Vector::<1>::zeros(), 0.0, None, Some(PhaseId(0)))
}

/// The gauge pressure of the particle next to the moving (low) wall of a 1D column.
fn pressure_at_the_piston(p: &Particles<'_, 1>) -> f64 {
    (0..p.len())
        .min_by(|&a, &b| p.position()[a][0].total_cmp(&p.position()[b][0]))
        .map_or(0.0, |i| p.pressure()[i])
}

/// The sealed 0.5 m air column squeezed by its wall to 30 % of its volume (0.35 m at
/// 0.05 m/s, 7 s): the pocket's mean pressure against p₀ (V₀/V)ⁿ of the wall's stroke.
#[test]
fn an_air_pocket_squeezed_to_30_percent_of_its_volume() {
    let s = CompressionSettings::default();
    let end = 0.7 * s.height / s.speed;
    let mut watch: Option<Watch<1>> = None;
    let mut last_wall = 0.0;
    let (samples, stats) = tube::compression_with(&s, &[end], |sim| {
        let p = sim.particles();
        let t = sim.time();
        let w = watch.get_or_insert_with(|| gas_column_watch(p, s.spacing));
        let wall = s.speed * t;
        // Work of the wall on the gas this step beyond the ambient's: the gauge pressure of
        // the particle next to it times the stroke (the ambient part is stored as p₀ΔV).
        let next = pressure_at_the_piston(p);
        let work = next * (wall - last_wall);
        last_wall = wall;
        let volume = s.height - wall;
        let law = P0 * (s.height / volume).powf(s.index);
        let mean = P0 + p.pressure().iter().sum::<f64>() / p.len() as f64;
        let height = s.height;
        w.step(
            p,
            &|i| sim.gfd().neighbours(i),
            &|x| x[0] < wall - 1e-9 || x[0] > height + 1e-9,
            work,
            Some((mean, law)),
        );
    })
    .expect("runs to 30 % of the volume");
    let last = samples.last().expect("a sample");
    println!(
        "squeeze to 30 %: {} steps, {:.1} s wall, pressure {:.0} Pa vs {:.0} Pa ({:+.3} %)",
        stats.steps,
        stats.wall_seconds,
        last.pressure,
        last.exact_pressure,
        100.0 * (last.pressure / last.exact_pressure - 1.0)
    );
    assert_stable("squeeze to 30 %", watch.expect("watched").report());
}

/// The §4.2 air tube driven by the piston at twice the paper's amplitude (s = 0.02 m), 0.07 s.
#[test]
fn the_air_tube_piston_at_twice_the_paper_amplitude() {
    let s = AirTubeSettings {
        amplitude: 0.02,
        ..AirTubeSettings::default()
    };
    let mut watch: Option<Watch<1>> = None;
    let mut last_wall = 0.0;
    let r = tube::air_tube_with(&s, |sim| {
        let p = sim.particles();
        let t = sim.time();
        let w = watch.get_or_insert_with(|| gas_column_watch(p, s.spacing));
        let wall = s.amplitude * (s.omega * t).sin();
        // The acoustic power ∫ p' v dt: the energy the wave carries in (its kinetic half must
        // stay below it; the ambient pressure's work p₀ x returns every period).
        let next = pressure_at_the_piston(p);
        let work = next * (wall - last_wall);
        last_wall = wall;
        let length = s.length;
        w.step(
            p,
            &|i| sim.gfd().neighbours(i),
            &|x| x[0] < wall - 1e-9 || x[0] > length + 1e-9,
            work,
            None,
        );
    })
    .expect("runs at twice the amplitude");
    println!(
        "piston 2×: amplitude {:.0} Pa (linear theory {:.0}), front {:.1} m/s",
        r.amplitude, r.amplitude_theory, r.front_speed
    );
    assert_stable(
        "piston at twice the amplitude",
        watch.expect("watched").report(),
    );
}

/// The 2D water injection (§5.1, 0.05 m wide, free-slip walls): 0.1 m of water driven up at
/// 0.05 m/s into 0.5 m of air under a fixed lid, density ratio 830, for 2 s (the air
/// compressed to 80 %): the air's mean pressure against p₀ (H₀/(H₀ − v t))ⁿ of the wall's
/// stroke, the water's volume, every invariant.
#[test]
fn water_driven_into_a_sealed_air_column_2d() {
    use cushion_cases::layers::{self, Injection2dSettings};
    let s = Injection2dSettings::default();
    let top = s.water + s.air;
    let mut watch: Option<Watch<2>> = None;
    let mut last_wall = 0.0;
    let mut step = 0u64;
    let (samples, stats) = layers::injection_2d_stepped(
        &s,
        &[2.0],
        |_| {},
        |v| {
            step += 1;
            let p = v.particles;
            let w = watch.get_or_insert_with(|| {
                Watch::new(
                    p,
                    s.spacing,
                    Vector::<2>::new(0.0, -9.81),
                    0.0,
                    Some(PhaseId(0)),
                    Some(PhaseId(1)),
                )
            });
            let t = step as f64 * s.dt;
            let wall = s.speed * t;
            // The wall's work: the mean gauge pressure of the water row on it × width × stroke.
            let (sum, count) = (0..p.len())
                .filter(|&i| p.phase()[i] == PhaseId(0) && p.position()[i][1] < wall + s.spacing)
                .fold((0.0, 0usize), |(a, c), i| (a + p.pressure()[i], c + 1));
            let work = sum / count.max(1) as f64 * s.width * (wall - last_wall);
            last_wall = wall;
            let (air_sum, air_n) = (0..p.len())
                .filter(|&i| p.phase()[i] == PhaseId(1))
                .fold((0.0, 0usize), |(a, c), i| (a + p.pressure()[i], c + 1));
            let mean = P0 + air_sum / air_n.max(1) as f64;
            let law = P0 * (s.air / (s.air - wall)).powf(1.4);
            let width = s.width;
            w.step(
                p,
                &|i| v.gfd.neighbours(i),
                &|x| x[0] < -1e-9 || x[0] > width + 1e-9 || x[1] < wall - 1e-9 || x[1] > top + 1e-9,
                work,
                Some((mean, law)),
            );
        },
    )
    .expect("runs 2 s");
    let r = watch.expect("watched");
    let report = r.report();
    println!(
        "2D injection: {} steps, {:.2} ms/step, pressure at 2 s {:+.3} % off Eq. 26",
        stats.steps,
        stats.ms_per_step(),
        100.0 * (samples[0].pressure / samples[0].exact_pressure - 1.0)
    );
    assert_stable("2D injection", report);
}
