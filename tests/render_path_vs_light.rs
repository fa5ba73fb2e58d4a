//! `path` and `light` estimate the same image of the diffuse Cornell box
//! (`scenes/cornell.toml`: all Lambertian, one-sided area light, full
//! global illumination with max_depth 8 and Russian roulette): the mean
//! radiance of each block of a coarse 4 × 4 grid, from independent
//! replicate renders, agrees per block and channel (Welch t, Šidák at 1%
//! family-wise) and over the whole image (global Z within ±3; see
//! `render_support/regions.rs`). The two share only the scene: one builds
//! paths from the camera with next-event estimation and MIS, the other
//! from the light with S_r and splats every vertex through the camera's
//! importance, so agreement checks both estimators, the camera's W_e and
//! pdf conversions, and the adjoint Lambertian BSDF. Negative control: the
//! light tracer's estimate ×1.05 must disagree.

#[path = "render_support/regions.rs"]
mod regions;
mod render_support;

use ember::integrator::{Integrator, LightTracer, PathTracer};
use ember::render::prepare_scene;
use ember::scene::Warnings;
use regions::{RegionEstimates, RegionGrid, compare_regions, replicate};
use render_support::crate_path;

const GRID: RegionGrid = RegionGrid {
    columns: 4,
    rows: 4,
};

/// Independent renders per estimate.
const REPLICATES: u64 = 12;

/// `integrator` on the Cornell box at `spp` per replicate, seeds from
/// `first_seed`.
fn estimate(integrator: &dyn Integrator, spp: u32, first_seed: u64) -> RegionEstimates {
    let spp = spp.to_string();
    let overrides: Vec<(String, String)> = [
        ("resolution", "48x48"),
        ("spp", spp.as_str()),
        ("pass_spp", spp.as_str()),
        ("sampler", "independent"),
        ("accel", "bvh"),
    ]
    .iter()
    .map(|(k, v)| (k.to_string(), v.to_string()))
    .collect();
    let (scene, accel) = prepare_scene(
        &crate_path("scenes/cornell.toml"),
        &overrides,
        &mut Warnings::new(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((scene.settings.max_depth, scene.settings.rr_depth), (8, 5));
    let est = replicate(
        &scene,
        accel.as_ref(),
        integrator,
        GRID,
        first_seed..first_seed + REPLICATES,
    );
    assert_eq!(est.rejected, 0, "{}: rejected samples", integrator.name());
    est
}

#[test]
fn path_and_light_tracing_agree_per_region_on_the_cornell_box() {
    let path = estimate(&PathTracer, 16, 100);
    let light = estimate(&LightTracer::default(), 16, 200);
    let same = compare_regions(&path, &light, 1.0);
    let brighter = compare_regions(&path, &light, 1.05);
    eprintln!(
        "Cornell box: mean {:.4} (path), {:.4} (light); {}\nlight ×1.05: {}",
        path.overall_mean(),
        light.overall_mean(),
        same.summary(),
        brighter.summary()
    );
    assert!(path.overall_mean() > 0.0);
    assert!(same.agrees(), "path ≠ light: {}", same.summary());
    assert!(
        !brighter.agrees(),
        "light ×1.05 not rejected: {}",
        brighter.summary()
    );
}
