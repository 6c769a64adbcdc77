//! `cushion sweep CASE`: what accuracy costs. A validation case run at halving spacings and
//! several solver tolerances; each run's error against its reference beside its wall time and
//! particle count, the observed convergence order, a CSV and two log-log plots.

use std::fmt::Write as _;
use std::path::PathBuf;

use cushion_cases::tank::{self, DamBreakSettings, HydrostaticSettings};
use cushion_cases::tube::{self, AirTubeSettings, InjectionSettings, WaterColumnSettings};

use crate::plot::{self, Scale, Series};
use crate::{Failure, output};

/// The cases a sweep can run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Case {
    /// 1D air tube (§4.2): wave-front speed against c = √(γ p₀/ρ₀).
    AirTube,
    /// 1D water injection into air (§5.1): air density at 3 s against Eq. 26.
    Injection,
    /// 1D oscillating water column (§5.2): RMS of the air pressure against the slug ODE, as a
    /// fraction of the pressure swing.
    WaterColumn,
    /// Still water in a tank: bottom pressure against ρ g h (mean over the last 0.1 s of 1 s).
    Hydrostatic,
    /// 1P dam break (§5.3): P1's second peak (largest 0.02 s running mean in 1.3–1.7 s) against
    /// the finest run.
    DamBreak,
}

impl Case {
    fn name(self) -> &'static str {
        match self {
            Case::AirTube => "air-tube",
            Case::Injection => "injection",
            Case::WaterColumn => "water-column",
            Case::Hydrostatic => "hydrostatic",
            Case::DamBreak => "dam-break",
        }
    }

    /// The default spacings (m), coarse to fine, halving.
    fn spacings(self) -> Vec<f64> {
        match self {
            Case::AirTube => vec![0.08, 0.04, 0.02],
            Case::Injection | Case::WaterColumn => vec![0.02, 0.01, 0.005],
            Case::Hydrostatic | Case::DamBreak => vec![0.04, 0.02, 0.01],
        }
    }

    fn error_name(self) -> &'static str {
        match self {
            Case::AirTube => "wave-speed error",
            Case::Injection => "air density error at 3 s",
            Case::WaterColumn => "pressure RMS / swing",
            Case::Hydrostatic => "bottom pressure error",
            Case::DamBreak => "P1 second peak (0.02 s mean) vs finest run",
        }
    }
}

/// Arguments of `sweep`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The validation case.
    #[arg(value_enum)]
    case: Case,
    /// Spacings L0 (m), comma-separated (default per case: three, halving).
    #[arg(long, value_delimiter = ',')]
    spacings: Vec<f64>,
    /// Relative tolerances of the PPE solve, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "1e-5,1e-8")]
    tolerances: Vec<f64>,
    /// Output folder (default `out/sweep-<case>`).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// One run of a sweep.
#[derive(Clone, Debug)]
struct Point {
    spacing: f64,
    tolerance: f64,
    particles: usize,
    steps: u64,
    wall_s: f64,
    /// The case's quantity (m/s, kg/m³, –, Pa, Pa).
    value: f64,
    /// Its reference (analytic; for the dam break, filled in from the finest run; 0 where the
    /// value is itself the error, as the water column's RMS).
    reference: f64,
    /// What failed, if the run did.
    failure: Option<String>,
}

impl Point {
    fn error(&self) -> f64 {
        if self.reference == 0.0 {
            self.value.abs()
        } else {
            ((self.value - self.reference) / self.reference).abs()
        }
    }
}

fn run_one(case: Case, spacing: f64, tolerance: f64) -> Point {
    let mut p = Point {
        spacing,
        tolerance,
        particles: 0,
        steps: 0,
        wall_s: 0.0,
        value: f64::NAN,
        reference: f64::NAN,
        failure: None,
    };
    let fail = |p: &mut Point, e: String| p.failure = Some(e);
    match case {
        Case::AirTube => {
            let s = AirTubeSettings {
                spacing,
                tolerance,
                ..AirTubeSettings::default()
            };
            match tube::air_tube(&s) {
                Ok(r) => {
                    (p.particles, p.steps, p.wall_s) =
                        (r.particles, r.stats.steps, r.stats.wall_seconds);
                    (p.value, p.reference) = (r.front_speed, r.sound_speed);
                }
                Err(e) => fail(&mut p, e.to_string()),
            }
        }
        Case::Injection => {
            let s = InjectionSettings {
                spacing,
                tolerance,
                ..InjectionSettings::default()
            };
            match tube::injection(&s, &[3.0]) {
                Ok((samples, stats)) => {
                    p.particles = ((s.air + s.water) / spacing).round() as usize;
                    (p.steps, p.wall_s) = (stats.steps, stats.wall_seconds);
                    if let Some(last) = samples.last() {
                        (p.value, p.reference) = (last.density, last.exact_density);
                    }
                }
                Err(e) => fail(&mut p, e.to_string()),
            }
        }
        Case::WaterColumn => {
            let s = WaterColumnSettings {
                spacing,
                tolerance,
                ..WaterColumnSettings::default()
            };
            match tube::water_column(&s) {
                Ok(r) => {
                    p.particles = r.particles.0 + r.particles.1;
                    (p.steps, p.wall_s) = (r.stats.steps, r.stats.wall_seconds);
                    // Already an error: the RMS against the ODE over the swing.
                    (p.value, p.reference) = (r.rms_of_swing, 0.0);
                }
                Err(e) => fail(&mut p, e.to_string()),
            }
        }
        Case::Hydrostatic => {
            let s = HydrostaticSettings {
                spacing,
                tolerance,
                end_time: 1.0,
                ..HydrostaticSettings::default()
            };
            match tank::hydrostatic(&s) {
                Ok(r) => {
                    (p.particles, p.steps, p.wall_s) =
                        (r.particles, r.stats.steps, r.stats.wall_seconds);
                    (p.value, p.reference) = (r.bottom_pressure, r.expected);
                }
                Err(e) => fail(&mut p, e.to_string()),
            }
        }
        Case::DamBreak => {
            let s = DamBreakSettings {
                spacing,
                tolerance,
                end_time: 1.7,
                ..DamBreakSettings::default()
            };
            match tank::dam_break(&s) {
                Ok(r) => {
                    (p.particles, p.steps, p.wall_s) =
                        (r.particles, r.stats.steps, r.stats.wall_seconds);
                    p.value = second_peak(&r.p1);
                }
                Err(e) => fail(&mut p, e.to_string()),
            }
        }
    }
    p
}

