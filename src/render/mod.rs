//! The render loop: passes over rayon-scheduled tiles.
//!
//! Each pass renders every tile of the film's sample region in parallel;
//! tile results are collected in tile order and merged into the pass
//! buffer in that order, so the image is bit-identical for any thread
//! count. Passes have a fixed spp, except under a time limit, where they
//! adapt so that the render ends close to the limit ([`schedule`]). After
//! each pass the loop stops if the target spp is reached, if Ctrl-C was
//! pressed, if the estimated error is below `target_error` ([`target`]),
//! or if the time limit is reached. Every pixel has the same passes: a
//! pass after the first still running at the time limit (or when Ctrl-C is
//! pressed) is cut — its remaining tiles are not started — and discarded
//! whole, so the render ends within one tile's time of the limit and the
//! image stays an average of complete, unbiased passes (keeping the finished tiles of a
//! cut pass would make which pixels got the extra samples depend on how
//! long their paths took).
//!
//! With `adaptive` on, the passes after a uniform pilot give each pixel
//! its own number of samples ([`adaptive`]: from its neighbours' noise,
//! never its own samples); the passes, their sizes and the stop rules are
//! the same.

pub mod adaptive;
mod job;
mod progress;
pub mod schedule;
mod settings;
pub mod target;

use std::borrow::Cow;
use std::cell::RefCell;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use glam::{UVec2, Vec2};
use rayon::prelude::*;

pub use job::{PngOutput, RenderJob, RenderOutcome, load_scene, prepare_scene, run_job};
pub use progress::{Progress, ProgressMode};
pub use settings::{AovSelection, DEFAULT_SPP, SETTING_KEYS, SettingError, Settings, Strategy};
pub use target::{MIN_PASSES_FOR_TARGET, estimated_error};

use crate::Error;
use crate::accel::Accel;
use crate::film::{Film, Filter, PixelRect, TileBuffer};
use crate::geometry::Ray;
use crate::integrator::{
    BatchContext, CameraBatch, FIRST_INTEGRATOR_DIMENSION, Integrator, LiSample, RayCounters,
};
use crate::sampler::Sampler;
use crate::scene::Scene;
use adaptive::{AdaptivePlan, PixelSamples};
use schedule::{PlannedPass, Schedule};

/// Tile edge in pixels.
pub const TILE_SIZE: i64 = 16;

/// An adaptive pass cuts a tile with more samples than this into strips
/// (`adaptive::PassPixels::split_heavy`): four full batches.
const HEAVY_TILE_SAMPLES: u64 = 4 * MAX_BATCH_LANES as u64;

/// Why rendering stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopReason {
    /// The target spp was reached.
    SamplesReached,
    /// The time limit was reached.
    TimeLimit,
    /// The estimated relative error fell below `target_error`.
    TargetError,
    /// The user pressed Ctrl-C.
    Interrupted,
}

/// What a render did.
#[derive(Clone, Debug)]
pub struct RenderStats {
    /// Wall time of the render loop.
    pub wall: Duration,
    /// Passes rendered.
    pub passes: u32,
    /// Samples per pixel per pass (under a time limit: the steady size;
    /// see `pass_sizes`).
    pub pass_spp: u32,
    /// Samples per pixel of each pass.
    pub pass_sizes: Vec<u32>,
    /// Samples per pixel in total (Σ `pass_sizes`).
    pub spp: u64,
    /// The last estimated relative error (when `target_error` is set).
    pub estimated_error: Option<f64>,
    /// Camera samples taken (sample region, all passes kept).
    pub samples: u64,
    /// Camera samples of a pass cut at the time limit or by Ctrl-C and
    /// discarded (traced, not in the image; their rays are not counted in
    /// `rays`).
    pub discarded_samples: u64,
    /// Rays by kind.
    pub rays: RayCounters,
    /// Rejected (NaN/∞/negative) samples and splats.
    pub rejected: u64,
    /// Why it stopped.
    pub stop: StopReason,
    /// Worker threads used.
    pub threads: usize,
    /// What adaptive sampling did, when on.
    pub adaptive: Option<AdaptiveStats>,
}

