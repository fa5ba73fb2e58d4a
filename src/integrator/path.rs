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
//! ([`super::estimate::light_sample`]) and one BSDF sample that continues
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
//! # Drivers
//!
//! The estimator is written once, as a state machine over one path
//! ([`PathState`]: β, L, `eta_scale`, the previous vertex for MIS, the
//! segment count, the pending light samples and continuation). Each vertex
//! is two steps: [`PathState::shade`] takes what the last segment found,
//! adds its emission and draws the vertex's light samples (each a
//! weighted contribution and a shadow ray, [`super::estimate::ShadowTest`])
//! and its BSDF sample; once the shadow rays are traced,
//! [`PathState::finish_vertex`] adds the visible light samples and
//! continues the path (throughput, roulette). `shade` hands the vertex's
//! light samples and BSDF sample to its driver ([`VertexDriver`]), which
//! computes them at once or later. Two drivers run it: the scalar `li`
//! traces every ray as it is needed, and the batched driver
//! (`super::wavefront`) advances many paths together, tracing their
//! segments and shadow rays in batches and finishing Lambert vertices
//! several at a time (`super::vertex_lanes`). Both draw the same random
//! numbers and do the same arithmetic per path, in the same order, so they
//! give bit-identical samples.
//!
//! # Dimensions
//!
//! Per vertex, from [`super::FIRST_INTEGRATOR_DIMENSION`]: `n_l` × (light
//! choice 1D, light point 2D), BSDF lobe 1D, BSDF direction 2D, roulette
//! 1D — `3 n_l + 4` dimensions, drawn together when the vertex scatters.

use super::direct::mis_weights;
use super::estimate::{
    LightDraw, MisWeights, ShadowTest, emission_found, environment_found, light_sample,
};
use super::vertex_lanes::FlatReceiver;
use super::{BatchContext, CameraBatch, Integrator, LiSample, RayKind, TraceContext};
use crate::accel::Accel;
use crate::bxdf::{BsdfSample, LocalBsdf, TransportMode};
use crate::color::Rgb;
use crate::film::Aovs;
use crate::geometry::Ray;
use crate::light::LightSampleContext;
use crate::render::Settings;
use crate::scene::{Interaction, Scene};
use glam::Vec2;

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
#[derive(Clone, Copy, Debug)]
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

/// The settings a path reads at every vertex, derived once per driver
/// call.
#[derive(Clone, Copy, Debug)]
pub(super) struct PathParams {
    pub(super) mis: MisWeights,
    /// `1 / n_l`, the weight of each light sample's contribution (derived
    /// here once rather than per vertex).
    inv_light_samples: f32,
    /// `max_depth`, capped at [`SEGMENT_LIMIT`].
    max_depth: u32,
    rr: bool,
    rr_depth: u32,
}

impl PathParams {
    pub(super) fn new(settings: &Settings) -> PathParams {
        let mis = mis_weights(settings, 1);
        PathParams {
            mis,
            inv_light_samples: 1.0 / mis.n_light as f32,
            max_depth: settings.max_depth.min(SEGMENT_LIMIT),
            rr: settings.rr,
            rr_depth: settings.rr_depth,
        }
    }
}

/// One light sample a vertex asks its driver for (module doc,
/// "Drivers"): the vertex, its BSDF and light context, and the sample's
/// random numbers.
#[derive(Clone, Copy)]
pub(super) struct LightQuery<'q, 'b> {
    pub(super) it: &'q Interaction,
    pub(super) bsdf: &'q LocalBsdf<'b>,
    pub(super) ctx: &'q LightSampleContext,
    pub(super) u: LightDraw,
}

impl LightQuery<'_, '_> {
    /// The sample's contribution and shadow ray ([`light_sample`]).
    #[inline]
    pub(super) fn sample(&self, scene: &Scene, mis: &MisWeights) -> Option<ShadowTest> {
        light_sample(scene, self.it, self.bsdf, self.ctx, mis, self.u)
    }
}

/// The BSDF sample a vertex asks its driver for: the vertex, its BSDF and
/// the sample's random numbers.
#[derive(Clone, Copy)]
pub(super) struct ScatterQuery<'q, 'b> {
    pub(super) it: &'q Interaction,
    pub(super) bsdf: &'q LocalBsdf<'b>,
    pub(super) uc: f32,
    pub(super) u: Vec2,
}

