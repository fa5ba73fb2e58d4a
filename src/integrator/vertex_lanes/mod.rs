//! The Lambert vertices of the batched path tracer, eight at a time: their
//! light sample (from an area light with the area strategy) and their BSDF
//! sample with its continuation ray.
//!
//! [`super::estimate::light_sample`] runs one light sample as one
//! dependent chain (the point on the triangle, its distance, the density's
//! division, the BSDF, the MIS weight's f64 division, the two offset ends
//! of the shadow ray), and [`crate::bxdf::LocalBsdf::sample`] one
//! cosine-weighted direction (the concentric map's polynomial, the frame,
//! the side tests, the spawn origin), lane after lane. Here the batched
//! driver queues each Lambert vertex once its draws are made and its light
//! and triangle picked (the scalar part: alias tables are lookups), and
//! [`VertexLanes::resolve`] finishes them with the [`crate::lanes`] types,
//! so that each operation serves several vertices (SIMD) and their chains
//! overlap. Every lane performs the scalar code's IEEE operations in its
//! order, each of its branches a select, so each vertex gets the same
//! light contribution, shadow ray, weight and continuation bit for bit
//! (`tests/render_batches.rs` compares whole images with the scalar
//! driver; `avx2.rs` has the unit test of the two instantiations). Three
//! rare branches are finished per lane in scalar code, as the scalar code
//! does them: a light density that is not a normal f32 (recomputed in
//! f64), and a shadow or continuation ray that leaves on the other side of
//! the surface than the vertex's precomputed origin.
//!
//! The queue has one slot per hit of the round. Before the scalar loop, the
//! receiver pass ([`VertexLanes::prepare_receivers`]) fills the slots of
//! hits on flat Lambert surfaces ([`flat`]) itself, eight lanes at a time,
//! with what `Scene::interaction`, `Scene::bsdf` and [`VertexLanes::push`]
//! would give them; the loop then only makes their draws
//! (`PathState::shade_flat`, [`VertexLanes::queue_flat`]), and their
//! light and triangle picks come after it, eight lanes at a time
//! ([`VertexLanes::draw_triangles`], [`draw`]: 7,254 → 7,042
//! instructions a sample against picks made one at a time). Callgrind, Cornell
//! box, independent sampler, `--spp 4` − `--spp 2`: 8,522 → 7,219
//! instructions a sample (−15.3%), 1.11× faster on one thread
//! (`docs/benchmarks.md`, "The receiver pass").

mod avx2;
mod draw;
mod flat;

use std::f32::consts::FRAC_PI_4;

use avx2::Avx2;
pub(super) use flat::FlatSurfaces;

use glam::{Vec2, Vec3};

use super::estimate::{LightDraw, MisWeights};
use super::path::LightQuery;
use crate::accel::{Hit, SurfaceHit};
use crate::bxdf::LambertView;
use crate::color::Rgb;
use crate::geometry::Ray;
use crate::geometry::float::gamma;
use crate::geometry::spawn::{SHADOW_EPSILON, offset_ray_origin};
use crate::lanes::{D8, F8, LANES, M8, V8};
use crate::light::{
    AreaLaneDraw, AreaTriangleDraw, Light, LightSampleContext, LightSet, area_pdf_f64_as_f32,
};
use crate::render::Strategy;
use crate::sampling::sin_cos_quarter_turn;
use crate::scene::{Interaction, Scene};

/// Where a light sample is computed ([`route`]).
pub(super) enum Route {
    /// Queued with its vertex for [`VertexLanes`]: the chosen light's
    /// probability and the triangle draw.
    Lanes(f32, AreaTriangleDraw),
    /// `light_sample` gives nothing (no light, or no triangle).
    Nothing,
    /// Anything else: `light_sample` itself, at once.
    Scalar,
}

