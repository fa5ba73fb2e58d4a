//! The path tracer's batched ("wavefront") driver: the paths of a
//! [`CameraBatch`] advance together, one stage at a time, so that each kind
//! of ray is traced in one batch query (Embree's 16-wide packets; Laine,
//! Karras & Aila, "Megakernels Considered Harmful", HPG 2013, for the
//! structure).
//!
//! Per round, over the live paths in lane order:
//!
//! 1. their next segments (the camera rays in the first round, coherent;
//!    continuations after) through [`Accel::intersect_batch`];
//! 2. the receiver pass ([`VertexLanes::prepare_receivers`]): every hit on
//!    a flat, non-emitting Lambert surface becomes a vertex in the lanes,
//!    eight at a time — its ωo, spawn origin, frame and BSDF — where the
//!    render sends all light samples to the lanes; then, per hit or miss,
//!    [`PathState::shade_flat`] on those (the draws, the light pick, the
//!    queueing) and [`PathState::shade`] on the others, which queues the
//!    vertex's shadow tests (lane, contribution, ray) and drops the paths
//!    that end. A Lambert vertex is queued whole instead — its light
//!    sample from an area light and its BSDF sample — in its hit's slot,
//!    and finished with the others eight lanes at a time
//!    ([`super::vertex_lanes`]), which adds its shadow test to the queue
//!    and its continuation to the path;
//! 3. the queued shadow rays through [`Accel::occluded_batch`] (coherent in
//!    the first round: from nearby points toward the lights), each visible
//!    contribution added to its path's [`PathState::nee`] in queue order —
//!    per path, the order of its light samples, as the scalar driver adds
//!    them;
//! 4. [`PathState::finish_vertex`], dropping the paths that end (compaction:
//!    the live list keeps lane order).
//!
//! [`Accel::intersect_batch`]: crate::accel::Accel::intersect_batch
//! [`Accel::occluded_batch`]: crate::accel::Accel::occluded_batch
//!
//! Every path draws from its own lane's sampler (the copy the render loop
//! made at its camera ray: for every sampler kind cheaper than
//! re-positioning one sampler per lane and vertex, `docs/benchmarks.md`)
//! and runs the estimator's arithmetic in the scalar driver's order, so
//! each lane's value is bit-identical to `li` whenever the batch queries
//! answer as the single-ray ones do (`tests/render_batches.rs`; Embree's
//! packet and single-ray kernels may name different triangles of an exact
//! tie on a shared edge, at the same `t`). The buffers live per thread and
//! are reused by every batch.

use std::cell::RefCell;

use super::TraceContext;
use super::estimate::MisWeights;
use super::path::{LightQuery, PathParams, PathState, ScatterQuery, Scattered, VertexDriver};
use super::vertex_lanes::{self, FlatSurfaces, Route, VertexLanes};
use super::{BatchContext, CameraBatch, LiSample, RayKind};
use crate::accel::{Coherence, Hit, SurfaceHit, surface_hits};
use crate::color::Rgb;
use crate::geometry::Ray;
use crate::light::AreaTriangleDraw;

/// The per-thread working set of the driver (about 400 bytes per lane
/// with one light sample per vertex).
#[derive(Default)]
struct Buffers {
    /// One path per lane.
    paths: Vec<PathState>,
    /// Lanes whose path is still live, in lane order.
    live: Vec<u32>,
    /// The live paths' segments and what they hit.
    rays: Vec<Ray>,
    hits: Vec<Hit>,
    /// The attributes of those hits ([`surface_hits`]).
    surfaces: Vec<SurfaceHit>,
    /// Queued shadow tests: the lane and contribution of each, its ray at
    /// the same index of `shadow_rays` (queued there directly, the slice
    /// the batch query reads), and the answers.
    tests: Vec<(u32, Rgb)>,
    shadow_rays: Vec<Ray>,
    occluded: Vec<bool>,
    /// Lambert vertices finished several at a time (`vertex_lanes`), one
    /// slot per hit of the round.
    lanes: VertexLanes,
    /// The scene's surfaces whose hits the lanes prepare themselves.
    flat: FlatSurfaces,
}

