//! Motion laws of walls and tanks: displacement, velocity and acceleration as functions of time
//! (method notes §5).

use crate::PluginError;

/// How a wall (or a whole tank) moves: its displacement `x(t)` from its rest position along a
/// direction, with velocity and acceleration from [`WallMotion::kinematics`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WallMotion {
    /// At rest.
    Fixed,
    /// `x(t) = velocity · t` (m): a wall moving at constant speed (m/s).
    Linear {
        /// Velocity (m/s).
        velocity: f64,
    },
    /// `x(t) = amplitude · sin(ω t)` (m), the paper's piston (§4.2).
    Sinusoid {
        /// Amplitude s (m).
        amplitude: f64,
        /// Angular frequency ω (rad/s).
        omega: f64,
    },
    /// The paper's shake-table law (§5.4): `x(t) = −A(t) sin(ω t)` with the amplitude ramped
    /// linearly, `A = A₀ t / t_r` for `t ≤ t_r`, then `A₀`. (The velocity jumps by
    /// `A₀ sin(ω t_r) / t_r` at `t_r`, as the law prescribes.)
    RampedSinusoid {
        /// Final amplitude A₀ (m).
        amplitude: f64,
        /// Angular frequency ω (rad/s).
        omega: f64,
        /// Ramp duration t_r (s), > 0.
        ramp: f64,
    },
    /// A displacement time series through a natural cubic spline (see [`natural_spline`]):
    /// `x` is twice continuously differentiable, so the velocity is smooth and the acceleration
    /// continuous. Before the first sample the wall rests at the first displacement, after the
    /// last at the last.
    Samples(&'static [Knot]),
}

impl WallMotion {
    /// Displacement (m), velocity (m/s) and acceleration (m/s²) at time `t` (s).
    pub fn kinematics(&self, t: f64) -> (f64, f64, f64) {
        match *self {
            WallMotion::Fixed => (0.0, 0.0, 0.0),
            WallMotion::Linear { velocity } => (velocity * t, velocity, 0.0),
            WallMotion::Sinusoid { amplitude, omega } => {
                let (s, c) = (libm::sin(omega * t), libm::cos(omega * t));
                (
                    amplitude * s,
                    amplitude * omega * c,
                    -amplitude * omega * omega * s,
                )
            }
            WallMotion::RampedSinusoid {
                amplitude,
                omega,
                ramp,
            } => {
                let (s, c) = (libm::sin(omega * t), libm::cos(omega * t));
                if t <= ramp {
                    // x = −(A₀/t_r) t sin ωt and its derivatives (method notes §5).
                    let k = amplitude / ramp;
                    (
                        -k * t * s,
                        -k * (s + omega * t * c),
                        -k * (2.0 * omega * c - omega * omega * t * s),
                    )
                } else {
                    (
                        -amplitude * s,
                        -amplitude * omega * c,
                        amplitude * omega * omega * s,
                    )
                }
            }
            WallMotion::Samples(knots) => spline_at(knots, t),
        }
    }
}

/// One sample of a spline motion: time, displacement and the spline's second derivative there.
/// Built by [`natural_spline`]; [`Knot::EMPTY`] fills static storage.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Knot {
    t: f64,
    x: f64,
    m: f64,
    scratch: f64,
}

impl Knot {
    /// A placeholder for storage that [`natural_spline`] fills.
    pub const EMPTY: Knot = Knot {
        t: 0.0,
        x: 0.0,
        m: 0.0,
        scratch: 0.0,
    };

    /// Time of the sample (s).
    pub fn time(&self) -> f64 {
        self.t
    }

    /// Displacement at the sample (m).
    pub fn displacement(&self) -> f64 {
        self.x
    }
}

const SPLINE: &str = "motion-samples";

