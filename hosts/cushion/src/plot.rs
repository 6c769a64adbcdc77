//! PNG plots with plotters, on a bundled font (no system font libraries needed).

use std::path::Path;
use std::sync::Once;

use plotters::prelude::*;

use crate::Failure;
use crate::output;

static FONT: Once = Once::new();

fn register_font() {
    FONT.call_once(|| {
        // DejaVu Sans, bundled (licence in assets/DejaVuSans.LICENSE).
        let bytes: &'static [u8] = include_bytes!("../assets/DejaVuSans.ttf");
        // A bundled, known-good font: failure here is a build defect, not user input.
        plotters::style::register_font("sans-serif", FontStyle::Normal, bytes)
            .map_err(|_| "bundled font rejected")
            .expect("bundled font is valid");
    });
}

/// An axis label without floating-point noise (0.035, not 0.035000000000000003).
fn tick(x: f64) -> String {
    let s = format!("{:.6}", x);
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s.is_empty() || s == "-" {
        "0".into()
    } else {
        s.to_string()
    }
}

/// One named series of (x, y) points.
pub struct Series<'a> {
    /// Legend label.
    pub label: &'a str,
    /// Points.
    pub points: Vec<(f64, f64)>,
}

/// Axis scaling.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    /// Linear axes.
    Linear,
    /// Logarithmic x and y.
    LogLog,
}

/// A line plot with markers of several series, written atomically to `path` (PNG).
pub fn lines(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    scale: Scale,
    series: &[Series<'_>],
) -> Result<(), Failure> {
    register_font();
    let tmp = output::temporary(path);
    draw(&tmp, title, x_label, y_label, scale, series, true)
        .map_err(|e| Failure::run(format!("cannot draw {}: {e}", path.display())))?;
    output::commit(path)
}

/// A line plot without markers (long time series), linear axes, written atomically (PNG).
pub fn lines_only(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series<'_>],
) -> Result<(), Failure> {
    register_font();
    let tmp = output::temporary(path);
    draw(&tmp, title, x_label, y_label, Scale::Linear, series, false)
        .map_err(|e| Failure::run(format!("cannot draw {}: {e}", path.display())))?;
    output::commit(path)
}

fn draw(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    scale: Scale,
    series: &[Series<'_>],
    markers: bool,
) -> Result<(), Box<dyn std::error::Error>> {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for p in series
        .iter()
        .flat_map(|s| &s.points)
        .filter(|p| p.0.is_finite() && p.1.is_finite())
    {
        x0 = x0.min(p.0);
        x1 = x1.max(p.0);
        y0 = y0.min(p.1);
        y1 = y1.max(p.1);
    }
    if x0 > x1 {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    let root = BitMapBackend::new(path, (1000, 650)).into_drawing_area();
    root.fill(&WHITE)?;
    let colours = [
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
        RGBColor(148, 103, 189),
    ];
    let caption = (title, ("sans-serif", 26));
    macro_rules! body {
        ($chart:expr) => {{
            let mut chart = $chart;
            chart
                .configure_mesh()
                .x_desc(x_label)
                .y_desc(y_label)
                .label_style(("sans-serif", 16))
                .x_label_formatter(&|x| tick(*x))
                .draw()?;
            for (k, s) in series.iter().enumerate() {
                let c = colours[k % colours.len()];
                chart
                    .draw_series(LineSeries::new(s.points.iter().copied(), c.stroke_width(2)))?
                    .label(s.label)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                    });
                if markers {
                    chart.draw_series(s.points.iter().map(|&p| Circle::new(p, 3, c.filled())))?;
                }
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperLeft)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 16))
                .draw()?;
        }};
    }
    match scale {
        Scale::Linear => {
            let pad = 0.05 * (y1 - y0).max(1e-12);
            body!(
                ChartBuilder::on(&root)
                    .caption(caption.0, caption.1)
                    .margin(15)
                    .x_label_area_size(45)
                    .y_label_area_size(70)
                    .build_cartesian_2d(x0..x1, (y0 - pad).min(0.0)..y1 + pad)?
            )
        }
        Scale::LogLog => body!(
            ChartBuilder::on(&root)
                .caption(caption.0, caption.1)
                .margin(15)
                .x_label_area_size(45)
                .y_label_area_size(80)
                .build_cartesian_2d(
                    (x0 / 1.3..x1 * 1.3).log_scale(),
                    (y0 / 1.5..y1 * 1.5).log_scale()
                )?
        ),
    }
    root.present()?;
    Ok(())
}

/// Particles at one instant: positions (2D), or (x, pressure) in 1D.
pub struct Snapshot<'a> {
    /// Title.
    pub title: &'a str,
    /// Particle positions (m); in 1D only `x` is used.
    pub position: &'a [[f64; 2]],
    /// Phase index per particle.
    pub phase: &'a [u8],
    /// Gauge pressure per particle (Pa).
    pub pressure: &'a [f64],
    /// Plot extent (m): lower and upper corner.
    pub extent: ([f64; 2], [f64; 2]),
    /// 1D: plot pressure against x instead of the plane.
    pub one_dimensional: bool,
    /// Draw the pressure panel (2D).
    pub with_pressure: bool,
    /// Wall segments to draw (2D, m).
    pub walls: &'a [([f64; 2], [f64; 2])],
}

