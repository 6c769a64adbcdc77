//! Accuracy of the Laplacian on irregular particles: paper §4.1, Figure 3.
//!
//! `φ = sin(x²) cos(y)` on `[3, 5]²`, 41 × 41 particles at `L0 = 0.05`, each moved by uniform
//! random noise within a radius of `0.1 L0` (see [`Noise`] for the readings of "uniform"),
//! support `re = 2.1 L0`. The exact Laplacian is
//! `∇²φ = (2 cos x² − 4x² sin x² − sin x²) cos y`. Three operators are compared:
//!
//! - **CPM**: the kernel's GFD operator ([`cushion_kernel::gfd`]).
//! - **MPS** (Koshizuka & Oka): `∇²φ_i = 2d/(λ n0) Σ_j (φ_j − φ_i) w(r_ij)`, `w = re/r − 1`,
//!   with `n0 = Σ w` and `λ = Σ w r² / Σ w` taken on the regular lattice.
//! - **ISPH** (Shao & Lo 2003): `∇²φ_i = Σ_j V_j 2 (φ_i − φ_j) (r_ij · ∇_i W_ij) / (r_ij² + η²)`,
//!   cubic-spline `W` with `2h = re`, `η = 0.1 h`, `V_j = L0²`.
//!
//! **Which particles enter the norm.** The global relative 2-norm error
//! `‖∇²φ_num − ∇²φ‖₂ / ‖∇²φ‖₂` is taken over the *interior* particles: those whose lattice
//! position is at least two spacings from the patch edge (`⌈re/L0⌉ − 1 = 2`), 37 × 37 = 1369 of
//! the 1681, so every one has a full (two-sided) support. Edge particles have one-sided support:
//! CPM gives them a first-order stencil (no Laplacian) and the kernel-based operators lose their
//! normalisation there, so all three are far off; [`SeedErrors::cpm_all`] reports CPM over all
//! 1681 particles for completeness.

use std::time::Instant;

use cushion_kernel::gfd::{GfdBuffers, GfdOperator, GfdReport, GfdSettings};
use cushion_kernel::neighbours::{NeighbourBuffers, NeighbourSearch};
use cushion_kernel::{Aabb, KernelError, Slots, Vector};
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{Rng, SeedableRng};

/// The three Laplacian operators compared.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Consistent Particle Method (GFD).
    Cpm,
    /// Moving Particle Semi-implicit.
    Mps,
    /// Incompressible SPH.
    Isph,
}

impl Method {
    /// All three, in table order.
    pub const ALL: [Method; 3] = [Method::Cpm, Method::Mps, Method::Isph];

    /// Short name.
    pub fn name(self) -> &'static str {
        match self {
            Method::Cpm => "CPM",
            Method::Mps => "MPS",
            Method::Isph => "ISPH",
        }
    }

    /// The paper's global error (Figure 3), as a fraction.
    pub fn paper_error(self) -> f64 {
        match self {
            Method::Cpm => 0.024,
            Method::Mps => 0.13,
            Method::Isph => 0.19,
        }
    }
}

/// How the random displacement of each particle is drawn. The paper says "uniformly distributed
/// random noises within a radius of 0.1 L0", which admits more than one reading. The default is
/// [`Noise::DiscRadius`] (a displacement of uniform length up to the radius, in a uniform
/// direction: the usual way such noise is coded). The study reports all three; CPM hardly
/// depends on the choice (1.9–2.0 %), MPS and ISPH scale with the mean displacement.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Noise {
    /// Uniform over the area of the disc of radius `noise · L0`.
    DiscArea,
    /// Uniform distance in `[0, noise · L0]`, uniform direction (default).
    DiscRadius,
    /// Each coordinate uniform in `[−noise · L0, noise · L0]`.
    Square,
}

impl Noise {
    /// Name for tables.
    pub fn name(self) -> &'static str {
        match self {
            Noise::DiscArea => "disc-area",
            Noise::DiscRadius => "disc-radius",
            Noise::Square => "square",
        }
    }

    fn draw(self, rng: &mut ChaCha8Rng, radius: f64) -> Vector<2> {
        match self {
            Noise::DiscArea | Noise::DiscRadius => {
                let u = uniform(rng);
                let r = radius * if self == Noise::DiscArea { u.sqrt() } else { u };
                let t = core::f64::consts::TAU * uniform(rng);
                Vector::<2>::new(r * t.cos(), r * t.sin())
            }
            Noise::Square => Vector::<2>::new(
                radius * (2.0 * uniform(rng) - 1.0),
                radius * (2.0 * uniform(rng) - 1.0),
            ),
        }
    }
}

