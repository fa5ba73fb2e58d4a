//! The render loop: passes over rayon-scheduled tiles.
//!
//! Each pass renders every tile of the film's sample region in parallel;
//! tile results are collected in tile order and merged into the pass
//! buffer in that order, so the image is bit-identical for any thread
//! count. Passes have a fixed spp, except under a time limit, where they
//! adapt so that the render ends close to the limit ([`schedule`]). After
//! each pass the loop stops if the target spp is reached, if Ctrl-C was
//! pressed, if the estimated error is below `target_error` ([`target`]),
//! or if nothing more fits in the time limit — always at a pass boundary,
//! so every pixel has the same passes.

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
    /// The time limit was reached (or not even a 1-spp pass fits before it).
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
    /// Camera samples taken (sample region, all passes).
    pub samples: u64,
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
    /// Set (e.g. by Ctrl-C) to stop after the current pass.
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
    let mut rays = RayCounters::default();
    let mut pass_sizes = Vec::new();
    let mut estimated = None;
    let stop = loop {
        let Some(plan) = schedule.next(start.elapsed().as_secs_f64())? else {
            break if schedule.spp_reached() {
                StopReason::SamplesReached
            } else {
                StopReason::TimeLimit
            };
        };
        let pass_start = Instant::now();
        let results: Vec<TileResult> = tiles
            .par_iter()
            .map(|&tile| {
                let r = render_tile(tile, &plan, scene, accel, integrator, &film, want_aovs);
                progress.add_samples(tile.area() as u64 * u64::from(plan.spp));
                r
            })
            .collect();
        let trace = pass_start.elapsed().as_secs_f64();
        let mut buffer = film.new_pass();
        for r in results {
            rays.add(&r.rays);
            buffer.merge_tile(r.buffer);
        }
        film.add_pass(buffer, plan.spp, splat_scale(plan.spp));
        pass_sizes.push(plan.spp);
        schedule.record(plan.spp, trace, pass_start.elapsed().as_secs_f64() - trace);
        if schedule.spp_reached() {
            break StopReason::SamplesReached;
        }
        if options
            .cancel
            .as_ref()
            .is_some_and(|c| c.load(Ordering::SeqCst))
        {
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
        if settings
            .time_limit
            .is_some_and(|limit| start.elapsed().as_secs_f64() >= limit)
        {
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
        rays,
        rejected: film.rejected(),
        stop,
        threads: rayon::current_num_threads(),
    };
    Ok((film, stats))
}
