//! The film: pixel filters, the two pixel estimators, per-pixel variance
//! across passes, AOVs, splats, and image output.
//!
//! # Estimators (PBRT 3e §7.8, "the bias discussion")
//!
//! Camera samples are positioned uniformly in their pixel (sampler
//! dimensions 0–1), so their density is `p = N` per unit pixel area for N
//! samples per pixel. Each sample `(sᵢ, Lᵢ)` reaches every pixel `x` whose
//! filter support contains it, and a pixel's value is
//!
//! - **weighted** (biased, consistent): `Σ f(x−sᵢ) Lᵢ / Σ f(x−sᵢ)`;
//! - **unbiased**: `Σ f(x−sᵢ) Lᵢ / (N·p)` per unit area, i.e. `/ N`
//!   since the filter integrates to 1 (see [`filter`]).
//!
//! With the box filter of radius ½ both are the plain mean. To keep the
//! unbiased estimator unbiased at the image border, samples are generated
//! over the window grown by [`Filter::margin`] pixels.
//!
//! # Variance from passes
//!
//! The renderer works in K passes of N samples per pixel; passes are
//! independent replicates (the sampler's guarantee). Each pass gives every
//! pixel a value `vₖ`; the image is their mean and the variance of a pixel
//! value is `s²/K`, with `s²` the sample variance of the `vₖ` (Welford,
//! in f64). A per-sample `s²/N` would be wrong for stratified and QMC
//! samplers, whose samples within a pass are deliberately correlated.
//!
//! Passes may differ in size (a time-limited render shrinks its last
//! passes to end on time): pass k of `nₖ` samples is weighted by `nₖ`, the
//! image is `Σ nₖ vₖ / W` with `W = Σ nₖ`, and the variance of a pixel
//! value is `Σ nₖ (vₖ − v̄)² / ((K − 1) W)` — unbiased when
//! `Var vₖ = σ²/nₖ`, and exactly `s²/K` when all passes are equal
//! (weighted Welford, West 1979).
//!
//! # Determinism and rejection
//!
//! Tiles write into their own [`TileBuffer`]s; the render loop merges them
//! into a [`PassBuffer`] in tile order, and splats in the order each tile
//! deposited them, so sums never depend on the thread count. A sample or
//! splat with a NaN, ±∞ or negative channel is rejected and counted, never
//! accumulated.
//!
//! # Splats
//!
//! Integrators that deposit contributions at film positions they compute
//! (the light tracer) call [`TileBuffer::splat`]. Splats are filtered with
//! the same filter but not normalized by weights; the pass adds
//! `splat_scale · Σ f(x−s) c` to each pixel value (see
//! [`Film::add_pass`]).

mod buffers;
pub mod exr;
pub mod filter;
pub mod png;

use std::fmt;
use std::str::FromStr;

use glam::Vec3;

pub use buffers::{PassBuffer, TileBuffer};
pub use filter::{Filter, FilterKind};

use buffers::{AovSum, WeightedSum};

use crate::color::Rgb;
use crate::render::AovSelection;

/// Which pixel estimator.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Estimator {
    /// `Σ f L / Σ f`.
    #[default]
    Weighted,
    /// `Σ f L / N`.
    Unbiased,
}

impl fmt::Display for Estimator {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Estimator::Weighted => "weighted",
            Estimator::Unbiased => "unbiased",
        })
    }
}

impl FromStr for Estimator {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "weighted" => Ok(Estimator::Weighted),
            "unbiased" => Ok(Estimator::Unbiased),
            _ => Err("expected weighted or unbiased".into()),
        }
    }
}

/// A rectangle of pixels `[x0, x1) × [y0, y1)` in image coordinates (may
/// extend beyond the image for sampling margins).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PixelRect {
    /// Left column.
    pub x0: i64,
    /// Top row.
    pub y0: i64,
    /// One past the right column.
    pub x1: i64,
    /// One past the bottom row.
    pub y1: i64,
}

impl PixelRect {
    /// Width in pixels.
    pub fn width(&self) -> usize {
        (self.x1 - self.x0).max(0) as usize
    }

    /// Height in pixels.
    pub fn height(&self) -> usize {
        (self.y1 - self.y0).max(0) as usize
    }

    /// Number of pixels.
    pub fn area(&self) -> usize {
        self.width() * self.height()
    }

