//! Free-surface detection by the arc method (Dilts 2000; method notes §4).

use core::f64::consts::TAU;

use cushion_kernel::Aabb;
use cushion_kernel::particles::{ParticleFlags, PhaseId};

use crate::{Boundary, Capabilities, PluginError, SurfaceContext};

/// Most covered arcs one particle can collect (two per neighbour when an arc wraps).
const MAX_ARCS: usize = 256;

/// Most regions an [`ArcFreeSurface`] can be restricted to.
pub const MAX_SURFACE_REGIONS: usize = 8;

/// Flags a particle as on the free surface when the circle of radius `R` around it is not
/// wholly covered by the discs of radius `R` around its neighbours (all phases and ghosts count,
/// so interface and wall particles are not flagged). Only particles of the listed phases (those
/// facing an unmodelled void: water, by default) are flagged.
///
/// A flagged particle gets the atmospheric pressure. That is right where the void it faces is
/// the atmosphere, and wrong inside a sealed container: a cavity that opens in the water of a
/// closed tank whose air is below atmospheric (flow separating at a corner) then holds a
/// pressure above its surroundings and is pushed open, step after step. `regions` says where
/// the atmosphere is: a flagged particle outside all of them is also flagged
/// [`ParticleFlags::CAVITY`] and takes, instead, the pressure of the gas among its neighbours
/// if it faces the gas (an opening at the interface is the gas's), else the gas's mean pressure
/// where that is below atmospheric (above it, the cavity stays at atmospheric: a void held
/// above the water round it is inflated as well).
#[derive(Clone, Debug, PartialEq)]
pub struct ArcFreeSurface {
    /// R in units of L0 (method notes: any R in ≈ [0.75, 1.2] L0 classifies a lattice; 1.0).
    pub radius_factor: f64,
    /// Phases that may be flagged.
    pub phases: heapless::Vec<PhaseId, 4>,
    /// Where the fluid may meet the atmosphere (m): a surface particle outside every box bounds
    /// a cavity ([`ParticleFlags::CAVITY`]). Empty (default): the atmosphere everywhere.
    pub regions: heapless::Vec<Aabb<2>, MAX_SURFACE_REGIONS>,
}

impl Default for ArcFreeSurface {
    fn default() -> Self {
        let mut phases = heapless::Vec::new();
        let _ = phases.push(PhaseId::WATER);
        Self {
            radius_factor: 1.0,
            phases,
            regions: heapless::Vec::new(),
        }
    }
}

impl ArcFreeSurface {
    /// Whether the circle of radius `r` at the origin is not covered by discs of radius `r` at
    /// the given neighbour offsets `(dx, dy, d)`.
    pub fn is_uncovered(r: f64, neighbours: impl Iterator<Item = (f64, f64, f64)>) -> bool {
        let mut arcs = heapless::Vec::<(f64, f64), MAX_ARCS>::new();
        for (dx, dy, d) in neighbours {
            if d >= 2.0 * r {
                continue;
            }
            if d <= 1e-12 * r {
                return false; // a coincident disc covers the whole circle
            }
            let mut theta = libm::atan2(dy, dx);
            if theta < 0.0 {
                theta += TAU;
            }
            let alpha = libm::acos((d / (2.0 * r)).min(1.0)); // equal radii
            let (lo, hi) = (theta - alpha, theta + alpha);
            let mut push = |a: f64, b: f64| {
                // Too many arcs: treat the rest as covering nothing (conservative: surface).
                let _ = arcs.push((a, b));
            };
            if lo < 0.0 {
                push(lo + TAU, TAU);
                push(0.0, hi);
            } else if hi > TAU {
                push(lo, TAU);
                push(0.0, hi - TAU);
            } else {
                push(lo, hi);
            }
        }
        arcs.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        let eps = 1e-9;
        let mut covered = 0.0;
        for &(a, b) in &arcs {
            if a > covered + eps {
                return true;
            }
            if b > covered {
                covered = b;
            }
        }
        covered < TAU - eps
    }
}

impl Boundary<2> for ArcFreeSurface {
    fn capabilities(&self) -> Capabilities {
        Capabilities::FREE_SURFACE
    }

    fn classify_surface(&mut self, ctx: &mut SurfaceContext<'_, '_, 2>) -> Result<(), PluginError> {
        let r = self.radius_factor * ctx.spacing;
        if !(r.is_finite() && r > 0.0) {
            return Err(PluginError::new(
                "arc-free-surface",
                "radius_factor must be a finite value > 0",
            ));
        }
        if 2.0 * r > ctx.gfd.settings().support * (1.0 + 1e-12) {
            return Err(PluginError::new(
                "arc-free-surface",
                "2 R exceeds the neighbour radius: the arc test would miss neighbours",
            ));
        }
        for (i, flag) in ctx.flags.iter_mut().enumerate() {
            if !self.phases.contains(&ctx.phases[i]) {
                continue;
            }
            let c = ctx.positions[i];
            let surface = Self::is_uncovered(
                r,
                ctx.gfd.neighbours(i).iter().map(|&j| {
                    let o = ctx.positions[j as usize] - c;
                    (o[0], o[1], o.norm())
                }),
            );
            flag.set(ParticleFlags::FREE_SURFACE, surface);
            let cavity =
                surface && !self.regions.is_empty() && !self.regions.iter().any(|b| b.contains(&c));
            flag.set(ParticleFlags::CAVITY, cavity);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lattice_neighbours(skip_up: bool) -> impl Iterator<Item = (f64, f64, f64)> {
        (-2i32..=2)
            .flat_map(|a| (-2i32..=2).map(move |b| (a, b)))
            .filter(move |&(a, b)| (a, b) != (0, 0) && !(skip_up && b > 0))
            .map(|(a, b)| {
                let (x, y) = (f64::from(a), f64::from(b));
                (x, y, (x * x + y * y).sqrt())
            })
    }

    #[test]
    fn lattice_interior_is_covered_and_top_row_is_not() {
        for r in [0.75, 1.0, 1.2] {
            assert!(
                !ArcFreeSurface::is_uncovered(r, lattice_neighbours(false)),
                "R = {r}"
            );
            assert!(
                ArcFreeSurface::is_uncovered(r, lattice_neighbours(true)),
                "R = {r}"
            );
        }
        assert!(ArcFreeSurface::is_uncovered(1.0, core::iter::empty()));
    }
}
