//! The world-space `Bsdf`: shading normals far from the geometric normal
//! give no NaN, no negative value, energy ≤ 1, no light leaks and no black
//! seams; one-sided surfaces are black from the back, two-sided ones
//! mirror the front; the tangent orients anisotropic lobes; importance
//! mode carries Veach's shading-normal factor; and world-space sampling
//! passes the chi-square test against `Bsdf::pdf`.

mod bxdf_support;

use bxdf_support::{CHI2_TEST_COUNT, Uniform};
use ember::bxdf::{
    AshikhminShirley, Bsdf, Bxdf, Fresnel, Lambert, MicrofacetReflection, Mixture, RoughDielectric,
    Sidedness, SmoothDielectric, SpecularReflection, TransportMode, TrowbridgeReitz,
};
use ember::color::Rgb;
use ember::stats::RunningStats;
use ember::stats::chi2::{ChiSquareTest, Sphere};
use glam::{Vec2, Vec3};

const RADIANCE: TransportMode = TransportMode::Radiance;
const IMPORTANCE: TransportMode = TransportMode::Importance;

fn models() -> Vec<(&'static str, Bxdf)> {
    let lambert = Lambert::new(Rgb::WHITE).unwrap();
    let glossy = MicrofacetReflection::blinn(100.0, Rgb::gray(0.5)).unwrap();
    vec![
        ("lambert", lambert.into()),
        (
            "mirror",
            SpecularReflection::mirror(Rgb::WHITE).unwrap().into(),
        ),
        (
            "blinn_10",
            MicrofacetReflection::new(
                ember::bxdf::Blinn::new(10.0).unwrap(),
                Fresnel::One,
                Rgb::WHITE,
            )
            .unwrap()
            .into(),
        ),
        (
            "ggx_0.2",
            MicrofacetReflection::new(
                TrowbridgeReitz::isotropic(0.2).unwrap(),
                Fresnel::One,
                Rgb::WHITE,
            )
            .unwrap()
            .into(),
        ),
        (
            "ashikhmin_shirley",
            AshikhminShirley::new(Rgb::WHITE, Rgb::gray(0.05), 10.0, 1000.0)
                .unwrap()
                .into(),
        ),
        (
            "mixture",
            Mixture::new(&[Lambert::new(Rgb::gray(0.5)).unwrap().into(), glossy.into()])
                .unwrap()
                .into(),
        ),
        ("glass", SmoothDielectric::glass(1.5).unwrap().into()),
        (
            "rough_glass",
            RoughDielectric::glass(0.3, 1.5).unwrap().into(),
        ),
    ]
}

/// A shading normal tilted by `deg` from ng = +z.
fn tilted(deg: f32) -> Vec3 {
    let t = deg.to_radians();
    Vec3::new(t.sin(), 0.0, t.cos())
}

fn estimate_albedo(
    bsdf: &Bsdf,
    wo: Vec3,
    mode: TransportMode,
    n: usize,
    seed: u64,
) -> RunningStats {
    let mut rng = Uniform::new(seed);
    let mut stats = RunningStats::new();
    for _ in 0..n {
        let w = bsdf
            .sample(wo, rng.f32(), rng.vec2(), mode)
            .map(|s| s.weight().average())
            .unwrap_or(0.0);
        stats.push(f64::from(w));
    }
    stats
}

/// No NaN, no negative value, for shading normals up to 89.9° from ng,
/// every direction pair, both modes and both sidednesses.
#[test]
fn far_shading_normals_give_finite_non_negative_values() {
    let mut rng = Uniform::new(1);
    for (name, bxdf) in models() {
        for deg in [0.0f32, 30.0, 60.0, 85.0, 89.9] {
            for sided in [Sidedness::OneSided, Sidedness::TwoSided] {
                let bsdf = Bsdf::new(&bxdf, tilted(deg), Vec3::Z, Some(Vec3::X), sided);
                for _ in 0..2000 {
                    let (wo, wi) = (rng.direction(), rng.direction());
                    for mode in [RADIANCE, IMPORTANCE] {
                        let f = bsdf.eval_cos(wo, wi, mode);
                        let p = bsdf.pdf(wo, wi, mode);
                        assert!(f.is_finite() && !f.has_negative(), "{name} {deg}°: {f:?}");
                        assert!(p.is_finite() && p >= 0.0, "{name} {deg}°: {p}");
                        if let Some(s) = bsdf.sample(wo, rng.f32(), rng.vec2(), mode) {
                            let w = s.weight();
                            assert!(w.is_finite() && !w.has_negative(), "{name} {deg}°: {s:?}");
                            assert!((s.wi.length() - 1.0).abs() < 1e-4);
                        }
                    }
                }
            }
        }
    }
}