/// What adaptive sampling did ([`adaptive`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AdaptiveStats {
    /// Samples per pixel of the uniform pilot.
    pub pilot_spp: u64,
    /// The fewest samples a pixel took in all.
    pub min_spp: u64,
    /// The most samples a pixel took in all.
    pub max_spp: u64,
}

/// Options of the loop that are not render settings.
#[derive(Clone, Debug, Default)]
pub struct LoopOptions {
    /// How to show progress.
    pub progress: ProgressMode,
    /// Set (e.g. by Ctrl-C) to stop: the running pass is cut and
    /// discarded, the passes before it are the image.
    pub cancel: Option<Arc<AtomicBool>>,
}

struct TileResult {
    buffer: TileBuffer,
    rays: RayCounters,
}

/// The sampler's pixel id of sample-region pixel `(x, y)`: image
/// coordinates, wrapped to `u32` for the margin's negative ones.
fn pixel_id(x: i64, y: i64) -> UVec2 {
    UVec2::new(x.rem_euclid(1 << 32) as u32, y.rem_euclid(1 << 32) as u32)
}

thread_local! {
    /// Each thread's camera batch and its samples' film positions, reused
    /// tile after tile: allocated per tile, they cost a page fault per
    /// 4 KiB touched once the allocator had returned them to the system
    /// (measured: 72,600 faults in a 64 spp Cornell render on one thread,
    /// most of them here, and the kernel's TLB shootdowns with two).
    static BATCH_BUFFERS: RefCell<(CameraBatch, Vec<Vec2>)> =
        RefCell::new((CameraBatch::with_capacity(0), Vec::new()));
}

/// The most camera samples the render loop hands
/// [`Integrator::li_batch`] at once: a tile's pass up to this many, in
/// sample order (measured: docs/benchmarks.md, "Batched path tracing").
pub const MAX_BATCH_LANES: usize = 1024;

#[allow(clippy::too_many_arguments)]
fn render_tile(
    tile: PixelRect,
    plan: &PlannedPass,
    scene: &Scene,
    accel: &dyn Accel,
    integrator: &dyn Integrator,
    film: &Film,
    want_aovs: bool,
) -> TileResult {
    let settings = &scene.settings;
    let mut buffer = film.tile_buffer(tile);
    let mut rays = RayCounters::default();
    let samples = TileSamples {
        tile,
        plan,
        scene,
        pinhole: !scene.camera.is_thin_lens(),
        integrator,
        recorder: Recorder::new(settings, want_aovs),
    };
    let mut cx = BatchContext {
        scene,
        accel,
        settings,
        counters: &mut rays,
        film: &mut buffer,
    };
    if integrator.batches(accel) {
        samples.batched(&mut cx, MAX_BATCH_LANES);
    } else {
        samples.one_by_one(&mut cx);
    }
    TileResult { buffer, rays }
}

/// The camera samples of one tile in one pass, in the film's order (rows,
/// pixels, samples), and what becomes of their values.
struct TileSamples<'a> {
    tile: PixelRect,
    plan: &'a PlannedPass,
    scene: &'a Scene,
    /// Whether the camera is a pinhole, which ignores the lens dimensions.
    pinhole: bool,
    integrator: &'a dyn Integrator,
    recorder: Recorder,
}

