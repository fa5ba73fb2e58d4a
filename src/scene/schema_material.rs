//! `[materials.<name>]` tables: one `type` per model of `src/bxdf/`, keys
//! as `docs/materials.md` names them.
//!
//! Every material is validated here, with constant stand-ins for its
//! textures, by the same BxDF constructors the renderer calls, so a
//! parameter the model refuses ([`crate::bxdf::BxdfError`]) is reported at
//! its key's line — also for materials no shape uses.

use std::path::Path;

use super::desc::{MaterialDesc, MaterialKind, MaterialRef, TextureDesc};
use super::error::{SceneError, resolve_relative};
use super::material::{CompileError, Compiled, bxdf_at_average, compile};
use super::texture::Texture;
use super::toml_reader::{Table, Value};
use crate::bxdf::{BxdfError, Fresnel, MAX_COMPONENTS, Masking, Metal, RoughnessMapping};
use crate::color::Rgb;

/// The types `type` accepts.
const TYPES: &str = "diffuse, mirror, conductor, dielectric (or glass), glossy, \
                     anisotropic_phong, ashikhmin_shirley, rough_conductor, rough_dielectric, \
                     mixture, two_sided, none";

/// Reads one material table (also used for inline mixture components).
pub(crate) fn read_material(t: &Table<'_, '_>, scene: &Path) -> Result<MaterialDesc, SceneError> {
    let ty = t.str("type")?.unwrap_or_else(|| "diffuse".into());
    let two_sided = t.bool("two_sided")?.unwrap_or(false);
    let scale = match t.get("texture_scale") {
        Some(v) => {
            let s = v.as_rgb()?;
            if s.max_channel() > 1.0 {
                return Err(v.error("a texture_scale above 1 creates energy"));
            }
            s
        }
        None => Rgb::WHITE,
    };
    let r = Reader { t, scene, scale };
    let kind = match ty.as_str() {
        "diffuse" => MaterialKind::Diffuse {
            reflectance: r.texture("reflectance", 0.5)?,
        },
        "mirror" => MaterialKind::Mirror {
            reflectance: r.texture("reflectance", 1.0)?,
        },
        "conductor" => {
            let (eta, k) = r.conductor()?;
            MaterialKind::Conductor {
                eta,
                k,
                specular_reflectance: r.texture("specular_reflectance", 1.0)?,
            }
        }
        "dielectric" | "glass" => MaterialKind::Dielectric {
            eta: r.float("eta", 1.5)?,
            specular_reflectance: r.color("specular_reflectance", 1.0)?,
            specular_transmittance: r.color("specular_transmittance", 1.0)?,
        },
        "glossy" => MaterialKind::Glossy {
            exponent: r.float("exponent", 100.0)?,
            specular_reflectance: r.texture("specular_reflectance", 1.0)?,
            fresnel: r.fresnel()?,
        },
        "anisotropic_phong" => MaterialKind::AnisotropicPhong {
            exponent_u: r.float("exponent_u", 100.0)?,
            exponent_v: r.float("exponent_v", 100.0)?,
            specular_reflectance: r.texture("specular_reflectance", 1.0)?,
            fresnel: r.fresnel()?,
        },
        "ashikhmin_shirley" => MaterialKind::AshikhminShirley {
            diffuse_reflectance: r.texture("diffuse_reflectance", 0.5)?,
            specular_reflectance: r.texture("specular_reflectance", 0.04)?,
            exponent_u: r.float("exponent_u", 100.0)?,
            exponent_v: r.float("exponent_v", 100.0)?,
        },
        "rough_conductor" => {
            let (alpha_u, alpha_v) = r.alpha()?;
            let (eta, k) = r.conductor()?;
            MaterialKind::RoughConductor {
                alpha_u,
                alpha_v,
                eta,
                k,
                specular_reflectance: r.texture("specular_reflectance", 1.0)?,
                masking: r.masking()?,
            }
        }
        "rough_dielectric" => {
            let (alpha_u, alpha_v) = r.alpha()?;
            MaterialKind::RoughDielectric {
                alpha_u,
                alpha_v,
                eta: r.float("eta", 1.5)?,
                specular_reflectance: r.color("specular_reflectance", 1.0)?,
                specular_transmittance: r.color("specular_transmittance", 1.0)?,
                masking: r.masking()?,
            }
        }
        "mixture" => r.mixture()?,
        "two_sided" => MaterialKind::TwoSided {
            material: r.reference(&t.require("material")?)?,
        },
        "none" => MaterialKind::None,
        other => {
            return Err(t.error_at(
                "type",
                format!("unknown material type \"{other}\" (expected one of: {TYPES})"),
            ));
        }
    };
    let mut accepted = vec!["type", "two_sided", "texture_scale"];
    accepted.extend(keys_of(&ty));
    t.finish(&accepted)?;
    let desc = MaterialDesc {
        kind,
        two_sided,
        loc: t.loc(),
    };
    validate(t, &desc)?;
    Ok(desc)
}