/// How `query`'s light sample is computed: with its vertex by
/// [`VertexLanes`] for a one-lobe Lambert BSDF and an area light with the
/// area strategy, under a strategy that samples lights with one sample per
/// vertex; by `light_sample` otherwise. Picks the light and its triangle
/// as `light_sample` does (the same draws).
#[inline]
pub(super) fn route(scene: &Scene, query: &LightQuery<'_, '_>, mis: &MisWeights) -> Route {
    if !mis.samples_area_lights() || mis.n_light != 1 || !query.bsdf.is_lambert() {
        return Route::Scalar;
    }
    let u = query.u;
    let Some((chosen, light)) = scene.lights.sample(u.pick) else {
        return Route::Nothing;
    };
    let Light::Area(area) = light else {
        return Route::Scalar;
    };
    match area.lane_draw(u.point) {
        AreaLaneDraw::Ready(draw) => Route::Lanes(chosen.pmf, draw),
        AreaLaneDraw::Nothing => Route::Nothing,
        AreaLaneDraw::Scalar => Route::Scalar,
    }
}

/// The inputs of [`LANES`] slots (hits of the round), one lane each.
#[derive(Clone, Copy, Debug, Default)]
struct Chunk {
    /// Slots queued as Lambert vertices.
    queued: M8,
    /// Slots the receiver pass made flat Lambert vertices
    /// ([`flat`]), those of them whose BSDF scatters toward ωo, and their
    /// light-context normal (`ng` on ωo's side).
    flat: M8,
    scatters: M8,
    ctx_n: V8,
    /// The pass's inputs besides the receiver's: the ray's direction, and
    /// whether the material is one-sided.
    d: V8,
    one_sided: M8,
    /// The receiver: `hit.p`, `hit.p_error`, `hit.ng`.
    p: V8,
    p_error: V8,
    hit_ng: V8,
    /// Its precomputed spawn origin and that origin's side of `hit.ng`.
    origin: V8,
    origin_below: M8,
    /// Its BSDF ([`LambertView`]): ρ/π as xyz = rgb, the frame, the
    /// geometric normal, ωo·ng and ωo's local z.
    f: V8,
    s: V8,
    t: V8,
    n: V8,
    ng: V8,
    go: F8,
    wo_z: F8,
    /// The BSDF sample's 2D draw.
    su0: F8,
    su1: F8,
    /// Lanes whose light sample is queued too.
    lit: M8,
    /// Flat vertices whose light sample is drawn but not picked yet
    /// ([`VertexLanes::queue_flat`]), and their light pick's draw (their
    /// point's 2D draw waits in `u0`, `u1`).
    pending: M8,
    pick: F8,
    /// The light's triangle, its front normal, and the point's 2D sample.
    v0: V8,
    v1: V8,
    v2: V8,
    light_n: V8,
    u0: F8,
    u1: F8,
    /// The light's 1/A, two-sidedness, radiance (xyz = rgb), and the
    /// probability that the light was chosen.
    inv_area: F8,
    two_sided: M8,
    radiance: V8,
    pmf: F8,
}

impl Chunk {
    /// Lane `i`'s light sample: the chosen light's probability `pmf` and
    /// the triangle draw.
    #[inline]
    fn set_light(&mut self, i: usize, pmf: f32, draw: &AreaTriangleDraw) {
        self.lit.set(i, true);
        self.v0.set(i, draw.v[0]);
        self.v1.set(i, draw.v[1]);
        self.v2.set(i, draw.v[2]);
        self.light_n.set(i, draw.n);
        self.u0.0[i] = draw.u.x;
        self.u1.0[i] = draw.u.y;
        self.inv_area.0[i] = draw.inv_area;
        self.two_sided.set(i, draw.two_sided);
        let l = draw.radiance;
        self.radiance.set(i, Vec3::new(l.r, l.g, l.b));
        self.pmf.0[i] = pmf;
    }
}

/// What a lane needs only in its scalar steps.
#[derive(Clone, Copy, Debug)]
struct LaneExtra {
    /// The caller's lane.
    lane: u32,
    /// The light's area (the f64 density).
    area: f64,
}