/// Parameters of the study (defaults: the paper's).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StudySettings {
    /// Particles per side.
    pub side: usize,
    /// Lattice spacing L0 (m).
    pub spacing: f64,
    /// Lower-left corner of the patch (m).
    pub origin: f64,
    /// Support radius in units of L0.
    pub support_factor: f64,
    /// Noise radius in units of L0 (0 for the regular lattice).
    pub noise: f64,
    /// How the noise is drawn.
    pub noise_model: Noise,
    /// Number of random distributions.
    pub seeds: u64,
    /// Seed of the first distribution; the others follow consecutively.
    pub first_seed: u64,
}

impl Default for StudySettings {
    fn default() -> Self {
        Self {
            side: 41,
            spacing: 0.05,
            origin: 3.0,
            support_factor: 2.1,
            noise: 0.1,
            noise_model: Noise::DiscRadius,
            seeds: 100,
            first_seed: 1,
        }
    }
}

/// Errors of one particle distribution (fractions, not percent).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SeedErrors {
    /// The distribution's seed.
    pub seed: u64,
    /// Interior error of CPM, MPS, ISPH (in [`Method::ALL`] order).
    pub error: [f64; 3],
    /// CPM error over all particles, edges included.
    pub cpm_all: f64,
    /// Wall time of one evaluation of each method over the whole patch (s): neighbour search
    /// plus operator (plus, for CPM, the fit).
    pub seconds: [f64; 3],
    /// Stencil kinds of the CPM fit.
    pub report: GfdReport,
}

/// Statistics of one method over all distributions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MethodSummary {
    /// The method.
    pub method: Method,
    /// Mean interior error.
    pub mean: f64,
    /// Smallest interior error.
    pub min: f64,
    /// Largest interior error.
    pub max: f64,
    /// Median wall time of one evaluation over the patch (s).
    pub median_seconds: f64,
}

/// Everything the study measured.
#[derive(Clone, Debug, PartialEq)]
pub struct StudyResult {
    /// Settings used.
    pub settings: StudySettings,
    /// Particles in the patch.
    pub particles: usize,
    /// Particles in the error norm.
    pub interior: usize,
    /// One entry per distribution.
    pub per_seed: Vec<SeedErrors>,
    /// One entry per method, in [`Method::ALL`] order.
    pub summary: [MethodSummary; 3],
}

/// The test function φ.
pub fn phi(p: &Vector<2>) -> f64 {
    libm::sin(p[0] * p[0]) * libm::cos(p[1])
}

/// The exact ∇²φ.
pub fn laplacian_exact(p: &Vector<2>) -> f64 {
    let (x, y) = (p[0], p[1]);
    let (s, c) = (libm::sin(x * x), libm::cos(x * x));
    (2.0 * c - 4.0 * x * x * s - s) * libm::cos(y)
}

