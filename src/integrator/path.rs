//! `path`: a unidirectional path tracer with next-event estimation and
//! multiple importance sampling at every vertex, and Russian roulette
//! (PBRT 4e §13.4 `PathIntegrator`; Veach 1997, ch. 9–10).
//!
//! # The estimator
//!
//! A path starts with the camera ray. At each vertex `x_j` (j = 1 the first
//! hit) it adds the emission the vertex sends back — for j = 1 (and after
//! a delta lobe) at full weight, otherwise with the BSDF sample's MIS weight
//! `w_b`, using the density of the light actually hit
//! ([`super::estimate::emission_found`]) — then, if another segment is
//! allowed, `n_l = light_samples` light samples weighted `w_l`
//! ([`super::estimate::sample_light`]) and one BSDF sample that continues
//! the path. Its throughput `β` is the product of `f|cos|/p` and the
//! roulette factors; the escaped ray adds the environment, weighted the
//! same way. The strategy setting is honoured: `power` (default) and
//! `balance` weight the two with the heuristic (counts `n_l` and 1),
//! `light` keeps only light samples for non-delta lights (emission found by
//! a BSDF ray after a non-delta lobe then counts 0), `bsdf` only BSDF
//! samples (light samples only for delta lights). All four estimate the
//! same image.
//!
//! `max_depth` counts segments as Mitsuba does: 1 = what the camera sees,
//! 2 = direct light, k = paths of up to k segments. `inf` is capped at
//! [`SEGMENT_LIMIT`] so that a closed lossless scene with roulette off
//! ends (its radiance is infinite anyway).
//!
//! # Refraction and the η² scale
//!
//! Radiance crossing into a medium of relative index η' is scaled by 1/η'²
//! (the dielectric's `f` includes it in radiance mode, Veach 1997 §5.2), so
//! β inside glass is ~1/η'² of what it will be once the path leaves it.
//! Russian roulette should not kill a path for that: as pbrt-v4 does, the
//! integrator tracks `eta_scale = Π η'²` over transmissions and uses
//! `β·eta_scale` for the survival probability; β itself keeps the physical
//! 1/η'² factors, so the radiance is exact.
//!
//! # Russian roulette
//!
//! From vertex `rr_depth` on (vertex j ≥ `rr_depth`; `rr = off` disables
//! it), after sampling the BSDF, the path survives with probability
//! `q = clamp(max channel of β·eta_scale, 0.05, 0.999)` and then `β /= q`,
//! which keeps the estimator unbiased (Arvo & Kirk 1990). pbrt-v4's rule is
//! `min(1, β·eta_scale)`; the floor 0.05 gives dim paths a fair chance
//! (weights stay ≤ 20× their β), and the cap 0.999 makes paths in closed
//! lossless scenes end (mean 1000 extra vertices). Mitsuba 3's lower cap of
//! 0.95 is avoided: with albedo ρ > √0.95 it makes the weights grow as
//! (ρ/0.95)^j while paths survive with 0.95^j, and the variance,
//! Σ (ρ²/0.95)^j, is infinite — the ρ = 0.99 closed furnace shows it.
//!
//! # NaN and ∞
//!
//! Nothing is sanitised: a non-finite throughput ends the path and is
//! added to the result, so the film rejects the sample and counts it
//! (`RenderStats::rejected`).
//!
//! # Dimensions
//!
//! Per vertex, from [`super::FIRST_INTEGRATOR_DIMENSION`]: `n_l` × (light
//! choice 1D, light point 2D), BSDF lobe 1D, BSDF direction 2D, roulette
//! 1D — `3 n_l + 4` dimensions, drawn together when the vertex scatters.

use super::direct::mis_weights;
use super::estimate::{LightDraw, emission_found, environment_found, sample_light};
use super::{Integrator, LiSample, RayKind, TraceContext};
use crate::bxdf::TransportMode;
use crate::color::Rgb;
use crate::film::Aovs;
use crate::geometry::Ray;
use crate::light::LightSampleContext;

/// The most segments a path may have (what `max_depth = inf` means).
pub const SEGMENT_LIMIT: u32 = 1 << 16;

/// Smallest Russian-roulette survival probability.
pub const RR_MIN_SURVIVAL: f32 = 0.05;

/// Largest Russian-roulette survival probability.
pub const RR_MAX_SURVIVAL: f32 = 0.999;

