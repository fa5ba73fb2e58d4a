//! Area lights: emissive triangle meshes (and rectangles, as two
//! triangles) with uniform radiance (PBRT 4e §12.2 `DiffuseAreaLight`;
//! Mitsuba 3 `area`).
//!
//! L [W/(m²·sr)] leaves the front of each triangle — the side of
//! (v1 − v0) × (v2 − v0), Embree's geometric normal — and the back too with
//! `two_sided`; Φ = πLA (twice that two-sided), A the total area.
//!
//! S_p, two strategies ([`AreaSampling`]):
//! - `Area` (default): a triangle by area through an alias table, a
//!   uniform point on it (Heitz's low-distortion map), so the point has
//!   density 1/A per unit area; converted to solid angle at the receiver,
//!   pdf = r²/(|cos θ_l| A) (PBRT 4e eq. 4.9). `sample_li` computes it
//!   from the sample's own r² and cos θ_l in f32 with a precomputed 1/A
//!   (the common case: one multiply and one divide), and redoes it in f64
//!   only when the f32 result is not a normal float (emitters of extreme
//!   size or distance: [`solid_angle_pdf`]).
//! - `SphericalTriangle`: a triangle by area, then a uniform direction in
//!   the solid angle Ω it subtends (Arvo 1995, `spherical_triangle`), so
//!   pdf = P(triangle)/Ω. Triangles too small, too thin or seen edge-on
//!   for Arvo's map fall back to area sampling of that triangle,
//!   P(triangle)·r²/(|cos θ_l| A_k). This removes the r² and cos θ_l
//!   variance of nearby emitters; `tests/light_area.rs` measures by how
//!   much.
//!
//! The solid-angle density of a direction needs the point the ray along it
//! hits: [`AreaLight::pdf_li_hit`] takes it from the integrator's hit, and
//! `pdf_li` intersects the mesh itself (O(triangles)).
//!
//! S_r: a point by area (pdf_pos = 1/A) and a cosine-weighted direction
//! about the emitting side's normal (pdf_dir = cos θ/π, halved two-sided,
//! the side picked by u₂.x).

use super::positive;
use glam::{Affine3A, Vec2, Vec3};

use super::error::check_rgb;
use super::sphere::{emission_pdf_dir, emission_side};
use super::spherical_triangle::SphericalTriangle;
use super::{LightError, LightLePdf, LightLeSample, LightLiSample, LightPoint, LightSampleContext};
use crate::accel::{SurfaceHit, TriangleMesh};
use crate::color::Rgb;
use crate::geometry::float::gamma;
use crate::geometry::spawn::offset_ray_origin;
use crate::geometry::{Frame, Ray, intersect_triangle};
use crate::lanes::{F8, LANES};
use crate::sampling::{AliasTable, sample_cosine_hemisphere, sample_uniform_triangle};

/// How [`AreaLight::sample_li`] picks a point on the emitter.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum AreaSampling {
    /// Uniform by area, converted to solid angle.
    #[default]
    Area,
    /// Uniform in the solid angle of a triangle chosen by area (Arvo 1995).
    SphericalTriangle,
}

/// Parameters of an [`AreaLight`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AreaLightParams {
    /// Emitted radiance L [W/(m²·sr)] (default 1).
    pub radiance: Rgb,
    /// Emit from the back too (default false).
    pub two_sided: bool,
    /// S_p strategy (default [`AreaSampling::Area`]).
    pub sampling: AreaSampling,
}