/// Uniform `f64` in [0, 1).
fn uniform(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// Reusable buffers and operators for one patch size.
struct Patch {
    settings: StudySettings,
    re: f64,
    points: Vec<Vector<2>>,
    interior: Vec<bool>,
    exact: Vec<f64>,
    phi: Vec<f64>,
    gfd: GfdOperator<'static, 2>,
    search: NeighbourSearch<'static, 2>,
    mps_n0: f64,
    mps_lambda: f64,
    isph_h: f64,
}

const MAX_NEIGHBOURS: usize = 48;

impl Patch {
    fn new(settings: StudySettings) -> Result<Self, KernelError> {
        let n = settings.side;
        let l0 = settings.spacing;
        let re = settings.support_factor * l0;
        let total = n * n;
        let margin = (settings.noise + 1.0) * l0;
        let extent = (n - 1) as f64 * l0;
        let domain = Aabb::new(
            Vector::<2>::repeat(settings.origin),
            Vector::<2>::repeat(settings.origin + extent),
        )
        .expanded(margin);
        let mut gfd_settings = GfdSettings::standard::<2>(l0);
        gfd_settings.support = re;
        gfd_settings.max_support = gfd_settings.max_support.max(re);
        let sizes = GfdBuffers::<2>::sizes(&domain, &gfd_settings, total, MAX_NEIGHBOURS)?;
        let gfd = GfdOperator::new(domain, gfd_settings, GfdBuffers::boxed(&sizes))?;
        let search = NeighbourSearch::new(
            domain,
            re,
            MAX_NEIGHBOURS,
            NeighbourBuffers {
                cell_start: Slots::boxed(sizes.cell_start, 0),
                cell_entries: Slots::boxed(total, 0),
                particle_cell: Slots::boxed(total, 0),
                row_len: Slots::boxed(total, 0),
                rows: Slots::boxed(total * MAX_NEIGHBOURS, 0),
            },
        )?;
        // Full support reaches ⌈re/L0⌉ − 1 lattice rows (2 for re = 2.1 L0).
        let rim = (settings.support_factor.ceil() as usize).saturating_sub(1);
        let interior = (0..total)
            .map(|k| {
                let (i, j) = (k % n, k / n);
                i >= rim && j >= rim && i + rim < n && j + rim < n
            })
            .collect();
        // MPS constants on the regular lattice (Koshizuka & Oka).
        let reach = settings.support_factor.ceil() as i64;
        let (mut n0, mut wr2) = (0.0, 0.0);
        for a in -reach..=reach {
            for b in -reach..=reach {
                let r = l0 * ((a * a + b * b) as f64).sqrt();
                let w = cushion_kernel::weight::mps(r, re);
                n0 += w;
                wr2 += w * r * r;
            }
        }
        Ok(Self {
            settings,
            re,
            points: vec![Vector::<2>::zeros(); total],
            interior,
            exact: vec![0.0; total],
            phi: vec![0.0; total],
            gfd,
            search,
            mps_n0: n0,
            mps_lambda: wr2 / n0,
            isph_h: re / 2.0,
        })
    }

    /// Lay the particles for `seed` (no noise when the settings say 0).
    fn lay(&mut self, seed: u64) {
        let s = self.settings;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        for (k, p) in self.points.iter_mut().enumerate() {
            let (i, j) = (k % s.side, k / s.side);
            let mut q = Vector::<2>::new(
                s.origin + i as f64 * s.spacing,
                s.origin + j as f64 * s.spacing,
            );
            if s.noise > 0.0 {
                q += s.noise_model.draw(&mut rng, s.noise * s.spacing);
            }
            *p = q;
        }
        for (k, p) in self.points.iter().enumerate() {
            self.phi[k] = phi(p);
            self.exact[k] = laplacian_exact(p);
        }
    }

    fn error(&self, numeric: &[f64], interior_only: bool) -> f64 {
        let (mut num, mut den) = (0.0, 0.0);
        for ((n, e), inside) in numeric.iter().zip(&self.exact).zip(&self.interior) {
            if interior_only && !inside {
                continue;
            }
            num += (n - e).powi(2);
            den += e.powi(2);
        }
        (num / den).sqrt()
    }

    fn cpm(&mut self, out: &mut [f64]) -> Result<GfdReport, KernelError> {
        let report = self.gfd.update(&self.points, self.points.len())?;
        for (k, o) in out.iter_mut().enumerate() {
            *o = self.gfd.laplacian(k, &self.phi);
        }
        Ok(report)
    }

    fn mps(&mut self, out: &mut [f64]) -> Result<(), KernelError> {
        self.search.bin(&self.points)?;
        self.search
            .build_rows(&self.points, self.points.len(), self.re)?;
        let scale = 2.0 * 2.0 / (self.mps_lambda * self.mps_n0);
        for (i, o) in out.iter_mut().enumerate() {
            let mut sum = 0.0;
            for &j in self.search.neighbours(i) {
                let j = j as usize;
                let r = (self.points[j] - self.points[i]).norm();
                sum += (self.phi[j] - self.phi[i]) * cushion_kernel::weight::mps(r, self.re);
            }
            *o = scale * sum;
        }
        Ok(())
    }

    fn isph(&mut self, out: &mut [f64]) -> Result<(), KernelError> {
        self.search.bin(&self.points)?;
        self.search
            .build_rows(&self.points, self.points.len(), self.re)?;
        let h = self.isph_h;
        let eta2 = (0.1 * h).powi(2);
        let volume = self.settings.spacing * self.settings.spacing;
        let sigma = 10.0 / (7.0 * core::f64::consts::PI * h * h);
        // dW/dr of the 2D cubic spline (Monaghan & Lattanzio).
        let dw = |r: f64| {
            let q = r / h;
            if q < 1.0 {
                sigma / h * (-3.0 * q + 2.25 * q * q)
            } else if q < 2.0 {
                -0.75 * sigma / h * (2.0 - q) * (2.0 - q)
            } else {
                0.0
            }
        };
        for (i, o) in out.iter_mut().enumerate() {
            let mut sum = 0.0;
            for &j in self.search.neighbours(i) {
                let j = j as usize;
                let rij = self.points[i] - self.points[j];
                let r = rij.norm();
                // r_ij · ∇_i W_ij = r dW/dr.
                let f = r * dw(r) / (r * r + eta2);
                sum += volume * 2.0 * (self.phi[i] - self.phi[j]) * f;
            }
            *o = sum;
        }
        Ok(())
    }

    /// Evaluate all three methods on the current distribution.
    fn evaluate(&mut self, seed: u64) -> Result<SeedErrors, KernelError> {
        let mut out = vec![0.0; self.points.len()];
        let mut error = [0.0; 3];
        let mut seconds = [0.0; 3];
        let t = Instant::now();
        let report = self.cpm(&mut out)?;
        seconds[0] = t.elapsed().as_secs_f64();
        error[0] = self.error(&out, true);
        let cpm_all = self.error(&out, false);
        let t = Instant::now();
        self.mps(&mut out)?;
        seconds[1] = t.elapsed().as_secs_f64();
        error[1] = self.error(&out, true);
        let t = Instant::now();
        self.isph(&mut out)?;
        seconds[2] = t.elapsed().as_secs_f64();
        error[2] = self.error(&out, true);
        Ok(SeedErrors {
            seed,
            error,
            cpm_all,
            seconds,
            report,
        })
    }
}

/// Run the study: one evaluation of each method per seeded distribution.
pub fn run(settings: &StudySettings) -> Result<StudyResult, KernelError> {
    let mut patch = Patch::new(*settings)?;
    let mut per_seed = Vec::with_capacity(settings.seeds as usize);
    for seed in settings.first_seed..settings.first_seed + settings.seeds {
        patch.lay(seed);
        per_seed.push(patch.evaluate(seed)?);
    }
    let summary = Method::ALL.map(|method| {
        let m = method as usize;
        let errors: Vec<f64> = per_seed.iter().map(|s| s.error[m]).collect();
        MethodSummary {
            method,
            mean: errors.iter().sum::<f64>() / errors.len().max(1) as f64,
            min: errors.iter().copied().fold(f64::INFINITY, f64::min),
            max: errors.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            median_seconds: crate::median(per_seed.iter().map(|s| s.seconds[m]).collect()),
        }
    });
    Ok(StudyResult {
        settings: *settings,
        particles: patch.points.len(),
        interior: patch.interior.iter().filter(|b| **b).count(),
        per_seed,
        summary,
    })
}

/// One level of the regular-lattice convergence study.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConvergenceLevel {
    /// Spacing L0 (m).
    pub spacing: f64,
    /// Particles in the patch.
    pub particles: usize,
    /// Interior error of CPM, MPS, ISPH.
    pub error: [f64; 3],
    /// Wall time of one evaluation of each (s).
    pub seconds: [f64; 3],
}

/// Errors on the regular lattice over `[3, 5]²` at `L0 = 0.05 / 2^k`, `k = 0..levels`.
pub fn convergence(levels: u32) -> Result<Vec<ConvergenceLevel>, KernelError> {
    (0..levels)
        .map(|k| {
            let base = StudySettings::default();
            let factor = 1usize << k;
            let settings = StudySettings {
                side: (base.side - 1) * factor + 1,
                spacing: base.spacing / factor as f64,
                noise: 0.0,
                seeds: 1,
                ..base
            };
            let mut patch = Patch::new(settings)?;
            patch.lay(0);
            let e = patch.evaluate(0)?;
            Ok(ConvergenceLevel {
                spacing: settings.spacing,
                particles: patch.points.len(),
                error: e.error,
                seconds: e.seconds,
            })
        })
        .collect()
}

/// Observed order `log2(e_k / e_{k+1})` between consecutive levels, per method.
pub fn observed_orders(levels: &[ConvergenceLevel]) -> Vec<[f64; 3]> {
    levels
        .windows(2)
        .map(|w| {
            let ratio = w[0].spacing / w[1].spacing;
            core::array::from_fn(|m| (w[0].error[m] / w[1].error[m]).ln() / ratio.ln())
        })
        .collect()
}
