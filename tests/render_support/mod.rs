//! Helpers shared by the render tests: render a scene file with setting
//! overrides, quietly, with the integrator its settings name.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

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

/// A scratch file for a generated scene (mesh paths in it are absolute),
/// named apart from every other call's: the tests of one binary run in
/// parallel threads, and two of them writing, changing and removing one
/// file (as two `scaled_cornell(1.0)` callers once did) race.
pub fn scratch(name: &str) -> PathBuf {
    static CALLS: AtomicUsize = AtomicUsize::new(0);
    let call = CALLS.fetch_add(1, Ordering::Relaxed);
    std::env::temp_dir().join(format!(
        "ember-test-scene-{}-{call}-{name}",
        std::process::id()
    ))
}

fn scaled_point(v: &toml::Value, s: f64) -> toml::Value {
    let a = v.as_array().expect("a point");
    toml::Value::Array(
        a.iter()
            .map(|x| {
                toml::Value::Float(x.as_float().or(x.as_integer().map(|i| i as f64)).unwrap() * s)
            })
            .collect(),
    )
}

/// `scenes/cornell.toml` with every shape and the camera scaled by `s`
/// about the origin (mesh paths made absolute), written to a scratch
/// file.
pub fn scaled_cornell(s: f64) -> PathBuf {
    let text = std::fs::read_to_string(crate_path("scenes/cornell.toml")).unwrap();
    let mut doc: toml::Table = text.parse().unwrap();
    let camera = doc["camera"].as_table_mut().unwrap();
    for key in ["origin", "target"] {
        camera[key] = scaled_point(&camera[key], s);
    }
    for key in ["near_clip", "far_clip"] {
        let v = camera[key]
            .as_float()
            .or(camera[key].as_integer().map(|i| i as f64));
        camera[key] = toml::Value::Float(v.unwrap() * s);
    }
    for shape in doc["shape"].as_array_mut().unwrap() {
        let shape = shape.as_table_mut().unwrap();
        assert!(!shape.contains_key("transform"));
        let file = crate_path("scenes").join(shape["file"].as_str().unwrap());
        shape["file"] = toml::Value::String(file.to_str().unwrap().into());
        let mut transform = toml::Table::new();
        transform.insert("scale".into(), toml::Value::Float(s));
        shape.insert("transform".into(), toml::Value::Table(transform));
    }
    let path = scratch(&format!("cornell-{s:e}.toml"));
    std::fs::write(&path, doc.to_string()).unwrap();
    path
}
