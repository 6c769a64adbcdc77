//! Sparse linear systems for the pressure Poisson equation: a fixed-capacity CSR matrix, the
//! [`LinearSolver`] trait, and a `no_std` BiCGSTAB with a Jacobi or ILU(0) preconditioner.
//!
//! The GFD pressure matrix is not symmetric, so conjugate gradients do not apply. The solvers
//! start from whatever `x` holds (the previous step's pressure: a warm start) and report
//! non-convergence as an error, never as a silent wrong answer.

use core::fmt;

use crate::error::KernelError;
use crate::slots::Slots;

/// Storage of a [`Csr`] matrix.
#[derive(Debug)]
pub struct CsrBuffers<'a> {
    /// Row starts, `rows + 1` entries.
    pub row_ptr: Slots<'a, u32>,
    /// Column of each stored entry; its length is the entry capacity.
    pub col: Slots<'a, u32>,
    /// Value of each stored entry; same length as `col`.
    pub val: Slots<'a, f64>,
}

#[cfg(feature = "std")]
impl CsrBuffers<'static> {
    /// Heap buffers for `rows` rows and `entries` stored entries.
    pub fn boxed(rows: usize, entries: usize) -> Self {
        Self {
            row_ptr: Slots::boxed(rows + 1, 0),
            col: Slots::boxed(entries, 0),
            val: Slots::boxed(entries, 0.0),
        }
    }
}

/// A compressed-sparse-row matrix of fixed capacity, filled row by row.
#[derive(Debug)]
pub struct Csr<'a> {
    rows: usize,
    b: CsrBuffers<'a>,
}

impl<'a> Csr<'a> {
    /// An empty matrix over `buffers`.
    pub fn new(buffers: CsrBuffers<'a>) -> Result<Self, KernelError> {
        if buffers.row_ptr.is_empty() {
            return Err(KernelError::BufferLength {
                buffer: "row_ptr",
                len: 0,
                needed: 1,
            });
        }
        if buffers.val.len() != buffers.col.len() {
            return Err(KernelError::BufferLength {
                buffer: "val",
                len: buffers.val.len(),
                needed: buffers.col.len(),
            });
        }
        let mut m = Self {
            rows: 0,
            b: buffers,
        };
        m.clear();
        Ok(m)
    }

    /// Remove every row.
    pub fn clear(&mut self) {
        self.rows = 0;
        self.b.row_ptr[0] = 0;
    }

    /// Number of rows so far.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Row capacity.
    pub fn row_capacity(&self) -> usize {
        self.b.row_ptr.len() - 1
    }

    /// Stored entries so far.
    pub fn nnz(&self) -> usize {
        self.b.row_ptr[self.rows] as usize
    }

    /// Append a row whose entries are written by `fill` into the free tail of the entry storage:
    /// `fill(cols, vals)` returns how many it wrote. Entries are then sorted by column.
    pub fn push_row<F>(&mut self, fill: F) -> Result<(), KernelError>
    where
        F: FnOnce(&mut [u32], &mut [f64]) -> Result<usize, KernelError>,
    {
        if self.rows == self.row_capacity() {
            return Err(KernelError::CapacityExceeded {
                capacity: self.row_capacity(),
            });
        }
        let start = self.nnz();
        let n = fill(&mut self.b.col[start..], &mut self.b.val[start..])?;
        let (cols, vals) = (
            &mut self.b.col[start..start + n],
            &mut self.b.val[start..start + n],
        );
        // Insertion sort: rows are short (≈ 10–50 entries) and nearly sorted.
        for k in 1..n {
            let (c, v) = (cols[k], vals[k]);
            let mut m = k;
            while m > 0 && cols[m - 1] > c {
                cols[m] = cols[m - 1];
                vals[m] = vals[m - 1];
                m -= 1;
            }
            cols[m] = c;
            vals[m] = v;
        }
        self.rows += 1;
        self.b.row_ptr[self.rows] = (start + n) as u32;
        Ok(())
    }

