//! Light sources: point, spot, projection, goniometric, directional, area
//! (emissive triangle meshes), spherical, and infinite (constant and
//! environment map) — each with both sampling directions.
//!
//! # The interface (pbrt-v4's `Light`, PBRT 4e §12)
//!
//! Every [`Light`] offers:
//!
//! - **S_p**, [`Light::sample_li`]`(ctx, u) -> Option<`[`LightLiSample`]`>`:
//!   a direction `wi` from the receiving point `ctx.p` toward the light,
//!   the incident radiance `l` along it, where the shadow ray ends
//!   (`target`, `distance`), and `pdf` **with respect to solid angle** at
//!   `ctx.p`. For delta lights (point, spot, projection, goniometric,
//!   directional) `is_delta` is set and `pdf = 1` is a probability; `l` is
//!   then the delta's weight (I/r² for point-like lights, E for a
//!   directional light), so the irradiance estimate `l·|cos θ|/pdf` has the
//!   same form for every light. None when the light contributes nothing
//!   (receiver behind a one-sided emitter, outside a spot's cone, a sample
//!   on a black texel, a degenerate configuration): never NaN.
//! - [`Light::pdf_li`]`(ctx, wi)`: the density `sample_li` would have
//!   produced `wi` with (solid angle; 0 for delta lights), for MIS.
//!   Sphere lights intersect `wi` analytically; mesh area lights need the
//!   point the ray along `wi` hits: give it with [`Light::pdf_li_hit`]
//!   (the integrator has the `SurfaceHit` of its BSDF ray), or let
//!   `pdf_li` intersect the mesh itself (O(triangles); for tests and small
//!   emitters).
//! - [`Light::l_emit`]`(p, n, uv, w)`: radiance leaving a point of an area
//!   or sphere light with normal `n` in direction `w` (a BSDF ray hit the
//!   emitter); [`Light::le`]`(d)`: radiance an escaped ray of direction `d`
//!   receives from an infinite light.
//! - **S_r**, [`Light::sample_le`]`(u1, u2) -> Option<`[`LightLeSample`]`>`:
//!   an emitted ray for light tracing, with `pdf_pos` (per unit **area**:
//!   of the emitter, or of the disk that directional and infinite lights
//!   emit from; 1 for a delta position) and `pdf_dir` (per unit **solid
//!   angle**; 1 for a delta direction). [`LightLeSample::beta`] is
//!   `Le·|cos θ|/(pdf_pos·pdf_dir)` (cos θ at the emitter's surface, 1
//!   where there is none), whose mean is the emitted power Φ.
//!   [`Light::pdf_le`] gives the two densities for a given ray.
//! - [`Light::power`]: Φ in W per channel, used for power-proportional
//!   light selection ([`LightSelector`]).
//! - [`Light::preprocess`]`(scene_bounds)`: directional and infinite lights
//!   need the scene's bounding sphere (default: the unit sphere).
//! - [`Light::intensity`]`(w)`: the radiant intensity of point-like lights
//!   toward `w` (for a light tracer connecting a light vertex to the
//!   camera).
//!
//! # Units and conventions
//!
//! As `shared/DESIGN.md` and pbrt-v4/Mitsuba 3: point, spot, projection and
//! goniometric lights give intensity I [W/sr]; directional lights
//! irradiance E [W/m²] on a surface perpendicular to them; area, sphere and
//! environment lights radiance L [W/(m²·sr)]. Colours are linear Rec. 709
//! RGB ([`Rgb`]). Directions are unit vectors; `wi` points from the
//! receiver toward the light, an escaped ray's `d` into the environment,
//! and `w` in `l_emit` away from the emitter. One-sided emitters emit on
//! the side of their geometric normal ((v1 − v0) × (v2 − v0) for
//! triangles, outward for spheres), as Mitsuba does. `docs/lights.md`
//! lists every parameter, and the spot falloff, environment-map mapping
//! and S_r densities in full.
//!
//! # Associations with shapes
//!
//! Area and sphere lights remember the `geom_id` (and for spheres the
//! `prim_id`) of the shape they are attached to, so an integrator that
//! hits a shape finds its emitter through [`LightSet::emitter`].