/// The BSDF seen from one ωo (`Bsdf::at`, what the integrators use)
/// answers as the world-space queries do: black exactly where `at` is
/// None, and `eval_pdf` is (`eval_cos`, `pdf`).
#[test]
fn local_bsdf_answers_as_the_world_queries() {
    let mut rng = Uniform::new(8);
    for (name, bxdf) in models() {
        for deg in [0.0f32, 60.0, 89.9] {
            for sided in [Sidedness::OneSided, Sidedness::TwoSided] {
                let bsdf = Bsdf::new(&bxdf, tilted(deg), Vec3::Z, Some(Vec3::X), sided);
                for _ in 0..500 {
                    let (wo, wi) = (rng.direction(), rng.direction());
                    let (uc, u) = (rng.f32(), rng.vec2());
                    for mode in [RADIANCE, IMPORTANCE] {
                        let world = (bsdf.eval_cos(wo, wi, mode), bsdf.pdf(wo, wi, mode));
                        let Some(local) = bsdf.at(wo) else {
                            assert_eq!(world, (Rgb::BLACK, 0.0), "{name}");
                            assert!(bsdf.sample(wo, uc, u, mode).is_none(), "{name}");
                            continue;
                        };
                        assert_eq!(local.eval_pdf(wi, mode), world, "{name} {deg}°");
                        assert_eq!(local.eval_cos(wi, mode), world.0, "{name} {deg}°");
                        assert_eq!(local.pdf(wi, mode), world.1, "{name} {deg}°");
                        assert_eq!(local.sample(uc, u, mode), bsdf.sample(wo, uc, u, mode));
                        assert_eq!(Some(local.shading_normal()), bsdf.shading_normal_for(wo));
                        assert_eq!(local.flags(), bxdf.flags());
                    }
                }
            }
        }
    }
}

/// Reflection never passes through the surface and transmission never
/// bounces off it: the side of ωi relative to ng decides.
#[test]
fn no_light_leaks_through_the_geometric_surface() {
    let mut rng = Uniform::new(2);
    for (name, bxdf) in models() {
        let bsdf = Bsdf::new(&bxdf, tilted(70.0), Vec3::Z, None, Sidedness::TwoSided);
        for _ in 0..20_000 {
            let wo = rng.direction();
            let Some(s) = bsdf.sample(wo, rng.f32(), rng.vec2(), RADIANCE) else {
                continue;
            };
            let crosses = s.wi.z * wo.z < 0.0;
            assert_eq!(
                crosses,
                s.flags.is_transmissive(),
                "{name}: {wo} → {} ({:?})",
                s.wi,
                s.flags
            );
        }
    }
}