impl TileSamples<'_> {
    /// One [`Integrator::li`] per sample.
    fn one_by_one(&self, cx: &mut BatchContext<'_>) {
        let mut sampler = self.plan.sampler.clone();
        let tile = self.tile;
        for y in tile.y0..tile.y1 {
            for x in tile.x0..tile.x1 {
                let pixel = pixel_id(x, y);
                let samples = self.pixel_samples(x, y);
                for j in 0..samples.count {
                    let index = samples.first + u64::from(j);
                    let (raster, ray) = self.camera_sample(&mut sampler, x, y, index);
                    let sample = self
                        .integrator
                        .li(&ray, &mut cx.sample(&mut sampler, pixel));
                    self.recorder.record(cx.film, raster, &sample);
                }
            }
        }
    }

    /// [`Integrator::li_batch`] on batches of up to `max_lanes` samples,
    /// whose values are then recorded in sample order. Out of line, so
    /// that `one_by_one`'s loop is compiled as if it were alone.
    #[inline(never)]
    fn batched(&self, cx: &mut BatchContext<'_>, max_lanes: usize) {
        BATCH_BUFFERS.with(|b| {
            let (batch, rasters) = &mut *b.borrow_mut();
            self.batched_into(cx, max_lanes, batch, rasters);
        });
    }

    /// [`TileSamples::batched`] with the thread's buffers.
    #[inline(always)]
    fn batched_into(
        &self,
        cx: &mut BatchContext<'_>,
        max_lanes: usize,
        batch: &mut CameraBatch,
        rasters: &mut Vec<Vec2>,
    ) {
        let mut sampler = self.plan.sampler.clone();
        let tile = self.tile;
        let tile_samples = match &self.plan.pixels {
            Some(p) => p.tile_total(&tile) as usize,
            None => tile.area() * self.plan.spp as usize,
        };
        let lanes = tile_samples.clamp(1, max_lanes);
        // Empty unless a panic cut the last tile short.
        batch.clear();
        rasters.clear();
        for y in tile.y0..tile.y1 {
            for x in tile.x0..tile.x1 {
                let pixel = pixel_id(x, y);
                let samples = self.pixel_samples(x, y);
                for j in 0..samples.count {
                    let index = samples.first + u64::from(j);
                    let (raster, ray) = self.camera_sample(&mut sampler, x, y, index);
                    batch.push(ray, pixel, &sampler);
                    rasters.push(raster);
                    if batch.len() == lanes {
                        self.flush(batch, rasters, cx);
                    }
                }
            }
        }
        self.flush(batch, rasters, cx);
    }

    /// Evaluates `batch` and records its values at `rasters`, then empties
    /// both.
    fn flush(&self, batch: &mut CameraBatch, rasters: &mut Vec<Vec2>, cx: &mut BatchContext<'_>) {
        if batch.is_empty() {
            return;
        }
        self.integrator.li_batch(batch, cx);
        assert_eq!(batch.results.len(), rasters.len(), "one value per lane");
        for (&raster, sample) in rasters.iter().zip(&batch.results) {
            self.recorder.record(cx.film, raster, sample);
        }
        batch.clear();
        rasters.clear();
    }

    /// Pixel `(x, y)`'s samples in this pass: the pass's `spp` from its
    /// first index, or the adaptive pass's own.
    #[inline(always)]
    fn pixel_samples(&self, x: i64, y: i64) -> PixelSamples {
        match &self.plan.pixels {
            Some(p) => p.get(x, y),
            None => PixelSamples {
                first: self.plan.first_index,
                count: self.plan.spp,
            },
        }
    }

    /// The film position and camera ray of sample `index` (the sampler's
    /// numbering) of pixel `(x, y)`, the sampler left at the integrator's
    /// first dimension.
    ///
    /// A pinhole never reads the lens point, so its two dimensions are
    /// skipped rather than computed: by the sampler's contract the cursor
    /// after [`Sampler::set_dimension`] is the one after the draw, so the
    /// integrator's values are the same (for the point-set samplers it is
    /// one store instead of a scrambled 2D point).
    #[inline(always)]
    fn camera_sample(&self, sampler: &mut Sampler, x: i64, y: i64, index: u64) -> (Vec2, Ray) {
        sampler.start_pixel_sample(pixel_id(x, y), index);
        let raster = Vec2::new(x as f32, y as f32) + sampler.pixel_2d();
        let u_lens = if self.pinhole {
            sampler.set_dimension(FIRST_INTEGRATOR_DIMENSION);
            Vec2::ZERO
        } else {
            sampler.next_2d()
        };
        debug_assert_eq!(sampler.dimension(), FIRST_INTEGRATOR_DIMENSION);
        (raster, self.scene.camera.generate_ray(raster, u_lens))
    }
}

/// What the render loop does to each camera sample's value before the
/// film: the settings, read once per tile.
#[derive(Clone, Copy, Debug)]
struct Recorder {
    light_scale: f32,
    clamp: f32,
    want_aovs: bool,
}