impl Default for AreaLightParams {
    fn default() -> Self {
        Self {
            radiance: Rgb::WHITE,
            two_sided: false,
            sampling: AreaSampling::Area,
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
struct EmitterTriangle {
    v: [Vec3; 3],
    /// Unit geometric normal (front side).
    n: Vec3,
    area: f64,
}

/// An emissive triangle mesh attached to the shape `geom_id`.
#[derive(Clone, Debug, PartialEq)]
pub struct AreaLight {
    /// Triangles in input face order (face id = index).
    triangles: Vec<EmitterTriangle>,
    /// Triangle choice ∝ area.
    by_area: AliasTable,
    area: f64,
    /// 1/A rounded to f32 (0 when it is not a normal f32: the f64 path
    /// of [`solid_angle_pdf`] then takes over).
    inv_area: f32,
    radiance: Rgb,
    two_sided: bool,
    sampling: AreaSampling,
    geom_id: u32,
}

/// [`AreaLight::lane_draw`]'s answer (and, with `T` = [`AreaLanes`],
/// [`AreaLight::lane_draws`]').
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AreaLaneDraw<T = AreaTriangleDraw> {
    /// `sample_li` gives no sample (black radiance, no area).
    Nothing,
    /// Not the area strategy: only `sample_li` itself computes it.
    Scalar,
    /// The triangle is chosen; the rest is [`AreaTriangleDraw`]'s.
    Ready(T),
}

/// Eight area-strategy draws of one light after their triangles' picks
/// ([`AreaLight::lane_draws`]): lane i is the [`AreaTriangleDraw`] of
/// triangle `triangle[i]` ([`AreaLight::triangle`]) with the first value
/// of the point's sample remapped to `u0[i]`; the light's own values are
/// shared.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AreaLanes {
    /// The triangles' indices.
    pub triangle: [u32; LANES],
    /// The remapped first values of the points' samples.
    pub u0: F8,
    /// The light's 1/A (0 when not a normal f32).
    pub inv_area: f32,
    /// The light's area A.
    pub area: f64,
    /// Whether the back emits too.
    pub two_sided: bool,
    /// L.
    pub radiance: Rgb,
}

/// An area-strategy sample after the triangle's pick: `sample_li` goes on
/// with a uniform point `sample_uniform_triangle(u)` of `v`, the direction
/// to it, cos θ_l = −n·wi, the density r²·(1/A)/|cos θ_l| (f64 from `area`
/// where that is not a normal float) and the radiance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AreaTriangleDraw {
    /// The triangle's vertices.
    pub v: [Vec3; 3],
    /// Its unit front normal.
    pub n: Vec3,
    /// The point's 2D sample, its first value remapped by the pick.
    pub u: Vec2,
    /// The light's 1/A (0 when not a normal f32).
    pub inv_area: f32,
    /// The light's area A.
    pub area: f64,
    /// Whether the back emits too.
    pub two_sided: bool,
    /// L.
    pub radiance: Rgb,
}

/// A receiver's view of a point on the emitter: unit direction `wi`
/// toward it, distance and its square, and cos θ_l = −n·wi (positive on
/// the front side).
#[derive(Clone, Copy, Debug)]
struct Toward {
    wi: Vec3,
    distance: f32,
    dist2: f32,
    cos_l: f32,
}

/// Two triangles covering Mitsuba's `rectangle`: the square [−1, 1]² of
/// the local z = 0 plane, front side +z, mapped by `to_world`.
pub fn rectangle_mesh(to_world: &Affine3A) -> TriangleMesh {
    let corners = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];
    TriangleMesh {
        positions: corners
            .iter()
            .map(|&(x, y)| to_world.transform_point3(Vec3::new(x, y, 0.0)))
            .collect(),
        triangles: vec![[0, 1, 2], [0, 2, 3]],
    }
}

/// The solid-angle density r²/(|cos θ_l|·A) of a point drawn uniformly
/// by area (PBRT 4e eq. 4.9), from r² = `dist2`, |cos θ_l| = `abs_cos` and
/// 1/A = `inv_area` in f32; 0 where undefined.
///
/// The f32 result is accurate to a few ulps whenever it and r² are normal
/// floats. When they are not — r² or 1/A under- or overflowing f32
/// (emitters of extreme size or distance, `inv_area` = 0 for areas whose
/// reciprocal is not a normal f32), a grazing cos θ_l — `f64_pdf`
/// recomputes it in f64 from the points, which keeps every density that is
/// representable in f32 (`tests/light_extremes.rs`,
/// `tests/render_scale.rs`).
#[inline]
fn solid_angle_pdf(dist2: f32, abs_cos: f32, inv_area: f32, f64_pdf: impl FnOnce() -> f32) -> f32 {
    let pdf = dist2 * inv_area / abs_cos;
    if pdf.is_normal() && dist2.is_normal() {
        pdf
    } else {
        f64_pdf()
    }
}

