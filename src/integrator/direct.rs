//! `direct`: emission seen by the camera plus direct illumination at the
//! first hit, by the strategy the settings name — light sampling, BSDF
//! sampling, or MIS with the balance or power heuristic — with `n_l =
//! light_samples` light samples and `n_b = bsdf_samples` BSDF samples per
//! shading point (Veach 1997, ch. 9; the weights and the delta cases are in
//! [`super::estimate`]).
//!
//! The camera ray returns what it sees: the environment if it escapes, the
//! emission of the surface it hits toward the camera (black on the back of
//! one-sided emitters). With `max_depth ≥ 2` (segments, as Mitsuba counts
//! them) the first hit adds
//!
//! ```text
//! (1/n_l) Σ_k w_l f|cos| L V / p_l   +   (1/n_b) Σ_k w_b f|cos| L_found / p_b
//! ```
//!
//! where a BSDF ray finds the emission of the surface it hits (weighted with
//! the density of the light actually hit) or, escaping, the environment.
//! Delta lobes (mirrors, smooth glass) are found only by BSDF samples, delta
//! lights only by light samples, for every strategy: so `light` still shows
//! the lights reflected in a mirror (with `n_b ≥ 1`), and `bsdf` still
//! shows point lights (with `n_l ≥ 1`); samples a strategy gives weight 0
//! trace no ray. Deeper paths (indirect light) are the `path` integrator's.
//!
//! Dimensions (from [`super::FIRST_INTEGRATOR_DIMENSION`]): `n_l` light
//! samples of (choice 1D, point 2D), then `n_b` BSDF samples of (lobe 1D,
//! direction 2D), drawn at the first hit in that fixed order.

use super::estimate::{LightDraw, MisWeights, emission_found, environment_found, sample_light};
use super::{Integrator, LiSample, RayKind, TraceContext};
use crate::bxdf::{LocalBsdf, TransportMode};
use crate::color::Rgb;
use crate::film::Aovs;
use crate::geometry::Ray;
use crate::render::Settings;
use crate::scene::Interaction;

/// The direct-illumination integrator.
#[derive(Clone, Copy, Debug, Default)]
pub struct DirectLighting;

/// The weights of `settings`' strategy and counts.
pub(super) fn mis_weights(settings: &Settings, n_bsdf: u32) -> MisWeights {
    MisWeights {
        strategy: settings.strategy,
        n_light: settings.light_samples,
        n_bsdf,
    }
}

impl Integrator for DirectLighting {
    fn name(&self) -> &'static str {
        "direct"
    }

    fn li(&self, ray: &Ray, cx: &mut TraceContext<'_>) -> LiSample {
        let Some(it) = cx.intersect(ray, RayKind::Camera) else {
            return LiSample {
                l: cx.scene.environment_radiance(ray.d),
                aovs: Aovs::default(),
            };
        };
        let aovs = cx.first_hit_aovs(&it);
        let mut l = cx.scene.le(&it);
        if cx.settings.max_depth >= 2 {
            let mut scratch = None;
            if let Some(bsdf) = cx.scene.bsdf(&it, &mut scratch) {
                let (from_lights, from_bsdf) = direct_light(cx, &it, &bsdf);
                // In the path tracer's order of additions, so that both
                // give the same image from the same numbers.
                l += from_lights;
                l += from_bsdf;
            }
        }
        LiSample { l, aovs }
    }
}

/// The two-strategy estimate of direct light at `it` (module doc): the
/// light-sampling and the BSDF-sampling sums, each divided by its count.
fn direct_light(cx: &mut TraceContext<'_>, it: &Interaction, bsdf: &LocalBsdf) -> (Rgb, Rgb) {
    let mis = mis_weights(cx.settings, cx.settings.bsdf_samples);
    let ctx = it.light_context(bsdf);
    let mut from_lights = Rgb::BLACK;
    for _ in 0..mis.n_light {
        let u = LightDraw::next(cx);
        if bsdf.has_non_specular() {
            from_lights += sample_light(cx, it, bsdf, &ctx, &mis, u);
        }
    }
    let mut from_bsdf = Rgb::BLACK;
    for _ in 0..mis.n_bsdf {
        let uc = cx.sampler.next_1d();
        let u = cx.sampler.next_2d();
        let Some(bs) = bsdf.sample(uc, u, TransportMode::Radiance) else {
            continue;
        };
        let p_b = (!bs.is_specular()).then_some(bs.pdf);
        if p_b.is_some() && !mis.samples_smooth_lobes() {
            continue;
        }
        let beta = bs.weight();
        if beta.is_black() {
            continue;
        }
        let ray = it.spawn_ray(bs.wi);
        let found = match cx.intersect(&ray, RayKind::Bounce) {
            Some(hit) => emission_found(cx.scene, &hit, &ctx, bs.wi, p_b, &mis),
            None => environment_found(cx.scene, &ctx, bs.wi, p_b, &mis),
        };
        from_bsdf += beta * found;
    }
    let mean = |sum: Rgb, n: u32| {
        if n > 0 { sum * (1.0 / n as f32) } else { sum }
    };
    (mean(from_lights, mis.n_light), mean(from_bsdf, mis.n_bsdf))
}
