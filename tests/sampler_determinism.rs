//! Determinism and independence: every value is a pure function of (seed,
//! pixel, sample index, dimension) — the same for any thread count and call
//! order — and values of different pixels, passes and dimensions are
//! uncorrelated.

mod sampler_support;

use ember::sampler::{Sampler, sobol_u32};
use glam::UVec2;
use rayon::prelude::*;
use sampler_support::{correlation, samplers};

const SIDE: u32 = 24;
const SAMPLES: u64 = 8;

/// The bits of every value a fixed layout draws for (pixel, sample):
/// film position, next_1d, next_2d, next_1d, and a next_2d at dimension 37.
fn draw(s: &mut Sampler, pixel: UVec2, index: u64) -> [u32; 8] {
    s.start_pixel_sample(pixel, index);
    let p = s.pixel_2d();
    let a = s.next_1d();
    let b = s.next_2d();
    let c = s.next_1d();
    s.set_dimension(37);
    let e = s.next_2d();
    [p.x, p.y, a, b.x, b.y, c, e.x, e.y].map(f32::to_bits)
}

/// All values of a `SIDE × SIDE` image, indexed `[pixel][sample]`, computed
/// in a pool of `threads` threads with pixels and samples visited in
/// forward or reverse order, one sampler clone per rayon job.
fn image(sampler: &Sampler, threads: usize, reverse: bool) -> Vec<Vec<[u32; 8]>> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool");
    let mut pixels: Vec<u32> = (0..SIDE * SIDE).collect();
    if reverse {
        pixels.reverse();
    }
    let mut out: Vec<(u32, Vec<[u32; 8]>)> = pool.install(|| {
        pixels
            .par_iter()
            .map_init(
                || sampler.clone(),
                |s, &p| {
                    let pixel = UVec2::new(p % SIDE, p / SIDE);
                    let mut values: Vec<(u64, [u32; 8])> = if reverse {
                        (0..SAMPLES).rev().map(|i| (i, draw(s, pixel, i))).collect()
                    } else {
                        (0..SAMPLES).map(|i| (i, draw(s, pixel, i))).collect()
                    };
                    values.sort_by_key(|v| v.0);
                    (p, values.into_iter().map(|v| v.1).collect())
                },
            )
            .collect()
    });
    out.sort_by_key(|v| v.0);
    out.into_iter().map(|v| v.1).collect()
}

#[test]
fn values_do_not_depend_on_threads_or_order() {
    for (name, sampler) in samplers(4, 2024) {
        let serial = image(&sampler, 1, false);
        let parallel = image(&sampler, 2, true);
        assert!(serial == parallel, "{name}: values differ between runs");
    }
}

#[test]
fn same_seed_same_values_other_seed_other_values() {
    for ((name, mut a), ((_, mut b), (_, mut c))) in samplers(16, 5)
        .into_iter()
        .zip(samplers(16, 5).into_iter().zip(samplers(16, 6)))
    {
        let mut differ = 0;
        for i in 0..64 {
            let pixel = UVec2::new(i as u32 % 5, 2);
            let va = draw(&mut a, pixel, i);
            assert_eq!(va, draw(&mut b, pixel, i), "{name}");
            differ += va
                .iter()
                .zip(draw(&mut c, pixel, i))
                .filter(|(x, y)| **x != *y)
                .count();
        }
        assert!(
            differ > 64 * 8 * 9 / 10,
            "{name}: only {differ} values changed"
        );
    }
}

#[test]
fn set_dimension_replays_the_same_values() {
    for (name, mut s) in samplers(8, 11) {
        s.start_pixel_sample(UVec2::new(4, 9), 13);
        let sequential: Vec<u32> = (0..80).map(|_| s.next_1d().to_bits()).collect();
        for d in [79u32, 2, 40, 41, 3, 64] {
            s.set_dimension(d);
            assert_eq!(s.dimension(), d);
            let v = s.next_1d().to_bits();
            assert_eq!(v, sequential[d as usize - 2], "{name}: dimension {d}");
        }
        // Restarting the sample gives the same film position and values.
        let film = s.pixel_2d();
        s.start_pixel_sample(UVec2::new(4, 9), 13);
        assert_eq!(s.pixel_2d(), film);
        assert_eq!(s.next_1d().to_bits(), sequential[0]);
    }
}

