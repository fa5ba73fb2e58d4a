//! Sampler values: in `[0, 1)`, uniform in every dimension and pair, and
//! stratified within a pass exactly as each sampler promises — with negative
//! controls showing that each check rejects a broken sampler.

mod sampler_support;

use ember::sampler::hash::{mix64, owen_scramble, unit_f32};
use ember::sampler::{FIRST_FREE_DIMENSION, ONE_MINUS_EPSILON, Sampler, sobol_u32};
use ember::stats::ks::ks_uniform;
use glam::UVec2;
use sampler_support::{pearson_uniform_2d_z, samplers};

/// Per-test significance: a family error of ~1% over the ~100 KS tests of
/// this file (Šidák).
const KS_P_MIN: f64 = 1e-4;

#[test]
fn values_lie_in_the_unit_interval() {
    let pixels = [
        UVec2::ZERO,
        UVec2::new(7, 3),
        UVec2::new(u32::MAX, u32::MAX),
    ];
    let indices = [0u64, 1, 17, 1 << 40, u64::MAX - 1, u64::MAX];
    for n in [1u32, 2, 3, 7, 16, 64, 1000] {
        for (name, mut s) in samplers(n, 0xdead_beef) {
            for &p in &pixels {
                for &i in &indices {
                    s.start_pixel_sample(p, i);
                    let mut values = vec![s.pixel_2d().x, s.pixel_2d().y];
                    for _ in 0..20 {
                        values.push(s.next_1d());
                        let u = s.next_2d();
                        values.extend([u.x, u.y]);
                    }
                    for d in [31, 32, 33, 65_535, 65_536, u32::MAX - 2] {
                        s.set_dimension(d);
                        let u = s.next_2d();
                        values.extend([u.x, u.y, s.next_1d()]);
                    }
                    for v in values {
                        assert!(
                            (0.0..=ONE_MINUS_EPSILON).contains(&v),
                            "{name}, n = {n}, pixel {p}, index {i}: {v}"
                        );
                    }
                }
            }
        }
    }
}

/// Dimension-by-dimension values of `passes` passes of 256 pixels: the film
/// position, then `next_1d`, `next_2d`, `next_1d`, and a `next_2d` at
/// dimension 40 (past the 32 base dimensions of `qmc`).
fn dimension_values(s: &mut Sampler, passes: u64) -> Vec<Vec<f64>> {
    let n = u64::from(s.samples_per_pass());
    let mut dims = vec![Vec::new(); 8];
    for pixel in 0..256u32 {
        for i in 0..passes * n {
            s.start_pixel_sample(UVec2::new(pixel % 16, pixel / 16), i);
            let p = s.pixel_2d();
            let a = s.next_1d();
            let b = s.next_2d();
            let c = s.next_1d();
            s.set_dimension(40);
            let e = s.next_2d();
            for (d, v) in [p.x, p.y, a, b.x, b.y, c, e.x, e.y].into_iter().enumerate() {
                dims[d].push(f64::from(v));
            }
        }
    }
    dims
}

#[test]
#[cfg_attr(debug_assertions, ignore = "statistical; run with --release")]
fn every_dimension_is_uniform() {
    // KS per dimension over 16 384 values (stratified passes pooled across
    // independent pixels: conservative, never anti-conservative), for N = 16
    // (square, power of two) and N = 12 (neither).
    for n in [16u32, 12] {
        let passes = if n == 16 { 4 } else { 5 };
        for (name, mut s) in samplers(n, 42) {
            for (d, values) in dimension_values(&mut s, passes).iter().enumerate() {
                let ks = ks_uniform(values);
                assert!(ks.p_value > KS_P_MIN, "{name}, n = {n}, value {d}: {ks:?}");
            }
        }
    }
}

#[test]
fn negative_control_the_uniformity_check_rejects_broken_samplers() {
    let (_, mut independent) = samplers(16, 42).swap_remove(0);
    let values = dimension_values(&mut independent, 4);
    assert!(ks_uniform(&values[2]).p_value > KS_P_MIN);
    // Skewed values (u^1.1, a pdf off by up to 10%).
    let skewed: Vec<f64> = values[2].iter().map(|u| u.powf(1.1)).collect();
    assert!(ks_uniform(&skewed).p_value < KS_P_MIN);
    // Strata without jitter (all samples at stratum centres).
    let centres: Vec<f64> = values[2]
        .iter()
        .map(|u| ((u * 16.0).floor() + 0.5) / 16.0)
        .collect();
    assert!(ks_uniform(&centres).p_value < KS_P_MIN);
    // Sobol' without its scramble: every pixel gets the same 16 points.
    let unscrambled: Vec<f64> = (0..16_384u32)
        .map(|i| f64::from(unit_f32(sobol_u32(i % 16, 3))))
        .collect();
    assert!(ks_uniform(&unscrambled).p_value < KS_P_MIN);
}

