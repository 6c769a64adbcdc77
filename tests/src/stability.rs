//! The stability invariants of the hard-cases issue, checked after every step of a run:
//! finite state, no particle outside the fluid space, the closest pair of particles, the water's
//! volume, the air's mass, the kinetic energy against the energy put in, and an air pocket's
//! pressure against the polytropic law of its volume.
//!
//! Definitions (what "volume" means for particles):
//! - water volume: `Σ m_i/ρ*_i` over the water particles whose kernel support is full (not on
//!   the free surface and with no neighbour of another phase; `ρ* = m n`, Eq. 6), the rest
//!   counted at their rest volume `m_i/ρ₀`: its change is the bulk compression or expansion;
//! - an air pocket's polytropic check compares the pocket's measured mean pressure with
//!   `p₀ (V₀/V)ⁿ` for a volume `V` the case knows geometrically (a piston's stroke), so pressure
//!   and volume are measured independently;
//! - masses: a particle's physical mass is `ρ₀ L0^d` (the kernel's `m` of Eq. 7 only scales
//!   the density sum);
//! - energy: kinetic `½ Σ m v²` against the initial potential energy above the lowest wall
//!   plus the work the moving walls did (supplied per step by the case).

use cushion_kernel::Vector;
use cushion_kernel::particles::{ParticleFlags, Particles, PhaseId};

/// The worst of each invariant over a run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StabilityReport {
    /// Steps watched.
    pub steps: u64,
    /// The first non-finite position, velocity or pressure (step, particle), if any.
    pub non_finite: Option<(u64, usize)>,
    /// Particle-steps outside the fluid space (`outside` of the case).
    pub escaped: usize,
    /// Closest pair of fluid particles over the run (units of L0).
    pub closest_pair: f64,
    /// Where: (step, i, j, position of i).
    pub closest_pair_at: Option<(u64, usize, usize, [f64; 3])>,
    /// Largest |ΔV/V₀| of the water (see the module docs).
    pub water_volume_change: f64,
    /// Largest |Δm/m₀| of the air (particles are neither made nor lost; 0 exactly).
    pub air_mass_change: f64,
    /// Air particle count at the end against the start.
    pub air_particles: (usize, usize),
    /// Largest kinetic energy over (initial potential energy + wall work).
    pub energy_ratio: f64,
    /// Largest |p/p_law − 1| of the air pocket, where a law is given.
    pub pocket_law_error: f64,
}

impl StabilityReport {
    /// One line for a test's output.
    pub fn summary(&self) -> String {
        format!(
            "{} steps, non-finite {:?}, escaped {}, closest pair {:.3} L0 (step, i, j, at: {:?}), \
             water volume change {:.3} %, air mass change {:.1e} ({} → {} particles), KE / energy in ≤ {:.3}, \
             pocket vs polytropic law {:.2} %",
            self.steps,
            self.non_finite,
            self.escaped,
            self.closest_pair,
            self.closest_pair_at,
            100.0 * self.water_volume_change,
            self.air_mass_change,
            self.air_particles.0,
            self.air_particles.1,
            self.energy_ratio,
            100.0 * self.pocket_law_error
        )
    }
}

/// Watches a run: call [`Watch::step`] after every step.
pub struct Watch<const D: usize> {
    l0: f64,
    water: Option<PhaseId>,
    air: Option<PhaseId>,
    air_mass0: f64,
    water_volume0: f64,
    potential0: f64,
    work: f64,
    report: StabilityReport,
}

fn water_volume<const D: usize>(
    p: &Particles<'_, D>,
    water: PhaseId,
    neighbours: &dyn Fn(usize) -> bool,
) -> f64 {
    (0..p.len())
        .filter(|&i| p.phase()[i] == water)
        .map(|i| {
            let m = p.mass()[i];
            let full = !p.flags()[i].contains(ParticleFlags::FREE_SURFACE) && neighbours(i);
            let rho = if full {
                m * p.number_density()[i]
            } else {
                p.rest_density()[i]
            };
            m / rho
        })
        .sum()
}

impl<const D: usize> Watch<D> {
    /// Start watching `particles` at their initial state. `floor` is the height (along −g) of
    /// the lowest wall, the zero of potential energy; `air` the gas phase, if any.
    pub fn new(
        particles: &Particles<'_, D>,
        l0: f64,
        gravity: Vector<D>,
        floor: f64,
        water: Option<PhaseId>,
        air: Option<PhaseId>,
    ) -> Self {
        let g = gravity.norm();
        let up = if g > 0.0 {
            -gravity / g
        } else {
            Vector::<D>::zeros()
        };
        let volume = l0.powi(D as i32);
        let potential0 = (0..particles.len())
            .map(|i| {
                particles.rest_density()[i]
                    * volume
                    * g
                    * (particles.position()[i].dot(&up) - floor)
            })
            .sum();
        let air_mass0 = air.map_or(0.0, |a| {
            (0..particles.len())
                .filter(|&i| particles.phase()[i] == a)
                .map(|i| particles.rest_density()[i] * volume)
                .sum()
        });
        let air_n = air.map_or(0, |a| particles.phase().iter().filter(|p| **p == a).count());
        let water_volume0 = (0..particles.len())
            .filter(|&i| Some(particles.phase()[i]) == water)
            .map(|i| particles.mass()[i] / particles.rest_density()[i])
            .sum();
        Self {
            l0,
            water,
            air,
            air_mass0,
            water_volume0,
            potential0,
            work: 0.0,
            report: StabilityReport {
                closest_pair: f64::INFINITY,
                air_particles: (air_n, air_n),
                ..StabilityReport::default()
            },
        }
    }

