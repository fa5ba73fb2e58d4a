//! Deterministic properties of every BxDF: sampled f and pdf agree with
//! `eval` and `pdf`; reciprocity of the reflection models; the adjoint
//! relation between radiance and importance transport; the
//! Ashikhmin–Shirley normal density equals Blinn's for eₓ = e_y; and no
//! NaN/∞/negative value anywhere at the extremes (ωo on the normal, at
//! 90°, ωi below the horizon, n ∈ {0, 10⁶}, α ∈ {0, 10⁻⁵, 10⁻³, 1},
//! η ∈ {1, 1 ± 10⁻³}, u at 0 and 1 − 2⁻²⁴).

mod bxdf_support;

use bxdf_support::Uniform;
use ember::bxdf::{
    AnisotropicPhong, AshikhminShirley, Blinn, Bxdf, BxdfError, Fresnel, Lambert, Masking, Metal,
    MicrofacetDistribution, MicrofacetReflection, Mixture, RoughDielectric, SmoothDielectric,
    SpecularReflection, TransportMode, TrowbridgeReitz,
};
use ember::color::Rgb;
use ember::sampling::ONE_MINUS_EPSILON;
use glam::{Vec2, Vec3};

const RADIANCE: TransportMode = TransportMode::Radiance;
const IMPORTANCE: TransportMode = TransportMode::Importance;
const EXTREME_U: [f32; 4] = [0.0, f32::EPSILON / 2.0, 0.5, ONE_MINUS_EPSILON];

fn rgb(v: f32) -> Rgb {
    Rgb::gray(v)
}

/// Every model, including the extreme parameters.
fn all_models() -> Vec<(String, Bxdf)> {
    let mut v: Vec<(String, Bxdf)> = vec![
        ("lambert".into(), Lambert::new(rgb(0.7)).unwrap().into()),
        (
            "mirror".into(),
            SpecularReflection::mirror(rgb(0.9)).unwrap().into(),
        ),
        ("gold".into(), SpecularReflection::metal(Metal::Gold).into()),
    ];
    for n in [0.0f32, 1.0, 100.0, 1e4, 1e6] {
        for fresnel in [
            Fresnel::One,
            Fresnel::dielectric(1.5).unwrap(),
            Fresnel::metal(Metal::Copper),
        ] {
            v.push((
                format!("blinn_{n}_{fresnel:?}"),
                MicrofacetReflection::new(Blinn::new(n).unwrap(), fresnel, rgb(1.0))
                    .unwrap()
                    .into(),
            ));
        }
    }
    for (ex, ey) in [(0.0f32, 0.0f32), (10.0, 1000.0), (1e6, 1.0)] {
        v.push((
            format!("aniso_phong_{ex}_{ey}"),
            MicrofacetReflection::new(
                AnisotropicPhong::new(ex, ey).unwrap(),
                Fresnel::One,
                rgb(1.0),
            )
            .unwrap()
            .into(),
        ));
        v.push((
            format!("ashikhmin_shirley_{ex}_{ey}"),
            AshikhminShirley::new(rgb(0.5), rgb(0.2), ex, ey)
                .unwrap()
                .into(),
        ));
    }
    for alpha in [0.0f32, 1e-5, 1e-3, 0.1, 1.0] {
        for masking in [Masking::HeightCorrelated, Masking::Separable] {
            v.push((
                format!("ggx_{alpha}_{masking:?}"),
                MicrofacetReflection::rough_conductor(
                    alpha,
                    alpha,
                    Metal::Aluminium.eta(),
                    Metal::Aluminium.k(),
                )
                .unwrap()
                .with_masking(masking)
                .into(),
            ));
        }
        for eta in [1.0f32, 1.0 + 1e-3, 1.0 - 1e-3, 1.5, 1.0 / 1.5] {
            v.push((
                format!("rough_dielectric_{alpha}_{eta}"),
                RoughDielectric::glass(alpha, eta).unwrap().into(),
            ));
        }
    }
    for eta in [1.0f32, 1.0 + 1e-3, 1.0 - 1e-3, 1.5] {
        v.push((
            format!("glass_{eta}"),
            SmoothDielectric::glass(eta).unwrap().into(),
        ));
    }
    v.push((
        "ggx_aniso".into(),
        MicrofacetReflection::rough_conductor(0.05, 0.5, rgb(1.5), rgb(0.0))
            .unwrap()
            .into(),
    ));
    let lambert = Lambert::new(rgb(0.5)).unwrap();
    let glossy = MicrofacetReflection::blinn(100.0, rgb(0.3)).unwrap();
    let mirror = SpecularReflection::mirror(rgb(0.2)).unwrap();
    v.push((
        "mixture".into(),
        Mixture::new(&[lambert.into(), glossy.into(), mirror.into()])
            .unwrap()
            .into(),
    ));
    v
}

