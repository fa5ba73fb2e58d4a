//! Every bundled scene (`scenes/*.toml`, `scenes/lights/*.toml`) renders a
//! few samples per pixel with every integrator in [`INTEGRATORS`], with
//! zero rejected samples and a finite image with some light in it. That
//! a NaN or ∞ sample would be counted is checked by forcing one
//! (`tests/integrator_strategies.rs`, `non_finite_samples_are_rejected_and_counted`).

mod render_support;

use std::path::PathBuf;

use render_support::{crate_path, render_file};

/// The integrators every bundled scene is rendered with.
const INTEGRATORS: &[&str] = &["simple", "direct", "path", "light"];

fn scene_files() -> Vec<PathBuf> {
    let mut files = Vec::new();
    for dir in ["scenes", "scenes/lights"] {
        for entry in std::fs::read_dir(crate_path(dir)).unwrap() {
            let p = entry.unwrap().path();
            if p.extension().is_some_and(|e| e == "toml") {
                files.push(p);
            }
        }
    }
    files.sort();
    files
}

#[test]
fn every_bundled_scene_renders_with_zero_rejected_samples() {
    let files = scene_files();
    assert!(files.len() >= 16, "{} scenes", files.len());
    for integrator in INTEGRATORS {
        for path in &files {
            let overrides = [
                ("resolution", "48x32"),
                ("spp", "4"),
                ("seed", "3"),
                ("integrator", integrator),
            ];
            let (_, film, stats) = render_file(path, &overrides, None);
            let img = film.image();
            let mean: f64 =
                img.rgb.iter().map(|c| f64::from(c.average())).sum::<f64>() / img.rgb.len() as f64;
            eprintln!("{} ({integrator}): mean {mean:.4}", path.display());
            assert_eq!(stats.rejected, 0, "{} ({integrator})", path.display());
            assert!(
                img.rgb.iter().all(|c| c.is_finite()) && mean > 1e-3,
                "{} ({integrator}): mean {mean}",
                path.display()
            );
        }
    }
}
