//! The spherical area light (PBRT 4e §6.2.4 `Sphere::Sample(ctx)` and
//! §12.2; Mitsuba 3 `sphere` with an `area` emitter).
//!
//! Uniform radiance L [W/(m²·sr)] leaves the outside of the sphere (both
//! sides with `two_sided`), so Φ = πL · 4πr² (twice that two-sided).
//!
//! S_p from a receiver at distance d > r from the center: the sphere fills
//! the cone of half-angle θ_max with sin²θ_max = r²/d², sampled uniformly
//! (pdf = 1/(2π(1 − cos θ_max)) sr⁻¹); the point on the sphere along the
//! sampled direction is found without a ray intersection, from
//! r² − d² sin²θ ≥ 0. Everything runs in f64 with t = 1 − cos θ formed as
//! sin²θ/(1 + cos θ), so receivers 10⁻⁶ r above the surface (θ_max → 90°)
//! and 10⁶ r away (1 − cos θ_max ≈ 5·10⁻¹³) keep full precision. Inside or
//! on the sphere (d ≤ r in f64) the cone is undefined: S_p falls back to a
//! uniform point on the sphere, pdf_A = 1/(4πr²), converted to solid angle
//! as d'²/(|cos θ_l| 4πr²) — a one-sided sphere shows its back there and
//! contributes nothing; a two-sided one lights its interior.
//!
//! S_r: uniform point on the sphere (pdf_pos = 1/(4πr²) per area) and a
//! cosine-weighted direction about the normal (pdf_dir = cos θ/π sr⁻¹,
//! halved when two-sided, the side picked by u₂.x).

use super::positive;
use glam::{DVec3, Vec2, Vec3};

use super::error::{check_finite, check_positive, check_rgb};
use super::{LightError, LightLePdf, LightLeSample, LightLiSample, LightPoint, LightSampleContext};
use crate::accel::{Hit, SurfaceHit};
use crate::color::Rgb;
use crate::geometry::float::gamma;
use crate::geometry::{Ray, spawn::offset_ray_origin};
use crate::sampling::{cosine_hemisphere_pdf, sample_cosine_hemisphere, sample_uniform_sphere};

/// Parameters of a [`SphereLight`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SphereLightParams {
    /// World-space center (default the origin).
    pub center: Vec3,
    /// Radius > 0 (default 1).
    pub radius: f32,
    /// Emitted radiance L [W/(m²·sr)] (default 1).
    pub radiance: Rgb,
    /// Emit from the inside too (default false: outside only).
    pub two_sided: bool,
    /// Geometry id of the sphere group the sphere belongs to
    /// (default `Hit::INVALID_ID`: not attached to a shape).
    pub geom_id: u32,
    /// Index of the sphere in its group (default 0).
    pub prim_id: u32,
}

impl Default for SphereLightParams {
    fn default() -> Self {
        Self {
            center: Vec3::ZERO,
            radius: 1.0,
            radiance: Rgb::WHITE,
            two_sided: false,
            geom_id: Hit::INVALID_ID,
            prim_id: 0,
        }
    }
}

/// An emissive sphere.
#[derive(Clone, Debug, PartialEq)]
pub struct SphereLight {
    center: Vec3,
    radius: f32,
    radiance: Rgb,
    two_sided: bool,
    geom_id: u32,
    prim_id: u32,
}

/// An orthonormal basis around a unit f64 vector (Duff et al. 2017).
fn basis(n: DVec3) -> (DVec3, DVec3) {
    let sign = 1f64.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (
        DVec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x),
        DVec3::new(b, sign + n.y * n.y * a, -n.y),
    )
}

/// The visible cap of the sphere from a point outside it: the unit
/// direction to the center and 1 − cos θ_max.
struct Cap {
    wc: DVec3,
    d: f64,
    t_max: f64,
}

impl SphereLight {
    /// The light `params` describe.
    pub fn new(params: SphereLightParams) -> Result<Self, LightError> {
        check_finite("sphere", "center", params.center)?;
        check_positive("sphere", "radius", params.radius)?;
        check_rgb("sphere", "radiance", params.radiance)?;
        Ok(Self {
            center: params.center,
            radius: params.radius,
            radiance: params.radiance,
            two_sided: params.two_sided,
            geom_id: params.geom_id,
            prim_id: params.prim_id,
        })
    }

    /// Center.
    pub fn center(&self) -> Vec3 {
        self.center
    }

    /// Radius.
    pub fn radius(&self) -> f32 {
        self.radius
    }

    /// (geometry id, primitive id) of the sphere shape.
    pub fn shape_id(&self) -> (u32, u32) {
        (self.geom_id, self.prim_id)
    }

    fn area(&self) -> f64 {
        4.0 * std::f64::consts::PI * f64::from(self.radius).powi(2)
    }

