//! `converge` on an analytic scene: a spherical area light over a diffuse
//! plane (`scenes/light_sphere.toml`) against its closed form
//! (`tests/data/references/light_sphere/analytic.exr`, exact where
//! `analytic_mask.exr` is set, E = π L R² cos α / d²).
//!
//! - The RMSE `converge` reports equals the RMSE computed here from the
//!   EXRs it wrote and the closed form (an independent computation).
//! - Unbiased renders: the renderer's own variance predicts the measured
//!   MSE, predicted/measured ≈ 1 (n ≈ 3·10⁴ values: the ratio's sampling
//!   error is a few %, the bound [0.85, 1.18] is > 4σ wide).
//! - Negative control: with every light ×1.05 the excess MSE (bias²) is
//!   positive and the ratio falls below 0.6.

mod converge_support;

use std::collections::HashMap;

use converge_support::{crate_path, masked_rmse, references, scratch};
use ember::analysis::{Budget, ConvergeOptions, ReferenceChoice, Vary, run_converge};
use ember::film::exr::read_exr;

#[test]
fn reported_rmse_matches_the_closed_form_computed_independently() {
    let refs = references().join("light_sphere");
    let out = scratch("converge_analytic");
    let options = ConvergeOptions {
        scene: crate_path("scenes/light_sphere.toml"),
        settings: vec![
            ("threads".into(), "2".into()),
            ("accel".into(), "bvh".into()),
            // Independent passes: an unbiased variance (the default `qmc`
            // is one sequence per pixel, its variance is conservative).
            ("sampler".into(), "qmc-passes".into()),
        ],
        reference: ReferenceChoice::File {
            path: refs.join("analytic.exr"),
            variance: None,
        },
        mask: Some(refs.join("analytic_mask.exr")),
        budgets: vec![Budget::Spp(16), Budget::Spp(64)],
        varies: vec![Vary::parse("light_scale=1,1.05").unwrap()],
        clamp: None,
        repeat: 1,
        output: out.clone(),
        keep_images: true,
    };
    let report = run_converge(&options, &mut |_| {}).unwrap();
    assert_eq!(report.rows.len(), 4);

    // The kept renders, by (combination, seed).
    let mut renders = HashMap::new();
    for entry in std::fs::read_dir(out.join("renders")).unwrap() {
        let path = entry.unwrap().path();
        let a = read_exr(&path).unwrap().attributes;
        renders.insert(
            (a["ember/combination"].clone(), a["ember/seed"].clone()),
            path,
        );
    }
    for row in &report.rows {
        let path = &renders[&(row.combination.clone(), row.seed.to_string())];
        let rmse = masked_rmse(
            path,
            &refs.join("analytic.exr"),
            &refs.join("analytic_mask.exr"),
        );
        eprintln!(
            "{} {}: reported RMSE {:.6e}, recomputed {rmse:.6e}, predicted/measured {:?}",
            row.combination, row.budget, row.rmse, row.predicted_over_measured
        );
        assert!(
            (row.rmse - rmse).abs() <= 1e-6 * rmse,
            "{}: {} vs {rmse}",
            row.combination,
            row.rmse
        );
        let ratio = row
            .predicted_over_measured
            .expect("16 passes give a variance");
        if row.combination == "light_scale=1" {
            assert!((0.85..=1.18).contains(&ratio), "unbiased: ratio {ratio}");
        } else {
            assert!(ratio < 0.6, "negative control passed: ratio {ratio}");
            assert!(row.excess_mse.unwrap() > 0.0);
        }
    }
}
