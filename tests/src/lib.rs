//! # cushion-cases
//!
//! The paper's validation cases as library functions: each builds its case on the kernel, runs
//! it, and returns what it measured (errors against the analytic or published reference, wall
//! time, particle counts) without judging it. The tests in `tests/` hold the results to the
//! tolerances of the issues; the `cushion` host prints and plots them.
#![deny(missing_docs)]

pub mod container;
pub mod laplacian;
pub mod layers;
pub mod probe;
pub mod slosh;
pub mod stability;
pub mod tank;
pub mod tube;

use cushion_kernel::settings::PpeSource;

/// The median of `v` (the mean of the middle two for an even count; NaN when empty).
pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// A PPE source from a command-line word: `density`, `div`, `relaxedA` or `mixedA` (A the α,
/// e.g. `mixed0.02`); `None` for anything else.
pub fn parse_source(word: &str) -> Option<PpeSource> {
    let alpha = |prefix: &str| word.strip_prefix(prefix).and_then(|a| a.parse().ok());
    match word {
        "density" => Some(PpeSource::Density),
        "div" => Some(PpeSource::Divergence),
        _ => alpha("mixed")
            .map(|alpha| PpeSource::Mixed { alpha })
            .or_else(|| alpha("relaxed").map(|alpha| PpeSource::RelaxedDensity { alpha })),
    }
}
