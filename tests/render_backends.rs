//! Embree and the built-in BVH render the same image: the same scene, seed
//! and spp with `accel=embree` and `accel=bvh` give pixels that are
//! bit-identical wherever the two backends report the same hits (one Rust
//! routine computes every hit attribute, DESIGN.md), and elsewhere (a path
//! that met a shared edge, where Embree's test is not watertight) differ
//! within the per-pixel statistical bound: the count of values with
//! |z| > 3, z = (a − b)/√(var_a + var_b), is no larger than chance allows
//! for two *independent* renders (the expected fraction from Student's t
//! of [`ember::analysis::compare`], plus 5 binomial σ). Same-seed renders
//! differ far less than independent ones, so this bound is loose; what it
//! catches is a backend that is wrong (a missing or misplaced hit changes
//! many pixels by much more than their noise). The fraction of differing
//! pixels and of |z| > 3 is printed. Negative control: the same rule
//! rejects the BVH image with every light ×1.05.
//!
//! On the Cornell box always; on Dabrovic Sponza (66 450 triangles, its
//! `ember render model.obj` setup: framing camera, a constant white
//! environment as it has no emitters) when `EMBER_ASSETS` is set.
//!
//! Without Embree the Embree leg is skipped (said on stderr) — unless
//! `EMBER_REQUIRE_EMBREE=1` (CI), where a missing Embree fails.

mod common;
mod render_support;

use std::path::PathBuf;

use ember::analysis::compare::statistics;
use ember::analysis::{CompareOptions, Rule, compare};
use render_support::crate_path;

/// The integrator both renders use.
const INTEGRATOR: &str = "path";

/// Whether Embree can be compared; panics if CI requires it and it is
/// absent.
fn embree_leg_runs() -> bool {
    if ember::accel::embree_available() {
        return true;
    }
    let required = std::env::var("EMBER_REQUIRE_EMBREE").is_ok_and(|v| v == "1");
    assert!(
        !required,
        "EMBER_REQUIRE_EMBREE=1 but ember was built without Embree"
    );
    eprintln!("built without Embree: the Embree leg is skipped");
    false
}

/// Renders `scene` with `settings` on Embree and on the BVH with one seed
/// and checks the agreement described in the module documentation;
/// returns the fraction of pixels that differ in any bit.
fn check(scene: PathBuf, settings: &[(&str, &str)]) -> f64 {
    let mut all: Vec<(String, String)> = vec![
        ("integrator".into(), INTEGRATOR.into()),
        ("seed".into(), "5".into()),
        ("sampler".into(), "independent".into()),
    ];
    all.extend(settings.iter().map(|(k, v)| (k.to_string(), v.to_string())));
    let options = CompareOptions {
        scene: scene.clone(),
        settings: all,
        a: vec![("accel".into(), "embree".into())],
        b: vec![("accel".into(), "bvh".into())],
        same_seed: true,
        rule: Rule::default(),
    };
    let (c, a, b) = compare(&options, &mut |w| eprintln!("{w}")).unwrap();
    eprintln!("{}", c.text());
    assert_eq!(
        (c.a.accelerator.as_str(), c.b.accelerator.as_str()),
        ("embree", "bvh")
    );
    assert_eq!(c.a.seed, c.b.seed);
    assert_eq!((a.stats.rejected, b.stats.rejected), (0, 0));
    let pixels = a.image.rgb.len();
    let differing = a
        .image
        .rgb
        .iter()
        .zip(&b.image.rgb)
        .filter(|(p, q)| (0..3).any(|ch| p[ch].to_bits() != q[ch].to_bits()))
        .count();
    eprintln!(
        "{}: {differing} of {pixels} pixels differ in some bit; {:.4}% of values beyond 3σ \
         ({:.4}% expected for independent renders)",
        scene.display(),
        100.0 * c.beyond_3_sigma,
        100.0 * c.expected_beyond_3_sigma
    );
    let n = c.values as f64;
    let expected = c.expected_beyond_3_sigma * n;
    let observed = c.beyond_3_sigma * n;
    assert!(
        observed <= expected + 5.0 * expected.sqrt() + 5.0,
        "{} values beyond 3σ, {expected:.1} expected by chance",
        observed
    );
    assert!(c.z.iter().all(|z| z.abs() < 4.0), "Z = {:?}", c.z);
    // Negative control: the BVH image with every light ×1.05 (the scene is
    // linear in emission: the image and its standard deviation ×1.05)
    // fails the same rule.
    let mut brighter = b.image.clone();
    brighter.rgb.iter_mut().for_each(|p| *p *= 1.05);
    if let Some(v) = brighter.variance.as_mut() {
        v.iter_mut().for_each(|p| *p *= 1.05 * 1.05);
    }
    let wrong = statistics(&a.image, &brighter, c.a.clone(), c.b.clone(), c.rule).unwrap();
    eprintln!(
        "light ×1.05 on B: Z = {:.1?}, {:.2}% beyond 3σ",
        wrong.z,
        100.0 * wrong.beyond_3_sigma
    );
    assert!(!wrong.agree, "a 5% brighter light passed");
    differing as f64 / pixels as f64
}

#[test]
fn cornell_box_embree_and_bvh_images_agree_per_pixel() {
    if !embree_leg_runs() {
        return;
    }
    let differing = check(
        crate_path("scenes/cornell.toml"),
        &[("spp", "16"), ("pass_spp", "1")],
    );
    // Flat walls and boxes: Embree and the BVH disagree only on rays that
    // graze a shared edge, so nearly every pixel is bit-identical.
    assert!(differing < 0.05, "{differing}");
}

#[test]
#[cfg_attr(
    not(ember_assets),
    ignore = "needs EMBER_ASSETS=…/shared/assets (Dabrovic Sponza)"
)]
fn sponza_embree_and_bvh_images_agree_per_pixel() {
    if !embree_leg_runs() {
        return;
    }
    let path = common::asset("sponza-dabrovic/sponza.obj");
    let differing = check(
        path,
        &[("spp", "8"), ("pass_spp", "1"), ("resolution", "160x120")],
    );
    assert!(differing < 0.25, "{differing}");
}
