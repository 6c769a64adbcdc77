//! # cushion-kernel
//!
//! The solver kernel of Cushion: the two-phase Consistent Particle Method (2P-CPM) of Luo, Koh,
//! Bai and Gao, for water–air flows in which trapped air compresses.
//!
//! The kernel is `no_std` and never allocates. Every buffer it works on is handed in by the
//! caller at construction, through [`Slots`]: a borrowed slice (a `static` array on a
//! microcontroller, a stack array in a test) or, with the `std` feature, a boxed slice the kernel
//! owns. Capacities are fixed from then on; running out of one is an error value, never a panic.
//!
//! ## Layers
//! - [`particles`]: particle state as a structure of arrays.
//! - [`neighbours`]: a cell-linked list and a bounded neighbour table (O(N), deterministic).
//! - [`gfd`]: the generalized-finite-difference derivative operator (method notes §1): per
//!   particle and neighbour, the gradient and Laplacian coefficients of a weighted least-squares
//!   Taylor fit, with a validity test, adaptive support and a first-order fallback; plain and
//!   density-weighted operators (paper Eqs. 12–13).
//!
//! ## Dimension
//! The spatial dimension `D` is a const generic (`1`, `2`, or `3`): positions are
//! [`Vector<D>`](Vector), and the Taylor fit has `D + D(D+1)/2` unknowns (2 in 1D, 5 in 2D,
//! 9 in 3D). One code path serves every dimension.
//!
//! ## Units
//! SI throughout: metres, seconds, kilograms, pascals.
//!
//! ## Example
//! ```
//! use cushion_kernel::{Aabb, Vector, Slots};
//! use cushion_kernel::gfd::{GfdOperator, GfdBuffers, GfdSettings};
//!
//! // A 9 × 9 lattice, spacing 0.1 m, and f = x² + y² (∇²f = 4).
//! let l0 = 0.1;
//! let mut points = [Vector::<2>::zeros(); 81];
//! for (k, p) in points.iter_mut().enumerate() {
//!     *p = Vector::<2>::new((k % 9) as f64 * l0, (k / 9) as f64 * l0);
//! }
//! let settings = GfdSettings::standard::<2>(l0);
//! let domain = Aabb::new(Vector::<2>::new(-0.1, -0.1), Vector::<2>::new(0.9, 0.9));
//! let sizes = GfdBuffers::<2>::sizes(&domain, &settings, points.len(), 32).unwrap();
//! // Caller-owned storage (here on the stack).
//! let mut cell_start = [0u32; 256];
//! let mut cell_entries = [0u32; 81];
//! let mut particle_cell = [0u32; 81];
//! let mut row_len = [0u16; 81];
//! let mut rows = [0u32; 81 * 32];
//! let mut gradient = [Vector::<2>::zeros(); 81 * 32];
//! let mut laplacian = [0.0f64; 81 * 32];
//! let mut kind = [Default::default(); 81];
//! let mut support = [0.0f64; 81];
//! assert!(sizes.cell_start <= cell_start.len());
//! let buffers = GfdBuffers {
//!     cell_start: Slots::Borrowed(&mut cell_start),
//!     cell_entries: Slots::Borrowed(&mut cell_entries),
//!     particle_cell: Slots::Borrowed(&mut particle_cell),
//!     row_len: Slots::Borrowed(&mut row_len),
//!     rows: Slots::Borrowed(&mut rows),
//!     gradient: Slots::Borrowed(&mut gradient),
//!     laplacian: Slots::Borrowed(&mut laplacian),
//!     kind: Slots::Borrowed(&mut kind),
//!     support: Slots::Borrowed(&mut support),
//! };
//! let mut gfd = GfdOperator::new(domain, settings, buffers).unwrap();
//! gfd.update(&points, points.len()).unwrap();
//! let f: [f64; 81] = core::array::from_fn(|k| points[k].norm_squared());
//! let centre = 4 * 9 + 4;
//! assert!((gfd.laplacian(centre, &f) - 4.0).abs() < 1e-9);
//! ```
#![cfg_attr(not(any(feature = "std", test)), no_std)]
#![deny(unsafe_code)]
#![deny(missing_docs)]
#![warn(clippy::std_instead_of_core, clippy::alloc_instead_of_core)]

#[cfg(feature = "std")]
pub mod amg;
pub mod boundary;
pub mod density;
pub mod error;
#[cfg(feature = "std")]
pub mod faer_lu;
pub mod geometry;
pub mod gfd;
pub mod linsolve;
pub mod neighbours;
pub mod particles;
pub mod settings;
pub mod slots;
pub mod step;
pub mod storage;
pub mod weight;

pub use error::KernelError;
pub use geometry::{Aabb, Matrix, Point, Vector};
pub use slots::Slots;
