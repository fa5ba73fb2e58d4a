//! The `direct` integrator's four strategies estimate the same image, and
//! differ only in variance (Veach 1997, ch. 9): on Veach's plates
//! (`scenes/mis.toml`) the light, bsdf, balance and power renders agree per
//! image region within 4σ (64 regions × 3 channels × 3 pairs; 4σ keeps the
//! chance of a false alarm below 2%), a render ×1.05
//! is rejected (negative control), and the power heuristic has a lower
//! total variance than light or BSDF sampling alone, and within 25% of the
//! lowest (balance). (See `veach_scene` for the two rare-event cases left
//! out of the agreement test.) Also: `direct` and
//! `path` with max_depth 2 agree (the same estimand; the same random
//! numbers give the same image), `path` with max_depth 1 is the emission
//! the camera sees, `path`'s four strategies agree on the Cornell box, and
//! a NaN sample is rejected and counted.

mod integrator_support;

use ember::color::Rgb;
use ember::film::FilmImage;
use ember::geometry::Ray;
use ember::integrator::{Integrator, LiSample, PathTracer, RayKind, TraceContext};
use integrator_support::{Estimate, crate_path, render_file, total_variance, write_scene};

/// Image blocks: `cols` × `rows` rectangles.
fn regions(img: &FilmImage, cols: usize, rows: usize) -> Vec<Estimate> {
    let mut out = Vec::new();
    for r in 0..rows {
        for c in 0..cols {
            let (x0, x1) = (c * img.width / cols, (c + 1) * img.width / cols);
            let (y0, y1) = (r * img.height / rows, (r + 1) * img.height / rows);
            out.push(Estimate::of(img, |x, y| {
                (x0..x1).contains(&x) && (y0..y1).contains(&y)
            }));
        }
    }
    out
}

/// The largest |z| between two renders over the regions (skipping the
/// black ones).
fn worst_z(a: &[Estimate], b: &[Estimate]) -> f64 {
    a.iter()
        .zip(b)
        .filter(|(a, _)| a.mean.iter().any(|m| *m > 1e-6))
        .flat_map(|(a, b)| a.z_vs(b))
        .fold(0.0, |m, z| m.max(z.abs()))
}

/// `scenes/mis.toml` without its dim constant sky — Veach's scene as he
/// lit it — and, unless `small_lights`, without the two smallest lights.
///
/// Both cuts avoid rare-event estimators that no per-region test can
/// judge at a few seconds' cost: the sky reflected by the sharp plates
/// makes light sampling one (cosine-sampled sky directions almost never
/// fall in a 10⁴-exponent lobe, and then with a huge weight), and the
/// lights of radius 0.01 and 0.046 make BSDF sampling one on the broad
/// plates (a BSDF ray hits them with probability ~10⁻⁴–10⁻⁵: about one hit
/// per region at 64 spp). Such estimators are unbiased, but 64 spp
/// underestimate both their mean and their variance, which is the very
/// point of Veach's figure.
fn veach_scene(small_lights: bool) -> std::path::PathBuf {
    let text = std::fs::read_to_string(crate_path("scenes/mis.toml")).unwrap();
    let sky = "[[light]]\ntype = \"constant\"\nradiance = 0.01\n";
    assert!(text.contains(sky), "mis.toml changed: update the test");
    let text = text.replace(sky, "");
    let blocks: Vec<&str> = text.split("[[shape]]").collect();
    let kept: Vec<&str> = blocks
        .iter()
        .copied()
        .filter(|b| small_lights || !(b.contains("r=0.01\"") || b.contains("r=0.0464\"")))
        .collect();
    assert_eq!(kept.len(), if small_lights { 9 } else { 7 });
    let name = if small_lights {
        "veach4.toml"
    } else {
        "veach2.toml"
    };
    write_scene(name, &kept.join("[[shape]]"))
}

fn render_mis(small_lights: bool, overrides: &[(&str, &str)]) -> FilmImage {
    let mut all = vec![
        ("resolution", "96x64"),
        ("spp", "64"),
        ("pass_spp", "4"),
        ("sampler", "independent"),
        ("integrator", "direct"),
    ];
    all.extend_from_slice(overrides);
    let (_, film, stats) = render_file(&veach_scene(small_lights), &all, None);
    assert_eq!(stats.rejected, 0);
    film.image()
}

const STRATEGIES: [&str; 4] = ["light", "bsdf", "balance", "power"];

fn render_strategies(small_lights: bool) -> Vec<FilmImage> {
    STRATEGIES
        .iter()
        .enumerate()
        .map(|(i, s)| {
            render_mis(
                small_lights,
                &[("strategy", s), ("seed", &(i + 1).to_string())],
            )
        })
        .collect()
}