impl ScatterQuery<'_, '_> {
    /// The BSDF sample ([`LocalBsdf::sample`], radiance mode).
    #[inline]
    pub(super) fn sample(&self) -> Option<BsdfSample> {
        self.bsdf.sample(self.uc, self.u, TransportMode::Radiance)
    }
}

/// A driver's answer to a [`ScatterQuery`].
pub(super) enum Scattered {
    /// The sample (`None`: the BSDF gave none).
    Now(Option<BsdfSample>),
    /// The driver computes it later, and then calls
    /// [`PathState::scattered_later`] before [`PathState::finish_vertex`].
    /// Only for a non-delta reflection (every sample it can give).
    Later,
}

/// How a driver answers the queries of [`PathState::shade`].
pub(super) trait VertexDriver {
    /// Adds the light sample `query` to the vertex's sum `nee` (black
    /// included) once its shadow ray is traced — at once or later, but
    /// before [`PathState::finish_vertex`].
    fn light(&mut self, cx: &mut TraceContext<'_>, nee: &mut Rgb, query: LightQuery<'_, '_>);

    /// The BSDF sample `query`, now or later.
    fn scatter(&mut self, cx: &mut TraceContext<'_>, query: ScatterQuery<'_, '_>) -> Scattered;
}

/// The scalar driver's answers: everything at once, each shadow ray
/// traced as it is asked for.
struct AtOnce<'m>(&'m MisWeights);

impl VertexDriver for AtOnce<'_> {
    #[inline]
    fn light(&mut self, cx: &mut TraceContext<'_>, nee: &mut Rgb, query: LightQuery<'_, '_>) {
        if let Some(test) = query.sample(cx.scene, self.0) {
            *nee += test.visible(cx.occluded(&test.ray));
        }
    }

    #[inline]
    fn scatter(&mut self, _: &mut TraceContext<'_>, query: ScatterQuery<'_, '_>) -> Scattered {
        Scattered::Now(query.sample())
    }
}

/// The BSDF sample that continues a path, kept from [`PathState::shade`]
/// until [`PathState::finish_vertex`] applies it.
#[derive(Clone, Copy, Debug)]
struct Scatter {
    /// `f|cos|/p` of the sample.
    weight: Rgb,
    /// `η'²` of a transmission, for `eta_scale`.
    eta_squared: Option<f32>,
    /// The vertex's roulette variate.
    u_rr: f32,
}

/// One path of the estimator between ray queries (module doc, "Drivers"):
/// what the scalar driver keeps on its stack and the batched driver keeps
/// per lane (~170 bytes).
#[derive(Clone, Debug)]
pub(super) struct PathState {
    /// The segment to trace next: the camera ray, then each continuation.
    pub(super) ray: Ray,
    /// Radiance gathered so far.
    l: Rgb,
    /// Throughput β.
    beta: Rgb,
    /// `Π η'²` over transmissions.
    eta_scale: f32,
    /// The first hit's AOVs.
    aovs: Aovs,
    /// The vertex the next segment leaves (`None`: the camera).
    prev: Option<Previous>,
    /// Segments traced so far.
    segments: u32,
    /// The current vertex's sum of light samples, completed as its shadow
    /// rays are resolved.
    pub(super) nee: Rgb,
    /// The continuation sampled at the current vertex (`None`: the path
    /// ends there once its light samples are added).
    scatter: Option<Scatter>,
}

impl PathState {
    /// A path about to trace `camera_ray`.
    pub(super) fn new(camera_ray: Ray) -> PathState {
        PathState {
            ray: camera_ray,
            l: Rgb::BLACK,
            beta: Rgb::WHITE,
            eta_scale: 1.0,
            aovs: Aovs::default(),
            prev: None,
            segments: 0,
            nee: Rgb::BLACK,
            scatter: None,
        }
    }

    /// [`PathState::new`], in place.
    #[inline]
    pub(super) fn restart(&mut self, camera_ray: Ray) {
        *self = PathState::new(camera_ray);
    }

    /// The counter kind of [`PathState::ray`].
    pub(super) fn ray_kind(&self) -> RayKind {
        if self.segments == 0 {
            RayKind::Camera
        } else {
            RayKind::Bounce
        }
    }

    /// The sample's value once the path has ended.
    pub(super) fn result(&self) -> LiSample {
        LiSample {
            l: self.l,
            aovs: self.aovs,
        }
    }

