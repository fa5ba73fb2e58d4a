//! Every bundled scene (`scenes/*.toml`, `scenes/lights/*.toml`) renders a
//! few samples per pixel with every integrator in [`INTEGRATORS`], with
//! zero rejected samples and a finite image with some light in it; and an
//! integrator forced to return NaN, ∞ or a negative value on some pixels
//! has exactly those samples rejected and counted, and leaves a finite
//! image (so zero rejected samples above means none occurred).

mod render_support;

use std::path::PathBuf;

use ember::color::Rgb;
use ember::geometry::Ray;
use ember::integrator::{Integrator, LiSample, SimpleDirect, TraceContext};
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

/// `simple`, except that pixel column 0 returns NaN, column 1 +∞ and
/// column 2 a negative value in one channel.
struct Poisoned;

impl Integrator for Poisoned {
    fn name(&self) -> &'static str {
        "poisoned"
    }

    fn li(&self, ray: &Ray, cx: &mut TraceContext<'_>) -> LiSample {
        let mut s = SimpleDirect.li(ray, cx);
        match cx.pixel.x {
            0 => s.l = Rgb::new(f32::NAN, s.l.g, s.l.b),
            1 => s.l = Rgb::new(s.l.r, f32::INFINITY, s.l.b),
            2 => s.l = Rgb::new(s.l.r, s.l.g, -1.0),
            _ => {}
        }
        s
    }
}

#[test]
fn nan_infinite_and_negative_samples_are_rejected_and_counted() {
    let (w, h, spp) = (16u64, 8u64, 4u64);
    let overrides = [("resolution", "16x8"), ("spp", "4"), ("seed", "3")];
    let (_, film, stats) = render_file(
        &crate_path("scenes/cornell.toml"),
        &overrides,
        Some(&Poisoned),
    );
    assert_eq!(stats.samples, w * h * spp);
    assert_eq!(stats.rejected, 3 * h * spp, "three poisoned columns");
    let img = film.image();
    assert!(img.rgb.iter().all(|c| c.is_finite()));
    // The rest of the image is untouched: a clean render has no rejects.
    let (_, _, clean) = render_file(&crate_path("scenes/cornell.toml"), &overrides, None);
    assert_eq!(clean.rejected, 0);
}
