//! Integrators: what a camera sample is worth.
//!
//! One interface serves three kinds of integrator:
//!
//! - **camera-path** integrators (direct lighting, path tracing) return the
//!   radiance arriving along the camera ray from [`Integrator::li`];
//! - **splatting** integrators (the light tracer) trace paths of their own
//!   and deposit contributions at film positions they compute with
//!   [`crate::scene::Camera::sample_wi`], through [`TraceContext::splat`];
//!   they say how many light paths each camera sample traces with
//!   [`Integrator::light_paths_per_sample`], from which the render loop
//!   scales the splats (see [`crate::film::Film::add_pass`]). `li` may
//!   still return what the camera ray sees directly (emitters), or black;
//! - **debug** integrators (albedo, normal, depth, ao) return a value of
//!   the first hit.
//!
//! # Batches
//!
//! The render loop calls [`Integrator::li`] once per camera sample, or —
//! for an integrator whose [`Integrator::batches`] says so — hands it the
//! camera samples of a tile in a [`CameraBatch`] through
//! [`Integrator::li_batch`], which may trace their rays together
//! ([`Accel::intersect_batch`]; the path tracer's batched driver does).
//! Either way each sample gets the same value bit for bit: a batch lane has
//! its own sampler, positioned as `li`'s would be, and the loop records the
//! values in sample order.
//!
//! Every integrator returns the first hit's AOVs ([`Aovs::at`], through
//! [`TraceContext::first_hit_aovs`]: only when some are requested) with
//! its radiance, so the render loop writes albedo/normal/depth layers for
//! any integrator.
//!
//! # Sample dimensions
//!
//! The render loop draws dimensions 0–1 (film position) and 2–3 (lens,
//! drawn for every camera so the layout does not depend on it); an
//! integrator starts at [`FIRST_INTEGRATOR_DIMENSION`] and follows the
//! sampler's dimension contract (a fixed layout per bounce, one `next_2d`
//! per 2D quantity; see [`crate::sampler`]). Every random value comes from
//! `cx.sampler`, so a pixel's value depends only on (seed, pixel, sample
//! index).
//!
//! # Adding an integrator
//!
//! Implement [`Integrator`] in its own file, add its name to [`NAMES`] and
//! a line to [`build`]; `ember render --integrator NAME` and the scene
//! file's `integrator = "NAME"` then work unchanged.

mod debug;
mod direct;
mod estimate;
mod light_tracer;
mod path;
mod simple;
mod vertex_lanes;
mod wavefront;

use glam::{UVec2, Vec2};

pub use debug::{AmbientOcclusion, DebugIntegrator, DebugKind};
pub use direct::DirectLighting;
pub use estimate::MisWeights;
pub use light_tracer::LightTracer;
pub use path::{PathTracer, RR_MAX_SURVIVAL, RR_MIN_SURVIVAL, SEGMENT_LIMIT, rr_survival};
pub use simple::SimpleDirect;

use crate::accel::Accel;
use crate::color::Rgb;
use crate::film::{Aovs, TileBuffer};
use crate::geometry::Ray;
use crate::render::Settings;
use crate::sampler::{FIRST_FREE_DIMENSION, Sampler};
use crate::scene::{Interaction, Scene};

/// The first sampler dimension an integrator may use (after the film
/// position and the lens).
pub const FIRST_INTEGRATOR_DIMENSION: u32 = FIRST_FREE_DIMENSION + 2;

/// The integrator names `--integrator` and `integrator = "…"` accept.
pub const NAMES: &[&str] = &[
    "path", "direct", "light", "simple", "albedo", "normal", "depth", "ao",
];

/// The integrator used when none is named: the path tracer.
pub const DEFAULT: &str = "path";

/// Which kind of ray, for the counters.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RayKind {
    /// A ray from the camera.
    Camera,
    /// A ray continuing a path after a scattering event.
    Bounce,
    /// A visibility (shadow) ray.
    Shadow,
}

/// Rays traced, by kind (per thread or tile; summed in a fixed order).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RayCounters {
    /// Camera rays.
    pub camera: u64,
    /// Bounce rays.
    pub bounce: u64,
    /// Shadow rays.
    pub shadow: u64,
}

impl RayCounters {
    /// All rays.
    pub fn total(&self) -> u64 {
        self.camera + self.bounce + self.shadow
    }

