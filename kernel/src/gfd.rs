//! The generalized-finite-difference (GFD) derivative operator of CPM (method notes §1).
//!
//! For a reference particle `i` and neighbour `j`, with scaled offset `h = (r_j − r_i)/L0` and
//! `Δf_j = f_j − f_i`, a second-order Taylor expansion gives
//! `Δf_j ≈ a_jᵀ u` with `a_j = [h_x, h_y, h_x²/2, h_y²/2, h_x h_y]` (2D; `[h, h²/2]` in 1D)
//! and `u` the scaled derivatives at `i`. The weighted least-squares fit
//! `A = Σ w_j² a_j a_jᵀ`, `c_j = A⁻¹ w_j² a_j` yields, for every neighbour, the coefficients of
//! the gradient `∇f ≈ Σ (C1j, C2j) Δf_j / L0` and of the Laplacian
//! `∇²f ≈ Σ (C3j + C4j) Δf_j / L0²`. First and second derivatives come from the one fit, as the
//! paper says (§2, "solved simultaneously").
//!
//! **Validity.** A stencil is second-order valid when it has at least `M + 1` weighted
//! neighbours (`M` = number of Taylor unknowns: 2 in 1D, 5 in 2D, 9 in 3D), at least one in every
//! orthant (quadrant in 2D, side in 1D), and the scaled moment matrix has an estimated reciprocal
//! condition `1 / (‖A‖_F ‖A⁻¹‖_F)` of at least [`GfdSettings::min_rcond`]. Otherwise the support
//! radius grows by [`GfdSettings::support_step`] up to [`GfdSettings::max_support`]; if no
//! radius gives a valid second-order fit, the particle falls back to a first-order fit (gradient
//! only, Laplacian coefficients zero) on its largest support; if even that is singular, its
//! coefficients are all zero ([`StencilKind::Degenerate`]). [`GfdReport`] counts each outcome.

use nalgebra::SMatrix;
use nalgebra::SVector;

use crate::error::KernelError;
use crate::geometry::{Aabb, Vector};
use crate::neighbours::{Grid, NeighbourBuffers, NeighbourSearch};
use crate::slots::Slots;
use crate::weight::FitWeight;

/// Parameters of the GFD fit. Lengths in m.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct GfdSettings {
    /// Initial particle spacing L0 (m); offsets are scaled by it.
    pub spacing: f64,
    /// Support radius re (m): neighbours closer than this enter the fit.
    pub support: f64,
    /// Largest support an invalid stencil may grow to (m); `= support` disables growth.
    pub max_support: f64,
    /// Growth step of the support (m).
    pub support_step: f64,
    /// Least-squares weight.
    pub weight: FitWeight,
    /// Smallest acceptable reciprocal condition estimate of the scaled moment matrix.
    pub min_rcond: f64,
    /// Whether a second-order stencil needs a neighbour in every orthant; without it a
    /// well-conditioned one-sided stencil (at a free surface) stays second order.
    pub require_orthants: bool,
    /// Offset (in L0) below which a neighbour counts as on an axis and fills no orthant
    /// (default 0.5; it was 1e-9). A free-surface particle on a flat top row has its row neighbours at
    /// dy ≈ 1e-5 L0: with 1e-9 they fill the upper orthants, the fit passes as second
    /// order with ∂²p/∂y² resting on one neighbour two rows down (MPS weight ≈ 0.01), and its
    /// gradient weights grow to ±1200 /m of alternating sign, reading the sideways wiggle of the
    /// layer below as a vertical gradient (diagnosed on the vented sloshing tank at L0 = 0.01:
    /// one-step spikes of 7–69 kPa, failure at 2.94 s). With 0.1 / 0.3 / 0.5 such a row falls
    /// back to first order and the same run fails at 4.60 / 5.74 / 7.45 s (helper session's
    /// measurements; the remaining failures are other mechanisms).
    pub orthant_tolerance: f64,
    /// Distance (in L0) below which a neighbour's least-squares weight is the weight at this
    /// distance (default 0: off). The MPS weight `re/r − 1` grows without bound as two
    /// particles close in, so one near-coincident neighbour takes over the fit and its
    /// coefficients grow as 1/r: in the water-over-air reproducer a water and an air
    /// particle 0.01 L0 apart on the floor got gradient weights of 40 /L0, and the pair reached
    /// 130 m/s in one step. A lattice has no neighbour closer than L0, so its fits are
    /// unchanged by any floor below 1.
    pub weight_floor: f64,
    /// Search the neighbours and fit the rows on the threads of the current rayon pool (`std`
    /// feature; without it they run on the calling thread whatever this says). Rows and
    /// coefficients are bit-identical to a serial run. Default false.
    pub parallel: bool,
}

impl GfdSettings {
    /// The paper's choice for dimension `D` at spacing `l0`: re = 3.1 L0 in 1D and 2.1 L0 in 2D
    /// (paper §2), growth in steps of 0.5 L0 up to 3.1 L0 (2D) or 4.1 L0 (1D), the MPS weight,
    /// and `min_rcond` = 1e-6 (method notes §1).
    pub fn standard<const D: usize>(l0: f64) -> Self {
        let (re, max) = match D {
            1 => (3.1, 4.1),
            _ => (2.1, 3.1),
        };
        Self {
            spacing: l0,
            support: re * l0,
            max_support: max * l0,
            support_step: 0.5 * l0,
            weight: FitWeight::Mps,
            min_rcond: 1e-6,
            require_orthants: true,
            orthant_tolerance: 0.5,
            weight_floor: 0.0,
            parallel: false,
        }
    }