/// One slot per hit of a round ([`VertexLanes::begin`]): its Lambert
/// vertex, if queued, waits there for [`VertexLanes::resolve`]. Reused
/// batch after batch: the chunks are never cleared, only their masks, and
/// overwritten lane by lane (a fresh zeroed chunk per [`LANES`] vertices
/// cost more than filling it).
#[derive(Debug, Default)]
pub(super) struct VertexLanes {
    chunks: Vec<Chunk>,
    /// Per slot.
    extra: Vec<LaneExtra>,
    /// Slots in this round.
    slots: usize,
    /// Slots queued.
    queued: usize,
}

/// A flat Lambert vertex the receiver pass prepared
/// ([`VertexLanes::receiver`]): what the path reads of it.
#[derive(Clone, Copy, Debug)]
pub(super) struct FlatReceiver {
    /// Whether its BSDF scatters toward ωo (`Scene::bsdf` is `Some`).
    pub(super) scatters: bool,
    /// Its light-sample context (`Interaction::light_context`).
    pub(super) ctx: LightSampleContext,
}

/// The finished light samples of one chunk.
struct LightDone {
    /// Lanes with a sample that carries light.
    ok: M8,
    /// `w_l f|cos| L / p_l` (xyz = rgb).
    contribution: V8,
    /// The shadow ray's origin and direction (`tnear` 0,
    /// `tfar` 1 − [`SHADOW_EPSILON`]).
    o: V8,
    d: V8,
}

/// The finished BSDF samples of one chunk.
struct ScatterDone {
    /// Lanes with a sample.
    ok: M8,
    /// The continuation ray's origin and (unit) direction, over [0, ∞).
    o: V8,
    wi: V8,
    /// `f|cos|/p` (xyz = rgb) and p.
    weight: V8,
    pdf: F8,
}

impl VertexLanes {
    /// Starts a round of `slots` hits, none queued.
    pub(super) fn begin(&mut self, slots: usize) {
        let chunks = slots.div_ceil(LANES);
        if self.chunks.len() < chunks {
            self.chunks.resize(chunks, Chunk::default());
        }
        for c in &mut self.chunks[..chunks] {
            c.queued = M8::default();
            c.flat = M8::default();
            c.lit = M8::default();
            c.pending = M8::default();
        }
        if self.extra.len() < slots {
            self.extra.resize(slots, LaneExtra { lane: 0, area: 0.0 });
        }
        self.slots = slots;
        self.queued = 0;
    }

    /// Whether nothing is queued.
    pub(super) fn is_empty(&self) -> bool {
        self.queued == 0
    }

    /// The receiver pass: makes every hit of the round that `surfaces`
    /// says is on a flat Lambert surface ([`flat`]) a prepared vertex —
    /// what `Scene::interaction`, `Scene::bsdf` and [`VertexLanes::push`]
    /// would give it, eight lanes at a time. `rays`, `hits` and `hit_at`
    /// are the round's, one per slot.
    pub(super) fn prepare_receivers(
        &mut self,
        scene: &Scene,
        surfaces: &FlatSurfaces,
        rays: &[Ray],
        hits: &[Hit],
        hit_at: &[SurfaceHit],
    ) {
        let avx2 = Avx2::detect();
        let n = self.slots.min(rays.len()).min(hits.len()).min(hit_at.len());
        let chunks = &mut self.chunks[..n.div_ceil(LANES)];
        // The gather, for every chunk before the lane work: the kernel
        // reads each of these lane-by-lane stores as a vector, and a load
        // that spans stores just made waits for them to retire (measured:
        // the mask test and the kernel's loads stalled with one chunk
        // gathered at a time).
        for (j, c) in chunks.iter_mut().enumerate() {
            let base = j * LANES;
            for i in 0..LANES.min(n - base) {
                let k = base + i;
                if !hits[k].is_hit() {
                    continue;
                }
                let h = &hit_at[k];
                let Some(m) = surfaces.material(scene, h.geom_id, h.prim_id) else {
                    continue;
                };
                c.flat.set(i, true);
                c.d.set(i, rays[k].d);
                c.p.set(i, h.p);
                c.p_error.set(i, h.p_error);
                c.hit_ng.set(i, h.ng);
                c.f.set(i, Vec3::new(m.f.r, m.f.g, m.f.b));
                c.one_sided.set(i, m.one_sided);
            }
        }
        for c in chunks {
            if c.flat.any() {
                match avx2 {
                    Some(avx2) => avx2.prepare_receiver(c),
                    None => prepare_receiver_baseline(c),
                }
            }
        }
    }

