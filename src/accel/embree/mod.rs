//! Intel Embree 3 or 4 through ember's C shim (`shim.h`, `shim.c`).
//!
//! This is the only module of the crate that may use `unsafe`: `ffi` declares
//! the shim's C ABI, and the safe wrapper owns every handle:
//!
//! - [`Device`]: `rtcNewDevice` with an explicit configuration (threads,
//!   ISA), its properties ([`DeviceInfo`]) and a memory counter fed by a
//!   memory-monitor function written in C (no callback into Rust);
//! - [`SceneBuilder`]: attaches shapes (geometry id = shape index, buffers
//!   shared, not copied) and commits, all through exclusive access;
//! - [`CommittedScene`]: the only `Send + Sync` type, traced from any
//!   number of threads: single rays, batches ([`BatchMode`]: a C loop,
//!   Embree 3 streams, 4/8/16-wide packets) and the "native loop" that
//!   measures this API's overhead;
//! - [`EmbreeAccel`]: a [`CommittedScene`] behind ember's [`Accel`] trait.
//!
//! What the shim guarantees (details in `shim.h` and `docs/embree.md`): every
//! fallible call returns Embree's error code read on the calling thread
//! (`AccelError::Embree { call, message }`); MXCSR is saved, FTZ/DAZ set,
//! and restored around every query, so Rust never runs with them set; ray
//! and geometry masks are pinned to `0xFFFFFFFF` so Embree 3 and 4 agree;
//! invalid rays ([`Ray::is_valid`]) are filtered here (or, in the packet
//! batch modes, masked off by the shim as it builds the packets) and never
//! reach Embree (Debian's build has no invalid-ray protection); primitive ids
//! are mapped back to input face/sphere indices.

#![allow(unsafe_code)]
#![deny(clippy::undocumented_unsafe_blocks)]

mod device;
mod ffi;
mod filter;
mod scene;

use std::sync::Arc;
use std::time::Instant;

pub use device::{
    BUILD_SOURCE, Device, DeviceConfig, DeviceInfo, Version, device_info, error_name,
    header_version, mxcsr, version,
};
pub use filter::TraceableRays;
pub use scene::{BatchMode, BatchOptions, CommittedScene, MxcsrPolicy, SceneBuilder, SceneOptions};

use super::{
    Accel, AccelError, AccelOptions, Backend, BuildStats, Coherence, Hit, PreparedGeometry,
};
use crate::geometry::Ray;

/// Everything that configures an [`EmbreeAccel`].
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct EmbreeOptions {
    /// The device (threads, ISA).
    pub device: DeviceConfig,
    /// The scene (build quality, robust flag).
    pub scene: SceneOptions,
    /// What the [`Accel`] batch methods use.
    pub batch: BatchOptions,
}

impl From<&AccelOptions> for EmbreeOptions {
    fn from(options: &AccelOptions) -> Self {
        EmbreeOptions {
            device: DeviceConfig {
                threads: options.threads,
                isa: None,
            },
            scene: SceneOptions {
                quality: options.quality,
                robust: options.robust,
            },
            batch: BatchOptions::default(),
        }
    }
}

/// Embree as an [`Accel`] backend: one device and one committed scene over
/// an `Arc<PreparedGeometry>` (held, so the shared buffers outlive the
/// scene).
pub struct EmbreeAccel {
    scene: CommittedScene,
    stats: BuildStats,
    batch: BatchOptions,
    build_peak_bytes: usize,
}

impl EmbreeAccel {
    /// Builds with the options of `--accel embree` (threads, quality,
    /// robust flag); the signature [`crate::accel::build`] calls.
    pub fn build(
        geometry: Arc<PreparedGeometry>,
        options: &AccelOptions,
    ) -> Result<Self, AccelError> {
        Self::build_with(geometry, &EmbreeOptions::from(options))
    }

