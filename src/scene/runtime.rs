//! The runtime scene the integrators query: camera, geometry, per-face
//! materials, and the lights.
//!
//! # The API for integrators
//!
//! ```text
//! scene.intersect(accel, &ray)         -> Option<Interaction>   first hit, with ns, uv, material
//! scene.bsdf(&it, &mut scratch)        -> Option<LocalBsdf>     the BSDF seen from it.wo; None: black
//! scene.le(&it)                        -> Rgb                   radiance the hit surface emits toward it.wo
//! scene.emitter(&it)                   -> Option<(usize, &Light)>  the light of the hit primitive
//! scene.environment_radiance(d)        -> Rgb                   Σ le(d) over the infinite lights (escaped ray)
//! scene.lights                         :  LightSet             .sample(u), .pmf(i), .lights(), .infinite(),
//!                                                              .emitter(geom_id, prim_id)
//! it.light_context(&bsdf)              -> LightSampleContext    the receiver for sample_li / pdf_li
//! it.shadow_ray(&light_sample)         -> Ray                   visibility ray to a LightLiSample
//! it.spawn_ray(wi)                     -> Ray                   a BSDF-sampled continuation
//! ```
//!
//! Conventions:
//!
//! - **BSDF values include the cosine** ([`LocalBsdf::eval_cos`],
//!   `BsdfSample::f_cos`); directions are world space, `it.wo` points back
//!   along the ray. The BSDF is built per hit, its shading frame for
//!   `it.wo` once, borrowing the material's BxDF (a textured one is built
//!   at `it.uv` into the caller's `scratch: Option<Bxdf>`), with the
//!   shading normal `it.ns`, the front
//!   `it.ng`, the material's sidedness (scene materials one-sided unless
//!   `two_sided`, OBJ materials two-sided) and, for anisotropic models
//!   only, a tangent: ∂p/∂u where the mesh has texture coordinates (or
//!   ∂p/∂φ on a sphere), otherwise the frame `Frame::from_normal(ns)`
//!   picks one. No allocation per hit.
//! - **The front** is the side of the geometric normal, turned to agree
//!   with the interpolated `vn` normal where a mesh has one (pbrt's rule);
//!   emitters emit on the side of their winding normal (`it.hit.ng`), as
//!   the light module defines.
//! - **Lights**: `LightSet::sample(u)` picks one light by power (or
//!   uniformly with `light_selection = "uniform"`) and returns its
//!   probability; `Light::sample_li(&it.light_context(&bsdf), u)` gives
//!   `wi`, `l` (for delta lights I/r² or E), a solid-angle `pdf` and
//!   `is_delta`. For MIS, a BSDF ray that hits an emitter gets its light
//!   density from `light.pdf_li_hit(&ctx, wi, &hit.hit)` × `lights.pmf(i)`
//!   (with the *previous* vertex's context); an escaped ray sums
//!   `lights.lights()[i].le(d)` and `pdf_li(&ctx, d)` over
//!   `lights.infinite()`.
//! - **The light context** carries the normal on `wo`'s side for surfaces
//!   that only reflect (the constant environment samples the cosine about
//!   it), and no normal for surfaces that transmit (it samples the whole
//!   sphere then). Use the same context for `sample_li` and `pdf_li`.

use std::sync::Arc;

use glam::{Vec2, Vec3};

use super::camera::Camera;
use super::desc::SceneDesc;
use super::material::Material;
use super::obj::ObjAttribute;
use crate::accel::{Accel, Hit, PreparedGeometry, PreparedShape, SurfaceHit, surface_hit};
use crate::bxdf::{Bsdf, Bxdf, LocalBsdf};
use crate::color::Rgb;
use crate::geometry::spawn::{
    offset_ray_origin, offset_ray_origin_to, segment_to_point, segment_to_surface,
};
use crate::geometry::{Aabb, Ray};
use crate::light::{Light, LightLiSample, LightSampleContext, LightSet};
use crate::render::Settings;

/// Which material each face of a shape uses.
#[derive(Clone, Debug, PartialEq)]
pub enum FaceMaterials {
    /// One material for the whole shape.
    Uniform(u32),
    /// One material per input face.
    PerFace(Vec<u32>),
}