    /// Slot `slot`'s flat Lambert vertex, if the receiver pass prepared
    /// one.
    #[inline]
    pub(super) fn receiver(&self, slot: usize) -> Option<FlatReceiver> {
        let (c, i) = (&self.chunks[slot / LANES], slot % LANES);
        c.flat.get(i).then(|| FlatReceiver {
            scatters: c.scatters.get(i),
            ctx: LightSampleContext {
                p: c.p.get(i),
                n: Some(c.ctx_n.get(i)),
                p_error: c.p_error.get(i),
            },
        })
    }

    /// Queues slot `slot`'s vertex (prepared by the receiver pass, or
    /// written by [`VertexLanes::push`]) for lane `lane`: its BSDF
    /// sample's 2D draw `u`, and its light sample if `light` holds one
    /// (the chosen light's probability and the triangle draw).
    #[inline]
    fn queue(&mut self, slot: usize, lane: u32, u: Vec2, light: Option<(f32, AreaTriangleDraw)>) {
        let i = slot % LANES;
        let c = &mut self.chunks[slot / LANES];
        c.queued.set(i, true);
        c.su0.0[i] = u.x;
        c.su1.0[i] = u.y;
        let mut area = 0.0;
        c.lit.set(i, false);
        if let Some((pmf, draw)) = light {
            c.set_light(i, pmf, &draw);
            area = draw.area;
        }
        self.extra[slot] = LaneExtra { lane, area };
        self.queued += 1;
    }

    /// [`VertexLanes::queue`] for a flat vertex, with its light draw
    /// `light`: kept in its lane for [`VertexLanes::draw_triangles`],
    /// which picks the light and its triangle as `route` does, for every
    /// flat vertex of the round after the scalar loop (which picks none
    /// in a scene without lights).
    #[inline]
    pub(super) fn queue_flat(&mut self, slot: usize, lane: u32, u: Vec2, light: LightDraw) {
        self.queue(slot, lane, u, None);
        let (c, i) = (&mut self.chunks[slot / LANES], slot % LANES);
        c.pending.set(i, true);
        c.pick.0[i] = light.pick;
        c.u0.0[i] = light.point.x;
        c.u1.0[i] = light.point.y;
    }

    /// The light and triangle picks of the flat vertices
    /// [`VertexLanes::queue_flat`] left, as `route` makes them
    /// (`LightSet::sample`, `AreaLight::lane_draw`), eight lanes at a time
    /// ([`draw`]). Out of the scalar loop, in one loop of their own: the
    /// alias picks are chains of dependent f64 operations (the bin, its
    /// division), which here overlap, eight in a few SIMD instructions.
    pub(super) fn draw_triangles(&mut self, scene: &Scene) {
        let chunks = &mut self.chunks[..self.slots.div_ceil(LANES)];
        let extra = &mut self.extra[..self.slots];
        match Avx2::detect() {
            Some(avx2) => avx2.draw_triangles(chunks, extra, &scene.lights),
            None => draw_triangles_baseline(chunks, extra, &scene.lights),
        }
    }

