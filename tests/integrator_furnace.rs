//! Furnace tests of the `path` and `direct` integrators: scenes whose
//! radiance is known in closed form at every pixel, judged by the global
//! z-score of the image mean against it (variance from the film's passes),
//! each with a negative control that must be rejected.
//!
//! - Open white furnace: an albedo-1 diffuse sphere in a constant
//!   environment L is invisible (every pixel L), for every strategy of both
//!   integrators (a convex sphere: paths end after two segments).
//! - Closed furnace: the camera inside a sphere of two-sided diffuse albedo
//!   ρ that emits L_e (two-sided) sees L = L_e + ρL, i.e. L_e/(1 − ρ)
//!   without a depth limit, and Σ_{j<k} ρ^j L_e with max_depth k — for
//!   ρ ∈ {0.5, 0.9, 0.99}, Russian roulette on and off.
//! - Lossless specular furnaces: a smooth η = 1.5 glass sphere and a
//!   perfect mirror sphere in a constant environment are invisible too;
//!   the glass one only if refraction's 1/η² radiance scale is undone on
//!   the way out (a path tracer that drops or doubles it is off by 2.25×).

mod integrator_support;

use ember::color::Rgb;
use integrator_support::{Estimate, render_text, within};

const ENV: Rgb = Rgb::new(1.0, 0.6, 0.3);

fn open_furnace(material: &str) -> String {
    format!(
        r#"
[render]
resolution = [24, 24]
spp = 32
pass_spp = 2
sampler = "independent"
max_depth = "inf"

[camera]
origin = [0, 0, 4]
target = [0, 0, 0]
fov = 35

[materials.ball]
{material}

[[shape]]
type = "sphere"
radius = 1
material = "ball"

[[light]]
type = "constant"
radiance = [1, 0.6, 0.3]
"#
    )
}

/// Renders the open furnace with `material` and `overrides`; returns the
/// estimate over all pixels.
fn furnace(name: &str, material: &str, overrides: &[(&str, &str)]) -> Estimate {
    let (img, stats) = render_text(name, &open_furnace(material), overrides, None);
    assert_eq!(stats.rejected, 0, "{name}");
    Estimate::whole(&img)
}

#[test]
fn white_furnace_is_invisible_for_every_strategy_of_both_integrators() {
    for integrator in ["path", "direct"] {
        for strategy in ["light", "bsdf", "balance", "power"] {
            let e = furnace(
                "white.toml",
                "reflectance = 1",
                &[("integrator", integrator), ("strategy", strategy)],
            );
            let z = e.z(ENV, 1e-6);
            let wrong = e.z(ENV * 1.01, 1e-6);
            eprintln!(
                "white furnace {integrator}/{strategy}: Z = {z:.2?}, rel. error {:.1e}, ENV×1.01: {wrong:.1?}",
                e.rel_error()
            );
            assert!(within(&z, 3.0), "{integrator}/{strategy}: Z = {z:?}");
            assert!(
                !within(&wrong, 3.0),
                "{integrator}/{strategy}: control passed"
            );
        }
    }
}

#[test]
fn glass_and_mirror_spheres_in_a_uniform_field_are_invisible() {
    for (name, material) in [
        ("glass.toml", "type = \"dielectric\"\neta = 1.5"),
        ("mirror.toml", "type = \"mirror\"\nreflectance = 1"),
        ("glass_sharp.toml", "type = \"dielectric\"\neta = 2.4"),
    ] {
        let e = furnace(name, material, &[]);
        // Lossless specular paths weigh exactly 1: the estimator has
        // almost no variance (only roulette after vertex 5), so the floor
        // of 1e-5 (f32 rounding along the path) decides.
        let z = e.z(ENV, 1e-5);
        let wrong = e.z(ENV * 1.001, 1e-5);
        eprintln!(
            "{name}: mean {:.6?}, Z = {z:.2?}, ENV×1.001: {wrong:.1?}",
            e.mean
        );
        assert!(within(&z, 3.0), "{name}: Z = {z:?}");
        assert!(!within(&wrong, 3.0), "{name}: control passed");
    }
}

