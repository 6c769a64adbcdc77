//! `cushion compare RUN… --probe NAME`: one probe's history from several runs on one plot
//! (1P against 2P, resolutions, schemes), with each run's peak in a window and each later
//! run's RMS difference from the first (a convergence study lists the finest run first).

use std::path::{Path, PathBuf};

use crate::plot::{self, Series};
use crate::{Failure, output};

/// Arguments of `compare`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output folders of finished (or failed) runs, each with its `probes.csv`.
    #[arg(required = true, num_args = 1..)]
    runs: Vec<PathBuf>,
    /// The probe (column name without its unit, e.g. `P1`).
    #[arg(long)]
    probe: String,
    /// Plot from this time (s).
    #[arg(long)]
    from: Option<f64>,
    /// Plot up to this time (s).
    #[arg(long)]
    to: Option<f64>,
    /// Plot (and report the peak of) the trailing running mean over this many seconds
    /// instead of the raw samples, e.g. `0.02`: one-step impact spikes hide the pressure
    /// history a reader wants to compare.
    #[arg(long)]
    mean: Option<f64>,
    /// Report each run's strongest oscillation with a frequency in this band (Hz), e.g.
    /// `--band 3,100`: the probe's samples in the window, less their straight-line fit,
    /// against sinusoids of frequencies 1/(20 T) apart over the window's length T.
    #[arg(long, value_delimiter = ',', value_name = "LO,HI")]
    band: Option<Vec<f64>>,
    /// The PNG to write (default `compare_<probe>.png` in the current folder).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// One run's column: (label, unit, (t, value) rows).
type Column = (String, String, Vec<(f64, f64)>);

/// A probe's history from a run's `probes.csv`: the probe's unit (from its column's name,
/// `probe (unit)`) and its (t, value) rows.
pub fn history(run: &Path, probe: &str) -> Result<(String, Vec<(f64, f64)>), Failure> {
    let file = run.join("probes.csv");
    let mut reader = csv::Reader::from_path(&file)
        .map_err(|e| Failure::input(format!("cannot read {}: {e}", file.display())))?;
    let headers = reader
        .headers()
        .map_err(|e| Failure::input(format!("{}: {e}", file.display())))?
        .clone();
    let (k, unit) = headers
        .iter()
        .enumerate()
        .find_map(|(k, h)| {
            let (name, unit) = h.rsplit_once(" (")?;
            (name == probe).then(|| (k, unit.trim_end_matches(')').to_string()))
        })
        .ok_or_else(|| {
            Failure::input(format!(
                "{} has no probe `{probe}` (columns: {})",
                file.display(),
                headers.iter().skip(1).collect::<Vec<_>>().join(", ")
            ))
        })?;
    let mut rows = Vec::new();
    for (line, record) in reader.records().enumerate() {
        let record = record
            .map_err(|e| Failure::input(format!("{} line {}: {e}", file.display(), line + 2)))?;
        let num = |j: usize| record.get(j).and_then(|v| v.parse::<f64>().ok());
        match (num(0), num(k)) {
            (Some(t), Some(v)) => rows.push((t, v)),
            _ => {
                return Err(Failure::input(format!(
                    "{} line {}: not a number",
                    file.display(),
                    line + 2
                )));
            }
        }
    }
    Ok((unit, rows))
}

fn column(run: &Path, probe: &str) -> Result<Column, Failure> {
    let (unit, rows) = history(run, probe)?;
    let mut label = run
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| run.display().to_string());
    // The run's scene and spacing, where its summary says.
    if let Some(v) = std::fs::read_to_string(run.join("summary.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
    {
        label = format!(
            "{label}: {} L0 = {} m{}",
            v["scene"].as_str().unwrap_or("?"),
            v["spacing_m"].as_f64().unwrap_or(f64::NAN),
            if v["status"] == "completed" {
                String::new()
            } else {
                format!(" ({})", v["status"].as_str().unwrap_or("?"))
            }
        );
    }
    Ok((label, unit, rows))
}

/// One run's difference from the reference run over the span both cover.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Difference {
    /// The span compared (s): the window, cut to both runs' samples.
    pub from: f64,
    /// See `from`.
    pub to: f64,
    /// The reference's samples in the span, where the run is interpolated.
    pub samples: usize,
    /// √(mean (run − reference)²) over those samples, in the probe's unit.
    pub rms: f64,
    /// √(mean (reference − reference at `from`)²): the reference's RMS swing from its start,
    /// the scale the difference is judged against (a pressure's hydrostatic part drops out).
    pub swing: f64,
}