    /// Queues the vertex `it` in slot `slot` for lane `lane` (one the
    /// receiver pass did not prepare): its Lambert BSDF `bsdf`, then as
    /// [`VertexLanes::queue`].
    pub(super) fn push(
        &mut self,
        slot: usize,
        lane: u32,
        it: &Interaction,
        bsdf: &LambertView,
        u: Vec2,
        light: Option<(f32, AreaTriangleDraw)>,
    ) {
        let i = slot % LANES;
        let c = &mut self.chunks[slot / LANES];
        let (origin, below) = it.spawn_origin();
        c.p.set(i, it.hit.p);
        c.p_error.set(i, it.hit.p_error);
        c.hit_ng.set(i, it.hit.ng);
        c.origin.set(i, origin);
        c.origin_below.set(i, below);
        c.f.set(i, Vec3::new(bsdf.f.r, bsdf.f.g, bsdf.f.b));
        c.s.set(i, bsdf.s);
        c.t.set(i, bsdf.t);
        c.n.set(i, bsdf.n);
        c.ng.set(i, bsdf.ng);
        c.go.0[i] = bsdf.go;
        c.wo_z.0[i] = bsdf.wo_z;
        self.queue(slot, lane, u, light);
    }

    /// Finishes every queued vertex, in queue order: `light(lane,
    /// contribution, shadow ray)` for each light sample that carries light
    /// (`light_sample` gives `None` for the others), and `scatter(lane,
    /// sample)` for every vertex with what `LocalBsdf::sample` and the
    /// spawn give: the continuation ray, `f|cos|/p` and p, or `None`.
    pub(super) fn resolve(
        &self,
        mis: &MisWeights,
        mut light: impl FnMut(u32, Rgb, Ray),
        mut scatter: impl FnMut(u32, Option<(Ray, Rgb, f32)>),
    ) {
        let avx2 = Avx2::detect();
        let slots = &self.extra[..self.slots];
        for (c, extra) in self.chunks.iter().zip(slots.chunks(LANES)) {
            // Lanes not queued hold other or earlier vertices: their
            // results are computed and ignored.
            if !c.queued.any() {
                continue;
            }
            if c.lit.any() {
                let done = match avx2 {
                    Some(avx2) => avx2.finish_light(c, extra, mis),
                    None => finish_light_baseline(c, extra, mis),
                };
                for (i, e) in extra.iter().enumerate() {
                    if done.ok.get(i) {
                        let l = done.contribution.get(i);
                        let ray =
                            Ray::segment(done.o.get(i), done.d.get(i), 0.0, 1.0 - SHADOW_EPSILON);
                        light(e.lane, Rgb::new(l.x, l.y, l.z), ray);
                    }
                }
            }
            let done = match avx2 {
                Some(avx2) => avx2.finish_scatter(c, extra),
                None => finish_scatter_baseline(c, extra),
            };
            for (i, e) in extra.iter().enumerate() {
                if !c.queued.get(i) {
                    continue;
                }
                let sample = done.ok.get(i).then(|| {
                    let w = done.weight.get(i);
                    let ray = Ray::new(done.o.get(i), done.wi.get(i));
                    (ray, Rgb::new(w.x, w.y, w.z), done.pdf.0[i])
                });
                scatter(e.lane, sample);
            }
        }
    }
}

/// [`finish_light`] for the crate's baseline instruction set.
#[inline(never)]
fn finish_light_baseline(c: &Chunk, extra: &[LaneExtra], mis: &MisWeights) -> LightDone {
    finish_light(c, extra, mis)
}

/// [`draw::draw_triangles`] for the crate's baseline instruction set.
#[inline(never)]
fn draw_triangles_baseline(chunks: &mut [Chunk], extra: &mut [LaneExtra], lights: &LightSet) {
    draw::draw_triangles(chunks, extra, lights);
}

/// [`prepare_receiver`] for the crate's baseline instruction set.
#[inline(never)]
fn prepare_receiver_baseline(c: &mut Chunk) {
    prepare_receiver(c);
}