    /// A read-only view.
    pub fn view(&self) -> CsrView<'_> {
        let nnz = self.nnz();
        CsrView {
            row_ptr: &self.b.row_ptr[..=self.rows],
            col: &self.b.col[..nnz],
            val: &self.b.val[..nnz],
        }
    }
}

/// A borrowed CSR matrix (square; columns sorted within each row).
#[derive(Clone, Copy, Debug)]
pub struct CsrView<'m> {
    /// Row starts.
    pub row_ptr: &'m [u32],
    /// Columns.
    pub col: &'m [u32],
    /// Values.
    pub val: &'m [f64],
}

impl<'m> CsrView<'m> {
    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.row_ptr.len() - 1
    }

    /// The entries of row `i` as (columns, values).
    #[inline]
    pub fn row(&self, i: usize) -> (&'m [u32], &'m [f64]) {
        let (s, e) = (self.row_ptr[i] as usize, self.row_ptr[i + 1] as usize);
        (&self.col[s..e], &self.val[s..e])
    }

    /// `y = A x`.
    pub fn mul(&self, x: &[f64], y: &mut [f64]) {
        for (i, yi) in y.iter_mut().enumerate().take(self.rows()) {
            let (c, v) = self.row(i);
            *yi = c.iter().zip(v).map(|(&j, a)| a * x[j as usize]).sum();
        }
    }

    /// `‖b − A x‖₂`.
    pub fn residual_norm(&self, x: &[f64], b: &[f64]) -> f64 {
        let mut s = 0.0;
        for (i, bi) in b.iter().enumerate().take(self.rows()) {
            let (c, v) = self.row(i);
            let ax: f64 = c.iter().zip(v).map(|(&j, a)| a * x[j as usize]).sum();
            s += (bi - ax) * (bi - ax);
        }
        libm::sqrt(s)
    }
}

/// What a solve did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SolveInfo {
    /// Iterations taken (0 for a direct solver).
    pub iterations: u32,
    /// Final relative residual `‖b − A x‖ / ‖b‖` (absolute when `b = 0`).
    pub residual: f64,
}

/// Why a solve failed.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum SolveError {
    /// The iteration limit was reached.
    NotConverged {
        /// Iterations taken.
        iterations: u32,
        /// Relative residual reached.
        residual: f64,
    },
    /// The iteration broke down (a zero inner product).
    Breakdown {
        /// Iteration at which it happened.
        iteration: u32,
    },
    /// The preconditioner met a zero pivot at a row.
    ZeroPivot {
        /// The row.
        row: usize,
    },
    /// A NaN or infinity appeared.
    NonFinite,
    /// The system does not fit the solver's workspace.
    TooLarge {
        /// Rows asked for.
        rows: usize,
        /// Rows the workspace holds.
        capacity: usize,
    },
}

impl fmt::Display for SolveError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            SolveError::NotConverged {
                iterations,
                residual,
            } => write!(
                f,
                "pressure solver did not converge: relative residual {residual:.3e} after {iterations} iterations"
            ),
            SolveError::Breakdown { iteration } => {
                write!(f, "pressure solver broke down at iteration {iteration}")
            }
            SolveError::ZeroPivot { row } => {
                write!(f, "preconditioner met a zero pivot at row {row}")
            }
            SolveError::NonFinite => write!(f, "pressure solver produced a non-finite value"),
            SolveError::TooLarge { rows, capacity } => {
                write!(
                    f,
                    "system of {rows} rows exceeds the solver's capacity {capacity}"
                )
            }
        }
    }
}

impl core::error::Error for SolveError {}

/// Tolerance and iteration limit of an iterative solver.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SolverSettings {
    /// Stop when `‖b − A x‖ ≤ tolerance · ‖b‖`.
    pub tolerance: f64,
    /// Give up (with [`SolveError::NotConverged`]) after this many iterations.
    pub max_iterations: u32,
}

impl Default for SolverSettings {
    fn default() -> Self {
        Self {
            tolerance: 1e-8,
            max_iterations: 2000,
        }
    }
}