impl Recorder {
    fn new(settings: &Settings, want_aovs: bool) -> Recorder {
        Recorder {
            light_scale: settings.light_scale,
            clamp: settings.clamp,
            want_aovs,
        }
    }

    /// Adds `sample` at film position `raster`: scaled by `light_scale`,
    /// clamped to `clamp` (largest channel), with its AOVs if the film
    /// keeps them.
    #[inline(always)]
    fn record(&self, buffer: &mut TileBuffer, raster: Vec2, sample: &LiSample) {
        let mut l = sample.l;
        if self.light_scale != 1.0 {
            l *= self.light_scale;
        }
        if self.clamp > 0.0 && l.max_channel() > self.clamp {
            l *= self.clamp / l.max_channel();
        }
        buffer.add_sample(raster, l);
        if self.want_aovs {
            buffer.add_aovs(raster, &sample.aovs);
        }
    }
}

/// A film for `scene`'s settings.
pub fn new_film(scene: &Scene) -> Film {
    let s = &scene.settings;
    Film::new(
        s.resolution,
        s.crop,
        Filter::new(s.filter, s.filter_radius),
        s.estimator,
        s.aovs,
    )
}

/// Renders `scene` with `integrator` into a new film.
pub fn render(
    scene: &Scene,
    accel: &dyn Accel,
    integrator: &dyn Integrator,
    options: &LoopOptions,
) -> Result<(Film, RenderStats), Error> {
    let threads = scene.settings.threads;
    if threads > 0 {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| Error::Invalid(format!("cannot start {threads} threads: {e}")))?;
        pool.install(|| render_in_pool(scene, accel, integrator, options))
    } else {
        render_in_pool(scene, accel, integrator, options)
    }
}

