//! Runtime materials: a [`MaterialDesc`] compiled into lobe templates
//! whose texturable colours are evaluated per hit, giving a `Copy`
//! [`Bxdf`] with no allocation.
//!
//! A material without image textures is built once, at load time, and
//! [`Material::bxdf`] returns a copy of it; a textured one rebuilds its
//! (at most [`MAX_COMPONENTS`]) lobes from the texture values at the hit's
//! texture coordinates — a few constructor calls, no heap traffic.
//! Mixture weights are fixed at load time (explicit, or ∝ each lobe's
//! nominal albedo at the textures' average), so they do not vary with
//! the texture.
//!
//! Texturable parameters (an image file name instead of a colour):
//! `diffuse.reflectance`, `mirror.reflectance`, the
//! `specular_reflectance` of `conductor`, `glossy`, `anisotropic_phong`
//! and `rough_conductor`, and both reflectances of `ashikhmin_shirley`.
//! Dielectrics take constant colours (their scales are usually 1).

use glam::Vec2;

use super::desc::{MaterialDesc, MaterialKind, TextureDesc};
use super::error::{Loc, SceneError};
use super::material_desc::MaterialRef;
use super::texture::Texture;
use crate::bxdf::{
    AnisotropicPhong, AshikhminShirley, Blinn, Bxdf, BxdfError, Fresnel, Lambert, Lobe,
    MAX_COMPONENTS, Masking, MicrofacetDistribution, MicrofacetReflection, Mixture,
    RoughDielectric, Sidedness, SmoothDielectric, SpecularReflection, TrowbridgeReitz,
};
use crate::color::Rgb;

/// One lobe with its texturable colours.
#[derive(Clone, Debug)]
pub(crate) enum LobeTemplate {
    /// No texturable parameter (dielectrics).
    Fixed(Lobe),
    /// Lambert of the texture's reflectance.
    Lambert(Texture),
    /// A delta reflection with a colour scale.
    Specular {
        /// Fresnel term.
        fresnel: Fresnel,
        /// Scale.
        scale: Texture,
    },
    /// A microfacet reflection lobe with a colour scale.
    Microfacet {
        /// The distribution.
        distribution: MicrofacetDistribution,
        /// Fresnel term.
        fresnel: Fresnel,
        /// Masking form.
        masking: Masking,
        /// Scale.
        scale: Texture,
    },
    /// Ashikhmin–Shirley's coupled model.
    AshikhminShirley {
        /// R_d.
        rd: Texture,
        /// R_s.
        rs: Texture,
        /// Exponents.
        e: (f32, f32),
    },
}

/// How a texture reaches a value: per hit, or (for validation and
/// weights) a fixed stand-in.
#[derive(Clone, Copy)]
enum Eval {
    At(Vec2),
    Average,
}

fn tex(t: &Texture, e: Eval) -> Rgb {
    match e {
        Eval::At(uv) => t.eval(uv),
        Eval::Average => t.average(),
    }
}

impl LobeTemplate {
    fn build(&self, e: Eval) -> Result<Lobe, BxdfError> {
        Ok(match self {
            LobeTemplate::Fixed(l) => *l,
            LobeTemplate::Lambert(r) => Lambert::new(tex(r, e))?.into(),
            LobeTemplate::Specular { fresnel, scale } => {
                SpecularReflection::new(*fresnel, tex(scale, e))?.into()
            }
            LobeTemplate::Microfacet {
                distribution,
                fresnel,
                masking,
                scale,
            } => MicrofacetReflection::new(*distribution, *fresnel, tex(scale, e))?
                .with_masking(*masking)
                .into(),
            LobeTemplate::AshikhminShirley {
                rd,
                rs,
                e: (ex, ey),
            } => AshikhminShirley::new(tex(rd, e), tex(rs, e), *ex, *ey)?.into(),
        })
    }

    fn is_textured(&self) -> bool {
        let image = |t: &Texture| matches!(t, Texture::Image { .. });
        match self {
            LobeTemplate::Fixed(_) => false,
            LobeTemplate::Lambert(t)
            | LobeTemplate::Specular { scale: t, .. }
            | LobeTemplate::Microfacet { scale: t, .. } => image(t),
            LobeTemplate::AshikhminShirley { rd, rs, .. } => image(rd) || image(rs),
        }
    }