/// [`finish_scatter`] for the crate's baseline instruction set.
#[inline(never)]
fn finish_scatter_baseline(c: &Chunk, extra: &[LaneExtra]) -> ScatterDone {
    finish_scatter(c, extra)
}

/// `LocalBsdf::sample` of the Lambert lobe and `Interaction::spawn_ray`
/// for the lanes of `c`: a cosine-weighted direction by the concentric
/// map (`sample_cosine_hemisphere`) on `wo_z`'s side, mapped by the frame,
/// kept if the geometric normal agrees, with its weight and density.
/// Inlined into its two instantiations (the baseline's and [`Avx2`]'s).
#[inline(always)]
fn finish_scatter(c: &Chunk, extra: &[LaneExtra]) -> ScatterDone {
    let zero = F8::splat(0.0);
    let one = F8::splat(1.0);
    // `concentric_disk_and_radius`.
    let two = F8::splat(2.0);
    let ox = two * c.su0 - one;
    let oy = two * c.su1 - one;
    let centre = ox.eq(zero) & oy.eq(zero);
    let wide = ox.abs().gt(oy.abs());
    let num = F8::select(wide, oy, ox);
    let den = F8::select(wide, ox, oy);
    let (sin_phi, cos_phi) = sin_cos_quarter_turn(F8::splat(FRAC_PI_4) * (num / den));
    let dx = F8::select(wide, ox * cos_phi, oy * sin_phi);
    let dy = F8::select(wide, ox * sin_phi, oy * cos_phi);
    let dx = F8::select(centre, zero, dx);
    let dy = F8::select(centre, zero, dy);
    let r = F8::select(centre, zero, F8::select(wide, ox.abs(), oy.abs()));
    // `sample_cosine_hemisphere`'s z, flipped to ωo's side.
    let zz = (one - r) * (one + r);
    let z = F8::select(zz.gt(zero), zz, zero).sqrt();
    let flip = c.wo_z.lt(zero);
    let z = F8::select(flip, -z, z);
    let pdf = z.abs() * F8::splat(std::f32::consts::FRAC_1_PI);
    // `Frame::to_world`: (x·s + y·t) + z·n.
    let wi = c.s.scale(dx) + c.t.scale(dy) + c.n.scale(z);
    // `cos_factor` with ωi's local z = z.
    let gi = wi.dot(c.ng);
    let sides_agree = !(c.go * gi).gt(zero).ne((c.wo_z * z).gt(zero));
    let ok =
        c.queued & !c.wo_z.eq(zero) & !z.eq(zero) & !gi.eq(zero) & gi.is_finite() & sides_agree;
    let cos_i = z.abs();
    // `BsdfSample::weight`: f|cos|·(1/p), black for p = 0.
    let inv_pdf = one / pdf;
    let positive = pdf.gt(zero);
    let weight = V8::new(
        F8::select(positive, c.f.x * cos_i * inv_pdf, zero),
        F8::select(positive, c.f.y * cos_i * inv_pdf, zero),
        F8::select(positive, c.f.z * cos_i * inv_pdf, zero),
    );
    let o = origin_toward(c, wi, ok, extra.len());
    ScatterDone {
        ok,
        o,
        wi,
        weight,
        pdf,
    }
}

