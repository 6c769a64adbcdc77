//! BiCGSTAB preconditioned by smoothed-aggregation algebraic multigrid (`std` feature).
//!
//! ILU(0)'s iterations double with each halving of the spacing (19 → 40 → 78 on the two-phase
//! dam break at 9.7 k → 38.6 k → 154.6 k particles), so its cost per step grows like N^1.5. A
//! multigrid V-cycle removes the long-wave error on coarse levels and keeps the iteration count
//! nearly flat. The hierarchy is built from the matrix alone and kept for a few solves (the GFD
//! matrix changes every step; see [`AmgSettings::rebuild_every`]):
//!
//! 1. strength: `j` is a strong neighbour of `i` if `|a_ij| ≥ θ √|a_ii a_jj|` (the symmetric
//!    scaling keeps water rows and air rows, 1000× apart, comparable);
//! 2. aggregation (Vaněk, Mandel & Brezina 1996): a node whose strong neighbours are all free
//!    starts an aggregate with them; the rest join a neighbouring aggregate or start their own;
//!    nodes with no strong neighbour (Dirichlet free-surface rows) stay out — the smoother solves
//!    them exactly;
//! 3. prolongation `P = (I − ω D⁻¹ A) P₀` from the piecewise-constant `P₀`, `ω = 4/(3ρ)` with ρ
//!    the Gershgorin bound of `D⁻¹A`; restriction `R = Pᵀ`; coarse operator `R A P` (Galerkin);
//! 4. down to at most [`AmgSettings::max_coarse`] rows, solved by a dense LU.
//!
//! The cycle is V(ν, ν) with forward Gauss–Seidel before and backward Gauss–Seidel after the
//! coarse correction: a fixed linear operator, as right-preconditioned BiCGSTAB needs. Unlike the
//! kernel's own solvers this one allocates (while setting up), so it is outside the
//! no-allocation guarantee, like [`crate::faer_lu`].

use std::vec::Vec;

use crate::linsolve::{CsrView, LinearSolver, SolveError, SolveInfo, SolverSettings, bicgstab};

/// Parameters of the multigrid hierarchy.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct AmgSettings {
    /// Strength threshold θ.
    pub strength: f64,
    /// Largest system solved directly on the coarsest level.
    pub max_coarse: usize,
    /// Most levels, the fine one included.
    pub max_levels: usize,
    /// Gauss–Seidel sweeps before and after each coarse correction (ν).
    pub sweeps: u32,
    /// Smooth the tentative prolongator (smoothed aggregation); off is plain aggregation.
    pub smooth_prolongator: bool,
    /// Build the hierarchy at least every `rebuild_every`-th solve and keep it in between (its
    /// coarse levels then lag the matrix by a few steps; the fine level's smoother always uses
    /// the current matrix), and at once when a solve takes more than 1.5× (+1) the iterations
    /// of the last solve with a fresh hierarchy. 1: at every solve. Default 10: on the 2P dam
    /// break at 38 640 particles (20 steps from rest) the solve took 67 / 54 / 47 ms with 1 / 4 /
    /// 10 at the same 4.4–4.5 iterations.
    pub rebuild_every: u32,
}

impl Default for AmgSettings {
    fn default() -> Self {
        Self {
            strength: 0.08,
            max_coarse: 100,
            max_levels: 12,
            sweeps: 1,
            smooth_prolongator: true,
            rebuild_every: 10,
        }
    }
}

/// An owned CSR matrix (columns not necessarily sorted).
#[derive(Debug, Default)]
struct Matrix {
    row_ptr: Vec<u32>,
    col: Vec<u32>,
    val: Vec<f64>,
}

