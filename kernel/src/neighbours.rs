//! Neighbour search: a cell-linked list over a fixed box and a bounded neighbour table.
//!
//! Points are binned by a counting sort into cells of a uniform grid (O(N + cells)); a row of the
//! neighbour table lists, for one particle, every other point closer than a radius. Within a
//! cell, points keep ascending index order and cells are visited in a fixed order, so rows are
//! deterministic. Rows hold at most `max_neighbours` entries; more is
//! [`KernelError::NeighbourOverflow`].

use crate::error::KernelError;
use crate::geometry::{Aabb, Point, Vector};
use crate::slots::Slots;

/// Storage of the cell list and the neighbour table.
#[derive(Debug)]
pub struct NeighbourBuffers<'a> {
    /// Start of each cell in `cell_entries`; `cells + 1` entries.
    pub cell_start: Slots<'a, u32>,
    /// Point indices sorted by cell; one per point.
    pub cell_entries: Slots<'a, u32>,
    /// Cell of each point; one per point.
    pub particle_cell: Slots<'a, u32>,
    /// Neighbour count of each row; one per row.
    pub row_len: Slots<'a, u16>,
    /// Neighbour indices, `max_neighbours` per row.
    pub rows: Slots<'a, u32>,
}

/// Cell-linked list and neighbour table over a fixed box.
#[derive(Debug)]
pub struct NeighbourSearch<'a, const D: usize> {
    grid: CellList<'a, D>,
    table: Table<'a>,
}

/// The binned points: a uniform grid and, per cell, its points in index order.
#[derive(Debug)]
struct CellList<'a, const D: usize> {
    domain: Aabb<D>,
    cell: f64,
    dims: [usize; D],
    cells: usize,
    binned: usize,
    cell_start: Slots<'a, u32>,
    cell_entries: Slots<'a, u32>,
    particle_cell: Slots<'a, u32>,
}

/// Rows of neighbour indices, `max_neighbours` slots each.
#[derive(Debug)]
struct Table<'a> {
    max_neighbours: usize,
    rows: usize,
    row_len: Slots<'a, u16>,
    entries: Slots<'a, u32>,
}

impl<'a, const D: usize> NeighbourSearch<'a, D> {
    /// Number of cells a grid of `cell_size` over `domain` has.
    pub fn cells_needed(domain: &Aabb<D>, cell_size: f64) -> Result<usize, KernelError> {
        if !(cell_size.is_finite() && cell_size > 0.0) {
            return Err(KernelError::InvalidSetting {
                field: "cell_size",
                value: cell_size,
                expected: "a finite length > 0",
            });
        }
        let mut cells = 1usize;
        for k in 0..D {
            let extent = domain.max[k] - domain.min[k];
            if !(extent.is_finite() && extent >= 0.0) {
                return Err(KernelError::InvalidSetting {
                    field: "domain",
                    value: extent,
                    expected: "a finite box with max >= min on every axis",
                });
            }
            let n = libm::floor(extent / cell_size) as usize + 1;
            cells = cells
                .checked_mul(n)
                .filter(|c| *c < u32::MAX as usize)
                .ok_or(KernelError::InvalidSetting {
                    field: "cell_size",
                    value: cell_size,
                    expected: "few enough cells to index with u32",
                })?;
        }
        Ok(cells)
    }

    /// A search over `domain` with cells of `cell_size` (m) and rows of at most
    /// `max_neighbours`. Points binned later must lie in `domain`.
    pub fn new(
        domain: Aabb<D>,
        cell_size: f64,
        max_neighbours: usize,
        buffers: NeighbourBuffers<'a>,
    ) -> Result<Self, KernelError> {
        let cells = Self::cells_needed(&domain, cell_size)?;
        let mut dims = [1usize; D];
        for (k, d) in dims.iter_mut().enumerate() {
            *d = libm::floor((domain.max[k] - domain.min[k]) / cell_size) as usize + 1;
        }
        if buffers.cell_start.len() < cells + 1 {
            return Err(KernelError::BufferLength {
                buffer: "cell_start",
                len: buffers.cell_start.len(),
                needed: cells + 1,
            });
        }
        if buffers.particle_cell.len() != buffers.cell_entries.len() {
            return Err(KernelError::BufferLength {
                buffer: "particle_cell",
                len: buffers.particle_cell.len(),
                needed: buffers.cell_entries.len(),
            });
        }
        if max_neighbours == 0 || max_neighbours > u16::MAX as usize {
            return Err(KernelError::InvalidSetting {
                field: "max_neighbours",
                value: max_neighbours as f64,
                expected: "1 ..= 65535",
            });
        }
        let needed = buffers.row_len.len() * max_neighbours;
        if buffers.rows.len() != needed {
            return Err(KernelError::BufferLength {
                buffer: "rows",
                len: buffers.rows.len(),
                needed,
            });
        }
        Ok(Self {
            grid: CellList {
                domain,
                cell: cell_size,
                dims,
                cells,
                binned: 0,
                cell_start: buffers.cell_start,
                cell_entries: buffers.cell_entries,
                particle_cell: buffers.particle_cell,
            },
            table: Table {
                max_neighbours,
                rows: 0,
                row_len: buffers.row_len,
                entries: buffers.rows,
            },
        })
    }

