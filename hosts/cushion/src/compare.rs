//! `cushion compare RUN… --probe NAME`: one probe's history from several runs on one plot
//! (1P against 2P, resolutions, schemes), with each run's peak in a window.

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
    /// The PNG to write (default `compare_<probe>.png` in the current folder).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// One run's column: (label, unit, (t, value) rows).
type Column = (String, String, Vec<(f64, f64)>);

fn column(run: &Path, probe: &str) -> Result<Column, Failure> {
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

/// Plot the probe of every run; print each run's largest value and its time in the window.
pub fn run(args: &Args) -> Result<(), Failure> {
    if let Some(w) = args.mean
        && !(w.is_finite() && w > 0.0)
    {
        return Err(Failure::input(format!(
            "--mean {w}: the window must be a positive time in seconds"
        )));
    }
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
        &format!("{what} in {} runs", columns.len()),
        "t (s)",
        &format!("{} ({unit})", args.probe),
        &series,
    )?;
    println!("written: {}", out.display());
    Ok(())
}
