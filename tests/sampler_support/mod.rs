//! Helpers shared by the `sampler_*` integration tests: the list of samplers
//! under test and two small goodness-of-fit statistics.
//!
//! The Pearson test here is a stand-in until `stats::chi2` (the public
//! harness, another branch) is merged; it uses the Wilson–Hilferty normal
//! approximation of the chi-square distribution and a conservative
//! threshold instead of a p-value.

#![allow(dead_code)]

use ember::sampler::{Sampler, SamplerKind, SobolLayout, SobolSampler};

/// Every sampler variant, named, for passes of `n` samples.
pub fn samplers(n: u32, seed: u64) -> Vec<(&'static str, Sampler)> {
    let kind = |k| Sampler::new(k, n, seed).expect("n ≥ 1");
    vec![
        ("independent", kind(SamplerKind::Independent)),
        ("stratified", kind(SamplerKind::Stratified)),
        ("lhs", kind(SamplerKind::LatinHypercube)),
        ("qmc", kind(SamplerKind::Qmc)),
        (
            "sobol-pairs",
            Sampler::Sobol(SobolSampler::new(n, seed, SobolLayout::PaddedPairs)),
        ),
        ("halton", kind(SamplerKind::Halton)),
        ("qmc-passes", kind(SamplerKind::QmcPasses)),
    ]
}

/// Pearson's chi-square of 2D points in `[0, 1)²` against the uniform
/// distribution over a `k × k` grid, as a standard normal z-score by the
/// Wilson–Hilferty transformation (`z > 4.5` is p < 4e-6).
pub fn pearson_uniform_2d_z(points: &[[f64; 2]], k: usize) -> f64 {
    let mut counts = vec![0u64; k * k];
    for [x, y] in points {
        let cx = ((x * k as f64) as usize).min(k - 1);
        let cy = ((y * k as f64) as usize).min(k - 1);
        counts[cy * k + cx] += 1;
    }
    let expected = points.len() as f64 / (k * k) as f64;
    let chi2: f64 = counts
        .iter()
        .map(|&c| (c as f64 - expected).powi(2) / expected)
        .sum();
    let dof = (k * k - 1) as f64;
    let a = 2.0 / (9.0 * dof);
    ((chi2 / dof).cbrt() - (1.0 - a)) / a.sqrt()
}

/// Pearson's sample correlation coefficient of two equally long series.
pub fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    sab / (saa * sbb).sqrt()
}
