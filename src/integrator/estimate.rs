//! The pieces of direct-lighting estimation that the `direct` and `path`
//! integrators share: the multi-sample MIS weights of each strategy, one
//! light sample (next-event estimation), and the weighting of emission that
//! a BSDF-sampled ray finds.
//!
//! # The estimator (Veach 1997, §9.2, multi-sample model)
//!
//! Direct light at a point, `L_d = ∫ f(wo, wi)|cos θi| L_e(wi) dwi`, split
//! by light: each light ℓ is a term `∫ f|cos| L_ℓ V_ℓ dwi`. Light sampling
//! draws `n_l` samples, each picking ℓ with probability `P(ℓ)` (the scene's
//! light selection) and `wi` with ℓ's solid-angle density, so its density
//! for term ℓ is `p_l(wi) = P(ℓ)·pdf_li_ℓ(wi)`. BSDF sampling draws `n_b`
//! directions with the BSDF's density `p_b(wi)`; the ray finds the one
//! light visible along `wi` (an emitter it hits, or the lights at infinity
//! when it escapes), and the weight of that term uses that light's `p_l`.
//! The combined estimate is
//!
//! ```text
//! L_d ≈ (1/n_l) Σ w_l f|cos| L / p_l  +  (1/n_b) Σ w_b f|cos| L / p_b
//! ```
//!
//! with weights `w_l + w_b = 1` wherever both strategies can produce `wi`:
//!
//! | strategy | `w_l` | `w_b` |
//! | --- | --- | --- |
//! | `light` | 1 | 0 |
//! | `bsdf` | 0 | 1 |
//! | `balance` | `n_l p_l / (n_l p_l + n_b p_b)` | `n_b p_b / (n_l p_l + n_b p_b)` |
//! | `power` | `(n_l p_l)² / ((n_l p_l)² + (n_b p_b)²)` | `(n_b p_b)² / (…)` |
//!
//! Deltas are the exceptions, whatever the strategy: a delta light (point,
//! spot, …, directional) can only be found by light sampling (weight 1),
//! a delta lobe (mirror, smooth glass or metal) only by BSDF sampling
//! (weight 1). So all four strategies estimate the same integral, and they
//! differ only in variance. `p_b` comes from [`LocalBsdf::eval_pdf`], the
//! density of the BSDF's non-delta part (a mixture's whole one-sample
//! density), evaluated with `f` in one call.

use glam::{Vec2, Vec3};

use super::TraceContext;
use crate::bxdf::{LocalBsdf, TransportMode};
use crate::color::Rgb;
use crate::geometry::Ray;
use crate::light::LightSampleContext;
use crate::render::Strategy;
use crate::sampling::{balance_heuristic, power_heuristic};
use crate::scene::{Interaction, Scene};

/// The weights of one strategy with its sample counts (see the module
/// doc).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MisWeights {
    /// Which strategy.
    pub strategy: Strategy,
    /// Light samples per shading point, `n_l`.
    pub n_light: u32,
    /// BSDF samples per shading point, `n_b`.
    pub n_bsdf: u32,
}

impl MisWeights {
    /// Whether light sampling contributes for a non-delta light (false for
    /// `bsdf`, which only samples delta lights).
    pub fn samples_area_lights(&self) -> bool {
        self.strategy != Strategy::Bsdf
    }

    /// Whether BSDF sampling contributes for a non-delta lobe (false for
    /// `light`, which only follows delta lobes).
    pub fn samples_smooth_lobes(&self) -> bool {
        self.strategy != Strategy::Light
    }

    /// `w_l` of a light sample of a non-delta light with light density
    /// `p_l` (selection × solid angle) and BSDF density `p_b` there.
    pub fn light(&self, p_l: f32, p_b: f32) -> f32 {
        match self.strategy {
            Strategy::Light => 1.0,
            Strategy::Bsdf => 0.0,
            Strategy::Balance => balance_heuristic(self.n_light, p_l, self.n_bsdf, p_b),
            Strategy::Power => power_heuristic(self.n_light, p_l, self.n_bsdf, p_b),
        }
    }