    /// After a step: `neighbours(i)` lists particle i's neighbours (indices into the fluid and
    /// ghost arrays; fluid ones are `< particles.len()`), `outside(x)` says whether a point is
    /// outside the fluid space, `wall_work` is the work the walls did on the fluid in this step
    /// (J, per unit depth in 2D), `pocket` the pocket's (mean absolute pressure, polytropic-law
    /// pressure) if the case has one.
    pub fn step<'n>(
        &mut self,
        particles: &Particles<'_, D>,
        neighbours: &dyn Fn(usize) -> &'n [u32],
        outside: &dyn Fn(&Vector<D>) -> bool,
        wall_work: f64,
        pocket: Option<(f64, f64)>,
    ) {
        let r = &mut self.report;
        r.steps += 1;
        let n = particles.len();
        let (x, v, p) = (
            particles.position(),
            particles.velocity(),
            particles.pressure(),
        );
        if r.non_finite.is_none()
            && let Some(i) = (0..n).find(|&i| {
                !(x[i].iter().all(|c| c.is_finite())
                    && v[i].iter().all(|c| c.is_finite())
                    && p[i].is_finite())
            })
        {
            r.non_finite = Some((r.steps, i));
        }
        r.escaped += (0..n).filter(|&i| outside(&x[i])).count();
        for i in 0..n {
            for &j in neighbours(i) {
                let j = j as usize;
                if j >= n || j == i {
                    continue;
                }
                let d = (x[i] - x[j]).norm() / self.l0;
                if d < r.closest_pair {
                    r.closest_pair = d;
                    let mut at = [0.0; 3];
                    at[..D].copy_from_slice(x[i].as_slice());
                    r.closest_pair_at = Some((r.steps, i, j, at));
                }
            }
        }
        let phase = particles.phase();
        let full = |i: usize| {
            neighbours(i)
                .iter()
                .all(|&j| (j as usize) >= n || phase[j as usize] == phase[i])
        };
        if let Some(water) = self.water {
            let vol = water_volume(particles, water, &full);
            r.water_volume_change = r
                .water_volume_change
                .max((vol / self.water_volume0 - 1.0).abs());
        }
        if let Some(a) = self.air {
            let volume = self.l0.powi(D as i32);
            let (count, mass) = (0..n)
                .filter(|&i| phase[i] == a)
                .fold((0usize, 0.0), |(c, m), i| {
                    (c + 1, m + particles.rest_density()[i] * volume)
                });
            r.air_particles.1 = count;
            if self.air_mass0 > 0.0 {
                r.air_mass_change = r.air_mass_change.max((mass / self.air_mass0 - 1.0).abs());
            }
        }
        self.work += wall_work;
        let volume = self.l0.powi(D as i32);
        let kinetic: f64 = (0..n)
            .map(|i| 0.5 * particles.rest_density()[i] * volume * v[i].norm_squared())
            .sum();
        let budget = self.potential0 + self.work.max(0.0);
        if budget > 0.0 {
            r.energy_ratio = r.energy_ratio.max(kinetic / budget);
        } else if kinetic > 0.0 {
            r.energy_ratio = f64::INFINITY;
        }
        if let Some((p, law)) = pocket {
            r.pocket_law_error = r.pocket_law_error.max((p / law - 1.0).abs());
        }
    }

    /// The report so far.
    pub fn report(&self) -> &StabilityReport {
        &self.report
    }
}

/// Panic, naming `what` and the invariant, unless every invariant of the issue held over the
/// run (printing the report first).
pub fn assert_stable(what: &str, r: &StabilityReport) {
    println!("{what}: {}", r.summary());
    assert!(r.steps > 0, "{what}: no step watched");
    assert_eq!(r.non_finite, None, "{what}: non-finite state");
    assert_eq!(r.escaped, 0, "{what}: particles outside the fluid space");
    assert!(
        r.closest_pair >= 0.1,
        "{what}: a pair at {:.3} L0",
        r.closest_pair
    );
    assert!(
        r.air_mass_change == 0.0 && r.air_particles.0 == r.air_particles.1,
        "{what}: air mass changed by {:e} ({} → {} particles)",
        r.air_mass_change,
        r.air_particles.0,
        r.air_particles.1
    );
    assert!(
        r.energy_ratio <= 1.0,
        "{what}: kinetic energy {:.3} × the energy put in",
        r.energy_ratio
    );
    assert!(
        r.water_volume_change <= 0.01,
        "{what}: water volume changed {:.3} %",
        100.0 * r.water_volume_change
    );
    assert!(
        r.pocket_law_error <= 0.05,
        "{what}: pocket pressure {:.2} % off the polytropic law of its volume",
        100.0 * r.pocket_law_error
    );
}