/// r²/(|cos θ_l|·a) in f64 from the receiver `o` and the point `p` (r²
/// of the f32 points, exactly); 0 for cos θ_l = 0. Callers check that the
/// result is a finite f32.
#[inline]
fn area_pdf_f64(o: Vec3, p: Vec3, abs_cos: f32, a: f64) -> f64 {
    let cos_l = f64::from(abs_cos);
    if !positive(cos_l) {
        return 0.0;
    }
    (p.as_dvec3() - o.as_dvec3()).length_squared() / (cos_l * a)
}

/// `area_pdf_f64` as a finite f32 (0 otherwise): the fallback of
/// `solid_angle_pdf` (exported for the batched kernels, which take it for
/// the lanes whose f32 density is not a normal float).
#[cold]
pub fn area_pdf_f64_as_f32(o: Vec3, p: Vec3, abs_cos: f32, a: f64) -> f32 {
    let pdf = area_pdf_f64(o, p, abs_cos, a) as f32;
    if pdf.is_finite() { pdf } else { 0.0 }
}

impl AreaLight {
    /// The emitter on the world-space mesh of shape `geom_id` (face ids =
    /// triangle indices, as the accelerators report them). Zero-area and
    /// non-finite triangles never emit (the accelerators drop them too);
    /// an index out of range, or no triangle of positive area, is an error.
    pub fn from_mesh(
        mesh: &TriangleMesh,
        geom_id: u32,
        params: AreaLightParams,
    ) -> Result<Self, LightError> {
        check_rgb("area", "radiance", params.radiance)?;
        let mesh_error = |reason: String| LightError::InvalidMesh { geom_id, reason };
        let mut triangles = Vec::with_capacity(mesh.triangles.len());
        for (face, idx) in mesh.triangles.iter().enumerate() {
            let mut v = [Vec3::ZERO; 3];
            for (k, &i) in idx.iter().enumerate() {
                v[k] = *mesh.positions.get(i as usize).ok_or_else(|| {
                    mesh_error(format!(
                        "face {face} refers to vertex {i}, but the mesh has {} vertices",
                        mesh.positions.len()
                    ))
                })?;
            }
            let cross = ((v[1] - v[0]).as_dvec3()).cross((v[2] - v[0]).as_dvec3());
            let len = cross.length();
            let ok = v.iter().all(|p| p.is_finite()) && len > 0.0 && len.is_finite();
            triangles.push(EmitterTriangle {
                v,
                n: if ok { (cross / len).as_vec3() } else { Vec3::Z },
                area: if ok { 0.5 * len } else { 0.0 },
            });
        }
        let area: f64 = triangles.iter().map(|t| t.area).sum();
        if !(area > 0.0 && area.is_finite()) {
            return Err(mesh_error("no triangle of positive, finite area".into()));
        }
        let weights: Vec<f32> = triangles.iter().map(|t| t.area as f32).collect();
        let inv_area = (1.0 / area) as f32;
        Ok(Self {
            by_area: AliasTable::new(&weights)?,
            triangles,
            area,
            inv_area: if inv_area.is_normal() { inv_area } else { 0.0 },
            radiance: params.radiance,
            two_sided: params.two_sided,
            sampling: params.sampling,
            geom_id,
        })
    }

    /// Geometry id of the shape this light is attached to.
    pub fn geom_id(&self) -> u32 {
        self.geom_id
    }

    /// Whether face `prim_id` of the shape emits (has positive area in
    /// this light).
    #[inline]
    pub fn emits(&self, prim_id: u32) -> bool {
        self.triangles
            .get(prim_id as usize)
            .is_some_and(|t| t.area > 0.0)
    }

    /// Whether this light and `other` emit from a common face.
    pub fn shares_faces(&self, other: &AreaLight) -> bool {
        self.triangles
            .iter()
            .zip(&other.triangles)
            .any(|(a, b)| a.area > 0.0 && b.area > 0.0)
    }

    /// Total emitting area A [m²].
    pub fn area(&self) -> f64 {
        self.area
    }

    /// Uniform point on triangle k; with its error bound.
    #[inline]
    fn point_on(&self, k: usize, u: Vec2) -> (Vec3, Vec3) {
        self.point_at(k, sample_uniform_triangle(u))
    }