    /// `w_b` of a BSDF sample of density `p_b` (`None`: a delta lobe,
    /// weight 1) that found a light of density `p_l` (0 if light sampling
    /// cannot produce it).
    pub fn bsdf(&self, p_b: Option<f32>, p_l: f32) -> f32 {
        let Some(p_b) = p_b else { return 1.0 };
        match self.strategy {
            Strategy::Light => 0.0,
            Strategy::Bsdf => 1.0,
            Strategy::Balance => balance_heuristic(self.n_bsdf, p_b, self.n_light, p_l),
            Strategy::Power => power_heuristic(self.n_bsdf, p_b, self.n_light, p_l),
        }
    }
}

/// The random numbers of one light sample: light choice (1D) and point on
/// the light (2D), in that order in the sampler's layout.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightDraw {
    /// Chooses the light.
    pub pick: f32,
    /// Chooses the point (direction) on it.
    pub point: Vec2,
}

impl LightDraw {
    /// The next three dimensions of `cx.sampler`. Inlined: returned
    /// through memory, its three 4-byte stores were read back with an
    /// 8-byte load, which waits for them to retire (`perf annotate`).
    #[inline(always)]
    pub fn next(cx: &mut TraceContext<'_>) -> LightDraw {
        let pick = cx.sampler.next_1d();
        let point = cx.sampler.next_2d();
        LightDraw { pick, point }
    }
}

/// A light sample that carries light, waiting for its visibility: the
/// weighted contribution `w_l f|cos| L / p_l` it adds if nothing blocks
/// `ray`, the shadow ray to the sampled point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowTest {
    /// What the sample adds when visible.
    pub contribution: Rgb,
    /// The visibility ray ([`Interaction::shadow_ray`]).
    pub ray: Ray,
}

impl ShadowTest {
    /// What the sample adds once its shadow ray is traced: the
    /// contribution, or black if the ray is `occluded`.
    #[inline]
    pub fn visible(&self, occluded: bool) -> Rgb {
        if occluded {
            Rgb::BLACK
        } else {
            self.contribution
        }
    }
}

/// The first half of one light sample at `it` (next-event estimation):
/// draws the light and the point with `u`, and returns the weighted
/// contribution with its shadow ray — `None` (adds nothing, no ray to
/// trace) when the strategy does not sample the chosen light or the sample
/// carries nothing. [`ShadowTest::visible`] is the second half, once
/// the ray is traced (at once by [`sample_light`], in a batch by the
/// batched path tracer). `ctx` must be `it.light_context(bsdf)` (MIS
/// evaluates the same density later from it).
#[inline]
pub fn light_sample(
    scene: &Scene,
    it: &Interaction,
    bsdf: &LocalBsdf,
    ctx: &LightSampleContext,
    mis: &MisWeights,
    u: LightDraw,
) -> Option<ShadowTest> {
    let (chosen, light) = scene.lights.sample(u.pick)?;
    let is_delta = light.is_delta();
    if !is_delta && !mis.samples_area_lights() {
        return None;
    }
    // Matched by reference: the sample (~80 bytes) stays where the light
    // wrote it.
    let sampled = light.sample_li(ctx, u.point);
    let ls = sampled.as_ref()?;
    // The BSDF density is only needed for MIS, which delta lights skip.
    let (f, p_b) = if ls.is_delta {
        (bsdf.eval_cos(ls.wi, TransportMode::Radiance), 0.0)
    } else {
        bsdf.eval_pdf(ls.wi, TransportMode::Radiance)
    };
    let p_l = chosen.pmf * ls.pdf;
    if f.is_black() || p_l.is_nan() || p_l <= 0.0 {
        return None;
    }
    let w = if ls.is_delta {
        1.0
    } else {
        mis.light(p_l, p_b)
    };
    if w == 0.0 {
        return None;
    }
    Some(ShadowTest {
        contribution: f * ls.l * (w / p_l),
        ray: it.shadow_ray(ls),
    })
}

/// One weighted light sample at `it`, its shadow ray traced at once:
/// `w_l f|cos| L V / p_l`, black when [`light_sample`] gives nothing or
/// the shadow ray is blocked.
pub fn sample_light(
    cx: &mut TraceContext<'_>,
    it: &Interaction,
    bsdf: &LocalBsdf,
    ctx: &LightSampleContext,
    mis: &MisWeights,
    u: LightDraw,
) -> Rgb {
    match light_sample(cx.scene, it, bsdf, ctx, mis, u) {
        Some(test) => test.visible(cx.occluded(&test.ray)),
        None => Rgb::BLACK,
    }
}