/// The batched driver's answers to one vertex's queries: light samples
/// queued as shadow tests, Lambert vertices queued whole (their light
/// sample, if `vertex_lanes::route` takes it, with their BSDF sample) for
/// `VertexLanes::resolve`, anything else computed at once.
struct Batched<'b> {
    mis: &'b MisWeights,
    /// The vertex's slot (its hit's index in the round) and lane.
    slot: usize,
    lane: u32,
    tests: &'b mut Vec<(u32, Rgb)>,
    shadow_rays: &'b mut Vec<Ray>,
    queued: &'b mut VertexLanes,
    /// The vertex's light sample, routed to the lanes, until its BSDF
    /// sample (asked next) queues the vertex.
    light: Option<(f32, AreaTriangleDraw)>,
}

impl VertexDriver for Batched<'_> {
    #[inline]
    fn light(&mut self, cx: &mut TraceContext<'_>, _: &mut Rgb, query: LightQuery<'_, '_>) {
        match vertex_lanes::route(cx.scene, &query, self.mis) {
            Route::Lanes(pmf, draw) => self.light = Some((pmf, draw)),
            Route::Nothing => {}
            Route::Scalar => {
                if let Some(test) = query.sample(cx.scene, self.mis) {
                    self.tests.push((self.lane, test.contribution));
                    self.shadow_rays.push(test.ray);
                }
            }
        }
    }

    #[inline]
    fn scatter(&mut self, _: &mut TraceContext<'_>, query: ScatterQuery<'_, '_>) -> Scattered {
        match query.bsdf.lambert_view() {
            Some(view) => {
                let light = self.light.take();
                self.queued
                    .push(self.slot, self.lane, query.it, &view, query.u, light);
                Scattered::Later
            }
            None => {
                // `route` sends a light sample to the lanes only with a
                // Lambert BSDF, which queues the vertex: none is left over.
                debug_assert!(self.light.is_none(), "a light sample without its vertex");
                Scattered::Now(query.sample())
            }
        }
    }
}

thread_local! {
    static BUFFERS: RefCell<Buffers> = RefCell::new(Buffers::default());
}

/// Evaluates every lane of `batch` with the path tracer (module doc).
pub(super) fn li_batch(batch: &mut CameraBatch, cx: &mut BatchContext<'_>) {
    BUFFERS.with(|b| run(&mut b.borrow_mut(), batch, cx));
}

