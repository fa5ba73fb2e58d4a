//! Adaptive sampling: a pilot of uniform passes, then the rest of the
//! sample budget spread over the pixels in proportion to each pixel's
//! predicted standard deviation of one sample.
//!
//! # Why
//!
//! The image's mean squared error is `Σᵢ σᵢ² / nᵢ` over pixels (σᵢ² the
//! variance of one sample of pixel i, summed over channels; nᵢ its
//! samples). For a budget `Σ nᵢ = N` it is smallest at `nᵢ ∝ σᵢ` (Neyman
//! allocation; Cochran, *Sampling Techniques*, 3rd ed., §5.5), where it is
//! `(Σ σᵢ)² / N` against `A · Σ σᵢ² / N` for the same samples spread evenly
//! over A pixels. On the Cornell box three quarters of the squared error
//! sits in the few hundred pixels along the light's edge, where a sample
//! either sees the light or not (`docs/benchmarks.md`, "Adaptive
//! sampling").
//!
//! # Unbiased by construction
//!
//! A count chosen from a pixel's own samples biases its mean (a pixel whose
//! first samples all missed the light would look noiseless and get no
//! more). Here pixel i's count is a function of its *neighbours'* pilot
//! samples only — the predictor reads the noise and the values of the
//! eight pixels around it, not its own ([`predict`]) — and of a hash of
//! (seed, pass, pixel) for the rounding ([`round_count`]). With the
//! box filter of radius ½ a pixel's value is the mean of its own samples,
//! which are independent of its neighbours', so given its count that mean
//! is an unbiased estimate: so is the image. One coupling remains: the
//! allocation's scale (the `c` of `nᵢ = c·qᵢ` that spends the budget,
//! [`allocate`]) is a function of every pixel's predictor, one pixel's
//! samples among A. Its effect is below what the tests resolve:
//! `tests/render_adaptive.rs` pools 64 renders of a closed-form light edge
//! (z = −0.4; a predictor that also reads the pixel's own variance gives
//! z = −4.6 there), and this module's unit test shows that such a
//! predictor biases an edge pixel's mean at z > 10. Under a time limit the
//! number of passes depends on the clock, as it does without adaptive
//! sampling.
//!
//! Every pixel keeps at least the pilot's samples, so a pixel whose
//! neighbourhood the pilot misjudged still converges, just more slowly.
//!
//! # Budgets
//!
//! The allocation gives each pixel a weight: its share of every pass after
//! the pilot, per nominal sample of the pass ([`AdaptivePlan`]). A fixed
//! spp plans for that spp and its pilot is the `adaptive_pilot` fraction of
//! its passes; a time limit's pilot is that fraction of the time, and the
//! plan assumes the pilot is that fraction of the samples too; with only
//! `target_error` the pilot is two passes. The passes then keep the sizes
//! the schedule gives them (the time budget's included, so a time-limited
//! render ends as a uniform one does), and the stop rules see the film as
//! they would without adaptive sampling.

use std::sync::Arc;

use crate::Error;
use crate::film::{FilmImage, Filter, PixelRect};
use crate::render::Settings;
use crate::sampler::SamplerKind;
use crate::sampler::hash::mix64;

/// Fraction of the budget the pilot takes by default.
pub const DEFAULT_PILOT: f64 = 0.25;

/// No pixel takes more than this multiple of the mean spp (it bounds the
/// time of a tile whose predictor is extreme).
pub const MAX_SPP_FACTOR: f64 = 64.0;

/// When the pilot ends ([`Setup::pilot_done`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PilotEnd {
    /// After this many passes (a fixed spp: a fraction of its passes).
    Passes(u32),
    /// After the first pass that ends this many seconds into the render
    /// (a time limit: the fraction of it), and at least two passes.
    Seconds(f64),
}

/// What an adaptive render does, decided before it starts ([`setup`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Setup {
    /// When the pilot ends.
    pub pilot_end: PilotEnd,
    /// The pilot's fraction of the render (`adaptive_pilot`).
    pub pilot_fraction: f64,
    /// The mean spp of the whole render, when fixed.
    pub target_spp: Option<u64>,
}

