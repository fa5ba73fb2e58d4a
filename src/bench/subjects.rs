//! What `ember bench` times: the backends under test, and for each the ways
//! of calling it ([`Api`]) on one ray set and query, run over a thread pool
//! in chunks ([`run_variant`]).

use std::hint::black_box;

use rayon::ThreadPool;

use super::timing::{RunSample, run_partitioned};
use crate::accel::bvh::Bvh;
use crate::accel::{Accel, Backend, Coherence, Hit};
use crate::geometry::Ray;

#[cfg(ember_embree)]
use crate::accel::embree::{BatchMode, BatchOptions, EmbreeAccel, MxcsrPolicy, TraceableRays};

/// Closest hit or any hit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Query {
    /// `intersect`: the closest hit.
    Closest,
    /// `occluded`: whether anything is hit.
    Occluded,
}

impl Query {
    /// Both, in table order.
    pub const ALL: [Query; 2] = [Query::Closest, Query::Occluded];

    /// Short name for tables.
    pub fn name(self) -> &'static str {
        match self {
            Query::Closest => "closest",
            Query::Occluded => "occluded",
        }
    }
}

/// How a backend is called.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Api {
    /// `Accel::intersect` / `occluded` per ray, through `&dyn Accel` (as the
    /// renderer calls it).
    Single,
    /// One batch call per chunk: `Accel::intersect_batch` for the BVH;
    /// `CommittedScene::intersect_batch` (Embree's widest packets, with the
    /// coherent flag for camera and shadow rays) for Embree.
    Batch,
    /// Embree only: the shim's tight C loop of `rtcIntersect1` /
    /// `rtcOccluded1` per chunk, on rays validated once beforehand.
    NativeSingle,
    /// Embree only: [`Api::NativeSingle`] with MXCSR saved, set and restored
    /// around every ray, as every single-ray call must do (FTZ/DAZ may not
    /// leak into Rust): the C baseline of [`Api::Single`] with the same
    /// per-ray work.
    NativeSinglePerRay,
    /// Embree only: the shim's native batch loop in the mode and flags of
    /// [`Api::Batch`], per chunk, on rays validated once.
    NativeBatch,
    /// Embree only: the Rust batch API on rays validated once
    /// (`CommittedScene::intersect_traceable`): [`Api::Batch`] without the
    /// per-call validity filter, with the id mapping.
    TraceableBatch,
}

impl Api {
    /// Name for tables and JSON.
    pub fn name(self) -> &'static str {
        match self {
            Api::Single => "single",
            Api::Batch => "batch",
            Api::NativeSingle => "native-single",
            Api::NativeSinglePerRay => "native-single-mxcsr-per-ray",
            Api::NativeBatch => "native-batch",
            Api::TraceableBatch => "traceable-batch",
        }
    }
}

/// One ray set as the variants see it.
#[derive(Clone, Copy, Debug)]
pub struct RaySet<'a> {
    /// Set name (`primary`, `bounce`, `shadow`).
    pub name: &'static str,
    /// The rays, all valid.
    pub rays: &'a [Ray],
    /// Whether Embree's coherent flag is set for batches of this set.
    pub coherent: bool,
}

/// The built backends.
pub struct Subjects {
    /// The built-in BVH (always built: it also generates the ray sets).
    pub bvh: Bvh,
    /// Whether the BVH is timed.
    pub time_bvh: bool,
    /// Embree, when asked for and available.
    #[cfg(ember_embree)]
    pub embree: Option<EmbreeAccel>,
}

impl Subjects {
    /// The `Accel` of `backend`. Panics if it was not built (caller bug).
    pub fn accel(&self, backend: Backend) -> &dyn Accel {
        match backend {
            Backend::Bvh => &self.bvh,
            #[cfg(ember_embree)]
            Backend::Embree => self.embree.as_ref().expect("Embree was built"),
            other => panic!("{other} is not benchmarked"),
        }
    }

    /// The backends timed, BVH first.
    pub fn timed(&self) -> Vec<Backend> {
        let mut v = Vec::new();
        if self.time_bvh {
            v.push(Backend::Bvh);
        }
        #[cfg(ember_embree)]
        if self.embree.is_some() {
            v.push(Backend::Embree);
        }
        v
    }

    /// Embree's batch mode name for `coherent` rays, e.g. `packet16`.
    pub fn embree_batch_mode(&self) -> Option<&'static str> {
        #[cfg(ember_embree)]
        if let Some(e) = &self.embree {
            return Some(e.scene().resolve(BatchOptions::default()).name());
        }
        None
    }
}

/// Per-thread output buffers, one chunk long.
struct Scratch {
    hits: Vec<Hit>,
    occluded: Vec<bool>,
}