    /// Adds `other`.
    pub fn add(&mut self, other: &RayCounters) {
        self.camera += other.camera;
        self.bounce += other.bounce;
        self.shadow += other.shadow;
    }

    fn count(&mut self, kind: RayKind) {
        self.count_n(kind, 1);
    }

    /// Counts `n` rays of `kind` (a batch query).
    pub fn count_n(&mut self, kind: RayKind, n: usize) {
        let n = n as u64;
        match kind {
            RayKind::Camera => self.camera += n,
            RayKind::Bounce => self.bounce += n,
            RayKind::Shadow => self.shadow += n,
        }
    }
}

/// Everything an integrator may use for one camera sample.
pub struct TraceContext<'a> {
    /// The scene.
    pub scene: &'a Scene,
    /// The accelerator built over `scene.geometry`.
    pub accel: &'a dyn Accel,
    /// The settings (max depth, strategies, …).
    pub settings: &'a Settings,
    /// The sampler, positioned at this sample with the cursor at
    /// [`FIRST_INTEGRATOR_DIMENSION`] (no `set_dimension` needed to start;
    /// for the independent sampler a jump costs a PCG `advance`).
    pub sampler: &'a mut Sampler,
    /// Ray counters of this tile.
    pub counters: &'a mut RayCounters,
    /// The tile's film buffer, for splats.
    pub film: &'a mut TileBuffer,
    /// The pixel of the camera sample (sample-region coordinates).
    pub pixel: UVec2,
}

impl TraceContext<'_> {
    /// The first hit of `ray`, counted as `kind`.
    pub fn intersect(&mut self, ray: &Ray, kind: RayKind) -> Option<Interaction> {
        self.counters.count(kind);
        self.scene.intersect(self.accel, ray)
    }

    /// Whether anything blocks `ray` (a shadow ray).
    pub fn occluded(&mut self, ray: &Ray) -> bool {
        self.counters.count(RayKind::Shadow);
        self.accel.occluded(ray)
    }

    /// The AOVs of the first hit `it` ([`Aovs::at`]) if the settings ask
    /// for any, else the default: the render loop only stores them when
    /// asked, and the albedo (a texture lookup) is not free per sample.
    #[inline]
    pub fn first_hit_aovs(&self, it: &Interaction) -> Aovs {
        if self.settings.aovs.any() {
            Aovs::at(self.scene, it)
        } else {
            Aovs::default()
        }
    }

    /// Deposits `c` at raster position `raster` of the full image (light
    /// tracing). NaN/∞/negative contributions are rejected and counted.
    pub fn splat(&mut self, raster: Vec2, c: Rgb) {
        self.film.splat(raster, c);
    }
}

/// What [`Integrator::li_batch`] may use besides the batch: a
/// [`TraceContext`] without the per-sample sampler and pixel.
pub struct BatchContext<'a> {
    /// The scene.
    pub scene: &'a Scene,
    /// The accelerator built over `scene.geometry`.
    pub accel: &'a dyn Accel,
    /// The settings.
    pub settings: &'a Settings,
    /// Ray counters of this tile.
    pub counters: &'a mut RayCounters,
    /// The tile's film buffer, for splats.
    pub film: &'a mut TileBuffer,
}

impl BatchContext<'_> {
    /// The context `li` sees for one camera sample of `pixel` drawn from
    /// `sampler`.
    pub fn sample<'b>(&'b mut self, sampler: &'b mut Sampler, pixel: UVec2) -> TraceContext<'b> {
        TraceContext {
            scene: self.scene,
            accel: self.accel,
            settings: self.settings,
            sampler,
            counters: self.counters,
            film: self.film,
            pixel,
        }
    }
}

/// Camera samples evaluated together by [`Integrator::li_batch`]: lane `i`
/// is the camera ray `rays[i]` of pixel `pixels[i]` with its own sampler
/// `samplers[i]` (a copy positioned at that sample, cursor at
/// [`FIRST_INTEGRATOR_DIMENSION`]), and its value goes to `results[i]`
/// (written by [`Integrator::li_batch`], which fills `results` with one
/// value per lane: [`CameraBatch::push`] leaves it alone).
/// Buffers are kept across [`CameraBatch::clear`], so a tile allocates
/// them once.
#[derive(Clone, Debug, Default)]
pub struct CameraBatch {
    /// Camera rays.
    pub rays: Vec<Ray>,
    /// Their pixels (sample-region coordinates).
    pub pixels: Vec<UVec2>,
    /// Their samplers.
    pub samplers: Vec<Sampler>,
    /// Their values, one per lane in lane order, written by
    /// [`Integrator::li_batch`].
    pub results: Vec<LiSample>,
}