/// `light_sample` for the lanes of `c` that hold one (module doc);
/// `extra` has one entry per queued lane (lanes past it hold stale
/// values, their results unused). Inlined into its two instantiations.
#[inline(always)]
fn finish_light(c: &Chunk, extra: &[LaneExtra], mis: &MisWeights) -> LightDone {
    let zero = F8::splat(0.0);
    let one = F8::splat(1.0);
    // The point: `sample_uniform_triangle` (Heitz's fold), then
    // `point_at`'s sum and error bound.
    let fold = c.u0.lt(c.u1);
    let half_u0 = F8::splat(0.5) * c.u0;
    let half_u1 = F8::splat(0.5) * c.u1;
    let b0 = F8::select(fold, half_u0, c.u0 - half_u1);
    let b1 = F8::select(fold, c.u1 - half_u0, half_u1);
    let rest = one - b0 - b1;
    let b2 = F8::select(rest.gt(zero), rest, zero);
    let (w0, w1, w2) = (c.v0.scale(b0), c.v1.scale(b1), c.v2.scale(b2));
    let p = w0 + w1 + w2;
    let g6 = F8::splat(gamma(6));
    let abs_sum = w0.abs() + w1.abs() + w2.abs();
    let p_error = V8::new(g6 * abs_sum.x, g6 * abs_sum.y, g6 * abs_sum.z);
    // `toward`: direction, distance, cos θ_l, and the side test.
    let to_light = p - c.p;
    let dist2 = to_light.dot(to_light);
    let mut ok = c.lit & dist2.is_positive_finite();
    let distance = dist2.sqrt();
    let wi = to_light.scale(one / distance);
    let cos_l = -c.light_n.dot(wi);
    ok = ok & !cos_l.eq(zero) & (c.two_sided | cos_l.gt(zero));
    // The density r²·(1/A)/|cos θ_l|, in f64 where not a normal float.
    let abs_cos = cos_l.abs();
    let mut pdf = dist2 * c.inv_area / abs_cos;
    let redo = ok & !(pdf.is_normal() & dist2.is_normal());
    if redo.any() {
        for (i, e) in extra.iter().enumerate() {
            if redo.get(i) {
                pdf.0[i] = area_pdf_f64_as_f32(c.p.get(i), p.get(i), abs_cos.0[i], e.area);
            }
        }
    }
    ok = ok & pdf.gt(zero);
    // The receiver-side normal, ±n by the sign of cos θ_l.
    let light_n = c.light_n.scale(one.copysign(cos_l));
    // `LocalBsdf::eval_pdf` of the Lambert lobe.
    let wz = wi.dot(c.n);
    let gi = wi.dot(c.ng);
    let sides_agree = !(c.go * gi).gt(zero).ne((c.wo_z * wz).gt(zero));
    let lit = !gi.eq(zero) & !wz.eq(zero) & gi.is_finite() & sides_agree & (c.wo_z * wz).gt(zero);
    let cos_i = wz.abs();
    let f = c.f.scale(cos_i);
    let p_b = F8::select(lit, cos_i * F8::splat(std::f32::consts::FRAC_1_PI), zero);
    let p_l = c.pmf * pdf;
    let black = f.x.eq(zero) & f.y.eq(zero) & f.z.eq(zero);
    ok = ok & lit & !black & p_l.gt(zero);
    // The MIS weight (`MisWeights::light`; the f64 two-strategy form).
    let w = match mis.strategy {
        Strategy::Light => one,
        Strategy::Bsdf => zero,
        Strategy::Balance | Strategy::Power => {
            // Each term is n·p, or 0 for n = 0 or p ≤ 0: p_l > 0 in the
            // lanes that count, and p_b ≥ 0 (0 where unlit), so n_b·p_b is
            // that term.
            let fl = D8::splat(f64::from(mis.n_light)) * p_l.to_f64();
            let gb = if mis.n_bsdf == 0 {
                D8::splat(0.0)
            } else {
                D8::splat(f64::from(mis.n_bsdf)) * p_b.to_f64()
            };
            if mis.strategy == Strategy::Power {
                ((fl * fl) / (fl * fl + gb * gb)).to_f32()
            } else {
                (fl / (fl + gb)).to_f32()
            }
        }
    };
    ok = ok & !w.eq(zero);
    let scale = w / p_l;
    let contribution = V8::new(
        f.x * c.radiance.x * scale,
        f.y * c.radiance.y * scale,
        f.z * c.radiance.z * scale,
    );
    // The shadow ray (`Interaction::shadow_ray`): from the vertex's origin
    // toward the point.
    let o = origin_toward(c, to_light, ok, extra.len());
    // The far end, offset off the light toward the origin
    // (`offset_ray_origin` with the side given by (o − p)·n).
    let back = (o - p).dot(light_n).lt(zero);
    let target = offset_origin(p, p_error, light_n, back);
    LightDone {
        ok,
        contribution,
        o,
        d: target - o,
    }
}