/// What the renderer knows about one shape (geometry id = index).
#[derive(Clone, Debug)]
pub struct ShapeInfo {
    /// Name for messages.
    pub name: String,
    /// Materials of its faces.
    pub materials: FaceMaterials,
    /// Shading normals per corner.
    pub normals: Option<ObjAttribute<Vec3>>,
    /// Texture coordinates per corner.
    pub texcoords: Option<ObjAttribute<Vec2>>,
}

/// A surface point hit by a ray, with what the integrators need.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interaction {
    /// The backend-independent hit attributes (`hit.ng` is the winding
    /// normal, outward for spheres).
    pub hit: SurfaceHit,
    /// Unit direction back along the ray (toward the viewer).
    pub wo: Vec3,
    /// Unit geometric normal on the surface's front: `hit.ng`, flipped
    /// where the interpolated `vn` normal points the other way.
    pub ng: Vec3,
    /// Unit shading normal (interpolated `vn`, else `ng`), on `ng`'s side.
    pub ns: Vec3,
    /// Texture coordinates: `vt` (meshes), (u, v) of Mitsuba's rectangle,
    /// (φ/2π, θ/π) about +z on spheres, else the barycentrics.
    pub uv: Vec2,
    /// Material index.
    pub material: u32,
    /// Whether `wo` is on the front (`wo · ng > 0`).
    pub front: bool,
    /// `hit.p` offset off the surface to `wo`'s side
    /// ([`offset_ray_origin`]), the origin of every ray the vertex spawns
    /// to that side: computed once per hit rather than once per ray.
    origin: Vec3,
    /// Whether `origin` is on the side opposite `hit.ng`, by the test
    /// `offset_ray_origin` makes (`wo · hit.ng < 0`).
    origin_below: bool,
}

impl Interaction {
    /// The origin of a ray leaving the surface along (or toward a point
    /// along) `w`: [`offset_ray_origin`]`(p, p_error, hit.ng, w)`, the
    /// precomputed one when `w` leaves on `wo`'s side (every reflection).
    #[inline]
    fn origin_toward(&self, w: Vec3) -> Vec3 {
        let h = &self.hit;
        if (w.dot(h.ng) < 0.0) == self.origin_below {
            self.origin
        } else {
            offset_ray_origin(h.p, h.p_error, h.ng, w)
        }
    }

    /// The precomputed origin of rays leaving on `wo`'s side, and whether
    /// it lies on the side opposite `hit.ng` (what
    /// [`Interaction::spawn_ray`] uses when `w·hit.ng < 0` equals it).
    #[inline]
    pub fn spawn_origin(&self) -> (Vec3, bool) {
        (self.origin, self.origin_below)
    }

    /// A ray leaving the surface along `w`.
    #[inline]
    pub fn spawn_ray(&self, w: Vec3) -> Ray {
        Ray::new(self.origin_toward(w), w)
    }

    /// A shadow ray from the surface to the point `target`.
    #[inline]
    pub fn spawn_ray_to(&self, target: Vec3) -> Ray {
        segment_to_point(self.origin_toward(target - self.hit.p), target)
    }

    /// The visibility ray for a light sample: to the sampled point (offset
    /// off both surfaces for area and sphere lights), or along `wi`
    /// without end for lights at infinity. The same rays as
    /// `spawn::spawn_ray_between` and friends from the hit.
    #[inline]
    pub fn shadow_ray(&self, ls: &LightLiSample) -> Ray {
        match ls.target {
            Some(t) if t.n != Vec3::ZERO => {
                let o = self.origin_toward(t.p - self.hit.p);
                segment_to_surface(o, (t.p, t.p_error, t.n))
            }
            Some(t) => self.spawn_ray_to(t.p),
            None => self.spawn_ray(ls.wi),
        }
    }

    /// The receiver as lights see it: position, error bound and — for a
    /// BSDF that only reflects — the geometric normal on `wo`'s side.
    #[inline]
    pub fn light_context(&self, bsdf: &LocalBsdf) -> LightSampleContext {
        let n = if self.front { self.ng } else { -self.ng };
        LightSampleContext {
            p: self.hit.p,
            n: (!bsdf.flags().is_transmissive()).then_some(n),
            p_error: self.hit.p_error,
        }
    }
}