    /// Writes [`PathState::result`] into `out`, field by field.
    #[inline]
    pub(super) fn write_result(&self, out: &mut LiSample) {
        out.l = self.l;
        out.aovs = self.aovs;
    }

    /// The first half of a vertex: `hit` is what [`PathState::ray`] found
    /// (`None`: it escaped). Adds the emission (or environment) it finds;
    /// then, if another segment is allowed and the surface scatters, draws
    /// the vertex's light samples, handing each [`LightQuery`] to
    /// `driver` with the sum [`PathState::nee`] it belongs to (the driver
    /// adds what [`LightQuery::sample`] gives once its shadow ray is
    /// traced, black included), and the BSDF sample that continues the
    /// path (into [`PathState::ray`]; a [`ScatterQuery`], which `driver`
    /// answers at once or later). Returns whether
    /// the vertex waits for [`PathState::finish_vertex`] (false: the path
    /// has ended).
    #[inline]
    pub(super) fn shade(
        &mut self,
        hit: Option<&Interaction>,
        cx: &mut TraceContext<'_>,
        params: &PathParams,
        driver: &mut impl VertexDriver,
    ) -> bool {
        let mis = &params.mis;
        self.segments += 1;
        // Emission found by this segment.
        let Some(it) = hit else {
            self.l += self.beta
                * match &self.prev {
                    None => cx.scene.environment_radiance(self.ray.d),
                    Some(p) => environment_found(cx.scene, &p.ctx, self.ray.d, p.p_b, mis),
                };
            return false;
        };
        if self.segments == 1 {
            self.aovs = cx.first_hit_aovs(it);
        }
        self.l += self.beta
            * match &self.prev {
                None => cx.scene.le(it),
                Some(p) => emission_found(cx.scene, it, &p.ctx, self.ray.d, p.p_b, mis),
            };
        if self.segments >= params.max_depth {
            return false;
        }
        let mut scratch = None;
        let local = cx.scene.bsdf(it, &mut scratch);
        let Some(bsdf) = &local else {
            return false;
        };
        let ctx = it.light_context(bsdf);
        // Next-event estimation.
        self.nee = Rgb::BLACK;
        for _ in 0..mis.n_light {
            let u = LightDraw::next(cx);
            if bsdf.has_non_specular() {
                let query = LightQuery {
                    it,
                    bsdf,
                    ctx: &ctx,
                    u,
                };
                driver.light(cx, &mut self.nee, query);
            }
        }
        // The BSDF sample that continues the path.
        let uc = cx.sampler.next_1d();
        let u = cx.sampler.next_2d();
        let u_rr = cx.sampler.next_1d();
        let query = ScatterQuery { it, bsdf, uc, u };
        let bs = match driver.scatter(cx, query) {
            Scattered::Now(Some(bs)) => bs,
            Scattered::Now(None) => {
                self.scatter = None;
                return true;
            }
            Scattered::Later => {
                self.defer_scatter(ctx, u_rr);
                return true;
            }
        };
        // Only read if the path goes on.
        self.prev = Some(Previous {
            ctx,
            p_b: (!bs.is_specular()).then_some(bs.pdf),
        });
        self.ray = it.spawn_ray(bs.wi);
        self.scatter = Some(Scatter {
            weight: bs.weight(),
            eta_squared: bs.flags.is_transmissive().then_some(bs.eta * bs.eta),
            u_rr,
        });
        true
    }

    /// [`PathState::shade`] for a hit the batched driver's receiver pass
    /// prepared as a flat Lambert vertex ([`FlatReceiver`]): the same
    /// steps and draws, with what `Scene::interaction` and `Scene::bsdf`
    /// give there — no emission (no light emits from the shape), no AOVs
    /// (with AOVs on, the pass leaves the first hits to `shade`), one
    /// light sample —
    /// and `queue(light draw, BSDF sample's 2D draw)` in place of the
    /// driver's queries: it queues the vertex, whose BSDF sample is
    /// computed later ([`Scattered::Later`]).
    #[inline]
    pub(super) fn shade_flat(
        &mut self,
        vertex: &FlatReceiver,
        cx: &mut TraceContext<'_>,
        params: &PathParams,
        queue: impl FnOnce(LightDraw, Vec2),
    ) -> bool {
        debug_assert_eq!(params.mis.n_light, 1, "flat vertices take one light sample");
        self.segments += 1;
        // The emission found there, black, added as `shade` adds it.
        self.l += self.beta * Rgb::BLACK;
        if self.segments >= params.max_depth || !vertex.scatters {
            return false;
        }
        self.nee = Rgb::BLACK;
        let light = LightDraw::next(cx);
        // The lobe choice: one lobe, drawn and not read.
        let _ = cx.sampler.next_1d();
        let u = cx.sampler.next_2d();
        let u_rr = cx.sampler.next_1d();
        queue(light, u);
        self.defer_scatter(vertex.ctx, u_rr);
        true
    }