/// A solver of `A x = b`, starting from the `x` it is given.
pub trait LinearSolver {
    /// Solve in place; `x` holds the initial guess on entry and the solution on success.
    fn solve(&mut self, a: CsrView<'_>, b: &[f64], x: &mut [f64]) -> Result<SolveInfo, SolveError>;
}

impl<S: LinearSolver + ?Sized> LinearSolver for &mut S {
    fn solve(&mut self, a: CsrView<'_>, b: &[f64], x: &mut [f64]) -> Result<SolveInfo, SolveError> {
        (**self).solve(a, b, x)
    }
}

/// Preconditioner of [`BiCgStab`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum Preconditioner {
    /// Divide by the diagonal.
    Jacobi,
    /// Incomplete LU with the sparsity of `A` (default).
    #[default]
    Ilu0,
}

/// Work vectors of [`BiCgStab`]: eight of the row capacity, plus the ILU(0) factors (one per
/// matrix entry) and diagonal positions.
#[derive(Debug)]
pub struct BiCgStabBuffers<'a> {
    /// Eight vectors of `rows` entries each, back to back (`8 · rows`).
    pub vectors: Slots<'a, f64>,
    /// ILU(0) factor values, one per matrix entry (may be empty for Jacobi).
    pub factors: Slots<'a, f64>,
    /// Position of each row's diagonal entry (`rows`).
    pub diagonal: Slots<'a, u32>,
}

#[cfg(feature = "std")]
impl BiCgStabBuffers<'static> {
    /// Heap buffers for `rows` rows and `entries` matrix entries.
    pub fn boxed(rows: usize, entries: usize) -> Self {
        Self {
            vectors: Slots::boxed(8 * rows, 0.0),
            factors: Slots::boxed(entries, 0.0),
            diagonal: Slots::boxed(rows, 0),
        }
    }
}

/// Preconditioned BiCGSTAB (van der Vorst 1992), right-preconditioned, `no_std`, allocation-free.
#[derive(Debug)]
pub struct BiCgStab<'a> {
    /// Tolerance and iteration limit.
    pub settings: SolverSettings,
    /// Preconditioner.
    pub preconditioner: Preconditioner,
    capacity: usize,
    b: BiCgStabBuffers<'a>,
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

impl<'a> BiCgStab<'a> {
    /// A solver over `buffers` (its row capacity is `buffers.diagonal.len()`).
    pub fn new(
        settings: SolverSettings,
        preconditioner: Preconditioner,
        buffers: BiCgStabBuffers<'a>,
    ) -> Result<Self, KernelError> {
        let capacity = buffers.diagonal.len();
        if buffers.vectors.len() != 8 * capacity {
            return Err(KernelError::BufferLength {
                buffer: "vectors",
                len: buffers.vectors.len(),
                needed: 8 * capacity,
            });
        }
        if !(settings.tolerance > 0.0 && settings.tolerance < 1.0) {
            return Err(KernelError::InvalidSetting {
                field: "tolerance",
                value: settings.tolerance,
                expected: "a value in (0, 1)",
            });
        }
        Ok(Self {
            settings,
            preconditioner,
            capacity,
            b: buffers,
        })
    }

