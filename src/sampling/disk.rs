//! Uniform sampling of the unit disk: the polar map and Shirley–Chiu's
//! concentric map, both with density 1/π with respect to area.
//!
//! The concentric map is the one to use with stratified or low-discrepancy
//! samples: it maps concentric squares to concentric circles and keeps
//! adjacent strata adjacent, with bounded area distortion, whereas the polar
//! map squeezes the strata near r = 0 into slivers (P. Shirley, K. Chiu, "A
//! Low Distortion Map Between Disk and Square", JGT 2(3), 1997; PBRT 3e
//! §13.6.2). Cosine-hemisphere sampling is built on it.

use super::{INV_PI, ONE_MINUS_EPSILON, azimuth_to_unit};
use glam::Vec2;
use std::f32::consts::{FRAC_PI_4, TAU};
use std::ops::{Add, Mul};

/// The polar map (r, φ) = (√u₀, 2π u₁).
///
/// Jacobian: the map (u₀, u₁) ↦ (r, φ) has |∂(r, φ)/∂(u₀, u₁)| = 2π / (2√u₀)
/// = π / r, and (r, φ) ↦ (x, y) has Jacobian r, so |det J| = π and the
/// density on the disk is 1/π ([`uniform_disk_pdf`]).
#[inline]
pub fn sample_uniform_disk_polar(u: Vec2) -> Vec2 {
    let r = u.x.sqrt();
    let (sin_phi, cos_phi) = (TAU * u.y).sin_cos();
    Vec2::new(r * cos_phi, r * sin_phi)
}

/// The inverse of [`sample_uniform_disk_polar`]: u = (r², φ / 2π).
#[inline]
pub fn invert_uniform_disk_polar(p: Vec2) -> Vec2 {
    Vec2::new(p.length_squared().min(1.0), azimuth_to_unit(p.x, p.y))
}

/// Shirley & Chiu's concentric map: the square [−1, 1]² (o = 2u − 1) is cut
/// into four triangular wedges by its diagonals; in the wedge |o_x| > |o_y|,
/// r = o_x and φ = (π/4) o_y / o_x, and symmetrically in the other two.
///
/// Jacobian: within a wedge, (o_x, o_y) ↦ (r, φ) has |det| = π / (4|r|), and
/// (r, φ) ↦ (x, y) has |r|, so |det J| from o is π/4 and from u is π: the
/// density is 1/π, as for the polar map, with far less shape distortion.
///
/// The angle is φ = (π/4)·t with t = o_y/o_x (or o_x/o_y) in [−1, 1], so
/// sin φ and cos φ come from polynomials (`sin_cos_quarter_turn`)
/// rather than libm's `sincosf` and its range reduction; the second wedge,
/// θ = π/2 − φ, swaps them.
#[inline]
pub fn sample_uniform_disk_concentric(u: Vec2) -> Vec2 {
    concentric_disk_and_radius(u).0
}

/// [`sample_uniform_disk_concentric`] and the radius of its point, |o_x|
/// or |o_y| exactly (no square root: what Malley's method needs).
#[inline]
pub(crate) fn concentric_disk_and_radius(u: Vec2) -> (Vec2, f32) {
    let o = 2.0 * u - Vec2::ONE;
    if o == Vec2::ZERO {
        return (Vec2::ZERO, 0.0);
    }
    if o.x.abs() > o.y.abs() {
        let (sin_phi, cos_phi) = sin_cos_quarter_turn(FRAC_PI_4 * (o.y / o.x));
        (Vec2::new(o.x * cos_phi, o.x * sin_phi), o.x.abs())
    } else {
        let (sin_phi, cos_phi) = sin_cos_quarter_turn(FRAC_PI_4 * (o.x / o.y));
        (Vec2::new(o.y * sin_phi, o.y * cos_phi), o.y.abs())
    }
}

/// (sin φ, cos φ) for |φ| ≤ π/4, by their Taylor polynomials of degree 9
/// and 10 in Horner form. The truncation error is below
/// (π/4)¹¹/11! ≈ 1.8·10⁻⁹ — a thirtieth of an f32 ulp of cos φ ≥ 0.7 and
/// below the rounding of sin φ's last term — so the results are within
/// about an ulp of the correctly rounded values (tested against f64),
/// with no branch and no range reduction.
///
/// Generic over the number type so that the eight-lane kernels
/// (`crate::lanes`) evaluate the same polynomial with the same operations;
/// always inlined, so that an AVX2 kernel gets it compiled for AVX2.
#[inline(always)]
pub(crate) fn sin_cos_quarter_turn<T>(phi: T) -> (T, T)
where
    T: Copy + Add<Output = T> + Mul<Output = T> + From<f32>,
{
    let c = T::from;
    let x2 = phi * phi;
    let sin = phi
        * (c(1.0)
            + x2 * (c(-1.0 / 6.0)
                + x2 * (c(1.0 / 120.0) + x2 * (c(-1.0 / 5040.0) + x2 * c(1.0 / 362_880.0)))));
    let cos = c(1.0)
        + x2 * (c(-0.5)
            + x2 * (c(1.0 / 24.0)
                + x2 * (c(-1.0 / 720.0) + x2 * (c(1.0 / 40_320.0) + x2 * c(-1.0 / 3_628_800.0)))));
    (sin, cos)
}