    /// Check every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), KernelError> {
        let positive = |field, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(KernelError::InvalidSetting {
                    field,
                    value,
                    expected: "a finite value > 0",
                })
            }
        };
        positive("spacing", self.spacing)?;
        positive("support", self.support)?;
        positive("support_step", self.support_step)?;
        if !(self.max_support.is_finite() && self.max_support >= self.support) {
            return Err(KernelError::InvalidSetting {
                field: "max_support",
                value: self.max_support,
                expected: "a finite length >= support",
            });
        }
        if !(self.orthant_tolerance >= 0.0 && self.orthant_tolerance < 1.0) {
            return Err(KernelError::InvalidSetting {
                field: "orthant_tolerance",
                value: self.orthant_tolerance,
                expected: "an offset in [0, 1) L0",
            });
        }
        if !(self.weight_floor >= 0.0 && self.weight_floor < 1.0) {
            return Err(KernelError::InvalidSetting {
                field: "weight_floor",
                value: self.weight_floor,
                expected: "a distance in [0, 1) L0",
            });
        }
        if !(self.min_rcond >= 0.0 && self.min_rcond < 1.0) {
            return Err(KernelError::InvalidSetting {
                field: "min_rcond",
                value: self.min_rcond,
                expected: "a value in [0, 1)",
            });
        }
        Ok(())
    }
}

/// What kind of fit a particle's stencil got.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum StencilKind {
    /// Second order at the base support.
    #[default]
    SecondOrder,
    /// Second order after growing the support.
    Enlarged,
    /// First order only (gradient; Laplacian coefficients zero).
    FirstOrder,
    /// No usable fit: all coefficients zero.
    Degenerate,
}

/// How many stencils of each kind the last [`GfdOperator::update`] produced.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct GfdReport {
    /// Valid at the base support.
    pub second_order: usize,
    /// Valid after growing the support.
    pub enlarged: usize,
    /// Fell back to first order.
    pub first_order: usize,
    /// No usable fit.
    pub degenerate: usize,
}

impl GfdReport {
    /// Count one stencil of `kind`.
    fn count(&mut self, kind: StencilKind) {
        match kind {
            StencilKind::SecondOrder => self.second_order += 1,
            StencilKind::Enlarged => self.enlarged += 1,
            StencilKind::FirstOrder => self.first_order += 1,
            StencilKind::Degenerate => self.degenerate += 1,
        }
    }

    /// The counts of two reports together.
    #[cfg(feature = "std")]
    fn merged(self, other: Self) -> Self {
        Self {
            second_order: self.second_order + other.second_order,
            enlarged: self.enlarged + other.enlarged,
            first_order: self.first_order + other.first_order,
            degenerate: self.degenerate + other.degenerate,
        }
    }
}

/// Buffer lengths a [`GfdOperator`] needs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BufferSizes {
    /// Length of `cell_start` (cells + 1).
    pub cell_start: usize,
    /// Length of `cell_entries`, `particle_cell` (points, mirror images included).
    pub points: usize,
    /// Length of `row_len`, `kind`, `support` (particles with a stencil).
    pub rows: usize,
    /// Length of `rows`, `gradient`, `laplacian` (rows × max neighbours).
    pub entries: usize,
}

/// Storage of a [`GfdOperator`]: the neighbour search's and, per row entry, the coefficients.
#[derive(Debug)]
pub struct GfdBuffers<'a, const D: usize> {
    /// See [`NeighbourBuffers::cell_start`].
    pub cell_start: Slots<'a, u32>,
    /// See [`NeighbourBuffers::cell_entries`].
    pub cell_entries: Slots<'a, u32>,
    /// See [`NeighbourBuffers::particle_cell`].
    pub particle_cell: Slots<'a, u32>,
    /// See [`NeighbourBuffers::row_len`].
    pub row_len: Slots<'a, u16>,
    /// See [`NeighbourBuffers::rows`].
    pub rows: Slots<'a, u32>,
    /// Gradient coefficients (1/m), one per row entry.
    pub gradient: Slots<'a, Vector<D>>,
    /// Laplacian coefficients (1/m²), one per row entry.
    pub laplacian: Slots<'a, f64>,
    /// Stencil kind, one per row.
    pub kind: Slots<'a, StencilKind>,
    /// Support radius used (m), one per row.
    pub support: Slots<'a, f64>,
}

impl<const D: usize> GfdBuffers<'_, D> {
    /// The lengths needed for up to `points` points (each with a stencil) in `domain`, with rows
    /// of `max_neighbours`.
    pub fn sizes(
        domain: &Aabb<D>,
        settings: &GfdSettings,
        points: usize,
        max_neighbours: usize,
    ) -> Result<BufferSizes, KernelError> {
        settings.validate()?;
        let cells = NeighbourSearch::<D>::cells_needed(domain, settings.support)?;
        Ok(BufferSizes {
            cell_start: cells + 1,
            points,
            rows: points,
            entries: points * max_neighbours,
        })
    }
}

#[cfg(feature = "std")]
impl<const D: usize> GfdBuffers<'static, D> {
    /// Heap buffers of the given sizes (allocates once, here).
    pub fn boxed(sizes: &BufferSizes) -> Self {
        Self {
            cell_start: Slots::boxed(sizes.cell_start, 0),
            cell_entries: Slots::boxed(sizes.points, 0),
            particle_cell: Slots::boxed(sizes.points, 0),
            row_len: Slots::boxed(sizes.rows, 0),
            rows: Slots::boxed(sizes.entries, 0),
            gradient: Slots::boxed(sizes.entries, Vector::<D>::zeros()),
            laplacian: Slots::boxed(sizes.entries, 0.0),
            kind: Slots::boxed(sizes.rows, StencilKind::SecondOrder),
            support: Slots::boxed(sizes.rows, 0.0),
        }
    }
}

/// Neighbour search plus GFD coefficients for every particle with a row.
#[derive(Debug)]
pub struct GfdOperator<'a, const D: usize> {
    settings: GfdSettings,
    search: NeighbourSearch<'a, D>,
    gradient: Slots<'a, Vector<D>>,
    laplacian: Slots<'a, f64>,
    kind: Slots<'a, StencilKind>,
    support: Slots<'a, f64>,
}