/// Times one run of `backend` called through `api` for `query` on `set`,
/// over `pool` in chunks of `chunk` rays. Returns the run and its count of
/// hits (or occluded rays).
///
/// Panics if `api` is an Embree-only one and `backend` is not Embree, or if
/// Embree reports an error (which with a committed scene and valid rays
/// means a broken library).
pub fn run_variant(
    subjects: &Subjects,
    backend: Backend,
    api: Api,
    query: Query,
    set: RaySet<'_>,
    pool: &ThreadPool,
    chunk: usize,
) -> RunSample {
    let setup = || Scratch {
        hits: vec![Hit::MISS; chunk],
        occluded: vec![false; chunk],
    };
    let accel = subjects.accel(backend);
    let rays = set.rays;
    let coherence = if set.coherent {
        Coherence::Coherent
    } else {
        Coherence::Incoherent
    };
    match (api, query) {
        (Api::Single, Query::Closest) => {
            run_partitioned(pool, rays.len(), chunk, setup, |s, range| {
                let out = &mut s.hits[..range.len()];
                for (ray, hit) in rays[range].iter().zip(out.iter_mut()) {
                    *hit = accel.intersect(ray).unwrap_or(Hit::MISS);
                }
                count_hits(out)
            })
        }
        (Api::Single, Query::Occluded) => {
            run_partitioned(pool, rays.len(), chunk, setup, |s, range| {
                let out = &mut s.occluded[..range.len()];
                for (ray, o) in rays[range].iter().zip(out.iter_mut()) {
                    *o = accel.occluded(ray);
                }
                count_true(out)
            })
        }
        (Api::Batch, _) if backend != Backend::Embree => {
            run_partitioned(pool, rays.len(), chunk, setup, |s, range| match query {
                Query::Closest => {
                    let out = &mut s.hits[..range.len()];
                    accel.intersect_batch(&rays[range], out, coherence);
                    count_hits(out)
                }
                Query::Occluded => {
                    let out = &mut s.occluded[..range.len()];
                    accel.occluded_batch(&rays[range], out, coherence);
                    count_true(out)
                }
            })
        }
        _ => run_embree(subjects, api, query, set, pool, chunk),
    }
}

#[cfg(ember_embree)]
fn run_embree(
    subjects: &Subjects,
    api: Api,
    query: Query,
    set: RaySet<'_>,
    pool: &ThreadPool,
    chunk: usize,
) -> RunSample {
    let embree = subjects.embree.as_ref().expect("Embree was built");
    let scene = embree.scene();
    let rays = set.rays;
    let traceable = TraceableRays::new(rays).expect("bench rays are valid");
    let batch = BatchOptions {
        mode: BatchMode::Auto,
        coherent: set.coherent,
    };
    let options = match api {
        Api::NativeSingle | Api::NativeSinglePerRay => BatchOptions {
            mode: BatchMode::Loop,
            coherent: false,
        },
        _ => batch,
    };
    let setup = || Scratch {
        hits: vec![Hit::MISS; chunk],
        occluded: vec![false; chunk],
    };
    let mxcsr = match api {
        Api::NativeSinglePerRay => MxcsrPolicy::PerQuery,
        _ => MxcsrPolicy::OncePerCall,
    };
    let fail =
        |e: crate::accel::AccelError| -> ! { panic!("Embree failed while benchmarking: {e}") };
    run_partitioned(pool, rays.len(), chunk, setup, |s, range| {
        let n = range.len();
        let sub = traceable.slice(range.clone());
        match (api, query) {
            (Api::Batch, Query::Closest) => scene
                .intersect_batch(&rays[range], &mut s.hits[..n], options)
                .unwrap_or_else(|e| fail(e)),
            (Api::Batch, Query::Occluded) => scene
                .occluded_batch(&rays[range], &mut s.occluded[..n], options)
                .unwrap_or_else(|e| fail(e)),
            (Api::TraceableBatch, Query::Closest) => scene
                .intersect_traceable(sub, &mut s.hits[..n], options)
                .unwrap_or_else(|e| fail(e)),
            (Api::TraceableBatch, Query::Occluded) => scene
                .occluded_traceable(sub, &mut s.occluded[..n], options)
                .unwrap_or_else(|e| fail(e)),
            (Api::NativeSingle | Api::NativeSinglePerRay | Api::NativeBatch, Query::Closest) => {
                scene
                    .native_intersect(sub, &mut s.hits[..n], options, mxcsr)
                    .unwrap_or_else(|e| fail(e))
            }
            (Api::NativeSingle | Api::NativeSinglePerRay | Api::NativeBatch, Query::Occluded) => {
                scene
                    .native_occluded(sub, &mut s.occluded[..n], options, mxcsr)
                    .unwrap_or_else(|e| fail(e))
            }
            (Api::Single, _) => unreachable!("single rays go through Accel"),
        }
        match query {
            Query::Closest => count_hits(&s.hits[..n]),
            Query::Occluded => count_true(&s.occluded[..n]),
        }
    })
}

#[cfg(not(ember_embree))]
fn run_embree(
    _subjects: &Subjects,
    api: Api,
    _query: Query,
    _set: RaySet<'_>,
    _pool: &ThreadPool,
    _chunk: usize,
) -> RunSample {
    panic!(
        "{} needs Embree, and this ember was built without it",
        api.name()
    )
}

fn count_hits(hits: &[Hit]) -> usize {
    black_box(hits).iter().filter(|h| h.is_hit()).count()
}

fn count_true(flags: &[bool]) -> usize {
    black_box(flags).iter().filter(|&&o| o).count()
}