#[test]
#[cfg_attr(debug_assertions, ignore = "statistical; run with --release")]
fn pairs_are_uniform_in_2d() {
    // Pearson over an 8 × 8 grid, for the pairs a sampler draws jointly
    // (film position, a next_2d) and for pairs across draws (decorrelation).
    for (name, mut s) in samplers(16, 7) {
        let dims = dimension_values(&mut s, 4);
        for (a, b) in [(0, 1), (3, 4), (6, 7), (2, 5), (0, 3), (4, 6), (1, 2)] {
            let points: Vec<[f64; 2]> = dims[a]
                .iter()
                .zip(&dims[b])
                .map(|(&x, &y)| [x, y])
                .collect();
            let z = pearson_uniform_2d_z(&points, 8);
            assert!(z < 4.5, "{name}: values {a} and {b}, z = {z}");
        }
    }
}

#[test]
fn negative_control_the_2d_check_rejects_correlated_pairs() {
    let (_, mut independent) = samplers(16, 7).swap_remove(0);
    let dims = dimension_values(&mut independent, 4);
    let good: Vec<[f64; 2]> = dims[3]
        .iter()
        .zip(&dims[4])
        .map(|(&x, &y)| [x, y])
        .collect();
    assert!(pearson_uniform_2d_z(&good, 8) < 4.5);
    // Both coordinates from one dimension, and a mild dependence.
    let same: Vec<[f64; 2]> = dims[3].iter().map(|&x| [x, x]).collect();
    assert!(pearson_uniform_2d_z(&same, 8) > 4.5);
    let mixed: Vec<[f64; 2]> = good.iter().map(|&[x, y]| [x, 0.8 * y + 0.2 * x]).collect();
    assert!(pearson_uniform_2d_z(&mixed, 8) > 4.5);
}

/// The values of dimension `d` of the `n` samples of pass `pass` of a pixel,
/// drawn by `next_1d` (or as one coordinate of `next_2d` when `pair`).
fn pass_values(s: &mut Sampler, pass: u64, d: u32, pair: Option<usize>) -> Vec<f32> {
    let n = u64::from(s.samples_per_pass());
    values(s, pass * n..(pass + 1) * n, d, pair)
}

/// The values of dimension `d` of the samples `indices` of a pixel.
fn values(s: &mut Sampler, indices: std::ops::Range<u64>, d: u32, pair: Option<usize>) -> Vec<f32> {
    indices
        .map(|i| {
            s.start_pixel_sample(UVec2::new(3, 5), i);
            s.set_dimension(d);
            match pair {
                None => s.next_1d(),
                Some(c) => s.next_2d()[c],
            }
        })
        .collect()
}

/// Whether each of `cells` equal intervals holds exactly one of `values`.
fn one_per_interval(values: &[f32], cells: u32) -> bool {
    let mut seen = vec![false; cells as usize];
    values.len() == cells as usize
        && values.iter().all(|&v| {
            let c = ((f64::from(v) * f64::from(cells)) as usize).min(cells as usize - 1);
            !std::mem::replace(&mut seen[c], true)
        })
}

/// Whether every elementary box `2^-kx × 2^-(m−kx)` holds exactly one of the
/// `2^m` points: a (0, m, 2)-net.
fn is_zero_net(x: &[f32], y: &[f32], m: u32) -> bool {
    (0..=m).all(|kx| {
        let mut seen = std::collections::HashSet::new();
        x.iter().zip(y).all(|(&a, &b)| {
            let cx = (f64::from(a) * f64::from(1u32 << kx)) as u32;
            let cy = (f64::from(b) * f64::from(1u32 << (m - kx))) as u32;
            seen.insert((cx, cy))
        })
    })
}