    /// The cap seen from p, or None inside or on the sphere.
    fn cap(&self, p: Vec3) -> Option<Cap> {
        let dc = self.center.as_dvec3() - p.as_dvec3();
        let d2 = dc.length_squared();
        let r2 = f64::from(self.radius).powi(2);
        let cos2 = (d2 - r2) / d2;
        if !(cos2 > 0.0 && cos2.is_finite()) {
            return None;
        }
        let d = d2.sqrt();
        let sin2 = r2 / d2;
        Some(Cap {
            wc: dc / d,
            d,
            t_max: sin2 / (1.0 + cos2.sqrt()),
        })
    }

    fn light_point(&self, n: DVec3) -> LightPoint {
        let local = n * f64::from(self.radius);
        let p = (self.center.as_dvec3() + local).as_vec3();
        let local = local.as_vec3();
        LightPoint {
            p,
            n: n.as_vec3().normalize(),
            p_error: gamma(5) * local.abs() + gamma(2) * p.abs(),
        }
    }

    pub(super) fn sample_li(&self, ctx: &LightSampleContext, u: Vec2) -> Option<LightLiSample> {
        if self.radiance.is_black() {
            return None;
        }
        let Some(cap) = self.cap(ctx.p) else {
            return self.sample_li_area(ctx, u);
        };
        // Uniform in the cone, in t = 1 − cos θ.
        let t = f64::from(u.x) * cap.t_max;
        let cos_theta = 1.0 - t;
        let sin2_theta = t * (2.0 - t);
        let sin_theta = sin2_theta.max(0.0).sqrt();
        let (sin_phi, cos_phi) = (std::f64::consts::TAU * f64::from(u.y)).sin_cos();
        let (s, tt) = basis(cap.wc);
        let w = s * (sin_theta * cos_phi) + tt * (sin_theta * sin_phi) + cap.wc * cos_theta;
        // Distance to the near intersection: d cos θ − √(r² − d² sin²θ).
        let r2 = f64::from(self.radius).powi(2);
        let disc = (r2 - cap.d * cap.d * sin2_theta).max(0.0);
        let ds = cap.d * cos_theta - disc.sqrt();
        // Normal at the hit, relative to the center: ds·w − (c − p).
        let n = (w * ds - cap.wc * cap.d).normalize();
        let target = self.light_point(n);
        let pdf = (1.0 / (std::f64::consts::TAU * cap.t_max)) as f32;
        let wi = w.as_vec3().normalize();
        let distance = ds as f32;
        if !(pdf.is_finite() && distance.is_finite() && wi.is_finite()) {
            return None;
        }
        Some(LightLiSample {
            wi,
            l: self.radiance,
            pdf,
            is_delta: false,
            distance,
            target: Some(target),
        })
    }

    /// Inside or on the sphere: a uniform point on it, in solid angle.
    fn sample_li_area(&self, ctx: &LightSampleContext, u: Vec2) -> Option<LightLiSample> {
        let n = sample_uniform_sphere(u).as_dvec3();
        let target = self.light_point(n);
        let to_light = target.p.as_dvec3() - ctx.p.as_dvec3();
        let dist2 = to_light.length_squared();
        if !positive(dist2) {
            return None;
        }
        let dist = dist2.sqrt();
        let wi = to_light / dist;
        let cos_l = -n.dot(wi);
        if !(self.two_sided || cos_l > 0.0) || cos_l == 0.0 {
            return None;
        }
        let pdf = (dist2 / (cos_l.abs() * self.area())) as f32;
        if !(pdf.is_finite() && pdf > 0.0) {
            return None;
        }
        Some(LightLiSample {
            wi: wi.as_vec3().normalize(),
            l: self.radiance,
            pdf,
            is_delta: false,
            distance: dist as f32,
            target: Some(target),
        })
    }

    /// Solid-angle density of `wi` from `ctx` for a ray known to hit this
    /// sphere at `hit` (a BSDF-sampled ray, which leaves from `ctx.p`
    /// offset off its surface): outside the sphere the cap density, without
    /// [`Self::pdf_li`]'s in-cone test. The ray left from the offset origin,
    /// so it may graze the sphere just outside the cone seen from `ctx.p`
    /// (a band as wide as the offset over the distance: 2⁻⁷ per coordinate
    /// at 10⁵ from the origin), where that test says 0 and MIS would give
    /// the BSDF sample full weight — a bias as large as the band
    /// (`tests/render_scale.rs` measured +0.7% on a plane at 10⁵). Inside
    /// the sphere, as `pdf_li`; 0 for a hit on another shape.
    pub(super) fn pdf_li_hit(&self, ctx: &LightSampleContext, wi: Vec3, hit: &SurfaceHit) -> f32 {
        if (hit.geom_id, hit.prim_id) != (self.geom_id, self.prim_id) {
            return 0.0;
        }
        match self.cap(ctx.p) {
            Some(cap) => (1.0 / (std::f64::consts::TAU * cap.t_max)) as f32,
            None => self.pdf_li(ctx, wi),
        }
    }

