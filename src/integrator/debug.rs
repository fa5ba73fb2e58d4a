//! Debug integrators that cost one or two rays per sample: `albedo`,
//! `normal`, `depth` (values of the first hit) and `ao` (ambient
//! occlusion).

use super::{Integrator, LiSample, RayKind, TraceContext};
use crate::color::Rgb;
use crate::film::Aovs;
use crate::geometry::{Frame, Ray};
use crate::sampling::sample_cosine_hemisphere;

/// Which first-hit value to show.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DebugKind {
    /// Diffuse reflectance.
    Albedo,
    /// Shading normal mapped from [−1, 1] to [0, 1].
    Normal,
    /// Distance along the camera ray.
    Depth,
}

/// Shows one first-hit value.
#[derive(Clone, Copy, Debug)]
pub struct DebugIntegrator(pub DebugKind);

impl Integrator for DebugIntegrator {
    fn name(&self) -> &'static str {
        match self.0 {
            DebugKind::Albedo => "albedo",
            DebugKind::Normal => "normal",
            DebugKind::Depth => "depth",
        }
    }

    fn li(&self, ray: &Ray, cx: &mut TraceContext<'_>) -> LiSample {
        let Some(it) = cx.intersect(ray, RayKind::Camera) else {
            return LiSample::default();
        };
        let aovs = Aovs::at(cx.scene, &it);
        let l = match self.0 {
            DebugKind::Albedo => aovs.albedo,
            DebugKind::Normal => Rgb::from_array((0.5 * aovs.normal + 0.5).to_array()),
            DebugKind::Depth => Rgb::gray(aovs.depth),
        };
        LiSample { l, aovs }
    }
}

/// Ambient occlusion: the cosine-weighted fraction of the hemisphere on the
/// viewer's side that is unoccluded, `(1/π) ∫ V cos θ dω`, estimated with
/// one cosine-distributed shadow ray (so each sample is 0 or 1).
#[derive(Clone, Copy, Debug)]
pub struct AmbientOcclusion;

impl Integrator for AmbientOcclusion {
    fn name(&self) -> &'static str {
        "ao"
    }

    fn li(&self, ray: &Ray, cx: &mut TraceContext<'_>) -> LiSample {
        let u = cx.sampler.next_2d();
        let Some(it) = cx.intersect(ray, RayKind::Camera) else {
            return LiSample::default();
        };
        let aovs = Aovs::at(cx.scene, &it);
        let ng = if it.front { it.ng } else { -it.ng };
        let wi = Frame::from_normal(ng).to_world(sample_cosine_hemisphere(u));
        let l = if cx.occluded(&it.spawn_ray(wi)) {
            Rgb::BLACK
        } else {
            Rgb::WHITE
        };
        LiSample { l, aovs }
    }
}
