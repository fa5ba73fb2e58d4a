//! `light`: a light (particle) tracer — paths start on the lights and every
//! surface vertex is connected to the camera: the t = 1 strategy of
//! bidirectional path tracing (Veach 1997, ch. 10; PBRT 3e §16.1 for the
//! camera's importance W_e and §16.3 for the connection; pbrt-v4's
//! `LightPathIntegrator`).
//!
//! # The estimator
//!
//! A light `ℓ` is chosen by the scene's light selection (probability
//! `p_ℓ`, by power unless `light_selection = "uniform"`) and an emitted
//! ray is drawn with its S_r ([`crate::light::Light::sample_le`]), which
//! gives the densities of the origin per unit area and of the direction per
//! unit solid angle. The path throughput starts as the particle's flux
//!
//! ```text
//! β₀ = L_e·|cos θ₀| / (p_ℓ · p_pos · p_dir)          [W]
//! ```
//!
//! ([`crate::light::LightLeSample::beta`], with delta components of
//! density 1), and at each surface vertex `x` the BSDF is sampled in
//! [`TransportMode::Importance`] — the adjoint BSDF: no 1/η² at
//! refraction, and Veach's shading-normal factor
//! `|ωo·ns||ωi·ng| / (|ωo·ng||ωi·ns|)` (Veach 1997, eq. 5.19), applied by
//! [`crate::bxdf::Bsdf`] itself — so `β ← β · f_cos / p`.
//!
//! **Camera connection.** At every vertex with a non-delta lobe a lens
//! point is chosen with [`crate::scene::Camera::sample_wi`], which returns
//! the raster position the connection lands at, the importance `W_e`
//! (normalized over the whole image: `∫ W_e cos θ dω dA_lens = 1`) and the
//! lens point's density converted to solid angle at `x`,
//! `p = d² / (cos θ_lens · A_lens)`. If the segment is unoccluded the
//! vertex splats
//!
//! ```text
//! C = β · f*(x, ωo → ω_cam)·|cos| · W_e / p
//! ```
//!
//! (`W_e/p = W_e · cos θ_lens · A_lens / d²`: the geometry term of the
//! connection). With a box filter, pixel j's value is
//! `V_j = ∫_pixel L d(raster) = W·H · E[h_j · W_e · cos θ_lens · L / p]`,
//! because an image of W·H pixels covers the solid angle `A cos³θ` per unit
//! raster area/(W·H) with `A = 4 tan_x tan_y`; the film multiplies the
//! splats of a pass by W·H / (light paths in the pass)
//! ([`crate::film::Film::add_pass`], scaled by the render loop from
//! [`Integrator::light_paths_per_sample`]), which completes the estimator.
//!
//! Connections honour the camera's clip range exactly as camera rays do: a
//! point is seen only if its distance from the lens along the connection is
//! within `[near, far]/cos θ_lens`, and the shadow ray stops at the near
//! plane, so `light` and a camera-path integrator estimate the same image.
//!
//! # Path length (`max_depth`, Mitsuba's segment count)
//!
//! A vertex reached after `d` segments from the light, connected to the
//! camera, forms a path of `d + 1` segments; it is splatted only when
//! `d + 1 ≤ max_depth`, and the walk continues only while the next vertex
//! can still connect (`d + 2 ≤ max_depth`). `max_depth = 2` is therefore
//! direct lighting, exactly the estimand of `simple` and of `path` with the
//! same setting.
//!
//! # Emitters seen directly (paths of one segment)
//!
//! A pinhole cannot be hit by a particle, and a thin lens practically never
//! is, so paths of one segment (light → camera) are **not** splatted.
//! Instead [`Integrator::li`] returns what the camera ray sees directly:
//! `L_e` of the emitter it hits, or the environment's radiance when it
//! escapes (for `max_depth ≥ 1`). Light vertices themselves (t = 1, s = 1
//! in Veach's notation) are never connected to the camera, so nothing is
//! counted twice.
//!
//! # Russian roulette
//!
//! With `rr` on, from the `rr_depth`-th surface vertex on the walk survives
//! each scattering with the path tracer's probability
//! [`super::rr_survival`] of the throughput *relative to the emitted
//! particle's*, `q = clamp(max(β)/max(β₀), 0.05, 0.999)` (β is a flux here,
//! not a dimensionless weight), and `β ← β/q`; unbiased for any `q > 0`.
//! No η² scale is needed: importance is not scaled at refraction. The
//! 0.999 cap (not Mitsuba's 0.95) keeps the variance finite for albedos up
//! to ≈ 0.9995: a cap c makes the weights grow as (ρ/c)ⁿ while walks
//! survive with cⁿ, so the second moment Σ (ρ²/c)ⁿ is infinite for
//! ρ > √c. Measured on the closed furnace
//! (`tests/render_light_tracer_furnace.rs`, closed form 50 at ρ = 0.99):
//! with a 0.95 cap the image mean came out 44.4 at 16 spp × 16 replicates,
//! and 50.4 with one block at |z| = 5.6 at 4 spp — the erratic means and
//! variances of a heavy tail; with 0.999 it passes. `max_depth = inf` is
//! capped at [`super::SEGMENT_LIMIT`] segments, as in the path tracer.
//!
//! # Sample dimensions
//!
//! Light path `k` of a camera sample starts at dimension
//! `FIRST_INTEGRATOR_DIMENSION + k · PATH_DIMENSIONS`: light choice (1D),
//! emission position (2D), emission direction (2D), then per surface
//! vertex: lens point (2D), BSDF lobe (1D), BSDF direction (2D), Russian
//! roulette (1D), all drawn whether used or not, so every dimension means
//! the same in every sample (walks longer than `MAX_ALIGNED_VERTICES` run
//! into the next path's dimensions: correlated, not biased).

