//! OBJ/MTL materials mapped to ember's descriptions.
//!
//! As `docs/materials.md` tabulates it:
//!
//! | MTL | ember |
//! | --- | --- |
//! | `illum 0`, `1`; `illum 2` with `Ks` black | `diffuse` of `Kd` (`map_Kd` × `Kd`, at the `vt` coordinates) |
//! | `illum 2` (or absent) with `Ks` | `mixture` of `diffuse` `Kd'` and `glossy` (Blinn, exponent `Ns`, 10 if absent; F = 1) of `Ks'` |
//! | `illum 3`, `5` with `Ks` | `mixture` of `diffuse` `Kd'` and `mirror` `Ks'` (5's Fresnel approximated, said once) |
//! | `illum 4`, `6`, `7` | `dielectric` of index `Ni` (1.5 if absent), transmittance `Tf` |
//! | `Ke` > 0 | emission: a two-sided area light of radiance `Ke` |
//!
//! Kd' and Ks' are Kd and Ks scaled by 1/max(Kd + Ks) where that exceeds 1
//! in a channel (one warning per file lists them), so the sum's albedo is
//! at most 1. Other `illum` values are treated as 2, with a warning.
//!
//! OBJ materials are two-sided (real OBJ files wind faces inconsistently).
//! Anything else that changes the look and that ember does not model —
//! `map_d` cut-outs, `d` < 1, `Tr`, `Tf`, bump and normal maps, `map_Ks`,
//! `map_Ns`, unknown statements — is reported once per feature as a
//! warning. `Ka`/`map_Ka` (ambient) have no physical meaning and are
//! ignored silently.

use std::path::{Path, PathBuf};

use super::desc::{EmissionDesc, MaterialDesc, MaterialKind, MaterialRef, TextureDesc};
use super::error::{Loc, Warnings, resolve_relative};
use crate::bxdf::Fresnel;
use crate::color::Rgb;

/// An MTL material as ember reads it.
#[derive(Clone, Debug, PartialEq)]
pub struct MtlMaterial {
    /// The `newmtl` name.
    pub name: String,
    /// The material.
    pub desc: MaterialDesc,
    /// `Ke` emission, if any.
    pub emission: Option<EmissionDesc>,
}

/// The line of `newmtl <name>` in each of `files` (for locations).
fn find_definition(files: &[PathBuf], name: &str) -> Loc {
    for f in files {
        if let Ok(text) = std::fs::read_to_string(f) {
            for (i, line) in text.lines().enumerate() {
                let mut w = line.split_whitespace();
                if w.next() == Some("newmtl") && line.trim_start()[6..].trim() == name {
                    return Loc::line(f, i as u32 + 1);
                }
            }
        }
    }
    Loc::file(files.first().map_or(Path::new("(mtl)"), |p| p.as_path()))
}

/// `path`, or a file in its folder whose name matches it ignoring ASCII
/// case (MTL files written on Windows name `SP_LUK.JPG` for `sp_luk.JPG`).
fn find_case_insensitive(path: PathBuf) -> PathBuf {
    if path.is_file() {
        return path;
    }
    let (Some(dir), Some(name)) = (path.parent(), path.file_name()) else {
        return path;
    };
    let wanted = name.to_string_lossy().to_ascii_lowercase();
    let found = std::fs::read_dir(dir).ok().and_then(|entries| {
        entries
            .flatten()
            .find(|e| e.file_name().to_string_lossy().to_ascii_lowercase() == wanted)
            .map(|e| e.path())
    });
    found.unwrap_or(path)
}

fn rgb(c: Option<[f32; 3]>) -> Option<Rgb> {
    c.map(Rgb::from_array)
        .filter(|c| c.is_finite())
        .map(|c| c.clamp(0.0, f32::MAX))
}

fn unmodelled(m: &tobj::Material) -> Vec<&'static str> {
    let mut f = Vec::new();
    if m.dissolve_texture.is_some() {
        f.push("map_d (cut-out masks)");
    }
    if m.dissolve.is_some_and(|d| d < 1.0) {
        f.push("d < 1 (transparency)");
    }
    if m.normal_texture.is_some() {
        f.push("bump / normal maps");
    }
    if m.specular_texture.is_some() {
        f.push("map_Ks (specular textures)");
    }
    if m.shininess_texture.is_some() {
        f.push("map_Ns (shininess textures)");
    }
    for (k, v) in &m.unknown_param {
        let no_op = match k.as_str() {
            "Tr" => v.trim().parse::<f32>().is_ok_and(|t| t == 0.0),
            "Tf" => v
                .split_whitespace()
                .all(|t| t.parse::<f32>().is_ok_and(|t| t == 1.0)),
            "map_bump" | "bump" | "map_Bump" | "norm" => {
                f.push("bump / normal maps");
                continue;
            }
            _ => false,
        };
        if !no_op {
            f.push(match k.as_str() {
                "Tr" => "Tr (transparency)",
                "Tf" => "Tf (transmission filter)",
                "Pr" | "Pm" | "Ps" | "Pc" | "Pcr" | "aniso" | "anisor" => {
                    "PBR extensions (Pr, Pm, …)"
                }
                "disp" => "disp (displacement)",
                "decal" => "decal",
                "refl" => "refl (reflection maps)",
                _ => "other unknown MTL statements",
            });
        }
    }
    f
}

