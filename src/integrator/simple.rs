//! `simple`: emission seen directly plus direct lighting by light sampling
//! — the integrator that renders the bundled scenes before the full
//! `direct`/`path` integrators of issue 7.
//!
//! A camera ray that escapes sees the environment (the sum of the infinite
//! lights' radiance). At the first hit `x` it returns
//! `L_e(x → camera) + L_direct`, where `L_direct` (for `max_depth ≥ 2`,
//! counting segments as Mitsuba does) is estimated with one light `ℓ`
//! chosen by the scene's light selection (probability `p_ℓ`, by power
//! unless `light_selection = "uniform"`) and one sample of it:
//!
//! ```text
//! L_direct ≈ f(wo, wi)·|cos θi| · L_ℓ(wi) · V / (p_ℓ · p(wi))
//! ```
//!
//! with `p(wi)` the light's solid-angle density (`Light::sample_li`; for
//! delta lights `p = 1` and `L_ℓ` is I/r² or E) and `f·|cos|` from
//! [`crate::bxdf::Bsdf::eval_cos`]. No MIS and no BSDF sampling: every
//! light type works, and so does the non-delta part of every material
//! (delta lobes — mirrors, smooth glass and conductors — receive no direct
//! light, as in any light-sampling-only estimator; indirect light is not
//! computed). Unbiased for direct lighting (PBRT 4e §13.4, one-sample
//! light selection).
//!
//! Dimensions (from [`super::FIRST_INTEGRATOR_DIMENSION`], where the
//! render loop leaves the cursor): light choice (1D), light sample (2D),
//! drawn before tracing so every dimension means the same in every sample.

use super::{Integrator, LiSample, RayKind, TraceContext};
use crate::bxdf::TransportMode;
use crate::film::Aovs;
use crate::geometry::Ray;

/// The simple direct-lighting integrator.
#[derive(Clone, Copy, Debug, Default)]
pub struct SimpleDirect;

impl Integrator for SimpleDirect {
    fn name(&self) -> &'static str {
        "simple"
    }

    fn li(&self, ray: &Ray, cx: &mut TraceContext<'_>) -> LiSample {
        let u_pick = cx.sampler.next_1d();
        let u_light = cx.sampler.next_2d();
        let Some(it) = cx.intersect(ray, RayKind::Camera) else {
            return LiSample {
                l: cx.scene.environment_radiance(ray.d),
                aovs: Aovs::default(),
            };
        };
        let aovs = cx.first_hit_aovs(&it);
        let mut l = cx.scene.le(&it);
        if cx.settings.max_depth < 2 {
            return LiSample { l, aovs };
        }
        let mut scratch = None;
        let Some(bsdf) = cx.scene.bsdf(&it, &mut scratch) else {
            return LiSample { l, aovs };
        };
        if !bsdf.has_non_specular() {
            return LiSample { l, aovs };
        }
        let Some((chosen, light)) = cx.scene.lights.sample(u_pick) else {
            return LiSample { l, aovs };
        };
        let ctx = it.light_context(&bsdf);
        let Some(ls) = light.sample_li(&ctx, u_light) else {
            return LiSample { l, aovs };
        };
        let f = bsdf.eval_cos(ls.wi, TransportMode::Radiance);
        if f.is_black() || cx.occluded(&it.shadow_ray(&ls)) {
            return LiSample { l, aovs };
        }
        l += f * ls.l * (1.0 / (ls.pdf * chosen.pmf));
        LiSample { l, aovs }
    }
}