impl<'a, const D: usize> GfdOperator<'a, D> {
    /// An operator over `domain` (every point must stay inside it) with `settings`.
    pub fn new(
        domain: Aabb<D>,
        settings: GfdSettings,
        buffers: GfdBuffers<'a, D>,
    ) -> Result<Self, KernelError> {
        const {
            assert!(
                D >= 1 && D <= 3,
                "the GFD operator supports 1, 2 or 3 dimensions"
            )
        };
        settings.validate()?;
        let rows = buffers.row_len.len();
        if rows == 0 {
            return Err(KernelError::BufferLength {
                buffer: "row_len",
                len: 0,
                needed: 1,
            });
        }
        let max_neighbours = buffers.rows.len() / rows;
        for (buffer, len, needed) in [
            ("rows", buffers.rows.len(), rows * max_neighbours),
            ("gradient", buffers.gradient.len(), buffers.rows.len()),
            ("laplacian", buffers.laplacian.len(), buffers.rows.len()),
            ("kind", buffers.kind.len(), rows),
            ("support", buffers.support.len(), rows),
        ] {
            if len != needed {
                return Err(KernelError::BufferLength {
                    buffer,
                    len,
                    needed,
                });
            }
        }
        let search = NeighbourSearch::new(
            domain,
            settings.support,
            max_neighbours,
            NeighbourBuffers {
                cell_start: buffers.cell_start,
                cell_entries: buffers.cell_entries,
                particle_cell: buffers.particle_cell,
                row_len: buffers.row_len,
                rows: buffers.rows,
            },
        )?;
        Ok(Self {
            settings,
            search,
            gradient: buffers.gradient,
            laplacian: buffers.laplacian,
            kind: buffers.kind,
            support: buffers.support,
        })
    }

    /// The settings in use.
    pub fn settings(&self) -> &GfdSettings {
        &self.settings
    }

