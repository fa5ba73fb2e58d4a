//! `[[light]]` tables and shape `emission`: the lights of `src/light/`,
//! keys and defaults as `docs/lights.md` names them.
//!
//! Each light is built here once with a 1 × 1 stand-in for its image, by
//! the constructor the renderer calls, so a parameter the light refuses
//! ([`crate::light::LightError`]) is reported at its key's line. Images are
//! loaded when the scene is built; their errors name the `filename` key.

use std::path::{Path, PathBuf};

use glam::{Affine3A, Vec3};

use super::desc::{EmissionDesc, LightDesc, LightKind};
use super::error::{Loc, SceneError, resolve_relative};
use super::schema::read_transform;
use super::toml_reader::{Table, Value};
use crate::color::Rgb;
use crate::light::{AreaSampling, GoniometricSampling, LightError, ProjectionSampling, RgbImage};

/// How emissive meshes and rectangles are sampled unless `sampling` says
/// otherwise (measured on the Cornell box: see `docs/lights.md`).
pub const DEFAULT_AREA_SAMPLING: AreaSampling = AreaSampling::Area;

const TYPES: &str = "point, spot, projection, goniometric, directional, constant or envmap";

/// Reads one `[[light]]` table.
pub(crate) fn read_light(t: &Table<'_, '_>, scene: &Path) -> Result<LightDesc, SceneError> {
    let ty = t.require("type")?;
    let to_world = match t.get("to_world") {
        Some(v) => Affine3A::from_mat4(read_transform(&v)?.matrix()),
        None => Affine3A::IDENTITY,
    };
    let mut file_loc = None;
    let mut filename = |t: &Table<'_, '_>| -> Result<PathBuf, SceneError> {
        let f = t.require("filename")?;
        let path = resolve_relative(scene, f.as_str()?);
        if !path.is_file() {
            return Err(f.error(format!("image file {} not found", path.display())));
        }
        file_loc = Some(f.loc());
        Ok(path)
    };
    let (kind, keys): (LightKind, &[&str]) = match ty.as_str()? {
        "point" => (
            LightKind::Point {
                position: to_world.transform_point3(t.vec3("position")?.unwrap_or(Vec3::ZERO)),
                intensity: rgb_or(t, "intensity", 1.0)?,
            },
            &["position", "intensity"],
        ),
        "spot" => (
            LightKind::Spot {
                to_world,
                intensity: rgb_or(t, "intensity", 1.0)?,
                cone_angle: t.f32("cone_angle")?.unwrap_or(30.0),
                cone_delta: t.f32("cone_delta")?.unwrap_or(5.0),
            },
            &["intensity", "cone_angle", "cone_delta"],
        ),
        "projection" => (
            LightKind::Projection {
                to_world,
                filename: filename(t)?,
                fov: t.f32("fov")?.unwrap_or(90.0),
                scale: t.f32("scale")?.unwrap_or(1.0),
                sampling: match choice(t, "sampling", &["image", "cone"])? {
                    1 => ProjectionSampling::Cone,
                    _ => ProjectionSampling::Image,
                },
            },
            &["filename", "fov", "scale", "sampling"],
        ),
        "goniometric" => (
            LightKind::Goniometric {
                to_world,
                filename: filename(t)?,
                scale: t.f32("scale")?.unwrap_or(1.0),
                sampling: match choice(t, "sampling", &["map", "uniform"])? {
                    1 => GoniometricSampling::UniformSphere,
                    _ => GoniometricSampling::Map,
                },
            },
            &["filename", "scale", "sampling"],
        ),
        "directional" => {
            let d = match t.get("direction") {
                Some(d) => d.as_vec3()?,
                None => Vec3::NEG_Y,
            };
            let direction = to_world
                .transform_vector3(d)
                .try_normalize()
                .ok_or_else(|| t.error_at("direction", "the direction is zero"))?;
            (
                LightKind::Directional {
                    direction,
                    irradiance: rgb_or(t, "irradiance", 1.0)?,
                },
                &["direction", "irradiance"],
            )
        }
        "constant" => (
            LightKind::Constant {
                radiance: rgb_or(t, "radiance", 1.0)?,
            },
            &["radiance"],
        ),
        "envmap" => (
            LightKind::EnvMap {
                filename: filename(t)?,
                scale: t.f32("scale")?.unwrap_or(1.0),
                to_world,
            },
            &["filename", "scale"],
        ),
        other => {
            return Err(ty.error(format!("unknown light type \"{other}\" (expected {TYPES})")));
        }
    };
    let mut accepted = vec!["type", "to_world"];
    accepted.extend_from_slice(keys);
    t.finish(&accepted)?;
    let desc = LightDesc {
        kind,
        loc: t.loc(),
        file_loc,
    };
    // Validate with the constructor (a stand-in image: the file is read at
    // build time).
    let stand_in = RgbImage::constant(1, 1, Rgb::WHITE).map_err(|e| t.error(e.to_string()))?;
    super::lights::build_light(&desc, || Ok(stand_in.clone())).map_err(|e| light_error(t, e))?;
    Ok(desc)
}

/// A light error at the key it names (the table otherwise).
pub(crate) fn light_error(t: &Table<'_, '_>, e: LightError) -> SceneError {
    match &e {
        LightError::InvalidParameter { name, .. } => t.error_at(name, e.to_string()),
        _ => t.error(e.to_string()),
    }
}

/// The same for a light whose table is gone (build time): at `loc`,
/// keyed `key`.
pub(crate) fn light_error_at(loc: &Loc, key: &str, e: LightError) -> SceneError {
    SceneError::new(loc.clone(), key, e.to_string())
}

fn rgb_or(t: &Table<'_, '_>, key: &str, default: f32) -> Result<Rgb, SceneError> {
    match t.get(key) {
        Some(v) => v.as_rgb(),
        None => Ok(Rgb::gray(default)),
    }
}

/// The index of `key`'s value in `options` (0 when absent).
fn choice(t: &Table<'_, '_>, key: &str, options: &[&str]) -> Result<usize, SceneError> {
    let Some(v) = t.get(key) else { return Ok(0) };
    let s = v.as_str()?;
    options.iter().position(|o| *o == s).ok_or_else(|| {
        v.error(format!(
            "unknown {key} \"{s}\" (expected {})",
            options.join(" or ")
        ))
    })
}

/// A shape's `emission`: a radiance, or `{ radiance, two_sided, sampling }`.
pub(crate) fn read_emission(v: &Value<'_, '_>) -> Result<EmissionDesc, SceneError> {
    if !v.is_table() {
        return Ok(EmissionDesc {
            radiance: v.as_rgb()?,
            two_sided: false,
            sampling: DEFAULT_AREA_SAMPLING,
            loc: v.loc(),
        });
    }
    let t = v.as_table()?;
    let radiance = rgb_or(&t, "radiance", 1.0)?;
    let two_sided = t.bool("two_sided")?.unwrap_or(false);
    let sampling = match t.get("sampling") {
        None => DEFAULT_AREA_SAMPLING,
        Some(_) => match choice(&t, "sampling", &["area", "spherical"])? {
            1 => AreaSampling::SphericalTriangle,
            _ => AreaSampling::Area,
        },
    };
    t.finish(&["radiance", "two_sided", "sampling"])?;
    Ok(EmissionDesc {
        radiance,
        two_sided,
        sampling,
        loc: v.loc(),
    })
}