/// Width of the running mean that filters P1 before its peak is taken (s): one-step pressure
/// spikes of a particle method (single particles striking the probe's neighbourhood, tens of
/// kPa) are noise, not the wave's load.
pub const PEAK_WINDOW: f64 = 0.02;

/// The dam break's second P1 peak: the largest running mean over [`PEAK_WINDOW`] in
/// 1.3–1.7 s (Pa).
pub fn second_peak(p1: &[(f64, f64)]) -> f64 {
    running_mean(p1, PEAK_WINDOW)
        .into_iter()
        .filter(|(t, _)| (1.3..=1.7).contains(t))
        .map(|(_, m)| m)
        .fold(f64::NEG_INFINITY, f64::max)
}

/// The trailing running mean of a history over `window` seconds: at each sample, the mean of
/// the samples in `[t − window, t]`.
pub fn running_mean(rows: &[(f64, f64)], window: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(rows.len());
    let mut start = 0;
    let mut sum = 0.0;
    for (end, &(t, v)) in rows.iter().enumerate() {
        sum += v;
        while rows[start].0 < t - window {
            sum -= rows[start].1;
            start += 1;
        }
        out.push((t, sum / (end + 1 - start) as f64));
    }
    out
}

/// Observed order between consecutive spacings: log(e₁/e₂)/log(h₁/h₂).
fn orders(points: &[&Point]) -> Vec<Option<f64>> {
    points
        .windows(2)
        .map(|w| {
            let (a, b) = (w[0], w[1]);
            let (ea, eb) = (a.error(), b.error());
            (ea > 0.0 && eb > 0.0 && ea.is_finite() && eb.is_finite())
                .then(|| (ea / eb).ln() / (a.spacing / b.spacing).ln())
        })
        .collect()
}