    /// The box the grid covers.
    pub fn domain(&self) -> &Aabb<D> {
        &self.grid.domain
    }

    /// Cell edge length (m).
    pub fn cell_size(&self) -> f64 {
        self.grid.cell
    }

    /// Row capacity.
    pub fn max_neighbours(&self) -> usize {
        self.table.max_neighbours
    }

    /// Number of rows built by the last [`build_rows`](Self::build_rows).
    pub fn rows(&self) -> usize {
        self.table.rows
    }

    /// Sort `points` into cells (counting sort, stable in index order).
    pub fn bin(&mut self, points: &[Vector<D>]) -> Result<(), KernelError> {
        self.table.rows = 0;
        self.grid.bin(points)
    }

    /// Call `visit(j, r_j − centre, |r_j − centre|)` for every binned point `j` closer than
    /// `radius` to `centre` (the centre's own point included, at distance 0). `points` must be
    /// the slice last binned.
    pub fn for_each_within<F: FnMut(usize, Vector<D>, f64)>(
        &self,
        points: &[Vector<D>],
        centre: &Vector<D>,
        radius: f64,
        visit: F,
    ) {
        self.grid.for_each_within(points, centre, radius, visit);
    }

    /// That `rows` rows over `points` (the slice last binned) fit the table; clears it.
    fn check_rows(&mut self, points: &[Vector<D>], rows: usize) -> Result<(), KernelError> {
        if rows > points.len() || points.len() != self.grid.binned {
            return Err(KernelError::RowsOutOfRange {
                rows,
                points: points.len().min(self.grid.binned),
            });
        }
        if rows > self.table.row_len.len() {
            return Err(KernelError::CapacityExceeded {
                capacity: self.table.row_len.len(),
            });
        }
        self.table.rows = 0;
        Ok(())
    }

    /// Fill rows `0..rows` with every other point closer than `radius`. Points past `rows`
    /// (mirror images, say) are found as neighbours but get no row of their own.
    pub fn build_rows(
        &mut self,
        points: &[Vector<D>],
        rows: usize,
        radius: f64,
    ) -> Result<(), KernelError> {
        self.check_rows(points, rows)?;
        for i in 0..rows {
            self.rebuild_row(points, i, radius)?;
        }
        self.table.rows = rows;
        Ok(())
    }

    /// [`build_rows`](Self::build_rows) with the rows split among the threads of the current
    /// rayon pool (`std` feature); the rows are the same as on one thread.
    #[cfg(feature = "std")]
    pub fn build_rows_parallel(
        &mut self,
        points: &[Vector<D>],
        rows: usize,
        radius: f64,
    ) -> Result<(), KernelError> {
        self.check_rows(points, rows)?;
        let stride = self.table.max_neighbours;
        let grid = Grid(&self.grid);
        fill_rows(
            &grid,
            points,
            radius,
            0,
            &mut self.table.entries[..rows * stride],
            &mut self.table.row_len[..rows],
        )?;
        self.table.rows = rows;
        Ok(())
    }

    /// Refill row `i` with every other point closer than `radius` (used to enlarge one
    /// particle's support). Returns the neighbour count.
    pub fn rebuild_row(
        &mut self,
        points: &[Vector<D>],
        i: usize,
        radius: f64,
    ) -> Result<usize, KernelError> {
        let stride = self.table.max_neighbours;
        let (grid, entries, row_len) = (
            Grid(&self.grid),
            &mut self.table.entries[i * stride..(i + 1) * stride],
            &mut self.table.row_len[i],
        );
        grid.fill_row(points, i, radius, entries, row_len)
    }

    /// The binned grid (read-only), the row entries and the row lengths, apart: for work that
    /// rebuilds disjoint rows at once (the GFD fits, on threads with `std`).
    pub(crate) fn split_rows(&mut self) -> (Grid<'_, 'a, D>, &mut [u32], &mut [u16], usize) {
        (
            Grid(&self.grid),
            &mut self.table.entries,
            &mut self.table.row_len,
            self.table.max_neighbours,
        )
    }

    /// The neighbours of particle `i` (row built by [`build_rows`](Self::build_rows)).
    #[inline]
    pub fn neighbours(&self, i: usize) -> &[u32] {
        let start = i * self.table.max_neighbours;
        &self.table.entries[start..start + self.table.row_len[i] as usize]
    }
}

