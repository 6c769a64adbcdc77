//! Water injection into a closed air tube in 1D (paper §5.1): 0.1 m of water (not given by the
//! paper) driven up at 0.05 m/s into 0.5 m of air under a fixed top wall, L0 = 0.005 m,
//! Δt = 0.001 s, n = 1.4, real viscosities. Targets (issue): mean air pressure within 1 % of
//! 117.43, 138.48, 166.95 kPa at 1, 2, 3 s; mean air density at 3 s within 0.5 % of 1.72 kg/m³;
//! water volume within 0.5 %; a sharp interface.
//!
//! Measured (the full run takes 0.3 s, so it is in the default suite): mean air pressure
//! +0.003 / −0.008 / −0.012 % at 1, 2, 3 s (the linearised closure of Eq. 21: −0.29 / −1.24 /
//! −2.93 %, see the example `injection_run`), mean kernel-sum air density (w₂ sum calibrated on
//! the lattice) −0.021 % at 3 s (the paper: 1.35 %), water volume +0.003 %, the interface sharp.
//! Before gas particles counted a water neighbour by the gas's compression ratio
//! (`StepSettings::gas_volume_weighting`) the density was −0.526 % and the pressure −0.694 % off
//! at 3 s.
use cushion_cases::tube::{self, InjectionSample, InjectionSettings};

fn report(samples: &[InjectionSample]) {
    for x in samples {
        println!("{}", x.summary());
    }
}

fn check_state(x: &InjectionSample) {
    assert!(
        (x.pressure / x.exact_pressure - 1.0).abs() <= 0.01,
        "pressure at {} s",
        x.time
    );
    assert!(
        x.water_volume_change.abs() <= 0.005,
        "water volume at {} s",
        x.time
    );
    assert_eq!(x.misplaced, 0, "interface not sharp at {} s", x.time);
}

#[test]
fn injection_1d_quick_first_second() {
    let (samples, stats) =
        tube::injection(&InjectionSettings::default(), &[0.5, 1.0]).expect("runs");
    report(&samples);
    println!("{} steps, {:.3} ms/step", stats.steps, stats.ms_per_step());
    samples.iter().for_each(check_state);
}

#[test]
fn injection_1d_to_3_s() {
    let (samples, stats) =
        tube::injection(&InjectionSettings::default(), &[1.0, 2.0, 3.0]).expect("runs");
    report(&samples);
    println!("{} steps, {:.3} ms/step", stats.steps, stats.ms_per_step());
    samples.iter().for_each(check_state);
    let last = samples[samples.len() - 1];
    assert!(
        (last.density / last.exact_density - 1.0).abs() <= 0.005,
        "density at 3 s"
    );
}