    /// Whether `(x, y)` is inside.
    pub fn contains(&self, x: i64, y: i64) -> bool {
        x >= self.x0 && x < self.x1 && y >= self.y0 && y < self.y1
    }

    /// The intersection with `other`.
    pub fn intersect(&self, other: &PixelRect) -> PixelRect {
        PixelRect {
            x0: self.x0.max(other.x0),
            y0: self.y0.max(other.y0),
            x1: self.x1.min(other.x1).max(self.x0.max(other.x0)),
            y1: self.y1.min(other.y1).max(self.y0.max(other.y0)),
        }
    }

    /// Split into tiles of `size`×`size`, row by row (the merge order).
    pub fn tiles(&self, size: i64) -> Vec<PixelRect> {
        let mut tiles = Vec::new();
        let mut y = self.y0;
        while y < self.y1 {
            let mut x = self.x0;
            while x < self.x1 {
                tiles.push(PixelRect {
                    x0: x,
                    y0: y,
                    x1: (x + size).min(self.x1),
                    y1: (y + size).min(self.y1),
                });
                x += size;
            }
            y += size;
        }
        tiles
    }
}

/// First-hit auxiliary values of one camera sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Aovs {
    /// Diffuse albedo (reflectance) at the first hit; black on a miss.
    pub albedo: Rgb,
    /// Shading normal at the first hit (world space); zero on a miss.
    pub normal: Vec3,
    /// Distance along the camera ray to the first hit; 0 on a miss.
    pub depth: f32,
}

#[derive(Clone, Copy, Debug, Default)]
struct PixelStats {
    mean: [f64; 3],
    m2: [f64; 3],
    /// Σ nₖ over the passes that gave this pixel samples: the Welford
    /// weight (the same for every pixel unless passes are adaptive).
    weight: f64,
    /// Passes that gave this pixel samples (K).
    passes: u32,
}

/// How many samples each pixel of a pass took.
#[derive(Clone, Copy, Debug)]
enum PassCounts<'a> {
    /// The same number everywhere (the pass's spp).
    Uniform(u32),
    /// Per window pixel, row-major.
    PerPixel(&'a [u32]),
}

/// The film: what passes have accumulated.
#[derive(Clone, Debug)]
pub struct Film {
    resolution: (u32, u32),
    window: PixelRect,
    filter: Filter,
    estimator: Estimator,
    pixels: Vec<PixelStats>,
    counts: Vec<u64>,
    aovs: Option<Vec<AovSum>>,
    passes: u32,
    /// Camera samples taken over the window in all passes.
    samples: u64,
    rejected: u64,
}

/// The film's pixel values and their estimated variances, window-sized,
/// row-major from the top-left.
#[derive(Clone, Debug, PartialEq)]
pub struct FilmImage {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Pixel values (mean over passes).
    pub rgb: Vec<Rgb>,
    /// Variance of each pixel value, `s²/K` over K equal passes (weighted
    /// by pass size otherwise; `None` if K < 2).
    pub variance: Option<Vec<Rgb>>,
    /// Albedo AOV.
    pub albedo: Option<Vec<Rgb>>,
    /// Normal AOV.
    pub normal: Option<Vec<Vec3>>,
    /// Depth AOV.
    pub depth: Option<Vec<f32>>,
    /// Accepted camera samples inside each pixel (all passes); fewer than
    /// passes × pass_spp where samples were rejected.
    pub samples: Vec<u32>,
}

impl Film {
    /// A film for an image of `resolution`, of which the `crop` window
    /// (`[x0, y0, x1, y1)`, clipped to the image; `None` = all) is
    /// rendered and stored.
    pub fn new(
        resolution: (u32, u32),
        crop: Option<[u32; 4]>,
        filter: Filter,
        estimator: Estimator,
        aovs: AovSelection,
    ) -> Film {
        let full = PixelRect {
            x0: 0,
            y0: 0,
            x1: i64::from(resolution.0),
            y1: i64::from(resolution.1),
        };
        let window = match crop {
            Some([x0, y0, x1, y1]) => full.intersect(&PixelRect {
                x0: x0.into(),
                y0: y0.into(),
                x1: x1.into(),
                y1: y1.into(),
            }),
            None => full,
        };
        Film {
            resolution,
            window,
            filter,
            estimator,
            pixels: vec![PixelStats::default(); window.area()],
            counts: vec![0; window.area()],
            aovs: aovs.any().then(|| vec![AovSum::default(); window.area()]),
            passes: 0,
            samples: 0,
            rejected: 0,
        }
    }