impl Matrix {
    fn view(&self) -> CsrView<'_> {
        CsrView {
            row_ptr: &self.row_ptr,
            col: &self.col,
            val: &self.val,
        }
    }

    fn clear(&mut self) {
        self.row_ptr.clear();
        self.row_ptr.push(0);
        self.col.clear();
        self.val.clear();
    }

    fn end_row(&mut self) {
        self.row_ptr.push(self.col.len() as u32);
    }

    /// Add `x` at column `c` of the row being built (it started at entry `start`), merging a
    /// repeated column through `marker` (the entry of each column, `FREE` for none yet).
    fn accumulate(&mut self, marker: &mut [u32], start: usize, c: u32, x: f64) {
        let m = marker[c as usize];
        if m == FREE || (m as usize) < start {
            marker[c as usize] = self.col.len() as u32;
            self.col.push(c);
            self.val.push(x);
        } else {
            self.val[m as usize] += x;
        }
    }
}

/// One level's transfer to the next coarser one.
#[derive(Debug, Default)]
struct Level {
    /// Prolongation, fine rows × coarse columns.
    p: Matrix,
    /// Restriction `Pᵀ`.
    r: Matrix,
    /// The coarse operator `R A P`.
    coarse: Matrix,
    /// Position of each fine row's diagonal entry.
    diagonal: Vec<u32>,
    /// Fine-level residual.
    residual: Vec<f64>,
    /// Coarse-level correction and right-hand side.
    x: Vec<f64>,
    b: Vec<f64>,
}

/// The coarsest system: a dense LU with partial pivoting, or, where coarsening stalled on a
/// system too large for that, Gauss–Seidel sweeps.
#[derive(Debug, Default)]
struct Coarsest {
    n: usize,
    direct: bool,
    lu: Vec<f64>,
    pivot: Vec<usize>,
    diagonal: Vec<u32>,
}

impl Coarsest {
    fn factor(&mut self, a: &CsrView<'_>, max_direct: usize) -> Result<(), SolveError> {
        let n = a.rows();
        self.n = n;
        self.direct = n <= max_direct;
        if !self.direct {
            return diagonal_positions(a, &mut self.diagonal);
        }
        self.lu.clear();
        self.lu.resize(n * n, 0.0);
        self.pivot.clear();
        let mut scale = 0.0f64;
        for i in 0..n {
            let (c, v) = a.row(i);
            for (&j, &x) in c.iter().zip(v) {
                self.lu[i * n + j as usize] += x;
                scale = scale.max(x.abs());
            }
        }
        // A pivot below this is a (near-)singular coarse system: regularise rather than divide by
        // zero; the outer Krylov iteration corrects the small error this makes.
        let tiny = 1e-13 * scale.max(f64::MIN_POSITIVE);
        let lu = &mut self.lu;
        for k in 0..n {
            let mut best = k;
            for i in k + 1..n {
                if lu[i * n + k].abs() > lu[best * n + k].abs() {
                    best = i;
                }
            }
            self.pivot.push(best);
            if best != k {
                for j in 0..n {
                    lu.swap(k * n + j, best * n + j);
                }
            }
            if lu[k * n + k].abs() < tiny {
                lu[k * n + k] = if lu[k * n + k] < 0.0 { -tiny } else { tiny };
            }
            let d = lu[k * n + k];
            for i in k + 1..n {
                let l = lu[i * n + k] / d;
                lu[i * n + k] = l;
                if l != 0.0 {
                    for j in k + 1..n {
                        lu[i * n + j] -= l * lu[k * n + j];
                    }
                }
            }
        }
        Ok(())
    }