impl Setup {
    /// Whether the pilot is over after `passes` passes, `elapsed` seconds
    /// into the render.
    pub fn pilot_done(&self, passes: u32, elapsed: f64) -> bool {
        match self.pilot_end {
            PilotEnd::Passes(n) => passes >= n,
            PilotEnd::Seconds(t) => passes >= 2 && elapsed >= t,
        }
    }

    /// The mean spp the allocation plans for after a pilot of `pilot_spp`:
    /// the target when fixed, else what the pilot's fraction implies
    /// (the pilot spp over the fraction; a time-limited render stopped
    /// by its clock spends it in the proportions planned, at whatever
    /// total it reaches).
    pub fn planned_spp(&self, pilot_spp: u64) -> f64 {
        let implied = pilot_spp as f64 / self.pilot_fraction;
        match (self.target_spp, self.time_limited()) {
            (Some(t), false) => t as f64,
            (Some(t), true) => implied.min(t as f64),
            (None, _) => implied,
        }
    }

    fn time_limited(&self) -> bool {
        matches!(self.pilot_end, PilotEnd::Seconds(_))
    }
}

/// The adaptive render `settings` ask for, with passes of `pass_spp`
/// toward `target_spp` (whole passes; `None` = open-ended) and `filter`;
/// `None` when `adaptive` is off. The pilot is the `adaptive_pilot`
/// fraction of the passes (a fixed spp), of the time (`time_limit`), or
/// two passes (only `target_error`). Refuses, naming the key, what it
/// cannot do unbiased: a sampler whose pass is one jointly stratified
/// point set (a pixel taking part of it would not be uniform over the
/// pixel), a filter wider than the unit box (a sample would reach
/// neighbours whose counts it decides), splatting integrators, and a fixed
/// spp of fewer than three passes.
pub fn setup(
    settings: &Settings,
    target_spp: Option<u64>,
    pass_spp: u32,
    filter: &Filter,
    light_paths_per_sample: u32,
) -> Result<Option<Setup>, Error> {
    if !settings.adaptive {
        return Ok(None);
    }
    let refuse = |why: String| {
        Err(Error::Invalid(format!(
            "setting \"adaptive\" = \"on\": {why}"
        )))
    };
    if !matches!(
        settings.sampler,
        SamplerKind::Independent | SamplerKind::Qmc
    ) {
        return refuse(format!(
            "sampler \"{}\" draws each pass as one stratified point set, of which a pixel would take a part; use independent or qmc",
            settings.sampler
        ));
    }
    if !filter.is_unit_box() {
        return refuse("it needs the box filter of radius 0.5 (a wider filter takes samples from the neighbours whose counts they decide)".into());
    }
    if light_paths_per_sample > 0 {
        return refuse(format!(
            "integrator \"{}\" splats light paths over the whole film",
            settings.integrator
        ));
    }
    let fraction = settings.adaptive_pilot;
    let pilot_end = match (settings.time_limit, target_spp) {
        (Some(limit), _) => PilotEnd::Seconds(limit * fraction),
        (None, Some(target)) => {
            let passes = (target / u64::from(pass_spp.max(1))) as u32;
            if passes < 3 {
                return refuse(format!(
                    "it needs at least three passes (a pilot of two, then one); spp {target} with pass_spp {pass_spp} gives {passes}"
                ));
            }
            PilotEnd::Passes(((f64::from(passes) * fraction).round() as u32).clamp(2, passes - 1))
        }
        (None, None) => PilotEnd::Passes(2),
    };
    Ok(Some(Setup {
        pilot_end,
        pilot_fraction: fraction,
        target_spp,
    }))
}

