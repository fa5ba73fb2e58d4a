//! Warps, tabulated distributions, rejection sampling and MIS weights: the
//! tools that turn canonical uniform samples u ∈ [0,1)^d into samples of a
//! chosen density.
//!
//! Every warp is a triple with one naming scheme, as pbrt-v4's
//! `util/sampling.h` does: `sample_x(u) -> point`, `x_pdf(point) -> f32`
//! (density in a stated measure, 0 outside the support) and `invert_x(point)
//! -> u` where the inverse is natural. Each doc comment states the Jacobian
//! of the mapping — the transformation-of-densities rule
//! p_Y(y) = p_X(x) / |det J_T(x)| for y = T(x) — that the pdf follows from.
//!
//! Directions are in a local frame with z as the axis (normal) and
//! cos θ = w.z, as pbrt does. `u` components are expected in [0, 1) as f32
//! (the largest is 1 − 2⁻²⁴); every warp maps the extremes
//! {0, 2⁻²⁴, ½, 1 − 2⁻²⁴} into its support with a finite pdf.
//!
//! Decisions and citations are in `src/sampling/README.md`.

mod alias;
mod cone;
mod disk;
mod distribution1d;
mod distribution2d;
mod exponential;
mod hemisphere;
mod mis;
mod power;
mod rejection;
mod sphere;
mod triangle;

pub use alias::{AliasLanes, AliasSample, AliasTable};
pub use cone::{Cone, ConeSample, invert_uniform_cone, sample_uniform_cone, uniform_cone_pdf};
pub(crate) use disk::sin_cos_quarter_turn;
pub use disk::{
    invert_uniform_disk_concentric, invert_uniform_disk_polar, sample_uniform_disk_concentric,
    sample_uniform_disk_polar, uniform_disk_pdf,
};
pub use distribution1d::{ContinuousSample, DiscreteSample, Distribution1D};
pub use distribution2d::{Distribution2D, Sample2D};
pub use exponential::{exponential_pdf, invert_exponential, sample_exponential};
pub use hemisphere::{
    cosine_hemisphere_pdf, invert_cosine_hemisphere, invert_uniform_hemisphere,
    sample_cosine_hemisphere, sample_uniform_hemisphere, uniform_hemisphere_pdf,
};
pub use mis::{balance_heuristic, balance_heuristic_multi, power_heuristic, power_heuristic_multi};
pub use power::{invert_power, power_pdf, sample_power};
pub use rejection::{
    AcceptanceRate, RejectionSample, RejectionSampler, envelope_trial, unit_disk_trial,
};
pub use sphere::{invert_uniform_sphere, sample_uniform_sphere, uniform_sphere_pdf};
pub use triangle::{invert_uniform_triangle, sample_uniform_triangle, uniform_triangle_pdf};

/// Why a distribution or warp parameter was refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SamplingError {
    /// A tabulated distribution needs at least one value.
    #[error("a tabulated distribution needs at least one value")]
    Empty,
    /// A tabulated value is negative, NaN or infinite.
    #[error("value {value} at index {index} is negative or not finite")]
    InvalidValue {
        /// Position of the value in the input slice.
        index: usize,
        /// The value.
        value: f32,
    },
    /// The domain `[min, max]` is empty, reversed or not finite.
    #[error("domain [{min}, {max}] must be finite with min < max")]
    InvalidDomain {
        /// Lower end.
        min: f32,
        /// Upper end.
        max: f32,
    },
    /// A 2-D table's length is not `nu · nv`.
    #[error("a {nu}×{nv} table needs {} values, got {len}", nu * nv)]
    ShapeMismatch {
        /// Values given.
        len: usize,
        /// Columns.
        nu: usize,
        /// Rows.
        nv: usize,
    },
    /// A warp parameter is outside its valid range.
    #[error("{name} = {value} is outside its valid range {range}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// The value.
        value: f32,
        /// The valid range, as text.
        range: &'static str,
    },
}

/// A tabulated function or weight list must be non-empty, finite and
/// non-negative; the error names the first bad entry.
fn check_table(values: &[f32]) -> Result<(), SamplingError> {
    if values.is_empty() {
        return Err(SamplingError::Empty);
    }
    match values.iter().position(|v| !(v.is_finite() && *v >= 0.0)) {
        Some(index) => Err(SamplingError::InvalidValue {
            index,
            value: values[index],
        }),
        None => Ok(()),
    }
}

/// The largest f32 below 1 (1 − 2⁻²⁴): the top of the canonical sample
/// range [0, 1), which inverses clamp to.
pub const ONE_MINUS_EPSILON: f32 = 1.0 - f32::EPSILON / 2.0;

/// 1/π, 1/2π and 1/4π, used by several warps.
const INV_PI: f32 = std::f32::consts::FRAC_1_PI;
const INV_2PI: f32 = 0.5 * std::f32::consts::FRAC_1_PI;
const INV_4PI: f32 = 0.25 * std::f32::consts::FRAC_1_PI;

/// The azimuth φ of (x, y) in [0, 2π).
#[inline]
fn azimuth(x: f32, y: f32) -> f32 {
    let phi = y.atan2(x);
    if phi < 0.0 {
        phi + std::f32::consts::TAU
    } else {
        phi
    }
}

/// φ / 2π ∈ [0, 1), mapping a rounding up to 1 back to 0.
#[inline]
fn azimuth_to_unit(x: f32, y: f32) -> f32 {
    let t = azimuth(x, y) * INV_2PI;
    if t >= 1.0 { 0.0 } else { t }
}

/// Shared fixtures for the sampling tests: the extreme sample values, the
/// Šidák test count, and a deterministic uniform stream.
#[cfg(test)]
pub(crate) mod test_support {
    use glam::Vec2;

    pub use super::ONE_MINUS_EPSILON;

    /// u ∈ {0, 2⁻²⁴, ½, 1 − 2⁻²⁴}: the extremes every warp must survive.
    pub const EXTREME_U: [f32; 4] = [0.0, f32::EPSILON / 2.0, 0.5, ONE_MINUS_EPSILON];

    /// All 16 combinations of [`EXTREME_U`] in 2-D.
    pub fn extreme_u2() -> impl Iterator<Item = Vec2> {
        EXTREME_U
            .into_iter()
            .flat_map(|a| EXTREME_U.into_iter().map(move |b| Vec2::new(a, b)))
    }

    /// Number of chi-square tests in the sampling suite: power ×4,
    /// exponential ×3, disk ×2, hemisphere ×2, sphere, cone ×5, triangle,
    /// Distribution1D ×2, Distribution2D, alias table, rejection ×2, and
    /// the harness' own positive tests (Blinn, GGX, warped domain) = 27.
    /// The Šidák correction keeps the family-wise false-alarm rate at 1%
    /// across all of them; negative controls must fail at the same level.
    pub const CHI2_TEST_COUNT: u32 = 27;

    /// `n` deterministic pseudo-random points in [0,1)² (a fixed Pcg32).
    pub fn uniform_points(n: usize, seed: u64) -> Vec<Vec2> {
        use rand_core::Rng;
        let mut rng = rand_pcg::Pcg32::new(0x853c_49e6_748f_ea9b ^ seed, 0xda3e_39cb_94b9_5bdb);
        let mut next = move || (rng.next_u32() >> 8) as f32 * (f32::EPSILON / 2.0);
        (0..n).map(|_| Vec2::new(next(), next())).collect()
    }

    /// Distance between two values on the unit circle [0, 1).
    pub fn circular_distance(a: f32, b: f32) -> f32 {
        let d = (a - b).abs();
        d.min(1.0 - d)
    }
}