    fn solve(&self, a: &CsrView<'_>, b: &[f64], x: &mut [f64], sweeps: u32) {
        let n = self.n;
        if !self.direct {
            x[..n].fill(0.0);
            for _ in 0..2 * sweeps {
                gauss_seidel(a, &self.diagonal, b, x, true);
                gauss_seidel(a, &self.diagonal, b, x, false);
            }
            return;
        }
        x[..n].copy_from_slice(&b[..n]);
        for k in 0..n {
            x.swap(k, self.pivot[k]);
        }
        for i in 0..n {
            let row = &self.lu[i * n..i * n + i];
            x[i] -= row.iter().zip(&x[..i]).map(|(l, y)| l * y).sum::<f64>();
        }
        for i in (0..n).rev() {
            let row = &self.lu[i * n + i + 1..(i + 1) * n];
            let acc = x[i]
                - row
                    .iter()
                    .zip(&x[i + 1..n])
                    .map(|(u, y)| u * y)
                    .sum::<f64>();
            x[i] = acc / self.lu[i * n + i];
        }
    }
}

/// Set-up scratch, kept between solves.
#[derive(Debug, Default)]
struct Scratch {
    aggregate: Vec<u32>,
    strong: Vec<u32>,
    strong_ptr: Vec<u32>,
    marker: Vec<u32>,
    product: Matrix,
    next: Vec<u32>,
}

/// BiCGSTAB with a smoothed-aggregation AMG V-cycle as right preconditioner.
#[derive(Debug, Default)]
pub struct AmgBiCgStab {
    /// Tolerance and iteration limit of BiCGSTAB.
    pub settings: SolverSettings,
    /// Hierarchy parameters.
    pub amg: AmgSettings,
    levels: Vec<Level>,
    depth: usize,
    coarsest: Coarsest,
    work: Vec<f64>,
    scratch: Scratch,
    /// Solves since the hierarchy was built, the fine size it was built for, the iterations
    /// of the first solve with it and of the last solve.
    age: u32,
    built_for: usize,
    fresh_iterations: u32,
    last_iterations: u32,
    /// The initial guess of a solve with an old hierarchy, for its retry.
    guess: Vec<f64>,
}

const FREE: u32 = u32::MAX;

fn diagonal_positions(a: &CsrView<'_>, out: &mut Vec<u32>) -> Result<(), SolveError> {
    out.clear();
    for i in 0..a.rows() {
        let (s, e) = (a.row_ptr[i] as usize, a.row_ptr[i + 1] as usize);
        match (s..e).find(|&k| a.col[k] as usize == i) {
            Some(k) if a.val[k] != 0.0 && a.val[k].is_finite() => out.push(k as u32),
            _ => return Err(SolveError::ZeroPivot { row: i }),
        }
    }
    Ok(())
}

/// Aggregate the nodes of `a` (diagonal positions `diag`); returns the number of aggregates,
/// each node's in `s.aggregate` (`FREE` for a node left out).
fn aggregate(theta: f64, s: &mut Scratch, a: &CsrView<'_>, diag: &[u32]) -> usize {
    let n = a.rows();
    s.strong.clear();
    s.strong_ptr.clear();
    s.strong_ptr.push(0);
    for i in 0..n {
        let di = a.val[diag[i] as usize].abs();
        let (c, v) = a.row(i);
        for (&j, &x) in c.iter().zip(v) {
            let j = j as usize;
            if j != i && x.abs() >= theta * (di * a.val[diag[j] as usize].abs()).sqrt() {
                s.strong.push(j as u32);
            }
        }
        s.strong_ptr.push(s.strong.len() as u32);
    }
    let (strong, ptr, agg) = (&s.strong, &s.strong_ptr, &mut s.aggregate);
    let of = |i: usize| &strong[ptr[i] as usize..ptr[i + 1] as usize];
    agg.clear();
    agg.resize(n, FREE);
    let mut count = 0u32;
    // Pass 1: a node whose strong neighbours are all free takes them.
    for i in 0..n {
        let st = of(i);
        if agg[i] != FREE || st.is_empty() || st.iter().any(|&j| agg[j as usize] != FREE) {
            continue;
        }
        agg[i] = count;
        for &j in st {
            agg[j as usize] = count;
        }
        count += 1;
    }
    // Pass 2: join the aggregate of the strongest neighbour aggregated in pass 1.
    let first = count;
    for i in 0..n {
        if agg[i] != FREE {
            continue;
        }
        let (c, v) = a.row(i);
        let mut best: Option<(f64, u32)> = None;
        for (&j, &x) in c.iter().zip(v) {
            let g = agg[j as usize];
            if g == FREE || g >= first || !of(i).contains(&j) {
                continue;
            }
            if best.is_none_or(|(w, _)| x.abs() > w) {
                best = Some((x.abs(), g));
            }
        }
        if let Some((_, g)) = best {
            agg[i] = g;
        }
    }
    // Pass 3: what is left starts aggregates with its free strong neighbours.
    for i in 0..n {
        let st = of(i);
        if agg[i] != FREE || st.is_empty() {
            continue;
        }
        agg[i] = count;
        for &j in st {
            if agg[j as usize] == FREE {
                agg[j as usize] = count;
            }
        }
        count += 1;
    }
    count as usize
}