/// Fill rows `first..first + lens.len()` (their slots `entries`), halving by `rayon::join`
/// down to blocks of 1024 rows; an error is the lowest failing block's.
#[cfg(feature = "std")]
fn fill_rows<const D: usize>(
    grid: &Grid<'_, '_, D>,
    points: &[Vector<D>],
    radius: f64,
    first: usize,
    entries: &mut [u32],
    lens: &mut [u16],
) -> Result<(), KernelError> {
    let rows = lens.len();
    if rows == 0 {
        return Ok(());
    }
    if rows <= 1024 {
        let stride = entries.len() / rows;
        for (k, (row, len)) in entries.chunks_mut(stride).zip(lens.iter_mut()).enumerate() {
            grid.fill_row(points, first + k, radius, row, len)?;
        }
        return Ok(());
    }
    let half = rows / 2;
    let stride = entries.len() / rows;
    let (e0, e1) = entries.split_at_mut(half * stride);
    let (l0, l1) = lens.split_at_mut(half);
    let (a, b) = rayon::join(
        || fill_rows(grid, points, radius, first, e0, l0),
        || fill_rows(grid, points, radius, first + half, e1, l1),
    );
    a.and(b)
}

/// Read access to the binned points, to fill rows.
pub(crate) struct Grid<'s, 'a, const D: usize>(&'s CellList<'a, D>);

impl<const D: usize> Grid<'_, '_, D> {
    /// Fill `row` (one row's slots) with every point other than `i` closer than `radius` to it,
    /// and `len` with the count.
    pub(crate) fn fill_row(
        &self,
        points: &[Vector<D>],
        i: usize,
        radius: f64,
        row: &mut [u32],
        len: &mut u16,
    ) -> Result<usize, KernelError> {
        let stride = row.len();
        let mut count = 0usize;
        self.0
            .for_each_within(points, &points[i], radius, |j, _, _| {
                if j != i {
                    if let Some(slot) = row.get_mut(count) {
                        *slot = j as u32;
                    }
                    count += 1;
                }
            });
        if count > stride {
            *len = 0;
            return Err(KernelError::NeighbourOverflow {
                index: i,
                count,
                capacity: stride,
            });
        }
        *len = count as u16;
        Ok(count)
    }
}

