//! Pixel filters integrate to 1, and the two pixel estimators behave as
//! the bias discussion says: both converge to the same value on a constant
//! image; on a noisy one the weighted estimator has measurably lower
//! variance. Negative control: a mis-normalized unbiased estimator
//! (N·p with p 5% off) is rejected.

mod common;

use glam::Vec2;

use common::Rng;
use ember::color::Rgb;
use ember::film::{Estimator, Film, Filter, FilterKind};
use ember::render::AovSelection;
use ember::stats::RunningStats;

#[test]
fn every_filter_integrates_to_one() {
    for kind in FilterKind::ALL {
        for radius in [None, Some(0.75), Some(3.0)] {
            let f = Filter::new(kind, radius);
            let r = f64::from(f.radius());
            // Midpoint rule on a 2000² grid over the support.
            let n = 2000;
            let h = 2.0 * r / n as f64;
            let mut sum1 = 0.0;
            for i in 0..n {
                sum1 += f.eval_1d((-r + (i as f64 + 0.5) * h) as f32);
            }
            let integral_1d = sum1 * h;
            let mut sum2 = 0.0;
            for j in (0..n).step_by(7) {
                for i in (0..n).step_by(7) {
                    let (x, y) = (-r + (i as f64 + 0.5) * h, -r + (j as f64 + 0.5) * h);
                    sum2 += f.eval(x as f32, y as f32);
                }
            }
            let integral_2d = sum2 * (7.0 * h) * (7.0 * h);
            assert!(
                (integral_1d - 1.0).abs() < 1e-4,
                "{kind:?} r={r}: 1D integral {integral_1d}"
            );
            assert!(
                (integral_2d - 1.0).abs() < 2e-2,
                "{kind:?} r={r}: 2D integral {integral_2d}"
            );
            assert_eq!(f.eval_1d(f.radius()), 0.0, "support is half-open");
        }
    }
}

/// The centre pixel of an 8×8 film after one pass of `spp` samples per
/// pixel with positions uniform in each pixel and radiance `l(u)`,
/// rendered with `estimator` (the unbiased one optionally mis-scaled).
fn centre_pixel(
    kind: FilterKind,
    estimator: Estimator,
    spp: u32,
    seed: u64,
    l: impl Fn(&mut Rng) -> f32,
) -> f64 {
    let filter = Filter::new(kind, None);
    let film = Film::new((8, 8), None, filter, estimator, AovSelection::default());
    let mut rng = Rng::new(seed);
    let region = film.sample_region();
    let mut pass = film.new_pass();
    for tile in region.tiles(4) {
        let mut buffer = film.tile_buffer(tile);
        for y in tile.y0..tile.y1 {
            for x in tile.x0..tile.x1 {
                for _ in 0..spp {
                    let s = Vec2::new(x as f32 + rng.f32(), y as f32 + rng.f32());
                    buffer.add_sample(s, Rgb::gray(l(&mut rng)));
                }
            }
        }
        pass.merge_tile(buffer);
    }
    let mut film = film;
    film.add_pass(&pass, spp, 0.0);
    let img = film.image();
    f64::from(img.rgb[4 * 8 + 4].r)
}

fn replicate(
    kind: FilterKind,
    estimator: Estimator,
    scale: f64,
    l: impl Fn(&mut Rng) -> f32 + Copy,
) -> RunningStats {
    let mut s = RunningStats::new();
    for seed in 0..400 {
        s.push(scale * centre_pixel(kind, estimator, 4, 1000 + seed, l));
    }
    s
}

#[test]
fn both_estimators_converge_to_a_constant_image() {
    for kind in [FilterKind::Tent, FilterKind::Gaussian, FilterKind::Mitchell] {
        let weighted = replicate(kind, Estimator::Weighted, 1.0, |_| 0.7);
        let unbiased = replicate(kind, Estimator::Unbiased, 1.0, |_| 0.7);
        // The weighted estimator is exact on a constant image.
        assert!(
            (weighted.mean() - 0.7).abs() < 1e-6 && weighted.std_dev() < 1e-6,
            "{kind:?}"
        );
        assert!(
            unbiased.agrees_with(0.7, 3.0),
            "{kind:?}: {} ± {}",
            unbiased.mean(),
            unbiased.standard_error()
        );
        // Negative control: p off by 5% shows.
        let wrong = replicate(kind, Estimator::Unbiased, 1.05, |_| 0.7);
        assert!(
            !wrong.agrees_with(0.7, 3.0),
            "{kind:?}: mis-normalized estimator accepted"
        );
    }
}