    /// Factor the preconditioner for `a`.
    fn factor(&mut self, a: &CsrView<'_>) -> Result<(), SolveError> {
        let n = a.rows();
        for i in 0..n {
            let (c, _) = a.row(i);
            let Ok(k) = c.binary_search(&(i as u32)) else {
                return Err(SolveError::ZeroPivot { row: i });
            };
            self.b.diagonal[i] = a.row_ptr[i] + k as u32;
        }
        match self.preconditioner {
            Preconditioner::Jacobi => {
                for i in 0..n {
                    let d = a.val[self.b.diagonal[i] as usize];
                    if d == 0.0 || !d.is_finite() {
                        return Err(SolveError::ZeroPivot { row: i });
                    }
                }
            }
            Preconditioner::Ilu0 => {
                let nnz = a.val.len();
                if self.b.factors.len() < nnz {
                    return Err(SolveError::TooLarge {
                        rows: nnz,
                        capacity: self.b.factors.len(),
                    });
                }
                let f = &mut self.b.factors[..nnz];
                f.copy_from_slice(a.val);
                // IKJ variant of ILU(0) on sorted rows (Saad, Alg. 10.4).
                for i in 1..n {
                    let (s, e) = (a.row_ptr[i] as usize, a.row_ptr[i + 1] as usize);
                    let mut kk = s;
                    while kk < e && (a.col[kk] as usize) < i {
                        let k = a.col[kk] as usize;
                        let pivot = f[self.b.diagonal[k] as usize];
                        if pivot == 0.0 {
                            return Err(SolveError::ZeroPivot { row: k });
                        }
                        f[kk] /= pivot;
                        let lik = f[kk];
                        // Row i ∩ row k beyond k: merge the two sorted column lists.
                        let (ks, ke) = (self.b.diagonal[k] as usize + 1, a.row_ptr[k + 1] as usize);
                        let (mut p, mut q) = (kk + 1, ks);
                        while p < e && q < ke {
                            match a.col[p].cmp(&a.col[q]) {
                                core::cmp::Ordering::Less => p += 1,
                                core::cmp::Ordering::Greater => q += 1,
                                core::cmp::Ordering::Equal => {
                                    f[p] -= lik * f[q];
                                    p += 1;
                                    q += 1;
                                }
                            }
                        }
                        kk += 1;
                    }
                }
                for i in 0..n {
                    let d = f[self.b.diagonal[i] as usize];
                    if d == 0.0 || !d.is_finite() {
                        return Err(SolveError::ZeroPivot { row: i });
                    }
                }
            }
        }
        Ok(())
    }

    /// `z = M⁻¹ r`.
    fn apply(
        preconditioner: Preconditioner,
        a: &CsrView<'_>,
        factors: &[f64],
        diagonal: &[u32],
        r: &[f64],
        z: &mut [f64],
    ) {
        let n = a.rows();
        match preconditioner {
            Preconditioner::Jacobi => {
                for i in 0..n {
                    z[i] = r[i] / a.val[diagonal[i] as usize];
                }
            }
            Preconditioner::Ilu0 => {
                // Forward: L y = r (unit lower), backward: U z = y.
                for i in 0..n {
                    let s = a.row_ptr[i] as usize;
                    let d = diagonal[i] as usize;
                    let mut acc = r[i];
                    for k in s..d {
                        acc -= factors[k] * z[a.col[k] as usize];
                    }
                    z[i] = acc;
                }
                for i in (0..n).rev() {
                    let e = a.row_ptr[i + 1] as usize;
                    let d = diagonal[i] as usize;
                    let mut acc = z[i];
                    for k in d + 1..e {
                        acc -= factors[k] * z[a.col[k] as usize];
                    }
                    z[i] = acc / factors[d];
                }
            }
        }
    }
}

impl LinearSolver for BiCgStab<'_> {
    fn solve(&mut self, a: CsrView<'_>, b: &[f64], x: &mut [f64]) -> Result<SolveInfo, SolveError> {
        let n = a.rows();
        if n > self.capacity {
            return Err(SolveError::TooLarge {
                rows: n,
                capacity: self.capacity,
            });
        }
        self.factor(&a)?;
        let pre = self.preconditioner;
        let (vectors, factors, diagonal) = (
            &mut self.b.vectors[..8 * n],
            &self.b.factors[..],
            &self.b.diagonal[..n],
        );
        bicgstab(&a, b, x, self.settings, vectors, |r, z| {
            Self::apply(pre, &a, factors, diagonal, r, z)
        })
    }
}