/// Emission of the surface `hit` toward the previous vertex, found by a
/// BSDF-sampled ray from the receiver `ctx` along `wi` with BSDF density
/// `p_b` (`None`: a delta lobe), times its MIS weight `w_b`. The light
/// density is that of the light actually hit: its selection probability
/// times `pdf_li_hit` (one-sided emitters seen from the back are black).
pub fn emission_found(
    scene: &Scene,
    hit: &Interaction,
    ctx: &LightSampleContext,
    wi: Vec3,
    p_b: Option<f32>,
    mis: &MisWeights,
) -> Rgb {
    let Some((i, light)) = scene.emitter(hit) else {
        return Rgb::BLACK;
    };
    let le = light.l_emit(hit.hit.p, hit.hit.ng, hit.hit.uv, hit.wo);
    if le.is_black() {
        return le;
    }
    let p_l = match p_b {
        Some(_) => scene.lights.pmf(i) * light.pdf_li_hit(ctx, wi, &hit.hit),
        None => 0.0,
    };
    le * mis.bsdf(p_b, p_l)
}

/// Radiance of the lights at infinity along the escaped BSDF-sampled ray
/// `d` from `ctx`, each weighted with its own light density (selection ×
/// `pdf_li`), as [`emission_found`].
///
/// Inlined for its common answer, black without lights at infinity; a
/// call that returned it read the value back with other loads than the
/// callee's stores, which waited for them to retire (`perf annotate`).
#[inline]
pub fn environment_found(
    scene: &Scene,
    ctx: &LightSampleContext,
    d: Vec3,
    p_b: Option<f32>,
    mis: &MisWeights,
) -> Rgb {
    if scene.lights.infinite().is_empty() {
        return Rgb::BLACK;
    }
    environment_lights_found(scene, ctx, d, p_b, mis)
}

/// [`environment_found`] with some light at infinity.
#[inline(never)]
fn environment_lights_found(
    scene: &Scene,
    ctx: &LightSampleContext,
    d: Vec3,
    p_b: Option<f32>,
    mis: &MisWeights,
) -> Rgb {
    let lights = scene.lights.lights();
    let mut sum = Rgb::BLACK;
    for &i in scene.lights.infinite() {
        let le = lights[i].le(d);
        if le.is_black() {
            continue;
        }
        let p_l = match p_b {
            Some(_) => scene.lights.pmf(i) * lights[i].pdf_li(ctx, d),
            None => 0.0,
        };
        sum += le * mis.bsdf(p_b, p_l);
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;

    fn weights(strategy: Strategy) -> MisWeights {
        MisWeights {
            strategy,
            n_light: 2,
            n_bsdf: 3,
        }
    }

    #[test]
    fn weights_of_both_strategies_sum_to_one() {
        for s in [
            Strategy::Light,
            Strategy::Bsdf,
            Strategy::Balance,
            Strategy::Power,
        ] {
            let m = weights(s);
            for (p_l, p_b) in [(0.3, 7.0), (12.0, 0.01), (1.0, 1.0)] {
                let sum = m.light(p_l, p_b) + m.bsdf(Some(p_b), p_l);
                assert!((sum - 1.0).abs() < 1e-6, "{s:?}: {sum}");
            }
            // A delta lobe always counts fully.
            assert_eq!(m.bsdf(None, 5.0), 1.0);
        }
    }

    #[test]
    fn counts_enter_the_heuristics() {
        // n_l p_l = 2, n_b p_b = 3: balance 2/5, power 4/13.
        assert!((weights(Strategy::Balance).light(1.0, 1.0) - 0.4).abs() < 1e-6);
        assert!((weights(Strategy::Power).light(1.0, 1.0) - 4.0 / 13.0).abs() < 1e-6);
        // A light BSDF sampling cannot reach takes the whole weight.
        assert_eq!(weights(Strategy::Power).light(1.0, 0.0), 1.0);
        assert_eq!(weights(Strategy::Balance).bsdf(Some(2.0), 0.0), 1.0);
    }
}
