//! `path` vs `light` on the diffuse Cornell box (`scenes/cornell.toml`,
//! the Mitsuba 3 reference translation): mean radiance per block of a
//! 4 × 4 grid agrees within the bound of `render_support/regions.rs`
//! (Welch t per block and channel with Šidák at 1%, global Z within ±3),
//! at `max_depth` 3 (one indirect bounce) and at the scene's 8 with
//! Russian roulette from vertex 5, with zero rejected samples; the light
//! tracer's image ×1.05 must disagree (negative control).

#[path = "render_support/regions.rs"]
mod regions;

use std::path::PathBuf;

use ember::integrator::{Integrator, LightTracer, PathTracer};
use ember::render::prepare_scene;
use ember::scene::Warnings;
use regions::{RegionEstimates, RegionGrid, compare_regions, replicate};

const GRID: RegionGrid = RegionGrid {
    columns: 4,
    rows: 4,
};

fn cornell() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell.toml")
}

fn estimate(max_depth: &str, spp: &str, integrator: &dyn Integrator, seed: u64) -> RegionEstimates {
    let overrides: Vec<(String, String)> = [
        ("resolution", "48x48"),
        ("accel", "bvh"),
        ("max_depth", max_depth),
        ("spp", spp),
        ("pass_spp", spp),
    ]
    .iter()
    .map(|(k, v)| (k.to_string(), v.to_string()))
    .collect();
    let (scene, accel) = prepare_scene(&cornell(), &overrides, &mut Warnings::new())
        .unwrap_or_else(|e| panic!("{e}"));
    let est = replicate(&scene, accel.as_ref(), integrator, GRID, seed..seed + 16);
    assert_eq!(est.rejected, 0, "rejected samples");
    est
}

fn check(max_depth: &str) {
    let path = estimate(max_depth, "4", &PathTracer, 0);
    let light = estimate(max_depth, "16", &LightTracer::default(), 100);
    let same = compare_regions(&path, &light, 1.0);
    let brighter = compare_regions(&path, &light, 1.05);
    eprintln!(
        "max_depth {max_depth}: mean {:.4}; {}\n  light ×1.05: {}",
        path.overall_mean(),
        same.summary(),
        brighter.summary()
    );
    assert!(same.agrees(), "max_depth {max_depth}: {}", same.summary());
    assert!(
        !brighter.agrees(),
        "×1.05 not rejected: {}",
        brighter.summary()
    );
}

#[test]
fn one_indirect_bounce() {
    check("3");
}

#[test]
fn scene_depth_with_russian_roulette() {
    check("8");
}