    /// The neighbour search (rows as the last update left them).
    pub fn search(&self) -> &NeighbourSearch<'a, D> {
        &self.search
    }

    /// Bin `points`, build rows for `points[..rows]` and fit every stencil. Points past `rows`
    /// (mirror images) take part as neighbours only.
    pub fn update(&mut self, points: &[Vector<D>], rows: usize) -> Result<GfdReport, KernelError> {
        self.update_with(points, rows, |_, _, _| true)
    }

    /// [`update`](Self::update) fitting only the neighbour pairs selected by `keep(i, j, |r_ij|)`
    /// (the cross-phase selection of two-phase flows, method notes §2). Rows still list every
    /// neighbour within the support (the density sum and the surface test need them all); an
    /// unselected neighbour gets zero coefficients.
    pub fn update_with<K: Selection>(
        &mut self,
        points: &[Vector<D>],
        rows: usize,
        keep: K,
    ) -> Result<GfdReport, KernelError> {
        self.search_neighbours(points, rows)?;
        self.fit_with(points, rows, keep)
    }

    /// The neighbour search of [`update`](Self::update) alone: bin `points`, list each of the
    /// first `rows` particles' neighbours within the support.
    pub fn search_neighbours(
        &mut self,
        points: &[Vector<D>],
        rows: usize,
    ) -> Result<(), KernelError> {
        self.search.bin(points)?;
        #[cfg(feature = "std")]
        if self.settings.parallel {
            return self
                .search
                .build_rows_parallel(points, rows, self.settings.support);
        }
        self.search.build_rows(points, rows, self.settings.support)
    }

    /// The fits of [`update_with`](Self::update_with) alone, on the rows the last
    /// [`search_neighbours`](Self::search_neighbours) listed (a row whose fit needs a larger
    /// support is searched again). With [`GfdSettings::parallel`] (and the `std` feature) the
    /// rows are split among the threads of the current rayon pool; each row's fit is the same
    /// computation as on one thread, so the coefficients are bit-identical.
    pub fn fit_with<K: Selection>(
        &mut self,
        points: &[Vector<D>],
        rows: usize,
        keep: K,
    ) -> Result<GfdReport, KernelError> {
        let settings = self.settings;
        let (grid, entries, row_len, stride) = self.search.split_rows();
        let block = Block {
            first: 0,
            stride,
            entries: &mut entries[..rows * stride],
            row_len: &mut row_len[..rows],
            gradient: &mut self.gradient[..rows * stride],
            laplacian: &mut self.laplacian[..rows * stride],
            kind: &mut self.kind[..rows],
            support: &mut self.support[..rows],
        };
        let fits = Fits {
            settings: &settings,
            grid: &grid,
            points,
            keep: &keep,
        };
        #[cfg(feature = "std")]
        if settings.parallel {
            return fits.parallel(block);
        }
        fits.serial(block)
    }

    /// The neighbours of particle `i`.
    #[inline]
    pub fn neighbours(&self, i: usize) -> &[u32] {
        self.search.neighbours(i)
    }

    /// Gradient coefficients of particle `i`, parallel to [`neighbours`](Self::neighbours) (1/m).
    #[inline]
    pub fn gradient_coefficients(&self, i: usize) -> &[Vector<D>] {
        let start = i * self.search.max_neighbours();
        &self.gradient[start..start + self.search.neighbours(i).len()]
    }

    /// Laplacian coefficients of particle `i`, parallel to [`neighbours`](Self::neighbours)
    /// (1/m²).
    #[inline]
    pub fn laplacian_coefficients(&self, i: usize) -> &[f64] {
        let start = i * self.search.max_neighbours();
        &self.laplacian[start..start + self.search.neighbours(i).len()]
    }

    /// The kind of fit particle `i` got.
    pub fn stencil_kind(&self, i: usize) -> StencilKind {
        self.kind[i]
    }

    /// The support radius particle `i` ended with (m).
    pub fn support(&self, i: usize) -> f64 {
        self.support[i]
    }

    /// `∇f` at particle `i`: `Σ_j (C1j, C2j) (f_j − f_i)`.
    pub fn gradient(&self, i: usize, f: &[f64]) -> Vector<D> {
        let fi = f[i];
        let mut g = Vector::<D>::zeros();
        for (&j, c) in self.neighbours(i).iter().zip(self.gradient_coefficients(i)) {
            g += c * (f[j as usize] - fi);
        }
        g
    }

    /// `∇²f` at particle `i`: `Σ_j (C3j + C4j) (f_j − f_i)`.
    pub fn laplacian(&self, i: usize, f: &[f64]) -> f64 {
        let fi = f[i];
        let mut l = 0.0;
        for (&j, c) in self
            .neighbours(i)
            .iter()
            .zip(self.laplacian_coefficients(i))
        {
            l += c * (f[j as usize] - fi);
        }
        l
    }

    /// `(1/ρ) ∇p` at particle `i` by paper Eq. 12: `Σ_j (C1j, C2j) (p_j − p_i) / ρ̄_ij`,
    /// `ρ̄_ij = (ρ_i + ρ_j)/2`.
    pub fn gradient_over_density(&self, i: usize, p: &[f64], rho: &[f64]) -> Vector<D> {
        let (pi, ri) = (p[i], rho[i]);
        let mut g = Vector::<D>::zeros();
        for (&j, c) in self.neighbours(i).iter().zip(self.gradient_coefficients(i)) {
            let j = j as usize;
            g += c * ((p[j] - pi) * 2.0 / (ri + rho[j]));
        }
        g
    }

    /// `∇·v` at particle `i` over the neighbours `keep` selects, renormalised to be exact for
    /// a linear velocity field: with `M = Σ G_j h_jᵀ` and `T = Σ G_j (v_j − v_i)ᵀ` over the
    /// kept neighbours (`h_j = x_j − x_i`), `tr(M⁻¹ T)` (a fit over every neighbour has
    /// `M = I`, Eq. 8's consistency, and gives `tr T`). Where `M⁻¹` has an entry above 4 (a
    /// direction keeping less than a quarter of its weight) or `M` is singular, the plain
    /// `tr T`. `points` are the positions the stencils were fitted at.
    pub fn renormalised_divergence(
        &self,
        i: usize,
        points: &[Vector<D>],
        velocity: &impl Fn(usize) -> Vector<D>,
        keep: impl Fn(usize) -> bool,
    ) -> f64 {
        let vi = velocity(i);
        let mut m = SMatrix::<f64, D, D>::zeros();
        let mut t = SMatrix::<f64, D, D>::zeros();
        for (&j, g) in self.neighbours(i).iter().zip(self.gradient_coefficients(i)) {
            let j = j as usize;
            if !keep(j) {
                continue;
            }
            m += g * (points[j] - points[i]).transpose();
            t += g * (velocity(j) - vi).transpose();
        }
        match m.try_inverse() {
            Some(inv) if inv.iter().all(|e| libm::fabs(*e) <= 4.0) => (inv * t).trace(),
            _ => t.trace(),
        }
    }

    /// `∇·((1/ρ) ∇p)` at particle `i` by paper Eq. 13: `Σ_j (C3j + C4j) (p_j − p_i) / ρ̄_ij`.
    pub fn laplacian_over_density(&self, i: usize, p: &[f64], rho: &[f64]) -> f64 {
        let (pi, ri) = (p[i], rho[i]);
        let mut l = 0.0;
        for (&j, c) in self
            .neighbours(i)
            .iter()
            .zip(self.laplacian_coefficients(i))
        {
            let j = j as usize;
            l += c * (p[j] - pi) * 2.0 / (ri + rho[j]);
        }
        l
    }
}

/// Which neighbours a particle's fit uses, and (optionally) its own orthant tolerance: what
/// [`GfdOperator::fit_with`] asks of the caller. A closure `Fn(i, j, |r_ij|) -> bool` is one,
/// with the settings' tolerance for every row.
pub trait Selection: Sync {
    /// Whether neighbour `j` at distance `r` takes part in the fit of particle `i`.
    fn keep(&self, i: usize, j: usize, r: f64) -> bool;
    /// The orthant tolerance (L0) of particle `i`'s fit; `None`:
    /// [`GfdSettings::orthant_tolerance`].
    fn orthant_tolerance(&self, _i: usize) -> Option<f64> {
        None
    }
}

impl<F: Fn(usize, usize, f64) -> bool + Sync> Selection for F {
    fn keep(&self, i: usize, j: usize, r: f64) -> bool {
        self(i, j, r)
    }
}

/// Rows `first..first + kind.len()` of the operator's tables, borrowed apart from the rest.
struct Block<'b, const D: usize> {
    first: usize,
    stride: usize,
    entries: &'b mut [u32],
    row_len: &'b mut [u16],
    gradient: &'b mut [Vector<D>],
    laplacian: &'b mut [f64],
    kind: &'b mut [StencilKind],
    support: &'b mut [f64],
}

impl<const D: usize> Block<'_, D> {
    fn len(&self) -> usize {
        self.kind.len()
    }

    /// The first `rows` rows and the rest.
    #[cfg(feature = "std")]
    fn split(self, rows: usize) -> (Self, Self) {
        let cut = rows * self.stride;
        let (e0, e1) = self.entries.split_at_mut(cut);
        let (l0, l1) = self.row_len.split_at_mut(rows);
        let (g0, g1) = self.gradient.split_at_mut(cut);
        let (c0, c1) = self.laplacian.split_at_mut(cut);
        let (k0, k1) = self.kind.split_at_mut(rows);
        let (s0, s1) = self.support.split_at_mut(rows);
        let stride = self.stride;
        (
            Block {
                first: self.first,
                stride,
                entries: e0,
                row_len: l0,
                gradient: g0,
                laplacian: c0,
                kind: k0,
                support: s0,
            },
            Block {
                first: self.first + rows,
                stride,
                entries: e1,
                row_len: l1,
                gradient: g1,
                laplacian: c1,
                kind: k1,
                support: s1,
            },
        )
    }
}

