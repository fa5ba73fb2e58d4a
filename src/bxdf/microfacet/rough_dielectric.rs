//! Rough dielectric interfaces: GGX microfacet reflection and refraction.

use super::{Masking, MicrofacetDistribution, TrowbridgeReitz};
use crate::bxdf::{
    BxdfError, BxdfFlags, BxdfSample, SmoothDielectric, TransportMode, check, check_unit_color,
    fresnel_dielectric, reflect, refract, same_hemisphere,
};
use crate::color::Rgb;
use glam::{Vec2, Vec3};

/// A rough dielectric boundary (B. Walter, S. Marschner, H. Li,
/// K. Torrance, "Microfacet Models for Refraction through Rough Surfaces",
/// EGSR 2007; in the form of PBRT 4e §9.7) with relative index
/// η = η_inside/η_outside (inside = −z) and a GGX distribution.
///
/// With η' the relative index crossed (η from outside, 1/η from inside)
/// and the generalised half vector ωm = ±(η' ωi + ωo)/‖·‖ (eq. 16),
/// turned to +z:
///
/// - reflection: f_r = D G F / (4 |cos θo cos θi|) (eq. 20);
/// - transmission: f_t = D G (1 − F) |ωi·ωm| |ωo·ωm| /
///   (|cos θo cos θi| (ωi·ωm + ωo·ωm/η')²) (eq. 21), divided by η'² in
///   [`TransportMode::Radiance`] (radiance compression; not in
///   importance mode);
///
/// F = F(ωo·ωm, η) the dielectric Fresnel term, D and G of GGX, and
/// microfacets that face away from ωo or ωi discarded. Sampling: a visible
/// normal for ωo (Heitz 2018), then reflection with probability F and
/// refraction with 1 − F (`uc`); pdf = pdf_wm/(4|ωo·ωm|) · F for
/// reflection and pdf_wm · |ωi·ωm|/(ωi·ωm + ωo·ωm/η')² · (1 − F) for
/// transmission (the Jacobian dωm/dωi, eq. 17).
///
/// η = 1 (index-matched) and α < 10⁻⁴ behave as the smooth
/// [`SmoothDielectric`] (delta lobes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoughDielectric {
    distribution: TrowbridgeReitz,
    eta: f32,
    reflectance: Rgb,
    transmittance: Rgb,
    masking: Masking,
}

impl RoughDielectric {
    /// Relative index η ∈ (0, 100], a GGX distribution, and colour scales
    /// ∈ [0, 1]³ on the reflected and transmitted parts (1 for clear
    /// glass); height-correlated masking.
    pub fn new(
        distribution: TrowbridgeReitz,
        eta: f32,
        reflectance: Rgb,
        transmittance: Rgb,
    ) -> Result<RoughDielectric, BxdfError> {
        Ok(RoughDielectric {
            distribution,
            eta: check("eta", eta, "(0, 100]", |e| e > 0.0 && e <= 100.0)?,
            reflectance: check_unit_color("specular_reflectance", reflectance)?,
            transmittance: check_unit_color("specular_transmittance", transmittance)?,
            masking: Masking::default(),
        })
    }

    /// Clear rough glass: isotropic GGX α, index η.
    pub fn glass(alpha: f32, eta: f32) -> Result<RoughDielectric, BxdfError> {
        Self::new(
            TrowbridgeReitz::isotropic(alpha)?,
            eta,
            Rgb::WHITE,
            Rgb::WHITE,
        )
    }

    /// The same interface with another masking form.
    pub fn with_masking(mut self, masking: Masking) -> RoughDielectric {
        self.masking = masking;
        self
    }

    /// The relative index η.
    pub fn eta(&self) -> f32 {
        self.eta
    }

    fn smooth(&self) -> Option<SmoothDielectric> {
        if self.eta == 1.0 || self.distribution.is_effectively_smooth() {
            SmoothDielectric::new(self.eta, self.reflectance, self.transmittance).ok()
        } else {
            None
        }
    }

    fn dist(&self) -> MicrofacetDistribution {
        MicrofacetDistribution::TrowbridgeReitz(self.distribution)
    }

    /// The lobe probabilities (reflection, transmission) for Fresnel F.
    fn lobe_probabilities(&self, f: f32) -> (f32, f32) {
        let pr = if self.reflectance.is_black() { 0.0 } else { f };
        let pt = if self.transmittance.is_black() {
            0.0
        } else {
            1.0 - f
        };
        let sum = pr + pt;
        if sum > 0.0 {
            (pr / sum, pt / sum)
        } else {
            (0.0, 0.0)
        }
    }

    /// The generalised half vector, turned to +z, with η'; None when
    /// degenerate or when the microfacet faces away from `wo` or `wi`.
    fn half_vector(&self, wo: Vec3, wi: Vec3) -> Option<(Vec3, f32, bool)> {
        let (cos_o, cos_i) = (wo.z, wi.z);
        if cos_o == 0.0 || cos_i == 0.0 {
            return None;
        }
        let reflect = cos_o * cos_i > 0.0;
        let etap = if reflect {
            1.0
        } else if cos_o > 0.0 {
            self.eta
        } else {
            1.0 / self.eta
        };
        let wm = wi * etap + wo;
        if wm.length_squared() == 0.0 {
            return None;
        }
        let mut wm = wm.normalize();
        if wm.z < 0.0 {
            wm = -wm;
        }
        if wm.z == 0.0 || wm.dot(wi) * cos_i < 0.0 || wm.dot(wo) * cos_o < 0.0 {
            return None;
        }
        Some((wm, etap, reflect))
    }

