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
//! 2. [`PathState::shade`] on each hit or miss, which queues the vertex's
//!    shadow tests (lane, contribution, ray) and drops the paths that end;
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

use super::path::{PathParams, PathState};
use super::{BatchContext, CameraBatch, RayKind};
use crate::accel::{Coherence, Hit, SurfaceHit, surface_hits};
use crate::color::Rgb;
use crate::geometry::Ray;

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
    } = b;
    let lanes = batch.len();
    paths.clear();
    paths.extend(batch.rays.iter().map(|&ray| PathState::new(ray)));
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
        let mut kept = 0;
        for k in 0..n {
            let lane = live[k];
            let i = lane as usize;
            let (ray, hit) = (&rays[k], &hits[k]);
            let it = hit.is_hit().then(|| scene.interaction(ray, &surfaces[k]));
            let mut tcx = cx.sample(&mut samplers[i], pixels[i]);
            let pending = paths[i].shade(it.as_ref(), &mut tcx, &params, |_, _, test| {
                tests.push((lane, test.contribution));
                shadow_rays.push(test.ray);
            });
            if pending {
                live[kept] = lane;
                kept += 1;
            }
        }
        live.truncate(kept);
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
    batch.results.clear();
    batch.results.extend(paths.iter().map(PathState::result));
}
