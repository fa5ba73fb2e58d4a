//! Adaptive sampling (`adaptive = on`) on a scene with a closed form: an
//! emitting rectangle seen straight on, whose image is an axis-aligned
//! rectangle of the raster, so each pixel's value is the radiance times the
//! fraction of the pixel it covers. Its edge pixels are where a sample
//! either sees the light or not — the Cornell box's light edge in
//! miniature. Checked: the adaptive image is unbiased (within 3σ of the
//! closed form over 64 seeds, with a control that a 2% error is seen), its error at equal
//! samples is far below the uniform image's, it spends the budget, it is
//! the same for any thread count, and what it cannot do unbiased is refused
//! with the key named.

mod render_support;

use glam::Vec2;

use ember::film::FilmImage;
use ember::render::{LoopOptions, ProgressMode, render};
use ember::scene::{Scene, Warnings};
use render_support::{render_file, scratch, write_atomic};

const RADIANCE: [f64; 3] = [3.0, 2.0, 1.0];

const EDGE_SCENE: &str = r#"
[render]
resolution = [48, 40]
spp = 16
sampler = "independent"
seed = 11

[camera]
origin = [0, 0, 5]
target = [0, 0, 0]
fov = 30

[[shape]]
type = "rectangle"
emission = [3, 2, 1]
transform = { scale = [1.037, 0.811, 1], translate = [0.093, -0.071, 0] }
"#;

fn edge_scene() -> std::path::PathBuf {
    let path = scratch("adaptive-edge.toml");
    write_atomic(&path, EDGE_SCENE).unwrap();
    path
}

/// Each pixel's exact value (per channel): the radiance times its covered
/// fraction. The camera looks along −z at the plane z = 0, so world x and
/// y on it are affine in raster x and y; the rectangle's raster edges come
/// from two rays per axis.
fn exact(scene: &Scene) -> Vec<[f64; 3]> {
    let (w, h) = scene.settings.resolution;
    let on_plane = |raster: Vec2| {
        let r = scene.camera.generate_ray(raster, Vec2::ZERO);
        let t = -r.o.z / r.d.z;
        r.at(t)
    };
    let (wf, hf) = (w as f64, h as f64);
    let (left, right) = (
        on_plane(Vec2::new(0.0, 20.0)).x as f64,
        on_plane(Vec2::new(wf as f32, 20.0)).x as f64,
    );
    let (top, bottom) = (
        on_plane(Vec2::new(24.0, 0.0)).y as f64,
        on_plane(Vec2::new(24.0, hf as f32)).y as f64,
    );
    let raster_x = |x: f64| wf * (x - left) / (right - left);
    let raster_y = |y: f64| hf * (y - top) / (bottom - top);
    let (cx, cy, sx, sy) = (0.093, -0.071, 1.037, 0.811);
    let (x0, x1) = sorted(raster_x(cx - sx), raster_x(cx + sx));
    let (y0, y1) = sorted(raster_y(cy - sy), raster_y(cy + sy));
    let overlap =
        |a: f64, b: f64, i: u32| (b.min(f64::from(i) + 1.0) - a.max(f64::from(i))).max(0.0);
    let mut out = Vec::new();
    for py in 0..h {
        for px in 0..w {
            let f = overlap(x0, x1, px) * overlap(y0, y1, py);
            out.push(RADIANCE.map(|l| l * f));
        }
    }
    out
}

fn sorted(a: f64, b: f64) -> (f64, f64) {
    if a < b { (a, b) } else { (b, a) }
}

/// The pixels the light's edge crosses (partly covered).
fn edge_pixels(exact: &[[f64; 3]]) -> Vec<usize> {
    (0..exact.len())
        .filter(|&i| exact[i][0] > 1e-6 && exact[i][0] < RADIANCE[0] - 1e-6)
        .collect()
}