/// What every row's fit reads.
struct Fits<'f, 'g, 'a, const D: usize, K> {
    settings: &'f GfdSettings,
    grid: &'f Grid<'g, 'a, D>,
    points: &'f [Vector<D>],
    keep: &'f K,
}

impl<const D: usize, K: Selection> Fits<'_, '_, '_, D, K> {
    /// Fit the rows of `block` in order.
    fn serial(&self, mut block: Block<'_, D>) -> Result<GfdReport, KernelError> {
        let mut report = GfdReport::default();
        for local in 0..block.len() {
            let kind = self.fit_particle(&mut block, local)?;
            report.count(kind);
            block.kind[local] = kind;
        }
        Ok(report)
    }

    /// Fit the rows of `block` on the current rayon pool: halves fitted by `rayon::join` down
    /// to blocks of [`PARALLEL_GRAIN`] rows. An error is the one of the lowest failing block.
    #[cfg(feature = "std")]
    fn parallel(&self, block: Block<'_, D>) -> Result<GfdReport, KernelError> {
        if block.len() <= PARALLEL_GRAIN {
            return self.serial(block);
        }
        let half = block.len() / 2;
        let (low, high) = block.split(half);
        let (a, b) = rayon::join(|| self.parallel(low), || self.parallel(high));
        Ok(a?.merged(b?))
    }

    fn fit_particle(
        &self,
        block: &mut Block<'_, D>,
        local: usize,
    ) -> Result<StencilKind, KernelError> {
        let s = self.settings;
        let i = block.first + local;
        let mut re = s.support;
        let mut growth = 0u32;
        loop {
            if self.fit_row(block, local, re, true) {
                block.support[local] = re;
                return Ok(if growth == 0 {
                    StencilKind::SecondOrder
                } else {
                    StencilKind::Enlarged
                });
            }
            if re >= s.max_support {
                break;
            }
            growth += 1;
            // Multiply rather than accumulate, so the last radius tried is max_support exactly.
            re = (s.support + f64::from(growth) * s.support_step).min(s.max_support);
            let stride = block.stride;
            self.grid.fill_row(
                self.points,
                i,
                re,
                &mut block.entries[local * stride..(local + 1) * stride],
                &mut block.row_len[local],
            )?;
        }
        block.support[local] = re;
        if self.fit_row(block, local, re, false) {
            Ok(StencilKind::FirstOrder)
        } else {
            let start = local * block.stride;
            let n = block.row_len[local] as usize;
            block.gradient[start..start + n].fill(Vector::<D>::zeros());
            block.laplacian[start..start + n].fill(0.0);
            Ok(StencilKind::Degenerate)
        }
    }

    /// Fit row `local` of `block` at support `re`; second order when `second`, else first
    /// order. Writes the coefficients and returns true when the fit is valid.
    fn fit_row(&self, block: &mut Block<'_, D>, local: usize, re: f64, second: bool) -> bool {
        let start = local * block.stride;
        let n = block.row_len[local] as usize;
        let i = block.first + local;
        let out = Outputs {
            gradient: &mut block.gradient[start..start + n],
            laplacian: &mut block.laplacian[start..start + n],
        };
        let fit = Fit {
            settings: self.settings,
            re,
            index: i,
            centre: &self.points[i],
            points: self.points,
            row: &block.entries[start..start + n],
            keep: self.keep,
        };
        match (D, second) {
            (1, true) => fit.solve::<2>(out),
            (2, true) => fit.solve::<5>(out),
            (3, true) => fit.solve::<9>(out),
            (1, false) => fit.solve::<1>(out),
            (2, false) => fit.solve::<2>(out),
            (3, false) => fit.solve::<3>(out),
            _ => false,
        }
    }
}

/// Rows per block below which the parallel fit stops splitting.
#[cfg(feature = "std")]
const PARALLEL_GRAIN: usize = 512;

struct Outputs<'o, const D: usize> {
    gradient: &'o mut [Vector<D>],
    laplacian: &'o mut [f64],
}

struct Fit<'f, const D: usize, K> {
    settings: &'f GfdSettings,
    re: f64,
    index: usize,
    centre: &'f Vector<D>,
    points: &'f [Vector<D>],
    row: &'f [u32],
    keep: &'f K,
}

