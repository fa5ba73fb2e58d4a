//! Robust spawning of rays that leave a surface (pbrt-v4 §6.8.6, "Robust
//! Spawned Ray Origins").
//!
//! A computed hit point `p` lies within `p_error` (per axis, absolute) of the
//! true surface point, on either side of the surface. Offsetting `p` along
//! the geometric normal by `d = |n|·p_error` moves it outside that error box,
//! to the side the new ray travels to; rounding the offset point away from
//! the surface (one float step per axis) keeps the offset from being undone
//! by the addition's own rounding. A ray from there with `tnear = 0` cannot
//! re-hit the surface it leaves, so no "shadow epsilon" hack is needed
//! anywhere else.

use glam::Vec3;

use super::Ray;
use super::float::{next_float_down, next_float_up};

/// Fraction of a segment left out at its far end by rays to a point, so that
/// a shadow ray toward a point on another surface does not hit that surface
/// (pbrt-v4's `ShadowEpsilon`).
pub const SHADOW_EPSILON: f32 = 1.0e-4;

/// The origin for a ray leaving the surface point `p` (error bound
/// `p_error`, unit geometric normal `ng`) in direction `w`: pbrt-v4's
/// `OffsetRayOrigin`. `w` only selects the side (the sign of `w·ng`).
///
/// Unlike pbrt, the final one-float step is taken by the sign of the normal
/// component rather than of the offset, so a zero error bound (a hit exactly
/// at a vertex at the origin) still moves the origin off the surface.
#[inline]
pub fn offset_ray_origin(p: Vec3, p_error: Vec3, ng: Vec3, w: Vec3) -> Vec3 {
    offset_ray_origin_to(p, p_error, ng, w.dot(ng) < 0.0)
}

/// [`offset_ray_origin`] with the side given: `below` for the side
/// opposite `ng` (`w·ng < 0`), for a caller that knows the sign already.
#[inline]
pub fn offset_ray_origin_to(p: Vec3, p_error: Vec3, ng: Vec3, below: bool) -> Vec3 {
    let d = ng.abs().dot(p_error);
    let side = if below { -ng } else { ng };
    let mut po = (p + d * side).to_array();
    let side = side.to_array();
    for i in 0..3 {
        if side[i] > 0.0 {
            po[i] = next_float_up(po[i]);
        } else if side[i] < 0.0 {
            po[i] = next_float_down(po[i]);
        }
    }
    Vec3::from_array(po)
}

/// A ray leaving the surface point `(p, p_error, ng)` in direction `w`, over
/// `[0, ∞)`.
#[inline]
pub fn spawn_ray(p: Vec3, p_error: Vec3, ng: Vec3, w: Vec3) -> Ray {
    Ray::new(offset_ray_origin(p, p_error, ng, w), w)
}

/// A ray from the surface point `(p, p_error, ng)` toward the point
/// `target`, with `d = target − origin` and `t` in `[0, 1 − SHADOW_EPSILON]`
/// (pbrt-v4's `SpawnRayTo`): occlusion of this ray means something lies
/// between the two points.
#[inline]
pub fn spawn_ray_to_point(p: Vec3, p_error: Vec3, ng: Vec3, target: Vec3) -> Ray {
    segment_to_point(offset_ray_origin(p, p_error, ng, target - p), target)
}

/// A ray between two surface points, each offset off its own surface toward
/// the other (pbrt-v4's two-sided `SpawnRayTo`), `t` in
/// `[0, 1 − SHADOW_EPSILON]`. `from` and `to` are `(p, p_error, ng)`.
#[inline]
pub fn spawn_ray_between(from: (Vec3, Vec3, Vec3), to: (Vec3, Vec3, Vec3)) -> Ray {
    let o = offset_ray_origin(from.0, from.1, from.2, to.0 - from.0);
    segment_to_surface(o, to)
}

/// The segment of [`spawn_ray_to_point`] from an origin `o` already
/// offset off its surface toward `target` (a path vertex computes its
/// offset origin once for all the rays it spawns).
#[inline]
pub fn segment_to_point(o: Vec3, target: Vec3) -> Ray {
    Ray::segment(o, target - o, 0.0, 1.0 - SHADOW_EPSILON)
}

/// The segment of [`spawn_ray_between`] from an origin `o` already offset
/// off its surface toward `to = (p, p_error, ng)`; the far end is offset
/// off `to`'s surface toward `o`.
#[inline]
pub fn segment_to_surface(o: Vec3, to: (Vec3, Vec3, Vec3)) -> Ray {
    let target = offset_ray_origin(to.0, to.1, to.2, o - to.0);
    segment_to_point(o, target)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offsets_to_the_side_of_w() {
        let p = Vec3::new(1.0, 2.0, 3.0);
        let err = Vec3::splat(1e-3);
        let up = offset_ray_origin(p, err, Vec3::Z, Vec3::new(0.3, 0.0, 1.0));
        let down = offset_ray_origin(p, err, Vec3::Z, Vec3::new(0.3, 0.0, -1.0));
        assert!(up.z > p.z + 1e-3 - 1e-7 && down.z < p.z - 1e-3 + 1e-7);
        assert_eq!((up.x, up.y), (p.x, p.y));
        // A zero error bound still moves the origin by one float step.
        let o = offset_ray_origin(p, Vec3::ZERO, Vec3::Z, Vec3::Z);
        assert_eq!(o.z, next_float_up(p.z));
    }

    #[test]
    fn segment_to_point_stops_short() {
        let r = spawn_ray_to_point(Vec3::ZERO, Vec3::ZERO, Vec3::Z, Vec3::new(0.0, 0.0, 2.0));
        assert!(r.is_valid());
        assert!(r.at(r.tfar).z < 2.0);
        let r = spawn_ray_between(
            (Vec3::ZERO, Vec3::splat(1e-6), Vec3::Z),
            (Vec3::new(0.0, 0.0, 2.0), Vec3::splat(1e-6), Vec3::NEG_Z),
        );
        assert!(r.o.z > 0.0 && r.at(1.0).z < 2.0);
    }
}