/// The keys each type accepts besides `type`, `two_sided` and
/// `texture_scale` (for the "unknown key" message).
fn keys_of(ty: &str) -> Vec<&'static str> {
    const FRESNEL: &[&str] = &["fresnel", "eta", "k", "material", "f0"];
    const ROUGH: &[&str] = &["alpha", "alpha_u", "alpha_v", "remap_roughness", "masking"];
    let (own, extra): (&[&str], &[&str]) = match ty {
        "diffuse" | "mirror" => (&["reflectance"], &[]),
        "conductor" => (&["material", "eta", "k", "specular_reflectance"], &[]),
        "dielectric" | "glass" => (
            &["eta", "specular_reflectance", "specular_transmittance"],
            &[],
        ),
        "glossy" => (&["exponent", "specular_reflectance"], FRESNEL),
        "anisotropic_phong" => (
            &["exponent_u", "exponent_v", "specular_reflectance"],
            FRESNEL,
        ),
        "ashikhmin_shirley" => (
            &[
                "diffuse_reflectance",
                "specular_reflectance",
                "exponent_u",
                "exponent_v",
            ],
            &[],
        ),
        "rough_conductor" => (&["material", "eta", "k", "specular_reflectance"], ROUGH),
        "rough_dielectric" => (
            &["eta", "specular_reflectance", "specular_transmittance"],
            ROUGH,
        ),
        "mixture" => (&["components", "weights"], &[]),
        "two_sided" => (&["material"], &[]),
        _ => (&[], &[]),
    };
    own.iter().chain(extra).copied().collect()
}

/// Builds the BxDF with constant stand-ins for textures (their scale: the
/// texels of an 8-bit image are ≤ 1) and reports what the constructors
/// refuse at the key concerned. Named mixture components are checked when
/// the scene is built.
fn validate(t: &Table<'_, '_>, desc: &MaterialDesc) -> Result<(), SceneError> {
    if matches!(
        desc.kind,
        MaterialKind::Mixture { .. } | MaterialKind::TwoSided { .. }
    ) {
        return Ok(());
    }
    let mut texture = |d: &TextureDesc| {
        Ok(Texture::Constant(match d {
            TextureDesc::Constant(c) => *c,
            TextureDesc::Image { scale, .. } => *scale,
        }))
    };
    let mut named = |name: &str, loc: &super::error::Loc| {
        Err(SceneError::new(
            loc.clone(),
            "",
            format!("unresolved {name}"),
        ))
    };
    let mut c = Compiled {
        lobes: Vec::new(),
        two_sided: false,
    };
    let result = compile(desc, &mut texture, &mut named, &mut c)
        .and_then(|()| bxdf_at_average(&c).map(|_| ()).map_err(CompileError::Bxdf));
    match result {
        Ok(()) => Ok(()),
        Err(CompileError::Scene(e)) => Err(e),
        Err(CompileError::Bxdf(e)) => Err(bxdf_error(t, e)),
    }
}