/// The run's RMS difference from the reference at the reference's sample times within
/// `[from, to]` and both runs' spans, the run linearly interpolated between its samples (runs
/// at different resolutions take different steps). `None` where the spans do not overlap.
/// Both row lists are in increasing time.
pub fn difference(
    reference: &[(f64, f64)],
    run: &[(f64, f64)],
    from: f64,
    to: f64,
) -> Option<Difference> {
    let (first, last) = (run.first()?.0, run.last()?.0);
    let lo = from.max(first).max(reference.first()?.0);
    let hi = to.min(last).min(reference.last()?.0);
    let span: Vec<(f64, f64)> = reference
        .iter()
        .copied()
        .filter(|(t, _)| (lo..=hi).contains(t))
        .collect();
    let start = span.first()?.1;
    let (mut k, mut sum, mut swing) = (0, 0.0, 0.0);
    for &(t, r) in &span {
        while k + 1 < run.len() && run[k + 1].0 < t {
            k += 1;
        }
        let v = match run.get(k + 1) {
            // (t ≥ run[k].0 here: the span starts at or after the run's first sample.)
            Some(&(t1, v1)) if t1 > run[k].0 => {
                let (t0, v0) = run[k];
                v0 + (v1 - v0) * (t - t0) / (t1 - t0)
            }
            _ => run[k].1,
        };
        sum += (v - r) * (v - r);
        swing += (r - start) * (r - start);
    }
    let n = span.len() as f64;
    Some(Difference {
        from: span[0].0,
        to: span[span.len() - 1].0,
        samples: span.len(),
        rms: (sum / n).sqrt(),
        swing: (swing / n).sqrt(),
    })
}

/// A run's strongest oscillation in a frequency band.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Oscillation {
    /// Frequency (Hz).
    pub frequency: f64,
    /// Amplitude of the sinusoid of that frequency fitted to the samples, in the probe's unit.
    pub amplitude: f64,
    /// The window's length T (s): frequencies closer than 1/T are not told apart.
    pub length: f64,
}

/// The strongest oscillation of the rows in `[from, to]` with a frequency in `[lo, hi]` Hz.
/// The samples, less their least-squares straight line (the slow sloshing under a vibration),
/// are each weighted by half the time to their neighbours (runs take uneven steps), and
/// `A(f) = 2 |Σ w_k x_k e^(−2πi f t_k)| / T` is scanned at frequencies 1/(20 T) apart; for a
/// sinusoid of amplitude a and a whole number of periods in the window, `A = a`. `None` with
/// fewer than 4 samples in the window.
pub fn oscillation(
    rows: &[(f64, f64)],
    from: f64,
    to: f64,
    lo: f64,
    hi: f64,
) -> Option<Oscillation> {
    let window: Vec<(f64, f64)> = rows
        .iter()
        .copied()
        .filter(|(t, _)| (from..=to).contains(t))
        .collect();
    if window.len() < 4 {
        return None;
    }
    let n = window.len();
    let length = window[n - 1].0 - window[0].0;
    if length <= 0.0 {
        return None;
    }
    // Trapezoid weights and the weighted straight-line fit.
    let weights: Vec<f64> = (0..n)
        .map(|k| {
            let before = if k > 0 {
                window[k].0 - window[k - 1].0
            } else {
                0.0
            };
            let after = if k + 1 < n {
                window[k + 1].0 - window[k].0
            } else {
                0.0
            };
            0.5 * (before + after)
        })
        .collect();
    let (mut sw, mut st, mut sv, mut stt, mut stv) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (&w, &(t, v)) in weights.iter().zip(&window) {
        sw += w;
        st += w * t;
        sv += w * v;
        stt += w * t * t;
        stv += w * t * v;
    }
    let slope = (sw * stv - st * sv) / (sw * stt - st * st);
    let intercept = (sv - slope * st) / sw;
    // The weighted samples less the line, and their times from the window's start.
    let detrended: Vec<(f64, f64)> = weights
        .iter()
        .zip(&window)
        .map(|(&w, &(t, v))| (t - window[0].0, w * (v - intercept - slope * t)))
        .collect();
    let step = 1.0 / (20.0 * length);
    let mut best: Option<Oscillation> = None;
    let mut f = lo.max(step);
    while f <= hi {
        let (mut re, mut im) = (0.0, 0.0);
        for &(t, x) in &detrended {
            let phase = 2.0 * std::f64::consts::PI * f * t;
            re += x * phase.cos();
            im -= x * phase.sin();
        }
        let amplitude = 2.0 * re.hypot(im) / length;
        if best.is_none_or(|b| amplitude > b.amplitude) {
            best = Some(Oscillation {
                frequency: f,
                amplitude,
                length,
            });
        }
        f += step;
    }
    best
}

