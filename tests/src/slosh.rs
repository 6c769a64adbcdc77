//! The shake-table tank in its two formulations (method notes §5): the walls moved by the table
//! motion in the lab frame, or fixed walls with the body force `g − ẍ_t(t)` in the tank frame.
//! The same flow: the wall pressures must agree.

use std::time::Instant;

use cushion_boundaries::{ArcFreeSurface, MirrorWalls, Slip, TankFrame, WallMotion};
use cushion_kernel::linsolve::{Preconditioner, SolverSettings};
use cushion_kernel::settings::{Effects, StepSettings};
use cushion_kernel::step::{Capacity, Simulation, StepError};
use cushion_kernel::{Aabb, Vector};

use crate::probe::PressureProbe;
use crate::tank::{G, RunStats, WallClock, water_block};

/// Which frame the tank is solved in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Frame {
    /// Lab frame: every wall moves by the table motion.
    Lab,
    /// Tank frame: walls fixed, body force `−ẍ_t ê_x`.
    Tank,
}

/// A rectangular open tank on a shake table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShakeSettings {
    /// Tank width (m).
    pub width: f64,
    /// Tank wall height (m).
    pub height: f64,
    /// Water depth (m).
    pub depth: f64,
    /// Spacing L0 (m).
    pub spacing: f64,
    /// Simulated time (s).
    pub end_time: f64,
    /// Largest Δt (s).
    pub max_dt: f64,
    /// Table motion along x.
    pub motion: WallMotion,
    /// Probe height on the right wall (m).
    pub probe_height: f64,
}

impl Default for ShakeSettings {
    /// The left tank of the paper's §5.4 experiment on its own (1.0 m, 0.17 m of water), driven
    /// at its resonance by the paper's ramped law, but gently (A₀ = 5 mm) and with the ramp
    /// ending after one period, where `sin ωt_r = 0` and the law's velocity does not jump (a
    /// jump is an impulse the tank frame cannot represent).
    fn default() -> Self {
        Self {
            width: 1.0,
            height: 0.5,
            depth: 0.17,
            spacing: 0.02,
            end_time: 2.0,
            max_dt: 1e-3,
            motion: WallMotion::RampedSinusoid {
                amplitude: 0.005,
                omega: 3.6807,
                ramp: 2.0 * core::f64::consts::PI / 3.6807,
            },
            probe_height: 0.03,
        }
    }
}

/// One shake-table run.
#[derive(Clone, Debug, PartialEq)]
pub struct ShakeRun {
    /// Particles.
    pub particles: usize,
    /// Right-wall probe history (s, Pa), the probe moving with the tank.
    pub pressure: Vec<(f64, f64)>,
    /// Particles found outside the tank (in its frame) at any step end.
    pub escaped: usize,
    /// Run statistics.
    pub stats: RunStats,
}

/// Run the shaken tank in `frame`.
pub fn shake_table(s: &ShakeSettings, frame: Frame) -> Result<ShakeRun, StepError> {
    let l0 = s.spacing;
    let water = water_block(0.0, 0.0, s.width, s.depth, l0);
    let n = water.len();
    let mut settings = StepSettings::water(l0, Vector::<2>::new(0.0, -G), s.max_dt);
    settings.effects =
        settings.effects | Effects::SHIFTING | Effects::NO_TENSION | Effects::COLLISION;
    let tank_frame = TankFrame::new(Vector::<2>::new(1.0, 0.0), s.motion);
    if frame == Frame::Tank {
        settings.effects = settings.effects | Effects::BODY_FORCE;
    }
    let reach = match s.motion {
        WallMotion::RampedSinusoid { amplitude, .. } | WallMotion::Sinusoid { amplitude, .. } => {
            amplitude.abs()
        }
        _ => 0.5,
    };
    let pad = 0.1 + reach;
    let domain = Aabb::new(
        Vector::<2>::new(-pad, -0.1),
        Vector::<2>::new(s.width + pad, s.height + 0.1),
    );
    let mut sim = Simulation::boxed(
        settings,
        water,
        domain,
        Capacity {
            fluid: n,
            ghosts: 2 * n,
            max_neighbours: 64,
        },
        SolverSettings::default(),
        Preconditioner::Ilu0,
    )?;
    let mut walls = MirrorWalls::open_tank(
        Vector::<2>::zeros(),
        Vector::<2>::new(s.width, s.height),
        Slip::NoSlip,
    )
    .map_err(StepError::Plugin)?
    .with_guard(0.5);
    if frame == Frame::Lab {
        for k in 0..walls.len() {
            walls
                .set_motion(k, Vector::<2>::new(1.0, 0.0), s.motion)
                .map_err(StepError::Plugin)?;
        }
    }
    let rest = Vector::<2>::new(s.width, s.probe_height);
    let probe = PressureProbe::new("right wall", rest, 2.1 * l0);
    let frame_plugin = (frame == Frame::Tank).then_some(tank_frame);
    let mut plugins = (walls, ArcFreeSurface::default(), probe, frame_plugin);
    let mut stats = RunStats::default();
    let mut escaped = 0;
    let start = Instant::now();
    let mut clock = WallClock::default();
    while sim.time() < s.end_time - 1e-12 {
        // The probe moves with the tank: where the wall is at the end of the step. (The step's
        // Δt is not known before the step; with the Courant rule it is at most `max_dt`, and
        // the probe averages over 2.1 L0, so the start-of-step position plus `max_dt` is used.)
        if frame == Frame::Lab {
            plugins.2.point = rest + tank_frame.displacement(sim.time() + s.max_dt);
        }
        let r = sim.step_timed(&mut plugins, &mut clock)?;
        stats.add(&r);
        let shift = match frame {
            Frame::Lab => tank_frame.displacement(sim.time())[0],
            Frame::Tank => 0.0,
        };
        escaped += sim
            .particles()
            .position()
            .iter()
            .filter(|p| p[0] - shift < 0.0 || p[0] - shift > s.width || p[1] < 0.0)
            .count();
    }
    stats.wall_seconds = start.elapsed().as_secs_f64();
    Ok(ShakeRun {
        particles: n,
        pressure: std::mem::take(&mut plugins.2.history),
        escaped,
        stats,
    })
}