#[test]
fn direct_strategies_agree_per_region_and_power_has_low_variance() {
    let all_lights = render_strategies(true);
    let blocks: Vec<Vec<Estimate>> = all_lights.iter().map(|img| regions(img, 8, 8)).collect();
    let power = &blocks[3];
    for i in [0, 2] {
        let z = worst_z(&blocks[i], power);
        eprintln!(
            "four lights, {} vs power: largest |z| over 64 regions × 3 channels = {z:.2}",
            STRATEGIES[i]
        );
        assert!(z < 4.0, "{} disagrees with power: |z| = {z}", STRATEGIES[i]);
    }
    // Total variance over the pixels where the camera sees no emitter:
    // the sub-pixel lights seen directly are the same estimand for every
    // strategy, but their variance estimate swings by orders of magnitude
    // between seeds and would decide the comparison.
    let (_, seen, _) = render_file(
        &veach_scene(true),
        &[("resolution", "96x64"), ("spp", "256"), ("max_depth", "1")],
        Some(&EmissionOnly),
    );
    let seen = seen.image();
    let unlit = |img: &FilmImage| -> f64 {
        let var = img.variance.as_ref().unwrap();
        (0..var.len())
            .filter(|&i| seen.rgb[i].is_black())
            .map(|i| f64::from(var[i].r + var[i].g + var[i].b))
            .sum()
    };
    let variances: Vec<f64> = all_lights.iter().map(unlit).collect();
    for ((s, v), img) in STRATEGIES.iter().zip(&variances).zip(&all_lights) {
        eprintln!(
            "four lights, strategy {s}: total variance {v:.4e} off the emitters ({:.4e} with them)",
            total_variance(img)
        );
    }
    // MIS beats both single strategies; power is within 25% of the lowest
    // (balance measured 17–20% lower here: the total is dominated by the
    // high-variance pixels, where the balance heuristic is near-optimal;
    // the power heuristic's gain is in low-variance regions).
    let lowest = variances.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(variances[3] < variances[0] && variances[3] < variances[1]);
    assert!(
        variances[3] <= 1.25 * lowest,
        "power {} vs lowest {lowest}",
        variances[3]
    );
    // Every strategy, BSDF sampling included, on the two larger lights.
    let two_lights = render_strategies(false);
    let blocks: Vec<Vec<Estimate>> = two_lights.iter().map(|img| regions(img, 8, 8)).collect();
    for i in 0..3 {
        let z = worst_z(&blocks[i], &blocks[3]);
        eprintln!(
            "two lights, {} vs power: largest |z| = {z:.2}",
            STRATEGIES[i]
        );
        assert!(z < 4.0, "{} disagrees with power: |z| = {z}", STRATEGIES[i]);
    }
    let variances: Vec<f64> = two_lights.iter().map(total_variance).collect();
    for (s, v) in STRATEGIES.iter().zip(&variances) {
        eprintln!("two lights, strategy {s}: total variance {v:.4e}");
    }
    let lowest = variances.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(variances[3] < variances[0] && variances[3] < variances[1]);
    assert!(variances[3] <= 1.25 * lowest);
    // Negative control: BSDF sampling ×1.05 against power.
    let wrong: Vec<Estimate> = blocks[1].iter().map(|e| e.scaled(1.05)).collect();
    let z = worst_z(&wrong, &blocks[3]);
    eprintln!("bsdf ×1.05 vs power: largest |z| = {z:.2}");
    assert!(z > 4.0, "negative control passed: {z}");
}

#[test]
fn counts_of_light_and_bsdf_samples_keep_the_estimate() {
    let reference = regions(&render_mis(false, &[("seed", "21")]), 4, 4);
    for (n_l, n_b) in [("3", "1"), ("1", "4"), ("0", "2"), ("2", "0")] {
        let img = render_mis(
            false,
            &[
                ("light_samples", n_l),
                ("bsdf_samples", n_b),
                ("spp", "32"),
                ("seed", "22"),
            ],
        );
        let z = worst_z(&regions(&img, 4, 4), &reference);
        eprintln!("power with n_l = {n_l}, n_b = {n_b}: largest |z| = {z:.2}");
        assert!(z < 4.0, "n_l = {n_l}, n_b = {n_b}: |z| = {z}");
    }
}

fn render_cornell(overrides: &[(&str, &str)]) -> FilmImage {
    let mut all = vec![
        ("resolution", "32x32"),
        ("spp", "64"),
        ("pass_spp", "4"),
        ("sampler", "independent"),
    ];
    all.extend_from_slice(overrides);
    let (_, film, stats) = render_file(&crate_path("scenes/cornell.toml"), &all, None);
    assert_eq!(stats.rejected, 0);
    film.image()
}

