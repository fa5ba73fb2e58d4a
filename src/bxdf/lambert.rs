//! Lambertian diffuse reflection.

use super::{BxdfError, BxdfFlags, BxdfSample, TransportMode, check_unit_color, same_hemisphere};
use crate::color::Rgb;
use crate::sampling::{cosine_hemisphere_pdf, sample_cosine_hemisphere};
use glam::{Vec2, Vec3};
use std::f32::consts::FRAC_1_PI;

/// Lambertian reflection f = ρ/π (J. H. Lambert, *Photometria*, 1760;
/// PBRT 4e §9.2): the directional albedo is ρ for every `wo`. Sampled by
/// Malley's method (cosine-weighted hemisphere, pdf cos θi/π), so the
/// weight f·cos θi/pdf is exactly ρ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lambert {
    reflectance: Rgb,
    /// [`Lambert::flags`], a function of ρ alone: decided once here
    /// rather than by three comparisons at every shading point.
    flags: BxdfFlags,
}

impl Lambert {
    /// Diffuse reflectance ρ ∈ [0, 1]³ (the albedo, unitless).
    pub fn new(reflectance: Rgb) -> Result<Lambert, BxdfError> {
        let reflectance = check_unit_color("reflectance", reflectance)?;
        let flags = if reflectance.is_black() {
            BxdfFlags::NONE
        } else {
            BxdfFlags::DIFFUSE_REFLECTION
        };
        Ok(Lambert { reflectance, flags })
    }

    /// The reflectance ρ.
    pub fn reflectance(&self) -> Rgb {
        self.reflectance
    }

    /// ρ/π, the value on the lit side.
    #[inline]
    pub fn f(&self) -> Rgb {
        self.reflectance * FRAC_1_PI
    }

    /// ρ/π for `wo`, `wi` on the same side; 0 otherwise.
    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3, _mode: TransportMode) -> Rgb {
        if same_hemisphere(wo, wi) {
            self.f()
        } else {
            Rgb::BLACK
        }
    }

    /// A cosine-weighted direction on the side of `wo`. Always inlined
    /// (it is small): called, it returned its sample through memory.
    #[inline(always)]
    pub fn sample(&self, wo: Vec3, _uc: f32, u: Vec2, _mode: TransportMode) -> Option<BxdfSample> {
        if wo.z == 0.0 {
            return None;
        }
        let mut wi = sample_cosine_hemisphere(u);
        if wi.z == 0.0 {
            return None;
        }
        if wo.z < 0.0 {
            wi.z = -wi.z;
        }
        Some(BxdfSample {
            wi,
            f: self.f(),
            pdf: cosine_hemisphere_pdf(wi.z.abs()),
            flags: BxdfFlags::DIFFUSE_REFLECTION,
            eta: 1.0,
        })
    }

    /// |cos θi|/π on the side of `wo`.
    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3, _mode: TransportMode) -> f32 {
        if same_hemisphere(wo, wi) {
            cosine_hemisphere_pdf(wi.z.abs())
        } else {
            0.0
        }
    }

    /// (`eval`, `pdf`) with one hemisphere test.
    #[inline]
    pub fn eval_pdf(&self, wo: Vec3, wi: Vec3) -> (Rgb, f32) {
        if same_hemisphere(wo, wi) {
            (self.f(), cosine_hemisphere_pdf(wi.z.abs()))
        } else {
            (Rgb::BLACK, 0.0)
        }
    }

    /// Diffuse reflection (none for ρ = 0).
    #[inline]
    pub fn flags(&self) -> BxdfFlags {
        self.flags
    }

    /// ρ.
    pub fn nominal_albedo(&self) -> Rgb {
        self.reflectance
    }
}