    fn is_anisotropic(&self) -> bool {
        match self {
            LobeTemplate::Microfacet { distribution, .. } => match distribution {
                MicrofacetDistribution::Blinn(_) => false,
                MicrofacetDistribution::AnisotropicPhong(d) => {
                    let (ex, ey) = d.exponents();
                    ex != ey
                }
                MicrofacetDistribution::TrowbridgeReitz(d) => {
                    let (ax, ay) = d.alpha();
                    ax != ay
                }
            },
            LobeTemplate::AshikhminShirley { e: (ex, ey), .. } => ex != ey,
            _ => false,
        }
    }
}

/// Where a material's lobes come from, as [`compile`] finds them.
pub(crate) struct Compiled {
    /// Lobes with their explicit weights, flattened.
    pub lobes: Vec<(Option<f32>, LobeTemplate)>,
    /// Whether a `two_sided` wrapper was met on the way.
    pub two_sided: bool,
}

/// Why [`compile`] failed: a parameter the BxDF refused (the caller knows
/// which key it came from), or a scene-level problem with its location.
#[derive(Debug)]
pub(crate) enum CompileError {
    /// A BxDF constructor refused a parameter.
    Bxdf(BxdfError),
    /// Unknown name, cycle, missing texture, nested weighted mixture.
    Scene(SceneError),
}

impl From<BxdfError> for CompileError {
    fn from(e: BxdfError) -> Self {
        CompileError::Bxdf(e)
    }
}

impl From<SceneError> for CompileError {
    fn from(e: SceneError) -> Self {
        CompileError::Scene(e)
    }
}

/// A texture source for [`compile`]: loads images, or (when only
/// validating) stands in a constant.
pub(crate) type TextureSource<'a> = dyn FnMut(&TextureDesc) -> Result<Texture, SceneError> + 'a;

/// A name resolver for [`compile`]: the scene material of that name;
/// fails for unknown names and cycles.
pub(crate) type NameSource<'a> = dyn FnMut(&str, &Loc) -> Result<MaterialDesc, SceneError> + 'a;

/// Turns a material description into lobe templates, appended to `out`.
pub(crate) fn compile(
    desc: &MaterialDesc,
    texture: &mut TextureSource<'_>,
    named: &mut NameSource<'_>,
    out: &mut Compiled,
) -> Result<(), CompileError> {
    let mut push = |t: LobeTemplate| out.lobes.push((None, t));
    match &desc.kind {
        MaterialKind::Diffuse { reflectance } => push(LobeTemplate::Lambert(texture(reflectance)?)),
        MaterialKind::Mirror { reflectance } => push(LobeTemplate::Specular {
            fresnel: Fresnel::One,
            scale: texture(reflectance)?,
        }),
        MaterialKind::Conductor {
            eta,
            k,
            specular_reflectance,
        } => push(LobeTemplate::Specular {
            fresnel: Fresnel::conductor(*eta, *k)?,
            scale: texture(specular_reflectance)?,
        }),
        MaterialKind::Dielectric {
            eta,
            specular_reflectance,
            specular_transmittance,
        } => push(LobeTemplate::Fixed(
            SmoothDielectric::new(*eta, *specular_reflectance, *specular_transmittance)?.into(),
        )),
        MaterialKind::Glossy {
            exponent,
            specular_reflectance,
            fresnel,
        } => push(LobeTemplate::Microfacet {
            distribution: Blinn::new(*exponent)?.into(),
            fresnel: *fresnel,
            masking: Masking::default(),
            scale: texture(specular_reflectance)?,
        }),
        MaterialKind::AnisotropicPhong {
            exponent_u,
            exponent_v,
            specular_reflectance,
            fresnel,
        } => push(LobeTemplate::Microfacet {
            distribution: AnisotropicPhong::new(*exponent_u, *exponent_v)?.into(),
            fresnel: *fresnel,
            masking: Masking::default(),
            scale: texture(specular_reflectance)?,
        }),
        MaterialKind::AshikhminShirley {
            diffuse_reflectance,
            specular_reflectance,
            exponent_u,
            exponent_v,
        } => {
            // Validate the exponents once with constant colours.
            AshikhminShirley::new(Rgb::BLACK, Rgb::BLACK, *exponent_u, *exponent_v)?;
            push(LobeTemplate::AshikhminShirley {
                rd: texture(diffuse_reflectance)?,
                rs: texture(specular_reflectance)?,
                e: (*exponent_u, *exponent_v),
            })
        }
        MaterialKind::RoughConductor {
            alpha_u,
            alpha_v,
            eta,
            k,
            specular_reflectance,
            masking,
        } => push(LobeTemplate::Microfacet {
            distribution: TrowbridgeReitz::new(*alpha_u, *alpha_v)?.into(),
            fresnel: Fresnel::conductor(*eta, *k)?,
            masking: *masking,
            scale: texture(specular_reflectance)?,
        }),
        MaterialKind::RoughDielectric {
            alpha_u,
            alpha_v,
            eta,
            specular_reflectance,
            specular_transmittance,
            masking,
        } => push(LobeTemplate::Fixed(
            RoughDielectric::new(
                TrowbridgeReitz::new(*alpha_u, *alpha_v)?,
                *eta,
                *specular_reflectance,
                *specular_transmittance,
            )?
            .with_masking(*masking)
            .into(),
        )),
        MaterialKind::Mixture {
            components,
            weights,
        } => {
            for (i, c) in components.iter().enumerate() {
                let first = out.lobes.len();
                let inner = resolve(c, named)?;
                if weights.is_some() && matches!(inner.kind, MaterialKind::Mixture { .. }) {
                    return Err(SceneError::new(
                        desc.loc.clone(),
                        "weights",
                        format!(
                            "component {i} is a mixture: weights apply to lobes, so list its lobes instead"
                        ),
                    )
                    .into());
                }
                compile(&inner, texture, named, out)?;
                if let Some(w) = weights {
                    for l in &mut out.lobes[first..] {
                        l.0 = w.get(i).copied();
                    }
                }
            }
        }
        MaterialKind::TwoSided { material } => {
            out.two_sided = true;
            compile(&resolve(material, named)?, texture, named, out)?;
        }
        MaterialKind::None => {}
    }
    Ok(())
}