/// Plot the probe of every run; print each run's largest value and its time in the window,
/// and each later run's RMS difference from the first.
pub fn run(args: &Args) -> Result<(), Failure> {
    if let Some(w) = args.mean
        && !(w.is_finite() && w > 0.0)
    {
        return Err(Failure::input(format!(
            "--mean {w}: the window must be a positive time in seconds"
        )));
    }
    let band = match &args.band {
        None => None,
        Some(band) => {
            let &[lo, hi] = band.as_slice() else {
                return Err(Failure::input(format!(
                    "--band {}: the band must be two frequencies in Hz, LO,HI",
                    band.iter()
                        .map(f64::to_string)
                        .collect::<Vec<_>>()
                        .join(",")
                )));
            };
            if !(lo.is_finite() && hi.is_finite() && 0.0 <= lo && lo < hi) {
                return Err(Failure::input(format!(
                    "--band {lo},{hi}: the band must be two frequencies in Hz, 0 ≤ LO < HI"
                )));
            }
            Some((lo, hi))
        }
    };
    let mut columns = Vec::new();
    for r in &args.runs {
        let (label, unit, rows) = column(r, &args.probe)?;
        let rows = match args.mean {
            Some(w) => crate::sweep::running_mean(&rows, w),
            None => rows,
        };
        columns.push((label, unit, rows));
    }
    let what = match args.mean {
        Some(w) => format!("{} ({w} s running mean)", args.probe),
        None => args.probe.clone(),
    };
    let (from, to) = (
        args.from.unwrap_or(f64::NEG_INFINITY),
        args.to.unwrap_or(f64::INFINITY),
    );
    let unit = columns[0].1.clone();
    for (label, u, rows) in &columns {
        if *u != unit {
            return Err(Failure::input(format!(
                "`{}` is in {u} in {label} but in {unit} in the first run",
                args.probe
            )));
        }
        let peak = rows
            .iter()
            .filter(|(t, _)| (from..=to).contains(t))
            .max_by(|a, b| a.1.total_cmp(&b.1));
        match peak {
            Some((t, v)) => println!(
                "{label}: largest {what} {v:.6e} {unit} at t = {t:.4} s ({} samples)",
                rows.len()
            ),
            None => println!("{label}: no sample in the window"),
        }
    }
    if let Some((lo, hi)) = band {
        for (label, _, rows) in &columns {
            match oscillation(rows, from, to, lo, hi) {
                Some(o) => println!(
                    "{label}: strongest oscillation of {what} in {lo}–{hi} Hz: {:.2} Hz, \
                     amplitude {:.4e} {unit} (over {:.3} s: frequencies closer than {:.2} Hz \
                     are not told apart)",
                    o.frequency,
                    o.amplitude,
                    o.length,
                    1.0 / o.length
                ),
                None => println!("{label}: fewer than 4 samples in the window"),
            }
        }
    }
    let (reference, rest) = columns.split_first().expect("at least one run");
    for (label, _, rows) in rest {
        match difference(&reference.2, rows, from, to) {
            Some(d) => println!(
                "{label}: against the first run, {what} over {:.4}–{:.4} s ({} samples): \
                 RMS difference {:.4e} {unit}{}",
                d.from,
                d.to,
                d.samples,
                d.rms,
                if d.swing > 0.0 {
                    format!(
                        ", {:.1} % of the first run's RMS swing from its start ({:.4e} {unit})",
                        100.0 * d.rms / d.swing,
                        d.swing
                    )
                } else {
                    String::new()
                }
            ),
            None => println!("{label}: no time in common with the first run"),
        }
    }
    let series: Vec<Series<'_>> = columns
        .iter()
        .map(|(label, _, rows)| Series {
            label,
            points: rows
                .iter()
                .copied()
                .filter(|(t, _)| (from..=to).contains(t))
                .collect(),
        })
        .collect();
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("compare_{}.png", args.probe.replace(' ', "_"))));
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        output::ensure_dir(dir)?;
    }
    plot::lines_only(
        &out,
        &format!(
            "{what} in {} run{}",
            columns.len(),
            if columns.len() == 1 { "" } else { "s" }
        ),
        "t (s)",
        &format!("{} ({unit})", args.probe),
        &series,
    )?;
    println!("written: {}", out.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_difference_interpolates_the_run_at_the_references_samples() {
        // Reference v = t on a 0.01 s grid over 0–1 s; the run v = t + 0.1 on a 0.003 s grid:
        // linear interpolation is exact, so the difference is 0.1 at every sample.
        let reference: Vec<_> = (0..=100)
            .map(|k| (k as f64 * 0.01, k as f64 * 0.01))
            .collect();
        let run: Vec<_> = (0..=334)
            .map(|k| (k as f64 * 0.003, k as f64 * 0.003 + 0.1))
            .collect();
        let d = difference(&reference, &run, f64::NEG_INFINITY, f64::INFINITY).expect("overlap");
        assert_eq!((d.from, d.samples), (0.0, 101));
        assert!((d.to - 1.0).abs() < 1e-12, "{d:?}");
        assert!((d.rms - 0.1).abs() < 1e-12, "{d:?}");
        // The swing from the start: √(mean t²) over the 101 samples.
        let swing = (reference.iter().map(|(t, _)| t * t).sum::<f64>() / 101.0).sqrt();
        assert!((d.swing - swing).abs() < 1e-12, "{d:?}");
    }

    #[test]
    fn the_oscillation_finds_a_vibration_on_a_slow_ramp() {
        // 2 sin(2π 13 t) on a ramp 500 + 300 t, uneven steps near 1 ms, over 0–1 s (13 periods).
        let mut rows = Vec::new();
        let mut t = 0.0;
        let mut k = 0;
        while t <= 1.0 {
            let v = 500.0 + 300.0 * t + 2.0 * (2.0 * std::f64::consts::PI * 13.0 * t).sin();
            rows.push((t, v));
            t += if k % 3 == 0 { 1.3e-3 } else { 0.8e-3 };
            k += 1;
        }
        let o = oscillation(&rows, 0.0, 1.0, 3.0, 100.0).expect("samples");
        assert!((o.frequency - 13.0).abs() < 0.1, "{o:?}");
        assert!((o.amplitude / 2.0 - 1.0).abs() < 0.05, "{o:?}");
        // A band without it finds only leakage, far below.
        let o = oscillation(&rows, 0.0, 1.0, 30.0, 100.0).expect("samples");
        assert!(o.amplitude < 0.1, "{o:?}");
        assert_eq!(oscillation(&rows[..3], 0.0, 1.0, 3.0, 100.0), None);
    }

    #[test]
    fn the_difference_covers_only_the_time_both_runs_reached() {
        let reference: Vec<_> = (0..=100).map(|k| (k as f64 * 0.01, 1.0)).collect();
        // A run that failed at 0.5 s, 2 above the reference: compared over 0.2–0.5 s.
        let run: Vec<_> = (0..=50).map(|k| (k as f64 * 0.01, 3.0)).collect();
        let d = difference(&reference, &run, 0.2, f64::INFINITY).expect("overlap");
        assert!(
            (d.from - 0.2).abs() < 1e-12 && (d.to - 0.5).abs() < 1e-12,
            "{d:?}"
        );
        assert_eq!(d.samples, 31);
        assert_eq!((d.rms, d.swing), (2.0, 0.0));
        let late: Vec<_> = (0..=10).map(|k| (2.0 + k as f64 * 0.01, 1.0)).collect();
        assert_eq!(difference(&reference, &late, 0.0, 9.0), None);
    }
}
