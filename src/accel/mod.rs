//! Ray traversal: one interface ([`Accel`]), several backends.
//!
//! - [`bvh`]: the built-in pure-Rust BVH;
//! - `embree`: Intel Embree 3 or 4 through our C shim (only when built with it,
//!   `cfg(ember_embree)`);
//! - [`brute`]: an O(n) loop over every primitive, the reference that tests
//!   compare both against.
//!
//! Every backend answers *which* primitive a ray hits ([`Hit`]); the hit
//! attributes the renderer uses (t, barycentrics, position, normal, error
//! bounds) come from one Rust routine, [`surface_hit`], so both backends give
//! bit-identical images whenever they identify the same primitives.
//!
//! Geometry enters as [`Geometry`] (what a loader produced) and is validated
//! and filtered once by [`PreparedGeometry::new`]; every backend builds from
//! the same `Arc<PreparedGeometry>`, so degenerate and non-finite primitives
//! are skipped identically everywhere.

mod attributes;
pub mod brute;
pub mod bvh;
#[cfg(ember_embree)]
pub mod embree;
mod prepare;
mod primitive;

use std::sync::Arc;
use std::time::Duration;

use glam::Vec3;

pub use attributes::{SurfaceHit, surface_hit, surface_hits};
pub use prepare::{
    Geometry, PrepareReport, PreparedGeometry, PreparedMesh, PreparedShape, PreparedSpheres, Shape,
    Sphere, TriangleMesh,
};

use crate::geometry::Ray;

/// The closest hit of a ray, as a backend reports it.
///
/// Conventions are Embree's: the hit point is `(1 − u − v)·v0 + u·v1 + v·v2`
/// and `ng = (v1 − v0) × (v2 − v0)` (not normalized) for triangles; for
/// spheres `ng = p − center` and `u = v = 0`. `prim_id` is the index of the
/// face (or sphere) in the *input* shape, even when degenerate primitives
/// before it were filtered out. A miss has `geom_id == Hit::INVALID_ID`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Ray parameter of the hit, in units of `|ray.d|`.
    pub t: f32,
    /// First barycentric coordinate (weight of `v1`).
    pub u: f32,
    /// Second barycentric coordinate (weight of `v2`).
    pub v: f32,
    /// Geometric normal, not normalized.
    pub ng: Vec3,
    /// Index of the shape in [`Geometry::shapes`].
    pub geom_id: u32,
    /// Index of the primitive in its input shape.
    pub prim_id: u32,
}

const _: () = assert!(std::mem::size_of::<Hit>() == 32);

impl Hit {
    /// The id that marks "no hit".
    pub const INVALID_ID: u32 = u32::MAX;

    /// The value batch queries write for a ray that hits nothing.
    pub const MISS: Hit = Hit {
        t: f32::INFINITY,
        u: 0.0,
        v: 0.0,
        ng: Vec3::ZERO,
        geom_id: Hit::INVALID_ID,
        prim_id: Hit::INVALID_ID,
    };

    /// Whether this records a hit (not [`Hit::MISS`]).
    pub fn is_hit(&self) -> bool {
        self.geom_id != Hit::INVALID_ID
    }
}

/// Which traversal implementation answered.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Backend {
    /// Intel Embree through the C shim.
    Embree,
    /// The built-in BVH.
    Bvh,
    /// The brute-force reference loop (tests only).
    Brute,
}

impl Backend {
    /// Lower-case name, as on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Backend::Embree => "embree",
            Backend::Bvh => "bvh",
            Backend::Brute => "brute",
        }
    }
}

impl std::fmt::Display for Backend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// What the user asked for with `--accel`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum BackendChoice {
    /// Embree when ember was built with it, the built-in BVH otherwise.
    #[default]
    Auto,
    /// Embree; an error if ember was built without it.
    Embree,
    /// The built-in BVH.
    Bvh,
}

impl std::str::FromStr for BackendChoice {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "auto" => Ok(BackendChoice::Auto),
            "embree" => Ok(BackendChoice::Embree),
            "bvh" => Ok(BackendChoice::Bvh),
            _ => Err(format!(
                "unknown accelerator '{s}' (expected auto, embree or bvh)"
            )),
        }
    }
}

/// Embree's BVH build quality (`RTC_BUILD_QUALITY_*`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum BuildQuality {
    /// Fast build, slower traversal.
    Low,
    /// Embree's default.
    #[default]
    Medium,
    /// Spatial splits; slowest build, fastest traversal.
    High,
}

/// How to build an accelerator.
#[derive(Clone, Copy, Debug, Default)]
pub struct AccelOptions {
    /// Which backend.
    pub backend: BackendChoice,
    /// Threads Embree may use for building (None = all cores).
    pub threads: Option<usize>,
    /// Embree build quality.
    pub quality: BuildQuality,
    /// Embree's `RTC_SCENE_FLAG_ROBUST` (watertight-ish traversal, slower).
    pub robust: bool,
}

/// Build statistics every backend reports.
#[derive(Clone, Debug, Default)]
pub struct BuildStats {
    /// Wall time of the build (excluding [`PreparedGeometry::new`]).
    pub build_time: Duration,
    /// Bytes held by the acceleration structure itself (not the shared
    /// vertex/index buffers).
    pub memory_bytes: usize,
    /// Primitives in the structure (after filtering).
    pub primitives: usize,
}