fn resolve(r: &MaterialRef, named: &mut NameSource<'_>) -> Result<MaterialDesc, SceneError> {
    match r {
        MaterialRef::Named { name, loc } => named(name, loc),
        MaterialRef::Inline(d) => Ok((**d).clone()),
    }
}

/// The BxDF built from compiled lobes, with textures stood in by their
/// average (what load-time validation and mixture weights use). `None`
/// for a material with no lobe.
pub(crate) fn bxdf_at_average(c: &Compiled) -> Result<Option<Bxdf>, BxdfError> {
    let mut lobes = [Lobe::Lambert(Lambert::new(Rgb::BLACK)?); MAX_COMPONENTS];
    if c.lobes.len() > MAX_COMPONENTS {
        return Err(BxdfError::MixtureSize {
            count: c.lobes.len(),
            max: MAX_COMPONENTS,
        });
    }
    for (slot, (_, t)) in lobes.iter_mut().zip(&c.lobes) {
        *slot = t.build(Eval::Average)?;
    }
    combine(&lobes[..c.lobes.len()], &explicit_weights(c))
}

fn explicit_weights(c: &Compiled) -> Option<Vec<f32>> {
    c.lobes.iter().map(|(w, _)| *w).collect()
}

fn combine(lobes: &[Lobe], weights: &Option<Vec<f32>>) -> Result<Option<Bxdf>, BxdfError> {
    match (lobes, weights) {
        ([], _) => Ok(None),
        ([one], None) => Ok(Some(Bxdf::Lobe(*one))),
        (_, None) => {
            let bxdfs: Vec<Bxdf> = lobes.iter().map(|&l| Bxdf::Lobe(l)).collect();
            Ok(Some(Mixture::new(&bxdfs)?.into()))
        }
        (_, Some(w)) => {
            let pairs: Vec<(f32, Lobe)> = w.iter().copied().zip(lobes.iter().copied()).collect();
            Ok(Some(Mixture::with_weights(&pairs)?.into()))
        }
    }
}

/// What a material evaluates to per hit. The fixed BxDF is kept inline
/// (one per material, borrowed per hit by [`Material::bxdf_ref`]) rather
/// than boxed, to save a pointer chase on every hit.
#[derive(Clone, Debug)]
#[allow(clippy::large_enum_variant)]
enum Model {
    /// Scatters nothing.
    None,
    /// Built once (no image texture).
    Fixed(Bxdf),
    /// Rebuilt per hit from the texture values; `weights` fixed (one per
    /// lobe, normalised) when there are several lobes.
    Textured {
        lobes: Vec<LobeTemplate>,
        weights: [f32; MAX_COMPONENTS],
    },
}

