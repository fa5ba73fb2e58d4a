//! The light tracer's long paths, `max_depth` and Russian roulette, judged
//! against a closed form: a closed furnace.
//!
//! The camera sits inside a closed box (an OBJ cube wound inward) whose
//! walls are one-sided Lambertian of albedo ρ and emit radiance L_e
//! inward. In any closed enclosure with uniform emission and albedo the
//! radiance is the same everywhere and in every direction, and the part
//! carried by paths of exactly j segments is L_e ρ^(j−1). So with
//! `max_depth = k` (Mitsuba's segment count) every pixel is
//!
//! ```text
//! L_k = L_e (1 + ρ + … + ρ^(k−1)) = L_e (1 − ρ^k)/(1 − ρ),   L_∞ = L_e/(1 − ρ).
//! ```
//!
//! In the light tracer the one-segment part comes from `li` (the wall the
//! camera ray sees) and every other from splats of light vertices at
//! depths 1 … k−1 — the partition the module documents. Block means agree
//! with `L_k` (`render_support/regions.rs`, the closed form as a
//! zero-variance estimate) with Russian roulette off and on (from the first
//! vertex and from the default depth); the closed form of `k − 1` and
//! `k + 1` segments must be rejected (an off-by-one in the segment count).

#[path = "render_support/regions.rs"]
mod regions;
mod render_support;

use render_support::write_atomic;

use std::path::{Path, PathBuf};

use ember::integrator::LightTracer;
use ember::render::prepare_scene;
use ember::scene::Warnings;
use regions::{RegionEstimates, RegionGrid, compare_regions, replicate};

const GRID: RegionGrid = RegionGrid {
    columns: 4,
    rows: 3,
};

const L_E: f64 = 0.5;

/// The furnace scene with wall albedo `rho`, written once per albedo.
fn furnace(rho: f64) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("light_tracer_furnace_{rho}"));
    std::fs::create_dir_all(&dir).unwrap();
    // Faces wound so that (v1 − v0) × (v2 − v0) points into the cube.
    let cube = "v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\n\
                v -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\n\
                f 1 2 3 4\nf 5 8 7 6\nf 1 4 8 5\nf 2 6 7 3\nf 1 5 6 2\nf 4 3 7 8\n";
    write_atomic(dir.join("cube.obj"), cube).unwrap();
    let toml = format!(
        r#"
[camera]
origin = [0.1, 0.2, 0.3]
target = [1, 0.5, -1]
fov = 70

[materials.wall]
reflectance = {rho}

[[shape]]
type = "mesh"
file = "cube.obj"
material = "wall"
emission = {L_E}
"#
    );
    let path = dir.join("furnace.toml");
    write_atomic(&path, toml).unwrap();
    path
}

/// `L_e Σ_{j<k} ρ^j`, `k = None` for no limit.
fn closed_form(rho: f64, k: Option<u32>) -> f64 {
    match k {
        Some(k) => L_E * (1.0 - rho.powi(k as i32)) / (1.0 - rho),
        None => L_E / (1.0 - rho),
    }
}

/// Renders the furnace of albedo `rho` with `max_depth` (`None` = no
/// limit) and the Russian-roulette setting, and checks it against the
/// closed form, and the neighbouring depths against it.
fn check(rho: f64, max_depth: Option<u32>, rr: Option<u32>, spp: u32) {
    let depth = max_depth.map_or("inf".to_string(), |k| k.to_string());
    let spp = spp.to_string();
    let mut overrides = vec![
        ("resolution", "32x24".to_string()),
        ("accel", "bvh".to_string()),
        ("spp", spp.clone()),
        ("pass_spp", spp),
        ("max_depth", depth.clone()),
        ("rr", if rr.is_some() { "on" } else { "off" }.to_string()),
    ];
    if let Some(d) = rr {
        overrides.push(("rr_depth", d.to_string()));
    }
    let overrides: Vec<(String, String)> = overrides
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect();
    let (scene, accel) = prepare_scene(&furnace(rho), &overrides, &mut Warnings::new())
        .unwrap_or_else(|e| panic!("{e}"));
    let light = replicate(&scene, accel.as_ref(), &LightTracer::default(), GRID, 0..16);
    assert_eq!(light.rejected, 0, "rejected samples");
    let expected = |k: Option<u32>| RegionEstimates::constant(GRID, [closed_form(rho, k); 3]);
    let a = compare_regions(&expected(max_depth), &light, 1.0);
    let what = format!(
        "ρ = {rho}, max_depth {depth}, rr {}",
        rr.map_or("off".into(), |d| format!("from depth {d}"))
    );
    eprintln!(
        "{what}: L = {:.4} (closed form {:.4}); {}",
        light.overall_mean(),
        closed_form(rho, max_depth),
        a.summary()
    );
    assert!(a.agrees(), "{what}: {}", a.summary());
    let Some(k) = max_depth else { return };
    for wrong in [k - 1, k + 1].into_iter().filter(|&w| w >= 1) {
        let a = compare_regions(&expected(Some(wrong)), &light, 1.0);
        eprintln!("  against max_depth {wrong}: {}", a.summary());
        assert!(!a.agrees(), "{what}: depth {wrong} not rejected");
    }
}

#[test]
fn direct_light_only() {
    check(0.5, Some(2), None, 4);
}

#[test]
fn three_and_five_segments() {
    check(0.5, Some(3), None, 4);
    check(0.5, Some(5), Some(1), 16);
}

#[test]
fn high_albedo_fixed_depth() {
    check(0.9, Some(4), None, 4);
    check(0.9, Some(8), Some(2), 4);
}

#[test]
fn unlimited_depth_with_russian_roulette() {
    check(0.5, None, Some(1), 4);
    check(0.9, None, Some(5), 4);
}

#[test]
fn albedo_099() {
    check(0.99, Some(16), None, 8);
    check(0.99, None, Some(5), 4);
}