/// Energy ≤ 1 (radiance mode) with a shading normal 80° from ng, for ωo
/// above and below the shading horizon; and where ωo is below the shading
/// horizon the surface is not black (no seam): albedos are printed.
#[test]
#[cfg_attr(debug_assertions, ignore = "statistical; run with --release")]
fn far_shading_normals_conserve_energy_without_black_seams() {
    let ns = tilted(80.0);
    // ωo above ng but below the shading horizon (ωo·ns < 0), at the
    // shading normal's far side, and a regular one.
    let below = Vec3::new(-0.9, 0.1, 0.2).normalize();
    let above = Vec3::new(0.3, 0.2, 0.9).normalize();
    assert!(below.dot(ns) < 0.0 && below.z > 0.0);
    for (name, bxdf) in models() {
        if bxdf.flags().is_transmissive() {
            continue;
        }
        let bsdf = Bsdf::new(&bxdf, ns, Vec3::Z, None, Sidedness::TwoSided);
        let mut row = Vec::new();
        for (label, wo) in [("below shading horizon", below), ("above", above)] {
            let a = estimate_albedo(&bsdf, wo, RADIANCE, 100_000, 7);
            assert!(
                a.mean() <= 1.0 + 3.0 * a.standard_error() + 1e-6,
                "{name} {label}: {}",
                a.mean()
            );
            row.push(format!(
                "{label}: {:.4} ± {:.1e}",
                a.mean(),
                a.standard_error()
            ));
            if label == "below shading horizon" {
                assert!(a.mean() > 0.2, "{name}: black seam, albedo {}", a.mean());
            }
        }
        println!("bsdf albedo {name:<18} {}", row.join(", "));
    }
}

/// One-sided: black from the back (reflection models), glass unaffected.
/// Two-sided: the back reflects as the front with the normals flipped.
#[test]
fn one_and_two_sided_surfaces() {
    let ns = tilted(20.0);
    let wo_front = Vec3::new(0.2, 0.3, 0.8).normalize();
    let wo_back = -wo_front;
    let mut rng = Uniform::new(4);
    for (name, bxdf) in models() {
        let one = Bsdf::new(&bxdf, ns, Vec3::Z, None, Sidedness::OneSided);
        let two = Bsdf::new(&bxdf, ns, Vec3::Z, None, Sidedness::TwoSided);
        let flipped = Bsdf::new(&bxdf, -ns, -Vec3::Z, None, Sidedness::TwoSided);
        for _ in 0..500 {
            let wi = rng.direction();
            let (uc, u) = (rng.f32(), rng.vec2());
            if bxdf.flags().is_transmissive() {
                assert_eq!(
                    one.eval_cos(wo_back, wi, RADIANCE),
                    two.eval_cos(wo_back, wi, RADIANCE)
                );
                continue;
            }
            assert!(one.eval_cos(wo_back, wi, RADIANCE).is_black(), "{name}");
            assert_eq!(one.pdf(wo_back, wi, RADIANCE), 0.0);
            assert!(one.sample(wo_back, uc, u, RADIANCE).is_none());
            assert_eq!(
                one.eval_cos(wo_front, wi, RADIANCE),
                two.eval_cos(wo_front, wi, RADIANCE)
            );
            // The back of `two` is the front of the flipped surface.
            let a = two.eval_cos(wo_back, wi, RADIANCE);
            let b = flipped.eval_cos(wo_back, wi, RADIANCE);
            assert!(
                (a - b).max_channel().abs() <= 1e-5 * a.max_channel().max(1.0),
                "{name}: {a:?} vs {b:?}"
            );
        }
    }
}

/// The tangent gives the local x axis: an Ashikhmin–Shirley lobe with
/// (eₓ, e_y) along x equals the (e_y, eₓ) lobe with the tangent along y.
#[test]
fn tangent_orients_anisotropic_lobes() {
    let a: Bxdf = AshikhminShirley::new(Rgb::gray(0.3), Rgb::gray(0.2), 10.0, 1000.0)
        .unwrap()
        .into();
    let b: Bxdf = AshikhminShirley::new(Rgb::gray(0.3), Rgb::gray(0.2), 1000.0, 10.0)
        .unwrap()
        .into();
    let n = tilted(25.0);
    let x = Vec3::new(n.z, 0.0, -n.x);
    let y = n.cross(x);
    let along_x = Bsdf::new(&a, n, Vec3::Z, Some(x), Sidedness::TwoSided);
    let along_y = Bsdf::new(&b, n, Vec3::Z, Some(y), Sidedness::TwoSided);
    let mut rng = Uniform::new(5);
    let mut differs = false;
    for _ in 0..1000 {
        let (wo, wi) = (rng.direction(), rng.direction());
        let (fa, fb) = (
            along_x.eval_cos(wo, wi, RADIANCE),
            along_y.eval_cos(wo, wi, RADIANCE),
        );
        assert!(
            (fa - fb).max_channel().abs() <= 1e-4 * fa.max_channel().max(1e-3),
            "{fa:?} vs {fb:?}"
        );
        let swapped =
            Bsdf::new(&a, n, Vec3::Z, Some(y), Sidedness::TwoSided).eval_cos(wo, wi, RADIANCE);
        differs |= (swapped - fa).max_channel().abs() > 1e-3;
    }
    assert!(differs, "the tangent must matter");
}

