//! Material descriptions: one variant per model of `src/bxdf/`, with the
//! parameter names, units and defaults of `docs/materials.md`.
//!
//! Colour parameters that may vary over a surface are [`TextureDesc`]s
//! (a constant or an image at the surface's texture coordinates); the
//! others are constants. Mixtures and the `two_sided` wrapper refer to
//! other materials by name or inline ([`MaterialRef`]); names are resolved
//! when the scene is built.

use crate::bxdf::{Fresnel, Masking};
use crate::color::Rgb;

use super::desc::{MaterialDesc, TextureDesc};
use super::error::Loc;

/// Another material, named or written inline (mixture components, the
/// `two_sided` wrapper).
#[derive(Clone, Debug, PartialEq)]
pub enum MaterialRef {
    /// A `[materials.<name>]` of the scene.
    Named {
        /// The name.
        name: String,
        /// Where it is referred to.
        loc: Loc,
    },
    /// A material table written in place.
    Inline(Box<MaterialDesc>),
}

/// The material kinds, with every parameter (see `docs/materials.md`).
#[derive(Clone, Debug, PartialEq)]
pub enum MaterialKind {
    /// Lambertian: f = reflectance / π.
    Diffuse {
        /// Albedo ρ ∈ [0, 1]³.
        reflectance: TextureDesc,
    },
    /// Perfect mirror (delta lobe, F = 1).
    Mirror {
        /// Reflected fraction ∈ [0, 1]³.
        reflectance: TextureDesc,
    },
    /// Smooth conductor (delta lobe, conductor Fresnel).
    Conductor {
        /// Real part of the relative index, per channel.
        eta: Rgb,
        /// Extinction coefficient, per channel.
        k: Rgb,
        /// Scale on the reflection ∈ [0, 1]³.
        specular_reflectance: TextureDesc,
    },
    /// Smooth dielectric (glass): Fresnel-weighted reflection and
    /// refraction.
    Dielectric {
        /// Relative index η = η_inside / η_outside.
        eta: f32,
        /// Scale on the reflected part.
        specular_reflectance: Rgb,
        /// Scale on the refracted part.
        specular_transmittance: Rgb,
    },
    /// Blinn microfacet lobe (Torrance–Sparrow), exponent n.
    Glossy {
        /// Blinn exponent n (MTL `Ns`).
        exponent: f32,
        /// Scale ∈ [0, 1]³ (MTL `Ks`).
        specular_reflectance: TextureDesc,
        /// Fresnel term.
        fresnel: Fresnel,
    },
    /// Ashikhmin–Shirley anisotropic Phong microfacet lobe.
    AnisotropicPhong {
        /// Exponent eₓ along the tangent (∂p/∂u).
        exponent_u: f32,
        /// Exponent e_y along the bitangent.
        exponent_v: f32,
        /// Scale ∈ [0, 1]³.
        specular_reflectance: TextureDesc,
        /// Fresnel term.
        fresnel: Fresnel,
    },
    /// Ashikhmin–Shirley coupled diffuse substrate and glossy coat.
    AshikhminShirley {
        /// Substrate reflectance R_d.
        diffuse_reflectance: TextureDesc,
        /// Coat reflectance at normal incidence R_s.
        specular_reflectance: TextureDesc,
        /// Exponent along the tangent.
        exponent_u: f32,
        /// Exponent along the bitangent.
        exponent_v: f32,
    },
    /// GGX microfacet conductor.
    RoughConductor {
        /// GGX α along the tangent (after `remap_roughness`).
        alpha_u: f32,
        /// GGX α along the bitangent.
        alpha_v: f32,
        /// Real part of the relative index, per channel.
        eta: Rgb,
        /// Extinction coefficient, per channel.
        k: Rgb,
        /// Scale on the reflection ∈ [0, 1]³.
        specular_reflectance: TextureDesc,
        /// Shadowing–masking form.
        masking: Masking,
    },
    /// GGX microfacet dielectric (Walter et al. 2007).
    RoughDielectric {
        /// GGX α along the tangent (after `remap_roughness`).
        alpha_u: f32,
        /// GGX α along the bitangent.
        alpha_v: f32,
        /// Relative index η.
        eta: f32,
        /// Scale on the reflected part.
        specular_reflectance: Rgb,
        /// Scale on the refracted part.
        specular_transmittance: Rgb,
        /// Shadowing–masking form.
        masking: Masking,
    },
    /// The sum of 1–4 lobes, sampled by weight (nested mixtures flatten).
    Mixture {
        /// The components.
        components: Vec<MaterialRef>,
        /// Selection probabilities (normalised); `None` = ∝ nominal albedo.
        weights: Option<Vec<f32>>,
    },
    /// Another material, made two-sided (Mitsuba's `twosided`).
    TwoSided {
        /// The material.
        material: MaterialRef,
    },
    /// Scatters nothing (black; emitters without a material).
    None,
}

impl MaterialKind {
    /// The scene-file `type` name.
    pub fn type_name(&self) -> &'static str {
        match self {
            MaterialKind::Diffuse { .. } => "diffuse",
            MaterialKind::Mirror { .. } => "mirror",
            MaterialKind::Conductor { .. } => "conductor",
            MaterialKind::Dielectric { .. } => "dielectric",
            MaterialKind::Glossy { .. } => "glossy",
            MaterialKind::AnisotropicPhong { .. } => "anisotropic_phong",
            MaterialKind::AshikhminShirley { .. } => "ashikhmin_shirley",
            MaterialKind::RoughConductor { .. } => "rough_conductor",
            MaterialKind::RoughDielectric { .. } => "rough_dielectric",
            MaterialKind::Mixture { .. } => "mixture",
            MaterialKind::TwoSided { .. } => "two_sided",
            MaterialKind::None => "none",
        }
    }

    /// The diffuse material of reflectance `c`.
    pub fn diffuse(c: Rgb) -> MaterialKind {
        MaterialKind::Diffuse {
            reflectance: TextureDesc::Constant(c),
        }
    }
}
