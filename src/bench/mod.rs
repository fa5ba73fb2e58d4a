//! `ember bench`: build time and memory, and rays per second of the
//! built-in BVH and Embree on identical, deterministically generated rays.
//!
//! - [`rays`]: the three ray sets (primary camera rays, incoherent
//!   cosine-distributed bounces, shadow rays to a quad light);
//! - [`timing`]: per-thread CPU time, deterministic partitioning over a
//!   rayon pool, median and spread;
//! - [`subjects`]: the backends and the ways of calling them ([`Api`]);
//! - [`report`]: the results ([`BenchReport`], serializable to JSON) and
//!   their tables; `targets`: the targets evaluated on them.
//!
//! Every measurement is repeated [`BenchConfig::runs`] times, and the
//! repetitions of the variants being compared are interleaved (A B A B …),
//! so that load from other processes hits them alike. Rates are rays per
//! CPU second of the slowest thread (see [`timing::thread_cpu_seconds`]);
//! wall-clock rates are in the JSON too.

pub mod rays;
pub mod report;
pub mod subjects;
mod targets;
pub mod timing;

use std::hint::black_box;
use std::sync::Arc;
use std::time::Instant;

pub use rays::{Placement, RaySets};
pub use report::{BenchReport, BuildResult, Machine, SurfaceHitCost, TraversalResult};
pub use subjects::{Api, Query, RaySet, Subjects};
pub use timing::{RunSample, Summary};

use crate::Error;
use crate::accel::bvh::Bvh;
use crate::accel::{
    Accel, Backend, BuildQuality, Coherence, Geometry, Hit, PreparedGeometry, surface_hit,
};
use crate::geometry::Ray;

/// Which backends to time (`--accel`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Backends {
    /// The built-in BVH and Embree, on the same rays.
    #[default]
    Both,
    /// The built-in BVH only.
    Bvh,
    /// Embree only.
    Embree,
}

impl std::str::FromStr for Backends {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "both" => Ok(Backends::Both),
            "bvh" => Ok(Backends::Bvh),
            "embree" => Ok(Backends::Embree),
            _ => Err(format!(
                "unknown accelerator set '{s}' (expected both, embree or bvh)"
            )),
        }
    }
}

/// What to measure and how.
#[derive(Clone, Debug, PartialEq)]
pub struct BenchConfig {
    /// Backends to time.
    pub backends: Backends,
    /// Thread counts to trace with; the first is the base of the scaling
    /// ratios.
    pub threads: Vec<usize>,
    /// The camera's image is `resolution × resolution` pixels.
    pub resolution: usize,
    /// Repetitions of every measurement.
    pub runs: usize,
    /// Rays per batch call (and per unit of work dealt to a thread).
    pub chunk: usize,
    /// Also time Embree's native C loops.
    pub native_loop: bool,
    /// Where the camera goes.
    pub placement: Placement,
    /// Embree's build quality.
    pub quality: BuildQuality,
    /// The command line, recorded in the report.
    pub command: String,
}

impl Default for BenchConfig {
    fn default() -> Self {
        BenchConfig {
            backends: Backends::Both,
            threads: vec![1, 2],
            resolution: 1024,
            runs: 5,
            chunk: 1024,
            native_loop: false,
            placement: Placement::Auto,
            quality: BuildQuality::Medium,
            command: String::new(),
        }
    }
}

impl BenchConfig {
    /// Checks the options (a clear error for each bad one), including that
    /// Embree is available when asked for.
    pub fn check(&self) -> Result<(), Error> {
        let bad = |what: &str| Err(Error::Invalid(format!("ember bench: {what}")));
        if self.threads.is_empty() || self.threads.contains(&0) {
            return bad("--threads needs one or more counts ≥ 1");
        }
        if self.resolution == 0 || self.resolution > 16384 {
            return bad("--resolution must be in 1..=16384");
        }
        if self.runs == 0 {
            return bad("--runs must be ≥ 1");
        }
        if self.chunk == 0 {
            return bad("--chunk must be ≥ 1");
        }
        if self.native_loop && self.backends == Backends::Bvh {
            return bad("--native-loop measures Embree; use --accel embree or both");
        }
        if self.backends != Backends::Bvh && !crate::accel::embree_available() {
            return Err(crate::accel::AccelError::EmbreeUnavailable.into());
        }
        Ok(())
    }
}