/// `P = (I − ω D⁻¹ A) P₀` from the aggregates (`ω = 0`: plain aggregation).
fn prolongator(
    a: &CsrView<'_>,
    diag: &[u32],
    smooth: bool,
    coarse: usize,
    s: &mut Scratch,
    p: &mut Matrix,
) {
    let n = a.rows();
    let omega = if smooth {
        let mut rho = 0.0f64;
        for (i, &d) in diag.iter().enumerate().take(n) {
            let (_, v) = a.row(i);
            rho = rho.max(v.iter().map(|x| x.abs()).sum::<f64>() / a.val[d as usize].abs());
        }
        4.0 / (3.0 * rho)
    } else {
        0.0
    };
    s.marker.clear();
    s.marker.resize(coarse, FREE);
    p.clear();
    for (i, &d) in diag.iter().enumerate().take(n) {
        let start = p.col.len();
        let mut add = |g: u32, x: f64| {
            if g != FREE {
                p.accumulate(&mut s.marker, start, g, x);
            }
        };
        add(s.aggregate[i], 1.0);
        if omega != 0.0 {
            let f = omega / a.val[d as usize];
            let (c, v) = a.row(i);
            for (&j, &x) in c.iter().zip(v) {
                add(s.aggregate[j as usize], -f * x);
            }
        }
        p.end_row();
    }
}

/// `out = left · right` (Gustavson), `right` with `columns` columns.
fn multiply(
    left: &CsrView<'_>,
    right: &CsrView<'_>,
    columns: usize,
    marker: &mut Vec<u32>,
    out: &mut Matrix,
) {
    marker.clear();
    marker.resize(columns, FREE);
    out.clear();
    for i in 0..left.rows() {
        let start = out.col.len();
        let (c, v) = left.row(i);
        for (&k, &x) in c.iter().zip(v) {
            let (rc, rv) = right.row(k as usize);
            for (&j, &y) in rc.iter().zip(rv) {
                out.accumulate(marker, start, j, x * y);
            }
        }
        out.end_row();
    }
}

/// `out = mᵀ` for `m` with `columns` columns.
fn transpose(m: &CsrView<'_>, columns: usize, next: &mut Vec<u32>, out: &mut Matrix) {
    out.row_ptr.clear();
    out.row_ptr.resize(columns + 1, 0);
    for &j in m.col {
        out.row_ptr[j as usize + 1] += 1;
    }
    for j in 0..columns {
        out.row_ptr[j + 1] += out.row_ptr[j];
    }
    out.col.clear();
    out.col.resize(m.col.len(), 0);
    out.val.clear();
    out.val.resize(m.col.len(), 0.0);
    next.clear();
    next.extend_from_slice(&out.row_ptr[..columns]);
    for i in 0..m.rows() {
        let (c, v) = m.row(i);
        for (&j, &x) in c.iter().zip(v) {
            let k = next[j as usize] as usize;
            out.col[k] = i as u32;
            out.val[k] = x;
            next[j as usize] += 1;
        }
    }
}