/// A BxDF error at the key its parameter comes from.
pub(crate) fn bxdf_error(t: &Table<'_, '_>, e: BxdfError) -> SceneError {
    let name = match e {
        BxdfError::InvalidParameter { name, .. } | BxdfError::InvalidColor { name, .. } => name,
        BxdfError::MixtureSize { .. } => "components",
    };
    let candidates: &[&str] = match name {
        "exponent_x" => &["exponent_u"],
        "exponent_y" => &["exponent_v"],
        "alpha_u" => &["alpha_u", "alpha"],
        "alpha_v" => &["alpha_v", "alpha"],
        "weight" => &["weights"],
        "eta" => &["eta", "material"],
        "k" => &["k", "material"],
        _ => return t.error_at(name, e.to_string()),
    };
    let key = candidates
        .iter()
        .find(|k| t.contains(k))
        .copied()
        .unwrap_or(candidates[0]);
    t.error_at(key, e.to_string())
}

/// Typed getters with the defaults of `docs/materials.md`.
struct Reader<'a, 'd, 'i> {
    t: &'a Table<'d, 'i>,
    scene: &'a Path,
    scale: Rgb,
}

impl Reader<'_, '_, '_> {
    fn float(&self, key: &str, default: f32) -> Result<f32, SceneError> {
        Ok(self.t.f32(key)?.unwrap_or(default))
    }

    fn color(&self, key: &str, default: f32) -> Result<Rgb, SceneError> {
        match self.t.get(key) {
            Some(v) => unit_color(&v),
            None => Ok(Rgb::gray(default)),
        }
    }

    /// A colour in [0, 1], or an image: `"file.png"` (times
    /// `texture_scale`) or `{ texture = "file.png", scale = … }`.
    fn texture(&self, key: &str, default: f32) -> Result<TextureDesc, SceneError> {
        let Some(v) = self.t.get(key) else {
            return Ok(TextureDesc::Constant(Rgb::gray(default)));
        };
        if v.is_str() {
            return self.image(&v, self.scale);
        }
        if v.is_table() {
            let t = v.as_table()?;
            let file = t.require("texture")?;
            let scale = match t.get("scale") {
                Some(s) => unit_color(&s)?,
                None => Rgb::WHITE,
            };
            t.finish(&["texture", "scale"])?;
            return self.image(&file, scale);
        }
        Ok(TextureDesc::Constant(unit_color(&v)?))
    }

    fn image(&self, v: &Value<'_, '_>, scale: Rgb) -> Result<TextureDesc, SceneError> {
        let path = resolve_relative(self.scene, v.as_str()?);
        if !path.is_file() {
            return Err(v.error(format!("texture file {} not found", path.display())));
        }
        Ok(TextureDesc::Image {
            path,
            scale,
            loc: v.loc(),
        })
    }

    /// `material = "Au"` (a preset) or `eta` and `k` (RGB); Au by default.
    fn conductor(&self) -> Result<(Rgb, Rgb), SceneError> {
        let preset = self.t.get("material");
        let (eta, k) = (self.t.get("eta"), self.t.get("k"));
        match (preset, eta, k) {
            (Some(m), None, None) => {
                let name = m.as_str()?;
                let metal = Metal::from_symbol(name).ok_or_else(|| {
                    m.error(format!(
                        "unknown metal \"{name}\" (expected one of: {})",
                        Metal::ALL.map(Metal::symbol).join(", ")
                    ))
                })?;
                Ok((metal.eta(), metal.k()))
            }
            (None, None, None) => Ok((Metal::Gold.eta(), Metal::Gold.k())),
            (None, Some(eta), Some(k)) => Ok((eta.as_rgb()?, k.as_rgb()?)),
            (Some(m), _, _) => Err(m.error("give a metal preset or eta and k, not both")),
            (None, Some(v), None) | (None, None, Some(v)) => {
                Err(v.error("a conductor needs both eta and k (or a metal preset)"))
            }
        }
    }

    /// `fresnel = "none" | "dielectric" | "conductor" | "schlick"` with its
    /// parameters (`eta`; `material` or `eta`/`k`; `f0`).
    fn fresnel(&self) -> Result<Fresnel, SceneError> {
        let Some(v) = self.t.get("fresnel") else {
            return Ok(Fresnel::One);
        };
        let err = |e: BxdfError| bxdf_error(self.t, e);
        match v.as_str()? {
            "none" => Ok(Fresnel::One),
            "dielectric" => Fresnel::dielectric(self.float("eta", 1.5)?).map_err(err),
            "conductor" => {
                let (eta, k) = self.conductor()?;
                Fresnel::conductor(eta, k).map_err(err)
            }
            "schlick" => Fresnel::schlick(self.color("f0", 0.04)?).map_err(err),
            other => Err(v.error(format!(
                "unknown fresnel \"{other}\" (expected none, dielectric, conductor or schlick)"
            ))),
        }
    }

    /// `alpha` or both `alpha_u` and `alpha_v` (0.1), through
    /// `remap_roughness`.
    fn alpha(&self) -> Result<(f32, f32), SceneError> {
        let remap = if self.t.bool("remap_roughness")?.unwrap_or(false) {
            RoughnessMapping::SquareRoot
        } else {
            RoughnessMapping::Alpha
        };
        let (a, au, av) = (
            self.t.get("alpha"),
            self.t.get("alpha_u"),
            self.t.get("alpha_v"),
        );
        let (u, v) = match (a, au, av) {
            (Some(a), None, None) => {
                let x = a.as_f32()?;
                (x, x)
            }
            (None, None, None) => (0.1, 0.1),
            (None, Some(u), Some(v)) => (u.as_f32()?, v.as_f32()?),
            (Some(a), _, _) => return Err(a.error("give alpha or alpha_u and alpha_v, not both")),
            (None, Some(x), None) | (None, None, Some(x)) => {
                return Err(x.error("give both alpha_u and alpha_v"));
            }
        };
        for (key, x) in [("alpha_u", u), ("alpha_v", v)] {
            if x < 0.0 {
                let key = if self.t.contains(key) { key } else { "alpha" };
                return Err(self.t.error_at(key, "a roughness must be ≥ 0"));
            }
        }
        Ok((remap.to_alpha(u), remap.to_alpha(v)))
    }

    fn masking(&self) -> Result<Masking, SceneError> {
        let Some(v) = self.t.get("masking") else {
            return Ok(Masking::default());
        };
        match v.as_str()? {
            "height_correlated" => Ok(Masking::HeightCorrelated),
            "separable" => Ok(Masking::Separable),
            other => Err(v.error(format!(
                "unknown masking \"{other}\" (expected height_correlated or separable)"
            ))),
        }
    }

    /// `components = [name or table, …]`, `weights = [w, …]`.
    fn mixture(&self) -> Result<MaterialKind, SceneError> {
        let list = self.t.require("components")?;
        let items = list.as_array()?;
        if items.is_empty() || items.len() > MAX_COMPONENTS {
            return Err(list.error(format!(
                "a mixture takes 1 to {MAX_COMPONENTS} components, got {}",
                items.len()
            )));
        }
        let components = items
            .iter()
            .map(|c| self.reference(c))
            .collect::<Result<Vec<_>, _>>()?;
        let weights = match self.t.get("weights") {
            Some(w) => {
                let ws = w.as_array()?;
                if ws.len() != items.len() {
                    return Err(w.error(format!(
                        "{} weights for {} components",
                        ws.len(),
                        items.len()
                    )));
                }
                let mut out = Vec::with_capacity(ws.len());
                for x in &ws {
                    let v = x.as_f32()?;
                    if v <= 0.0 {
                        return Err(x.error("a weight must be > 0"));
                    }
                    out.push(v);
                }
                Some(out)
            }
            None => None,
        };
        Ok(MaterialKind::Mixture {
            components,
            weights,
        })
    }

    /// A material by name (a string) or inline (a table).
    fn reference(&self, v: &Value<'_, '_>) -> Result<MaterialRef, SceneError> {
        if v.is_table() {
            return Ok(MaterialRef::Inline(Box::new(read_material(
                &v.as_table()?,
                self.scene,
            )?)));
        }
        Ok(MaterialRef::Named {
            name: v.as_str()?.to_string(),
            loc: v.loc(),
        })
    }
}

/// A colour in [0, 1] per channel.
fn unit_color(v: &Value<'_, '_>) -> Result<Rgb, SceneError> {
    let c = v.as_rgb()?;
    if c.max_channel() > 1.0 {
        return Err(v.error("a reflectance above 1 creates energy"));
    }
    Ok(c)
}