fn render_in_pool(
    scene: &Scene,
    accel: &dyn Accel,
    integrator: &dyn Integrator,
    options: &LoopOptions,
) -> Result<(Film, RenderStats), Error> {
    let settings = &scene.settings;
    let mut schedule = Schedule::new(settings)?;
    let mut film = new_film(scene);
    let region = film.sample_region();
    let tiles = region.tiles(TILE_SIZE);
    let (w, h) = settings.resolution;
    let paths = u64::from(integrator.light_paths_per_sample());
    // Splats of a pass of n spp are scaled by (image pixels) / (light
    // paths in the pass), and by the light scale (the image is linear in
    // emission).
    let splat_scale = |n: u32| {
        if paths > 0 {
            f64::from(w) * f64::from(h) * f64::from(settings.light_scale)
                / (region.area() as f64 * f64::from(n) * paths as f64)
        } else {
            0.0
        }
    };
    let want_aovs = settings.aovs.any();
    let adaptive_setup = adaptive::setup(
        settings,
        schedule.target_spp(),
        schedule.pass_spp(),
        film.filter(),
        integrator.light_paths_per_sample(),
    )?;
    let mut adaptive_plan: Option<AdaptivePlan> = None;
    let mut pilot_spp = None;
    let progress = Progress::new(
        options.progress,
        schedule.target_spp().map(|t| t * region.area() as u64),
    );
    let start = Instant::now();
    let deadline = settings
        .time_limit
        .map(|limit| start + Duration::from_secs_f64(limit));
    let cancelled = || {
        options
            .cancel
            .as_ref()
            .is_some_and(|c| c.load(Ordering::SeqCst))
    };
    // Whether a tile not yet started must not be: the pass is being cut.
    // The first pass never is, so that the image has at least one pass.
    let cut =
        |first: bool| !first && (deadline.is_some_and(|d| Instant::now() >= d) || cancelled());
    let mut rays = RayCounters::default();
    let mut pass_sizes = Vec::new();
    let mut estimated = None;
    let mut discarded_samples = 0;
    // One pass buffer, cleared per pass (see `PassBuffer::clear`).
    let mut pass_buffer = film.new_pass();
    let stop = loop {
        let Some(mut plan) = schedule.next(start.elapsed().as_secs_f64())? else {
            break if schedule.spp_reached() {
                StopReason::SamplesReached
            } else {
                StopReason::TimeLimit
            };
        };
        if let Some(a) = &adaptive_plan {
            plan.pixels = Some(Arc::new(a.next_pass(plan.spp)));
        }
        let tile_samples = |tile: &PixelRect| match &plan.pixels {
            Some(p) => p.tile_total(tile),
            None => tile.area() as u64 * u64::from(plan.spp),
        };
        let pass_start = Instant::now();
        let first = film.passes() == 0;
        // An adaptive pass's heavy tiles, in strips (`split_heavy`).
        let pass_tiles = match &plan.pixels {
            Some(p) => Cow::Owned(p.split_heavy(&tiles, HEAVY_TILE_SAMPLES)),
            None => Cow::Borrowed(&tiles[..]),
        };
        let results: Vec<Option<TileResult>> = pass_tiles
            .par_iter()
            .map(|&tile| {
                if cut(first) {
                    return None;
                }
                let r = render_tile(tile, &plan, scene, accel, integrator, &film, want_aovs);
                progress.add_samples(tile_samples(&tile));
                Some(r)
            })
            .collect();
        let trace = pass_start.elapsed().as_secs_f64();
        if results.iter().any(Option::is_none) {
            discarded_samples = results
                .iter()
                .zip(pass_tiles.iter())
                .filter(|(r, _)| r.is_some())
                .map(|(_, t)| tile_samples(t))
                .sum();
            break if cancelled() {
                StopReason::Interrupted
            } else {
                StopReason::TimeLimit
            };
        }
        pass_buffer.clear();
        for r in results.into_iter().flatten() {
            rays.add(&r.rays);
            pass_buffer.merge_tile(r.buffer);
        }
        match (plan.pixels.take(), &mut adaptive_plan) {
            (Some(p), Some(a)) => {
                // The tiles are done: this is the only reference left.
                let p = Arc::try_unwrap(p).unwrap_or_else(|shared| (*shared).clone());
                film.add_pass_per_pixel(&pass_buffer, p.counts());
                a.commit(p);
            }
            _ => film.add_pass(&pass_buffer, plan.spp, splat_scale(plan.spp)),
        }
        pass_sizes.push(plan.spp);
        if let (Some(setup), None) = (adaptive_setup, &adaptive_plan) {
            if setup.pilot_done(film.passes(), start.elapsed().as_secs_f64()) {
                let spp = film.samples_per_pixel();
                pilot_spp = Some(spp);
                adaptive_plan = Some(AdaptivePlan::new(
                    &film.image(),
                    region,
                    spp,
                    setup.planned_spp(spp),
                    settings.seed,
                ));
            }
        }
        schedule.record(plan.spp, trace, pass_start.elapsed().as_secs_f64() - trace);
        if schedule.spp_reached() {
            break StopReason::SamplesReached;
        }
        if cancelled() {
            break StopReason::Interrupted;
        }
        if let Some(target) = settings.target_error {
            if film.passes() >= MIN_PASSES_FOR_TARGET {
                estimated = estimated_error(&film.image(), settings.target_percentile);
                if estimated.is_some_and(|e| e <= target) {
                    break StopReason::TargetError;
                }
            }
        }
        if deadline.is_some_and(|d| Instant::now() >= d) {
            break StopReason::TimeLimit;
        }
    };
    progress.finish();
    let adaptive_stats = match (pilot_spp, &adaptive_plan) {
        (Some(pilot_spp), Some(a)) => {
            let (min_spp, max_spp) = a.spp_range();
            Some(AdaptiveStats {
                pilot_spp,
                min_spp,
                max_spp,
            })
        }
        _ => None,
    };
    let spp = film.samples_per_pixel();
    let samples = if adaptive_stats.is_some() {
        film.samples()
    } else {
        spp * region.area() as u64
    };
    let stats = RenderStats {
        wall: start.elapsed(),
        passes: film.passes(),
        pass_spp: schedule.pass_spp(),
        pass_sizes,
        spp,
        estimated_error: estimated,
        samples,
        discarded_samples,
        rays,
        rejected: film.rejected(),
        stop,
        threads: rayon::current_num_threads(),
        adaptive: adaptive_stats,
    };
    Ok((film, stats))
}