    /// What a vertex keeps when its driver computes its BSDF sample later
    /// ([`Scattered::Later`]): the light context, and the placeholders of
    /// a non-delta reflection, which `scattered_later` completes.
    #[inline]
    fn defer_scatter(&mut self, ctx: LightSampleContext, u_rr: f32) {
        self.prev = Some(Previous {
            ctx,
            p_b: Some(0.0),
        });
        self.scatter = Some(Scatter {
            weight: Rgb::BLACK,
            eta_squared: None,
            u_rr,
        });
    }

    /// Completes a vertex whose BSDF sample the driver computed later
    /// ([`Scattered::Later`]): `sample` is the continuation ray, the
    /// weight `f|cos|/p` and the density p of a non-delta reflection, or
    /// `None` where the BSDF gave no sample — what `shade` would have set.
    #[inline]
    pub(super) fn scattered_later(&mut self, sample: Option<(Ray, Rgb, f32)>) {
        match (sample, &mut self.prev, &mut self.scatter) {
            (Some((ray, weight, pdf)), Some(prev), Some(scatter)) => {
                self.ray = ray;
                prev.p_b = Some(pdf);
                scatter.weight = weight;
            }
            _ => self.scatter = None,
        }
    }

    /// The second half of a vertex, once every shadow ray `shade` handed
    /// out has been resolved into [`PathState::nee`]: adds the mean of the
    /// light samples, then applies the BSDF sample and Russian roulette.
    /// Returns whether the path goes on along [`PathState::ray`].
    #[inline]
    pub(super) fn finish_vertex(&mut self, params: &PathParams) -> bool {
        if params.mis.n_light > 0 {
            self.l += self.beta * self.nee * params.inv_light_samples;
        }
        // `shade` sets `scatter` on every vertex it hands here, so it is
        // read, not taken.
        let Some(scatter) = self.scatter else {
            return false;
        };
        self.beta *= scatter.weight;
        if let Some(e2) = scatter.eta_squared {
            self.eta_scale *= e2;
        }
        if !self.beta.is_finite() {
            self.l += self.beta;
            return false;
        }
        if self.beta.is_black() {
            return false;
        }
        // Russian roulette.
        if params.rr && self.segments >= params.rr_depth {
            let q = rr_survival(self.beta, self.eta_scale);
            if scatter.u_rr >= q {
                return false;
            }
            self.beta *= 1.0 / q;
        }
        true
    }
}

impl Integrator for PathTracer {
    fn name(&self) -> &'static str {
        "path"
    }

    /// The scalar driver: one path, each ray traced as it is needed.
    fn li(&self, camera_ray: &Ray, cx: &mut TraceContext<'_>) -> LiSample {
        let params = PathParams::new(cx.settings);
        let mut path = PathState::new(*camera_ray);
        loop {
            let hit = cx.intersect(&path.ray, path.ray_kind());
            let pending = path.shade(hit.as_ref(), cx, &params, &mut AtOnce(&params.mis));
            if !pending || !path.finish_vertex(&params) {
                break;
            }
        }
        path.result()
    }

    /// Batches wherever the backend has a batch path of its own (Embree's
    /// packets); the BVH's batch query is a loop of single rays, where the
    /// batched driver only adds its bookkeeping (measured: docs/benchmarks.md).
    fn batches(&self, accel: &dyn Accel) -> bool {
        accel.backend() == crate::accel::Backend::Embree
    }

    /// The batched driver (`src/integrator/wavefront.rs`).
    fn li_batch(&self, batch: &mut CameraBatch, cx: &mut BatchContext<'_>) {
        super::wavefront::li_batch(batch, cx);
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
