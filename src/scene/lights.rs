//! The scene's lights: `[[light]]` descriptions and emissive shapes mapped
//! to [`crate::light::Light`], gathered in a [`LightSet`].
//!
//! - `[[light]]` tables → point, spot, projection, goniometric,
//!   directional, constant and environment-map lights (images loaded here);
//! - emissive meshes and rectangles → [`AreaLight::from_mesh`] on the
//!   world-space triangles, face ids as the accelerators report them. A
//!   mesh whose MTL materials emit different `Ke` gets one area light per
//!   distinct emission, each on its own faces (the others have zero area
//!   in it);
//! - emissive spheres → [`SphereLight`] (uniform sampling of the visible
//!   cap's cone), attached to (geometry id, 0).
//!
//! The set selects lights by power unless the `light_selection` setting
//! says `uniform`; with one light there is no table. Directional and
//! infinite lights get the scene's bounding sphere from [`LightSet::new`].

use crate::accel::{Shape, TriangleMesh};
use crate::color::Rgb;
use crate::geometry::Aabb;
use crate::light::{
    AreaLight, AreaLightParams, ConstantEnvLight, DirectionalLight, DirectionalLightParams,
    EnvMapLight, EnvMapLightParams, GoniometricLight, GoniometricLightParams, Light, LightError,
    LightSelection, LightSet, PointLight, PointLightParams, ProjectionLight, ProjectionLightParams,
    RgbImage, SphereLight, SphereLightParams, SpotLight, SpotLightParams, load_image,
};

use super::desc::{EmissionDesc, LightDesc, LightKind};
use super::error::{SceneError, Warnings};
use super::schema_light::light_error_at;

/// The light `desc` describes; `image` supplies the image of image-based
/// lights (loaded from the file at build time, a stand-in when
/// validating).
pub(crate) fn build_light(
    desc: &LightDesc,
    image: impl FnOnce() -> Result<RgbImage, LightError>,
) -> Result<Light, LightError> {
    Ok(match &desc.kind {
        LightKind::Point {
            position,
            intensity,
        } => PointLight::new(PointLightParams {
            position: *position,
            intensity: *intensity,
        })?
        .into(),
        LightKind::Spot {
            to_world,
            intensity,
            cone_angle,
            cone_delta,
        } => SpotLight::new(SpotLightParams {
            to_world: *to_world,
            intensity: *intensity,
            cone_angle: *cone_angle,
            cone_delta: *cone_delta,
        })?
        .into(),
        LightKind::Projection {
            to_world,
            fov,
            scale,
            sampling,
            ..
        } => ProjectionLight::new(ProjectionLightParams {
            to_world: *to_world,
            image: image()?,
            fov: *fov,
            scale: *scale,
            sampling: *sampling,
        })?
        .into(),
        LightKind::Goniometric {
            to_world,
            scale,
            sampling,
            ..
        } => GoniometricLight::new(GoniometricLightParams {
            to_world: *to_world,
            image: image()?,
            scale: *scale,
            sampling: *sampling,
        })?
        .into(),
        LightKind::Directional {
            direction,
            irradiance,
        } => DirectionalLight::new(DirectionalLightParams {
            direction: *direction,
            irradiance: *irradiance,
        })?
        .into(),
        LightKind::Constant { radiance } => ConstantEnvLight::new(*radiance)?.into(),
        LightKind::EnvMap {
            scale, to_world, ..
        } => EnvMapLight::new(EnvMapLightParams {
            image: image()?,
            scale: *scale,
            to_world: *to_world,
        })?
        .into(),
    })
}

/// The image file of an image-based light.
fn image_file(kind: &LightKind) -> Option<&std::path::Path> {
    match kind {
        LightKind::Projection { filename, .. }
        | LightKind::Goniometric { filename, .. }
        | LightKind::EnvMap { filename, .. } => Some(filename),
        _ => None,
    }
}

