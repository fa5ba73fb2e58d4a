//! Embree scenes: built and committed through exclusive access
//! ([`SceneBuilder`]), then traced from any number of threads
//! ([`CommittedScene`], the only `Send + Sync` type of this module).
//!
//! Geometry is shared with Embree, not copied: the scene holds the
//! `Arc<PreparedGeometry>` whose vertex, index and sphere buffers Embree
//! reads, so they outlive it. Prepared buffers already satisfy Embree's
//! layout rules (16-byte vertex stride, a padding face after the last
//! triangle so 16-byte loads stay in bounds).

use std::mem::MaybeUninit;
use std::ptr::{self, NonNull};
use std::sync::Arc;

use super::device::{Device, DeviceInfo, check};
use super::ffi;
use super::filter::{TraceableRays, for_each_run, is_traceable, is_traceable_fresh};
use crate::accel::{AccelError, BuildQuality, Hit, PreparedGeometry, PreparedShape};
use crate::geometry::Ray;

/// How to build a scene.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SceneOptions {
    /// BVH build quality (`rtcSetSceneBuildQuality`).
    pub quality: BuildQuality,
    /// `RTC_SCENE_FLAG_ROBUST`: avoids optimizations that lose hits at
    /// shared edges, at some speed cost.
    pub robust: bool,
}

/// Which Embree call a batch query uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum BatchMode {
    /// The fastest mode measured for this query on this library (see
    /// [`CommittedScene::resolve`] and `docs/embree.md`).
    #[default]
    Auto,
    /// `rtcIntersect1`/`rtcOccluded1` for each ray, in a C loop.
    Loop,
    /// `rtcIntersect1M`/`rtcOccluded1M` ray streams (Embree 3 only).
    Stream,
    /// 4-wide packets (`rtcIntersect4`/`rtcOccluded4`).
    Packet4,
    /// 8-wide packets.
    Packet8,
    /// 16-wide packets.
    Packet16,
}

impl BatchMode {
    /// Every mode except [`BatchMode::Auto`].
    pub const EXPLICIT: [BatchMode; 5] = [
        BatchMode::Loop,
        BatchMode::Stream,
        BatchMode::Packet4,
        BatchMode::Packet8,
        BatchMode::Packet16,
    ];

    /// Short lower-case name (`loop`, `stream`, `packet8`, …).
    pub fn name(self) -> &'static str {
        match self {
            BatchMode::Auto => "auto",
            BatchMode::Loop => "loop",
            BatchMode::Stream => "stream",
            BatchMode::Packet4 => "packet4",
            BatchMode::Packet8 => "packet8",
            BatchMode::Packet16 => "packet16",
        }
    }

    fn code(self) -> u32 {
        match self {
            BatchMode::Auto | BatchMode::Loop => ffi::MODE_LOOP,
            BatchMode::Stream => ffi::MODE_STREAM,
            BatchMode::Packet4 => ffi::MODE_PACKET4,
            BatchMode::Packet8 => ffi::MODE_PACKET8,
            BatchMode::Packet16 => ffi::MODE_PACKET16,
        }
    }
}

/// Options of one batch query.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct BatchOptions {
    /// Which Embree call.
    pub mode: BatchMode,
    /// Hint that the rays are coherent (camera rays, shadow rays to a small
    /// light): `RTC_INTERSECT_CONTEXT_FLAG_COHERENT` /
    /// `RTC_RAY_QUERY_FLAG_COHERENT`.
    pub coherent: bool,
}

/// When the native loops save, set and restore MXCSR (FTZ/DAZ); the public
/// queries always use [`MxcsrPolicy::OncePerCall`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum MxcsrPolicy {
    /// Leave MXCSR alone (measurement only: Embree then traverses without
    /// FTZ/DAZ, which it tolerates but does not recommend).
    Untouched,
    /// Once around the whole call.
    #[default]
    OncePerCall,
    /// Around every Embree query (every ray, packet or stream chunk).
    PerQuery,
}

impl MxcsrPolicy {
    fn code(self) -> u32 {
        match self {
            MxcsrPolicy::Untouched => ffi::MXCSR_UNTOUCHED,
            MxcsrPolicy::OncePerCall => ffi::MXCSR_ONCE,
            MxcsrPolicy::PerQuery => ffi::MXCSR_PER_QUERY,
        }
    }
}

/// Owns an `ember_rtc_scene`; released on drop.
struct SceneHandle(NonNull<ffi::RawScene>);

