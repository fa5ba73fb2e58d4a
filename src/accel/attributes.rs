//! The one routine that turns a backend's [`Hit`] into the surface attributes
//! the renderer uses.
//!
//! Backends only say *which* primitive a ray hits. [`surface_hit`] recomputes
//! everything else from that primitive with the crate's own tests (the
//! watertight triangle test, the Haines et al. sphere test), so Embree and
//! the built-in BVH give bit-identical attributes — and images — whenever
//! they name the same primitive.
//!
//! Error bounds follow pbrt-v4 (Pharr, Jakob & Humphreys, *Physically Based
//! Rendering*, 4th ed., §6.8):
//! - triangles: the point is interpolated from the barycentrics, and
//!   `p_error = γ(7)·(|b0·p0| + |b1·p1| + |b2·p2|)` (§6.8.5, "Triangles");
//! - spheres: the point `o + t·d` is reprojected onto the sphere,
//!   `p ← c + (p − c)·r/|p − c|`, after which the error relative to the
//!   center is `γ(5)·|p − c|` (§6.8.5, "Quadrics"); adding the center back
//!   costs one more rounding, bounded by `γ(2)·|p|` (our spheres are stored
//!   in world space, where pbrt applies its transformation error bound).

mod batch;

use glam::{Vec3, Vec3A, Vec3Swizzles, Vec4};

use super::{Hit, PreparedGeometry, PreparedShape};
use crate::geometry::float::gamma;
use crate::geometry::{Ray, TriangleRay, spawn, sphere_roots};

pub use batch::surface_hits;

/// Surface attributes at a ray hit, identical for every backend that
/// identifies the same primitive.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceHit {
    /// Ray parameter (in units of `|ray.d|`), recomputed.
    pub t: f32,
    /// Hit position.
    pub p: Vec3,
    /// Conservative bound on the absolute floating-point error of `p`, per
    /// axis (same units as `p`).
    pub p_error: Vec3,
    /// Unit geometric normal (Embree orientation: along
    /// `(v1 − v0) × (v2 − v0)` for triangles, outward for spheres).
    pub ng: Vec3,
    /// Barycentric coordinates `(u, v)` (weights of `v1`, `v2`; triangles)
    /// or `(0, 0)` (spheres).
    pub uv: (f32, f32),
    /// Geometry id.
    pub geom_id: u32,
    /// Input primitive id.
    pub prim_id: u32,
}

impl SurfaceHit {
    /// A ray leaving the surface in direction `w` that cannot re-hit it
    /// ([`spawn::spawn_ray`]).
    #[inline]
    pub fn spawn_ray(&self, w: Vec3) -> Ray {
        spawn::spawn_ray(self.p, self.p_error, self.ng, w)
    }

    /// A shadow ray from the surface toward `target`
    /// ([`spawn::spawn_ray_to_point`]).
    #[inline]
    pub fn spawn_ray_to(&self, target: Vec3) -> Ray {
        spawn::spawn_ray_to_point(self.p, self.p_error, self.ng, target)
    }
}

