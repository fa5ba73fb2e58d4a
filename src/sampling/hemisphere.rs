//! Sampling the upper hemisphere (z ≥ 0): uniformly, and by cos θ with
//! Malley's method.

use super::disk::concentric_disk_and_radius;
use super::{INV_2PI, INV_PI, azimuth_to_unit, invert_uniform_disk_concentric};
use glam::{Vec2, Vec3};
use std::f32::consts::TAU;

/// Uniform direction on the hemisphere z ≥ 0: (cos θ, φ) = (u₀, 2π u₁)
/// (PBRT 4e §A.5.2).
///
/// Jacobian: solid angle is dω = d(cos θ) dφ (Archimedes), and
/// (u₀, u₁) ↦ (cos θ, φ) has |det| = 2π, so the density is 1/(2π) sr⁻¹.
/// sin θ is formed as √((1 − z)(1 + z)), exact near the pole.
#[inline]
pub fn sample_uniform_hemisphere(u: Vec2) -> Vec3 {
    let z = u.x;
    let r = ((1.0 - z) * (1.0 + z)).max(0.0).sqrt();
    let (sin_phi, cos_phi) = (TAU * u.y).sin_cos();
    Vec3::new(r * cos_phi, r * sin_phi, z)
}

/// Density 1/(2π) with respect to solid angle for w.z ≥ 0, 0 below.
#[inline]
pub fn uniform_hemisphere_pdf(w: Vec3) -> f32 {
    if w.z >= 0.0 { INV_2PI } else { 0.0 }
}

/// The inverse of [`sample_uniform_hemisphere`]: u = (cos θ, φ / 2π).
#[inline]
pub fn invert_uniform_hemisphere(w: Vec3) -> Vec2 {
    Vec2::new(
        w.z.clamp(0.0, super::ONE_MINUS_EPSILON),
        azimuth_to_unit(w.x, w.y),
    )
}

/// Cosine-weighted direction on the hemisphere z ≥ 0 by Malley's method: a
/// uniform point of the unit disk (Shirley–Chiu concentric map) projected
/// up onto the hemisphere, z = √(1 − x² − y²) (PBRT 3e §13.6.3; T. Malley,
/// MSc thesis, University of Utah, 1988).
///
/// Jacobian: projecting the disk onto the hemisphere maps area to solid
/// angle with dA = cos θ dω, so the disk's density 1/π becomes
/// cos θ / π per steradian. The concentric map keeps strata compact.
///
/// z = √((1 − r)(1 + r)) from the map's own radius r (exact, no square
/// root of x² + y²), which keeps z accurate near the rim.
#[inline]
pub fn sample_cosine_hemisphere(u: Vec2) -> Vec3 {
    let (d, r) = concentric_disk_and_radius(u);
    let z = ((1.0 - r) * (1.0 + r)).max(0.0).sqrt();
    Vec3::new(d.x, d.y, z)
}

/// Density cos θ / π with respect to solid angle; 0 for cos θ ≤ 0.
#[inline]
pub fn cosine_hemisphere_pdf(cos_theta: f32) -> f32 {
    cos_theta.max(0.0) * INV_PI
}

/// The inverse of [`sample_cosine_hemisphere`]: the concentric inverse of
/// the projection (w.x, w.y) onto the disk.
#[inline]
pub fn invert_cosine_hemisphere(w: Vec3) -> Vec2 {
    invert_uniform_disk_concentric(Vec2::new(w.x, w.y))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::test_support::{
        CHI2_TEST_COUNT, circular_distance, extreme_u2, uniform_points,
    };
    use crate::stats::chi2::{ChiSquareTest, Sphere, integrate_pdf};

    #[test]
    fn extremes_are_unit_and_upper() {
        for u in extreme_u2() {
            for (w, pdf) in [
                (
                    sample_uniform_hemisphere(u),
                    uniform_hemisphere_pdf(sample_uniform_hemisphere(u)),
                ),
                (
                    sample_cosine_hemisphere(u),
                    cosine_hemisphere_pdf(sample_cosine_hemisphere(u).z),
                ),
            ] {
                assert!(w.is_finite(), "u = {u}: {w}");
                assert!(
                    (w.length() - 1.0).abs() < 1e-6,
                    "u = {u}: |w| = {}",
                    w.length()
                );
                assert!(w.z >= 0.0, "u = {u}: {w}");
                assert!(pdf.is_finite() && pdf >= 0.0, "u = {u}: pdf {pdf}");
            }
        }
        assert_eq!(uniform_hemisphere_pdf(Vec3::NEG_Z), 0.0);
        assert_eq!(cosine_hemisphere_pdf(-0.5), 0.0);
    }

    #[test]
    fn uniform_inversion_round_trips() {
        for u in uniform_points(2000, 5) {
            let back = invert_uniform_hemisphere(sample_uniform_hemisphere(u));
            assert!((back.x - u.x).abs() < 1e-6, "{u} → {back}");
            let r = (1.0 - u.x * u.x).sqrt().max(1e-3);
            assert!(circular_distance(back.y, u.y) < 2e-6 / r, "{u} → {back}");
        }
    }

    #[test]
    fn cosine_inversion_round_trips() {
        for u in uniform_points(2000, 6) {
            let back = invert_cosine_hemisphere(sample_cosine_hemisphere(u));
            let r = (2.0 * u - Vec2::ONE).abs().max_element().max(1e-3);
            assert!((back - u).abs().max_element() < 2e-6 / r, "{u} → {back}");
        }
    }

    #[test]
    fn pdfs_integrate_to_one() {
        let uniform = integrate_pdf(&Sphere, uniform_hemisphere_pdf);
        let cosine = integrate_pdf(&Sphere, |w: Vec3| cosine_hemisphere_pdf(w.z));
        assert!((uniform - 1.0).abs() < 1e-3, "uniform: {uniform}");
        assert!((cosine - 1.0).abs() < 1e-3, "cosine: {cosine}");
    }

    #[test]
    #[cfg_attr(debug_assertions, ignore = "statistical; run with --release")]
    fn chi_square_uniform() {
        ChiSquareTest::new(
            "hemisphere_uniform",
            Sphere,
            |s| Some(sample_uniform_hemisphere(s.next_vec2())),
            uniform_hemisphere_pdf,
        )
        .test_count(CHI2_TEST_COUNT)
        .assert();
    }

    #[test]
    #[cfg_attr(debug_assertions, ignore = "statistical; run with --release")]
    fn chi_square_cosine() {
        ChiSquareTest::new(
            "hemisphere_cosine",
            Sphere,
            |s| Some(sample_cosine_hemisphere(s.next_vec2())),
            |w: Vec3| cosine_hemisphere_pdf(w.z),
        )
        .test_count(CHI2_TEST_COUNT)
        .assert();
    }
}