    pub(super) fn pdf_li(&self, ctx: &LightSampleContext, wi: Vec3) -> f32 {
        let w = wi.as_dvec3().normalize();
        if let Some(cap) = self.cap(ctx.p) {
            let (s, t) = basis(cap.wc);
            let (x, y, z) = (w.dot(s), w.dot(t), w.dot(cap.wc));
            let t_w = if z > 0.0 {
                (x * x + y * y) / (1.0 + z)
            } else {
                1.0 - z
            };
            // 10⁻⁴ relative slack absorbs the f32 rounding of a sampled wi
            // (error ~2⁻²⁴ per component, i.e. relative 2⁻²³/θ_max in t)
            // for caps wider than ~10⁻³ rad; narrower caps seen in a
            // generic frame may put an edge sample just outside (pdf 0).
            if t_w <= cap.t_max * (1.0 + 1e-4) {
                return (1.0 / (std::f64::consts::TAU * cap.t_max)) as f32;
            }
            return 0.0;
        }
        // Inside: the ray leaves through the far root.
        let oc = ctx.p.as_dvec3() - self.center.as_dvec3();
        let b = oc.dot(w);
        let c = oc.length_squared() - f64::from(self.radius).powi(2);
        let disc = b * b - c;
        if disc < 0.0 {
            return 0.0;
        }
        let dist = -b + disc.sqrt();
        if !positive(dist) {
            return 0.0;
        }
        let n = (oc + w * dist).normalize();
        let cos_l = n.dot(w).abs();
        if cos_l == 0.0 {
            return 0.0;
        }
        let pdf = (dist * dist / (cos_l * self.area())) as f32;
        if pdf.is_finite() { pdf } else { 0.0 }
    }

    /// L toward `w` from a surface point with outward normal `n`.
    pub(super) fn l_emit(&self, n: Vec3, w: Vec3) -> Rgb {
        if self.two_sided || n.dot(w) > 0.0 {
            self.radiance
        } else {
            Rgb::BLACK
        }
    }

    pub(super) fn sample_le(&self, u1: Vec2, u2: Vec2) -> Option<LightLeSample> {
        if self.radiance.is_black() {
            return None;
        }
        let n = sample_uniform_sphere(u1).as_dvec3();
        let point = self.light_point(n);
        let (side, u2, side_pdf) = emission_side(point.n, u2, self.two_sided);
        let frame = crate::geometry::Frame::from_normal(side);
        let local = sample_cosine_hemisphere(u2);
        let w = frame.to_world(local);
        let pdf_dir = cosine_hemisphere_pdf(local.z) * side_pdf;
        if !positive(pdf_dir) {
            return None;
        }
        let origin = offset_ray_origin(point.p, point.p_error, point.n, w);
        Some(LightLeSample {
            ray: Ray::new(origin, w),
            le: self.radiance,
            pdf_pos: (1.0 / self.area()) as f32,
            pdf_dir,
            n: Some(side),
            delta_position: false,
            delta_direction: false,
        })
    }

    pub(super) fn pdf_le(&self, n: Vec3, w: Vec3) -> LightLePdf {
        LightLePdf {
            pos: (1.0 / self.area()) as f32,
            dir: emission_pdf_dir(n, w, self.two_sided),
        }
    }

    /// Φ = π L · 4πr², doubled when two-sided.
    pub fn power(&self) -> Rgb {
        let sides = if self.two_sided { 2.0 } else { 1.0 };
        self.radiance * (sides * std::f64::consts::PI * self.area()) as f32
    }
}

/// The side a surface emitter emits an S_r ray from: the normal itself, or
/// for two-sided emitters ±n by u.x < ½ (u.x rescaled to [0, 1)), with the
/// probability of that side.
pub(crate) fn emission_side(n: Vec3, u: Vec2, two_sided: bool) -> (Vec3, Vec2, f32) {
    if !two_sided {
        return (n, u, 1.0);
    }
    let one_minus = crate::sampling::ONE_MINUS_EPSILON;
    if u.x < 0.5 {
        (n, Vec2::new((2.0 * u.x).min(one_minus), u.y), 0.5)
    } else {
        (-n, Vec2::new((2.0 * u.x - 1.0).min(one_minus), u.y), 0.5)
    }
}

/// The cosine-weighted S_r direction density of a surface emitter with
/// normal n toward w: cos θ/π on the emitting side(s), halved two-sided.
pub(crate) fn emission_pdf_dir(n: Vec3, w: Vec3, two_sided: bool) -> f32 {
    let cos = n.dot(w);
    if two_sided {
        0.5 * cosine_hemisphere_pdf(cos.abs())
    } else {
        cosine_hemisphere_pdf(cos)
    }
}