/// Recomputes the attributes of `hit` from the primitive it names.
///
/// Triangles: the watertight test is re-run on the ray's whole line, so
/// `t`, the barycentrics and `p` depend only on the ray and the triangle.
/// Only if that test misses (a backend with a non-watertight test reported
/// a hit just outside an edge) are the backend's `(u, v)` used, clamped to
/// the triangle. Spheres: the root nearer the backend's `t` is recomputed.
///
/// # Panics
/// If `hit` is a miss or names a primitive that is not in `geometry` (a
/// backend bug, never user input).
pub fn surface_hit(geometry: &PreparedGeometry, ray: &Ray, hit: &Hit) -> SurfaceHit {
    let shape = geometry
        .shapes
        .get(hit.geom_id as usize)
        .unwrap_or_else(|| {
            panic!(
                "hit names geometry {} of {}",
                hit.geom_id,
                geometry.shapes.len()
            )
        });
    let (t, p, p_error, ng, uv) = match shape {
        PreparedShape::Mesh(mesh) => {
            let i = mesh.kept_index(hit.prim_id).unwrap_or_else(|| {
                panic!("hit names face {} not in mesh {}", hit.prim_id, hit.geom_id)
            });
            // The vertices as stored (16-byte lanes): the per-axis
            // arithmetic below runs on all three axes at once, with the
            // same IEEE operations in the same order as the scalar form
            // (so the same bits), about a third of the instructions.
            let face = mesh.face(i);
            let [a0, a1, a2] = face.v;
            let (v0, v1, v2) = (Vec3::from(a0), Vec3::from(a1), Vec3::from(a2));
            let (t, b0, b1, b2) =
                match TriangleRay::new(ray).intersect(v0, v1, v2, f32::NEG_INFINITY, f32::INFINITY)
                {
                    Some(h) => (h.t, h.b0, h.u, h.v),
                    None => {
                        let u = hit.u.clamp(0.0, 1.0);
                        let v = hit.v.clamp(0.0, 1.0 - u);
                        (hit.t, 1.0 - u - v, u, v)
                    }
                };
            let (w0, w1, w2) = (b0 * a0, b1 * a1, b2 * a2);
            let p = Vec3::from(w0 + w1 + w2);
            let p_abs_sum = Vec3::from(w0.abs() + w1.abs() + w2.abs());
            let p_error = gamma(7) * p_abs_sum + Vec3::splat(face.constants.w);
            (t, p, p_error, face.constants.truncate(), (b1, b2))
        }
        PreparedShape::Spheres(spheres) => {
            let i = spheres.kept_index(hit.prim_id).unwrap_or_else(|| {
                panic!(
                    "hit names sphere {} not in group {}",
                    hit.prim_id, hit.geom_id
                )
            });
            let s = spheres.sphere(i);
            let t = match sphere_roots(ray.o, ray.d, s.center, s.radius) {
                Some((t0, t1)) if (t0 - hit.t).abs() <= (t1 - hit.t).abs() => t0,
                Some((_, t1)) => t1,
                None => hit.t,
            };
            // Reproject onto the surface (pbrt-v4 §6.8.5).
            let local = ray.at(t) - s.center;
            let local = local * (s.radius / local.length());
            let p = s.center + local;
            let p_error = gamma(5) * local.abs() + gamma(2) * p.abs();
            (t, p, p_error, robust_normalize(local.into()), (0.0, 0.0))
        }
    };
    SurfaceHit {
        t,
        p,
        p_error,
        ng,
        uv,
        geom_id: hit.geom_id,
        prim_id: hit.prim_id,
    }
}

/// What [`surface_hit`] needs of a triangle besides the hit: its unit
/// normal `(v1 − v0) × (v2 − v0)` (xyz) and the error term γ(7)·max‖vᵢ‖∞
/// added to every axis of `p_error` (w). `PreparedMesh` stores it per face
/// at build time, so a hit costs neither the normalisation nor the max.
///
/// The term: the per-axis bound γ(7)·Σ|bᵢvᵢ| is relative to the vertices'
/// own coordinates in that axis. A triangle whose plane is nearly
/// axis-aligned but not exactly (a rotated rectangle: y ≈ 1e-7 with
/// x, z ≈ 3) then gets a normal-direction bound of ~1e-14, far below the
/// error of a ray–triangle test for a ray leaving it, which is relative to
/// the largest coordinate (the translation to the ray origin and the shear
/// mix the axes): spawned shadow rays re-hit the surface at t ≈ 1e-8.
/// Adding γ(7)·max‖vᵢ‖∞ to every axis covers that error in all directions
/// (tests/render_analytic.rs found it).
pub(crate) fn face_constants(v0: Vec3A, v1: Vec3A, v2: Vec3A) -> Vec4 {
    let ng = robust_normalize(cross(v1 - v0, v2 - v0));
    let magnitude = v0.abs().max(v1.abs()).max(v2.abs()).max_element();
    ng.extend(gamma(7) * magnitude)
}

/// `v / |v|`, scaled first so that tiny or huge vectors neither underflow
/// nor overflow in `|v|²`. Rounds as `Vec3::normalize` (a multiplication
/// by 1/|v|, not `Vec3A::normalize`'s division).
#[inline]
fn robust_normalize(v: Vec3A) -> Vec3 {
    let m = v.abs().max_element();
    if m > 0.0 && m.is_finite() {
        let u = v / m;
        Vec3::from(u * (1.0 / u.length()))
    } else {
        Vec3::from(v).normalize_or_zero()
    }
}

/// `a × b` with a separate multiply and subtract per term, as
/// `Vec3::cross` (glam's `Vec3A::cross` fuses them when FMA is enabled,
/// which would round differently).
#[inline]
fn cross(a: Vec3A, b: Vec3A) -> Vec3A {
    a.yzx() * b.zxy() - a.zxy() * b.yzx()
}