/// A scene ready to render.
#[derive(Clone, Debug)]
pub struct Scene {
    /// The description it was built from.
    pub desc: SceneDesc,
    /// The settings (file over defaults, command line over file).
    pub settings: Settings,
    /// The camera.
    pub camera: Camera,
    /// Whether the camera was chosen automatically.
    pub auto_camera: bool,
    /// The validated geometry every accelerator builds from.
    pub geometry: Arc<PreparedGeometry>,
    /// Per-shape data (index = geometry id).
    pub shapes: Vec<ShapeInfo>,
    /// Materials used by some face.
    pub materials: Vec<Material>,
    /// Every light: `[[light]]` entries, then emissive shapes in shape
    /// order.
    pub lights: LightSet,
    /// Bounds of all kept geometry.
    pub bounds: Aabb,
}

/// `b0·a[i0] + b1·a[i1] + b2·a[i2]` for face `f` of a per-corner
/// attribute, if the face has it.
fn interpolate<T>(a: &ObjAttribute<T>, f: usize, b: [f32; 3]) -> Option<T>
where
    T: Copy + std::ops::Mul<f32, Output = T> + std::ops::Add<Output = T>,
{
    let idx = *a.indices.get(f)?;
    if idx[0] == ObjAttribute::<T>::NONE {
        return None;
    }
    let v = |k: usize| a.values[idx[k] as usize] * b[k];
    Some(v(0) + v(1) + v(2))
}

impl Scene {
    /// The first hit of `ray`, as an interaction.
    pub fn intersect(&self, accel: &dyn Accel, ray: &Ray) -> Option<Interaction> {
        // Borrowed where the backend wrote it, not moved out of the
        // `Option`: the move copied it with two 16-byte loads spanning the
        // backend's narrower stores, which cannot be forwarded from the
        // store buffer and waited for them to reach the cache.
        let hit = accel.intersect(ray);
        Some(self.hit_interaction(ray, hit.as_ref()?))
    }

    /// The interaction at the backend hit `hit` of `ray` (its attributes
    /// recomputed from the primitive, [`surface_hit`]): what
    /// [`Scene::intersect`] returns, for a hit that came from a batch query.
    #[inline]
    pub fn hit_interaction(&self, ray: &Ray, hit: &Hit) -> Interaction {
        self.interaction(ray, &surface_hit(&self.geometry, ray, hit))
    }

    /// The interaction at `hit` of `ray`. Always inlined: returned through
    /// memory, its callers copied it with wider loads than its stores,
    /// which wait for the stores to retire (7–10% of the batched loop in
    /// `perf annotate`).
    #[inline(always)]
    pub fn interaction(&self, ray: &Ray, hit: &SurfaceHit) -> Interaction {
        let info = &self.shapes[hit.geom_id as usize];
        let f = hit.prim_id as usize;
        let (b1, b2) = hit.uv;
        let b = [1.0 - b1 - b2, b1, b2];
        let wo = -ray.d.normalize();
        let interpolated = info
            .normals
            .as_ref()
            .and_then(|a| interpolate(a, f, b))
            .and_then(Vec3::try_normalize)
            .filter(|n| n.is_finite());
        let (flipped, ns) = match interpolated {
            Some(n) => (n.dot(hit.ng) < 0.0, n),
            None => (false, hit.ng),
        };
        let ng = if flipped { -hit.ng } else { hit.ng };
        // wo·ng is ±(wo·hit.ng) exactly: one product serves the front test
        // and the side of the spawn origin.
        let cos_o = wo.dot(hit.ng);
        let origin_below = cos_o < 0.0;
        let uv = match &self.geometry.shapes[hit.geom_id as usize] {
            PreparedShape::Spheres(_) => sphere_uv(hit.ng),
            PreparedShape::Mesh(_) => info
                .texcoords
                .as_ref()
                .and_then(|a| interpolate(a, f, b))
                .unwrap_or(Vec2::new(b1, b2)),
        };
        let material = match &info.materials {
            FaceMaterials::Uniform(m) => *m,
            FaceMaterials::PerFace(v) => v[f],
        };
        Interaction {
            hit: *hit,
            wo,
            ng,
            ns,
            uv,
            material,
            front: if flipped { origin_below } else { cos_o > 0.0 },
            origin: offset_ray_origin_to(hit.p, hit.p_error, hit.ng, origin_below),
            origin_below,
        }
    }

    /// The material at an interaction.
    #[inline]
    pub fn material(&self, it: &Interaction) -> &Material {
        &self.materials[it.material as usize]
    }