/// One forward or backward Gauss–Seidel sweep on `a x = b`.
fn gauss_seidel(a: &CsrView<'_>, diag: &[u32], b: &[f64], x: &mut [f64], forward: bool) {
    let mut sweep = |i: usize| {
        let (s, e) = (a.row_ptr[i] as usize, a.row_ptr[i + 1] as usize);
        let mut acc = b[i];
        for k in s..e {
            acc -= a.val[k] * x[a.col[k] as usize];
        }
        x[i] += acc / a.val[diag[i] as usize];
    };
    if forward {
        (0..a.rows()).for_each(&mut sweep);
    } else {
        (0..a.rows()).rev().for_each(&mut sweep);
    }
}

impl AmgBiCgStab {
    /// A solver; its hierarchy is built at the first solve.
    pub fn new(settings: SolverSettings, amg: AmgSettings) -> Self {
        Self {
            settings,
            amg,
            ..Self::default()
        }
    }

    /// Rows of each level of the last hierarchy, finest first.
    pub fn level_sizes(&self) -> Vec<usize> {
        let mut sizes: Vec<usize> = self.levels[..self.depth]
            .iter()
            .map(|l| l.p.row_ptr.len() - 1)
            .collect();
        sizes.push(self.coarsest.n);
        sizes
    }

    fn setup(&mut self, a: &CsrView<'_>) -> Result<(), SolveError> {
        let n = a.rows();
        let slower = self.last_iterations > self.fresh_iterations + self.fresh_iterations / 2 + 1;
        if self.age > 0
            && self.age < self.amg.rebuild_every.max(1)
            && self.built_for == n
            && !slower
        {
            self.age += 1;
            // Keep the hierarchy; only the fine level's diagonal moves with the matrix.
            return match self.levels.first_mut().filter(|_| self.depth > 0) {
                Some(level) => diagonal_positions(a, &mut level.diagonal),
                None => self.coarsest.factor(a, self.amg.max_coarse.max(1)),
            };
        }
        self.age = 0;
        let built = self.build(a);
        if built.is_ok() {
            self.age = 1;
            self.built_for = n;
        }
        built
    }

    fn build(&mut self, a: &CsrView<'_>) -> Result<(), SolveError> {
        let max_direct = self.amg.max_coarse.max(1);
        self.depth = 0;
        loop {
            let lvl = self.depth;
            if self.levels.len() <= lvl {
                self.levels.push(Level::default());
            }
            let (done, rest) = self.levels.split_at_mut(lvl);
            let view = if lvl == 0 {
                *a
            } else {
                done[lvl - 1].coarse.view()
            };
            let n = view.rows();
            if n <= self.amg.max_coarse || lvl + 1 >= self.amg.max_levels {
                return self.coarsest.factor(&view, max_direct);
            }
            let level = &mut rest[0];
            diagonal_positions(&view, &mut level.diagonal)?;
            let s = &mut self.scratch;
            let coarse = aggregate(self.amg.strength, s, &view, &level.diagonal);
            if coarse == 0 || coarse * 10 > n * 9 {
                // Coarsening stalled (e.g. nearly every row a Dirichlet row).
                return self.coarsest.factor(&view, max_direct);
            }
            prolongator(
                &view,
                &level.diagonal,
                self.amg.smooth_prolongator,
                coarse,
                s,
                &mut level.p,
            );
            transpose(&level.p.view(), coarse, &mut s.next, &mut level.r);
            multiply(
                &view,
                &level.p.view(),
                coarse,
                &mut s.marker,
                &mut s.product,
            );
            multiply(
                &level.r.view(),
                &s.product.view(),
                coarse,
                &mut s.marker,
                &mut level.coarse,
            );
            level.residual.clear();
            level.residual.resize(n, 0.0);
            level.x.clear();
            level.x.resize(coarse, 0.0);
            level.b.clear();
            level.b.resize(coarse, 0.0);
            self.depth += 1;
        }
    }