    /// f_r or f_t (see the type doc).
    pub fn eval(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> Rgb {
        if self.smooth().is_some() {
            return Rgb::BLACK;
        }
        let Some((wm, etap, is_reflection)) = self.half_vector(wo, wi) else {
            return Rgb::BLACK;
        };
        let dist = self.dist();
        let d = dist.d(wm);
        let g = dist.g(wo, wi, self.masking);
        let f = fresnel_dielectric(wo.dot(wm), self.eta);
        if is_reflection {
            self.reflectance * (d * g * f / (4.0 * wo.z * wi.z).abs())
        } else {
            let denom = wi.dot(wm) + wo.dot(wm) / etap;
            let denom2 = denom * denom * wi.z * wo.z;
            if denom2 == 0.0 {
                return Rgb::BLACK;
            }
            let mut ft = d * g * (1.0 - f) * (wi.dot(wm) * wo.dot(wm) / denom2).abs();
            if mode == TransportMode::Radiance {
                ft /= etap * etap;
            }
            self.transmittance * ft
        }
    }

    /// A visible normal, then reflection or refraction by Fresnel.
    pub fn sample(&self, wo: Vec3, uc: f32, u: Vec2, mode: TransportMode) -> Option<BxdfSample> {
        if let Some(s) = self.smooth() {
            return s.sample(wo, uc, u, mode);
        }
        if wo.z == 0.0 {
            return None;
        }
        let wm = self.distribution.sample_wm(wo, u);
        let f = fresnel_dielectric(wo.dot(wm), self.eta);
        let (pr, pt) = self.lobe_probabilities(f);
        if pr + pt == 0.0 {
            return None;
        }
        let (wi, flags, eta) = if uc < pr {
            let wi = reflect(wo, wm);
            if !same_hemisphere(wo, wi) {
                return None;
            }
            (wi, BxdfFlags::GLOSSY_REFLECTION, 1.0)
        } else {
            let (wi, etap) = refract(wo, wm, self.eta)?;
            if same_hemisphere(wo, wi) || wi.z == 0.0 {
                return None;
            }
            (wi, BxdfFlags::GLOSSY_TRANSMISSION, etap)
        };
        // f and pdf from the same formulas as eval/pdf, so they agree.
        let wi = wi.normalize();
        let (f, pdf) = self.eval_pdf(wo, wi, mode);
        if !(pdf > 0.0 && pdf.is_finite()) {
            return None;
        }
        Some(BxdfSample {
            wi,
            f,
            pdf,
            flags,
            eta,
        })
    }

    /// The density of [`RoughDielectric::sample`] per steradian of `wi`.
    pub fn pdf(&self, wo: Vec3, wi: Vec3, _mode: TransportMode) -> f32 {
        if self.smooth().is_some() {
            return 0.0;
        }
        let Some((wm, etap, is_reflection)) = self.half_vector(wo, wi) else {
            return 0.0;
        };
        let f = fresnel_dielectric(wo.dot(wm), self.eta);
        let (pr, pt) = self.lobe_probabilities(f);
        let pdf_wm = self.distribution.pdf_wm(wo, wm);
        if is_reflection {
            pdf_wm / (4.0 * wo.dot(wm).abs()) * pr
        } else {
            let denom = wi.dot(wm) + wo.dot(wm) / etap;
            if denom == 0.0 {
                return 0.0;
            }
            pdf_wm * wi.dot(wm).abs() / (denom * denom) * pt
        }
    }

    /// (`eval`, `pdf`) with one half vector and one Fresnel term (the same
    /// values as the two calls).
    pub fn eval_pdf(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> (Rgb, f32) {
        if self.smooth().is_some() {
            return (Rgb::BLACK, 0.0);
        }
        let Some((wm, etap, is_reflection)) = self.half_vector(wo, wi) else {
            return (Rgb::BLACK, 0.0);
        };
        let dist = self.dist();
        let f = fresnel_dielectric(wo.dot(wm), self.eta);
        let (pr, pt) = self.lobe_probabilities(f);
        let pdf_wm = self.distribution.pdf_wm(wo, wm);
        let d = dist.d(wm);
        let g = dist.g(wo, wi, self.masking);
        if is_reflection {
            let value = self.reflectance * (d * g * f / (4.0 * wo.z * wi.z).abs());
            (value, pdf_wm / (4.0 * wo.dot(wm).abs()) * pr)
        } else {
            let denom = wi.dot(wm) + wo.dot(wm) / etap;
            let pdf = if denom == 0.0 {
                0.0
            } else {
                pdf_wm * wi.dot(wm).abs() / (denom * denom) * pt
            };
            let denom2 = denom * denom * wi.z * wo.z;
            if denom2 == 0.0 {
                return (Rgb::BLACK, pdf);
            }
            let mut ft = d * g * (1.0 - f) * (wi.dot(wm) * wo.dot(wm) / denom2).abs();
            if mode == TransportMode::Radiance {
                ft /= etap * etap;
            }
            (self.transmittance * ft, pdf)
        }
    }

    /// Glossy reflection and transmission (specular when smooth).
    pub fn flags(&self) -> BxdfFlags {
        if self.smooth().is_some() {
            BxdfFlags::SPECULAR_REFLECTION | BxdfFlags::SPECULAR_TRANSMISSION
        } else {
            BxdfFlags::GLOSSY_REFLECTION | BxdfFlags::GLOSSY_TRANSMISSION
        }
    }

    /// R₀·reflectance + (1 − R₀)·transmittance.
    pub fn nominal_albedo(&self) -> Rgb {
        let r0 = fresnel_dielectric(1.0, self.eta);
        self.reflectance * r0 + self.transmittance * (1.0 - r0)
    }
}