fn run(b: &mut Buffers, batch: &mut CameraBatch, cx: &mut BatchContext<'_>) {
    let params = PathParams::new(cx.settings);
    let (scene, accel) = (cx.scene, cx.accel);
    let Buffers {
        paths,
        live,
        rays,
        hits,
        surfaces,
        tests,
        shadow_rays,
        occluded,
        lanes: queued,
        flat,
    } = b;
    flat.fill(scene, &params.mis);
    // The first hits' AOVs read their `Interaction`.
    let aovs = cx.settings.aovs.any();
    let lanes = batch.len();
    // Restarted in place: a `PathState` built and then moved went through
    // the stack, read back with other loads than its stores, which waited
    // for them to retire (`perf annotate`).
    if let (true, Some(&first)) = (paths.len() < lanes, batch.rays.first()) {
        paths.resize(lanes, PathState::new(first));
    }
    for (path, &ray) in paths.iter_mut().zip(&batch.rays) {
        path.restart(ray);
    }
    // Every per-lane slice has the length `lanes`, so one check of a lane
    // index serves all three.
    let paths = &mut paths[..lanes];
    let samplers = &mut batch.samplers[..lanes];
    let pixels = &batch.pixels[..lanes];
    live.clear();
    live.extend(0..lanes as u32);
    let mut kind = RayKind::Camera;
    while !live.is_empty() {
        // 1. Trace the live paths' segments.
        let n = live.len();
        rays.clear();
        rays.extend(live.iter().map(|&i| paths[i as usize].ray));
        hits.resize(n, Hit::MISS);
        // Camera rays, and the shadow rays from their hits, are coherent;
        // after a bounce neither is (measured: the flag on later shadow
        // rays costs ~4% more instructions in Embree).
        let coherence = match kind {
            RayKind::Camera => Coherence::Coherent,
            _ => Coherence::Incoherent,
        };
        accel.intersect_batch(rays, &mut hits[..n], coherence);
        cx.counters.count_n(kind, n);
        // 2. Shade the vertices, queueing their shadow rays.
        tests.clear();
        shadow_rays.clear();
        let (rays, hits) = (&rays[..n], &hits[..n]);
        surface_hits(&scene.geometry, rays, hits, surfaces);
        queued.begin(n);
        if !(aovs && kind == RayKind::Camera) {
            queued.prepare_receivers(scene, flat, rays, hits, surfaces);
        }
        let mut kept = 0;
        for k in 0..n {
            let lane = live[k];
            let i = lane as usize;
            let mut tcx = cx.sample(&mut samplers[i], pixels[i]);
            let pending = if let Some(vertex) = queued.receiver(k) {
                paths[i].shade_flat(&vertex, &mut tcx, &params, |light, u| {
                    queued.queue_flat(k, lane, u, light);
                })
            } else {
                let (ray, hit) = (&rays[k], &hits[k]);
                // Built in place (no `Option` of a moved value): copying the
                // `Interaction` just written read it with wider loads than
                // its stores, which waits for the stores to retire
                // (measured: 7% of this loop's time in `perf annotate`).
                let interaction;
                let it = if hit.is_hit() {
                    interaction = scene.interaction(ray, &surfaces[k]);
                    Some(&interaction)
                } else {
                    None
                };
                let mut driver = Batched {
                    mis: &params.mis,
                    slot: k,
                    lane,
                    tests,
                    shadow_rays,
                    queued,
                    light: None,
                };
                paths[i].shade(it, &mut tcx, &params, &mut driver)
            };
            if pending {
                live[kept] = lane;
                kept += 1;
            }
        }
        live.truncate(kept);
        // 2b. Finish the queued Lambert vertices: their shadow rays join
        // the queue after the others' (with one light sample per vertex,
        // as `vertex_lanes::route` requires, a path's sum has one term),
        // their continuations go to their paths.
        if !queued.is_empty() {
            queued.draw_triangles(scene);
            queued.resolve(
                &params.mis,
                |lane, contribution, ray| {
                    tests.push((lane, contribution));
                    shadow_rays.push(ray);
                },
                |lane, sample| paths[lane as usize].scattered_later(sample),
            );
        }
        // 3. Resolve the shadow rays.
        if !tests.is_empty() {
            let m = tests.len();
            occluded.resize(m, false);
            accel.occluded_batch(shadow_rays, &mut occluded[..m], coherence);
            cx.counters.count_n(RayKind::Shadow, m);
            for (&(lane, contribution), &occluded) in tests.iter().zip(occluded.iter()) {
                // What `ShadowTest::visible` adds, black included.
                paths[lane as usize].nee += if occluded { Rgb::BLACK } else { contribution };
            }
        }
        // 4. Continue the paths.
        live.retain(|&lane| paths[lane as usize].finish_vertex(&params));
        kind = RayKind::Bounce;
    }
    // Written field by field into place: a `LiSample` built and then
    // moved went through the stack, read back with wider loads than its
    // stores (`perf annotate`).
    batch.results.resize(lanes, LiSample::default());
    for (result, path) in batch.results.iter_mut().zip(paths.iter()) {
        path.write_result(result);
    }
}