    /// `x = M⁻¹ b` by one V-cycle from the first of `levels` (whose matrix is `a`).
    fn cycle(
        levels: &mut [Level],
        coarsest: &Coarsest,
        sweeps: u32,
        a: &CsrView<'_>,
        b: &[f64],
        x: &mut [f64],
    ) {
        let Some((level, rest)) = levels.split_first_mut() else {
            coarsest.solve(a, b, x, sweeps);
            return;
        };
        let n = a.rows();
        x[..n].fill(0.0);
        for _ in 0..sweeps {
            gauss_seidel(a, &level.diagonal, b, x, true);
        }
        a.mul(x, &mut level.residual);
        for (r, bi) in level.residual.iter_mut().zip(&b[..n]) {
            *r = bi - *r;
        }
        level.r.view().mul(&level.residual, &mut level.b);
        let coarse = level.coarse.view();
        Self::cycle(rest, coarsest, sweeps, &coarse, &level.b, &mut level.x);
        let p = level.p.view();
        for (i, xi) in x.iter_mut().enumerate().take(n) {
            let (c, v) = p.row(i);
            *xi += c
                .iter()
                .zip(v)
                .map(|(&j, y)| y * level.x[j as usize])
                .sum::<f64>();
        }
        for _ in 0..sweeps {
            gauss_seidel(a, &level.diagonal, b, x, false);
        }
    }
}

impl LinearSolver for AmgBiCgStab {
    fn solve(&mut self, a: CsrView<'_>, b: &[f64], x: &mut [f64]) -> Result<SolveInfo, SolveError> {
        let n = a.rows();
        self.setup(&a)?;
        if self.age > 1 {
            self.guess.clear();
            self.guess.extend_from_slice(&x[..n]);
        }
        self.work.clear();
        self.work.resize(8 * n, 0.0);
        let mut work = core::mem::take(&mut self.work);
        let depth = self.depth;
        let sweeps = self.amg.sweeps;
        let (levels, coarsest) = (&mut self.levels[..depth], &self.coarsest);
        let result = bicgstab(&a, b, x, self.settings, &mut work, |r, z| {
            Self::cycle(levels, coarsest, sweeps, &a, r, z)
        });
        self.work = work;
        match &result {
            Ok(info) => {
                self.last_iterations = info.iterations;
                if self.age == 1 {
                    self.fresh_iterations = info.iterations;
                }
            }
            // A failed solve with an old hierarchy is retried with a fresh one.
            Err(_) if self.age > 1 => {
                self.age = 0;
                x[..n].copy_from_slice(&self.guess);
                return self.solve(a, b, x);
            }
            Err(_) => {}
        }
        result
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linsolve::{BiCgStab, BiCgStabBuffers, Csr, CsrBuffers, Preconditioner};

    /// The 5-point Poisson matrix on an m × m grid with Dirichlet boundary, plus a small
    /// convection term (non-symmetric) and a density jump of `ratio` in the upper half
    /// (coefficients 1/ρ̄ between neighbours, as the two-phase PPE).
    fn poisson(m: usize, ratio: f64) -> (Vec<u32>, Vec<u32>, Vec<f64>) {
        let n = m * m;
        let mut a = Csr::new(CsrBuffers::boxed(n, 5 * n)).unwrap();
        let rho = |r: usize| if r >= m / 2 { 1.0 / ratio } else { 1.0 };
        for i in 0..n {
            let (r, c) = (i / m, i % m);
            a.push_row(|cols, vals| {
                let mut k = 0;
                let mut diag = 0.0;
                let mut put = |j: usize, w: f64, k: &mut usize| {
                    cols[*k] = j as u32;
                    vals[*k] = -w;
                    *k += 1;
                };
                let neighbours = [
                    (r > 0).then(|| (i - m, r - 1)),
                    (r + 1 < m).then(|| (i + m, r + 1)),
                    (c > 0).then(|| (i - 1, r)),
                    (c + 1 < m).then(|| (i + 1, r)),
                ];
                for (idx, nb) in neighbours.iter().enumerate() {
                    let w_base = 2.0 / (1.0 / rho(r) + 1.0 / rho(nb.map_or(r, |x| x.1)));
                    let skew = if idx == 3 {
                        0.1
                    } else if idx == 2 {
                        -0.1
                    } else {
                        0.0
                    };
                    let w = w_base * (1.0 + skew);
                    diag += w;
                    if let Some((j, _)) = nb {
                        put(*j, w, &mut k);
                    }
                }
                cols[k] = i as u32;
                vals[k] = diag;
                Ok(k + 1)
            })
            .unwrap();
        }
        let v = a.view();
        (v.row_ptr.to_vec(), v.col.to_vec(), v.val.to_vec())
    }

    fn iterations(m: usize, ratio: f64, amg: bool) -> (u32, f64) {
        let (rp, c, v) = poisson(m, ratio);
        let a = CsrView {
            row_ptr: &rp,
            col: &c,
            val: &v,
        };
        let n = a.rows();
        let x_true: Vec<f64> = (0..n).map(|i| ((i * 7919) % 101) as f64 / 101.0).collect();
        let mut b = vec![0.0; n];
        a.mul(&x_true, &mut b);
        let mut x = vec![0.0; n];
        let settings = SolverSettings {
            tolerance: 1e-10,
            max_iterations: 5000,
        };
        let info = if amg {
            AmgBiCgStab::new(settings, AmgSettings::default())
                .solve(a, &b, &mut x)
                .unwrap()
        } else {
            BiCgStab::new(
                settings,
                Preconditioner::Ilu0,
                BiCgStabBuffers::boxed(n, v.len()),
            )
            .unwrap()
            .solve(a, &b, &mut x)
            .unwrap()
        };
        let err = x
            .iter()
            .zip(&x_true)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max);
        (info.iterations, err)
    }