/// The path tracer.
#[derive(Clone, Copy, Debug, Default)]
pub struct PathTracer;

/// What the next vertex needs of the previous one for MIS.
struct Previous {
    /// The previous receiver, as its light samples saw it.
    ctx: LightSampleContext,
    /// BSDF density of the continuation (`None`: a delta lobe).
    p_b: Option<f32>,
}

/// The survival probability of a path with throughput `beta` and
/// refraction scale `eta_scale` (module doc). The integrator ends a path
/// whose throughput is not finite before it asks.
pub fn rr_survival(beta: Rgb, eta_scale: f32) -> f32 {
    (beta * eta_scale)
        .max_channel()
        .clamp(RR_MIN_SURVIVAL, RR_MAX_SURVIVAL)
}

impl Integrator for PathTracer {
    fn name(&self) -> &'static str {
        "path"
    }

    fn li(&self, camera_ray: &Ray, cx: &mut TraceContext<'_>) -> LiSample {
        let settings = cx.settings;
        let mis = mis_weights(settings, 1);
        let max_depth = settings.max_depth.min(SEGMENT_LIMIT);
        let mut l = Rgb::BLACK;
        let mut beta = Rgb::WHITE;
        let mut eta_scale = 1.0f32;
        let mut aovs = Aovs::default();
        let mut prev: Option<Previous> = None;
        let mut ray = *camera_ray;
        let mut segments = 0u32;
        loop {
            let kind = if segments == 0 {
                RayKind::Camera
            } else {
                RayKind::Bounce
            };
            let hit = cx.intersect(&ray, kind);
            segments += 1;
            // Emission found by this segment.
            // Matched by reference: the interaction stays where it was built.
            let Some(it) = &hit else {
                l += beta
                    * match &prev {
                        None => cx.scene.environment_radiance(ray.d),
                        Some(p) => environment_found(cx.scene, &p.ctx, ray.d, p.p_b, &mis),
                    };
                break;
            };
            if segments == 1 {
                aovs = cx.first_hit_aovs(it);
            }
            l += beta
                * match &prev {
                    None => cx.scene.le(it),
                    Some(p) => emission_found(cx.scene, it, &p.ctx, ray.d, p.p_b, &mis),
                };
            if segments >= max_depth {
                break;
            }
            let mut scratch = None;
            let local = cx.scene.bsdf(it, &mut scratch);
            let Some(bsdf) = &local else {
                break;
            };
            let ctx = it.light_context(bsdf);
            // Next-event estimation.
            let mut nee = Rgb::BLACK;
            for _ in 0..mis.n_light {
                let u = LightDraw::next(cx);
                if bsdf.has_non_specular() {
                    nee += sample_light(cx, it, bsdf, &ctx, &mis, u);
                }
            }
            if mis.n_light > 0 {
                l += beta * nee * (1.0 / mis.n_light as f32);
            }
            // Continue the path by BSDF sampling.
            let uc = cx.sampler.next_1d();
            let u = cx.sampler.next_2d();
            let u_rr = cx.sampler.next_1d();
            let Some(bs) = bsdf.sample(uc, u, TransportMode::Radiance) else {
                break;
            };
            beta *= bs.weight();
            if bs.flags.is_transmissive() {
                eta_scale *= bs.eta * bs.eta;
            }
            if !beta.is_finite() {
                l += beta;
                break;
            }
            if beta.is_black() {
                break;
            }
            prev = Some(Previous {
                ctx,
                p_b: (!bs.is_specular()).then_some(bs.pdf),
            });
            ray = it.spawn_ray(bs.wi);
            // Russian roulette.
            if settings.rr && segments >= settings.rr_depth {
                let q = rr_survival(beta, eta_scale);
                if u_rr >= q {
                    break;
                }
                beta *= 1.0 / q;
            }
        }
        LiSample { l, aovs }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn survival_follows_the_throughput_within_its_clamp() {
        assert_eq!(rr_survival(Rgb::new(0.2, 0.5, 0.1), 1.0), 0.5);
        // Inside glass β carries 1/η²; the scale undoes it.
        assert_eq!(rr_survival(Rgb::gray(1.0 / 2.25), 2.25), RR_MAX_SURVIVAL);
        assert_eq!(rr_survival(Rgb::gray(1e-4), 1.0), RR_MIN_SURVIVAL);
        assert_eq!(rr_survival(Rgb::gray(3.0), 1.0), RR_MAX_SURVIVAL);
    }
}