impl Drop for SceneHandle {
    fn drop(&mut self) {
        // SAFETY: the handle came from `ember_rtc_scene_new` and is released
        // exactly once; its device is a later field of the owner, so still
        // alive.
        unsafe { ffi::ember_rtc_scene_release(self.0.as_ptr()) }
    }
}

/// A scene under construction. Every mutation takes `&mut self` and
/// [`SceneBuilder::commit`] consumes it, so modification, commit and tracing
/// can never overlap, as Embree requires ("The modification of a geometry,
/// committing the scene, and tracing of rays must always happen
/// sequentially, and never at the same time", `rtcCommitScene`).
pub struct SceneBuilder {
    // Field order is drop order: scene, then device, then the buffers.
    scene: SceneHandle,
    device: Device,
    geometry: Arc<PreparedGeometry>,
    attached: Vec<bool>,
}

impl SceneBuilder {
    /// Starts a scene over `geometry` on `device` (which the scene then
    /// owns). Attach shapes with [`SceneBuilder::attach`] or
    /// [`SceneBuilder::attach_all`].
    pub fn new(
        device: Device,
        geometry: Arc<PreparedGeometry>,
        options: &SceneOptions,
    ) -> Result<SceneBuilder, AccelError> {
        let quality = match options.quality {
            BuildQuality::Low => ffi::QUALITY_LOW,
            BuildQuality::Medium => ffi::QUALITY_MEDIUM,
            BuildQuality::High => ffi::QUALITY_HIGH,
        };
        let flags = if options.robust { ffi::SCENE_ROBUST } else { 0 };
        let mut raw = ptr::null_mut();
        // SAFETY: `device` is live for the call; `raw` is a valid
        // out-pointer that receives a new scene or NULL.
        check(unsafe { ffi::ember_rtc_scene_new(device.as_ptr(), quality, flags, &mut raw) })?;
        let scene = NonNull::new(raw)
            .map(SceneHandle)
            .ok_or(AccelError::Embree {
                call: "rtcNewScene",
                message: "no scene returned".into(),
            })?;
        let attached = vec![false; geometry.shapes.len()];
        Ok(SceneBuilder {
            scene,
            device,
            geometry,
            attached,
        })
    }

    /// Attaches shape `geom_id` of the geometry under Embree geometry id
    /// `geom_id` (`rtcAttachGeometryByID`), sharing its buffers. Returns
    /// `false` without attaching when the shape kept no primitive (Embree
    /// never sees it, and no hit can name it) or was attached before.
    ///
    /// Panics if `geom_id` is not a shape index.
    pub fn attach(&mut self, geom_id: usize) -> Result<bool, AccelError> {
        if self.attached[geom_id] {
            return Ok(false);
        }
        let id = u32::try_from(geom_id)
            .ok()
            .filter(|&id| id != u32::MAX)
            .ok_or(AccelError::TooManyPrimitives {
                shape: geom_id,
                count: self.geometry.shapes.len(),
            })?;
        let scene = self.scene.0.as_ptr();
        let status = match &self.geometry.shapes[geom_id] {
            PreparedShape::Mesh(mesh) if mesh.is_empty() => return Ok(false),
            PreparedShape::Spheres(s) if s.spheres.is_empty() => return Ok(false),
            PreparedShape::Mesh(mesh) => {
                let triangles = mesh.padded_triangles();
                // SAFETY: `positions` is `len` Vec3A (16-byte stride, x y z
                // first), `triangles` holds `mesh.len()` faces plus one
                // padding face, so Embree's 16-byte load of the last element
                // stays inside the allocation; all indices are in range
                // (checked by `PreparedGeometry::new`). Both buffers live in
                // `self.geometry`, an `Arc` this builder and then the
                // committed scene hold until the Embree scene is released,
                // and nothing mutates them (shared ownership).
                unsafe {
                    ffi::ember_rtc_scene_attach_triangles(
                        scene,
                        id,
                        mesh.positions.as_ptr().cast::<f32>(),
                        mesh.positions.len(),
                        triangles.as_ptr().cast::<u32>(),
                        mesh.len(),
                    )
                }
            }
            PreparedShape::Spheres(spheres) => {
                // SAFETY: `spheres` is `len` Vec4 (x, y, z, radius; 16
                // bytes each, RTC_FORMAT_FLOAT4), kept alive and unmutated
                // by `self.geometry` as for meshes above.
                unsafe {
                    ffi::ember_rtc_scene_attach_spheres(
                        scene,
                        id,
                        spheres.spheres.as_ptr().cast::<f32>(),
                        spheres.spheres.len(),
                    )
                }
            }
        };
        check(status)?;
        self.attached[geom_id] = true;
        Ok(true)
    }