    /// The point of triangle k with barycentrics b = (b₀, b₁, b₂), and its
    /// error bound γ(6)·Σ|bᵢvᵢ| (pbrt-v4 §6.8.5).
    #[inline]
    fn point_at(&self, k: usize, b: Vec3) -> (Vec3, Vec3) {
        let [v0, v1, v2] = self.triangles[k].v;
        let p = b.x * v0 + b.y * v1 + b.z * v2;
        let err = gamma(6) * ((b.x * v0).abs() + (b.y * v1).abs() + (b.z * v2).abs());
        (p, err)
    }

    /// Where the ray from `o` along the unit direction `w` meets the plane
    /// of triangle k, as a point of the triangle (barycentrics clamped, so
    /// rounding at an edge stays on it); None if it meets the plane behind
    /// `o` or not at all.
    fn point_along(&self, k: usize, o: Vec3, w: glam::DVec3) -> Option<(Vec3, Vec3)> {
        let tri = &self.triangles[k];
        let [v0, v1, v2] = tri.v.map(Vec3::as_dvec3);
        let n = tri.n.as_dvec3();
        let o = o.as_dvec3();
        let t = (v0 - o).dot(n) / w.dot(n);
        if !(t > 0.0 && t.is_finite()) {
            return None;
        }
        let d = o + w * t - v0;
        let (e1, e2) = (v1 - v0, v2 - v0);
        let twice_area = e1.cross(e2).dot(n);
        let b1 = (d.cross(e2).dot(n) / twice_area).max(0.0);
        let b2 = (e1.cross(d).dot(n) / twice_area).max(0.0);
        let sum = (b1 + b2).max(1.0);
        let (b1, b2) = (b1 / sum, b2 / sum);
        let b = glam::DVec3::new((1.0 - b1 - b2).max(0.0), b1, b2).as_vec3();
        Some(self.point_at(k, b))
    }

    /// Solid-angle density of reaching point `p` on triangle `k` from
    /// `ctx` along `wi`, under the configured strategy; 0 where undefined.
    #[inline]
    fn pdf_at(&self, ctx: &LightSampleContext, k: usize, p: Vec3, wi: Vec3) -> f32 {
        let tri = &self.triangles[k];
        let pmf = f64::from(self.by_area.pmf(k));
        if pmf == 0.0 {
            return 0.0;
        }
        let cos_l = tri.n.dot(wi).abs();
        match self.sampling {
            AreaSampling::Area => {
                let dist2 = (p - ctx.p).length_squared();
                solid_angle_pdf(dist2, cos_l, self.inv_area, || {
                    area_pdf_f64_as_f32(ctx.p, p, cos_l, self.area)
                })
            }
            AreaSampling::SphericalTriangle => {
                let pdf = match SphericalTriangle::new(ctx.p, tri.v) {
                    Some(st) => pmf / st.solid_angle,
                    None => pmf * area_pdf_f64(ctx.p, p, cos_l, tri.area),
                } as f32;
                if pdf.is_finite() { pdf } else { 0.0 }
            }
        }
    }

    /// Whether its points are sampled by area ([`AreaSampling::Area`]),
    /// the strategy [`AreaLight::lane_draw`] prepares.
    #[inline]
    pub fn samples_by_area(&self) -> bool {
        self.sampling == AreaSampling::Area
    }

    /// The first steps of `AreaLight::sample_li` for the area strategy
    /// — the radiance test and the triangle's alias pick — with what the
    /// rest reads, so that a kernel can finish many samples at once with
    /// the same operations (`integrator::vertex_lanes`).
    #[inline]
    pub fn lane_draw(&self, u: Vec2) -> AreaLaneDraw {
        if let Some(not_ready) = self.lane_draw_refused() {
            return not_ready;
        }
        let Some(pick) = self.by_area.sample(u.x) else {
            return AreaLaneDraw::Nothing;
        };
        let t = &self.triangles[pick.index];
        AreaLaneDraw::Ready(AreaTriangleDraw {
            v: t.v,
            n: t.n,
            u: Vec2::new(pick.u_remapped, u.y),
            inv_area: self.inv_area,
            area: self.area,
            two_sided: self.two_sided,
            radiance: self.radiance,
        })
    }