#[test]
fn weighted_estimator_has_lower_variance_on_a_noisy_image() {
    // L = 0.7 ± uniform noise of half-width 0.5: mean 0.7.
    let noisy = |rng: &mut Rng| 0.7 + (rng.f32() - 0.5);
    for kind in [FilterKind::Tent, FilterKind::Gaussian, FilterKind::Mitchell] {
        let weighted = replicate(kind, Estimator::Weighted, 1.0, noisy);
        let unbiased = replicate(kind, Estimator::Unbiased, 1.0, noisy);
        assert!(
            weighted.agrees_with(0.7, 3.0),
            "{kind:?} weighted {}",
            weighted.mean()
        );
        assert!(
            unbiased.agrees_with(0.7, 3.0),
            "{kind:?} unbiased {}",
            unbiased.mean()
        );
        let ratio = weighted.variance() / unbiased.variance();
        eprintln!("{kind:?}: variance weighted / unbiased = {ratio:.3}");
        // With 400 replicates a variance ratio is known to about ±10%.
        assert!(ratio < 0.8, "{kind:?}: ratio {ratio}");
    }
}

#[test]
fn nan_inf_and_negative_samples_are_rejected_and_counted() {
    let filter = Filter::new(FilterKind::Box, None);
    let mut film = Film::new(
        (2, 1),
        None,
        filter,
        Estimator::Weighted,
        AovSelection::default(),
    );
    let region = film.sample_region();
    let mut buffer = film.tile_buffer(region);
    assert!(buffer.add_sample(Vec2::new(0.5, 0.5), Rgb::gray(1.0)));
    assert!(!buffer.add_sample(Vec2::new(0.5, 0.5), Rgb::new(f32::NAN, 0.0, 0.0)));
    assert!(!buffer.add_sample(Vec2::new(0.5, 0.5), Rgb::new(0.0, f32::INFINITY, 0.0)));
    assert!(!buffer.add_sample(Vec2::new(1.5, 0.5), Rgb::new(0.0, 0.0, -1.0)));
    assert!(!buffer.splat(Vec2::new(1.5, 0.5), Rgb::new(f32::NAN, 0.0, 0.0)));
    assert!(buffer.add_sample(Vec2::new(1.5, 0.5), Rgb::gray(2.0)));
    let mut pass = film.new_pass();
    pass.merge_tile(buffer);
    film.add_pass(&pass, 1, 0.0);
    assert_eq!(film.rejected(), 4);
    let img = film.image();
    assert_eq!(img.rgb, vec![Rgb::gray(1.0), Rgb::gray(2.0)]);
    // Per-pixel counts of accepted samples: 1 of 3 in pixel 0, 1 of 2 in 1.
    assert_eq!(img.samples, vec![1, 1]);
    assert!(img.rgb.iter().all(|c| c.is_finite()));
}

#[test]
fn splats_are_filtered_and_scaled() {
    let filter = Filter::new(FilterKind::Box, None);
    let mut film = Film::new(
        (4, 4),
        None,
        filter,
        Estimator::Weighted,
        AovSelection::default(),
    );
    let mut buffer = film.tile_buffer(film.sample_region());
    buffer.splat(Vec2::new(2.5, 1.5), Rgb::gray(8.0));
    buffer.splat(Vec2::new(2.9, 1.1), Rgb::gray(4.0));
    let mut pass = film.new_pass();
    pass.merge_tile(buffer);
    film.add_pass(&pass, 1, 0.25);
    let img = film.image();
    assert_eq!(img.rgb[4 + 2], Rgb::gray(3.0));
    assert_eq!(img.rgb.iter().filter(|c| !c.is_black()).count(), 1);
}