/// Runs the benchmark on `geometry` (named `scene` in the report), calling
/// `progress` with a line of text before each stage.
pub fn run(
    scene: &str,
    geometry: &Geometry,
    config: &BenchConfig,
    progress: &mut dyn FnMut(&str),
) -> Result<BenchReport, Error> {
    config.check()?;
    let prepared = Arc::new(PreparedGeometry::new(geometry)?);
    run_prepared(scene, prepared, config, progress)
}

/// [`run`] on geometry already prepared (e.g. a loaded scene's
/// `Scene::geometry`).
pub fn run_prepared(
    scene: &str,
    prepared: Arc<PreparedGeometry>,
    config: &BenchConfig,
    progress: &mut dyn FnMut(&str),
) -> Result<BenchReport, Error> {
    config.check()?;
    let started = Instant::now();
    let load_before = report::load_average();
    let pools = config
        .threads
        .iter()
        .map(|&n| timing::pool(n).map(|p| (n, p)))
        .collect::<Result<Vec<_>, _>>()?;

    progress("building");
    let (subjects, builds) = build_all(&prepared, config, &pools)?;

    progress("generating rays");
    let sets = rays::generate(
        &subjects.bvh,
        config.resolution,
        config.resolution,
        config.placement,
    );
    let set_list = [
        RaySet {
            name: "primary",
            rays: &sets.primary,
            coherent: true,
        },
        RaySet {
            name: "bounce",
            rays: &sets.bounce,
            coherent: false,
        },
        RaySet {
            name: "shadow",
            rays: &sets.shadow,
            coherent: true,
        },
    ];

    let mut traversal = Vec::new();
    for (threads, pool) in &pools {
        for set in set_list {
            for query in Query::ALL {
                progress(&format!(
                    "{threads} thread(s): {} {}",
                    set.name,
                    query.name()
                ));
                for apis in api_groups(config) {
                    traversal.extend(measure_group(
                        &subjects, &apis, query, set, *threads, pool, config,
                    ));
                }
            }
        }
    }

    progress("surface_hit");
    let surface = [set_list[0], set_list[1]]
        .iter()
        .map(|set| surface_hit_cost(&subjects.bvh, set, config.runs))
        .collect();

    Ok(BenchReport {
        scene: scene.to_owned(),
        command: config.command.clone(),
        machine: Machine::detect(load_before),
        primitives: prepared.primitive_count(),
        skipped_primitives: prepared.report.skipped(),
        resolution: config.resolution,
        chunk: config.chunk,
        runs: config.runs,
        threads: config.threads.clone(),
        camera: report::CameraInfo::new(&sets),
        sets: set_list
            .iter()
            .map(|s| report::SetInfo {
                name: s.name.into(),
                rays: s.rays.len(),
                coherent: s.coherent,
            })
            .collect(),
        dropped_rays: sets.dropped,
        embree_batch_mode: subjects.embree_batch_mode().map(str::to_owned),
        builds,
        traversal,
        surface_hit: surface,
        seconds: started.elapsed().as_secs_f64(),
    })
}

/// The variants compared with each other, interleaved run by run: single
/// rays (+ Embree's native loop of `rtcIntersect1`), and batches (+ the
/// native batch loop and the pre-validated Rust batch).
fn api_groups(config: &BenchConfig) -> Vec<Vec<Api>> {
    if config.native_loop {
        vec![
            vec![Api::Single, Api::NativeSingle, Api::NativeSinglePerRay],
            vec![Api::Batch, Api::NativeBatch, Api::TraceableBatch],
        ]
    } else {
        vec![vec![Api::Single], vec![Api::Batch]]
    }
}

