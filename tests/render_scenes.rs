//! Every bundled scene (`scenes/*.toml`, `scenes/lights/*.toml`) builds
//! without warnings and renders a few samples per pixel with zero rejected
//! samples and a finite image with some light in it.

mod render_support;

use std::path::PathBuf;

use render_support::{crate_path, render_file};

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
    for path in &files {
        let overrides = [("resolution", "48x32"), ("spp", "4"), ("seed", "3")];
        let (_, film, stats) = render_file(path, &overrides, None);
        let img = film.image();
        let mean: f64 =
            img.rgb.iter().map(|c| f64::from(c.average())).sum::<f64>() / img.rgb.len() as f64;
        eprintln!("{}: mean {mean:.4}", path.display());
        assert_eq!(stats.rejected, 0, "{}", path.display());
        assert!(
            img.rgb.iter().all(|c| c.is_finite()) && mean > 1e-3,
            "{}: mean {mean}",
            path.display()
        );
    }
}