#[test]
fn independent_sampler_crosses_stream_blocks_consistently() {
    // Dimensions past 2^16 live in another PCG stream; reaching them by
    // stepping or by jumping gives the same values.
    let (_, mut s) = samplers(4, 3).swap_remove(0);
    s.start_pixel_sample(UVec2::new(1, 1), 5);
    s.set_dimension(65_530);
    let stepped: Vec<u32> = (0..12).map(|_| s.next_1d().to_bits()).collect();
    for (k, &v) in stepped.iter().enumerate() {
        s.set_dimension(65_530 + k as u32);
        assert_eq!(s.next_1d().to_bits(), v, "dimension {}", 65_530 + k);
    }
}

/// A (pixel, sample index, dimension) coordinate.
type Coordinate = (UVec2, u64, u32);
/// A map from one coordinate to its neighbour.
type Neighbour = fn(UVec2, u64, u32) -> Coordinate;

/// Values `(x, y)` at many (pixel, sample, dimension) coordinates, where `y`
/// is drawn at `other(pixel, sample, dimension)`.
fn paired_values(
    s: &mut Sampler,
    other: impl Fn(UVec2, u64, u32) -> Coordinate,
) -> (Vec<f64>, Vec<f64>) {
    let n = u64::from(s.samples_per_pass());
    let (mut xs, mut ys) = (Vec::new(), Vec::new());
    let mut value = |pixel, i, d| {
        s.start_pixel_sample(pixel, i);
        s.set_dimension(d);
        f64::from(s.next_1d())
    };
    for p in 0..1024u32 {
        let pixel = UVec2::new(p % 32, p / 32);
        for i in 0..n {
            for d in [2u32, 5, 30] {
                let (q, j, e) = other(pixel, i, d);
                xs.push(value(pixel, i, d));
                ys.push(value(q, j, e));
            }
        }
    }
    (xs, ys)
}

#[test]
#[cfg_attr(debug_assertions, ignore = "statistical; run with --release")]
fn pixels_passes_and_dimensions_are_decorrelated() {
    // 49 152 pairs each: |r| < 5/√M (a 5σ bound on the sample correlation
    // of independent values).
    let neighbours: [(&str, Neighbour); 4] = [
        ("next pixel", |p, i, d| (p + UVec2::X, i, d)),
        ("pixel below", |p, i, d| (p + UVec2::Y, i, d)),
        ("next pass", |p, i, d| (p, i + 16, d)),
        ("next dimension", |p, i, d| (p, i, d + 1)),
    ];
    for (name, mut s) in samplers(16, 77) {
        for (what, other) in neighbours {
            // `qmc`'s passes are one sequence: sample i + 16 completes the
            // strata of sample i (tests/sampler_uniformity.rs), by design.
            if name == "qmc" && what == "next pass" {
                continue;
            }
            let (x, y) = paired_values(&mut s, other);
            let r = correlation(&x, &y);
            let bound = 5.0 / (x.len() as f64).sqrt();
            assert!(r.abs() < bound, "{name}, {what}: r = {r}");
        }
    }
}

#[test]
fn negative_control_the_correlation_check_rejects_shared_values() {
    // Unscrambled Sobol' gives every pixel the same points: r = 1.
    let x: Vec<f64> = (0..49_152u32)
        .map(|i| f64::from(sobol_u32(i % 16, 2)))
        .collect();
    let r = correlation(&x, &x.clone());
    assert!(r > 5.0 / (x.len() as f64).sqrt());
    // A small leak between neighbours (y = 0.9 u + 0.1 x) is caught too.
    let (_, mut s) = samplers(16, 77).swap_remove(0);
    let (a, b) = paired_values(&mut s, |p, i, d| (p + UVec2::X, i, d));
    let leaky: Vec<f64> = a.iter().zip(&b).map(|(x, y)| 0.9 * y + 0.1 * x).collect();
    assert!(correlation(&a, &leaky) > 5.0 / (a.len() as f64).sqrt());
}