    #[test]
    fn multigrid_iterations_stay_flat_where_ilu_grows() {
        for ratio in [1.0, 1000.0] {
            let mut amg = Vec::new();
            let mut ilu = Vec::new();
            for m in [32, 64, 128] {
                let (ia, ea) = iterations(m, ratio, true);
                let (ii, ei) = iterations(m, ratio, false);
                println!(
                    "ratio {ratio}, {m}²: AMG {ia} iterations (error {ea:.1e}), ILU(0) {ii} ({ei:.1e})"
                );
                // Both solve it (the residual test, not the error, is what stops them).
                assert!(ea < 1e-4 && ei < 1e-4);
                amg.push(ia);
                ilu.push(ii);
            }
            // Four times the unknowns: ILU(0) roughly doubles, the multigrid must not.
            assert!(ilu[2] >= 3 * ilu[0] / 2, "ILU {ilu:?}");
            assert!(amg[2] <= amg[0] + amg[0] / 2 + 2, "AMG {amg:?}");
            assert!(amg[2] < ilu[2], "AMG {amg:?} vs ILU {ilu:?}");
        }
    }

    #[test]
    fn hierarchy_coarsens() {
        let (rp, c, v) = poisson(64, 1.0);
        let a = CsrView {
            row_ptr: &rp,
            col: &c,
            val: &v,
        };
        let mut s = AmgBiCgStab::new(SolverSettings::default(), AmgSettings::default());
        let b = vec![1.0; a.rows()];
        let mut x = vec![0.0; a.rows()];
        s.solve(a, &b, &mut x).unwrap();
        let sizes = s.level_sizes();
        println!("levels {sizes:?}");
        assert_eq!(sizes[0], 4096);
        assert!(
            sizes.len() >= 3 && *sizes.last().unwrap() <= 100,
            "{sizes:?}"
        );
    }
}