    /// [`AreaLight::lane_draw`] of eight first values `u0` of the points'
    /// samples at once: the triangles' alias picks eight lanes at a time
    /// ([`AliasTable::sample_lanes`]), so that lane i gets triangle and
    /// remapped value `lane_draw` gives for `u0.0[i]`, bit for bit.
    #[inline(always)]
    pub fn lane_draws(&self, u0: F8) -> AreaLaneDraw<AreaLanes> {
        if let Some(not_ready) = self.lane_draw_refused() {
            return not_ready;
        }
        let Some(pick) = self.by_area.sample_lanes(u0) else {
            return AreaLaneDraw::Nothing;
        };
        AreaLaneDraw::Ready(AreaLanes {
            triangle: pick.index,
            u0: pick.u_remapped,
            inv_area: self.inv_area,
            area: self.area,
            two_sided: self.two_sided,
            radiance: self.radiance,
        })
    }

    /// Why the draws of [`AreaLight::lane_draw`] and
    /// [`AreaLight::lane_draws`] are not made, if they are not: another
    /// strategy than by area, or a black radiance (no sample).
    #[inline(always)]
    fn lane_draw_refused<T>(&self) -> Option<AreaLaneDraw<T>> {
        if self.sampling != AreaSampling::Area {
            Some(AreaLaneDraw::Scalar)
        } else if self.radiance.is_black() {
            Some(AreaLaneDraw::Nothing)
        } else {
            None
        }
    }

    /// Triangle `k`'s vertices and unit front normal, as
    /// [`AreaTriangleDraw`] has them.
    #[inline(always)]
    pub fn triangle(&self, k: usize) -> (&[Vec3; 3], Vec3) {
        let t = &self.triangles[k];
        (&t.v, t.n)
    }

    pub(super) fn sample_li(&self, ctx: &LightSampleContext, u: Vec2) -> Option<LightLiSample> {
        if self.radiance.is_black() {
            return None;
        }
        let pick = self.by_area.sample(u.x)?;
        let u = Vec2::new(pick.u_remapped, u.y);
        match self.sampling {
            AreaSampling::Area => self.sample_li_area(ctx, pick.index, u),
            AreaSampling::SphericalTriangle => self.sample_li_spherical(ctx, pick.index, u),
        }
    }

    /// S_p by area on triangle `k` (the default strategy, kept small: f32
    /// throughout, the density from the sample's own r² and cos θ_l —
    /// what `pdf_at` would recompute from p and wi).
    #[inline]
    fn sample_li_area(&self, ctx: &LightSampleContext, k: usize, u: Vec2) -> Option<LightLiSample> {
        let (p, p_error) = self.point_on(k, u);
        let toward = self.toward(ctx, k, p)?;
        let abs_cos = toward.cos_l.abs();
        let pdf = solid_angle_pdf(toward.dist2, abs_cos, self.inv_area, || {
            area_pdf_f64_as_f32(ctx.p, p, abs_cos, self.area)
        });
        self.li_sample(k, p, p_error, toward, pdf)
    }

    /// S_p uniform in the solid angle of triangle `k` (Arvo 1995), or by
    /// area where Arvo's map is ill-conditioned; f64 throughout. Out of
    /// line, so that the area strategy's code stays small.
    #[inline(never)]
    fn sample_li_spherical(
        &self,
        ctx: &LightSampleContext,
        k: usize,
        u: Vec2,
    ) -> Option<LightLiSample> {
        let (p, p_error) = match SphericalTriangle::new(ctx.p, self.triangles[k].v) {
            Some(st) => self.point_along(k, ctx.p, st.sample(u)?)?,
            None => self.point_on(k, u),
        };
        let toward = self.toward(ctx, k, p)?;
        let pdf = self.pdf_at(ctx, k, p, toward.wi);
        self.li_sample(k, p, p_error, toward, pdf)
    }

    /// The direction from `ctx` to the point `p` of triangle `k`; None if
    /// `p` is at the receiver, out of f32 range, or the receiver sees the
    /// back of a one-sided emitter (or its edge).
    #[inline]
    fn toward(&self, ctx: &LightSampleContext, k: usize, p: Vec3) -> Option<Toward> {
        let to_light = p - ctx.p;
        let dist2 = to_light.length_squared();
        // 0 < r² < ∞ (false for NaN), the same test as `is_finite` for a
        // positive r².
        if !(dist2 > 0.0 && dist2 < f32::INFINITY) {
            return None;
        }
        let distance = dist2.sqrt();
        let wi = to_light * (1.0 / distance);
        let cos_l = -self.triangles[k].n.dot(wi);
        if cos_l == 0.0 || !(self.two_sided || cos_l > 0.0) {
            return None;
        }
        Some(Toward {
            wi,
            distance,
            dist2,
            cos_l,
        })
    }