/// Fill `knots` with the natural cubic spline (zero acceleration at both ends) through the
/// samples `(times[k], x[k])`: times strictly increasing and finite, at least two samples, and
/// `knots` as long as the samples. No allocation.
pub fn natural_spline(times: &[f64], x: &[f64], knots: &mut [Knot]) -> Result<(), PluginError> {
    let n = times.len();
    if n < 2 || x.len() != n || knots.len() != n {
        return Err(PluginError::new(
            SPLINE,
            "a motion time series needs at least two samples, times and displacements of equal length, and storage of the same length",
        ));
    }
    for k in 0..n {
        if !(times[k].is_finite() && x[k].is_finite()) {
            return Err(PluginError::new(SPLINE, "a sample is not finite").at(k));
        }
        if k > 0 && times[k] <= times[k - 1] {
            return Err(PluginError::new(SPLINE, "sample times must increase strictly").at(k));
        }
        knots[k] = Knot {
            t: times[k],
            x: x[k],
            m: 0.0,
            scratch: 0.0,
        };
    }
    // Tridiagonal system for the second derivatives m_1 … m_(n−2), m_0 = m_(n−1) = 0:
    // h_(k−1) m_(k−1) + 2 (h_(k−1) + h_k) m_k + h_k m_(k+1) = 6 (Δ_k − Δ_(k−1)), Thomas algorithm
    // with c′ in `scratch` and d′ in `m`.
    let h = |k: usize, knots: &[Knot]| knots[k + 1].t - knots[k].t;
    let slope = |k: usize, knots: &[Knot]| (knots[k + 1].x - knots[k].x) / h(k, knots);
    let (mut c_prev, mut d_prev) = (0.0, 0.0);
    for k in 1..n - 1 {
        let (a, c) = (h(k - 1, knots), h(k, knots));
        let b = 2.0 * (a + c);
        let d = 6.0 * (slope(k, knots) - slope(k - 1, knots));
        let denom = b - a * c_prev;
        let c_new = if k + 1 < n - 1 { c / denom } else { 0.0 };
        let d_new = (d - a * d_prev) / denom;
        knots[k].scratch = c_new;
        knots[k].m = d_new;
        (c_prev, d_prev) = (c_new, d_new);
    }
    for k in (1..n - 1).rev() {
        let next = knots[k + 1].m;
        knots[k].m -= knots[k].scratch * next;
    }
    knots[0].m = 0.0;
    knots[n - 1].m = 0.0;
    Ok(())
}