/// The two formulations compared at the wall probe.
#[derive(Clone, Debug, PartialEq)]
pub struct ShakeComparison {
    /// Lab-frame run.
    pub lab: ShakeRun,
    /// Tank-frame run.
    pub tank: ShakeRun,
    /// Largest |p| of the tank-frame run's 0.05 s window means (Pa).
    pub peak: f64,
    /// Swing (max − min) of the tank-frame run's window means (Pa): the dynamic part.
    pub swing: f64,
    /// Largest difference of the two runs' 0.05 s window means (Pa).
    pub max_difference: f64,
    /// Largest |p_lab − p_tank| step by step, unsmoothed (Pa): one-step spikes of particles
    /// passing the probe included.
    pub max_raw_difference: f64,
    /// RMS of the step-by-step p_lab − p_tank (Pa).
    pub rms_difference: f64,
}

impl ShakeComparison {
    /// The comparison in a few lines: each run's particles, steps, cost and escapes, then the
    /// window-mean difference against the peak and the step-by-step one.
    pub fn report(&self) -> String {
        let mut s = String::new();
        for (name, r) in [("lab", &self.lab), ("tank", &self.tank)] {
            s.push_str(&format!(
                "{name} frame: {} particles, {} steps, {:.2} ms/step, escaped {}\n",
                r.particles,
                r.stats.steps,
                r.stats.ms_per_step(),
                r.escaped
            ));
        }
        s.push_str(&format!(
            "0.05 s means: peak {:.1} Pa, swing {:.1} Pa, largest difference {:.1} Pa = {:.2} % of the peak ({:.1} % of the swing); step by step: largest {:.1} Pa, RMS {:.1} Pa",
            self.peak,
            self.swing,
            self.max_difference,
            100.0 * self.max_difference / self.peak,
            100.0 * self.max_difference / self.swing,
            self.max_raw_difference,
            self.rms_difference
        ));
        s
    }
}

/// Means of `h` over consecutive windows of `window` s: (window start, mean).
fn window_means(h: &[(f64, f64)], window: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut k = 0;
    while k < h.len() {
        let t0 = h[k].0;
        let chunk: Vec<f64> = h[k..]
            .iter()
            .take_while(|x| x.0 < t0 + window - 1e-12)
            .map(|x| x.1)
            .collect();
        out.push((t0, chunk.iter().sum::<f64>() / chunk.len() as f64));
        k += chunk.len();
    }
    out
}

/// Run both formulations; with the Courant rule their steps may differ, so the lab history is
/// interpolated to the tank run's times before comparing.
pub fn compare_frames(s: &ShakeSettings) -> Result<ShakeComparison, StepError> {
    let lab = shake_table(s, Frame::Lab)?;
    let tank = shake_table(s, Frame::Tank)?;
    let at = |h: &[(f64, f64)], t: f64| {
        let k = h.partition_point(|x| x.0 < t).clamp(1, h.len() - 1);
        let ((t0, p0), (t1, p1)) = (h[k - 1], h[k]);
        p0 + (p1 - p0) * ((t - t0) / (t1 - t0)).clamp(0.0, 1.0)
    };
    let lab_on_tank: Vec<(f64, f64)> = tank
        .pressure
        .iter()
        .map(|&(t, _)| (t, at(&lab.pressure, t)))
        .collect();
    let raw: Vec<f64> = lab_on_tank
        .iter()
        .zip(&tank.pressure)
        .map(|(a, b)| a.1 - b.1)
        .collect();
    let max_raw_difference = raw.iter().map(|d| d.abs()).fold(0.0, f64::max);
    let rms_difference = (raw.iter().map(|d| d * d).sum::<f64>() / raw.len().max(1) as f64).sqrt();
    let (ml, mt) = (
        window_means(&lab_on_tank, 0.05),
        window_means(&tank.pressure, 0.05),
    );
    let peak = mt.iter().map(|x| x.1.abs()).fold(0.0, f64::max);
    let lo = mt.iter().map(|x| x.1).fold(f64::INFINITY, f64::min);
    let hi = mt.iter().map(|x| x.1).fold(f64::NEG_INFINITY, f64::max);
    let max_difference = ml
        .iter()
        .zip(&mt)
        .map(|(a, b)| (a.1 - b.1).abs())
        .fold(0.0, f64::max);
    Ok(ShakeComparison {
        lab,
        tank,
        peak,
        swing: hi - lo,
        max_difference,
        max_raw_difference,
        rms_difference,
    })
}