/// Right-preconditioned BiCGSTAB iterations on `A x = b` from the `x` given, with
/// `precondition(r, z)` computing `z = M⁻¹ r`; `work` holds at least `8 · rows` values.
/// Shared by [`BiCgStab`] and the multigrid-preconditioned solver of the `std` feature.
pub fn bicgstab<P>(
    a: &CsrView<'_>,
    b: &[f64],
    x: &mut [f64],
    settings: SolverSettings,
    work: &mut [f64],
    mut precondition: P,
) -> Result<SolveInfo, SolveError>
where
    P: FnMut(&[f64], &mut [f64]),
{
    let n = a.rows();
    if work.len() < 8 * n {
        return Err(SolveError::TooLarge {
            rows: n,
            capacity: work.len() / 8,
        });
    }
    let (r, rest) = work.split_at_mut(n);
    let (r_hat, rest) = rest.split_at_mut(n);
    let (p, rest) = rest.split_at_mut(n);
    let (v, rest) = rest.split_at_mut(n);
    let (s, rest) = rest.split_at_mut(n);
    let (t, rest) = rest.split_at_mut(n);
    let (y, rest) = rest.split_at_mut(n);
    let z = &mut rest[..n];
    let x = &mut x[..n];
    let b = &b[..n];

    let b_norm = libm::sqrt(dot(b, b));
    let scale = if b_norm > 0.0 { b_norm } else { 1.0 };
    let target = settings.tolerance * scale;
    a.mul(x, r);
    for i in 0..n {
        r[i] = b[i] - r[i];
    }
    let mut r_norm = libm::sqrt(dot(r, r));
    if !r_norm.is_finite() {
        return Err(SolveError::NonFinite);
    }
    if r_norm <= target {
        return Ok(SolveInfo {
            iterations: 0,
            residual: r_norm / scale,
        });
    }
    r_hat.copy_from_slice(r);
    p.fill(0.0);
    v.fill(0.0);
    let (mut rho, mut alpha, mut omega) = (1.0, 1.0, 1.0);
    for it in 1..=settings.max_iterations {
        let rho_new = dot(r_hat, r);
        if rho_new == 0.0 || !rho_new.is_finite() {
            return Err(SolveError::Breakdown { iteration: it });
        }
        let beta = (rho_new / rho) * (alpha / omega);
        rho = rho_new;
        for i in 0..n {
            p[i] = r[i] + beta * (p[i] - omega * v[i]);
        }
        precondition(p, y);
        a.mul(y, v);
        let denom = dot(r_hat, v);
        if denom == 0.0 || !denom.is_finite() {
            return Err(SolveError::Breakdown { iteration: it });
        }
        alpha = rho / denom;
        for i in 0..n {
            s[i] = r[i] - alpha * v[i];
        }
        let s_norm = libm::sqrt(dot(s, s));
        if s_norm <= target {
            for i in 0..n {
                x[i] += alpha * y[i];
            }
            return Ok(SolveInfo {
                iterations: it,
                residual: s_norm / scale,
            });
        }
        precondition(s, z);
        a.mul(z, t);
        let tt = dot(t, t);
        if tt == 0.0 || !tt.is_finite() {
            return Err(SolveError::Breakdown { iteration: it });
        }
        omega = dot(t, s) / tt;
        for i in 0..n {
            x[i] += alpha * y[i] + omega * z[i];
            r[i] = s[i] - omega * t[i];
        }
        r_norm = libm::sqrt(dot(r, r));
        if !r_norm.is_finite() {
            return Err(SolveError::NonFinite);
        }
        if r_norm <= target {
            return Ok(SolveInfo {
                iterations: it,
                residual: r_norm / scale,
            });
        }
        if omega == 0.0 {
            return Err(SolveError::Breakdown { iteration: it });
        }
    }
    Err(SolveError::NotConverged {
        iterations: settings.max_iterations,
        residual: r_norm / scale,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::vec;
    use std::vec::Vec;

    /// A non-symmetric convection–diffusion matrix on an m × m grid.
    fn matrix(m: usize, store: &mut (Vec<u32>, Vec<u32>, Vec<f64>)) -> Csr<'_> {
        let n = m * m;
        *store = (vec![0; n + 1], vec![0; 5 * n], vec![0.0; 5 * n]);
        let mut a = Csr::new(CsrBuffers {
            row_ptr: store.0.as_mut_slice().into(),
            col: store.1.as_mut_slice().into(),
            val: store.2.as_mut_slice().into(),
        })
        .unwrap();
        for i in 0..n {
            let (x, y) = (i % m, i / m);
            a.push_row(|c, v| {
                let mut k = 0;
                // Neighbours first, diagonal last: push_row must sort.
                for (dx, dy, w) in [
                    (1i64, 0i64, -1.3),
                    (-1, 0, -0.7),
                    (0, 1, -1.0),
                    (0, -1, -1.0),
                ] {
                    let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                    if nx >= 0 && ny >= 0 && (nx as usize) < m && (ny as usize) < m {
                        c[k] = (ny as usize * m + nx as usize) as u32;
                        v[k] = w;
                        k += 1;
                    }
                }
                c[k] = i as u32;
                v[k] = 4.1;
                Ok(k + 1)
            })
            .unwrap();
        }
        a
    }

    fn check(pre: Preconditioner) -> u32 {
        let m = 30;
        let n = m * m;
        let mut store = Default::default();
        let a = matrix(m, &mut store);
        let exact: Vec<f64> = (0..n).map(|i| ((i * 7) % 13) as f64 - 6.0).collect();
        let mut b = vec![0.0; n];
        a.view().mul(&exact, &mut b);
        let mut x = vec![0.0; n];
        let (mut vecs, mut fac, mut diag) = (vec![0.0; 8 * n], vec![0.0; 5 * n], vec![0u32; n]);
        let mut solver = BiCgStab::new(
            SolverSettings {
                tolerance: 1e-10,
                max_iterations: 500,
            },
            pre,
            BiCgStabBuffers {
                vectors: vecs.as_mut_slice().into(),
                factors: fac.as_mut_slice().into(),
                diagonal: diag.as_mut_slice().into(),
            },
        )
        .unwrap();
        let info = solver.solve(a.view(), &b, &mut x).unwrap();
        // Check the true residual, not the solver's word for it.
        let res = a.view().residual_norm(&x, &b) / libm::sqrt(dot(&b, &b));
        assert!(
            res < 1e-9,
            "{pre:?}: true residual {res:e}, reported {info:?}"
        );
        let err = x
            .iter()
            .zip(&exact)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-7, "{pre:?}: max error {err:e}");
        // A warm start from the solution needs no iteration.
        let again = solver.solve(a.view(), &b, &mut x).unwrap();
        assert!(again.iterations <= 1, "{again:?}");
        info.iterations
    }

    #[test]
    fn bicgstab_solves_a_nonsymmetric_system_with_both_preconditioners() {
        let jacobi = check(Preconditioner::Jacobi);
        let ilu = check(Preconditioner::Ilu0);
        assert!(ilu < jacobi, "ILU(0) {ilu} iterations, Jacobi {jacobi}");
    }

    #[test]
    fn iteration_limit_is_an_error() {
        let m = 30;
        let n = m * m;
        let mut store = Default::default();
        let a = matrix(m, &mut store);
        let b = vec![1.0; n];
        let mut x = vec![0.0; n];
        let (mut vecs, mut fac, mut diag) = (vec![0.0; 8 * n], vec![0.0; 5 * n], vec![0u32; n]);
        let mut solver = BiCgStab::new(
            SolverSettings {
                tolerance: 1e-12,
                max_iterations: 2,
            },
            Preconditioner::Jacobi,
            BiCgStabBuffers {
                vectors: vecs.as_mut_slice().into(),
                factors: fac.as_mut_slice().into(),
                diagonal: diag.as_mut_slice().into(),
            },
        )
        .unwrap();
        match solver.solve(a.view(), &b, &mut x) {
            Err(SolveError::NotConverged {
                iterations: 2,
                residual,
            }) => assert!(residual > 1e-12),
            other => panic!("{other:?}"),
        }
    }
}