    /// Attaches every shape that kept a primitive; returns how many.
    pub fn attach_all(&mut self) -> Result<usize, AccelError> {
        let mut count = 0;
        for geom_id in 0..self.geometry.shapes.len() {
            count += usize::from(self.attach(geom_id)?);
        }
        Ok(count)
    }

    /// Builds the BVH (`rtcCommitScene`) and hands the scene over for
    /// tracing.
    pub fn commit(self) -> Result<CommittedScene, AccelError> {
        // SAFETY: the scene is live and exclusively ours (`self` by value).
        check(unsafe { ffi::ember_rtc_scene_commit(self.scene.0.as_ptr()) })?;
        let identity_ids = self.geometry.report.skipped() == 0;
        Ok(CommittedScene {
            scene: self.scene,
            device: self.device,
            geometry: self.geometry,
            identity_ids,
        })
    }

    /// The device (e.g. for its memory counter while building).
    pub fn device(&self) -> &Device {
        &self.device
    }
}

/// A committed scene: immutable, traced through `&self` from any thread.
pub struct CommittedScene {
    // Field order is drop order: scene, then device, then the buffers.
    scene: SceneHandle,
    device: Device,
    geometry: Arc<PreparedGeometry>,
    /// No primitive was filtered, so Embree's primitive ids are the input
    /// ids and need no mapping.
    identity_ids: bool,
}

// SAFETY: Embree's API overview: "In general, API calls that access the same
// object are not thread-safe, unless specified differently. However,
// attaching geometries to the same scene and performing ray queries in a
// scene is thread-safe." A `CommittedScene` exposes only ray queries
// (`rtcIntersect*`/`rtcOccluded*`, and reading the device's atomic memory
// counter and its copied-out properties) through `&self`; modification and
// commit happened before it existed (`SceneBuilder::commit` consumes the
// builder), so Embree's rule that "the modification of a geometry,
// committing the scene, and tracing of rays must always happen
// sequentially" holds. Errors are per thread ("each thread has its own error
// code per device", `rtcGetDeviceError`), and the shim reads them on the
// thread that made the call. The shared buffers are behind an `Arc` and
// never mutated.
unsafe impl Sync for CommittedScene {}
// SAFETY: Embree handles carry no thread affinity: a committed scene may be
// queried, and finally released, from any thread (the same documentation as
// above; release happens once, in `Drop`, with exclusive access). The
// `Arc<PreparedGeometry>` is itself `Send + Sync`.
unsafe impl Send for CommittedScene {}

impl CommittedScene {
    /// The geometry whose buffers Embree reads.
    pub fn geometry(&self) -> &Arc<PreparedGeometry> {
        &self.geometry
    }

    /// What the library is and supports.
    pub fn device_info(&self) -> &DeviceInfo {
        self.device.info()
    }

    /// The device (memory counters).
    pub fn device(&self) -> &Device {
        &self.device
    }

    fn raw(&self) -> *const ffi::RawScene {
        self.scene.0.as_ptr()
    }

    /// Maps Embree's primitive index (into the filtered buffer) to the input
    /// index, as every backend reports it.
    #[inline]
    fn map_hit(&self, hit: &mut Hit) {
        if self.identity_ids || !hit.is_hit() {
            return;
        }
        let prim = hit.prim_id as usize;
        hit.prim_id = match &self.geometry.shapes[hit.geom_id as usize] {
            PreparedShape::Mesh(mesh) => mesh.face_id(prim),
            PreparedShape::Spheres(spheres) => spheres.prim_id(prim),
        };
    }

    /// The closest hit with `t` in `[tnear, tfar]`; `None` for a miss or an
    /// invalid ray ([`Ray::is_valid`]), which never reaches Embree.
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<Hit> {
        self.intersect_masked(ray, u32::MAX)
    }

