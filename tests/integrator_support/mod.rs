//! Helpers of the integrator tests: render a TOML string with setting
//! overrides, and judge image means against a closed form or another
//! render by z-scores built from the film's per-pixel variance (the
//! variance of a pixel's pass mean, `s²/K` over K passes).
#![allow(dead_code)]

use std::path::PathBuf;

use ember::color::Rgb;
use ember::film::FilmImage;
use ember::integrator::Integrator;
use ember::render::RenderStats;

#[path = "../render_support/mod.rs"]
mod render_support;
#[allow(unused_imports)]
pub use render_support::{crate_path, render_file};

/// Writes `text` to a scene file `name` in this process's temporary
/// directory.
pub fn write_scene(name: &str, text: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ember-integrator-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    // A file of its own per call: tests run in parallel and some write the
    // same name, and a reader between another writer's truncate and write
    // would load an empty scene (which renders the default sky).
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let p = d.join(format!("{n}-{name}"));
    std::fs::write(&p, text).unwrap();
    p
}

/// Renders the scene `text` with `overrides`; panics on a rejected sample.
pub fn render_text(
    name: &str,
    text: &str,
    overrides: &[(&str, &str)],
    integrator: Option<&dyn Integrator>,
) -> (FilmImage, RenderStats) {
    let path = write_scene(name, text);
    let (_, film, stats) = render_file(&path, overrides, integrator);
    (film.image(), stats)
}

/// Mean and variance of the mean of a set of pixels, per channel
/// (pixels are independent: var = Σ var_i / n²).
#[derive(Clone, Copy, Debug, Default)]
pub struct Estimate {
    /// Mean pixel value.
    pub mean: [f64; 3],
    /// Variance of `mean`.
    pub var: [f64; 3],
    /// Pixels.
    pub n: usize,
}

impl Estimate {
    /// Over the pixels `keep` selects (by x, y).
    pub fn of(img: &FilmImage, keep: impl Fn(usize, usize) -> bool) -> Estimate {
        let var = img
            .variance
            .as_ref()
            .expect("several passes give a variance");
        let mut e = Estimate::default();
        for y in 0..img.height {
            for x in 0..img.width {
                if !keep(x, y) {
                    continue;
                }
                let i = y * img.width + x;
                for (c, (m, v)) in e.mean.iter_mut().zip(&mut e.var).enumerate() {
                    *m += f64::from(img.rgb[i][c]);
                    *v += f64::from(var[i][c]);
                }
                e.n += 1;
            }
        }
        let n = e.n.max(1) as f64;
        e.mean = e.mean.map(|m| m / n);
        e.var = e.var.map(|v| v / (n * n));
        e
    }

    /// Over the whole image.
    pub fn whole(img: &FilmImage) -> Estimate {
        Estimate::of(img, |_, _| true)
    }

    /// z of `mean` against the value `expected`, per channel; `floor` is a
    /// relative standard deviation added for f32 rounding (an estimator
    /// with zero variance is judged to that precision).
    pub fn z(&self, expected: Rgb, floor: f64) -> [f64; 3] {
        std::array::from_fn(|c| {
            let a = f64::from(expected[c]);
            let var = self.var[c] + (floor * a).powi(2);
            (self.mean[c] - a) / var.sqrt()
        })
    }

    /// z of the difference from `other` (independent renders).
    pub fn z_vs(&self, other: &Estimate) -> [f64; 3] {
        std::array::from_fn(|c| {
            let d = self.mean[c] - other.mean[c];
            let var = self.var[c] + other.var[c];
            if var > 0.0 {
                d / var.sqrt()
            } else if d == 0.0 {
                0.0
            } else {
                f64::INFINITY
            }
        })
    }

    /// This estimate with every value scaled by `s` (negative controls).
    pub fn scaled(&self, s: f64) -> Estimate {
        Estimate {
            mean: self.mean.map(|m| m * s),
            var: self.var.map(|v| v * s * s),
            n: self.n,
        }
    }

    /// Relative standard error of the green channel.
    pub fn rel_error(&self) -> f64 {
        self.var[1].sqrt() / self.mean[1].abs()
    }
}

/// Total variance of an image: Σ over pixels and channels of the
/// variance of the pixel value.
pub fn total_variance(img: &FilmImage) -> f64 {
    let var = img
        .variance
        .as_ref()
        .expect("several passes give a variance");
    var.iter().map(|v| f64::from(v.r + v.g + v.b)).sum()
}

/// Whether all three |z| are below `bound`.
pub fn within(z: &[f64; 3], bound: f64) -> bool {
    z.iter().all(|z| z.abs() < bound)
}
