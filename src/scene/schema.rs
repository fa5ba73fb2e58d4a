//! The TOML scene schema: from a document to a [`SceneDesc`].
//!
//! Top-level keys: `[render]` (settings, the same names as the command
//! line), `[camera]`, `[materials.<name>]`, `[[shape]]` and `[[light]]`.
//! `docs/scene-format.md` documents every key; this file (with
//! `schema_material.rs` and `schema_light.rs`) is its implementation, and
//! every error it returns names the file, line, column and dotted key.

use std::path::Path;

use glam::Vec3;

use super::camera::{CameraParams, FovAxis};
use super::desc::*;
use super::error::{SceneError, resolve_relative};
use super::schema_light::{read_emission, read_light};
use super::schema_material::read_material;
use super::toml_reader::{Doc, Table, Value};
use super::transform::Transform;
use crate::render::Settings;

const TOP_KEYS: &[&str] = &["render", "camera", "materials", "shape", "light"];

/// Parses the scene file `file` whose contents are `text`.
pub fn parse_scene(file: &Path, text: &str) -> Result<SceneDesc, SceneError> {
    let doc = Doc::parse(file, text)?;
    let root = doc.root();
    let mut settings = Settings::default();
    if let Some(render) = root.get("render") {
        read_render(&render.as_table()?, &mut settings)?;
    }
    let camera = root
        .get("camera")
        .map(|c| read_camera(&c.as_table()?))
        .transpose()?;
    let mut materials = Vec::new();
    if let Some(m) = root.get("materials") {
        let table = m.as_table()?;
        for name in table.keys() {
            let Some(v) = table.get(&name) else { continue };
            let desc = read_material(&v.as_table()?, file)?;
            materials.push(NamedMaterial { name, desc });
        }
    }
    let mut shapes = Vec::new();
    if let Some(s) = root.get("shape") {
        for (i, v) in s.as_array()?.iter().enumerate() {
            shapes.push(read_shape(&v.as_table()?, i, file)?);
        }
    }
    let mut lights = Vec::new();
    if let Some(l) = root.get("light") {
        for v in l.as_array()? {
            lights.push(read_light(&v.as_table()?, file)?);
        }
    }
    root.finish(TOP_KEYS)?;
    let name = file
        .file_stem()
        .map_or("scene".into(), |s| s.to_string_lossy().into_owned());
    Ok(SceneDesc {
        file: file.to_path_buf(),
        name,
        settings,
        camera,
        materials,
        shapes,
        lights,
    })
}

/// `[render]`: every key goes through [`Settings::set`], so the file and
/// the command line accept the same names and values.
fn read_render(t: &Table<'_, '_>, settings: &mut Settings) -> Result<(), SceneError> {
    for key in t.keys() {
        let Some(v) = t.get(&key) else { continue };
        let text = v.as_setting_text()?;
        settings
            .set(&key, &text)
            .map_err(|e| t.error_at(&key, e.message))?;
    }
    Ok(())
}

fn positive(v: &Value<'_, '_>) -> Result<f32, SceneError> {
    let x = v.as_f32()?;
    if x > 0.0 {
        Ok(x)
    } else {
        Err(v.error("must be positive"))
    }
}

fn non_negative(v: &Value<'_, '_>) -> Result<f32, SceneError> {
    let x = v.as_f32()?;
    if x >= 0.0 {
        Ok(x)
    } else {
        Err(v.error("must be ≥ 0"))
    }
}

fn read_camera(t: &Table<'_, '_>) -> Result<CameraDesc, SceneError> {
    let origin = t.vec3("origin")?.unwrap_or(Vec3::ZERO);
    let target = t.vec3("target")?.unwrap_or(origin + Vec3::Z);
    let up = t.vec3("up")?.unwrap_or(Vec3::Y);
    if origin == target {
        return Err(t.error_at("target", "the target equals the origin"));
    }
    if up.cross(target - origin).length_squared()
        <= 1e-12 * up.length_squared() * (target - origin).length_squared()
    {
        return Err(t.error_at("up", "up is zero or parallel to the view direction"));
    }
    let fov_deg = match t.get("fov") {
        Some(v) => {
            let f = v.as_f32()?;
            if !(f > 0.0 && f < 180.0) {
                return Err(v.error("the field of view must be between 0 and 180 degrees"));
            }
            f
        }
        None => 40.0,
    };
    let fov_axis = match t.get("fov_axis") {
        Some(v) => v.as_str()?.parse::<FovAxis>().map_err(|e| v.error(e))?,
        None => FovAxis::Y,
    };
    let aperture_radius = t
        .get("aperture_radius")
        .map(|v| non_negative(&v))
        .transpose()?
        .unwrap_or(0.0);
    let focus_distance = match t.get("focus_distance") {
        Some(v) => positive(&v)?,
        None => (target - origin).length(),
    };
    let near_clip = t
        .get("near_clip")
        .map(|v| non_negative(&v))
        .transpose()?
        .unwrap_or(0.0);
    let far_clip = match t.get("far_clip") {
        Some(v) => {
            let f = positive(&v)?;
            if f <= near_clip {
                return Err(v.error("far_clip must exceed near_clip"));
            }
            f
        }
        None => f32::INFINITY,
    };
    t.finish(&[
        "origin",
        "target",
        "up",
        "fov",
        "fov_axis",
        "aperture_radius",
        "focus_distance",
        "near_clip",
        "far_clip",
    ])?;
    Ok(CameraDesc {
        params: CameraParams {
            origin,
            target,
            up,
            fov_deg,
            fov_axis,
            aperture_radius,
            focus_distance,
            near_clip,
            far_clip,
        },
        loc: t.loc(),
    })
}

