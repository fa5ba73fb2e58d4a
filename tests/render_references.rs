//! The bundled translations of the four Mitsuba 3 reference scenes agree
//! with Mitsuba 3.9.1's renders (`tests/data/references/*/reference.exr`,
//! copied from the workplace's shared references; see the README there)
//! by the statistics of the references' README:
//!
//! - per channel the image-mean ratio mean(t)/mean(r), within 1%;
//! - per channel the global bias statistic
//!   Z = Σ(t − r) / √Σ(var_t + var_r), |Z| < 4 (four scenes × three
//!   channels do not fail by chance: P(|Z| > 4) ≈ 6·10⁻⁵ each);
//! - a negative control: the same render with every light ×1.05 must
//!   fail (|Z| > 4 in some channel). Every pixel of these scenes is
//!   linear in the emission (all light comes from the emitters), so the
//!   render with the lights ×1.05 is exactly the render ×1.05: Z is
//!   recomputed with t and var_t scaled instead of rendering twice.
//!
//! All four render with `path`, as Mitsuba rendered them (the point
//! light, sphere light and white furnace have no indirect light, so
//! `simple` would match them too; the Cornell box needs `path`). The
//! three analytic scenes are also judged against their closed forms (`analytic.exr`
//! where `analytic_mask.exr` is set) within 3σ of ember's own variance.
//! How ember's conventions map to Mitsuba's: `docs/validation.md`.

mod render_support;

use std::path::PathBuf;

use ember::color::Rgb;
use ember::film::exr::read_exr;
use render_support::{crate_path, render_file};

/// The integrator of every scene (the references' own: `path`, max_depth
/// 8, Russian roulette from the 5th vertex).
const INTEGRATOR: &str = "path";

/// Largest |Z| per channel that agrees.
const Z_LIMIT: f64 = 4.0;
/// Largest |mean(t)/mean(r) − 1| per channel that agrees.
const RATIO_LIMIT: f64 = 0.01;

fn references() -> PathBuf {
    crate_path("tests/data/references")
}

/// Per-channel Z of `t·scale` (variance `vt·scale²`) against `r` (variance
/// `vr`).
fn z_scores(t: &[Rgb], vt: &[Rgb], r: &[Rgb], vr: &[Rgb], scale: f64) -> [f64; 3] {
    let mut z = [0.0; 3];
    for (c, zc) in z.iter_mut().enumerate() {
        let mut num = 0.0;
        let mut den = 0.0;
        for i in 0..t.len() {
            num += f64::from(t[i][c]) * scale - f64::from(r[i][c]);
            den += f64::from(vt[i][c]) * scale * scale + f64::from(vr[i][c]);
        }
        *zc = num / den.sqrt();
    }
    z
}

/// Per-channel mean(t)/mean(r).
fn mean_ratios(t: &[Rgb], r: &[Rgb]) -> [f64; 3] {
    let mut ratio = [0.0; 3];
    for (c, q) in ratio.iter_mut().enumerate() {
        let st: f64 = t.iter().map(|p| f64::from(p[c])).sum();
        let sr: f64 = r.iter().map(|p| f64::from(p[c])).sum();
        *q = st / sr;
    }
    ratio
}