fn spline_at(knots: &[Knot], t: f64) -> (f64, f64, f64) {
    let (Some(first), Some(last)) = (knots.first(), knots.last()) else {
        return (0.0, 0.0, 0.0);
    };
    if t <= first.t {
        return (first.x, 0.0, 0.0);
    }
    if t >= last.t {
        return (last.x, 0.0, 0.0);
    }
    // The interval [t_k, t_(k+1)] holding t.
    let (mut lo, mut hi) = (0, knots.len() - 1);
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if knots[mid].t <= t {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let (p, q) = (knots[lo], knots[hi]);
    let h = q.t - p.t;
    let (a, b) = ((q.t - t) / h, (t - p.t) / h);
    let x = a * p.x + b * q.x + ((a * a * a - a) * p.m + (b * b * b - b) * q.m) * h * h / 6.0;
    let v =
        (q.x - p.x) / h - (3.0 * a * a - 1.0) / 6.0 * h * p.m + (3.0 * b * b - 1.0) / 6.0 * h * q.m;
    (x, v, a * p.m + b * q.m)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Central differences of the displacement against the law's velocity and acceleration.
    fn check_derivatives(m: WallMotion, times: &[f64], tol_v: f64, tol_a: f64) {
        let h = match m {
            WallMotion::Sinusoid { omega, .. } => 1e-3 / omega,
            _ => 1e-5,
        };
        for &t in times {
            let (x0, v, a) = m.kinematics(t);
            let (xm, _, _) = m.kinematics(t - h);
            let (xp, _, _) = m.kinematics(t + h);
            let v_fd = (xp - xm) / (2.0 * h);
            let a_fd = (xp - 2.0 * x0 + xm) / (h * h);
            assert!((v - v_fd).abs() <= tol_v, "{m:?} at {t}: v {v} vs {v_fd}");
            assert!((a - a_fd).abs() <= tol_a, "{m:?} at {t}: a {a} vs {a_fd}");
        }
    }

    #[test]
    fn laws_match_their_analytic_derivatives() {
        let times = [0.013, 0.37, 1.2, 2.9, 4.4, 5.3, 7.71];
        check_derivatives(WallMotion::Linear { velocity: 0.05 }, &times, 1e-9, 1e-4);
        check_derivatives(
            WallMotion::Sinusoid {
                amplitude: 0.01,
                omega: 100.0 * core::f64::consts::PI,
            },
            &[0.0013, 0.0071, 0.0123],
            1e-6,
            2e-2,
        );
        let ramped = WallMotion::RampedSinusoid {
            amplitude: 0.0412,
            omega: 3.6807,
            ramp: 5.0,
        };
        check_derivatives(ramped, &times, 1e-8, 1e-4);
        // The paper's closed forms (method notes §5), on either side of the ramp's end.
        let (a0, w, tr) = (0.0412, 3.6807, 5.0);
        for t in [1.0, 4.0] {
            let (_, _, a) = ramped.kinematics(t);
            let exact = -(a0 / tr) * (2.0 * w * libm::cos(w * t) - w * w * t * libm::sin(w * t));
            assert!((a - exact).abs() < 1e-12);
        }
        let (x, _, a) = ramped.kinematics(6.0);
        assert!((x + a0 * libm::sin(w * 6.0)).abs() < 1e-15);
        assert!((a - a0 * w * w * libm::sin(w * 6.0)).abs() < 1e-12);
    }

    #[test]
    fn spline_of_a_sampled_sinusoid_recovers_velocity_and_acceleration() {
        // x = s sin ωt sampled every 5 ms over 3 s: the spline's derivatives approach the
        // exact ones (interior; the natural end conditions only matter near the ends).
        const N: usize = 601;
        let (s, w) = (0.02, 2.0 * core::f64::consts::PI);
        let mut times = [0.0; N];
        let mut x = [0.0; N];
        for k in 0..N {
            times[k] = k as f64 * 0.005;
            x[k] = s * libm::sin(w * times[k]);
        }
        let mut knots = [Knot::EMPTY; N];
        natural_spline(&times, &x, &mut knots).expect("valid samples");
        // Static storage for the motion: leak a copy (tests only).
        let knots: &'static [Knot] = std::boxed::Box::leak(std::boxed::Box::new(knots));
        let m = WallMotion::Samples(knots);
        for t in [0.5, 1.0013, 1.7, 2.3] {
            let (xs, vs, as_) = m.kinematics(t);
            let (xe, ve, ae) = (
                s * libm::sin(w * t),
                s * w * libm::cos(w * t),
                -s * w * w * libm::sin(w * t),
            );
            assert!((xs - xe).abs() < 1e-8, "x at {t}");
            assert!((vs - ve).abs() < 1e-5 * s * w, "v at {t}: {vs} vs {ve}");
            assert!(
                (as_ - ae).abs() < 1e-3 * s * w * w,
                "a at {t}: {as_} vs {ae}"
            );
        }
        check_derivatives(m, &[0.5, 1.0013, 1.7], 1e-6, 1e-2);
        // Outside the samples the table rests.
        assert_eq!(m.kinematics(-1.0), (0.0, 0.0, 0.0));
        assert_eq!(m.kinematics(10.0).1, 0.0);
    }

    #[test]
    fn bad_samples_are_refused() {
        let mut k = [Knot::EMPTY; 3];
        assert!(natural_spline(&[0.0, 1.0, 1.0], &[0.0; 3], &mut k).is_err());
        assert!(natural_spline(&[0.0, 1.0, f64::NAN], &[0.0; 3], &mut k).is_err());
        assert!(natural_spline(&[0.0], &[0.0], &mut k[..1]).is_err());
        assert!(natural_spline(&[0.0, 1.0, 2.0], &[0.0; 2], &mut k).is_err());
    }
}