#[test]
fn path_with_two_segments_is_direct_lighting() {
    for strategy in ["power", "light", "bsdf"] {
        let s = [("strategy", strategy), ("max_depth", "2")];
        let direct = render_cornell(&[s[0], s[1], ("integrator", "direct"), ("seed", "1")]);
        let path = render_cornell(&[s[0], s[1], ("integrator", "path"), ("seed", "2")]);
        let z = worst_z(&regions(&direct, 4, 4), &regions(&path, 4, 4));
        eprintln!("{strategy}: direct vs path (max_depth 2), largest |z| = {z:.2}");
        assert!(z < 4.0, "{strategy}: |z| = {z}");
        // Same seed: both draw the same numbers at the first vertex.
        let same = render_cornell(&[s[0], s[1], ("integrator", "path"), ("seed", "1")]);
        assert_eq!(same.rgb, direct.rgb, "{strategy}");
    }
    // Negative control: path with indirect light is brighter.
    let direct = regions(&render_cornell(&[("integrator", "direct")]), 4, 4);
    let full = regions(
        &render_cornell(&[("integrator", "path"), ("seed", "3")]),
        4,
        4,
    );
    let z = worst_z(&direct, &full);
    eprintln!("direct vs path (max_depth 8): largest |z| = {z:.2}");
    assert!(z > 4.0);
}

#[test]
fn path_strategies_agree_on_the_cornell_box() {
    let images: Vec<FilmImage> = STRATEGIES
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let seed = (40 + i).to_string();
            render_cornell(&[("integrator", "path"), ("strategy", s), ("seed", &seed)])
        })
        .collect();
    let blocks: Vec<Vec<Estimate>> = images.iter().map(|img| regions(img, 4, 4)).collect();
    for i in 0..3 {
        let z = worst_z(&blocks[i], &blocks[3]);
        eprintln!(
            "path {} vs power: largest |z| = {z:.2}, total variance {:.4e} (power {:.4e})",
            STRATEGIES[i],
            total_variance(&images[i]),
            total_variance(&images[3])
        );
        assert!(
            z < 4.0,
            "path {} disagrees with power: |z| = {z}",
            STRATEGIES[i]
        );
    }
}

/// What the camera sees directly: emission or the environment.
struct EmissionOnly;

impl Integrator for EmissionOnly {
    fn name(&self) -> &'static str {
        "emission-test"
    }

    fn li(&self, ray: &Ray, cx: &mut TraceContext<'_>) -> LiSample {
        let l = match cx.intersect(ray, RayKind::Camera) {
            Some(it) => cx.scene.le(&it),
            None => cx.scene.environment_radiance(ray.d),
        };
        LiSample {
            l,
            ..LiSample::default()
        }
    }
}

#[test]
fn path_with_one_segment_is_the_emission_seen() {
    for scene in ["scenes/cornell.toml", "scenes/mis.toml"] {
        let over = [
            ("resolution", "32x24"),
            ("spp", "16"),
            ("max_depth", "1"),
            ("integrator", "path"),
        ];
        let (_, path, _) = render_file(&crate_path(scene), &over, None);
        let (_, emitted, _) = render_file(&crate_path(scene), &over, Some(&EmissionOnly));
        let (path, emitted) = (path.image(), emitted.image());
        assert_eq!(path.rgb, emitted.rgb, "{scene}");
        assert!(path.rgb.iter().any(|c| c.max_channel() > 0.0), "{scene}");
    }
}

/// The path tracer, with a NaN in every sample of the pixels x < 2.
struct Poisoned;

impl Integrator for Poisoned {
    fn name(&self) -> &'static str {
        "poisoned-test"
    }

    fn li(&self, ray: &Ray, cx: &mut TraceContext<'_>) -> LiSample {
        let mut s = PathTracer.li(ray, cx);
        if cx.pixel.x < 2 {
            s.l *= Rgb::new(1.0, f32::NAN, 1.0);
        } else if cx.pixel.x == 2 {
            s.l += Rgb::gray(f32::INFINITY);
        }
        s
    }
}

#[test]
fn non_finite_samples_are_rejected_and_counted() {
    let over = [("resolution", "16x8"), ("spp", "8"), ("pass_spp", "2")];
    let path = crate_path("scenes/cornell.toml");
    let (_, _, clean) = render_file(&path, &over, None);
    assert_eq!(clean.rejected, 0);
    let (_, film, stats) = render_file(&path, &over, Some(&Poisoned));
    // Three columns of 8 pixels, 8 samples each.
    assert_eq!(stats.rejected, 3 * 8 * 8);
    let img = film.image();
    assert!(img.rgb.iter().all(|c| c.is_finite()));
}
