//! Oscillating water column (two-phase issue; paper §5.2): 1.0 m closed tube, 0.5 m of water in
//! the middle, 0.25 m of air each side, v0 = 2 m/s, L0 = 0.005 m, Δt = 1e-4 s, γ = 1.4.
//! Targets: right-wall pressure against the rigid-slug ODE (RK4) with RMS ≤ 3 % of the swing,
//! period within 1 %, no amplitude growth over four periods (≤ 2 %).
//!
//! Scheme: the pressure weighted θ = 0.6 in time (`StepSettings::pressure_theta`: 0.4 of the
//! old gradient in the predictor, the θ-weighted divergence in the gas rows' continuity) and no
//! density pull in the gas rows (`gas_alpha = 0`); the rest as the defaults (mixed source
//! α = 0.02 for the water, real viscosities, liquids' density sums over their own phase,
//! first-layer cross-phase selection). Measured: RMS 2.36 % of the swing, period 0.1305 s
//! against the ODE's 0.1300 s (+0.41 %), peaks 130.5 → 130.1 kPa (ODE 130.7); about the same for
//! θ from 0.55 to 0.7 and at Δt = 5e-5 s (2.67 %, +0.50 %). With the default θ = 1 and the gas
//! pull (α 0.02) the run is stable but damped: RMS 2.58 %, period +0.18 %, peaks 130.5 →
//! 127.8 kPa (−2.1 %; before `gas_volume_weighting`: RMS 5.95 %, period +0.72 %, 130.1 →
//! 125.0 kPa); θ = 1 without the pull let the peaks grow 5 % in four periods. The defaults
//! stay: the 1D injection blows up with θ = 0.6 at its Δt = 1 ms, and the air tube needs the gas
//! pull (amplitude +18 % without it).
//! `cargo test --release -p cushion-cases --test water_column -- --nocapture`; the
//! `water_column_run` example takes `THETA`, `GAS_ALPHA` and the source.
use cushion_cases::tube::{self, WaterColumnSettings};

#[test]
fn water_column_matches_the_slug_ode() {
    let r = tube::water_column(&WaterColumnSettings {
        pressure_theta: 0.6,
        gas_alpha: Some(0.0),
        ..Default::default()
    })
    .expect("runs");
    println!(
        "water column: {:?} particles, {} steps, {:.3} ms/step, {:.2} s; RMS {:.2} % of swing; period {:.4} s vs {:.4} s; peaks {:?} Pa",
        r.particles,
        r.stats.steps,
        r.stats.ms_per_step(),
        r.stats.wall_seconds,
        100.0 * r.rms_of_swing,
        r.period.0,
        r.period.1,
        r.peaks
    );
    assert!(
        r.rms_of_swing <= 0.03,
        "RMS {:.2} % of the swing",
        100.0 * r.rms_of_swing
    );
    assert!(
        (r.period.0 / r.period.1 - 1.0).abs() <= 0.01,
        "period {} s vs {} s",
        r.period.0,
        r.period.1
    );
    let (first, last) = (r.peaks[0], r.peaks[r.peaks.len() - 1]);
    assert!(
        r.peaks.len() >= 4 && (last / first - 1.0).abs() <= 0.02,
        "peaks {:?}",
        r.peaks
    );
}

#[test]
fn slug_reference_has_the_linear_period_and_peak() {
    // Method notes §6: p_R,max = 1.307 bar for v0 = 2 m/s, and a period of 130.0 ms; the
    // linear formula 2π √(ρ_w H_w H_a0 / (2 γ p_a0)) gives 131.9 ms, the stiffening of the gas
    // at this amplitude shortens the true period to the notes' 130.0 ms.
    let s = WaterColumnSettings::default();
    let times: Vec<f64> = (1..=3000).map(|k| k as f64 * 1e-4).collect();
    let p = tube::slug_pressure(&s, &times);
    let peak = p.iter().copied().fold(0.0, f64::max);
    let linear =
        2.0 * std::f64::consts::PI * (1000.0f64 * 0.5 * 0.25 / (2.0 * 1.4 * 101_325.0)).sqrt();
    // Local maxima of the right-wall pressure.
    let maxima: Vec<f64> = (1..p.len() - 1)
        .filter(|&k| p[k] > p[k - 1] && p[k] >= p[k + 1])
        .map(|k| times[k])
        .collect();
    let period = maxima[1] - maxima[0];
    println!(
        "slug ODE: peak {:.4} bar, maxima at {:?} s, period {period:.4} s, linear formula {linear:.4} s",
        peak / 1e5,
        &maxima[..2]
    );
    assert!((peak / 1e5 - 1.307).abs() < 0.002, "peak {peak}");
    assert!((linear - 0.1319).abs() < 0.0001, "{linear}");
    assert!((period - 0.130).abs() < 0.0005, "period {period}");
}