    /// Builds with every Embree option.
    ///
    /// [`BuildStats::build_time`] is the wall time from `rtcNewScene` to the
    /// end of `rtcCommitScene` (device creation excluded: it happens once per
    /// process in a renderer). [`BuildStats::memory_bytes`] is what Embree's
    /// memory monitor says the device holds after the commit, minus what it
    /// held before the scene existed: the BVH and Embree's per-geometry
    /// records, not the shared vertex/index buffers (which Embree does not
    /// allocate). The build's peak is [`EmbreeAccel::build_peak_bytes`].
    pub fn build_with(
        geometry: Arc<PreparedGeometry>,
        options: &EmbreeOptions,
    ) -> Result<Self, AccelError> {
        let device = Device::new(&options.device)?;
        let before = device.memory_bytes();
        let primitives = geometry.primitive_count();
        let start = Instant::now();
        let mut builder = SceneBuilder::new(device, geometry, &options.scene)?;
        builder.attach_all()?;
        let scene = builder.commit()?;
        let build_time = start.elapsed();
        let memory = scene.device().memory_bytes() - before;
        let peak = scene.device().memory_peak() - before;
        Ok(EmbreeAccel {
            scene,
            stats: BuildStats {
                build_time,
                memory_bytes: usize::try_from(memory).unwrap_or(0),
                primitives,
            },
            batch: options.batch,
            build_peak_bytes: usize::try_from(peak).unwrap_or(0),
        })
    }

    /// The committed scene, for batch modes, native loops and diagnostics.
    pub fn scene(&self) -> &CommittedScene {
        &self.scene
    }

    /// What the running Embree is and supports.
    pub fn device_info(&self) -> &DeviceInfo {
        self.scene.device_info()
    }

    /// The most bytes Embree held during the build (temporary build memory
    /// included), above what the device held before.
    pub fn build_peak_bytes(&self) -> usize {
        self.build_peak_bytes
    }

    /// The batch options the [`Accel`] batch methods use.
    pub fn batch_options(&self) -> BatchOptions {
        self.batch
    }

    /// Changes the batch options the [`Accel`] batch methods use.
    pub fn set_batch_options(&mut self, batch: BatchOptions) {
        self.batch = batch;
    }

    /// The options of an [`Accel`] batch query with hint `coherence`.
    fn options_for(&self, coherence: Coherence) -> BatchOptions {
        BatchOptions {
            coherent: self.batch.coherent || coherence == Coherence::Coherent,
            ..self.batch
        }
    }
}

impl Accel for EmbreeAccel {
    fn backend(&self) -> Backend {
        Backend::Embree
    }

    fn geometry(&self) -> &Arc<PreparedGeometry> {
        self.scene.geometry()
    }

    fn stats(&self) -> &BuildStats {
        &self.stats
    }

    fn intersect(&self, ray: &Ray) -> Option<Hit> {
        self.scene.intersect(ray)
    }

    fn occluded(&self, ray: &Ray) -> bool {
        self.scene.occluded(ray)
    }

    /// With the configured [`BatchOptions`], Embree's coherent flag set if
    /// they set it or `coherence` asks for it. Panics if Embree reports an
    /// error, which with a committed scene and filtered rays means an
    /// unsupported batch mode was configured with
    /// [`EmbreeAccel::set_batch_options`] or Embree itself failed.
    fn intersect_batch(&self, rays: &[Ray], hits: &mut [Hit], coherence: Coherence) {
        if let Err(e) = self
            .scene
            .intersect_batch(rays, hits, self.options_for(coherence))
        {
            panic!("{e}");
        }
    }

    /// As [`EmbreeAccel::intersect_batch`].
    fn occluded_batch(&self, rays: &[Ray], occluded: &mut [bool], coherence: Coherence) {
        if let Err(e) = self
            .scene
            .occluded_batch(rays, occluded, self.options_for(coherence))
        {
            panic!("{e}");
        }
    }
}