/// Run the sweep, print the table, write `sweep.csv`, `sweep_error_time.png` and
/// `sweep_error_particles.png`.
pub fn run(args: &Args) -> Result<(), Failure> {
    let case = args.case;
    let mut spacings = if args.spacings.is_empty() {
        case.spacings()
    } else {
        args.spacings.clone()
    };
    for &h in &spacings {
        if !(h.is_finite() && h > 0.0) {
            return Err(Failure::input(format!(
                "--spacings: {h} is not a spacing > 0 m"
            )));
        }
    }
    for &t in &args.tolerances {
        if !(t > 0.0 && t < 1.0) {
            return Err(Failure::input(format!(
                "--tolerances: {t} is not a relative tolerance in (0, 1)"
            )));
        }
    }
    if spacings.len() < 2 || args.tolerances.is_empty() {
        return Err(Failure::input(
            "a sweep needs at least two spacings and one tolerance",
        ));
    }
    spacings.sort_by(|a, b| b.total_cmp(a));
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| crate::default_out(&format!("sweep-{}", case.name())));
    output::ensure_dir(&out)?;
    println!(
        "sweep {}: {} at L0 = {:?} m, solver tolerances {:?}",
        case.name(),
        case.error_name(),
        spacings,
        args.tolerances
    );
    let mut points = Vec::new();
    for &tol in &args.tolerances {
        for &h in &spacings {
            eprintln!("  running L0 = {h} m, tolerance {tol:e} …");
            let p = run_one(case, h, tol);
            match &p.failure {
                Some(e) => eprintln!("    failed: {e}"),
                None => eprintln!(
                    "    {} particles, {} steps, {:.1} s wall, value {:.6e}",
                    p.particles, p.steps, p.wall_s, p.value
                ),
            }
            points.push(p);
        }
    }
    if case == Case::DamBreak {
        // The reference of every run is the finest, tightest run that completed.
        let finest = points
            .iter()
            .filter(|p| p.failure.is_none())
            .min_by(|a, b| {
                (a.spacing, a.tolerance)
                    .partial_cmp(&(b.spacing, b.tolerance))
                    .unwrap_or(std::cmp::Ordering::Equal)
            })
            .map(|p| p.value);
        for p in &mut points {
            p.reference = finest.unwrap_or(f64::NAN);
        }
    }

    let mut table = String::new();
    let _ = writeln!(
        table,
        "| L0 (m) | tolerance | particles | steps | wall (s) | ms/step | value | reference | error | order |"
    );
    let _ = writeln!(table, "|---|---|---|---|---|---|---|---|---|---|");
    let mut csv = String::from(
        "case,spacing_m,tolerance,particles,steps,wall_s,ms_per_step,value,reference,error,order,failure\n",
    );
    for &tol in &args.tolerances {
        let row: Vec<&Point> = points.iter().filter(|p| p.tolerance == tol).collect();
        let ord = orders(&row);
        for (k, p) in row.iter().enumerate() {
            let order = if k == 0 { None } else { ord[k - 1] };
            let ms = 1e3 * p.wall_s / p.steps.max(1) as f64;
            let order_s = order.map_or("–".to_string(), |o| format!("{o:.2}"));
            match &p.failure {
                Some(e) => {
                    let _ = writeln!(
                        table,
                        "| {} | {:e} | – | – | – | – | failed: {e} | – | – | – |",
                        p.spacing, p.tolerance
                    );
                }
                None => {
                    let _ = writeln!(
                        table,
                        "| {} | {:e} | {} | {} | {:.1} | {:.2} | {:.6e} | {:.6e} | {:.3e} | {} |",
                        p.spacing,
                        p.tolerance,
                        p.particles,
                        p.steps,
                        p.wall_s,
                        ms,
                        p.value,
                        p.reference,
                        p.error(),
                        order_s
                    );
                }
            }
            let _ = writeln!(
                csv,
                "{},{},{:e},{},{},{:.3},{:.4},{:.9e},{:.9e},{:.6e},{},{}",
                case.name(),
                p.spacing,
                p.tolerance,
                p.particles,
                p.steps,
                p.wall_s,
                ms,
                p.value,
                p.reference,
                p.error(),
                order.map_or(String::new(), |o| format!("{o:.4}")),
                p.failure
                    .as_deref()
                    .unwrap_or("")
                    .replace([',', '\n', '"'], " ")
            );
        }
    }
    print!("{table}");
    if case == Case::DamBreak {
        println!(
            "(the finest run is its own reference: its error is 0 and it has no place on the log plots)"
        );
    }
    output::write_atomic(&out.join("sweep.csv"), csv.as_bytes())?;
    output::write_atomic(&out.join("sweep.md"), table.as_bytes())?;

    let labels: Vec<String> = args
        .tolerances
        .iter()
        .map(|t| format!("solver tolerance {t:e}"))
        .collect();
    for (file, x_label, x) in [
        (
            "sweep_error_time.png",
            "wall time (s)",
            (|p: &Point| p.wall_s) as fn(&Point) -> f64,
        ),
        (
            "sweep_error_particles.png",
            "particles",
            (|p: &Point| p.particles as f64) as fn(&Point) -> f64,
        ),
    ] {
        let series: Vec<Series<'_>> = args
            .tolerances
            .iter()
            .zip(&labels)
            .map(|(&tol, label)| Series {
                label,
                points: points
                    .iter()
                    .filter(|p| p.tolerance == tol && p.failure.is_none() && p.error() > 0.0)
                    .map(|p| (x(p), p.error()))
                    .collect(),
            })
            .collect();
        plot::lines(
            &out.join(file),
            &format!("{}: {} against cost", case.name(), case.error_name()),
            x_label,
            &format!("{} (relative)", case.error_name()),
            Scale::LogLog,
            &series,
        )?;
    }
    println!(
        "written: {} (sweep.csv, sweep.md, sweep_error_time.png, sweep_error_particles.png)",
        out.display()
    );
    if points.iter().any(|p| p.failure.is_some()) {
        return Err(Failure::run(
            "at least one run of the sweep failed (see the table)",
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_second_peak_is_a_running_mean_in_its_window() {
        // 1 ms samples: a 5 kPa plateau 1.40–1.50 s, a one-sample 100 kPa spike at 1.60 s,
        // and a 9 kPa load at 1.0 s outside the window.
        let p1: Vec<(f64, f64)> = (0..2000)
            .map(|k| {
                let t = k as f64 * 1e-3;
                let v = if (1.4..1.5).contains(&t) {
                    5000.0
                } else if (t - 1.6).abs() < 1e-9 {
                    100_000.0
                } else if (0.9..1.1).contains(&t) {
                    9000.0
                } else {
                    0.0
                };
                (t, v)
            })
            .collect();
        let peak = super::second_peak(&p1);
        // The spike spreads over the 21 samples of its window: 100 kPa / 21 = 4.76 kPa.
        assert!((peak - 5000.0).abs() < 1e-6, "{peak}");
    }
}
