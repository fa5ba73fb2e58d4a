//! The path tracer on the classic Cornell box (`scenes/cornell.toml`, the
//! translation of the references' `cbox_classic`) agrees with Mitsuba
//! 3.9.1's path tracer (`tests/data/references/cbox_classic/reference.exr`,
//! 12288 spp, with its per-pixel variance) by the references' global bias
//! statistic Z = Σ(t − r) / √Σ(var_t + var_r), |Z| < 4 per channel. Two
//! negative controls must fail: the render with the light ×1.05, and
//! direct lighting alone (`max_depth = 2`: the indirect light is missing).
//! Both renderers count `max_depth` in segments (8 here); their Russian
//! roulette differs (ember: survival clamp(β·η², 0.05, 0.999); Mitsuba:
//! min(β·η², 0.95)), which changes the variance, not the mean.
//! (`tests/render_references.rs` also checks the per-channel mean ratio
//! at 64 spp.)

mod integrator_support;

use std::path::PathBuf;

use ember::color::Rgb;
use ember::film::exr::read_exr;
use integrator_support::{crate_path, render_file};

fn reference_dir() -> PathBuf {
    crate_path("tests/data/references/cbox_classic")
}

/// Per-channel Z of `s·t` (variance `s²·vt`) against `r` (variance `vr`).
fn z(t: &[Rgb], vt: &[Rgb], r: &[Rgb], vr: &[Rgb], s: f64) -> [f64; 3] {
    std::array::from_fn(|c| {
        let (mut num, mut den) = (0.0, 0.0);
        for i in 0..t.len() {
            num += s * f64::from(t[i][c]) - f64::from(r[i][c]);
            den += s * s * f64::from(vt[i][c]) + f64::from(vr[i][c]);
        }
        num / den.sqrt()
    })
}

#[test]
fn path_tracer_matches_mitsuba_on_the_cornell_box() {
    let dir = reference_dir();
    let reference = read_exr(&dir.join("reference.exr")).expect("reference.exr");
    let ref_var = read_exr(&dir.join("reference_var.exr")).expect("reference_var.exr");
    let (r, vr) = (reference.rgb("").unwrap(), ref_var.rgb("").unwrap());
    let render = |max_depth: &str| {
        let over = [
            ("integrator", "path"),
            ("spp", "16"),
            ("pass_spp", "1"),
            ("sampler", "independent"),
            ("seed", "17"),
            ("accel", "bvh"),
            ("max_depth", max_depth),
        ];
        let (_, film, stats) = render_file(&crate_path("scenes/cornell.toml"), &over, None);
        assert_eq!(stats.rejected, 0);
        let img = film.image();
        assert_eq!((img.width, img.height), (reference.width, reference.height));
        let var = img.variance.clone().expect("16 passes give a variance");
        (img.rgb, var)
    };
    let (t, vt) = render("8");
    let zs = z(&t, &vt, &r, &vr, 1.0);
    let brighter = z(&t, &vt, &r, &vr, 1.05);
    let (td, vd) = render("2");
    let direct = z(&td, &vd, &r, &vr, 1.0);
    let mean = |img: &[Rgb]| img.iter().map(|c| f64::from(c.g)).sum::<f64>() / img.len() as f64;
    eprintln!(
        "cornell: path/Mitsuba mean ratio (green) {:.4}, Z = {zs:.2?}; light ×1.05: {brighter:.1?}; direct only: {direct:.1?}",
        mean(&t) / mean(&r)
    );
    assert!(zs.iter().all(|z| z.abs() < 4.0), "Z = {zs:?}");
    assert!(
        brighter.iter().all(|z| z.abs() > 4.0),
        "control ×1.05 passed: {brighter:?}"
    );
    assert!(
        direct.iter().all(|z| z.abs() > 4.0),
        "direct-only control passed: {direct:?}"
    );
}
