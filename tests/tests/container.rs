//! The connected-container sloshing tank of the paper's §5.4 (boundary-plugin issue): the
//! geometry (open left tank, channel under a block with two convex lips, closed right tank),
//! driven 2 s by the paper's ramped table motion in the tank frame, must run without NaN
//! (a non-finite value stops the step with an error), without a particle leaving the fluid
//! space, and without two particles closer than 0.1 L0.
//!
//! With the air pocket (n = 1.4) the run used to blow up at 0.91 s at L0 = 0.01 m: the pocket
//! sits slightly below atmospheric (−45 to −60 Pa gauge), the no-tension clamp held the water
//! under it at gauge zero instead of the hydrostatic pressure below the pocket, and the
//! interface next to the right tank's left wall broke up. The clamp now floors at the lowest
//! ambient pressure (the gas's when it is below atmospheric) and the run takes about 40 s.
use cushion_cases::container::{self, ContainerResult, ContainerSettings, PROBES};

fn report(r: &ContainerResult) {
    println!(
        "{} water + {} air particles, {} steps to {:.3} s, {:.2} ms/step, escaped {}, closest pair {:.2} L0",
        r.particles.0,
        r.particles.1,
        r.stats.steps,
        r.time,
        r.stats.ms_per_step(),
        r.escaped,
        r.closest_pair
    );
    for ((name, _), h) in PROBES.iter().zip(&r.probes) {
        let max = h.iter().map(|x| x.1).fold(f64::MIN, f64::max);
        println!("{name}: largest {max:.1} Pa");
    }
    if let Some(e) = &r.failure {
        panic!("failed at {:.3} s: {e}", r.time);
    }
    assert_eq!(r.escaped, 0, "a particle left the fluid space");
    assert!(r.closest_pair >= 0.1, "particles closer than 0.1 L0");
}

#[test]
fn vented_container_runs_two_seconds() {
    let s = ContainerSettings {
        air_index: None,
        ..ContainerSettings::default()
    };
    report(&container::connected_container(&s).expect("runs 2 s"));
}

#[test]
fn container_with_air_pocket_runs_two_seconds() {
    report(&container::connected_container(&ContainerSettings::default()).expect("runs 2 s"));
}