fn directions() -> Vec<Vec3> {
    let mut d = vec![
        Vec3::Z,
        -Vec3::Z,
        Vec3::X,
        Vec3::Y,
        Vec3::new(0.6, 0.8, 0.0),
        Vec3::new(1.0, 0.0, 1e-7).normalize(),
        Vec3::new(1.0, 0.0, -1e-7).normalize(),
        Vec3::new(1e-7, 0.0, 1.0).normalize(),
        Vec3::new(0.3, -0.2, 0.9).normalize(),
        Vec3::new(0.3, -0.2, -0.9).normalize(),
    ];
    let mut rng = Uniform::new(77);
    d.extend((0..20).map(|_| rng.direction()));
    d
}

fn finite_non_negative(c: Rgb) -> bool {
    c.is_finite() && !c.has_negative()
}

#[test]
fn extremes_give_no_nan_inf_or_negative_values() {
    let dirs = directions();
    for (name, bxdf) in all_models() {
        for &wo in &dirs {
            for &wi in &dirs {
                for mode in [RADIANCE, IMPORTANCE] {
                    let f = bxdf.eval(wo, wi, mode);
                    let p = bxdf.pdf(wo, wi, mode);
                    assert!(finite_non_negative(f), "{name}: f({wo}, {wi}) = {f:?}");
                    assert!(p.is_finite() && p >= 0.0, "{name}: pdf({wo}, {wi}) = {p}");
                }
            }
            for uc in EXTREME_U {
                for u0 in EXTREME_U {
                    for u1 in EXTREME_U {
                        let Some(s) = bxdf.sample(wo, uc, Vec2::new(u0, u1), RADIANCE) else {
                            continue;
                        };
                        assert!(
                            finite_non_negative(s.f) && s.pdf.is_finite() && s.pdf > 0.0,
                            "{name}: sample({wo}, {uc}, {u0}, {u1}) = {s:?}"
                        );
                        assert!(
                            (s.wi.length() - 1.0).abs() < 1e-4,
                            "{name}: |wi| = {}",
                            s.wi.length()
                        );
                        assert!(s.eta.is_finite() && s.eta > 0.0);
                        assert!(
                            finite_non_negative(s.weight()),
                            "{name}: weight {:?}",
                            s.weight()
                        );
                    }
                }
            }
        }
    }
}

/// Directions below the horizon give 0 for the reflection models.
#[test]
fn reflection_models_vanish_across_the_horizon() {
    let mut rng = Uniform::new(3);
    for (name, bxdf) in all_models() {
        if bxdf.flags().is_transmissive() {
            continue;
        }
        for _ in 0..200 {
            let mut wo = rng.direction();
            let mut wi = rng.direction();
            wo.z = wo.z.abs();
            wi.z = -wi.z.abs();
            assert!(bxdf.eval(wo, wi, RADIANCE).is_black(), "{name}");
            assert_eq!(bxdf.pdf(wo, wi, RADIANCE), 0.0, "{name}");
        }
    }
}

fn close(a: f32, b: f32, rel: f32) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()) + 1e-30
}

fn close_rgb(a: Rgb, b: Rgb, rel: f32) -> bool {
    close(a.r, b.r, rel) && close(a.g, b.g, rel) && close(a.b, b.b, rel)
}

/// `eval_pdf` is `eval` and `pdf` in one call: the same values, for every
/// model (the shared-work versions of Lambert, the microfacet models and
/// mixtures included), every mode and the extreme directions.
#[test]
fn eval_pdf_is_eval_and_pdf() {
    let mut dirs = directions();
    let mut rng = Uniform::new(12);
    dirs.extend((0..200).map(|_| rng.direction()));
    for (name, bxdf) in all_models() {
        for &wo in &dirs {
            for &wi in &dirs {
                for mode in [RADIANCE, IMPORTANCE] {
                    let both = (bxdf.eval(wo, wi, mode), bxdf.pdf(wo, wi, mode));
                    assert_eq!(bxdf.eval_pdf(wo, wi, mode), both, "{name}: {wo}, {wi}");
                }
            }
        }
    }
}