/// The predicted standard deviation of one sample of each pixel of
/// `image` (row-major, `image.width` wide), from the up to eight pixels
/// around it, not itself. By the law of total variance, a sample's
/// variance is the variance *within* the pixel of the expected radiance at
/// the sample's position (edges, texture) plus the mean variance of the
/// path's value at a position (noise). The ring estimates the second by
/// the mean of its pixels' per-sample variances (`Var(pixel value) ×
/// samples`) and the first by the variance of its pixels' values: the
/// radiance's spatial variation over the 3×3 footprint. Both are summed
/// over channels. The second term alone misses edges a small pilot has not
/// resolved: a pixel a light covers a fifth of shows no variance in four
/// samples 41% of the time (0.8⁴), and a straight edge has only two
/// such pixels in each ring. `None` without a variance estimate (fewer
/// than two passes).
pub fn predict(image: &FilmImage) -> Option<Vec<f64>> {
    let variance = image.variance.as_ref()?;
    let clean = |x: f64| if x.is_finite() { x.max(0.0) } else { 0.0 };
    let per_sample: Vec<f64> = variance
        .iter()
        .zip(&image.samples)
        .map(|(v, &n)| clean((f64::from(v.r) + f64::from(v.g) + f64::from(v.b)) * f64::from(n)))
        .collect();
    let values: Vec<[f64; 3]> = image
        .rgb
        .iter()
        .map(|v| [v.r, v.g, v.b].map(|c| if c.is_finite() { f64::from(c) } else { 0.0 }))
        .collect();
    let (w, h) = (image.width, image.height);
    let mut out = vec![0.0; per_sample.len()];
    for y in 0..h {
        for x in 0..w {
            let (mut noise, mut sum, mut sum2, mut n) = (0.0, [0.0; 3], [0.0; 3], 0u32);
            for ny in y.saturating_sub(1)..(y + 2).min(h) {
                for nx in x.saturating_sub(1)..(x + 2).min(w) {
                    if (nx, ny) == (x, y) {
                        continue;
                    }
                    let j = ny * w + nx;
                    noise += per_sample[j];
                    for c in 0..3 {
                        sum[c] += values[j][c];
                        sum2[c] += values[j][c] * values[j][c];
                    }
                    n += 1;
                }
            }
            if n == 0 {
                continue;
            }
            let n = f64::from(n);
            let spatial: f64 = (0..3)
                .map(|c| (sum2[c] / n - (sum[c] / n).powi(2)).max(0.0))
                .sum();
            out[y * w + x] = clean(noise / n + spatial).sqrt();
        }
    }
    Some(out)
}