/// Renders `scenes/{scene_file}.toml` with `integrator` at `spp` (passes of
/// `pass_spp`) and judges it against `tests/data/references/{reference}`.
fn check(scene_file: &str, reference: &str, integrator: &str, spp: u32, pass_spp: u32) {
    let refs = references().join(reference);
    let reference_image = read_exr(&refs.join("reference.exr")).expect("reference.exr");
    let ref_var = read_exr(&refs.join("reference_var.exr")).expect("reference_var.exr");
    let r = reference_image.rgb("").expect("RGB");
    let vr = ref_var.rgb("").expect("variance RGB");
    let (spp, pass_spp) = (spp.to_string(), pass_spp.to_string());
    let overrides = [
        ("integrator", integrator),
        ("spp", spp.as_str()),
        ("pass_spp", pass_spp.as_str()),
        ("sampler", "independent"),
        ("seed", "11"),
        ("accel", "bvh"),
    ];
    let (_, film, stats) = render_file(
        &crate_path(&format!("scenes/{scene_file}.toml")),
        &overrides,
        None,
    );
    assert_eq!(stats.rejected, 0, "{scene_file}: rejected samples");
    let image = film.image();
    assert_eq!(
        (image.width, image.height),
        (reference_image.width, reference_image.height)
    );
    let vt = image.variance.expect("several passes give a variance");
    let ratio = mean_ratios(&image.rgb, &r);
    let z = z_scores(&image.rgb, &vt, &r, &vr, 1.0);
    let z_wrong = z_scores(&image.rgb, &vt, &r, &vr, 1.05);
    eprintln!(
        "{scene_file} ({integrator}, {spp} spp): mean ratio {ratio:.4?}, Z = {z:.2?}, \
         with the lights ×1.05: {z_wrong:.2?}"
    );
    assert!(
        z.iter().all(|z| z.abs() < Z_LIMIT),
        "{scene_file}: Z = {z:?}"
    );
    assert!(
        ratio.iter().all(|q| (q - 1.0).abs() < RATIO_LIMIT),
        "{scene_file}: mean ratio {ratio:?}"
    );
    assert!(
        z_wrong.iter().any(|z| z.abs() > Z_LIMIT),
        "{scene_file}: negative control passed: {z_wrong:?}"
    );
    if refs.join("analytic.exr").is_file() {
        check_closed_form(scene_file, &refs, &image.rgb, &vt);
    }
}

/// `t` (variance `vt`) against the closed form, where it is exact
/// (`analytic_mask`), within 3σ of ember's own variance: this judges ember
/// without the reference's noise (or bias: Mitsuba's light_sphere is
/// Z ≈ −3…−5 against it).
fn check_closed_form(scene: &str, refs: &std::path::Path, t: &[Rgb], vt: &[Rgb]) {
    let analytic = read_exr(&refs.join("analytic.exr")).expect("analytic.exr");
    let mask = read_exr(&refs.join("analytic_mask.exr")).expect("analytic_mask.exr");
    let (a, m) = (analytic.rgb("").unwrap(), mask.rgb("").unwrap());
    // f32 rounding of the closed form itself (relative 1e-5): the furnace
    // renders with zero variance, so without it Z measures rounding.
    let rounding: Vec<Rgb> = a.iter().map(|c| *c * *c * 1e-10).collect();
    let keep = |img: &[Rgb]| -> Vec<Rgb> {
        img.iter()
            .zip(&m)
            .map(|(c, m)| if m.g > 0.5 { *c } else { Rgb::BLACK })
            .collect()
    };
    let (t, vt, a, ra) = (keep(t), keep(vt), keep(&a), keep(&rounding));
    let za = z_scores(&t, &vt, &a, &ra, 1.0);
    let za_wrong = z_scores(&t, &vt, &a, &ra, 1.05);
    eprintln!("{scene}: against the closed form Z = {za:.2?}, lights ×1.05: {za_wrong:.2?}");
    assert!(
        za.iter().all(|z| z.abs() < 3.0),
        "{scene}: closed form Z = {za:?}"
    );
    assert!(
        za_wrong.iter().all(|z| z.abs() > 3.0),
        "{scene}: closed-form negative control passed: {za_wrong:?}"
    );
}

#[test]
fn point_light_scene_matches_mitsuba() {
    check("light_point", "light_point", INTEGRATOR, 64, 4);
}

#[test]
fn sphere_light_scene_matches_mitsuba() {
    check("light_sphere", "light_sphere", INTEGRATOR, 64, 4);
}

#[test]
fn constant_environment_scene_matches_mitsuba() {
    check("env_constant", "env_constant", INTEGRATOR, 64, 4);
}

#[test]
fn cornell_box_matches_mitsuba() {
    check("cornell", "cbox_classic", INTEGRATOR, 64, 4);
}