impl CameraBatch {
    /// An empty batch with room for `lanes` samples.
    pub fn with_capacity(lanes: usize) -> CameraBatch {
        CameraBatch {
            rays: Vec::with_capacity(lanes),
            pixels: Vec::with_capacity(lanes),
            samplers: Vec::with_capacity(lanes),
            results: Vec::with_capacity(lanes),
        }
    }

    /// Samples in the batch.
    pub fn len(&self) -> usize {
        self.rays.len()
    }

    /// Whether the batch has no samples.
    pub fn is_empty(&self) -> bool {
        self.rays.is_empty()
    }

    /// Adds the camera sample along `ray` of `pixel`, with a copy of
    /// `sampler` (positioned at it).
    #[inline]
    pub fn push(&mut self, ray: Ray, pixel: UVec2, sampler: &Sampler) {
        self.rays.push(ray);
        self.pixels.push(pixel);
        self.samplers.push(sampler.clone());
    }

    /// Removes every sample, keeping the buffers.
    pub fn clear(&mut self) {
        self.rays.clear();
        self.pixels.clear();
        self.samplers.clear();
        self.results.clear();
    }
}

/// The value of one camera sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LiSample {
    /// Radiance arriving along the camera ray [W m⁻² sr⁻¹].
    pub l: Rgb,
    /// First-hit AOVs.
    pub aovs: Aovs,
}

impl Aovs {
    /// The AOVs of a first hit at distance `it.hit.t` along a unit camera
    /// ray.
    pub fn at(scene: &Scene, it: &Interaction) -> Aovs {
        Aovs {
            albedo: scene.material(it).albedo(it.uv),
            normal: it.ns,
            depth: it.hit.t,
        }
    }
}

/// An integrator (see the module documentation for the three kinds).
pub trait Integrator: Send + Sync {
    /// Its name, as `--integrator` spells it.
    fn name(&self) -> &'static str;

    /// The value of the camera sample along `ray` (unit direction, `t` over
    /// the clip range).
    fn li(&self, ray: &Ray, cx: &mut TraceContext<'_>) -> LiSample;

    /// Light paths traced (and splatted) per camera sample; 0 for
    /// integrators that do not splat.
    fn light_paths_per_sample(&self) -> u32 {
        0
    }

    /// Whether the render loop should evaluate camera samples in batches
    /// with [`Integrator::li_batch`] when tracing with `accel` (the
    /// default: no, one [`Integrator::li`] per sample). An integrator that
    /// says yes overrides `li_batch` with a driver that pays off there.
    fn batches(&self, accel: &dyn Accel) -> bool {
        let _ = accel;
        false
    }

    /// Replaces `batch.results` with the value of every lane of `batch`,
    /// in lane order: the values `li` gives, bit for bit, and the same
    /// rays counted. The default calls `li` lane by lane.
    fn li_batch(&self, batch: &mut CameraBatch, cx: &mut BatchContext<'_>) {
        batch.results.clear();
        for i in 0..batch.len() {
            let mut tcx = cx.sample(&mut batch.samplers[i], batch.pixels[i]);
            let value = self.li(&batch.rays[i], &mut tcx);
            batch.results.push(value);
        }
    }
}

/// The integrator `settings.integrator` names.
pub fn build(settings: &Settings) -> Result<Box<dyn Integrator>, crate::Error> {
    Ok(match settings.integrator.as_str() {
        "path" => Box::new(PathTracer),
        "direct" => Box::new(DirectLighting),
        "simple" => Box::new(SimpleDirect),
        "light" => Box::new(LightTracer::default()),
        "albedo" => Box::new(DebugIntegrator(DebugKind::Albedo)),
        "normal" => Box::new(DebugIntegrator(DebugKind::Normal)),
        "depth" => Box::new(DebugIntegrator(DebugKind::Depth)),
        "ao" => Box::new(AmbientOcclusion),
        other => {
            return Err(crate::Error::Invalid(format!(
                "unknown integrator \"{other}\" (expected one of: {})",
                NAMES.join(", ")
            )));
        }
    })
}
