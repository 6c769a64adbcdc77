//! Probe values, read from the particles after a step (measurement only, no physics).

use cushion_kernel::Vector;
use cushion_kernel::gfd::GfdOperator;
use cushion_kernel::particles::Particles;

use crate::build::vector;
use crate::scene::{Effect, EnergyQuantity, PocketQuantity, Probe, Scene};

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
    /// The largest entrapped region of a gas.
    Entrapped {
        /// Phase index.
        phase: u8,
        /// What is read.
        quantity: PocketQuantity,
        /// The gas's reference pressure p₀ (Pa, absolute) and index n.
        gas: (f64, f64),
    },
    /// Mean absolute pressure of a phase.
    Mean {
        /// Phase index.
        phase: u8,
    },
    /// Kinetic (and potential) energy of a phase.
    Energy {
        /// Phase index.
        phase: u8,
        /// Gravity (m/s²) for the potential energy; `None` for the kinetic energy alone.
        gravity: Option<Vector<D>>,
        /// The particle volume L0^d (a particle's mass is ρ₀ times it).
        volume: f64,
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
            Probe::EntrappedAir {
                phase: ph,
                quantity,
                ..
            } => Resolved::Entrapped {
                phase: phase(ph),
                quantity: *quantity,
                gas: scene
                    .phase_index(ph)
                    .and_then(|k| scene.phases[k].gas)
                    .map_or((101_325.0, 1.4), |g| (g.reference_pressure, g.index)),
            },
            Probe::MeanPressure { phase: ph, .. } => Resolved::Mean { phase: phase(ph) },
            Probe::Energy {
                phase: ph,
                quantity,
                ..
            } => Resolved::Energy {
                phase: phase(ph),
                gravity: (*quantity == EnergyQuantity::Mechanical).then(|| {
                    if scene.effects.contains(&Effect::Gravity) {
                        vector::<D>(&scene.gravity_vector())
                    } else {
                        Vector::<D>::zeros()
                    }
                }),
                volume: scene.spacing.powi(D as i32),
            },
            Probe::Front { phase: ph, .. } => Resolved::Front { phase: phase(ph) },
            Probe::SurfaceElevation { phase: ph, x, .. } => Resolved::Elevation {
                phase: phase(ph),
                x: *x,
            },
        })
        .collect()
}

/// The probe's value now (SI: Pa, m or J).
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
        Resolved::Entrapped {
            phase,
            quantity,
            gas: (p0, n),
        } => match pockets(parts, gfd, *phase, l0).get(1) {
            Some(members) if members.len() >= MIN_POCKET => {
                let p = parts.pressure();
                match quantity {
                    PocketQuantity::Pressure => {
                        members.iter().map(|&i| p[i]).sum::<f64>() / members.len() as f64
                    }
                    PocketQuantity::Volume => members
                        .iter()
                        .map(|&i| {
                            // ρ₀/ρ from the polytropic state of the gauge pressure.
                            let ratio = ((p_atm + p[i]) / p0).max(1e-9).powf(-1.0 / n);
                            l0.powi(D as i32) * ratio
                        })
                        .sum(),
                    PocketQuantity::KernelVolume => {
                        let (m, nd, rho0) =
                            (parts.mass(), parts.number_density(), parts.rest_density());
                        members
                            .iter()
                            .map(|&i| l0.powi(D as i32) * rho0[i] / (m[i] * nd[i]).max(1e-300))
                            .sum()
                    }
                }
            }
            _ => 0.0,
        },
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
        Resolved::Energy {
            phase,
            gravity,
            volume,
        } => {
            let (v, rho0) = (parts.velocity(), parts.rest_density());
            (0..x.len())
                .filter(|&i| ph[i].0 == *phase)
                .map(|i| {
                    let m = rho0[i] * volume;
                    let potential = gravity.map_or(0.0, |g| -m * g.dot(&x[i]));
                    0.5 * m * v[i].norm_squared() + potential
                })
                .sum()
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

/// Fewest particles an entrapped region needs to count as a pocket.
pub const MIN_POCKET: usize = 4;

/// The connected regions of `phase` (particles closer than 1.5 L0 are connected, found through
/// the GFD neighbour lists), largest first, each as its particle indices.
pub fn pockets<const D: usize>(
    parts: &Particles<'_, D>,
    gfd: &GfdOperator<'_, D>,
    phase: u8,
    l0: f64,
) -> Vec<Vec<usize>> {
    let n = parts.len();
    let (x, ph) = (parts.position(), parts.phase());
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    let reach = 1.5 * l0;
    for i in (0..n).filter(|&i| ph[i].0 == phase) {
        for &j in gfd.neighbours(i) {
            let j = j as usize;
            if j < n && ph[j].0 == phase && (x[i] - x[j]).norm() < reach {
                let (a, b) = (root(&mut parent, i), root(&mut parent, j));
                if a != b {
                    parent[a.max(b)] = a.min(b);
                }
            }
        }
    }
    let mut groups: std::collections::BTreeMap<usize, Vec<usize>> = Default::default();
    for i in (0..n).filter(|&i| ph[i].0 == phase) {
        let r = root(&mut parent, i);
        groups.entry(r).or_default().push(i);
    }
    let mut out: Vec<Vec<usize>> = groups.into_values().collect();
    out.sort_by_key(|g| std::cmp::Reverse(g.len()));
    out
}