/// Builds the `[[light]]` lights, loading their images; errors name the
/// light (or its `filename` key, for image errors).
pub(crate) fn scene_lights(descs: &[LightDesc]) -> Result<Vec<Light>, SceneError> {
    let mut lights = Vec::with_capacity(descs.len());
    for (i, d) in descs.iter().enumerate() {
        let image = match image_file(&d.kind) {
            Some(file) => Some(load_image(file).map_err(|e| {
                let loc = d.file_loc.as_ref().unwrap_or(&d.loc);
                light_error_at(loc, &format!("light[{i}].filename"), e)
            })?),
            None => None,
        };
        let light = build_light(d, || {
            image.ok_or_else(|| LightError::Image {
                path: Default::default(),
                message: "no image file".into(),
            })
        })
        .map_err(|e| light_error_at(&d.loc, &format!("light[{i}]"), e))?;
        lights.push(light);
    }
    Ok(lights)
}

/// One emitting shape: its geometry id, world-space shape, and the
/// emission of each face (`None` for faces that do not emit; one entry
/// for spheres).
pub(crate) struct Emitter<'a> {
    /// Geometry id.
    pub geom_id: u32,
    /// World-space shape, faces in input order.
    pub shape: &'a Shape,
    /// Emission per face.
    pub faces: Vec<Option<&'a EmissionDesc>>,
    /// The shape's name, for messages.
    pub name: &'a str,
}

/// The area and sphere lights of emitting shapes, in shape order.
pub(crate) fn shape_lights(
    emitters: &[Emitter<'_>],
    warnings: &mut Warnings,
) -> Result<Vec<Light>, SceneError> {
    let mut lights = Vec::new();
    for e in emitters {
        match e.shape {
            Shape::Spheres(spheres) => {
                for (prim_id, (s, em)) in spheres.iter().zip(&e.faces).enumerate() {
                    let Some(em) = em else { continue };
                    let light = SphereLight::new(SphereLightParams {
                        center: s.center,
                        radius: s.radius,
                        radiance: em.radiance,
                        two_sided: em.two_sided,
                        geom_id: e.geom_id,
                        prim_id: prim_id as u32,
                    })
                    .map_err(|err| light_error_at(&em.loc, "emission", err))?;
                    lights.push(light.into());
                }
            }
            Shape::Mesh(mesh) => {
                // One light per distinct emission, on its faces.
                let mut groups: Vec<&EmissionDesc> = Vec::new();
                for em in e.faces.iter().flatten() {
                    if !groups.iter().any(|g| same_emission(g, em)) {
                        groups.push(em);
                    }
                }
                for em in groups {
                    if em.radiance == Rgb::BLACK {
                        continue;
                    }
                    let faces =
                        masked_mesh(mesh, |f| e.faces[f].is_some_and(|x| same_emission(x, em)));
                    let params = AreaLightParams {
                        radiance: em.radiance,
                        two_sided: em.two_sided,
                        sampling: em.sampling,
                    };
                    match AreaLight::from_mesh(&faces, e.geom_id, params) {
                        Ok(l) => lights.push(l.into()),
                        Err(LightError::InvalidMesh { reason, .. }) => warnings.push(format!(
                            "{}: shape \"{}\" emits but {reason}; it is not a light",
                            em.loc, e.name
                        )),
                        Err(err) => return Err(light_error_at(&em.loc, "emission", err)),
                    }
                }
            }
        }
    }
    Ok(lights)
}

fn same_emission(a: &EmissionDesc, b: &EmissionDesc) -> bool {
    a.radiance == b.radiance && a.two_sided == b.two_sided && a.sampling == b.sampling
}

/// `mesh` with the faces `keep` rejects collapsed to a point (zero area:
/// they never emit), so face ids stay triangle indices.
fn masked_mesh(mesh: &TriangleMesh, keep: impl Fn(usize) -> bool) -> TriangleMesh {
    let all = (0..mesh.triangles.len()).all(&keep);
    if all {
        return mesh.clone();
    }
    TriangleMesh {
        positions: mesh.positions.clone(),
        triangles: mesh
            .triangles
            .iter()
            .enumerate()
            .map(|(f, t)| if keep(f) { *t } else { [t[0]; 3] })
            .collect(),
    }
}

/// The light set of a scene.
pub(crate) fn light_set(
    lights: Vec<Light>,
    selection: LightSelection,
    bounds: &Aabb,
    file: &std::path::Path,
) -> Result<LightSet, SceneError> {
    LightSet::new(lights, selection, bounds)
        .map_err(|e| SceneError::new(super::error::Loc::file(file), "light", e.to_string()))
}
