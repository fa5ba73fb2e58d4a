//! Region agreement of two renderers of the same scene: mean radiance per
//! block of a coarse image grid, estimated from independent replicate
//! renders, compared by Welch's t per block and channel.
//!
//! Include it with
//! `#[path = "render_support/regions.rs"] mod regions;` and use it as
//!
//! ```text
//! let (scene, accel) = prepare_scene(path, &overrides, &mut Warnings::new())?;
//! let a = replicate(&scene, accel.as_ref(), &path_tracer, GRID, 0..16);
//! let b = replicate(&scene, accel.as_ref(), &LightTracer::default(), GRID, 100..116);
//! assert_eq!(a.rejected + b.rejected, 0);
//! let agreement = compare_regions(&a, &b, 1.0);
//! assert!(agreement.agrees(), "{}", agreement.summary());
//! assert!(!compare_regions(&a, &b, 1.05).agrees()); // the negative control
//! ```
//!
//! (`RegionEstimates::constant` stands for a closed form.) Each replicate
//! is one render of the scene's settings with its own seed: put
//! `spp = pass_spp` in the overrides to make it one pass.
//!
//! # Why replicates, not the film's per-pixel variance
//!
//! The film's variance is per pixel (across passes); a block mean's
//! variance is the sum of the pixel variances only if pixels are
//! uncorrelated, which a light tracer breaks (one light path splats at
//! several pixels, one per vertex). Each replicate here is a whole render
//! with its own seed — independent by the sampler's guarantee — so the
//! spread of a block's mean over R replicates estimates its variance with
//! every covariance included.
//!
//! # The test
//!
//! For block `b` and channel `c`, with replicate means `x̄ₐ, x̄_b`,
//! variances of the mean `vₐ, v_b` (s²/R) and `s` the scale put on B (1
//! for the test; 1.05 for a negative control, which scales B's variance
//! by s² as a brighter light would):
//!
//! - `z = (x̄ₐ − s·x̄_b) / √(vₐ + s²·v_b)`, Welch–Satterthwaite degrees of
//!   freedom, two-sided p from Student's t
//!   (`ember::analysis::student_t`);
//! - the blocks agree when every p ≥ 1 − (1 − α)^(1/m) (Šidák for the m
//!   blocks × channels compared, α = 1% family-wise), and the global Z
//!   per channel — the same statistic for the sum of the block means, its
//!   variance taken from the replicates' sums so that correlated blocks
//!   count as such — is within ±3. Blocks where both renders have zero variance and
//!   equal means (black sky, full shadow) are skipped; zero variance with
//!   different means is a disagreement.
#![allow(dead_code)]

use ember::accel::Accel;
use ember::analysis::student_t::two_sided_tail;
use ember::color::Rgb;
use ember::film::FilmImage;
use ember::integrator::Integrator;
use ember::render::{LoopOptions, ProgressMode, render};
use ember::scene::Scene;
use ember::stats::RunningStats;

/// Family-wise false-alarm rate of the per-block test.
pub const FAMILY_ALPHA: f64 = 0.01;

/// Largest |global Z| per channel that agrees.
pub const GLOBAL_Z_LIMIT: f64 = 3.0;

/// A grid of `columns` × `rows` blocks over the image (the last row and
/// column take the remainder pixels).
#[derive(Clone, Copy, Debug)]
pub struct RegionGrid {
    pub columns: usize,
    pub rows: usize,
}

/// Per-block, per-channel statistics of block means over replicates.
#[derive(Clone, Debug)]
pub struct RegionEstimates {
    pub grid: RegionGrid,
    pub stats: Vec<[RunningStats; 3]>,
    /// Per channel: the sum of the block means of each replicate (for the
    /// global Z, whose variance must include the covariances of blocks:
    /// one light path splats in many blocks).
    pub total: [RunningStats; 3],
    /// Samples and splats rejected (NaN/∞/negative) over all replicates.
    pub rejected: u64,
}

impl RegionEstimates {
    pub fn new(grid: RegionGrid) -> Self {
        Self {
            grid,
            stats: vec![[RunningStats::new(); 3]; grid.columns * grid.rows],
            total: [RunningStats::new(); 3],
            rejected: 0,
        }
    }

    /// A known value in every block (a closed form): two identical
    /// replicates, so its variance is 0.
    pub fn constant(grid: RegionGrid, value: [f64; 3]) -> Self {
        let mut out = Self::new(grid);
        for stats in &mut out.stats {
            for (s, v) in stats.iter_mut().zip(value) {
                s.push(v);
                s.push(v);
            }
        }
        let blocks = out.stats.len() as f64;
        for (t, v) in out.total.iter_mut().zip(value) {
            t.push(blocks * v);
            t.push(blocks * v);
        }
        out
    }

    /// Adds one replicate: the block means of `img`.
    pub fn add_image(&mut self, img: &FilmImage) {
        let mut sum = [0.0; 3];
        for (stats, means) in self.stats.iter_mut().zip(block_means(img, self.grid)) {
            for ((s, m), t) in stats.iter_mut().zip(means).zip(&mut sum) {
                s.push(m);
                *t += m;
            }
        }
        for (t, v) in self.total.iter_mut().zip(sum) {
            t.push(v);
        }
    }

    /// Replicates added.
    pub fn replicates(&self) -> u64 {
        self.stats.first().map_or(0, |s| s[0].count())
    }

    /// Mean over blocks and channels of the block means (the image mean
    /// when blocks are equal).
    pub fn overall_mean(&self) -> f64 {
        let n = (self.stats.len() * 3) as f64;
        self.stats
            .iter()
            .flatten()
            .map(RunningStats::mean)
            .sum::<f64>()
            / n
    }
}