    /// The BSDF at `it` seen from `it.wo`, its frame built once for the
    /// vertex (see the module doc); `None` where the surface scatters
    /// nothing (black emitters, `type = "none"`) or nothing toward `it.wo`
    /// (the back of a one-sided surface, `wo` in its plane). The BxDF is
    /// borrowed, not copied: from the material, or for a textured
    /// material from `scratch`, where it is built for `it.uv`.
    #[inline]
    pub fn bsdf<'a>(
        &'a self,
        it: &Interaction,
        scratch: &'a mut Option<Bxdf>,
    ) -> Option<LocalBsdf<'a>> {
        let m = self.material(it);
        let bxdf = m.bxdf_ref(it.uv, scratch)?;
        let tangent = if m.is_anisotropic() {
            self.tangent(it)
        } else {
            None
        };
        Bsdf::from_unit_normals(bxdf, it.ns, it.ng, tangent, m.sidedness).at(it.wo)
    }

    /// ∂p/∂u at the hit: from the triangle's texture coordinates, or ∂p/∂φ
    /// on a sphere; `None` without texture coordinates (or degenerate ones).
    pub fn tangent(&self, it: &Interaction) -> Option<Vec3> {
        let h = &it.hit;
        match &self.geometry.shapes[h.geom_id as usize] {
            PreparedShape::Spheres(_) => Vec3::new(-h.ng.y, h.ng.x, 0.0).try_normalize(),
            PreparedShape::Mesh(mesh) => {
                let uv = self.shapes[h.geom_id as usize].texcoords.as_ref()?;
                let idx = *uv.indices.get(h.prim_id as usize)?;
                if idx[0] == ObjAttribute::<Vec2>::NONE {
                    return None;
                }
                let [p0, p1, p2] = mesh.vertices(mesh.kept_index(h.prim_id)?);
                let [t0, t1, t2] = idx.map(|i| uv.values[i as usize]);
                // PBRT 4e §6.5.3: solve [dp02 dp12] = [duv02 duv12]·[∂p/∂u ∂p/∂v].
                let (d02, d12) = (t0 - t2, t1 - t2);
                let det = d02.x * d12.y - d02.y * d12.x;
                if det.abs() < 1e-12 {
                    return None;
                }
                ((d12.y * (p0 - p2) - d02.y * (p1 - p2)) / det).try_normalize()
            }
        }
    }

    /// The light that emits from the primitive `it` hit, with its index
    /// in `lights`.
    #[inline]
    pub fn emitter(&self, it: &Interaction) -> Option<(usize, &Light)> {
        let i = self.lights.emitter(it.hit.geom_id, it.hit.prim_id)?;
        Some((i, &self.lights.lights()[i]))
    }

    /// Radiance the surface at `it` emits toward `it.wo` (black for the
    /// back of one-sided emitters and for surfaces that do not emit).
    #[inline]
    pub fn le(&self, it: &Interaction) -> Rgb {
        match self.emitter(it) {
            Some((_, light)) => light.l_emit(it.hit.p, it.hit.ng, it.hit.uv, it.wo),
            None => Rgb::BLACK,
        }
    }

    /// Radiance arriving along a ray that leaves the scene in the unit
    /// direction `d`: the sum over the infinite lights.
    pub fn environment_radiance(&self, d: Vec3) -> Rgb {
        let lights = self.lights.lights();
        self.lights
            .infinite()
            .iter()
            .fold(Rgb::BLACK, |sum, &i| sum + lights[i].le(d))
    }

    /// Whether an escaped ray can see any light.
    pub fn has_environment(&self) -> bool {
        !self.lights.infinite().is_empty()
    }

    /// Adds `light` (a default chosen for the user) and rebuilds the set.
    pub fn add_light(&mut self, light: Light) -> Result<(), crate::light::LightError> {
        let mut all = self.lights.lights().to_vec();
        all.push(light);
        self.lights = LightSet::new(all, self.settings.light_selection, &self.bounds)?;
        Ok(())
    }
}

/// (φ/2π, θ/π) of a unit outward normal, φ about +z from +x, θ from +z
/// (Mitsuba's sphere parametrisation in world axes).
fn sphere_uv(n: Vec3) -> Vec2 {
    let phi = n.y.atan2(n.x);
    let phi = if phi < 0.0 {
        phi + std::f32::consts::TAU
    } else {
        phi
    };
    Vec2::new(
        phi / std::f32::consts::TAU,
        n.z.clamp(-1.0, 1.0).acos() / std::f32::consts::PI,
    )
}