/// A non-delta sample's f and pdf are `eval` and `pdf` at its direction.
#[test]
fn sampled_f_and_pdf_agree_with_eval_and_pdf() {
    let mut rng = Uniform::new(11);
    for (name, bxdf) in all_models() {
        for _ in 0..2000 {
            let wo = rng.direction();
            for mode in [RADIANCE, IMPORTANCE] {
                let Some(s) = bxdf.sample(wo, rng.f32(), rng.vec2(), mode) else {
                    continue;
                };
                if s.is_specular() {
                    // The delta lobe has no density; a mixture's other
                    // lobes may have one at that direction.
                    if bxdf.is_specular_only() {
                        assert_eq!(bxdf.pdf(wo, s.wi, mode), 0.0, "{name}");
                    }
                    continue;
                }
                let f = bxdf.eval(wo, s.wi, mode);
                let p = bxdf.pdf(wo, s.wi, mode);
                assert!(
                    close_rgb(s.f, f, 1e-3),
                    "{name}: sampled f {:?} vs eval {f:?} at {wo}, {}",
                    s.f,
                    s.wi
                );
                assert!(
                    close(s.pdf, p, 1e-3),
                    "{name}: sampled pdf {} vs pdf {p} at {wo}, {}",
                    s.pdf,
                    s.wi
                );
            }
        }
    }
}

/// f(ωo, ωi) = f(ωi, ωo) for every reflection model (Helmholtz).
#[test]
fn reflection_models_are_reciprocal() {
    let mut rng = Uniform::new(13);
    for (name, bxdf) in all_models() {
        if bxdf.flags().is_transmissive() {
            continue;
        }
        for _ in 0..2000 {
            let mut wo = rng.direction();
            let mut wi = rng.direction();
            wo.z = wo.z.abs();
            wi.z = wi.z.abs();
            let a = bxdf.eval(wo, wi, RADIANCE);
            let b = bxdf.eval(wi, wo, RADIANCE);
            assert!(
                close_rgb(a, b, 2e-4),
                "{name}: f({wo}, {wi}) = {a:?} but f({wi}, {wo}) = {b:?}"
            );
        }
    }
}

/// The adjoint relation of transport modes: f(ωo, ωi) in radiance mode
/// equals f(ωi, ωo) in importance mode — for the rough dielectric's
/// transmission this is the generalised reciprocity f_t(ωo,ωi)/η_i² =
/// f_t(ωi,ωo)/η_o² (Veach 1997, eq. 5.14) in pbrt-v4's convention.
#[test]
fn radiance_is_the_adjoint_of_importance() {
    let mut rng = Uniform::new(17);
    for (name, bxdf) in all_models() {
        // With η = 1 ± 10⁻³ the generalised half vector ηωi + ωo is formed
        // by cancellation (|·| ≈ 10⁻³), so the two evaluations see ωm to
        // only ~10⁻⁴ and a narrow lobe's D differs by more than the
        // tolerance; the relation itself is exact in the formulas.
        if name.contains("_1.001") || name.contains("_0.999") {
            continue;
        }
        for _ in 0..2000 {
            let wo = rng.direction();
            let wi = rng.direction();
            let a = bxdf.eval(wo, wi, RADIANCE);
            let b = bxdf.eval(wi, wo, IMPORTANCE);
            // Relative 5·10⁻⁴, and 10⁻⁴ sr⁻¹ absolute: in the far tails of
            // α = 10⁻³ lobes f32 rounding of ωm moves D by 0.3%, and next to
            // the critical angle 1 − F has an infinite slope.
            let diff = (a - b).map(f32::abs).max_channel();
            let scale = a.max_channel().max(b.max_channel());
            assert!(
                diff <= 5e-4 * scale + 1e-4,
                "{name}: {a:?} vs {b:?} at {wo}, {wi}"
            );
        }
    }
}

/// The rough dielectric's transmission differs between the modes by
/// exactly 1/η'² (radiance compression), sample by sample.
#[test]
fn refraction_scales_radiance_by_one_over_eta_squared() {
    let mut rng = Uniform::new(19);
    let glass: Bxdf = RoughDielectric::glass(0.3, 1.5).unwrap().into();
    let mut count = 0;
    for _ in 0..5000 {
        let wo = rng.direction();
        let (uc, u) = (rng.f32(), rng.vec2());
        let (Some(r), Some(i)) = (
            glass.sample(wo, uc, u, RADIANCE),
            glass.sample(wo, uc, u, IMPORTANCE),
        ) else {
            continue;
        };
        assert_eq!(r.wi, i.wi);
        if r.wi.z * wo.z < 0.0 {
            let expected = i.f.average() / (r.eta * r.eta);
            assert!(close(r.f.average(), expected, 1e-5));
            count += 1;
        } else {
            assert_eq!(r.f, i.f);
        }
    }
    assert!(count > 1000, "{count}");
}