use glam::Vec2;

use super::{
    FIRST_INTEGRATOR_DIMENSION, Integrator, LiSample, RayKind, SEGMENT_LIMIT, TraceContext,
    rr_survival,
};
use crate::bxdf::{LocalBsdf, TransportMode};
use crate::color::Rgb;
use crate::film::Aovs;
use crate::geometry::Ray;
use crate::scene::Interaction;

/// Dimensions of the emission step: light choice, position, direction.
const EMISSION_DIMENSIONS: u32 = 5;

/// Dimensions per surface vertex: lens, lobe, direction, roulette.
const VERTEX_DIMENSIONS: u32 = 6;

/// Surface vertices whose dimensions are aligned across samples.
const MAX_ALIGNED_VERTICES: u32 = 64;

/// Dimensions reserved for one light path.
const PATH_DIMENSIONS: u32 = EMISSION_DIMENSIONS + VERTEX_DIMENSIONS * MAX_ALIGNED_VERTICES;

/// The light tracer (see the module documentation).
#[derive(Clone, Copy, Debug)]
pub struct LightTracer {
    paths_per_sample: u32,
}

impl Default for LightTracer {
    /// One light path per camera sample.
    fn default() -> Self {
        Self::new(1)
    }
}

/// The random numbers of one surface vertex.
struct VertexSamples {
    lens: Vec2,
    lobe: f32,
    direction: Vec2,
    roulette: f32,
}

impl VertexSamples {
    fn draw(cx: &mut TraceContext<'_>) -> Self {
        VertexSamples {
            lens: cx.sampler.next_2d(),
            lobe: cx.sampler.next_1d(),
            direction: cx.sampler.next_2d(),
            roulette: cx.sampler.next_1d(),
        }
    }
}

impl LightTracer {
    /// A light tracer that traces `paths_per_sample` (at least 1) light
    /// paths per camera sample.
    pub fn new(paths_per_sample: u32) -> Self {
        Self {
            paths_per_sample: paths_per_sample.max(1),
        }
    }

