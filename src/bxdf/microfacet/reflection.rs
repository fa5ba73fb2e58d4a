//! Torrance–Sparrow microfacet reflection.

use super::{Blinn, Masking, MicrofacetDistribution, TrowbridgeReitz};
use crate::bxdf::{
    BxdfError, BxdfFlags, BxdfSample, Fresnel, SpecularReflection, TransportMode, check_unit_color,
    flip_z, reflect, same_hemisphere,
};
use crate::color::Rgb;
use glam::{Vec2, Vec3};

/// The Torrance–Sparrow BRDF (K. E. Torrance, E. M. Sparrow, JOSA 57(9),
/// 1967; in the form of Walter et al. 2007, eq. 20, and PBRT 4e eq. 9.33):
///
/// f(ωo, ωi) = scale · D(ωh) G(ωo, ωi) F(ωo·ωh) / (4 cos θo cos θi),
/// ωh = (ωo + ωi)/‖ωo + ωi‖,
///
/// with any [`MicrofacetDistribution`], a [`Fresnel`] term (dielectric,
/// conductor, Schlick, or 1 for a plain coloured lobe) and a
/// [`Masking`] form. Reciprocal; energy ≤ scale·max F because Smith's G ≤
/// G₁(ωo) and ∫ D G₁(ωo) ⟨ωo·ωm⟩ dωm = cos θo. Sampled by the
/// distribution's normal sampler, reflected, with pdf = pdf_wm/(4 ωo·ωh).
/// Works on both sides of the frame (mirrored when `wo.z < 0`).
///
/// A GGX lobe with α < 10⁻⁴ is evaluated as the smooth
/// [`SpecularReflection`] with the same Fresnel term (a delta lobe).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MicrofacetReflection {
    distribution: MicrofacetDistribution,
    fresnel: Fresnel,
    scale: Rgb,
    masking: Masking,
}

impl MicrofacetReflection {
    /// A lobe of `distribution` with `fresnel`, scaled by `scale` ∈ [0, 1]³,
    /// with height-correlated masking.
    pub fn new(
        distribution: impl Into<MicrofacetDistribution>,
        fresnel: Fresnel,
        scale: Rgb,
    ) -> Result<MicrofacetReflection, BxdfError> {
        Ok(MicrofacetReflection {
            distribution: distribution.into(),
            fresnel,
            scale: check_unit_color("specular_reflectance", scale)?,
            masking: Masking::default(),
        })
    }

    /// The OBJ/MTL glossy lobe: Blinn exponent `Ns` = n, colour `Ks`, no
    /// Fresnel term (F = 1), so that its albedo is at most `Ks`.
    pub fn blinn(exponent: f32, specular: Rgb) -> Result<MicrofacetReflection, BxdfError> {
        Self::new(Blinn::new(exponent)?, Fresnel::One, specular)
    }

    /// A rough conductor: GGX (αₓ, α_y) with complex index η + i k.
    pub fn rough_conductor(
        alpha_x: f32,
        alpha_y: f32,
        eta: Rgb,
        k: Rgb,
    ) -> Result<MicrofacetReflection, BxdfError> {
        Self::new(
            TrowbridgeReitz::new(alpha_x, alpha_y)?,
            Fresnel::conductor(eta, k)?,
            Rgb::WHITE,
        )
    }

    /// The same lobe with another masking form.
    pub fn with_masking(mut self, masking: Masking) -> MicrofacetReflection {
        self.masking = masking;
        self
    }

    /// The distribution.
    pub fn distribution(&self) -> &MicrofacetDistribution {
        &self.distribution
    }

    fn smooth(&self) -> Option<SpecularReflection> {
        if self.distribution.is_effectively_smooth() {
            SpecularReflection::new(self.fresnel, self.scale).ok()
        } else {
            None
        }
    }

    /// D G F / (4 cos θo cos θi) for `wo`, `wi` in the upper hemisphere.
    fn f_upper(&self, wo: Vec3, wi: Vec3) -> Rgb {
        let wh = wo + wi;
        if wh == Vec3::ZERO {
            return Rgb::BLACK;
        }
        let wh = wh.normalize();
        let d = self.distribution.d(wh);
        if d == 0.0 {
            return Rgb::BLACK;
        }
        let g = self.distribution.g(wo, wi, self.masking);
        let f = self.fresnel.eval(wo.dot(wh));
        self.scale * f * (d * g / (4.0 * wo.z * wi.z))
    }