    /// The S_p record of the point `p` (error bound `p_error`) of triangle
    /// `k` reached along `toward` with density `pdf`; None for a density
    /// that is not positive.
    #[inline]
    fn li_sample(
        &self,
        k: usize,
        p: Vec3,
        p_error: Vec3,
        toward: Toward,
        pdf: f32,
    ) -> Option<LightLiSample> {
        if !positive(pdf) {
            return None;
        }
        // The normal on the receiver's side: ±n by the sign of cos θ_l
        // (never 0 or NaN here), a product by ±1 rather than a select.
        let n = self.triangles[k].n * 1.0f32.copysign(toward.cos_l);
        Some(LightLiSample {
            wi: toward.wi,
            l: self.radiance,
            pdf,
            is_delta: false,
            distance: toward.distance,
            target: Some(LightPoint { p, n, p_error }),
        })
    }

    /// Solid-angle density of `wi` from `ctx`, for a ray that hit this
    /// light's triangle `hit.prim_id` at `hit.p` (O(1)); 0 if the hit is
    /// not on this light.
    #[inline]
    pub fn pdf_li_hit(&self, ctx: &LightSampleContext, wi: Vec3, hit: &SurfaceHit) -> f32 {
        let k = hit.prim_id as usize;
        if hit.geom_id != self.geom_id || k >= self.triangles.len() {
            return 0.0;
        }
        self.pdf_at(ctx, k, hit.p, wi)
    }

    /// Solid-angle density of `wi` from `ctx`, intersecting the ray with
    /// every triangle of the mesh (O(triangles)); 0 if it misses.
    pub fn pdf_li(&self, ctx: &LightSampleContext, wi: Vec3) -> f32 {
        let ray = Ray::new(ctx.p, wi);
        let mut best: Option<(f32, usize)> = None;
        for (k, tri) in self.triangles.iter().enumerate() {
            if tri.area == 0.0 {
                continue;
            }
            if let Some(h) = intersect_triangle(&ray, tri.v[0], tri.v[1], tri.v[2]) {
                if h.t > 0.0 && best.is_none_or(|(t, _)| h.t < t) {
                    best = Some((h.t, k));
                }
            }
        }
        match best {
            Some((t, k)) => self.pdf_at(ctx, k, ray.at(t), wi),
            None => 0.0,
        }
    }

    /// L toward `w` from a point with unit geometric normal `n`.
    #[inline]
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
        let pick = self.by_area.sample(u1.x)?;
        let (p, p_error) = self.point_on(pick.index, Vec2::new(pick.u_remapped, u1.y));
        let n = self.triangles[pick.index].n;
        let (side, u2, side_pdf) = emission_side(n, u2, self.two_sided);
        let local = sample_cosine_hemisphere(u2);
        let w = Frame::from_normal(side).to_world(local);
        let pdf_dir = crate::sampling::cosine_hemisphere_pdf(local.z) * side_pdf;
        if !positive(pdf_dir) {
            return None;
        }
        Some(LightLeSample {
            ray: Ray::new(offset_ray_origin(p, p_error, n, w), w),
            le: self.radiance,
            pdf_pos: (1.0 / self.area) as f32,
            pdf_dir,
            n: Some(side),
            delta_position: false,
            delta_direction: false,
        })
    }

    pub(super) fn pdf_le(&self, n: Vec3, w: Vec3) -> LightLePdf {
        LightLePdf {
            pos: (1.0 / self.area) as f32,
            dir: emission_pdf_dir(n, w, self.two_sided),
        }
    }

    /// Φ = πLA, doubled when two-sided.
    pub fn power(&self) -> Rgb {
        let sides = if self.two_sided { 2.0 } else { 1.0 };
        self.radiance * (sides * std::f64::consts::PI * self.area) as f32
    }
}