impl<const D: usize> CellList<'_, D> {
    fn cell_of(&self, index: usize, p: &Vector<D>) -> Result<usize, KernelError> {
        if !p.iter().all(|c| c.is_finite()) {
            return Err(KernelError::NonFinitePosition { index });
        }
        if !self.domain.contains(p) {
            return Err(KernelError::OutsideDomain {
                index,
                position: Point::from_vector(p),
            });
        }
        let mut linear = 0usize;
        for k in (0..D).rev() {
            let c = libm::floor((p[k] - self.domain.min[k]) / self.cell) as usize;
            linear = linear * self.dims[k] + c.min(self.dims[k] - 1);
        }
        Ok(linear)
    }

    fn bin(&mut self, points: &[Vector<D>]) -> Result<(), KernelError> {
        if points.len() > self.cell_entries.len() {
            return Err(KernelError::CapacityExceeded {
                capacity: self.cell_entries.len(),
            });
        }
        self.binned = 0;
        let n = self.cells;
        self.cell_start[..=n].fill(0);
        for (i, p) in points.iter().enumerate() {
            let c = self.cell_of(i, p)?;
            self.particle_cell[i] = c as u32;
            self.cell_start[c] += 1;
        }
        // Exclusive prefix sum: cell_start[c] = first slot of cell c.
        let mut sum = 0u32;
        for c in 0..n {
            let count = self.cell_start[c];
            self.cell_start[c] = sum;
            sum += count;
        }
        self.cell_start[n] = sum;
        // Scatter in index order; cell_start[c] advances to the end of cell c ...
        for i in 0..points.len() {
            let c = self.particle_cell[i] as usize;
            let slot = self.cell_start[c] as usize;
            self.cell_entries[slot] = i as u32;
            self.cell_start[c] += 1;
        }
        // ... which is the start of cell c + 1: shift back by one.
        for c in (1..=n).rev() {
            self.cell_start[c] = self.cell_start[c - 1];
        }
        self.cell_start[0] = 0;
        self.binned = points.len();
        Ok(())
    }

    fn for_each_within<F: FnMut(usize, Vector<D>, f64)>(
        &self,
        points: &[Vector<D>],
        centre: &Vector<D>,
        radius: f64,
        mut visit: F,
    ) {
        let rings = libm::ceil(radius / self.cell) as isize;
        let r2 = radius * radius;
        let mut lo = [0usize; D];
        let mut hi = [0usize; D];
        for k in 0..D {
            let c = libm::floor((centre[k] - self.domain.min[k]) / self.cell) as isize;
            let c = c.clamp(0, self.dims[k] as isize - 1);
            lo[k] = (c - rings).max(0) as usize;
            hi[k] = (c + rings).min(self.dims[k] as isize - 1) as usize;
        }
        // Odometer over the block of cells [lo, hi], x fastest.
        let mut at = lo;
        loop {
            let mut linear = 0usize;
            for k in (0..D).rev() {
                linear = linear * self.dims[k] + at[k];
            }
            let start = self.cell_start[linear] as usize;
            let end = self.cell_start[linear + 1] as usize;
            for &j in &self.cell_entries[start..end] {
                let j = j as usize;
                let offset = points[j] - centre;
                let d2 = offset.norm_squared();
                if d2 < r2 {
                    visit(j, offset, libm::sqrt(d2));
                }
            }
            let mut k = 0;
            loop {
                if k == D {
                    return;
                }
                if at[k] < hi[k] {
                    at[k] += 1;
                    break;
                }
                at[k] = lo[k];
                k += 1;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::vec;
    use std::vec::Vec;

    type Store = (Vec<u32>, Vec<u32>, Vec<u32>, Vec<u16>, Vec<u32>);

    fn search<const D: usize>(
        domain: Aabb<D>,
        cell: f64,
        n: usize,
        k: usize,
        store: &mut Store,
    ) -> NeighbourSearch<'_, D> {
        let cells = NeighbourSearch::<D>::cells_needed(&domain, cell).unwrap();
        *store = (
            vec![0; cells + 1],
            vec![0; n],
            vec![0; n],
            vec![0; n],
            vec![0; n * k],
        );
        NeighbourSearch::new(
            domain,
            cell,
            k,
            NeighbourBuffers {
                cell_start: store.0.as_mut_slice().into(),
                cell_entries: store.1.as_mut_slice().into(),
                particle_cell: store.2.as_mut_slice().into(),
                row_len: store.3.as_mut_slice().into(),
                rows: store.4.as_mut_slice().into(),
            },
        )
        .unwrap()
    }

    #[test]
    fn rows_match_brute_force_and_are_deterministic() {
        let mut seed = 1u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let points: Vec<Vector<2>> = (0..500)
            .map(|_| Vector::<2>::new(rnd(), 0.5 * rnd()))
            .collect();
        let domain = Aabb::new(Vector::<2>::zeros(), Vector::<2>::new(1.0, 0.5));
        let radius = 0.07;
        let mut store = Default::default();
        let mut s = search(domain, radius, points.len(), 128, &mut store);
        s.bin(&points).unwrap();
        s.build_rows(&points, points.len(), radius).unwrap();
        let first: Vec<Vec<u32>> = (0..points.len())
            .map(|i| s.neighbours(i).to_vec())
            .collect();
        for i in 0..points.len() {
            let mut brute: Vec<u32> = (0..points.len())
                .filter(|&j| j != i && (points[j] - points[i]).norm() < radius)
                .map(|j| j as u32)
                .collect();
            let mut row = s.neighbours(i).to_vec();
            row.sort_unstable();
            brute.sort_unstable();
            assert_eq!(row, brute, "row {i}");
        }
        // A wider radius than the cell size searches more rings.
        s.rebuild_row(&points, 0, 2.2 * radius).unwrap();
        let wide = (1..points.len())
            .filter(|&j| (points[j] - points[0]).norm() < 2.2 * radius)
            .count();
        assert_eq!(s.neighbours(0).len(), wide);
        // Same input, same rows, same order.
        s.bin(&points).unwrap();
        s.build_rows(&points, points.len(), radius).unwrap();
        for (i, row) in first.iter().enumerate() {
            assert_eq!(s.neighbours(i), row.as_slice());
        }
    }

    #[test]
    fn overflow_and_escape_are_typed_errors() {
        let points = [
            Vector::<1>::new(0.0),
            Vector::<1>::new(0.1),
            Vector::<1>::new(0.2),
        ];
        let domain = Aabb::new(Vector::<1>::new(0.0), Vector::<1>::new(1.0));
        let mut store = Default::default();
        let mut s = search(domain, 0.5, 3, 1, &mut store);
        s.bin(&points).unwrap();
        assert_eq!(
            s.build_rows(&points, 3, 0.5),
            Err(KernelError::NeighbourOverflow {
                index: 0,
                count: 2,
                capacity: 1
            })
        );
        let escaped = [Vector::<1>::new(0.0), Vector::<1>::new(1.5)];
        match s.bin(&escaped) {
            Err(KernelError::OutsideDomain { index: 1, position }) => {
                assert_eq!(position.coords(), &[1.5])
            }
            other => panic!("{other:?}"),
        }
        let nan = [Vector::<1>::new(f64::NAN)];
        assert_eq!(
            s.bin(&nan),
            Err(KernelError::NonFinitePosition { index: 0 })
        );
    }
}