/// For eₓ = e_y = n the Ashikhmin–Shirley normal density is Blinn's
/// (n+1)/(2π) cosⁿθh, and its D is Blinn's D; the two BRDFs differ only by
/// their normalisation and terms.
#[test]
fn anisotropic_phong_with_equal_exponents_is_blinn() {
    let mut rng = Uniform::new(23);
    for n in [0.0f32, 1.0, 10.0, 100.0, 1e4] {
        let a = MicrofacetDistribution::AnisotropicPhong(AnisotropicPhong::new(n, n).unwrap());
        let b = MicrofacetDistribution::Blinn(Blinn::new(n).unwrap());
        for _ in 0..500 {
            let mut w = rng.direction();
            w.z = w.z.abs();
            assert!(
                close(a.pdf_wm(Vec3::Z, w), b.pdf_wm(Vec3::Z, w), 1e-5),
                "n = {n}"
            );
            assert!(close(a.d(w), b.d(w), 1e-5), "n = {n}");
            assert!(close(a.lambda(w), b.lambda(w), 1e-5), "n = {n}");
        }
    }
}

#[test]
fn bad_parameters_are_errors_naming_the_parameter() {
    let e = Lambert::new(Rgb::new(0.5, f32::NAN, 0.5)).unwrap_err();
    assert!(
        matches!(
            e,
            BxdfError::InvalidColor {
                name: "reflectance",
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("reflectance"));
    assert!(Lambert::new(rgb(1.01)).is_err());
    assert!(Blinn::new(-1.0).is_err());
    assert!(Blinn::new(f32::INFINITY).is_err());
    assert!(AnisotropicPhong::new(1.0, f32::NAN).is_err());
    assert!(TrowbridgeReitz::new(-0.1, 0.1).is_err());
    assert!(SmoothDielectric::glass(0.0).is_err());
    assert!(RoughDielectric::glass(0.1, -1.5).is_err());
    assert!(MicrofacetReflection::rough_conductor(0.1, 0.1, rgb(0.0), rgb(1.0)).is_err());
    assert!(AshikhminShirley::new(rgb(0.5), rgb(2.0), 10.0, 10.0).is_err());
    let lambert: Bxdf = Lambert::new(rgb(0.5)).unwrap().into();
    assert!(matches!(
        Mixture::new(&[lambert; 5]),
        Err(BxdfError::MixtureSize { count: 5, max: 4 })
    ));
    assert!(Mixture::new(&[]).is_err());
    let l = Lambert::new(rgb(0.5)).unwrap().into();
    assert!(Mixture::with_weights(&[(0.0, l)]).is_err());
}

/// A mixture samples a delta lobe with the probability of its weight and
/// returns weight·1 as pdf; nested mixtures flatten.
#[test]
fn mixture_with_a_delta_lobe() {
    let lambert: Bxdf = Lambert::new(rgb(0.5)).unwrap().into();
    let mirror: Bxdf = SpecularReflection::mirror(rgb(0.5)).unwrap().into();
    let m = Mixture::new(&[lambert, mirror]).unwrap();
    assert_eq!(m.weights(), &[0.5, 0.5]);
    let bxdf: Bxdf = m.into();
    let wo = Vec3::new(0.3, 0.1, 0.9).normalize();
    let s = bxdf
        .sample(wo, 0.75, Vec2::new(0.3, 0.3), RADIANCE)
        .unwrap();
    assert!(s.is_specular());
    assert!((s.pdf - 0.5).abs() < 1e-6);
    assert!((s.weight().average() - 1.0).abs() < 1e-5, "0.5 / 0.5");
    let d = bxdf
        .sample(wo, 0.25, Vec2::new(0.3, 0.3), RADIANCE)
        .unwrap();
    assert!(!d.is_specular());
    assert!((d.pdf - 0.5 * d.wi.z / std::f32::consts::PI).abs() < 1e-6);
    let nested = Mixture::new(&[bxdf, lambert]).unwrap();
    assert_eq!(nested.lobes().len(), 3);
    assert!(bxdf.has_non_specular() && !bxdf.is_specular_only());
}
