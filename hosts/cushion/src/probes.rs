//! Probe values, read from the particles after a step (measurement only, no physics).

use cushion_kernel::Vector;
use cushion_kernel::gfd::GfdOperator;
use cushion_kernel::particles::Particles;

use crate::build::vector;
use crate::scene::{Probe, Scene};

/// A probe resolved against the scene (phase names to indices, defaults filled in).
#[derive(Clone, Debug)]
pub enum Resolved<const D: usize> {
    /// Point pressure.
    Pressure {
        /// The point.
        point: Vector<D>,
        /// Averaging radius.
        radius: f64,
    },
    /// Mean gauge pressure of a phase inside a box.
    Pocket {
        /// Phase index.
        phase: u8,
        /// Lower corner.
        min: Vector<D>,
        /// Upper corner.
        max: Vector<D>,
    },
    /// Mean absolute pressure of a phase.
    Mean {
        /// Phase index.
        phase: u8,
    },
    /// Largest x of a phase plus L0/2.
    Front {
        /// Phase index.
        phase: u8,
    },
    /// Height of a phase at x.
    Elevation {
        /// Phase index.
        phase: u8,
        /// Where.
        x: f64,
    },
}

/// Resolve every probe of a validated scene.
pub fn resolve<const D: usize>(scene: &Scene) -> Vec<Resolved<D>> {
    let phase = |name: &str| scene.phase_index(name).unwrap_or(0) as u8;
    scene
        .probes
        .iter()
        .map(|p| match p {
            Probe::Pressure { point, radius, .. } => Resolved::Pressure {
                point: vector::<D>(point),
                radius: radius.unwrap_or(2.1 * scene.spacing),
            },
            Probe::PocketPressure {
                phase: ph,
                min,
                max,
                ..
            } => Resolved::Pocket {
                phase: phase(ph),
                min: vector::<D>(min),
                max: vector::<D>(max),
            },
            Probe::MeanPressure { phase: ph, .. } => Resolved::Mean { phase: phase(ph) },
            Probe::Front { phase: ph, .. } => Resolved::Front { phase: phase(ph) },
            Probe::SurfaceElevation { phase: ph, x, .. } => Resolved::Elevation {
                phase: phase(ph),
                x: *x,
            },
        })
        .collect()
}

/// The probe's value now (SI: Pa or m).
pub fn read<const D: usize>(
    probe: &Resolved<D>,
    parts: &Particles<'_, D>,
    gfd: &GfdOperator<'_, D>,
    l0: f64,
    p_atm: f64,
) -> f64 {
    let x = parts.position();
    let ph = parts.phase();
    match probe {
        Resolved::Pressure { point, radius } => {
            let p = parts.pressure_all();
            let (mut sum, mut wsum) = (0.0, 0.0);
            for (i, r) in x.iter().enumerate() {
                let w = cushion_kernel::weight::mps((point - r).norm(), *radius);
                if w > 0.0 {
                    let g = gfd.gradient(i, p);
                    sum += w * (p[i] + g.dot(&(point - r)));
                    wsum += w;
                }
            }
            if wsum > 0.0 { sum / wsum } else { 0.0 }
        }
        Resolved::Pocket { phase, min, max } => {
            let (mut sum, mut n) = (0.0, 0usize);
            for (i, r) in x.iter().enumerate() {
                if ph[i].0 == *phase && (0..D).all(|a| r[a] >= min[a] && r[a] <= max[a]) {
                    sum += parts.pressure()[i];
                    n += 1;
                }
            }
            if n > 0 { sum / n as f64 } else { 0.0 }
        }
        Resolved::Mean { phase } => {
            let (mut sum, mut n) = (0.0, 0usize);
            for (i, &q) in ph.iter().enumerate() {
                if q.0 == *phase {
                    sum += parts.pressure()[i];
                    n += 1;
                }
            }
            p_atm + if n > 0 { sum / n as f64 } else { 0.0 }
        }
        Resolved::Front { phase } => x
            .iter()
            .zip(ph)
            .filter(|(_, q)| q.0 == *phase)
            .map(|(r, _)| r[0] + 0.5 * l0)
            .fold(f64::NAN, f64::max),
        Resolved::Elevation { phase, x: at } => {
            let h = x
                .iter()
                .zip(ph)
                .filter(|(r, q)| q.0 == *phase && (r[0] - at).abs() <= l0)
                .map(|(r, _)| r[D - 1] + 0.5 * l0)
                .fold(f64::NAN, f64::max);
            if h.is_nan() { 0.0 } else { h }
        }
    }
}