    /// [`CommittedScene::intersect`] with an explicit ray mask instead of
    /// ember's `0xFFFFFFFF` (every geometry has mask `0xFFFFFFFF`). For
    /// tests of the mask trap: Embree 4 enables masks with a geometry
    /// default of 1, so a ray mask left at 0 would miss everything.
    #[inline]
    pub fn intersect_masked(&self, ray: &Ray, mask: u32) -> Option<Hit> {
        if !is_traceable_fresh(ray) {
            return None;
        }
        let mut hit = MaybeUninit::<Hit>::uninit();
        // SAFETY: the scene is committed and live; `ray` is valid (checked
        // above) and `hit` a valid out-pointer. Concurrent calls are allowed
        // (see `unsafe impl Sync`).
        unsafe {
            if mask == u32::MAX {
                ffi::ember_rtc_intersect1(self.raw(), ray, hit.as_mut_ptr());
            } else {
                ffi::ember_rtc_intersect1_masked(self.raw(), ray, mask, hit.as_mut_ptr());
            }
        }
        // SAFETY: the shim writes every field of `*hit`, on a hit and on a
        // miss (`store_hit` / `write_miss` in shim.c).
        let mut hit = unsafe { hit.assume_init() };
        if !hit.is_hit() {
            return None;
        }
        self.map_hit(&mut hit);
        Some(hit)
    }

    /// Whether anything is hit with `t` in `[tnear, tfar]`; `false` for an
    /// invalid ray.
    #[inline]
    pub fn occluded(&self, ray: &Ray) -> bool {
        // SAFETY: committed, live scene and a valid ray (checked first).
        is_traceable_fresh(ray) && unsafe { ffi::ember_rtc_occluded1(self.raw(), ray) }
    }

    /// The Embree mode a batch with `options` uses on this library (what
    /// [`BatchMode::Auto`] resolves to; explicit modes are returned as
    /// given).
    pub fn resolve(&self, options: BatchOptions) -> BatchMode {
        match options.mode {
            BatchMode::Auto => auto_mode(self.device.info()),
            mode => mode,
        }
    }

    /// Closest hits of `rays` into `hits` (a miss or an invalid ray gives
    /// [`Hit::MISS`]), with one shim call per run of valid rays.
    ///
    /// Errors: the mode is not supported by this Embree (e.g.
    /// [`BatchMode::Stream`] on Embree 4), or Embree reported an error.
    /// Panics if the slices differ in length.
    pub fn intersect_batch(
        &self,
        rays: &[Ray],
        hits: &mut [Hit],
        options: BatchOptions,
    ) -> Result<(), AccelError> {
        self.intersect_runs(rays, hits, options)
    }

    /// Occlusion of `rays` into `occluded` (`false` for an invalid ray).
    /// Errors and panics as [`CommittedScene::intersect_batch`].
    pub fn occluded_batch(
        &self,
        rays: &[Ray],
        occluded: &mut [bool],
        options: BatchOptions,
    ) -> Result<(), AccelError> {
        self.occluded_runs(rays, occluded, options)
    }

    /// The shim's native loop: the same Embree calls as
    /// [`CommittedScene::intersect_batch`] in one C call, with no Rust work
    /// per ray (rays validated beforehand by [`TraceableRays::new`], no id
    /// mapping: `prim_id` is Embree's index into the filtered buffer), and a
    /// chosen MXCSR policy. For measuring the Rust API's overhead
    /// (`ember bench --native-loop`). With [`BatchMode::Loop`] it is the
    /// tight C loop of `rtcIntersect1` that single-ray calls through
    /// [`CommittedScene::intersect`] are compared with.
    ///
    /// Panics if the slices differ in length.
    pub fn native_intersect(
        &self,
        rays: TraceableRays<'_>,
        hits: &mut [Hit],
        options: BatchOptions,
        mxcsr: MxcsrPolicy,
    ) -> Result<(), AccelError> {
        let rays = rays.rays();
        assert_eq!(rays.len(), hits.len(), "one hit slot per ray");
        let mode = self.resolve(options);
        // SAFETY: committed scene; `rays` are all valid (`TraceableRays`)
        // and `hits` has the same length, both live for the call.
        check(unsafe {
            ffi::ember_rtc_native_intersect(
                self.raw(),
                rays.as_ptr(),
                hits.as_mut_ptr(),
                rays.len(),
                mode.code(),
                flags(options),
                mxcsr.code(),
            )
        })
    }