    /// Traces one light path and splats its camera connections.
    fn trace_path(&self, cx: &mut TraceContext<'_>) {
        let max_depth = cx.settings.max_depth.min(SEGMENT_LIMIT);
        let u_pick = cx.sampler.next_1d();
        let u_pos = cx.sampler.next_2d();
        let u_dir = cx.sampler.next_2d();
        // The shortest path with a surface vertex has two segments.
        if max_depth < 2 {
            return;
        }
        let Some((chosen, light)) = cx.scene.lights.sample(u_pick) else {
            return;
        };
        let Some(emitted) = light.sample_le(u_pos, u_dir) else {
            return;
        };
        let mut beta = emitted.beta() * (1.0 / chosen.pmf);
        let beta0 = beta.max_channel();
        if !beta.is_finite() {
            count_non_finite(beta, cx);
            return;
        }
        if beta0 <= 0.0 {
            return;
        }
        let mut ray = emitted.ray;
        // Segments from the light to the vertex the ray will reach.
        let mut depth: u32 = 1;
        loop {
            let u = VertexSamples::draw(cx);
            let Some(it) = cx.intersect(&ray, RayKind::Bounce) else {
                return;
            };
            let mut scratch = None;
            let Some(bsdf) = cx.scene.bsdf(&it, &mut scratch) else {
                return;
            };
            // Connect to the camera: a path of depth + 1 segments.
            if bsdf.has_non_specular() {
                connect_to_camera(&it, &bsdf, beta, u.lens, cx);
            }
            if depth.saturating_add(2) > max_depth {
                return;
            }
            // Scatter with the adjoint BSDF.
            let Some(bs) = bsdf.sample(u.lobe, u.direction, TransportMode::Importance) else {
                return;
            };
            beta *= bs.weight();
            if !beta.is_finite() {
                count_non_finite(beta, cx);
                return;
            }
            if beta.is_black() {
                return;
            }
            // Russian roulette.
            if cx.settings.rr && depth >= cx.settings.rr_depth {
                let q = rr_survival(beta, 1.0 / beta0);
                if u.roulette >= q {
                    return;
                }
                beta *= 1.0 / q;
            }
            ray = it.spawn_ray(bs.wi);
            depth += 1;
        }
    }
}

/// A non-finite throughput ends the walk and is splatted so that the film
/// rejects and counts it (`RenderStats::rejected`), never silently lost.
fn count_non_finite(beta: Rgb, cx: &mut TraceContext<'_>) {
    cx.splat(Vec2::ZERO, beta);
}

/// Splats the connection of the light-path vertex `it` (throughput `beta`,
/// in W) to a lens point chosen by `u_lens`, if the camera sees it.
fn connect_to_camera(
    it: &Interaction,
    bsdf: &LocalBsdf,
    beta: Rgb,
    u_lens: Vec2,
    cx: &mut TraceContext<'_>,
) {
    let camera = &cx.scene.camera;
    let Some(cs) = camera.sample_wi(it.hit.p, u_lens) else {
        return;
    };
    // The clip range of the camera ray from p_lens toward the vertex.
    let cos_lens = (-cs.wi).dot(camera.forward());
    let params = camera.params();
    let t_near = params.near_clip / cos_lens;
    if !(cs.distance >= t_near && cs.distance <= params.far_clip / cos_lens) {
        return;
    }
    let f = bsdf.eval_cos(cs.wi, TransportMode::Importance);
    if f.is_black() {
        return;
    }
    let shadow = it.spawn_ray_to(cs.p_lens - cs.wi * t_near);
    if cx.occluded(&shadow) {
        return;
    }
    cx.splat(cs.raster, beta * f * (cs.we / cs.pdf));
}

impl Integrator for LightTracer {
    fn name(&self) -> &'static str {
        "light"
    }

    fn li(&self, ray: &Ray, cx: &mut TraceContext<'_>) -> LiSample {
        for k in 0..self.paths_per_sample {
            if k > 0 {
                cx.sampler
                    .set_dimension(FIRST_INTEGRATOR_DIMENSION + k * PATH_DIMENSIONS);
            }
            self.trace_path(cx);
        }
        // Paths of one segment: what the camera ray sees directly.
        let Some(it) = cx.intersect(ray, RayKind::Camera) else {
            let l = if cx.settings.max_depth >= 1 {
                cx.scene.environment_radiance(ray.d)
            } else {
                Rgb::BLACK
            };
            return LiSample {
                l,
                aovs: Aovs::default(),
            };
        };
        let aovs = cx.first_hit_aovs(&it);
        let l = if cx.settings.max_depth >= 1 {
            cx.scene.le(&it)
        } else {
            Rgb::BLACK
        };
        LiSample { l, aovs }
    }

    fn light_paths_per_sample(&self) -> u32 {
        self.paths_per_sample
    }
}