/// Neyman allocation with bounds: per pixel `nᵢ = clamp(c·qᵢ, floor,
/// ceiling)`, with `c` found by bisection so that the mean of the `nᵢ` is
/// `mean` (`floor ≤ mean ≤ ceiling`). Where every `qᵢ` is zero, or the
/// predictors are not finite, every pixel gets `mean`.
pub fn allocate(q: &[f64], floor: f64, mean: f64, ceiling: f64) -> Vec<f64> {
    let uniform = || vec![mean; q.len()];
    let total_q: f64 = q.iter().sum();
    if q.is_empty() || !(total_q.is_finite() && total_q > 0.0) {
        return uniform();
    }
    let spent = |c: f64| -> f64 {
        q.iter()
            .map(|&qi| (c * qi).clamp(floor, ceiling))
            .sum::<f64>()
            / q.len() as f64
    };
    // spent(c) is non-decreasing in c, `floor` at c = 0; the c of the
    // unclamped allocation is a starting upper bound, doubled until it
    // spends the budget (the floor raises the low pixels, so c shrinks;
    // the ceiling can only make it grow).
    let (mut lo, mut hi) = (0.0, mean * q.len() as f64 / total_q);
    let mut doublings = 0;
    while spent(hi) < mean && doublings < 200 {
        hi *= 2.0;
        doublings += 1;
    }
    // 64 halvings: c to a relative 2⁻⁶⁴ of its bracket, far below what
    // the rounding to whole samples can tell.
    for _ in 0..64 {
        let mid = 0.5 * (lo + hi);
        if spent(mid) < mean {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    q.iter()
        .map(|&qi| (hi * qi).clamp(floor, ceiling))
        .collect()
}

/// `round_count` over `targets`, keyed by `seed` (the tests' form).
#[cfg(test)]
fn round_counts(targets: &[f64], seed: u64) -> Vec<u32> {
    let key = round_key(seed);
    targets
        .iter()
        .enumerate()
        .map(|(i, &t)| round_count(t, key, i))
        .collect()
}

fn round_key(seed: u64) -> u64 {
    mix64(seed ^ 0xada9_71e5_a3b1_e5ed)
}

/// Target `t` rounded up or down at random, up with probability its
/// fractional part, from a hash of (`key`, index `i`): the expected count
/// is the target, and the draw is independent of every sample of the
/// image.
#[inline]
fn round_count(t: f64, key: u64, i: usize) -> u32 {
    let t = t.max(0.0);
    let whole = t.floor();
    let u = (mix64(key ^ mix64(i as u64)) >> 11) as f64 / (1u64 << 53) as f64;
    let n = whole + if u < t - whole { 1.0 } else { 0.0 };
    n.min(f64::from(u32::MAX)) as u32
}

/// Samples of one pixel in one pass: the sampler's index of its first and
/// how many.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PixelSamples {
    /// Sample index of the first.
    pub first: u64,
    /// Number of samples.
    pub count: u32,
}

/// One adaptive pass: every pixel's samples, over the sample region. Four
/// bytes a pixel of its own (the counts); the first indices are the plan's,
/// shared until the pass is committed.
#[derive(Clone, Debug)]
pub struct PassPixels {
    region: PixelRect,
    counts: Vec<u32>,
    first: Arc<Vec<u64>>,
}

impl PassPixels {
    /// Pixel `(x, y)`'s samples (`(x, y)` in the region).
    #[inline]
    pub fn get(&self, x: i64, y: i64) -> PixelSamples {
        let i = (y - self.region.y0) as usize * self.region.width() + (x - self.region.x0) as usize;
        PixelSamples {
            first: self.first[i],
            count: self.counts[i],
        }
    }

    /// Each pixel's count, row-major over the region (the film's window).
    pub fn counts(&self) -> &[u32] {
        &self.counts
    }

    /// Samples of the pass inside `tile`.
    pub fn tile_total(&self, tile: &PixelRect) -> u64 {
        let mut n = 0;
        for y in tile.y0..tile.y1 {
            for x in tile.x0..tile.x1 {
                n += u64::from(self.get(x, y).count);
            }
        }
        n
    }

    /// `tiles` with each one holding more than `max_samples` of this
    /// pass's samples cut into strips of whole rows of about that many
    /// (a row stays whole). An adaptive pass concentrates its samples in
    /// a few tiles — on the Cornell box, those along the light's edge
    /// take up to 21 times a mean tile — and one of them started last
    /// leaves the other threads idle; strips let them share it. The list
    /// depends only on the counts, so the image stays the same for any
    /// thread count.
    pub fn split_heavy(&self, tiles: &[PixelRect], max_samples: u64) -> Vec<PixelRect> {
        let mut out = Vec::with_capacity(tiles.len());
        for tile in tiles {
            if self.tile_total(tile) <= max_samples {
                out.push(*tile);
                continue;
            }
            let mut y0 = tile.y0;
            let mut acc = 0;
            for y in tile.y0..tile.y1 {
                acc += self.tile_total(&PixelRect {
                    y0: y,
                    y1: y + 1,
                    ..*tile
                });
                if acc >= max_samples || y + 1 == tile.y1 {
                    out.push(PixelRect {
                        y0,
                        y1: y + 1,
                        ..*tile
                    });
                    y0 = y + 1;
                    acc = 0;
                }
            }
        }
        out
    }
}

/// The adaptive part of a render: each pixel's share of every pass after
/// the pilot.
#[derive(Clone, Debug)]
pub struct AdaptivePlan {
    region: PixelRect,
    /// Per pixel: its samples per nominal sample of a pass (mean 1 over
    /// the pixels).
    weights: Vec<f64>,
    /// The sampler index of each pixel's next sample (= the samples it has
    /// taken, pilot included); shared with the pass being rendered.
    next: Arc<Vec<u64>>,
    seed: u64,
    /// Adaptive passes added so far.
    done: u64,
}

impl AdaptivePlan {
    /// The plan after a pilot of `pilot_spp` samples per pixel whose image
    /// is `pilot` (over `region`, the film's window = its sample region),
    /// for `planned_spp` samples per pixel on average in all
    /// ([`Setup::planned_spp`]): pixel i's share of the samples after the
    /// pilot is `nᵢ − pilot_spp`, with `nᵢ` from [`allocate`]. `seed`
    /// drives the rounding ([`round_count`]).
    pub fn new(
        pilot: &FilmImage,
        region: PixelRect,
        pilot_spp: u64,
        planned_spp: f64,
        seed: u64,
    ) -> AdaptivePlan {
        let area = region.area();
        debug_assert_eq!(pilot.width * pilot.height, area, "the pilot of this region");
        let floor = pilot_spp as f64;
        let mean = planned_spp.max(floor + 1.0);
        let extra: Vec<f64> = match predict(pilot) {
            Some(q) => allocate(&q, floor, mean, mean * MAX_SPP_FACTOR)
                .iter()
                .map(|&n| n - floor)
                .collect(),
            None => vec![mean - floor; area],
        };
        let mean_extra = extra.iter().sum::<f64>() / area.max(1) as f64;
        let weights = if mean_extra > 0.0 {
            extra.iter().map(|&e| e / mean_extra).collect()
        } else {
            vec![1.0; area]
        };
        AdaptivePlan {
            region,
            weights,
            next: Arc::new(vec![pilot_spp; area]),
            seed,
            done: 0,
        }
    }

    /// The fewest and most samples a pixel has taken (pilot included).
    pub fn spp_range(&self) -> (u64, u64) {
        let min = self.next.iter().copied().min().unwrap_or(0);
        let max = self.next.iter().copied().max().unwrap_or(0);
        (min, max)
    }

    /// The next pass, of `nominal_spp` samples per pixel on average: pixel
    /// i takes `nominal_spp × weightᵢ`, rounded at random per (pass,
    /// pixel) ([`round_count`]), from its next sample index on.
    /// [`AdaptivePlan::commit`] records it once it is in the film.
    pub fn next_pass(&self, nominal_spp: u32) -> PassPixels {
        let key = round_key(mix64(self.seed ^ mix64(self.done)));
        let s = f64::from(nominal_spp);
        let counts: Vec<u32> = self
            .weights
            .iter()
            .enumerate()
            .map(|(i, &w)| round_count(w * s, key, i))
            .collect();
        PassPixels {
            region: self.region,
            counts,
            first: Arc::clone(&self.next),
        }
    }

    /// Records `pass` (from [`AdaptivePlan::next_pass`]) as rendered and
    /// kept: its samples' indices are used. Taking the pass releases its
    /// share of the indices, so they are updated in place.
    pub fn commit(&mut self, pass: PassPixels) {
        let PassPixels { counts, first, .. } = pass;
        drop(first);
        let next = Arc::make_mut(&mut self.next);
        for (n, &c) in next.iter_mut().zip(&counts) {
            *n += u64::from(c);
        }
        self.done += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::color::Rgb;

    fn image(width: usize, height: usize, var: impl Fn(usize) -> f32, n: u32) -> FilmImage {
        let a = width * height;
        FilmImage {
            width,
            height,
            rgb: vec![Rgb::BLACK; a],
            variance: Some((0..a).map(|i| Rgb::new(var(i), 0.0, 0.0)).collect()),
            albedo: None,
            normal: None,
            depth: None,
            samples: vec![n; a],
        }
    }

    #[test]
    fn the_predictor_reads_the_neighbours_not_the_pixel() {
        // One noisy pixel in the middle of a quiet 5×5 image.
        let img = image(5, 5, |i| if i == 12 { 1.0 } else { 0.0 }, 4);
        let q = predict(&img).unwrap();
        assert_eq!(q[12], 0.0, "its own variance is left out");
        // Its eight neighbours each see it among their own neighbours.
        for y in 1..4 {
            for x in 1..4 {
                if (x, y) == (2, 2) {
                    continue;
                }
                // Per-sample variance 1 × 4 samples, over the neighbours
                // inside the image (8 for these inner pixels).
                let expected = (4.0f64 / 8.0).sqrt();
                assert!(
                    (q[y * 5 + x] - expected).abs() < 1e-12,
                    "{x},{y}: {}",
                    q[y * 5 + x]
                );
            }
        }
        assert_eq!(q[0], 0.0, "a corner two pixels away sees nothing");
        // The spatial term: a bright middle pixel is variation for its
        // neighbours' rings, not for its own.
        let mut bright = image(5, 5, |_| 0.0, 4);
        bright.rgb[12] = Rgb::new(8.0, 0.0, 0.0);
        let q = predict(&bright).unwrap();
        assert_eq!(q[12], 0.0, "its own value is left out");
        // Ring of 8 with one value 8: variance 64/8 − (8/8)² = 7.
        assert!((q[7] - 7f64.sqrt()).abs() < 1e-12, "{}", q[7]);
    }

    #[test]
    fn allocation_spends_the_budget_in_proportion_within_bounds() {
        let q = [0.0, 1.0, 2.0, 3.0, 10.0, 0.5];
        let n = allocate(&q, 2.0, 8.0, 20.0);
        let mean = n.iter().sum::<f64>() / n.len() as f64;
        assert!((mean - 8.0).abs() < 1e-9, "mean {mean}");
        assert_eq!(n[0], 2.0, "the floor");
        for &ni in &n {
            assert!((2.0..=20.0).contains(&ni));
        }
        // Unclamped pixels are proportional to q.
        let c = n[2] / q[2];
        assert!((n[3] - c * q[3]).abs() < 1e-9);
        assert!(n[4] <= 20.0 && n[4] > n[3]);
        // Nothing to go on: uniform.
        assert_eq!(allocate(&[0.0; 4], 1.0, 5.0, 50.0), vec![5.0; 4]);
    }

    #[test]
    fn rounding_keeps_the_expected_count() {
        let targets = vec![2.3; 100_000];
        let n = round_counts(&targets, 7);
        let mean = n.iter().map(|&c| f64::from(c)).sum::<f64>() / n.len() as f64;
        // Bernoulli(0.3) mean over 1e5: σ = 0.00145.
        assert!((mean - 2.3).abs() < 5.0 * 0.00145, "mean {mean}");
        assert!(n.iter().all(|&c| c == 2 || c == 3));
        assert_ne!(n, round_counts(&targets, 8), "the seed matters");
    }

    #[test]
    fn passes_continue_each_pixel_and_spend_its_weight() {
        let region = PixelRect {
            x0: 0,
            y0: 0,
            x1: 3,
            y1: 1,
        };
        let mut plan = AdaptivePlan {
            region,
            weights: vec![0.0, 0.5, 2.5],
            next: Arc::new(vec![4; 3]),
            seed: 3,
            done: 0,
        };
        let mut seen = vec![Vec::new(); 3];
        let passes = 2000;
        for _ in 0..passes {
            let pass = plan.next_pass(4);
            for (x, s) in seen.iter_mut().enumerate() {
                let p = pass.get(x as i64, 0);
                s.extend(p.first..p.first + u64::from(p.count));
            }
            plan.commit(pass);
        }
        assert!(seen[0].is_empty(), "weight 0 takes nothing");
        for s in &seen[1..] {
            // Every index once, in order, from the pilot's end.
            assert!(s.iter().copied().eq(4..4 + s.len() as u64));
        }
        // 2 and 10 expected per pass; rounding of 10.0 is exact, of 2.0 too.
        assert_eq!(seen[1].len(), 2 * passes);
        assert_eq!(seen[2].len(), 10 * passes);
        assert_eq!(plan.spp_range(), (4, 4 + 10 * passes as u64));
        // A pass not committed (cut at a time limit) uses no index.
        let uncommitted = plan.next_pass(4);
        assert_eq!(
            uncommitted.get(2, 0).first,
            plan.next_pass(4).get(2, 0).first
        );
    }

    #[test]
    fn heavy_tiles_are_cut_into_strips_that_cover_them() {
        let region = PixelRect {
            x0: 0,
            y0: 0,
            x1: 4,
            y1: 8,
        };
        // Column 0 of the lower half is heavy.
        let counts: Vec<u32> = (0..32)
            .map(|i| if i % 4 == 0 && i >= 16 { 50 } else { 1 })
            .collect();
        let pass = PassPixels {
            region,
            counts,
            first: Arc::new(vec![0; 32]),
        };
        let tiles = region.tiles(4);
        let split = pass.split_heavy(&tiles, 60);
        assert_eq!(split[0], tiles[0], "a light tile stays whole");
        assert!(split.len() > 2, "{split:?}");
        let covered: u64 = split.iter().map(|t| t.area() as u64).sum();
        assert_eq!(covered, 32, "every pixel once");
        for t in &split[1..] {
            assert!(
                pass.tile_total(t) <= 60 + 53,
                "{t:?}: {}",
                pass.tile_total(t)
            );
            assert_eq!((t.x0, t.x1), (0, 4), "whole rows");
        }
    }

    /// Pixels whose sample is 1 with probability p, else 0 (a light's
    /// edge), in a 1-pixel-high strip: a pilot of `pilot` samples, then an
    /// allocation from `predictor` (given the pilot's image), then the
    /// rest. Returns the mean over
    /// `trials` of each pixel's final value.
    fn simulate(
        p: &[f64],
        pilot: u32,
        mean_spp: u32,
        trials: u64,
        predictor: impl Fn(&FilmImage) -> Vec<f64>,
    ) -> Vec<f64> {
        let w = p.len();
        let mut rng = 0x853c_49e6_748f_ea9bu64;
        let mut draw = |p: f64| {
            rng = mix64(rng.wrapping_add(0x9e37_79b9_7f4a_7c15));
            ((rng >> 11) as f64 / (1u64 << 53) as f64) < p
        };
        let mut mean = vec![0.0; w];
        for t in 0..trials {
            let mut sums = vec![0.0; w];
            // The pilot as the film gives it: each pixel's mean and the
            // variance of that mean (the sample variance over `pilot`).
            let mut img = image(w, 1, |_| 0.0, pilot);
            for i in 0..w {
                let hits = (0..pilot).filter(|_| draw(p[i])).count() as f64;
                let m = hits / f64::from(pilot);
                sums[i] = hits;
                let per_sample = m * (1.0 - m) * f64::from(pilot) / f64::from(pilot - 1);
                img.rgb[i] = Rgb::new(m as f32, 0.0, 0.0);
                img.variance.as_mut().unwrap()[i] =
                    Rgb::new((per_sample / f64::from(pilot)) as f32, 0.0, 0.0);
            }
            let q = predictor(&img);
            let targets = allocate(&q, f64::from(pilot), f64::from(mean_spp), 1e9);
            let extra: Vec<f64> = targets.iter().map(|&n| n - f64::from(pilot)).collect();
            let counts = round_counts(&extra, t);
            for i in 0..w {
                let hits = (0..counts[i]).filter(|_| draw(p[i])).count() as f64;
                mean[i] += (sums[i] + hits) / f64::from(pilot + counts[i]);
            }
        }
        mean.iter().map(|m| m / trials as f64).collect()
    }

    #[test]
    fn allocation_from_the_neighbours_is_unbiased_and_from_the_pixel_is_not() {
        // Alternating light-edge pixels (p = 0.1) and light pixels.
        let p: Vec<f64> = (0..64)
            .map(|i| if i % 2 == 0 { 0.1 } else { 0.5 })
            .collect();
        let trials = 4000;
        // The renderer's predictor, and one that reads the pixel itself.
        let ring = |img: &FilmImage| predict(img).unwrap();
        let own = |img: &FilmImage| {
            let var = img.variance.as_ref().unwrap();
            (var.iter().zip(&img.samples))
                .map(|(v, &n)| (f64::from(v.r) * f64::from(n)).sqrt())
                .collect::<Vec<_>>()
        };
        let z = |means: &[f64]| {
            // Mean bias over the p = 0.1 pixels, in units of its standard
            // error (a Bernoulli mean of at least 2 samples per trial
            // has variance ≤ 0.09 / 2).
            let edge: Vec<f64> = means.iter().step_by(2).map(|m| m - 0.1).collect();
            let bias = edge.iter().sum::<f64>() / edge.len() as f64;
            let se = (0.09 / 2.0 / (trials as f64 * edge.len() as f64)).sqrt();
            bias / se
        };
        let z_ring = z(&simulate(&p, 2, 8, trials, ring));
        let z_own = z(&simulate(&p, 2, 8, trials, own));
        assert!(
            z_ring.abs() < 4.0,
            "the neighbours' predictor: z = {z_ring}"
        );
        // Negative control: a pixel whose two pilot samples agree predicts
        // no variance and keeps its (extreme) pilot mean.
        assert!(z_own.abs() > 10.0, "the pixel's own predictor: z = {z_own}");
    }
}