#[test]
fn strata_are_filled_exactly_once_per_pass() {
    let all = |n| samplers(n, 99);
    for pass in [0, 1, 7] {
        // Stratified: N 1D strata; nx × ny 2D cells (N = 12: 4 × 3).
        for n in [16u32, 12, 7] {
            let mut s = all(n).swap_remove(1).1;
            let (nx, ny) = match &s {
                Sampler::Stratified(st) => st.strata_2d(),
                _ => unreachable!(),
            };
            for d in [FIRST_FREE_DIMENSION, 9] {
                assert!(one_per_interval(&pass_values(&mut s, pass, d, None), n));
                let x = pass_values(&mut s, pass, d, Some(0));
                let y = pass_values(&mut s, pass, d, Some(1));
                let cells: Vec<f32> = x
                    .iter()
                    .zip(&y)
                    .map(|(&a, &b)| {
                        let (cx, cy) = ((a * nx as f32) as u32, (b * ny as f32) as u32);
                        ((cy * nx + cx) as f32 + 0.5) / n as f32
                    })
                    .collect();
                assert!(one_per_interval(&cells, n), "stratified 2D, n = {n}");
            }
        }
        // Latin hypercube: N strata in every dimension.
        for n in [16u32, 12, 7] {
            let mut s = all(n).swap_remove(2).1;
            for d in [2, 3, 40] {
                assert!(one_per_interval(&pass_values(&mut s, pass, d, None), n));
            }
        }
        // Sobol' (N = 2^m): every dimension 1D-stratified into N intervals;
        // the jointly drawn pairs of the padded layout and the first pair of
        // the global layout are (0, m, 2)-nets.
        for m in [4u32, 6] {
            let n = 1 << m;
            let mut qmc = all(n).swap_remove(3).1;
            let mut pairs = all(n).swap_remove(4).1;
            for d in [2, 3, 17, 31, 40] {
                assert!(one_per_interval(&pass_values(&mut qmc, pass, d, None), n));
                let x = pass_values(&mut pairs, pass, d, Some(0));
                let y = pass_values(&mut pairs, pass, d, Some(1));
                assert!(is_zero_net(&x, &y, m), "padded pair at {d}");
            }
            let x = pass_values(&mut qmc, pass, 0, Some(0));
            let y = pass_values(&mut qmc, pass, 0, Some(1));
            assert!(is_zero_net(&x, &y, m));
        }
        // Halton: 16 points stratify base 2 into 16, 9 points base 3 into 9.
        let mut h16 = all(16).swap_remove(5).1;
        assert!(one_per_interval(&pass_values(&mut h16, pass, 0, None), 16));
        let mut h9 = all(9).swap_remove(5).1;
        assert!(one_per_interval(&pass_values(&mut h9, pass, 1, None), 9));
    }
}

/// The sampler named `name` of the support module's list.
fn sampler_named(name: &str, n: u32, seed: u64) -> Sampler {
    samplers(n, seed)
        .into_iter()
        .find(|(k, _)| *k == name)
        .map(|(_, s)| s)
        .unwrap_or_else(|| panic!("no sampler {name}"))
}

#[test]
fn qmc_passes_together_are_one_net() {
    // 16 passes of 4 samples: the 64 samples of a pixel stratify every
    // dimension (padding blocks included) into 64 intervals and the film
    // position is a (0, 6, 2)-net, as one 64-point pass would; so are the
    // first 32 (8 passes) into 32.
    for (count, m) in [(64u64, 6u32), (32, 5)] {
        let mut qmc = sampler_named("qmc", 4, 99);
        for d in [2, 3, 17, 31, 40, 70] {
            let v = values(&mut qmc, 0..count, d, None);
            assert!(one_per_interval(&v, count as u32), "qmc dimension {d}");
        }
        let x = values(&mut qmc, 0..count, 0, Some(0));
        let y = values(&mut qmc, 0..count, 0, Some(1));
        assert!(is_zero_net(&x, &y, m));
    }
    // Negative control: `qmc-passes` (independent passes) does not.
    let mut replicates = sampler_named("qmc-passes", 4, 99);
    let broken = [2, 3, 17, 31, 40, 70]
        .iter()
        .filter(|&&d| !one_per_interval(&values(&mut replicates, 0..64, d, None), 64))
        .count();
    assert_eq!(broken, 6, "independent passes stratified across passes");
}

#[test]
fn negative_control_the_strata_checks_reject_broken_permutations() {
    // Strata chosen by `hash % n` instead of a permutation collide.
    let n = 16u32;
    let broken: Vec<f32> = (0..n)
        .map(|j| ((mix64(u64::from(j)) % u64::from(n)) as f32 + 0.5) / n as f32)
        .collect();
    assert!(!one_per_interval(&broken, n));
    // A per-point random xor instead of a nested scramble destroys the net.
    let x: Vec<f32> = (0..n)
        .map(|j| unit_f32(sobol_u32(j, 0) ^ mix64(u64::from(j)) as u32))
        .collect();
    let y: Vec<f32> = (0..n).map(|j| unit_f32(sobol_u32(j, 1))).collect();
    assert!(!is_zero_net(&x, &y, 4));
    // The nested scramble keeps it.
    let x: Vec<f32> = (0..n)
        .map(|j| unit_f32(owen_scramble(sobol_u32(j, 0), 5)))
        .collect();
    let y: Vec<f32> = (0..n)
        .map(|j| unit_f32(owen_scramble(sobol_u32(j, 1), 6)))
        .collect();
    assert!(is_zero_net(&x, &y, 4));
}