/// Mean of each block of `img`, row-major over the grid.
pub fn block_means(img: &FilmImage, grid: RegionGrid) -> Vec<[f64; 3]> {
    let bw = (img.width / grid.columns).max(1);
    let bh = (img.height / grid.rows).max(1);
    let mut sums = vec![([0.0f64; 3], 0usize); grid.columns * grid.rows];
    for y in 0..img.height {
        let by = (y / bh).min(grid.rows - 1);
        for x in 0..img.width {
            let bx = (x / bw).min(grid.columns - 1);
            let px: Rgb = img.rgb[y * img.width + x];
            let s = &mut sums[by * grid.columns + bx];
            for c in 0..3 {
                s.0[c] += f64::from(px[c]);
            }
            s.1 += 1;
        }
    }
    sums.iter()
        .map(|(s, n)| s.map(|v| v / (*n).max(1) as f64))
        .collect()
}

/// Renders `scene` once per seed in `seeds` (each a replicate; the
/// scene's other settings unchanged) and collects the block means.
pub fn replicate(
    scene: &Scene,
    accel: &dyn Accel,
    integrator: &dyn Integrator,
    grid: RegionGrid,
    seeds: std::ops::Range<u64>,
) -> RegionEstimates {
    let mut scene = scene.clone();
    let mut out = RegionEstimates::new(grid);
    let options = LoopOptions {
        progress: ProgressMode::Quiet,
        cancel: None,
    };
    for seed in seeds {
        scene.settings.seed = seed;
        let (film, stats) = render(&scene, accel, integrator, &options).expect("render");
        out.add_image(&film.image());
        out.rejected += stats.rejected;
    }
    out
}

/// The outcome of comparing A with s·B.
#[derive(Clone, Debug)]
pub struct Agreement {
    /// Per block and channel: z (`None` where skipped).
    pub z: Vec<[Option<f64>; 3]>,
    /// Smallest two-sided p over the compared values.
    pub min_p: f64,
    /// The Šidák threshold on p for the values compared.
    pub p_threshold: f64,
    /// Values compared (blocks × channels not skipped).
    pub compared: usize,
    /// Global Z per channel.
    pub global_z: [f64; 3],
    /// Largest |z| over the compared values.
    pub max_abs_z: f64,
}

impl Agreement {
    /// Whether A and s·B agree (see the module doc).
    pub fn agrees(&self) -> bool {
        self.compared > 0
            && self.min_p >= self.p_threshold
            && self.global_z.iter().all(|z| z.abs() <= GLOBAL_Z_LIMIT)
    }

    /// One line for the test log.
    pub fn summary(&self) -> String {
        format!(
            "{} values, max |z| {:.2}, min p {:.2e} (threshold {:.2e}), global Z {:+.2} {:+.2} {:+.2}",
            self.compared,
            self.max_abs_z,
            self.min_p,
            self.p_threshold,
            self.global_z[0],
            self.global_z[1],
            self.global_z[2]
        )
    }
}

/// Compares A with `scale`·B block by block (see the module doc).
pub fn compare_regions(a: &RegionEstimates, b: &RegionEstimates, scale: f64) -> Agreement {
    assert_eq!(a.stats.len(), b.stats.len(), "same grid");
    assert!(a.replicates() >= 2 && b.replicates() >= 2, "replicates");
    let s2 = scale * scale;
    let mut z = Vec::with_capacity(a.stats.len());
    let (mut min_p, mut compared, mut max_abs_z) = (1.0f64, 0usize, 0.0f64);
    for (sa, sb) in a.stats.iter().zip(&b.stats) {
        let mut zs = [None; 3];
        for c in 0..3 {
            let (ma, mb) = (sa[c].mean(), scale * sb[c].mean());
            let (va, vb) = (sa[c].variance_of_mean(), s2 * sb[c].variance_of_mean());
            let v = va + vb;
            if v <= 0.0 {
                if ma != mb {
                    zs[c] = Some(f64::INFINITY);
                    min_p = 0.0;
                    compared += 1;
                    max_abs_z = f64::INFINITY;
                }
                continue;
            }
            let t = (ma - mb) / v.sqrt();
            let dof = welch_dof(va, sa[c].count(), vb, sb[c].count());
            min_p = min_p.min(two_sided_tail(t, dof));
            max_abs_z = max_abs_z.max(t.abs());
            compared += 1;
            zs[c] = Some(t);
        }
        z.push(zs);
    }
    let global_z = std::array::from_fn(|c| {
        let d = a.total[c].mean() - scale * b.total[c].mean();
        let v = a.total[c].variance_of_mean() + s2 * b.total[c].variance_of_mean();
        if v > 0.0 {
            d / v.sqrt()
        } else if d == 0.0 {
            0.0
        } else {
            f64::INFINITY
        }
    });
    Agreement {
        z,
        min_p,
        p_threshold: 1.0 - (1.0 - FAMILY_ALPHA).powf(1.0 / compared.max(1) as f64),
        compared,
        global_z,
        max_abs_z,
    }
}

/// Welch–Satterthwaite degrees of freedom of `va + vb` (variances of
/// means from `na` and `nb` replicates).
fn welch_dof(va: f64, na: u64, vb: f64, nb: u64) -> f64 {
    let term = |v: f64, n: u64| {
        if n > 1 { v * v / (n - 1) as f64 } else { 0.0 }
    };
    let d = term(va, na) + term(vb, nb);
    if d > 0.0 {
        (va + vb).powi(2) / d
    } else {
        f64::INFINITY
    }
}