mod area;
mod directional;
mod equirect;
mod error;
mod frame;
mod goniometric;
mod image;
mod infinite;
mod point;
mod projection;
mod selection;
mod set;
mod sphere;
mod spherical_triangle;
mod spot;

pub use area::{
    AreaLaneDraw, AreaLanes, AreaLight, AreaLightParams, AreaSampling, AreaTriangleDraw,
    area_pdf_f64_as_f32, rectangle_mesh,
};
pub use directional::{DirectionalLight, DirectionalLightParams};
pub use equirect::{direction_to_uv, uv_to_direction};
pub use error::LightError;
pub use frame::{BoundingSphere, LightFrame, look_at};
pub use goniometric::{GoniometricLight, GoniometricLightParams, GoniometricSampling};
pub use image::{ColorEncoding, RgbImage, load_image};
pub use infinite::{ConstantEnvLight, EnvMapLight, EnvMapLightParams};
pub use point::{PointLight, PointLightParams};
pub use projection::{ProjectionLight, ProjectionLightParams, ProjectionSampling};
pub use selection::{LightPicks, LightSelection, LightSelector, SelectedLight};
pub use set::LightSet;
pub use sphere::{SphereLight, SphereLightParams};
pub use spherical_triangle::{sample_spherical_triangle, spherical_triangle_solid_angle};
pub use spot::{SpotLight, SpotLightParams};

use glam::{Vec2, Vec3};

use crate::accel::SurfaceHit;
use crate::color::Rgb;
use crate::geometry::Ray;

/// The point being lit, as [`Light::sample_li`] and [`Light::pdf_li`] see
/// it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightSampleContext {
    /// Position of the receiver.
    pub p: Vec3,
    /// Unit geometric normal when the receiver is a surface point (the
    /// constant environment light samples the cosine around it); None for a
    /// point in a medium or a test point.
    pub n: Option<Vec3>,
    /// Floating-point error bound of `p` per axis (the integrator offsets
    /// its shadow-ray origin by it; lights do not need it).
    pub p_error: Vec3,
}

impl LightSampleContext {
    /// A receiver at `p` with no surface normal.
    pub fn new(p: Vec3) -> Self {
        Self {
            p,
            n: None,
            p_error: Vec3::ZERO,
        }
    }

    /// A receiver on a surface: position, unit normal and error bound.
    pub fn on_surface(p: Vec3, n: Vec3, p_error: Vec3) -> Self {
        Self {
            p,
            n: Some(n),
            p_error,
        }
    }

    /// The receiver of a ray hit.
    pub fn from_hit(hit: &SurfaceHit) -> Self {
        Self::on_surface(hit.p, hit.ng, hit.p_error)
    }
}

/// A point on a light where a shadow ray ends.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightPoint {
    /// Position.
    pub p: Vec3,
    /// Unit normal of the emitting surface (zero for point-like lights).
    pub n: Vec3,
    /// Floating-point error bound of `p` per axis (zero for point-like
    /// lights): pass `(p, p_error, n)` to `spawn::spawn_ray_between`.
    pub p_error: Vec3,
}

/// An S_p sample: incident light at a receiver (pbrt-v4's `LightLiSample`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightLiSample {
    /// Unit direction from the receiver toward the light.
    pub wi: Vec3,
    /// Incident radiance along `wi` [W/(m²·sr)]; for a delta light the
    /// delta's weight: I/r² for point-like lights, E for directional ones.
    pub l: Rgb,
    /// Density of `wi` with respect to solid angle [sr⁻¹]; 1 (a
    /// probability) when `is_delta`.
    pub pdf: f32,
    /// The light is a delta in position or direction: `wi` could not be
    /// found by any other strategy, and MIS must not weight it.
    pub is_delta: bool,
    /// Distance from the receiver to `target` (∞ for directional and
    /// infinite lights).
    pub distance: f32,
    /// Where the shadow ray ends; None for lights at infinity (trace
    /// `spawn_ray(wi)` with an unbounded far end).
    pub target: Option<LightPoint>,
}