    /// The full image resolution.
    pub fn resolution(&self) -> (u32, u32) {
        self.resolution
    }

    /// The stored window.
    pub fn window(&self) -> PixelRect {
        self.window
    }

    /// The filter.
    pub fn filter(&self) -> &Filter {
        &self.filter
    }

    /// The estimator.
    pub fn estimator(&self) -> Estimator {
        self.estimator
    }

    /// The pixels where camera samples are taken: the window grown by the
    /// filter's margin (so border pixels see their whole filter support).
    pub fn sample_region(&self) -> PixelRect {
        let m = i64::from(self.filter.margin());
        PixelRect {
            x0: self.window.x0 - m,
            y0: self.window.y0 - m,
            x1: self.window.x1 + m,
            y1: self.window.y1 + m,
        }
    }

    /// An empty pass.
    pub fn new_pass(&self) -> PassBuffer {
        PassBuffer {
            window: self.window,
            filter: self.filter,
            sums: vec![WeightedSum::default(); self.window.area()],
            splats: Vec::new(),
            aovs: self.aovs.as_ref().map(|a| vec![AovSum::default(); a.len()]),
            rejected: 0,
        }
    }

    /// An empty buffer for the samples taken in `tile` (a rectangle of the
    /// sample region).
    pub fn tile_buffer(&self, tile: PixelRect) -> TileBuffer {
        let m = self.filter.radius().ceil() as i64;
        let reach = self.window.intersect(&PixelRect {
            x0: tile.x0 - m,
            y0: tile.y0 - m,
            x1: tile.x1 + m,
            y1: tile.y1 + m,
        });
        TileBuffer {
            filter: self.filter,
            unit_box: self.filter.is_unit_box(),
            reach,
            sums: vec![WeightedSum::default(); reach.area()],
            window: self.window,
            aovs: self.aovs.as_ref().map(|_| Vec::new()),
            splats: Vec::new(),
            rejected: 0,
        }
    }

    /// Adds a finished pass of `samples_per_pixel` camera samples per pixel:
    /// each pixel's pass value is the chosen estimator over the pass's
    /// samples plus `splat_scale` times its filtered splats, and joins the
    /// running mean and variance over passes.
    ///
    /// For a light tracer that traces one light path per camera sample,
    /// `splat_scale` = (image pixels) / (light paths in the pass), which is
    /// `1 / samples_per_pixel` when the whole image is rendered.
    pub fn add_pass(&mut self, pass: &PassBuffer, samples_per_pixel: u32, splat_scale: f64) {
        self.add_pass_counts(pass, PassCounts::Uniform(samples_per_pixel), splat_scale);
    }

    /// Adds a pass whose pixels took different numbers of samples
    /// (adaptive sampling, [`crate::render::adaptive`]): `counts` per
    /// window pixel, row-major. A pixel's pass value is then the mean of
    /// its own samples (only the unit box filter keeps samples in their
    /// pixel, which the renderer requires); a pixel without samples in the
    /// pass keeps its value and variance.
    pub fn add_pass_per_pixel(&mut self, pass: &PassBuffer, counts: &[u32]) {
        assert!(
            self.filter.is_unit_box(),
            "per-pixel sample counts need the unit box filter"
        );
        self.add_pass_counts(pass, PassCounts::PerPixel(counts), 0.0);
    }