const PHASE_COLOURS: [RGBColor; 4] = [
    RGBColor(31, 119, 180),
    RGBColor(230, 150, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
];

/// A sequential colour for `f` in [0, 1]: dark blue → teal → yellow → red.
fn sequential(f: f64) -> RGBColor {
    const STOPS: [(f64, f64, f64); 4] = [
        (40.0, 40.0, 140.0),
        (30.0, 160.0, 150.0),
        (240.0, 220.0, 50.0),
        (200.0, 30.0, 30.0),
    ];
    let x = f.clamp(0.0, 1.0) * 3.0;
    let k = (x as usize).min(2);
    let t = x - k as f64;
    let (a, b) = (STOPS[k], STOPS[k + 1]);
    let lerp = |u: f64, v: f64| (u + (v - u) * t).round() as u8;
    RGBColor(lerp(a.0, b.0), lerp(a.1, b.1), lerp(a.2, b.2))
}

/// Draw a particle snapshot (PNG), written atomically.
pub fn snapshot(path: &Path, s: &Snapshot<'_>) -> Result<(), Failure> {
    register_font();
    let tmp = output::temporary(path);
    draw_snapshot(&tmp, s)
        .map_err(|e| Failure::run(format!("cannot draw {}: {e}", path.display())))?;
    output::commit(path)
}

fn draw_snapshot(path: &Path, s: &Snapshot<'_>) -> Result<(), Box<dyn std::error::Error>> {
    let (lo, hi) = s.extent;
    // The colour range: the 1st to 99th percentile, so that one spike does not wash it out.
    let mut sorted: Vec<f64> = s
        .pressure
        .iter()
        .copied()
        .filter(|p| p.is_finite())
        .collect();
    sorted.sort_by(f64::total_cmp);
    let quantile = |q: f64| {
        sorted
            .get(((sorted.len().max(1) - 1) as f64 * q).round() as usize)
            .copied()
            .unwrap_or(0.0)
    };
    let (p0, p1) = if s.one_dimensional {
        (quantile(0.0), quantile(1.0))
    } else {
        (quantile(0.01), quantile(0.99))
    };
    let (p0, p1) = if p0 < p1 {
        (p0, p1)
    } else {
        (p0 - 1.0, p0 + 1.0)
    };
    if s.one_dimensional {
        let root = BitMapBackend::new(path, (1100, 600)).into_drawing_area();
        root.fill(&WHITE)?;
        let pad = 0.05 * (p1 - p0);
        let mut chart = ChartBuilder::on(&root)
            .caption(s.title, ("sans-serif", 24))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(80)
            .build_cartesian_2d(lo[0]..hi[0], (p0 - pad)..(p1 + pad))?;
        chart
            .configure_mesh()
            .x_desc("x (m)")
            .y_desc("gauge pressure (Pa)")
            .label_style(("sans-serif", 16))
            .draw()?;
        chart.draw_series(s.position.iter().zip(s.phase).zip(s.pressure).map(
            |((x, &ph), &p)| Circle::new((x[0], p), 2, PHASE_COLOURS[ph as usize % 4].filled()),
        ))?;
        root.present()?;
        return Ok(());
    }
    let (w, h) = (hi[0] - lo[0], hi[1] - lo[1]);
    let panels = if s.with_pressure { 2 } else { 1 };
    let panel_w = 700u32;
    let panel_h = ((f64::from(panel_w) - 90.0) * h / w).clamp(150.0, 900.0) as u32 + 90;
    let root = BitMapBackend::new(path, (panel_w * panels, panel_h)).into_drawing_area();
    root.fill(&WHITE)?;
    let areas = if panels == 2 {
        root.split_evenly((1, 2))
    } else {
        vec![root.clone()]
    };
    let radius = ((f64::from(panel_w) - 90.0) / w * 0.5 * spacing_guess(s.position, w, h))
        .clamp(1.0, 6.0) as i32;
    for (k, area) in areas.iter().enumerate() {
        let by_pressure = k == 1;
        let caption = if by_pressure {
            format!(
                "gauge pressure {:.0} … {:.0} Pa (blue → yellow → red)",
                p0, p1
            )
        } else {
            s.title.to_string()
        };
        let mut chart = ChartBuilder::on(area)
            .caption(caption, ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(50)
            .build_cartesian_2d(lo[0]..hi[0], lo[1]..hi[1])?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x (m)")
            .y_desc("y (m)")
            .label_style(("sans-serif", 14))
            .draw()?;
        chart.draw_series(s.position.iter().enumerate().map(|(i, x)| {
            let c = if by_pressure {
                sequential((s.pressure[i] - p0) / (p1 - p0))
            } else {
                PHASE_COLOURS[s.phase[i] as usize % 4]
            };
            Circle::new((x[0], x[1]), radius, c.filled())
        }))?;
        for (a, b) in s.walls {
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(a[0], a[1]), (b[0], b[1])],
                BLACK.stroke_width(2),
            )))?;
        }
    }
    root.present()?;
    Ok(())
}

/// A rough particle spacing: the side of the area per particle.
fn spacing_guess(position: &[[f64; 2]], w: f64, h: f64) -> f64 {
    (w * h / position.len().max(1) as f64).sqrt() * 0.7
}