    fn pdf_upper(&self, wo: Vec3, wi: Vec3) -> f32 {
        let wh = wo + wi;
        if wh == Vec3::ZERO {
            return 0.0;
        }
        let wh = wh.normalize();
        let cos_oh = wo.dot(wh);
        if cos_oh <= 0.0 {
            return 0.0;
        }
        self.distribution.pdf_wm(wo, wh) / (4.0 * cos_oh)
    }

    /// f(ωo, ωi) for `wo`, `wi` on the same side, 0 otherwise.
    pub fn eval(&self, wo: Vec3, wi: Vec3, _mode: TransportMode) -> Rgb {
        if self.smooth().is_some() || !same_hemisphere(wo, wi) {
            return Rgb::BLACK;
        }
        if wo.z < 0.0 {
            self.f_upper(flip_z(wo), flip_z(wi))
        } else {
            self.f_upper(wo, wi)
        }
    }

    /// A normal from the distribution's sampler, reflected.
    pub fn sample(&self, wo: Vec3, uc: f32, u: Vec2, mode: TransportMode) -> Option<BxdfSample> {
        if let Some(s) = self.smooth() {
            return s.sample(wo, uc, u, mode);
        }
        if wo.z == 0.0 {
            return None;
        }
        let flip = wo.z < 0.0;
        let wo_up = if flip { flip_z(wo) } else { wo };
        let wm = self.distribution.sample_wm(wo_up, u);
        let cos_om = wo_up.dot(wm);
        if cos_om <= 0.0 {
            return None;
        }
        let wi_up = reflect(wo_up, wm);
        if wi_up.z <= 0.0 {
            return None;
        }
        let (f, pdf) = self.eval_pdf_upper(wo_up, wi_up);
        if !(pdf > 0.0 && pdf.is_finite()) {
            return None;
        }
        Some(BxdfSample {
            wi: if flip { flip_z(wi_up) } else { wi_up },
            f,
            pdf,
            flags: BxdfFlags::GLOSSY_REFLECTION,
            eta: 1.0,
        })
    }

    /// pdf_wm(ωh)/(4 ωo·ωh) for `wo`, `wi` on the same side.
    pub fn pdf(&self, wo: Vec3, wi: Vec3, _mode: TransportMode) -> f32 {
        if self.smooth().is_some() || !same_hemisphere(wo, wi) {
            return 0.0;
        }
        if wo.z < 0.0 {
            self.pdf_upper(flip_z(wo), flip_z(wi))
        } else {
            self.pdf_upper(wo, wi)
        }
    }

    /// (`eval`, `pdf`) with one smooth-limit and hemisphere test and one
    /// half vector (the same values as the two calls).
    pub fn eval_pdf(&self, wo: Vec3, wi: Vec3) -> (Rgb, f32) {
        if self.smooth().is_some() || !same_hemisphere(wo, wi) {
            return (Rgb::BLACK, 0.0);
        }
        if wo.z < 0.0 {
            self.eval_pdf_upper(flip_z(wo), flip_z(wi))
        } else {
            self.eval_pdf_upper(wo, wi)
        }
    }

    /// (`f_upper`, `pdf_upper`) with one half vector.
    fn eval_pdf_upper(&self, wo: Vec3, wi: Vec3) -> (Rgb, f32) {
        let wh = wo + wi;
        if wh == Vec3::ZERO {
            return (Rgb::BLACK, 0.0);
        }
        let wh = wh.normalize();
        let cos_oh = wo.dot(wh);
        let pdf = if cos_oh <= 0.0 {
            0.0
        } else {
            self.distribution.pdf_wm(wo, wh) / (4.0 * cos_oh)
        };
        let d = self.distribution.d(wh);
        if d == 0.0 {
            return (Rgb::BLACK, pdf);
        }
        let g = self.distribution.g(wo, wi, self.masking);
        let f = self.fresnel.eval(cos_oh);
        (self.scale * f * (d * g / (4.0 * wo.z * wi.z)), pdf)
    }

    /// Glossy reflection (specular when effectively smooth).
    pub fn flags(&self) -> BxdfFlags {
        if self.distribution.is_effectively_smooth() {
            BxdfFlags::SPECULAR_REFLECTION
        } else {
            BxdfFlags::GLOSSY_REFLECTION
        }
    }

    /// scale · F(1).
    pub fn nominal_albedo(&self) -> Rgb {
        self.scale * self.fresnel.eval(1.0)
    }
}