fn mse(img: &FilmImage, exact: &[[f64; 3]]) -> f64 {
    let mut s = 0.0;
    for (v, e) in img.rgb.iter().zip(exact) {
        for c in 0..3 {
            s += (f64::from(v[c]) - e[c]).powi(2);
        }
    }
    s / (3 * exact.len()) as f64
}

#[test]
fn adaptive_image_of_a_light_edge_matches_the_closed_form_within_3_sigma() {
    closed_form_check("independent");
}

/// `qmc` continues each pixel's Sobol' sequence past the pilot: every
/// point is uniform over the pixel, so the image is unbiased too (its
/// variance estimate across passes is conservative, which the 2% control
/// must still see through).
#[test]
fn adaptive_qmc_image_of_a_light_edge_matches_the_closed_form_within_3_sigma() {
    closed_form_check("qmc");
}

/// Renders with this many seeds pooled into one bias statistic.
const SEEDS: u64 = 64;

/// A time limit: the pilot is a quarter of the time, the passes keep the
/// time budget's sizes; each image is still unbiased. How many passes fit
/// depends on the machine's load, and with few passes a pixel's variance
/// estimate has few degrees of freedom (heavier tails than 3σ assumes), so
/// only the pooled statistic is checked.
#[test]
fn adaptive_image_under_a_time_limit_matches_the_closed_form_within_3_sigma() {
    closed_form_check_with(
        "independent",
        &[("time_limit", "0.05"), ("spp", "100000")],
        16,
        false,
    );
}

/// Only a target error: a pilot of two passes, then adaptive passes until
/// the estimate meets it.
#[test]
fn adaptive_render_to_a_target_error_stops_there() {
    // No spp: the render is open-ended.
    let path = scratch("adaptive-edge-open.toml");
    write_atomic(&path, EDGE_SCENE.replace("spp = 16\n", "")).unwrap();
    let overrides = [("adaptive", "on"), ("target_error", "0.002")];
    let (_, film, stats) = render_file(&path, &overrides, None);
    assert_eq!(stats.stop, ember::render::StopReason::TargetError);
    let a = stats.adaptive.expect("adaptive stats");
    assert_eq!(a.pilot_spp, 32, "two passes of 16");
    assert!(a.max_spp > 4 * a.min_spp, "{a:?}");
    assert!(stats.estimated_error.is_some_and(|e| e <= 0.002));
    assert!(film.passes() >= 8);
}

fn closed_form_check(sampler: &str) {
    closed_form_check_with(sampler, &[], SEEDS, true);
}

/// Pools `seeds` renders into one bias statistic; with `per_pixel`, also
/// checks each edge pixel of the first against its own 3σ.
fn closed_form_check_with(sampler: &str, extra: &[(&str, &str)], seeds: u64, per_pixel: bool) {
    let path = edge_scene();
    let render = |seed: u64| {
        let seed = seed.to_string();
        let mut overrides = vec![("adaptive", "on"), ("sampler", sampler), ("seed", &seed)];
        overrides.extend_from_slice(extra);
        render_file(&path, &overrides, None)
    };
    let (scene, film, stats) = render(0);
    let img = film.image();
    let exact = exact(&scene);
    let edge = edge_pixels(&exact);
    assert!(edge.len() > 100, "{} edge pixels", edge.len());
    let a = stats.adaptive.expect("adaptive stats");
    assert!(
        a.max_spp > 4 * a.min_spp,
        "the edge got more samples: {a:?}"
    );
    // The channels are one image scaled (radiance 3, 2, 1): the red one.
    let (mut num, mut control_num, mut den) = (0.0, 0.0, 0.0);
    for seed in 0..seeds {
        let img = render(seed).1.image();
        let var = img.variance.as_ref().expect("a variance estimate");
        for &i in &edge {
            num += f64::from(img.rgb[i].r) - exact[i][0];
            control_num += f64::from(img.rgb[i].r) - 1.02 * exact[i][0];
            den += f64::from(var[i].r);
        }
    }
    let (z, control) = (num / den.sqrt(), control_num / den.sqrt());
    assert!(
        z.abs() < 3.0,
        "z = {z:.2} over {seeds} seeds (control {control:.2})"
    );
    assert!(
        control.abs() > 3.0,
        "a 2% error is not seen (z = {control:.2})"
    );
    // The per-pixel variance estimate predicts each edge pixel's error.
    let var = img.variance.as_ref().unwrap();
    let beyond = edge
        .iter()
        .filter(|&&i| {
            (f64::from(img.rgb[i].r) - exact[i][0]).abs() > 3.0 * f64::from(var[i].r).sqrt()
        })
        .count();
    assert!(
        !per_pixel || beyond * 20 < edge.len(),
        "{beyond} of {} edge pixels beyond 3σ",
        edge.len()
    );
    // Pixels the light covers whole or not at all take exact values.
    for (i, (v, e)) in img.rgb.iter().zip(&exact).enumerate() {
        if !edge.contains(&i) {
            assert!((f64::from(v.r) - e[0]).abs() < 1e-5, "pixel {i}");
        }
    }
}