/// Builds every timed backend `config.runs` times per thread count,
/// alternating backends, and keeps the last build of each for tracing
/// (tracing threads do not depend on the build's).
fn build_all(
    prepared: &Arc<PreparedGeometry>,
    config: &BenchConfig,
    pools: &[(usize, rayon::ThreadPool)],
) -> Result<(Subjects, Vec<BuildResult>), Error> {
    let time_bvh = config.backends != Backends::Embree;
    let with_embree = config.backends != Backends::Bvh;
    let mut bvh = None;
    #[cfg(ember_embree)]
    let mut embree = None;
    let mut results = Vec::new();
    for (threads, pool) in pools {
        let mut bvh_ms = Vec::new();
        let mut bvh_memory = 0;
        #[cfg(ember_embree)]
        let (mut embree_ms, mut embree_memory, mut embree_peak) = (Vec::new(), 0, 0);
        for _ in 0..config.runs {
            let b = pool.install(|| Bvh::build(prepared.clone()));
            bvh_ms.push(b.stats().build_time.as_secs_f64() * 1e3);
            bvh_memory = b.stats().memory_bytes;
            bvh = Some(b);
            #[cfg(ember_embree)]
            if with_embree {
                let options = crate::accel::AccelOptions {
                    backend: crate::accel::BackendChoice::Embree,
                    threads: Some(*threads),
                    quality: config.quality,
                    robust: false,
                };
                let e = crate::accel::embree::EmbreeAccel::build(prepared.clone(), &options)?;
                embree_ms.push(e.stats().build_time.as_secs_f64() * 1e3);
                embree_memory = e.stats().memory_bytes;
                embree_peak = e.build_peak_bytes();
                embree = Some(e);
            }
        }
        if time_bvh {
            results.push(BuildResult {
                backend: Backend::Bvh.name().into(),
                threads: *threads,
                time_ms: Summary::of(bvh_ms),
                memory_bytes: bvh_memory,
                peak_bytes: None,
            });
        }
        #[cfg(ember_embree)]
        if with_embree {
            results.push(BuildResult {
                backend: Backend::Embree.name().into(),
                threads: *threads,
                time_ms: Summary::of(embree_ms),
                memory_bytes: embree_memory,
                peak_bytes: Some(embree_peak),
            });
        }
    }
    let _ = with_embree;
    let subjects = Subjects {
        bvh: bvh.ok_or_else(|| Error::Invalid("no build ran".into()))?,
        time_bvh,
        #[cfg(ember_embree)]
        embree,
    };
    Ok((subjects, results))
}

/// Measures every applicable (backend, api) of `apis` on one set and query,
/// `config.runs` times each, interleaved.
fn measure_group(
    subjects: &Subjects,
    apis: &[Api],
    query: Query,
    set: RaySet<'_>,
    threads: usize,
    pool: &rayon::ThreadPool,
    config: &BenchConfig,
) -> Vec<TraversalResult> {
    let variants: Vec<(Backend, Api)> = subjects
        .timed()
        .into_iter()
        .flat_map(|b| apis.iter().map(move |&a| (b, a)))
        .filter(|&(b, a)| b == Backend::Embree || matches!(a, Api::Single | Api::Batch))
        .collect();
    let mut samples: Vec<Vec<RunSample>> = vec![Vec::new(); variants.len()];
    for _ in 0..config.runs {
        for (k, &(backend, api)) in variants.iter().enumerate() {
            samples[k].push(subjects::run_variant(
                subjects,
                backend,
                api,
                query,
                set,
                pool,
                config.chunk,
            ));
        }
    }
    let n = set.rays.len();
    variants
        .iter()
        .zip(samples)
        .map(|(&(backend, api), runs)| TraversalResult {
            backend: backend.name().into(),
            api: api.name().into(),
            set: set.name.into(),
            query: query.name().into(),
            threads,
            rays: n,
            count: runs[0].count,
            mrays: Summary::of(runs.iter().map(|r| r.cpu_rate(n) * 1e-6).collect()),
            wall_mrays: Summary::of(runs.iter().map(|r| r.wall_rate(n) * 1e-6).collect()),
            occupancy: Summary::of(runs.iter().map(RunSample::occupancy).collect()),
        })
        .collect()
}

/// Nanoseconds per hit of [`surface_hit`] on the BVH's hits of `set`, one
/// thread, `runs` times.
fn surface_hit_cost(bvh: &Bvh, set: &RaySet<'_>, runs: usize) -> SurfaceHitCost {
    let mut hits = vec![Hit::MISS; set.rays.len()];
    bvh.intersect_batch(set.rays, &mut hits, Coherence::Incoherent);
    let pairs: Vec<(Ray, Hit)> = set
        .rays
        .iter()
        .zip(&hits)
        .filter(|(_, h)| h.is_hit())
        .map(|(r, h)| (*r, *h))
        .collect();
    let geometry = bvh.geometry();
    let ns = (0..runs)
        .map(|_| {
            let wall = Instant::now();
            let cpu = timing::thread_cpu_seconds();
            let mut sum = 0.0f32;
            for (ray, hit) in &pairs {
                sum += black_box(surface_hit(geometry, ray, hit)).t;
            }
            black_box(sum);
            let seconds = match (cpu, timing::thread_cpu_seconds()) {
                (Some(a), Some(b)) => b - a,
                _ => wall.elapsed().as_secs_f64(),
            };
            seconds * 1e9 / pairs.len().max(1) as f64
        })
        .collect();
    SurfaceHitCost {
        set: set.name.into(),
        hits: pairs.len(),
        ns_per_hit: Summary::of(ns),
    }
}