    /// Occlusion counterpart of [`CommittedScene::native_intersect`].
    pub fn native_occluded(
        &self,
        rays: TraceableRays<'_>,
        occluded: &mut [bool],
        options: BatchOptions,
        mxcsr: MxcsrPolicy,
    ) -> Result<(), AccelError> {
        let rays = rays.rays();
        assert_eq!(rays.len(), occluded.len(), "one result slot per ray");
        let mode = self.resolve(options);
        // SAFETY: as in `native_intersect`; the shim writes only 0/1 bytes
        // (C `bool`) into `occluded`.
        check(unsafe {
            ffi::ember_rtc_native_occluded(
                self.raw(),
                rays.as_ptr(),
                occluded.as_mut_ptr(),
                rays.len(),
                mode.code(),
                flags(options),
                mxcsr.code(),
            )
        })
    }

    /// MXCSR as the shim sets it while tracing `ray` (tests: FTZ and DAZ,
    /// bits 15 and 6, must be set there and nowhere else). `None` for an
    /// invalid ray.
    pub fn mxcsr_while_tracing(&self, ray: &Ray) -> Option<u32> {
        // SAFETY: committed scene and a valid ray (checked first).
        is_traceable(ray).then(|| unsafe { ffi::ember_rtc_mxcsr_while_tracing(self.raw(), ray) })
    }

    fn intersect_runs(
        &self,
        rays: &[Ray],
        hits: &mut [Hit],
        options: BatchOptions,
    ) -> Result<(), AccelError> {
        assert_eq!(rays.len(), hits.len(), "one hit slot per ray");
        let mode = self.resolve(options).code();
        let flags = flags(options);
        let mut chunks = rays.chunks(BATCH_CHUNK).zip(hits.chunks_mut(BATCH_CHUNK));
        chunks.try_for_each(|(rays, hits)| self.intersect_chunk(rays, hits, mode, flags))
    }

    /// One chunk of [`CommittedScene::intersect_runs`]: validated, traced
    /// and mapped while it is in L1. The packet modes take the chunk whole:
    /// the shim masks invalid rays off as it converts them into packets.
    fn intersect_chunk(
        &self,
        rays: &[Ray],
        hits: &mut [Hit],
        mode: u32,
        flags: u32,
    ) -> Result<(), AccelError> {
        if masks_invalid_rays(mode) {
            return self.intersect_valid(rays, hits, mode, flags);
        }
        for_each_run(rays, |range, valid| {
            let out = &mut hits[range.clone()];
            if !valid {
                out.fill(Hit::MISS);
                return Ok(());
            }
            self.intersect_valid(&rays[range], out, mode, flags)
        })
    }

    /// One shim call on rays known to be valid (or any rays, in a mode that
    /// [`masks_invalid_rays`]), then the id mapping.
    fn intersect_valid(
        &self,
        rays: &[Ray],
        hits: &mut [Hit],
        mode: u32,
        flags: u32,
    ) -> Result<(), AccelError> {
        debug_assert!(masks_invalid_rays(mode) || rays.iter().all(is_traceable));
        debug_assert_eq!(rays.len(), hits.len());
        // SAFETY: committed scene; every ray of `rays` is valid (checked by
        // the callers: `for_each_run` or `TraceableRays`) or the mode masks
        // invalid ones off in the shim, and `hits` has the same length,
        // both live for the call.
        check(unsafe {
            ffi::ember_rtc_intersect_batch(
                self.raw(),
                rays.as_ptr(),
                hits.as_mut_ptr(),
                rays.len(),
                mode,
                flags,
            )
        })?;
        if !self.identity_ids {
            hits.iter_mut().for_each(|h| self.map_hit(h));
        }
        Ok(())
    }

    /// One shim call of occlusion queries on rays known to be valid (or
    /// any rays, as in [`CommittedScene::intersect_valid`]).
    fn occluded_valid(
        &self,
        rays: &[Ray],
        occluded: &mut [bool],
        mode: u32,
        flags: u32,
    ) -> Result<(), AccelError> {
        debug_assert!(masks_invalid_rays(mode) || rays.iter().all(is_traceable));
        debug_assert_eq!(rays.len(), occluded.len());
        // SAFETY: as in `intersect_valid`; the shim writes C `bool`s (0 or
        // 1), valid Rust `bool`s.
        check(unsafe {
            ffi::ember_rtc_occluded_batch(
                self.raw(),
                rays.as_ptr(),
                occluded.as_mut_ptr(),
                rays.len(),
                mode,
                flags,
            )
        })
    }