/// `transform = { scale = …, rotate = { axis, degrees }, translate = … }`,
/// `transform = { matrix = [16 numbers, row-major] }`, or
/// `transform = { look_at = { origin, target, up } }` (local +z toward the
/// target, +y toward `up`, origin at `origin`: Mitsuba's `lookat`).
pub(crate) fn read_transform(v: &Value<'_, '_>) -> Result<Transform, SceneError> {
    let t = v.as_table()?;
    if let Some(l) = t.get("look_at") {
        if ["scale", "rotate", "translate", "matrix"]
            .iter()
            .any(|k| t.contains(k))
        {
            return Err(l.error("look_at cannot be combined with other transform keys"));
        }
        let lt = l.as_table()?;
        let origin = lt.vec3("origin")?.unwrap_or(Vec3::ZERO);
        let target = lt
            .vec3("target")?
            .ok_or_else(|| lt.error("missing required key \"target\""))?;
        let up = lt.vec3("up")?.unwrap_or(Vec3::Y);
        lt.finish(&["origin", "target", "up"])?;
        t.finish(&["look_at"])?;
        let m = crate::light::look_at(origin, target, up).ok_or_else(|| {
            l.error("the target equals the origin, or up is parallel to the view direction")
        })?;
        return Transform::from_matrix(glam::Mat4::from(m))
            .ok_or_else(|| l.error("not an invertible transform"));
    }
    if let Some(m) = t.get("matrix") {
        if ["scale", "rotate", "translate"]
            .iter()
            .any(|k| t.contains(k))
        {
            return Err(m.error("matrix cannot be combined with scale, rotate or translate"));
        }
        let rows = m.as_f32_array::<16>()?;
        t.finish(&["matrix"])?;
        return Transform::from_rows(rows).ok_or_else(|| {
            m.error("not an invertible affine matrix (the last row must be 0, 0, 0, 1)")
        });
    }
    let scale = match t.get("scale") {
        Some(s) if s.is_number() => Vec3::splat(s.as_f32()?),
        Some(s) => s.as_vec3()?,
        None => Vec3::ONE,
    };
    let (axis, degrees) = match t.get("rotate") {
        Some(r) => {
            let r = r.as_table()?;
            let axis = r
                .vec3("axis")?
                .ok_or_else(|| r.error("missing required key \"axis\""))?;
            let degrees = r
                .f32("degrees")?
                .ok_or_else(|| r.error("missing required key \"degrees\""))?;
            r.finish(&["axis", "degrees"])?;
            if axis == Vec3::ZERO {
                return Err(r.error_at("axis", "the rotation axis is zero"));
            }
            (axis, degrees)
        }
        None => (Vec3::Z, 0.0),
    };
    let translate = t.vec3("translate")?.unwrap_or(Vec3::ZERO);
    t.finish(&["scale", "rotate", "translate", "matrix", "look_at"])?;
    Transform::from_srt(scale, axis, degrees, translate)
        .ok_or_else(|| v.error("the transform is singular (a zero scale?)"))
}

fn read_shape(t: &Table<'_, '_>, index: usize, scene: &Path) -> Result<ShapeDesc, SceneError> {
    let ty = t.require("type")?;
    let name = t.str("name")?.unwrap_or_else(|| format!("shape[{index}]"));
    let material = t
        .get("material")
        .map(|v| Ok::<_, SceneError>((v.as_str()?.to_string(), v.loc())))
        .transpose()?;
    let emission = t.get("emission").map(|v| read_emission(&v)).transpose()?;
    let transform = t
        .get("transform")
        .map(|v| read_transform(&v))
        .transpose()?
        .unwrap_or_default();
    let common = ["type", "name", "material", "emission", "transform"];
    let (kind, extra): (ShapeKind, &[&str]) = match ty.as_str()? {
        "mesh" => {
            let f = t.require("file")?;
            let file = resolve_relative(scene, f.as_str()?);
            if !file.is_file() {
                return Err(f.error(format!("mesh file {} not found", file.display())));
            }
            (ShapeKind::Mesh { file }, &["file"])
        }
        "sphere" => {
            let center = t.vec3("center")?.unwrap_or(Vec3::ZERO);
            let radius = t
                .get("radius")
                .map(|v| positive(&v))
                .transpose()?
                .unwrap_or(1.0);
            if !transform.is_identity() && transform.uniform_scale().is_none() {
                return Err(t.error_at(
                    "transform",
                    "a sphere can only be rotated, scaled uniformly and translated",
                ));
            }
            (ShapeKind::Sphere { center, radius }, &["center", "radius"])
        }
        "rectangle" => (ShapeKind::Rectangle, &[]),
        other => {
            return Err(ty.error(format!(
                "unknown shape type \"{other}\" (expected mesh, sphere or rectangle)"
            )));
        }
    };
    let accepted: Vec<&str> = common.iter().chain(extra).copied().collect();
    t.finish(&accepted)?;
    Ok(ShapeDesc {
        kind,
        name,
        material,
        emission,
        transform,
        loc: t.loc(),
    })
}