/// An S_r sample: a ray leaving the light (pbrt-v4's `LightLeSample`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightLeSample {
    /// Origin on the light (on the emitting disk for directional and
    /// infinite lights) and unit direction `d`, over `[0, ∞)`.
    pub ray: Ray,
    /// Emitted quantity along the ray: radiance L for area, sphere and
    /// infinite lights, intensity I [W/sr] for point-like lights,
    /// irradiance E for directional lights.
    pub le: Rgb,
    /// Density of the origin per unit area (of the emitter, or of the disk
    /// of the scene's bounding radius); 1 for a delta position.
    pub pdf_pos: f32,
    /// Density of the direction per unit solid angle; 1 for a delta
    /// direction (directional light).
    pub pdf_dir: f32,
    /// Unit normal of the emitting surface at the origin (area and sphere
    /// lights), oriented to the side the ray leaves.
    pub n: Option<Vec3>,
    /// The origin is a delta (point-like lights): `pdf_pos` is 1.
    pub delta_position: bool,
    /// The direction is a delta (directional light): `pdf_dir` is 1.
    pub delta_direction: bool,
}

impl LightLeSample {
    /// `Le·|cos θ|/(pdf_pos·pdf_dir)` with cos θ = n·d at the emitter (1
    /// without a surface): the throughput of the emitted ray, whose
    /// expectation is the light's power Φ [W] (before dividing by the
    /// light-selection probability).
    pub fn beta(&self) -> Rgb {
        let cos = self.n.map_or(1.0, |n| n.dot(self.ray.d).abs());
        let denom = self.pdf_pos * self.pdf_dir;
        if denom > 0.0 && denom.is_finite() {
            self.le * (cos / denom)
        } else {
            Rgb::BLACK
        }
    }
}

/// The two S_r densities of a given emitted ray ([`Light::pdf_le`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LightLePdf {
    /// Per unit area (0 for a delta position: no other strategy finds it).
    pub pos: f32,
    /// Per unit solid angle (0 for a delta direction).
    pub dir: f32,
}

/// A light source: a closed set dispatched by `match` (pbrt-v4's
/// `TaggedPointer` light, STYLE.md §1).
///
/// The tag is an explicit byte (`repr(u8)`): without it the compiler
/// hides the variant in a niche of one variant's fields, and every
/// `match` first decodes it (five instructions more per dispatch, two or
/// three dispatches per light sample).
#[derive(Clone, Debug)]
#[repr(u8)]
pub enum Light {
    /// Isotropic point light.
    Point(PointLight),
    /// Spot light with pbrt-v4's smoothstep falloff.
    Spot(SpotLight),
    /// Point light projecting an image through a frustum.
    Projection(ProjectionLight),
    /// Point light with intensity tabulated over directions.
    Goniometric(GoniometricLight),
    /// Light from one direction at infinity (a sun).
    Directional(DirectionalLight),
    /// Emissive triangle mesh.
    Area(AreaLight),
    /// Emissive sphere.
    Sphere(SphereLight),
    /// Constant radiance from every direction at infinity.
    ConstantEnv(ConstantEnvLight),
    /// Equirectangular environment map.
    EnvMap(EnvMapLight),
}