#[test]
fn adaptive_sampling_spends_the_same_budget_for_a_fraction_of_the_error() {
    let path = edge_scene();
    let (scene, uniform_film, uniform) = render_file(&path, &[], None);
    let (_, adaptive_film, adaptive) = render_file(&path, &[("adaptive", "on")], None);
    let exact = exact(&scene);
    // Stochastic rounding: the budget holds in expectation, here to 1%.
    let ratio = adaptive.samples as f64 / uniform.samples as f64;
    assert!(
        (ratio - 1.0).abs() < 0.01,
        "samples {} vs {}",
        adaptive.samples,
        uniform.samples
    );
    let (mu, ma) = (
        mse(&uniform_film.image(), &exact),
        mse(&adaptive_film.image(), &exact),
    );
    // All the error is on the edge, and the interior has none: the edge's
    // share of the samples grows several-fold.
    assert!(ma < 0.4 * mu, "MSE adaptive {ma:.3e} vs uniform {mu:.3e}");
}

#[test]
fn adaptive_images_do_not_depend_on_the_thread_count() {
    let path = edge_scene();
    // At 256 spp the edge's tiles hold more than 4,096 samples a pass and
    // are cut into strips (`PassPixels::split_heavy`).
    let render = |threads: &str| {
        let overrides = [("adaptive", "on"), ("spp", "256"), ("threads", threads)];
        let (_, film, stats) = render_file(&path, &overrides, None);
        (film.image(), stats)
    };
    let (one, stats) = render("1");
    let (two, _) = render("2");
    assert!(
        stats.adaptive.is_some_and(|a| a.max_spp > 1000),
        "{:?}",
        stats.adaptive
    );
    assert_eq!(one, two);
}

#[test]
fn adaptive_refuses_what_it_cannot_do_unbiased() {
    let path = edge_scene();
    for (key, value, why) in [
        ("sampler", "stratified", "stratified"),
        ("filter", "gaussian", "box filter"),
        ("spp", "2", "three passes"),
        ("integrator", "light", "splats"),
    ] {
        let overrides = vec![
            ("adaptive".to_string(), "on".to_string()),
            (key.to_string(), value.to_string()),
        ];
        let (scene, accel) = ember::render::prepare_scene(&path, &overrides, &mut Warnings::new())
            .unwrap_or_else(|e| panic!("{e}"));
        let integrator = ember::integrator::build(&scene.settings).unwrap();
        let options = LoopOptions {
            progress: ProgressMode::Quiet,
            cancel: None,
        };
        let err = render(&scene, accel.as_ref(), integrator.as_ref(), &options)
            .err()
            .unwrap_or_else(|| panic!("{key} = {value} was accepted"))
            .to_string();
        assert!(
            err.contains("adaptive") && err.contains(why),
            "{key} = {value}: {err}"
        );
    }
}
