//! The MSE ordering of independent, stratified and QMC sampling at equal
//! spp on a smooth scene (the plane under a spherical light, against its
//! closed form) is the one the sampling library measured
//! (`docs/sampling.md`, smooth 2D integrand: slopes −0.50, −1.0, −1.28;
//! at N = 1024, stratified 0.032× and QMC 0.005× independent RMSE), and
//! the fitted slopes of RMSE against spp fall in the same bands as
//! `tests/sampler_convergence.rs` asserts for the integrals alone:
//! independent −0.5 ± 0.1, stratified and QMC below −0.75.
//!
//! Each render is one pass (pass_spp = spp), so all stratification of the
//! N samples is used; the light sample is the only random 2D draw besides
//! the film position.

mod converge_support;

use converge_support::{crate_path, references, scratch};
use ember::analysis::{Budget, ConvergeOptions, ReferenceChoice, Vary, run_converge};

#[test]
fn stratified_and_qmc_beat_independent_as_the_sampling_library_measured() {
    let refs = references().join("light_sphere");
    let options = ConvergeOptions {
        scene: crate_path("scenes/light_sphere.toml"),
        settings: vec![
            ("threads".into(), "2".into()),
            ("accel".into(), "bvh".into()),
            ("pass_spp".into(), "256".into()),
            // The plane's lower half: smooth irradiance, no silhouette.
            ("crop".into(), "0,64,128,128".into()),
        ],
        reference: ReferenceChoice::File {
            path: refs.join("analytic.exr"),
            variance: None,
        },
        mask: Some(refs.join("analytic_mask.exr")),
        budgets: vec![Budget::Spp(16), Budget::Spp(64), Budget::Spp(256)],
        varies: vec![Vary::parse("sampler=independent,stratified,qmc").unwrap()],
        clamp: None,
        repeat: 2,
        output: scratch("converge_samplers"),
        keep_images: false,
    };
    let report = run_converge(&options, &mut |_| {}).unwrap();
    let mse = |sampler: &str, spp: &str| {
        report
            .summary
            .iter()
            .find(|s| s.combination == format!("sampler={sampler}") && s.budget == spp)
            .unwrap()
            .mse
    };
    for spp in ["spp 64", "spp 256"] {
        let (i, s, q) = (
            mse("independent", spp),
            mse("stratified", spp),
            mse("qmc", spp),
        );
        eprintln!(
            "{spp}: MSE independent {i:.3e}, stratified {s:.3e} ({:.3}×), qmc {q:.3e} ({:.3}×)",
            s / i,
            q / i
        );
        assert!(q < s && s < i, "{spp}: ordering {i} {s} {q}");
    }
    let slope = |sampler: &str| {
        report
            .fits
            .iter()
            .find(|f| f.combination == format!("sampler={sampler}") && f.against == "spp")
            .unwrap()
            .slope
    };
    let (i, s, q) = (slope("independent"), slope("stratified"), slope("qmc"));
    eprintln!("RMSE slopes: independent {i:.3}, stratified {s:.3}, qmc {q:.3}");
    assert!((-0.6..=-0.4).contains(&i), "independent slope {i}");
    assert!(s < -0.75, "stratified slope {s}");
    assert!(q < -0.75, "qmc slope {q}");
}