impl Light {
    /// The light type as scene files name it.
    pub fn type_name(&self) -> &'static str {
        match self {
            Light::Point(_) => "point",
            Light::Spot(_) => "spot",
            Light::Projection(_) => "projection",
            Light::Goniometric(_) => "goniometric",
            Light::Directional(_) => "directional",
            Light::Area(_) => "area",
            Light::Sphere(_) => "sphere",
            Light::ConstantEnv(_) => "constant",
            Light::EnvMap(_) => "envmap",
        }
    }

    /// S_p: samples incident light at `ctx` (see the module doc).
    #[inline]
    pub fn sample_li(&self, ctx: &LightSampleContext, u: Vec2) -> Option<LightLiSample> {
        match self {
            Light::Point(l) => l.sample_li(ctx),
            Light::Spot(l) => l.sample_li(ctx),
            Light::Projection(l) => l.sample_li(ctx),
            Light::Goniometric(l) => l.sample_li(ctx),
            Light::Directional(l) => l.sample_li(ctx),
            Light::Area(l) => l.sample_li(ctx, u),
            Light::Sphere(l) => l.sample_li(ctx, u),
            Light::ConstantEnv(l) => l.sample_li(ctx, u),
            Light::EnvMap(l) => l.sample_li(ctx, u),
        }
    }

    /// Solid-angle density of `wi` under [`Light::sample_li`]; 0 for delta
    /// lights. Mesh area lights intersect their own triangles here
    /// (O(triangles)); prefer [`Light::pdf_li_hit`] when the hit is known.
    pub fn pdf_li(&self, ctx: &LightSampleContext, wi: Vec3) -> f32 {
        match self {
            Light::Area(l) => l.pdf_li(ctx, wi),
            Light::Sphere(l) => l.pdf_li(ctx, wi),
            Light::ConstantEnv(l) => l.pdf_li(ctx, wi),
            Light::EnvMap(l) => l.pdf_li(wi),
            _ => 0.0,
        }
    }

    /// [`Light::pdf_li`] for a ray from `ctx` along `wi` that hit this
    /// light's shape at `hit` (O(1) for mesh lights; for spheres the cap
    /// density even where a ray from the offset origin grazes the sphere
    /// just outside the cone seen from `ctx.p`). Lights without a shape
    /// ignore `hit`.
    pub fn pdf_li_hit(&self, ctx: &LightSampleContext, wi: Vec3, hit: &SurfaceHit) -> f32 {
        match self {
            Light::Area(l) => l.pdf_li_hit(ctx, wi, hit),
            Light::Sphere(l) => l.pdf_li_hit(ctx, wi, hit),
            _ => self.pdf_li(ctx, wi),
        }
    }

    /// Radiance leaving the emitter surface point `p` (unit geometric
    /// normal `n`, surface coordinates `uv`) in the unit direction `w`
    /// (pointing away from the surface); black for lights without a
    /// surface and for the back of one-sided emitters. Emission is uniform,
    /// so `p` and `uv` are unused today (textured emitters would need
    /// them).
    pub fn l_emit(&self, _p: Vec3, n: Vec3, _uv: (f32, f32), w: Vec3) -> Rgb {
        match self {
            Light::Area(l) => l.l_emit(n, w),
            Light::Sphere(l) => l.l_emit(n, w),
            _ => Rgb::BLACK,
        }
    }

    /// Radiance an escaped ray with unit direction `d` receives from an
    /// infinite light (black for every other light).
    pub fn le(&self, d: Vec3) -> Rgb {
        match self {
            Light::ConstantEnv(l) => l.le(),
            Light::EnvMap(l) => l.le(d),
            _ => Rgb::BLACK,
        }
    }

    /// Radiant intensity [W/sr] of a point-like light toward the unit
    /// direction `w` (from the light outward); black for other lights.
    pub fn intensity(&self, w: Vec3) -> Rgb {
        match self {
            Light::Point(l) => l.intensity(),
            Light::Spot(l) => l.intensity(w),
            Light::Projection(l) => l.intensity(w),
            Light::Goniometric(l) => l.intensity(w),
            _ => Rgb::BLACK,
        }
    }

    /// S_r: samples an emitted ray (see the module doc for the densities).
    /// `u1` is used for the position (and the choice of triangle), `u2` for
    /// the direction. None when the sample carries no light.
    pub fn sample_le(&self, u1: Vec2, u2: Vec2) -> Option<LightLeSample> {
        match self {
            Light::Point(l) => l.sample_le(u2),
            Light::Spot(l) => l.sample_le(u2),
            Light::Projection(l) => l.sample_le(u2),
            Light::Goniometric(l) => l.sample_le(u2),
            Light::Directional(l) => l.sample_le(u1),
            Light::Area(l) => l.sample_le(u1, u2),
            Light::Sphere(l) => l.sample_le(u1, u2),
            Light::ConstantEnv(l) => l.sample_le(u1, u2),
            Light::EnvMap(l) => l.sample_le(u1, u2),
        }
    }

    /// The S_r densities of the emitted ray leaving `origin` (on the light,
    /// or on the emitting disk) in unit direction `w`; `n` is the emitter's
    /// normal there (ignored by lights without a surface). Delta components
    /// are 0.
    pub fn pdf_le(&self, origin: Vec3, n: Vec3, w: Vec3) -> LightLePdf {
        match self {
            Light::Point(l) => l.pdf_le(w),
            Light::Spot(l) => l.pdf_le(w),
            Light::Projection(l) => l.pdf_le(w),
            Light::Goniometric(l) => l.pdf_le(w),
            Light::Directional(l) => l.pdf_le(),
            Light::Area(l) => l.pdf_le(n, w),
            Light::Sphere(l) => l.pdf_le(n, w),
            Light::ConstantEnv(l) => l.pdf_le(),
            Light::EnvMap(l) => l.pdf_le(origin, w),
        }
    }

    /// Emitted power Φ [W] per channel.
    pub fn power(&self) -> Rgb {
        match self {
            Light::Point(l) => l.power(),
            Light::Spot(l) => l.power(),
            Light::Projection(l) => l.power(),
            Light::Goniometric(l) => l.power(),
            Light::Directional(l) => l.power(),
            Light::Area(l) => l.power(),
            Light::Sphere(l) => l.power(),
            Light::ConstantEnv(l) => l.power(),
            Light::EnvMap(l) => l.power(),
        }
    }

    /// Tells directional and infinite lights the scene's bounding sphere
    /// (their S_r disk and power depend on it); no-op for other lights.
    pub fn preprocess(&mut self, scene: &BoundingSphere) {
        match self {
            Light::Directional(l) => l.set_scene_bounds(*scene),
            Light::ConstantEnv(l) => l.set_scene_bounds(*scene),
            Light::EnvMap(l) => l.set_scene_bounds(*scene),
            _ => {}
        }
    }

    /// Whether S_p samples are deltas (point-like and directional lights).
    pub fn is_delta(&self) -> bool {
        matches!(
            self,
            Light::Point(_)
                | Light::Spot(_)
                | Light::Projection(_)
                | Light::Goniometric(_)
                | Light::Directional(_)
        )
    }

    /// Whether the light is at infinity and seen by escaped rays
    /// ([`Light::le`]).
    pub fn is_infinite(&self) -> bool {
        matches!(self, Light::ConstantEnv(_) | Light::EnvMap(_))
    }
}