    /// [`CommittedScene::intersect_batch`] on rays validated once
    /// beforehand ([`TraceableRays`]): no validity pass per call, so a
    /// caller that generated and checked its rays earlier (the benchmark;
    /// a renderer's ray queue) does not pay for reading them twice. Ids are
    /// mapped as in every query. Errors and panics as `intersect_batch`.
    pub fn intersect_traceable(
        &self,
        rays: TraceableRays<'_>,
        hits: &mut [Hit],
        options: BatchOptions,
    ) -> Result<(), AccelError> {
        let rays = rays.rays();
        assert_eq!(rays.len(), hits.len(), "one hit slot per ray");
        let (mode, flags) = (self.resolve(options).code(), flags(options));
        if self.identity_ids {
            return self.intersect_valid(rays, hits, mode, flags);
        }
        // Map ids while the chunk's hits are in L1.
        let mut chunks = rays.chunks(BATCH_CHUNK).zip(hits.chunks_mut(BATCH_CHUNK));
        chunks.try_for_each(|(rays, hits)| self.intersect_valid(rays, hits, mode, flags))
    }

    /// Occlusion counterpart of [`CommittedScene::intersect_traceable`].
    pub fn occluded_traceable(
        &self,
        rays: TraceableRays<'_>,
        occluded: &mut [bool],
        options: BatchOptions,
    ) -> Result<(), AccelError> {
        let rays = rays.rays();
        assert_eq!(rays.len(), occluded.len(), "one result slot per ray");
        self.occluded_valid(rays, occluded, self.resolve(options).code(), flags(options))
    }

    fn occluded_runs(
        &self,
        rays: &[Ray],
        occluded: &mut [bool],
        options: BatchOptions,
    ) -> Result<(), AccelError> {
        assert_eq!(rays.len(), occluded.len(), "one result slot per ray");
        let mode = self.resolve(options).code();
        let flags = flags(options);
        let mut chunks = rays
            .chunks(BATCH_CHUNK)
            .zip(occluded.chunks_mut(BATCH_CHUNK));
        chunks.try_for_each(|(rays, occluded)| self.occluded_chunk(rays, occluded, mode, flags))
    }

    /// One chunk of [`CommittedScene::occluded_runs`] (packet modes whole,
    /// as in [`CommittedScene::intersect_chunk`]).
    fn occluded_chunk(
        &self,
        rays: &[Ray],
        occluded: &mut [bool],
        mode: u32,
        flags: u32,
    ) -> Result<(), AccelError> {
        if masks_invalid_rays(mode) {
            return self.occluded_valid(rays, occluded, mode, flags);
        }
        for_each_run(rays, |range, valid| {
            let out = &mut occluded[range.clone()];
            if !valid {
                out.fill(false);
                return Ok(());
            }
            self.occluded_valid(&rays[range], out, mode, flags)
        })
    }
}

/// Rays per shim call in the batch paths: the validity filter, the trace and
/// the id mapping then touch each ray and hit while they are in L1 (256 rays
/// and hits: 16 KiB), instead of streaming the whole batch through the cache
/// once per pass (measured: up to ~15% of the rays/s of coherent streams).
/// A multiple of every packet width and of the shim's stream chunk (64).
const BATCH_CHUNK: usize = 256;

/// Whether the shim's batch calls in `mode` (a shim mode code) check every
/// ray themselves: the packet modes test [`Ray::is_valid`] on the packet
/// lanes they convert anyway and mask invalid rays off (`shim_trace.c`),
/// which costs a fraction of the separate pass over the rays
/// ([`for_each_run`]) that the loop and stream modes still need.
fn masks_invalid_rays(mode: u32) -> bool {
    matches!(
        mode,
        ffi::MODE_PACKET4 | ffi::MODE_PACKET8 | ffi::MODE_PACKET16
    )
}

fn flags(options: BatchOptions) -> u32 {
    if options.coherent { ffi::COHERENT } else { 0 }
}

/// [`BatchMode::Auto`]: the widest native packets, then Embree 3's streams,
/// then the loop. Measured on this AVX-512 CPU (docs/embree.md): 16-wide
/// packets are the fastest batch mode of Embree 4 for every ray set, and on
/// Embree 3 they match the stream API; for incoherent bounces every mode is
/// within a few percent of the single-ray loop, so one rule serves all
/// queries.
fn auto_mode(info: &DeviceInfo) -> BatchMode {
    if info.native_ray16 {
        BatchMode::Packet16
    } else if info.native_ray8 {
        BatchMode::Packet8
    } else if info.ray_stream {
        BatchMode::Stream
    } else if info.native_ray4 {
        BatchMode::Packet4
    } else {
        BatchMode::Loop
    }
}
