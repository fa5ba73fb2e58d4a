//! The bundled translations of the Mitsuba 3 reference scenes that the
//! `simple` integrator renders exactly (no indirect light exists in them:
//! a point or sphere light over a plane with a black occluder, and a
//! convex sphere in a constant environment) agree with the references
//! (`../shared/references/*/reference.exr`, Mitsuba 3.9.1) by the global
//! bias statistic of the references' README,
//! Z = Σ(t − r) / √Σ(var_t + var_r), |Z| < 4 per channel; and the same
//! render with the light ×1.05 must fail (negative control). This checks
//! the camera convention, the rectangle transform, the light units and the
//! one-sided emitters against an independent renderer. Each render is also
//! judged against the scene's closed form (`analytic.exr` where
//! `analytic_mask.exr` is set) within 3σ of its own variance.
//!
//! Needs `EMBER_ASSETS` at build time (CI sets it to `../shared/assets`;
//! the references live beside it).

mod render_support;

use std::path::PathBuf;

use ember::color::Rgb;
use ember::film::exr::read_exr;
use render_support::{crate_path, render_file};

fn references() -> PathBuf {
    let assets = option_env!("EMBER_ASSETS").unwrap_or("../shared/assets");
    let p = PathBuf::from(assets);
    let p = if p.is_absolute() {
        p
    } else {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(p)
    };
    p.join("../references")
}

/// Per-channel Z of `t` (variance `vt`) against `r` (variance `vr`).
fn z_scores(t: &[Rgb], vt: &[Rgb], r: &[Rgb], vr: &[Rgb], scale: f32) -> [f64; 3] {
    let mut z = [0.0; 3];
    for (c, zc) in z.iter_mut().enumerate() {
        let mut num = 0.0;
        let mut den = 0.0;
        for i in 0..t.len() {
            num += f64::from(t[i][c]) * f64::from(scale) - f64::from(r[i][c]);
            den += f64::from(vt[i][c]) * f64::from(scale * scale) + f64::from(vr[i][c]);
        }
        *zc = num / den.sqrt();
    }
    z
}

fn check(scene: &str) {
    let refs = references().join(scene);
    let reference = read_exr(&refs.join("reference.exr")).expect("reference.exr");
    let ref_var = read_exr(&refs.join("reference_var.exr")).expect("reference_var.exr");
    let r = reference.rgb("").expect("RGB");
    let vr = ref_var.rgb("").expect("variance RGB");
    let overrides = [
        ("spp", "64"),
        ("pass_spp", "4"),
        ("sampler", "independent"),
        ("seed", "11"),
        ("accel", "bvh"),
    ];
    let (_, film, stats) = render_file(
        &crate_path(&format!("scenes/{scene}.toml")),
        &overrides,
        None,
    );
    assert_eq!(stats.rejected, 0);
    let image = film.image();
    assert_eq!(
        (image.width, image.height),
        (reference.width, reference.height)
    );
    let vt = image.variance.expect("16 passes give a variance");
    let z = z_scores(&image.rgb, &vt, &r, &vr, 1.0);
    let z_wrong = z_scores(&image.rgb, &vt, &r, &vr, 1.05);
    eprintln!("{scene}: Z = {z:.2?}, with the light ×1.05: {z_wrong:.2?}");
    assert!(z.iter().all(|z| z.abs() < 4.0), "{scene}: Z = {z:?}");
    assert!(
        z_wrong.iter().any(|z| z.abs() > 4.0),
        "{scene}: negative control passed: {z_wrong:?}"
    );
    // The closed form, where it is exact (analytic_mask), within 3σ of
    // ember's own variance: this judges ember without the reference's
    // noise (or bias: Mitsuba's light_sphere is Z ≈ −3…−5 against it).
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
    let (t, vt, a, ra) = (keep(&image.rgb), keep(&vt), keep(&a), keep(&rounding));
    let za = z_scores(&t, &vt, &a, &ra, 1.0);
    let za_wrong = z_scores(&t, &vt, &a, &ra, 1.05);
    eprintln!("{scene}: against the closed form Z = {za:.2?}, light ×1.05: {za_wrong:.2?}");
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
#[cfg_attr(
    not(ember_assets),
    ignore = "needs EMBER_ASSETS (the shared references beside the assets)"
)]
fn point_light_scene_matches_mitsuba() {
    check("light_point");
}

#[test]
#[cfg_attr(
    not(ember_assets),
    ignore = "needs EMBER_ASSETS (the shared references beside the assets)"
)]
fn sphere_light_scene_matches_mitsuba() {
    check("light_sphere");
}

#[test]
#[cfg_attr(
    not(ember_assets),
    ignore = "needs EMBER_ASSETS (the shared references beside the assets)"
)]
fn constant_environment_scene_matches_mitsuba() {
    check("env_constant");
}