macro_rules! impl_from_light {
    ($($variant:ident($ty:ty)),* $(,)?) => {
        $(impl From<$ty> for Light {
            fn from(l: $ty) -> Light {
                Light::$variant(l)
            }
        })*
    };
}

impl_from_light!(
    Point(PointLight),
    Spot(SpotLight),
    Projection(ProjectionLight),
    Goniometric(GoniometricLight),
    Directional(DirectionalLight),
    Area(AreaLight),
    Sphere(SphereLight),
    ConstantEnv(ConstantEnvLight),
    EnvMap(EnvMapLight),
);

/// x > 0 (false for NaN): the positivity checks on densities and
/// distances, written without a negated comparison.
#[inline]
fn positive<T: PartialOrd + Default>(x: T) -> bool {
    x > T::default()
}

/// The S_p record of a point-like light at `position` seen from `ctx`:
/// wi toward it, weight `intensity/r²`, a delta with pdf 1. None when the
/// receiver is at the light or the intensity toward it is black.
fn point_like_li(
    ctx: &LightSampleContext,
    position: Vec3,
    intensity_toward: impl FnOnce(Vec3) -> Rgb,
) -> Option<LightLiSample> {
    let to_light = position - ctx.p;
    let r2 = to_light.length_squared();
    if !(r2 > 0.0 && r2.is_finite()) {
        return None;
    }
    let distance = r2.sqrt();
    let wi = to_light / distance;
    let i = intensity_toward(-wi);
    if i.is_black() {
        return None;
    }
    Some(LightLiSample {
        wi,
        l: i / r2,
        pdf: 1.0,
        is_delta: true,
        distance,
        target: Some(LightPoint {
            p: position,
            n: Vec3::ZERO,
            p_error: Vec3::ZERO,
        }),
    })
}

/// The S_r record of a point-like light: a ray from `position` along `w`
/// with intensity `i` and directional density `pdf_dir`. None for a black
/// intensity or a zero density.
fn point_like_le(position: Vec3, w: Vec3, i: Rgb, pdf_dir: f32) -> Option<LightLeSample> {
    if i.is_black() || !positive(pdf_dir) {
        return None;
    }
    Some(LightLeSample {
        ray: Ray::new(position, w),
        le: i,
        pdf_pos: 1.0,
        pdf_dir,
        n: None,
        delta_position: true,
        delta_direction: false,
    })
}