impl<const D: usize, K: Selection> Fit<'_, D, K> {
    /// Taylor row of scaled offset `h` with `M` unknowns: first derivatives, then (if `M > D`)
    /// the pure second derivatives `h_k²/2`, then the mixed ones `h_k h_l`.
    #[inline]
    fn taylor<const M: usize>(h: &Vector<D>) -> SVector<f64, M> {
        let mut a = SVector::<f64, M>::zeros();
        let mut t = 0;
        for k in 0..D.min(M) {
            a[t] = h[k];
            t += 1;
        }
        if M > D {
            for k in 0..D {
                a[t] = 0.5 * h[k] * h[k];
                t += 1;
            }
            for k in 0..D {
                for l in k + 1..D {
                    a[t] = h[k] * h[l];
                    t += 1;
                }
            }
        }
        a
    }

    /// Solve the weighted least-squares fit with `M` unknowns and write the coefficients.
    fn solve<const M: usize>(&self, out: Outputs<'_, D>) -> bool {
        let s = self.settings;
        let inv_l0 = 1.0 / s.spacing;
        let second = M > D;
        let mut moment = SMatrix::<f64, M, M>::zeros();
        let orthant_tolerance = self
            .keep
            .orthant_tolerance(self.index)
            .unwrap_or(s.orthant_tolerance);
        let mut orthants = 0u8;
        let mut used = 0usize;
        let floor = s.weight_floor * s.spacing;
        // The first pass keeps each neighbour's w² in its Laplacian slot for the second.
        for (&j, w2) in self.row.iter().zip(out.laplacian.iter_mut()) {
            let offset = self.points[j as usize] - self.centre;
            let r = offset.norm();
            let w = if self.keep.keep(self.index, j as usize, r) {
                // The fit weight (method notes §1), held at its value at the floor for a
                // neighbour closer than that; a coincident one still counts nothing.
                let r_fit = if r > 1e-12 * s.spacing {
                    r.max(floor)
                } else {
                    r
                };
                s.weight.weight(r_fit, self.re, s.spacing)
            } else {
                0.0
            };
            *w2 = w * w;
            if w == 0.0 {
                continue;
            }
            used += 1;
            // Orthant of the offset; a neighbour on an axis (|h_k| ~ 0) lies in none, so a
            // one-sided stencil cannot pass for a two-sided one.
            let mut o = 0u8;
            let mut on_axis = false;
            for k in 0..D {
                let h = offset[k] * inv_l0;
                on_axis |= libm::fabs(h) < orthant_tolerance;
                if h > 0.0 {
                    o |= 1 << k;
                }
            }
            if !on_axis {
                orthants |= 1 << o;
            }
            let a = Self::taylor::<M>(&(offset * inv_l0));
            moment.ger(w * w, &a, &a, 1.0);
        }
        let all_orthants = ((1u16 << (1u16 << D)) - 1) as u8;
        if used < M + usize::from(second)
            || (second && s.require_orthants && orthants != all_orthants)
        {
            return false;
        }
        let Some(cholesky) = nalgebra::Cholesky::new(moment) else {
            return false;
        };
        let inverse = cholesky.inverse();
        let rcond = 1.0 / (moment.norm() * inverse.norm());
        if rcond.is_nan() || rcond < s.min_rcond {
            return false;
        }
        // Only D + 1 combinations of A⁻¹ are needed: its first D rows (the gradient) and the
        // sum of the rows of the pure second derivatives (the Laplacian); A is symmetric, so
        // rows are columns.
        let inv_l0_sq = inv_l0 * inv_l0;
        let mut lap_row = SVector::<f64, M>::zeros();
        if second {
            for k in D..2 * D {
                lap_row += inverse.column(k);
            }
        }
        for ((&j, g), l) in self
            .row
            .iter()
            .zip(out.gradient.iter_mut())
            .zip(out.laplacian.iter_mut())
        {
            let w2 = *l;
            if w2 == 0.0 {
                *g = Vector::<D>::zeros();
                continue;
            }
            let a = Self::taylor::<M>(&((self.points[j as usize] - self.centre) * inv_l0)) * w2;
            for k in 0..D {
                g[k] = inverse.column(k).dot(&a) * inv_l0;
            }
            *l = if second {
                lap_row.dot(&a) * inv_l0_sq
            } else {
                0.0
            };
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic pseudo-random number in [-1, 1) (splitmix64), to jitter lattices.
    fn jitter(seed: &mut u64) -> f64 {
        *seed = seed.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = *seed;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }

    struct Owned<const D: usize> {
        cell_start: std::vec::Vec<u32>,
        cell_entries: std::vec::Vec<u32>,
        particle_cell: std::vec::Vec<u32>,
        row_len: std::vec::Vec<u16>,
        rows: std::vec::Vec<u32>,
        gradient: std::vec::Vec<Vector<D>>,
        laplacian: std::vec::Vec<f64>,
        kind: std::vec::Vec<StencilKind>,
        support: std::vec::Vec<f64>,
    }

    impl<const D: usize> Owned<D> {
        fn new(sizes: BufferSizes) -> Self {
            Self {
                cell_start: std::vec![0; sizes.cell_start],
                cell_entries: std::vec![0; sizes.points],
                particle_cell: std::vec![0; sizes.points],
                row_len: std::vec![0; sizes.rows],
                rows: std::vec![0; sizes.entries],
                gradient: std::vec![Vector::<D>::zeros(); sizes.entries],
                laplacian: std::vec![0.0; sizes.entries],
                kind: std::vec![StencilKind::default(); sizes.rows],
                support: std::vec![0.0; sizes.rows],
            }
        }
        fn buffers(&mut self) -> GfdBuffers<'_, D> {
            GfdBuffers {
                cell_start: self.cell_start.as_mut_slice().into(),
                cell_entries: self.cell_entries.as_mut_slice().into(),
                particle_cell: self.particle_cell.as_mut_slice().into(),
                row_len: self.row_len.as_mut_slice().into(),
                rows: self.rows.as_mut_slice().into(),
                gradient: self.gradient.as_mut_slice().into(),
                laplacian: self.laplacian.as_mut_slice().into(),
                kind: self.kind.as_mut_slice().into(),
                support: self.support.as_mut_slice().into(),
            }
        }
    }

    fn jittered_lattice<const D: usize>(n: usize, l0: f64, noise: f64) -> std::vec::Vec<Vector<D>> {
        let mut seed = 7u64;
        let total = n.pow(D as u32);
        (0..total)
            .map(|mut k| {
                let mut p = Vector::<D>::zeros();
                for c in 0..D {
                    p[c] = (k % n) as f64 * l0 + noise * l0 * jitter(&mut seed);
                    k /= n;
                }
                p
            })
            .collect()
    }

    /// A quadratic is reproduced exactly (to round-off) by a second-order stencil, on any
    /// irregular distribution: the defining property of the consistent operator.
    fn quadratic_exactness<const D: usize>(n: usize) {
        let l0 = 0.05;
        let points = jittered_lattice::<D>(n, l0, 0.2);
        let settings = GfdSettings::standard::<D>(l0);
        let domain = Aabb::around(&points).unwrap().expanded(l0);
        let sizes = GfdBuffers::<D>::sizes(&domain, &settings, points.len(), 160).unwrap();
        let mut owned = Owned::<D>::new(sizes);
        let mut gfd = GfdOperator::new(domain, settings, owned.buffers()).unwrap();
        let report = gfd.update(&points, points.len()).unwrap();
        // f = Σ_k (k+1) x_k² + Σ_k x_k + x_0 x_{D-1}: ∇²f = 2 Σ (k+1) (+ 0 from the mixed term).
        let f: std::vec::Vec<f64> = points
            .iter()
            .map(|p| {
                (0..D)
                    .map(|k| (k + 1) as f64 * p[k] * p[k] + p[k])
                    .sum::<f64>()
                    + p[0] * p[D - 1]
            })
            .collect();
        let lap_exact: f64 =
            (0..D).map(|k| 2.0 * (k + 1) as f64).sum::<f64>() + if D == 1 { 2.0 } else { 0.0 };
        let mut checked = 0;
        for (i, p) in points.iter().enumerate() {
            match gfd.stencil_kind(i) {
                StencilKind::SecondOrder | StencilKind::Enlarged => {}
                _ => continue,
            }
            checked += 1;
            let lap = gfd.laplacian(i, &f);
            assert!(
                (lap - lap_exact).abs() < 1e-7,
                "D={D} i={i}: {lap} vs {lap_exact}"
            );
            let g = gfd.gradient(i, &f);
            for k in 0..D {
                let mut exact = 2.0 * (k + 1) as f64 * p[k] + 1.0;
                if k == 0 {
                    exact += p[D - 1];
                }
                if k == D - 1 {
                    exact += p[0];
                }
                assert!(
                    (g[k] - exact).abs() < 1e-9,
                    "D={D} i={i} k={k}: {} vs {exact}",
                    g[k]
                );
            }
        }
        assert_eq!(
            checked,
            report.second_order + report.enlarged,
            "report counts the stencils it fitted"
        );
        assert!(checked > points.len() / 3, "{report:?}");
    }

    #[test]
    fn quadratics_are_exact_in_1d_2d_3d() {
        quadratic_exactness::<1>(40);
        quadratic_exactness::<2>(14);
        quadratic_exactness::<3>(7);
    }

    #[test]
    fn edge_particles_fall_back_to_first_order_and_stay_linear_exact() {
        // A regular 2D lattice: edge rows have no neighbour across the edge, so every growth of
        // the support fails the quadrant test and they fall back to a first-order fit.
        let l0 = 0.1;
        let n = 10;
        let points = jittered_lattice::<2>(n, l0, 0.0);
        let settings = GfdSettings::standard::<2>(l0);
        let domain = Aabb::around(&points).unwrap().expanded(l0);
        let sizes = GfdBuffers::<2>::sizes(&domain, &settings, points.len(), 64).unwrap();
        let mut owned = Owned::<2>::new(sizes);
        let mut gfd = GfdOperator::new(domain, settings, owned.buffers()).unwrap();
        let report = gfd.update(&points, points.len()).unwrap();
        let edge = 4 * (n - 1);
        assert_eq!(report.first_order, edge, "{report:?}");
        assert_eq!(report.second_order + report.enlarged, n * n - edge);
        assert_eq!(report.degenerate, 0);
        assert_eq!(gfd.stencil_kind(0), StencilKind::FirstOrder);
        assert_eq!(gfd.support(0), settings.max_support);
        // A linear field is exact at first order.
        let f: std::vec::Vec<f64> = points.iter().map(|p| 3.0 * p[0] - 2.0 * p[1]).collect();
        let g = gfd.gradient(0, &f);
        assert!(
            (g[0] - 3.0).abs() < 1e-10 && (g[1] + 2.0).abs() < 1e-10,
            "{g:?}"
        );
        assert_eq!(gfd.laplacian_coefficients(0).iter().sum::<f64>(), 0.0);
    }

    #[test]
    fn the_renormalised_divergence_of_half_a_stencil_is_exact_for_a_linear_field() {
        // A particle inside a jittered lattice, its neighbours cut to its own row and those
        // below (as a water particle under air keeps its own phase): the plain sum over them
        // reads about half the vertical gradient, the renormalised one all of it.
        let l0 = 0.1;
        let n = 9;
        let points = jittered_lattice::<2>(n, l0, 0.15);
        let settings = GfdSettings::standard::<2>(l0);
        let domain = Aabb::around(&points).unwrap().expanded(l0);
        let sizes = GfdBuffers::<2>::sizes(&domain, &settings, points.len(), 64).unwrap();
        let mut owned = Owned::<2>::new(sizes);
        let mut gfd = GfdOperator::new(domain, settings, owned.buffers()).unwrap();
        gfd.update(&points, points.len()).unwrap();
        let i = 4 * n + 4;
        // v = A x with ∇·v = tr A = 0.5 + 3 = 3.5 (mostly the vertical gradient) and a shear.
        let v = |j: usize| {
            let x = points[j];
            Vector::<2>::new(0.5 * x[0] + 0.5 * x[1], 2.0 * x[0] + 3.0 * x[1])
        };
        let all = gfd.renormalised_divergence(i, &points, &v, |_| true);
        assert!((all - 3.5).abs() < 1e-9, "whole stencil: {all}");
        let below = |j: usize| points[j][1] < points[i][1] + 0.5 * l0;
        let plain: f64 = gfd
            .neighbours(i)
            .iter()
            .zip(gfd.gradient_coefficients(i))
            .filter(|(j, _)| below(**j as usize))
            .map(|(&j, g)| g.dot(&(v(j as usize) - v(i))))
            .sum();
        let renormalised = gfd.renormalised_divergence(i, &points, &v, below);
        assert!(
            (renormalised - 3.5).abs() < 1e-9,
            "half stencil: {renormalised}"
        );
        assert!(
            (plain - 3.5).abs() > 0.5,
            "the plain half sum is off: {plain}"
        );
        println!("half stencil: plain {plain:.3}, renormalised {renormalised:.6}, exact 3.5");
        // One neighbour only: M is singular, the plain sum is kept.
        let first = gfd.neighbours(i)[0] as usize;
        let one = gfd.renormalised_divergence(i, &points, &v, |j| j == first);
        let c = gfd.gradient_coefficients(i)[0];
        assert!((one - c.dot(&(v(first) - v(i)))).abs() < 1e-12);
    }

    #[test]
    fn density_weighted_operators_match_eq_12_13_for_uniform_density() {
        let l0 = 0.1;
        let points = jittered_lattice::<2>(8, l0, 0.1);
        let settings = GfdSettings::standard::<2>(l0);
        let domain = Aabb::around(&points).unwrap().expanded(l0);
        let sizes = GfdBuffers::<2>::sizes(&domain, &settings, points.len(), 64).unwrap();
        let mut owned = Owned::<2>::new(sizes);
        let mut gfd = GfdOperator::new(domain, settings, owned.buffers()).unwrap();
        gfd.update(&points, points.len()).unwrap();
        let p: std::vec::Vec<f64> = points.iter().map(|r| r[0] * r[0] + r[1]).collect();
        let rho = std::vec![1000.0; points.len()];
        let i = 3 * 8 + 3;
        let g = gfd.gradient_over_density(i, &p, &rho) * 1000.0;
        assert!((g - gfd.gradient(i, &p)).norm() < 1e-9);
        let l = gfd.laplacian_over_density(i, &p, &rho) * 1000.0;
        assert!((l - gfd.laplacian(i, &p)).abs() < 1e-9);
        // Two densities: the pair weight is the arithmetic mean (Eq. 12).
        let mut rho2 = rho.clone();
        let j = gfd.neighbours(i)[0] as usize;
        rho2[j] = 1.0;
        let c = gfd.gradient_coefficients(i)[0];
        let delta =
            gfd.gradient_over_density(i, &p, &rho2) - gfd.gradient_over_density(i, &p, &rho);
        let expected = c * (p[j] - p[i]) * (1.0 / 500.5 - 1.0 / 1000.0);
        assert!((delta - expected).norm() < 1e-9 * expected.norm().max(1.0));
    }

    /// The largest |gradient coefficient| (in 1/L0) of the centre of a lattice with one extra
    /// point 0.01 L0 from it, and of the plain lattice's centre, with the given weight floor.
    fn near_neighbour_coefficients(floor: f64) -> (f64, f64) {
        let l0 = 0.1;
        let n = 9;
        let centre = (n / 2) * n + n / 2;
        let largest = |points: &[Vector<2>]| {
            let mut settings = GfdSettings::standard::<2>(l0);
            settings.weight_floor = floor;
            let domain = Aabb::around(points).unwrap().expanded(l0);
            let sizes = GfdBuffers::<2>::sizes(&domain, &settings, points.len(), 64).unwrap();
            let mut owned = Owned::<2>::new(sizes);
            let mut gfd = GfdOperator::new(domain, settings, owned.buffers()).unwrap();
            gfd.update(points, points.len()).unwrap();
            assert_eq!(gfd.stencil_kind(centre), StencilKind::SecondOrder);
            gfd.gradient_coefficients(centre)
                .iter()
                .map(|c| c.norm() * l0)
                .fold(0.0, f64::max)
        };
        let lattice = jittered_lattice::<2>(n, l0, 0.0);
        let mut crowded = lattice.clone();
        crowded.push(lattice[centre] + Vector::<2>::new(0.01 * l0, 0.0));
        (largest(&crowded), largest(&lattice))
    }

    #[test]
    fn the_weight_floor_bounds_a_near_neighbour_and_leaves_a_lattice_alone() {
        let (crowded, lattice) = near_neighbour_coefficients(0.0);
        let (crowded_floor, lattice_floor) = near_neighbour_coefficients(0.5);
        std::println!(
            "largest gradient weight (1/L0): lattice {lattice:.3}, with a point 0.01 L0 away {crowded:.3} (floor 0), {crowded_floor:.3} (floor 0.5)"
        );
        // No lattice neighbour is closer than L0: the floor changes nothing there.
        assert_eq!(lattice, lattice_floor);
        // Without the floor the point 0.01 L0 away takes over the fit (MPS weight 209 against
        // 1.1 for the nearest lattice points) and its gradient weight is 56 /L0 (0.36 /L0 on
        // the lattice); with it its fit weight is 3.2 and the largest gradient weight 0.36 /L0.
        assert!(crowded > 20.0, "without the floor: {crowded}");
        assert!(
            crowded_floor < 2.0 * lattice,
            "with the floor: {crowded_floor}"
        );
    }

    #[test]
    fn bad_settings_name_the_field() {
        let mut s = GfdSettings::standard::<2>(0.01);
        s.max_support = 0.5 * s.support;
        match s.validate() {
            Err(KernelError::InvalidSetting { field, .. }) => assert_eq!(field, "max_support"),
            other => panic!("{other:?}"),
        }
        s = GfdSettings::standard::<2>(0.01);
        s.weight_floor = 1.0;
        match s.validate() {
            Err(KernelError::InvalidSetting { field, .. }) => assert_eq!(field, "weight_floor"),
            other => panic!("{other:?}"),
        }
        s = GfdSettings::standard::<2>(f64::NAN);
        match s.validate() {
            Err(KernelError::InvalidSetting { field, .. }) => assert_eq!(field, "spacing"),
            other => panic!("{other:?}"),
        }
    }
}