/// A material ready to shade hits.
#[derive(Clone, Debug)]
pub struct Material {
    /// Its name (scene or MTL).
    pub name: String,
    /// The description it was built from.
    pub desc: MaterialDesc,
    /// One- or two-sided reflection.
    pub sidedness: Sidedness,
    model: Model,
    anisotropic: bool,
}

impl Material {
    /// The material `name` from compiled lobes; fails if the lobes cannot
    /// be combined (too many, bad weights).
    pub(crate) fn new(
        name: &str,
        desc: &MaterialDesc,
        compiled: Compiled,
    ) -> Result<Material, BxdfError> {
        let sidedness = if desc.two_sided || compiled.two_sided {
            Sidedness::TwoSided
        } else {
            Sidedness::OneSided
        };
        let average = bxdf_at_average(&compiled)?;
        let anisotropic = compiled.lobes.iter().any(|(_, t)| t.is_anisotropic());
        let textured = compiled.lobes.iter().any(|(_, t)| t.is_textured());
        let model = match average {
            None => Model::None,
            Some(b) if !textured => Model::Fixed(b),
            Some(b) => {
                let mut weights = [0.0; MAX_COMPONENTS];
                match &b {
                    Bxdf::Mixture(m) => weights[..m.weights().len()].copy_from_slice(m.weights()),
                    Bxdf::Lobe(_) => weights[0] = 1.0,
                }
                Model::Textured {
                    lobes: compiled.lobes.into_iter().map(|(_, t)| t).collect(),
                    weights,
                }
            }
        };
        Ok(Material {
            name: name.to_string(),
            desc: desc.clone(),
            sidedness,
            model,
            anisotropic,
        })
    }

    /// The BxDF at texture coordinates `uv`; `None` if the material
    /// scatters nothing (or a texture value is out of range, which the
    /// loader prevents).
    #[inline]
    pub fn bxdf(&self, uv: Vec2) -> Option<Bxdf> {
        match &self.model {
            Model::None => None,
            Model::Fixed(b) => Some(*b),
            Model::Textured { lobes, weights } => {
                let filler = Lobe::Lambert(Lambert::new(Rgb::BLACK).ok()?);
                let mut pairs = [(0.0, filler); MAX_COMPONENTS];
                for (i, t) in lobes.iter().enumerate() {
                    pairs[i] = (weights[i], t.build(Eval::At(uv)).ok()?);
                }
                match &pairs[..lobes.len()] {
                    [(_, one)] => Some(Bxdf::Lobe(*one)),
                    many => Mixture::with_weights(many).ok().map(Bxdf::Mixture),
                }
            }
        }
    }

    /// The BxDF at `uv` as [`Material::bxdf`] gives it, without copying
    /// a fixed one: a reference into the material, or — for a textured
    /// material — the BxDF built into `scratch`, which the result then
    /// borrows. Per-hit BSDFs borrow their BxDF this way (a BxDF is up to
    /// ~250 bytes; copying it per hit was measurable).
    #[inline]
    pub fn bxdf_ref<'a>(&'a self, uv: Vec2, scratch: &'a mut Option<Bxdf>) -> Option<&'a Bxdf> {
        match self.fixed_bxdf() {
            Some(b) => Some(b),
            None => Some(scratch.insert(self.bxdf(uv)?)),
        }
    }

    /// The BxDF when it is the same at every point (no image texture).
    #[inline]
    pub fn fixed_bxdf(&self) -> Option<&Bxdf> {
        match &self.model {
            Model::Fixed(b) => Some(b),
            _ => None,
        }
    }

    /// Whether the material scatters at all.
    pub fn scatters(&self) -> bool {
        !matches!(self.model, Model::None)
    }

    /// Whether the back side reflects like the front.
    pub fn two_sided(&self) -> bool {
        self.sidedness == Sidedness::TwoSided
    }

    /// Whether some lobe is anisotropic (then a tangent orients it).
    #[inline]
    pub fn is_anisotropic(&self) -> bool {
        self.anisotropic
    }

    /// A colour summary for albedo AOVs: the BxDF's nominal albedo at
    /// `uv` (see [`crate::bxdf::Lobe::nominal_albedo`]).
    pub fn albedo(&self, uv: Vec2) -> Rgb {
        self.bxdf(uv).map_or(Rgb::BLACK, |b| b.nominal_albedo())
    }
}