fn closed_furnace(rho: f32) -> String {
    format!(
        r#"
[render]
resolution = [8, 8]
sampler = "independent"
seed = 5

[camera]
origin = [0.2, -0.1, 0.3]
target = [1, 0.4, -2]
fov = 60

[materials.wall]
type = "diffuse"
reflectance = {rho}
two_sided = true

[[shape]]
type = "sphere"
radius = 1
material = "wall"
emission = {{ radiance = [1, 1, 1], two_sided = true }}
"#
    )
}

/// Renders the closed furnace of albedo `rho` and returns the estimate.
fn closed(rho: f32, spp: u32, overrides: &[(&str, &str)]) -> Estimate {
    let spp = spp.to_string();
    let mut all = vec![("spp", spp.as_str()), ("pass_spp", "")];
    let pass = (spp.parse::<u32>().unwrap() / 16).to_string();
    all[1].1 = pass.as_str();
    all.extend_from_slice(overrides);
    let (img, stats) = render_text(
        &format!("closed_{rho}.toml"),
        &closed_furnace(rho),
        &all,
        None,
    );
    assert_eq!(stats.rejected, 0);
    Estimate::whole(&img)
}

/// Σ_{j<k} ρ^j.
fn series(rho: f64, k: u32) -> f64 {
    (1.0 - rho.powi(k as i32)) / (1.0 - rho)
}

fn judge(label: &str, e: &Estimate, expected: f64, control: f64) {
    let a = Rgb::gray(expected as f32);
    let z = e.z(a, 1e-6);
    let wrong = e.z(Rgb::gray((expected * control) as f32), 1e-6);
    eprintln!(
        "{label}: mean {:.5} vs {expected:.5}, Z = {:.2}, rel. error {:.1e}, ×{control}: Z = {:.1}",
        e.mean[1],
        z[1],
        e.rel_error(),
        wrong[1]
    );
    assert!(within(&z, 3.0), "{label}: Z = {z:?}");
    assert!(
        !within(&wrong, 3.0),
        "{label}: negative control ×{control} passed"
    );
}

#[test]
fn closed_furnace_without_depth_limit_renders_le_over_one_minus_rho() {
    // Russian roulette on (from the first vertex and from vertex 5).
    for (rho, spp) in [(0.5, 256), (0.9, 1024), (0.99, 4096)] {
        let control = if rho < 0.95 { 1.02 } else { 1.05 };
        for rr_depth in ["1", "5"] {
            let e = closed(
                rho,
                spp,
                &[("max_depth", "inf"), ("rr", "on"), ("rr_depth", rr_depth)],
            );
            let label = format!("closed ρ={rho} rr on from {rr_depth}, no limit");
            judge(&label, &e, 1.0 / (1.0 - f64::from(rho)), control);
        }
    }
}

#[test]
fn closed_furnace_with_roulette_off_sums_the_geometric_series() {
    // A large max_depth: the geometric-series value, roulette off.
    for (rho, spp, k) in [(0.5, 256, 40), (0.9, 256, 200), (0.99, 256, 400)] {
        let depth = k.to_string();
        let e = closed(rho, spp, &[("max_depth", &depth), ("rr", "off")]);
        let label = format!("closed ρ={rho} rr off, max_depth {k}");
        judge(&label, &e, series(f64::from(rho), k), 1.02);
    }
}

#[test]
fn closed_furnace_with_max_depth_k_sums_k_terms() {
    for rho in [0.5f32, 0.9, 0.99] {
        for k in [1u32, 2, 3, 7] {
            for rr in ["off", "on"] {
                let depth = k.to_string();
                let e = closed(
                    rho,
                    256,
                    &[("max_depth", &depth), ("rr", rr), ("rr_depth", "1")],
                );
                let label = format!("closed ρ={rho} max_depth {k} rr {rr}");
                judge(&label, &e, series(f64::from(rho), k), 1.02);
            }
        }
    }
}