/// The inverse of [`sample_uniform_disk_concentric`].
///
/// In the wedge |x| ≥ |y| the map has r = o_x (signed) and
/// θ = atan(y / x), so o_y = o_x · (4/π) atan(y / x); the other wedge swaps
/// the roles of x and y.
#[inline]
pub fn invert_uniform_disk_concentric(p: Vec2) -> Vec2 {
    let r = p.length().min(1.0);
    let o = if p.x.abs() >= p.y.abs() {
        if p.x == 0.0 {
            return Vec2::splat(0.5);
        }
        let ox = r.copysign(p.x);
        Vec2::new(ox, ox * (p.y / p.x).atan() / FRAC_PI_4)
    } else {
        let oy = r.copysign(p.y);
        Vec2::new(oy * (p.x / p.y).atan() / FRAC_PI_4, oy)
    };
    ((o + Vec2::ONE) * 0.5).clamp(Vec2::ZERO, Vec2::splat(ONE_MINUS_EPSILON))
}

/// Density 1/π with respect to area inside the unit disk, 0 outside (a few
/// ulps of slack at r = 1, where `r·(cos θ, sin θ)` may round outwards).
#[inline]
pub fn uniform_disk_pdf(p: Vec2) -> f32 {
    if p.length_squared() <= 1.0 + 16.0 * f32::EPSILON {
        INV_PI
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quarter_turn_sin_cos_is_within_two_ulps() {
        let steps = 200_000;
        for i in 0..=steps {
            let phi = FRAC_PI_4 * (2.0 * i as f32 / steps as f32 - 1.0);
            let (s, c) = sin_cos_quarter_turn(phi);
            let (es, ec) = f64::from(phi).sin_cos();
            // One f32 ulp at |x|.
            let ulp = |x: f64| {
                let f = x.abs() as f32;
                f64::from(f32::from_bits(f.to_bits() + 1) - f)
            };
            assert!(
                (f64::from(s) - es).abs() <= 2.0 * ulp(es),
                "sin {phi}: {s} vs {es}"
            );
            assert!(
                (f64::from(c) - ec).abs() <= 2.0 * ulp(ec),
                "cos {phi}: {c} vs {ec}"
            );
        }
    }
    use crate::sampling::test_support::{
        CHI2_TEST_COUNT, circular_distance, extreme_u2, uniform_points,
    };
    use crate::stats::chi2::{ChiSquareTest, Plane, integrate_pdf};

    fn disk_plane() -> Plane {
        Plane::new(Vec2::splat(-1.0), Vec2::splat(1.0))
    }

    #[test]
    fn extremes_stay_in_the_disk() {
        for u in extreme_u2() {
            for p in [
                sample_uniform_disk_polar(u),
                sample_uniform_disk_concentric(u),
            ] {
                assert!(p.is_finite(), "u = {u}: {p}");
                assert!(
                    p.length_squared() <= 1.0 + 16.0 * f32::EPSILON,
                    "u = {u}: {p}"
                );
                assert!(uniform_disk_pdf(p) > 0.0);
            }
        }
        assert_eq!(sample_uniform_disk_concentric(Vec2::splat(0.5)), Vec2::ZERO);
        assert_eq!(uniform_disk_pdf(Vec2::new(0.8, 0.8)), 0.0);
    }

    #[test]
    fn polar_inversion_round_trips() {
        for u in uniform_points(2000, 3) {
            let back = invert_uniform_disk_polar(sample_uniform_disk_polar(u));
            assert!((back.x - u.x).abs() < 2e-6, "{u} → {back}");
            // φ is ill-conditioned at the centre: dφ ≈ ε / r.
            let tolerance = 2e-6 / u.x.sqrt().max(1e-3);
            assert!(circular_distance(back.y, u.y) < tolerance, "{u} → {back}");
        }
    }

    #[test]
    fn concentric_inversion_round_trips() {
        for u in uniform_points(2000, 4) {
            let back = invert_uniform_disk_concentric(sample_uniform_disk_concentric(u));
            let r = (2.0 * u - Vec2::ONE).abs().max_element().max(1e-3);
            assert!((back - u).abs().max_element() < 2e-6 / r, "{u} → {back}");
        }
    }

    #[test]
    fn pdf_integrates_to_one() {
        let total = integrate_pdf(&disk_plane(), uniform_disk_pdf);
        assert!((total - 1.0).abs() < 1e-3, "∫pdf = {total}");
    }

    #[test]
    #[cfg_attr(debug_assertions, ignore = "statistical; run with --release")]
    fn chi_square_polar() {
        ChiSquareTest::new(
            "disk_polar",
            disk_plane(),
            |s| Some(sample_uniform_disk_polar(s.next_vec2())),
            uniform_disk_pdf,
        )
        .test_count(CHI2_TEST_COUNT)
        .assert();
    }

    #[test]
    #[cfg_attr(debug_assertions, ignore = "statistical; run with --release")]
    fn chi_square_concentric() {
        ChiSquareTest::new(
            "disk_concentric",
            disk_plane(),
            |s| Some(sample_uniform_disk_concentric(s.next_vec2())),
            uniform_disk_pdf,
        )
        .test_count(CHI2_TEST_COUNT)
        .assert();
    }
}
