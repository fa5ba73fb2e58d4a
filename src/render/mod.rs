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

mod job;
mod progress;
pub mod schedule;
mod settings;
pub mod target;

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
use crate::integrator::{FIRST_INTEGRATOR_DIMENSION, Integrator, RayCounters, TraceContext};
use crate::scene::Scene;
use schedule::{PlannedPass, Schedule};

/// Tile edge in pixels.
pub const TILE_SIZE: i64 = 16;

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
    let mut sampler = plan.sampler.clone();
    let n = u64::from(plan.spp);
    let clamp = settings.clamp;
    let light_scale = settings.light_scale;
    for y in tile.y0..tile.y1 {
        for x in tile.x0..tile.x1 {
            let pixel = pixel_id(x, y);
            for j in 0..n {
                sampler.start_pixel_sample(pixel, plan.first_index + j);
                let raster = Vec2::new(x as f32, y as f32) + sampler.pixel_2d();
                let u_lens = sampler.next_2d();
                debug_assert_eq!(sampler.dimension(), FIRST_INTEGRATOR_DIMENSION);
                let ray = scene.camera.generate_ray(raster, u_lens);
                let sample = {
                    let mut cx = TraceContext {
                        scene,
                        accel,
                        settings,
                        sampler: &mut sampler,
                        counters: &mut rays,
                        film: &mut buffer,
                        pixel,
                    };
                    integrator.li(&ray, &mut cx)
                };
                let mut l = sample.l;
                if light_scale != 1.0 {
                    l *= light_scale;
                }
                if clamp > 0.0 && l.max_channel() > clamp {
                    l *= clamp / l.max_channel();
                }
                buffer.add_sample(raster, l);
                if want_aovs {
                    buffer.add_aovs(raster, &sample.aovs);
                }
            }
        }
    }
    TileResult { buffer, rays }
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
        let Some(plan) = schedule.next(start.elapsed().as_secs_f64())? else {
            break if schedule.spp_reached() {
                StopReason::SamplesReached
            } else {
                StopReason::TimeLimit
            };
        };
        let pass_start = Instant::now();
        let first = film.passes() == 0;
        let results: Vec<Option<TileResult>> = tiles
            .par_iter()
            .map(|&tile| {
                if cut(first) {
                    return None;
                }
                let r = render_tile(tile, &plan, scene, accel, integrator, &film, want_aovs);
                progress.add_samples(tile.area() as u64 * u64::from(plan.spp));
                Some(r)
            })
            .collect();
        let trace = pass_start.elapsed().as_secs_f64();
        if results.iter().any(Option::is_none) {
            discarded_samples = results
                .iter()
                .zip(&tiles)
                .filter(|(r, _)| r.is_some())
                .map(|(_, t)| t.area() as u64 * u64::from(plan.spp))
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
        film.add_pass(&pass_buffer, plan.spp, splat_scale(plan.spp));
        pass_sizes.push(plan.spp);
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
    let spp = film.samples_per_pixel();
    let stats = RenderStats {
        wall: start.elapsed(),
        passes: film.passes(),
        pass_spp: schedule.pass_spp(),
        pass_sizes,
        spp,
        estimated_error: estimated,
        samples: spp * region.area() as u64,
        discarded_samples,
        rays,
        rejected: film.rejected(),
        stop,
        threads: rayon::current_num_threads(),
    };
    Ok((film, stats))
}