/// Maps the `tobj` materials of an OBJ to ember's, warning once per
/// unmodelled feature and once per file for the albedo scaling. Textures
/// are found relative to the first `.mtl` file's folder (the OBJ's folder
/// for a plain `mtllib`).
pub fn map_materials(
    materials: &[tobj::Material],
    mtl_files: &[PathBuf],
    warnings: &mut Warnings,
) -> Vec<MtlMaterial> {
    let base = mtl_files.first().cloned().unwrap_or_default();
    let mut scaled = Vec::new();
    let mapped = materials
        .iter()
        .map(|m| map_material(m, &base, mtl_files, warnings, &mut scaled))
        .collect();
    if !scaled.is_empty() {
        warnings.push(format!(
            "{}: {} material(s) with Kd + Ks above 1 scaled down by 1/max(Kd + Ks) to conserve energy: {}",
            base.display(),
            scaled.len(),
            scaled.join(", ")
        ));
    }
    mapped
}

/// `Tf` (transmission filter) as a colour in [0, 1], if given.
fn transmission_filter(m: &tobj::Material) -> Option<Rgb> {
    let v: Vec<f32> = m
        .unknown_param
        .get("Tf")?
        .split_whitespace()
        .filter_map(|t| t.parse().ok())
        .collect();
    let c = match v.as_slice() {
        [g] => Rgb::gray(*g),
        [r, g, b, ..] => Rgb::new(*r, *g, *b),
        _ => return None,
    };
    c.is_finite().then(|| c.clamp(0.0, 1.0))
}

fn map_material(
    m: &tobj::Material,
    base: &Path,
    files: &[PathBuf],
    warnings: &mut Warnings,
    scaled: &mut Vec<String>,
) -> MtlMaterial {
    let loc = find_definition(files, &m.name);
    let illum = m.illumination_model.unwrap_or(2);
    let dielectric = matches!(illum, 4 | 6 | 7);
    for feature in unmodelled(m) {
        if dielectric && feature.starts_with("Tf") {
            continue;
        }
        warnings.push(format!(
            "{}: MTL feature not modelled, ignored: {feature}",
            base.display()
        ));
    }
    if illum > 7 {
        warnings.push(format!(
            "{}: MTL feature not modelled, ignored: illum {illum} (treated as illum 2)",
            base.display()
        ));
    }
    if illum == 5 {
        warnings.push(format!(
            "{}: MTL illum 5 (Fresnel reflection) approximated by illum 3's mirror",
            base.display()
        ));
    }
    let mut kd = rgb(m.diffuse).unwrap_or(Rgb::gray(0.8));
    let mut ks = rgb(m.specular).unwrap_or(Rgb::BLACK);
    let texture_path = m
        .diffuse_texture
        .as_deref()
        .map(|t| find_case_insensitive(resolve_relative(base, t.trim())));
    let texture_path = match texture_path {
        Some(p) if p.is_file() => Some(p),
        Some(p) => {
            warnings.push(format!(
                "{loc}: material \"{}\": texture {} not found; using Kd",
                m.name,
                p.display()
            ));
            None
        }
        None => None,
    };
    let kind = if dielectric {
        MaterialKind::Dielectric {
            eta: m
                .optical_density
                .filter(|n| n.is_finite() && *n > 0.0 && *n <= 100.0)
                .unwrap_or(1.5),
            specular_reflectance: Rgb::WHITE,
            specular_transmittance: transmission_filter(m).unwrap_or(Rgb::WHITE),
        }
    } else {
        // illum 0/1 have no highlight; 2 (and unknown) a Blinn lobe; 3/5 a
        // mirror. Kd + Ks ≤ 1 keeps the sum's albedo ≤ 1.
        let specular = !ks.is_black() && matches!(illum, 2..=3 | 5 | 8..);
        let total = if specular {
            (kd + ks).max_channel()
        } else {
            kd.max_channel()
        };
        if total > 1.0 {
            let s = 1.0 / total;
            scaled.push(format!(
                "\"{}\" ({} = {total:.3}, {loc})",
                m.name,
                if specular { "Kd + Ks" } else { "Kd" }
            ));
            kd *= s;
            ks *= s;
        }
        let diffuse = MaterialDesc {
            kind: MaterialKind::Diffuse {
                reflectance: match texture_path {
                    Some(path) => TextureDesc::Image {
                        path,
                        scale: kd,
                        loc: loc.clone(),
                    },
                    None => TextureDesc::Constant(kd),
                },
            },
            two_sided: true,
            loc: loc.clone(),
        };
        if specular {
            let lobe = if illum == 3 || illum == 5 {
                MaterialKind::Mirror {
                    reflectance: TextureDesc::Constant(ks),
                }
            } else {
                MaterialKind::Glossy {
                    exponent: m
                        .shininess
                        .filter(|n| n.is_finite())
                        .unwrap_or(10.0)
                        .max(0.0),
                    specular_reflectance: TextureDesc::Constant(ks),
                    fresnel: Fresnel::One,
                }
            };
            let specular = MaterialDesc {
                kind: lobe,
                two_sided: true,
                loc: loc.clone(),
            };
            MaterialKind::Mixture {
                components: vec![
                    MaterialRef::Inline(Box::new(diffuse)),
                    MaterialRef::Inline(Box::new(specular)),
                ],
                weights: None,
            }
        } else {
            diffuse.kind
        }
    };
    let emission = rgb(m.emissive)
        .filter(|e| !e.is_black())
        .map(|radiance| EmissionDesc {
            radiance,
            two_sided: true,
            sampling: super::schema_light::DEFAULT_AREA_SAMPLING,
            loc: loc.clone(),
        });
    MtlMaterial {
        name: m.name.clone(),
        desc: MaterialDesc {
            kind,
            two_sided: true,
            loc,
        },
        emission,
    }
}