/// Importance mode carries |ωo·ns||ωi·ng| / (|ωo·ng||ωi·ns|): the adjoint
/// relation I(ωo, ωi)·|ωo·ng| = R(ωi, ωo)·|ωi·ng| holds wherever the tilt
/// is inactive (checked for a 30° shading normal and directions well above
/// both horizons).
#[test]
fn importance_mode_is_the_adjoint_with_shading_normals() {
    let ns = tilted(30.0);
    let mut rng = Uniform::new(6);
    let mut checked = 0;
    for (name, bxdf) in models() {
        let bsdf = Bsdf::new(&bxdf, ns, Vec3::Z, None, Sidedness::TwoSided);
        for _ in 0..2000 {
            let (wo, wi) = (rng.direction(), rng.direction());
            let ok = |w: Vec3| w.z.abs() > 0.2 && w.dot(ns).abs() > 0.2;
            if !ok(wo)
                || !ok(wi)
                || bsdf.shading_normal_for(wo) != Some(ns * wo.z.signum())
                || bsdf.shading_normal_for(wi) != Some(ns * wi.z.signum())
            {
                continue;
            }
            let i = bsdf.eval_cos(wo, wi, IMPORTANCE) * wo.z.abs();
            let r = bsdf.eval_cos(wi, wo, RADIANCE) * wi.z.abs();
            assert!(
                (i - r).max_channel().abs() <= 1e-3 * i.max_channel().max(1e-3),
                "{name}: {i:?} vs {r:?}"
            );
            checked += 1;
        }
    }
    assert!(checked > 2000, "{checked}");
}

/// World-space sampling with a tilted shading normal and a tangent,
/// chi-square tested against `Bsdf::pdf` over the whole sphere.
#[test]
#[cfg_attr(debug_assertions, ignore = "statistical; run with --release")]
fn world_space_sampling_matches_the_pdf() {
    let ns = Vec3::new(0.5, -0.3, 0.8).normalize();
    let cases: [(&str, Bxdf, Vec3); 3] = [
        (
            "bsdf_lambert",
            Lambert::new(Rgb::gray(0.8)).unwrap().into(),
            Vec3::new(0.3, 0.4, 0.6).normalize(),
        ),
        (
            "bsdf_blinn10",
            MicrofacetReflection::new(
                ember::bxdf::Blinn::new(10.0).unwrap(),
                Fresnel::One,
                Rgb::WHITE,
            )
            .unwrap()
            .into(),
            Vec3::new(-0.6, 0.2, 0.3).normalize(),
        ),
        (
            "bsdf_rough_glass",
            RoughDielectric::glass(0.5, 1.5).unwrap().into(),
            Vec3::new(0.1, 0.7, 0.5).normalize(),
        ),
    ];
    for (name, bxdf, wo) in cases {
        let bsdf = Bsdf::new(&bxdf, ns, Vec3::Z, Some(Vec3::X), Sidedness::TwoSided);
        let report = ChiSquareTest::new(
            name,
            Sphere,
            |s| {
                let uc = s.next_f32();
                let u: Vec2 = s.next_vec2();
                bsdf.sample(wo, uc, u, RADIANCE).map(|b| b.wi)
            },
            |wi: Vec3| f64::from(bsdf.pdf(wo, wi, RADIANCE)),
        )
        .test_count(CHI2_TEST_COUNT)
        .run()
        .unwrap_or_else(|e| panic!("{e}"));
        println!("chi2 {report}");
    }
}