/// The receiver pass's lane work for the flat lanes of `c` (their `p`,
/// `p_error`, `hit_ng`, `f`, `d` and `one_sided` gathered): what
/// `Scene::interaction` and `Bsdf::at`'s flat branch compute ([`flat`]).
/// Inlined into its two instantiations.
#[inline(always)]
fn prepare_receiver(c: &mut Chunk) {
    let (d, one_sided) = (c.d, c.one_sided);
    let zero = F8::splat(0.0);
    let one = F8::splat(1.0);
    // `Interaction`: ωo = −d·(1/√(d·d)) (glam's `normalize`), cos θo
    // against `hit.ng` (= ng: no shading normal flips it), the origin on
    // ωo's side, the light-context normal on it.
    let wo = -d.scale(one / d.dot(d).sqrt());
    let go = wo.dot(c.hit_ng);
    let below = go.lt(zero);
    c.origin = offset_origin(c.p, c.p_error, c.hit_ng, below);
    c.origin_below = below;
    c.ctx_n = V8::select(go.gt(zero), c.hit_ng, -c.hit_ng);
    // `Bsdf::at`: a finite, non-zero ωo·ng, not on a one-sided back; the
    // frame of `Frame::from_normal` (Duff et al. 2017) around ng, ωo's
    // local z = ωo·ng.
    let abs_go = go.abs();
    c.scatters =
        c.flat & abs_go.gt(zero) & abs_go.lt(F8::splat(f32::INFINITY)) & !(one_sided & below);
    let n = c.hit_ng;
    let sign = one.copysign(n.z);
    let a = F8::splat(-1.0) / (sign + n.z);
    let b = n.x * n.y * a;
    c.s = V8::new(one + sign * n.x * n.x * a, sign * b, -sign * n.x);
    c.t = V8::new(b, sign + n.y * n.y * a, -n.y);
    c.n = n;
    c.ng = n;
    c.go = go;
    c.wo_z = go;
}

/// `offset_ray_origin_to(p, p_error, ng, below)` lane by lane: `p` moved
/// by the error bound along ±ng, then one float step further out.
#[inline(always)]
fn offset_origin(p: V8, p_error: V8, ng: V8, below: M8) -> V8 {
    let d = ng.abs().dot(p_error);
    let side = V8::select(below, -ng, ng);
    let po = p + side.scale(d);
    V8::new(
        step_away(po.x, side.x),
        step_away(po.y, side.y),
        step_away(po.z, side.z),
    )
}

/// `Interaction::origin_toward` for the `ok` lanes among the first
/// `lanes` of `c`: the vertex's precomputed origin where `w` leaves on its
/// side of `hit.ng`, else (rare: scalar) `offset_ray_origin` anew.
#[inline(always)]
fn origin_toward(c: &Chunk, w: V8, ok: M8, lanes: usize) -> V8 {
    let below = w.dot(c.hit_ng).lt(F8::splat(0.0));
    let mut o = c.origin;
    let other_side = ok & below.ne(c.origin_below);
    if other_side.any() {
        for i in 0..lanes {
            if other_side.get(i) {
                let origin =
                    offset_ray_origin(c.p.get(i), c.p_error.get(i), c.hit_ng.get(i), w.get(i));
                o.set(i, origin);
            }
        }
    }
    o
}

/// One float step of `x` in the direction of `side`'s sign (none for 0):
/// the last step of `offset_ray_origin`.
#[inline(always)]
fn step_away(x: F8, side: F8) -> F8 {
    let zero = F8::splat(0.0);
    F8::select(
        side.gt(zero),
        x.next_up(),
        F8::select(side.lt(zero), x.next_down(), x),
    )
}