/// Errors from building or using an accelerator.
#[derive(Debug, thiserror::Error)]
pub enum AccelError {
    /// `--accel embree` on a build without Embree.
    #[error(
        "this ember was built without Embree; install it (Debian: apt-get install libembree-dev) and rebuild, or use --accel bvh"
    )]
    EmbreeUnavailable,
    /// An error code from Embree, with the call that produced it.
    #[error("Embree error in {call}: {message}")]
    Embree {
        /// The shim function that failed.
        call: &'static str,
        /// Embree's error, decoded.
        message: String,
    },
    /// A triangle refers to a vertex that does not exist.
    #[error(
        "shape {shape}: face {face} refers to vertex {index}, but the mesh has {vertex_count} vertices"
    )]
    IndexOutOfRange {
        /// Index of the shape in the geometry.
        shape: usize,
        /// Index of the face in the shape.
        face: usize,
        /// The offending vertex index.
        index: u32,
        /// Number of vertices in the shape.
        vertex_count: usize,
    },
    /// More primitives than 32-bit ids can name.
    #[error("shape {shape} has {count} primitives; at most 2^32 - 2 are supported")]
    TooManyPrimitives {
        /// Index of the shape.
        shape: usize,
        /// Its primitive count.
        count: usize,
    },
}

/// What the rays of one batch query have in common: a hint for backends
/// that trace coherent rays differently (Embree's
/// `RTC_INTERSECT_CONTEXT_FLAG_COHERENT`, worth ~3x on camera and shadow
/// rays through 16-wide packets, `docs/embree.md`). Results never depend
/// on it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Coherence {
    /// No pattern to rely on (bounce rays).
    #[default]
    Incoherent,
    /// Neighbouring rays have nearby origins and similar directions (camera
    /// rays of neighbouring samples, shadow rays toward one small light).
    Coherent,
}

/// A ray-traversal backend.
///
/// Implementations are `Send + Sync`: a built accelerator is immutable and is
/// queried from many rayon threads at once. Rays that fail
/// [`Ray::is_valid`] are misses (and unoccluded) in every backend.
pub trait Accel: Send + Sync {
    /// Which implementation this is.
    fn backend(&self) -> Backend;

    /// The geometry this accelerator was built over.
    fn geometry(&self) -> &Arc<PreparedGeometry>;

    /// Build time and memory.
    fn stats(&self) -> &BuildStats;

    /// The closest hit with `t` in `[ray.tnear, ray.tfar]`, if any.
    fn intersect(&self, ray: &Ray) -> Option<Hit>;

    /// Whether anything is hit with `t` in `[ray.tnear, ray.tfar]`.
    fn occluded(&self, ray: &Ray) -> bool;

    /// Closest hits of many rays; `hits[i]` becomes [`Hit::MISS`] on a miss.
    /// Backends override this with their fastest batch path, which may use
    /// the `coherence` hint (the default loop ignores it).
    fn intersect_batch(&self, rays: &[Ray], hits: &mut [Hit], coherence: Coherence) {
        let _ = coherence;
        assert_eq!(rays.len(), hits.len(), "one hit slot per ray");
        for (ray, hit) in rays.iter().zip(hits.iter_mut()) {
            *hit = self.intersect(ray).unwrap_or(Hit::MISS);
        }
    }

    /// Occlusion of many rays (`coherence` as in
    /// [`Accel::intersect_batch`]).
    fn occluded_batch(&self, rays: &[Ray], occluded: &mut [bool], coherence: Coherence) {
        let _ = coherence;
        assert_eq!(rays.len(), occluded.len(), "one result slot per ray");
        for (ray, o) in rays.iter().zip(occluded.iter_mut()) {
            *o = self.occluded(ray);
        }
    }
}

/// Whether this ember was built with Embree.
pub fn embree_available() -> bool {
    cfg!(ember_embree)
}

/// Builds the accelerator `options.backend` asks for over `geometry`.
pub fn build(
    geometry: Arc<PreparedGeometry>,
    options: &AccelOptions,
) -> Result<Box<dyn Accel>, AccelError> {
    match options.backend {
        BackendChoice::Bvh => Ok(Box::new(bvh::Bvh::build(geometry))),
        BackendChoice::Embree => build_embree(geometry, options),
        BackendChoice::Auto if embree_available() => build_embree(geometry, options),
        BackendChoice::Auto => Ok(Box::new(bvh::Bvh::build(geometry))),
    }
}

#[cfg(ember_embree)]
fn build_embree(
    geometry: Arc<PreparedGeometry>,
    options: &AccelOptions,
) -> Result<Box<dyn Accel>, AccelError> {
    Ok(Box::new(embree::EmbreeAccel::build(geometry, options)?))
}

#[cfg(not(ember_embree))]
fn build_embree(
    _geometry: Arc<PreparedGeometry>,
    _options: &AccelOptions,
) -> Result<Box<dyn Accel>, AccelError> {
    Err(AccelError::EmbreeUnavailable)
}