    fn add_pass_counts(&mut self, pass: &PassBuffer, counts: PassCounts<'_>, splat_scale: f64) {
        self.passes += 1;
        let estimator = self.estimator;
        let add =
            |px: &mut PixelStats, count: &mut u64, s: &WeightedSum, splat: [f64; 3], spp: u32| {
                *count += u64::from(s.count);
                if spp == 0 {
                    return;
                }
                let n = f64::from(spp);
                // Weighted Welford: this pass's weight n over the total weight.
                px.weight += n;
                px.passes += 1;
                let weight = n / px.weight;
                let denom = match estimator {
                    Estimator::Weighted => s.f,
                    Estimator::Unbiased => n,
                };
                // One division per pixel, not per channel.
                let inv_denom = if denom.abs() > 1e-300 {
                    1.0 / denom
                } else {
                    0.0
                };
                for (c, splat_c) in splat.into_iter().enumerate() {
                    let v = s.fl[c] * inv_denom + splat_scale * splat_c;
                    // Welford over pass values, weighted by pass size.
                    let delta = v - px.mean[c];
                    px.mean[c] += delta * weight;
                    px.m2[c] += n * delta * (v - px.mean[c]);
                }
            };
        assert_eq!(pass.sums.len(), self.pixels.len(), "a pass of this film");
        let area = self.pixels.len();
        let pixels = self.pixels.iter_mut().zip(&mut self.counts).zip(&pass.sums);
        match counts {
            PassCounts::Uniform(spp) => {
                self.samples += u64::from(spp) * area as u64;
                // Every pixel's weight counts at least 1 per pass.
                let spp = spp.max(1);
                if pass.splats.is_empty() {
                    // No splat buffer: the pass has no splats (camera
                    // integrators); each pixel's splat sums are zero.
                    for ((px, count), s) in pixels {
                        add(px, count, s, [0.0; 3], spp);
                    }
                } else {
                    for (((px, count), s), splat) in pixels.zip(&pass.splats) {
                        add(px, count, s, *splat, spp);
                    }
                }
            }
            PassCounts::PerPixel(counts) => {
                assert_eq!(counts.len(), area, "a count per pixel");
                assert!(pass.splats.is_empty(), "no splats in adaptive passes");
                self.samples += counts.iter().map(|&c| u64::from(c)).sum::<u64>();
                for (((px, count), s), &spp) in pixels.zip(counts) {
                    add(px, count, s, [0.0; 3], spp);
                }
            }
        }
        if let (Some(dst), Some(src)) = (&mut self.aovs, &pass.aovs) {
            for (d, s) in dst.iter_mut().zip(src) {
                d.merge(s);
            }
        }
        self.rejected += pass.rejected;
    }

    /// Camera samples taken over the window so far (all passes).
    pub fn samples(&self) -> u64 {
        self.samples
    }

    /// Passes added so far (K).
    pub fn passes(&self) -> u32 {
        self.passes
    }

    /// Camera samples per pixel so far (taken, including rejected ones;
    /// [`FilmImage::samples`] counts the accepted ones per pixel): Σ of the
    /// pass sizes, or the window's mean rounded once passes are adaptive.
    pub fn samples_per_pixel(&self) -> u64 {
        let area = self.pixels.len().max(1) as u64;
        (self.samples + area / 2) / area
    }

    /// Rejected (NaN/∞/negative) samples and splats so far.
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    /// The image, its per-pixel variance and the AOVs.
    pub fn image(&self) -> FilmImage {
        let rgb = self
            .pixels
            .iter()
            .map(|p| Rgb::new(p.mean[0] as f32, p.mean[1] as f32, p.mean[2] as f32))
            .collect();
        let variance = (self.passes >= 2).then(|| {
            self.pixels
                .iter()
                .map(|p| {
                    // K − 1 ≥ 1: every pixel of a film with two passes has
                    // two (adaptive passes follow a pilot of at least two).
                    let k = f64::from(p.passes.max(2));
                    let total_weight = p.weight.max(1.0);
                    let v = |c: usize| (p.m2[c] / (k - 1.0) / total_weight) as f32;
                    Rgb::new(v(0), v(1), v(2))
                })
                .collect()
        });
        let (mut albedo, mut normal, mut depth) = (None, None, None);
        if let Some(aovs) = &self.aovs {
            let mean = |s: f64, n: u32| {
                if n == 0 {
                    0.0
                } else {
                    (s / f64::from(n)) as f32
                }
            };
            albedo = Some(
                aovs.iter()
                    .map(|a| {
                        Rgb::new(
                            mean(a.albedo[0], a.count),
                            mean(a.albedo[1], a.count),
                            mean(a.albedo[2], a.count),
                        )
                    })
                    .collect(),
            );
            normal = Some(
                aovs.iter()
                    .map(|a| {
                        Vec3::new(
                            mean(a.normal[0], a.count),
                            mean(a.normal[1], a.count),
                            mean(a.normal[2], a.count),
                        )
                        .normalize_or_zero()
                    })
                    .collect(),
            );
            depth = Some(aovs.iter().map(|a| mean(a.depth, a.count)).collect());
        }
        FilmImage {
            width: self.window.width(),
            height: self.window.height(),
            samples: self
                .counts
                .iter()
                .map(|&c| c.min(u64::from(u32::MAX)) as u32)
                .collect(),
            rgb,
            variance,
            albedo,
            normal,
            depth,
        }
    }
}
