//! Helpers shared by the render tests: render a scene file with setting
//! overrides, quietly, with the integrator its settings name.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use ember::film::Film;
use ember::integrator::Integrator;
use ember::render::{LoopOptions, ProgressMode, RenderStats, prepare_scene, render};
use ember::scene::{Scene, Warnings};

/// A path inside the crate.
pub fn crate_path(relative: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(relative)
}

/// Renders `path` with `overrides` (setting keys and values) and
/// `integrator` (`None` = the one the settings name), quietly.
pub fn render_file(
    path: &Path,
    overrides: &[(&str, &str)],
    integrator: Option<&dyn Integrator>,
) -> (Scene, Film, RenderStats) {
    let overrides: Vec<(String, String)> = overrides
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    let (scene, accel) =
        prepare_scene(path, &overrides, &mut Warnings::new()).unwrap_or_else(|e| panic!("{e}"));
    let built = ember::integrator::build(&scene.settings).unwrap();
    let integrator = integrator.unwrap_or(built.as_ref());
    let options = LoopOptions {
        progress: ProgressMode::Quiet,
        cancel: None,
    };
    let (film, stats) = render(&scene, accel.as_ref(), integrator, &options).unwrap();
    (scene, film, stats)
}

/// Writes `contents` to `path` atomically (a file of its own, then a
/// rename): tests run in parallel and may write the same file, and a reader
/// between another writer's truncate and write would see an empty file.
pub fn write_atomic(
    path: impl AsRef<std::path::Path>,
    contents: impl AsRef<[u8]>,
) -> std::io::Result<()> {
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let path = path.as_ref();
    let tmp = path.with_extension(format!("partial{n}"));
    std::fs::write(&tmp, contents)?;
    std::fs::rename(&tmp, path)
}
