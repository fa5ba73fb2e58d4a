//! From descriptions to the runtime [`Scene`]: load meshes, resolve and
//! compile materials, gather lights and emissive shapes, prepare geometry.
//!
//! Only what the scene uses is built: materials no face refers to are not
//! built (a scene material nothing uses is a warning; it was validated
//! when parsed), textures are decoded once and only if used, and the light
//! set holds only lights that exist (no selection table for one light).

use std::collections::HashMap;
use std::sync::Arc;

use glam::{Vec2, Vec3};

use super::camera::Camera;
use super::desc::*;
use super::error::{Loc, SceneError, Warnings};
use super::framing;
use super::lights::{Emitter, light_set, scene_lights, shape_lights};
use super::material::{CompileError, Compiled, Material, compile};
use super::mtl::{MtlMaterial, map_materials};
use super::obj::{ObjAttribute, load_obj_scene};
use super::runtime::*;
use super::texture::{Texture, TextureCache};
use crate::accel::{Geometry, PreparedGeometry, Shape, Sphere, TriangleMesh};
use crate::color::Rgb;
use crate::render::Settings;

/// How deep material references may nest before they count as a cycle.
const MAX_REFERENCE_DEPTH: usize = 32;

/// Materials as they get resolved: name → runtime index.
struct MaterialTable<'a> {
    scene: &'a [NamedMaterial],
    used_scene: Vec<bool>,
    by_key: HashMap<String, u32>,
    materials: Vec<Material>,
    textures: TextureCache,
}

impl MaterialTable<'_> {
    fn build(&mut self, name: &str, desc: &MaterialDesc) -> Result<u32, SceneError> {
        let textures = &mut self.textures;
        let mut texture = |d: &TextureDesc| -> Result<Texture, SceneError> {
            Ok(match d {
                TextureDesc::Constant(c) => Texture::Constant(*c),
                TextureDesc::Image { path, scale, loc } => Texture::Image {
                    image: textures.get(path, loc)?,
                    scale: *scale,
                },
            })
        };
        let scene = self.scene;
        let used = &mut self.used_scene;
        let mut depth = 0;
        let mut named = |n: &str, loc: &Loc| -> Result<MaterialDesc, SceneError> {
            depth += 1;
            if depth > MAX_REFERENCE_DEPTH {
                return Err(SceneError::new(
                    loc.clone(),
                    "material",
                    format!("material \"{n}\" refers to itself (through mixtures or two_sided)"),
                ));
            }
            let pos = scene
                .iter()
                .position(|m| m.name == n)
                .ok_or_else(|| unknown_material(n, loc, scene))?;
            used[pos] = true;
            Ok(scene[pos].desc.clone())
        };
        let mut compiled = Compiled {
            lobes: Vec::new(),
            two_sided: false,
        };
        let at = |e: crate::bxdf::BxdfError| {
            SceneError::new(desc.loc.clone(), format!("materials.{name}"), e.to_string())
        };
        match compile(desc, &mut texture, &mut named, &mut compiled) {
            Ok(()) => {}
            Err(CompileError::Scene(e)) => return Err(e),
            Err(CompileError::Bxdf(e)) => return Err(at(e)),
        }
        let material = Material::new(name, desc, compiled).map_err(at)?;
        self.materials.push(material);
        Ok(self.materials.len() as u32 - 1)
    }

    /// A scene material by name.
    fn scene_material(&mut self, name: &str) -> Result<Option<u32>, SceneError> {
        let key = format!("scene:{name}");
        if let Some(&i) = self.by_key.get(&key) {
            return Ok(Some(i));
        }
        let Some(pos) = self.scene.iter().position(|m| m.name == name) else {
            return Ok(None);
        };
        self.used_scene[pos] = true;
        let i = self.build(name, &self.scene[pos].desc.clone())?;
        self.by_key.insert(key, i);
        Ok(Some(i))
    }

    /// An MTL material, unless the scene overrides it by name.
    fn mtl_material(&mut self, file_key: &str, m: &MtlMaterial) -> Result<u32, SceneError> {
        if let Some(i) = self.scene_material(&m.name)? {
            return Ok(i);
        }
        let key = format!("mtl:{file_key}:{}", m.name);
        if let Some(&i) = self.by_key.get(&key) {
            return Ok(i);
        }
        let i = self.build(&m.name, &m.desc)?;
        self.by_key.insert(key, i);
        Ok(i)
    }

    /// A built-in material, once: the grey diffuse of faces that name
    /// none, or the black of emitters without a material.
    fn builtin(
        &mut self,
        name: &str,
        kind: MaterialKind,
        two_sided: bool,
    ) -> Result<u32, SceneError> {
        let key = format!("builtin:{name}");
        if let Some(&i) = self.by_key.get(&key) {
            return Ok(i);
        }
        let desc = MaterialDesc {
            kind,
            two_sided,
            loc: Loc::file(std::path::Path::new("(built-in)")),
        };
        let i = self.build(name, &desc)?;
        self.by_key.insert(key, i);
        Ok(i)
    }

    fn default_material(&mut self) -> Result<u32, SceneError> {
        self.builtin("default", MaterialKind::diffuse(Rgb::gray(0.5)), true)
    }
}

/// What one shape contributes before area lights are built.
struct BuiltShape {
    shape: Shape,
    info: ShapeInfo,
    /// Emission per face (MTL `Ke`; `None` = none anywhere).
    emission: Option<Vec<Option<EmissionDesc>>>,
    /// Emission of the whole shape (the scene's `emission` key).
    uniform_emission: Option<EmissionDesc>,
}

fn transform_mesh(
    mesh: &mut TriangleMesh,
    normals: &mut Option<ObjAttribute<Vec3>>,
    t: &super::transform::Transform,
) {
    if t.is_identity() {
        return;
    }
    for p in &mut mesh.positions {
        *p = t.point(*p);
    }
    if let Some(n) = normals {
        for v in &mut n.values {
            *v = t.normal(*v).normalize_or_zero();
        }
    }
}

fn build_mesh(
    desc: &ShapeDesc,
    file: &std::path::Path,
    table: &mut MaterialTable<'_>,
    warnings: &mut Warnings,
) -> Result<BuiltShape, SceneError> {
    let key = format!("{}.file", desc.name);
    let obj = load_obj_scene(file)
        .map_err(|e| SceneError::new(desc.loc.clone(), key.clone(), e.to_string()))?;
    for m in &obj.missing_mtl {
        warnings.push(format!(
            "{}: material library {} not found; default materials used",
            file.display(),
            m.display()
        ));
    }
    let mtl = map_materials(&obj.materials, &obj.mtl_files, warnings);
    let mut mesh = obj.mesh.mesh;
    let mut normals = obj.normals;
    transform_mesh(&mut mesh, &mut normals, &desc.transform);
    let faces = mesh.triangles.len();
    let (materials, emission) = match &desc.material {
        Some((name, loc)) => {
            let i = table
                .scene_material(name)?
                .ok_or_else(|| unknown_material(name, loc, table.scene))?;
            (FaceMaterials::Uniform(i), None)
        }
        None => {
            let file_key = file.display().to_string();
            let mut ids = Vec::with_capacity(faces);
            let mut per_material: HashMap<Option<u32>, u32> = HashMap::new();
            let mut emission = vec![None; faces];
            let mut any_emission = false;
            for (f, m) in obj.face_materials.iter().enumerate() {
                let id = match per_material.get(m) {
                    Some(&id) => id,
                    None => {
                        let id = match m {
                            Some(k) => table.mtl_material(&file_key, &mtl[*k as usize])?,
                            None => table.default_material()?,
                        };
                        per_material.insert(*m, id);
                        id
                    }
                };
                ids.push(id);
                if let Some(k) = m {
                    if let Some(e) = &mtl[*k as usize].emission {
                        emission[f] = Some(e.clone());
                        any_emission = true;
                    }
                }
            }
            (
                FaceMaterials::PerFace(ids),
                any_emission.then_some(emission),
            )
        }
    };
    let (emission, uniform_emission) = match &desc.emission {
        Some(e) => (None, Some(e.clone())),
        None => (emission, None),
    };
    Ok(BuiltShape {
        shape: Shape::Mesh(mesh),
        info: ShapeInfo {
            name: desc.name.clone(),
            materials,
            normals,
            texcoords: obj.texcoords,
        },
        emission,
        uniform_emission,
    })
}

fn unknown_material(name: &str, loc: &Loc, scene: &[NamedMaterial]) -> SceneError {
    let known: Vec<&str> = scene.iter().map(|m| m.name.as_str()).collect();
    SceneError::new(
        loc.clone(),
        "material",
        format!(
            "no material named \"{name}\" (defined: {})",
            if known.is_empty() {
                "none".into()
            } else {
                known.join(", ")
            }
        ),
    )
}

fn shape_material(desc: &ShapeDesc, table: &mut MaterialTable<'_>) -> Result<u32, SceneError> {
    match &desc.material {
        Some((name, loc)) => table
            .scene_material(name)?
            .ok_or_else(|| unknown_material(name, loc, table.scene)),
        // An emitter without a material is black (Mitsuba's rule).
        None if desc.emission.is_some() => table.builtin("black", MaterialKind::None, false),
        None => table.default_material(),
    }
}

fn build_analytic(
    desc: &ShapeDesc,
    table: &mut MaterialTable<'_>,
) -> Result<BuiltShape, SceneError> {
    let material = shape_material(desc, table)?;
    let t = &desc.transform;
    let (shape, texcoords) = match &desc.kind {
        ShapeKind::Sphere { center, radius } => {
            let scale = t.uniform_scale().unwrap_or(1.0);
            (
                Shape::Spheres(vec![Sphere {
                    center: t.point(*center),
                    radius: radius * scale,
                }]),
                None,
            )
        }
        _ => {
            // Mitsuba's rectangle: [−1, 1]² at z = 0, normal +z; the normal
            // transforms by the inverse transpose, so a mirroring transform
            // flips the winding to keep (v1 − v0) × (v2 − v0) along it.
            let corners = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];
            let positions = corners
                .iter()
                .map(|&(x, y)| t.point(Vec3::new(x, y, 0.0)))
                .collect();
            let triangles = if t.swaps_handedness() {
                vec![[0, 2, 1], [0, 3, 2]]
            } else {
                vec![[0, 1, 2], [0, 2, 3]]
            };
            let uv = ObjAttribute {
                values: corners
                    .iter()
                    .map(|&(x, y)| Vec2::new(0.5 * (x + 1.0), 0.5 * (y + 1.0)))
                    .collect(),
                indices: triangles.clone(),
            };
            (
                Shape::Mesh(TriangleMesh {
                    positions,
                    triangles,
                }),
                Some(uv),
            )
        }
    };
    Ok(BuiltShape {
        shape,
        info: ShapeInfo {
            name: desc.name.clone(),
            materials: FaceMaterials::Uniform(material),
            normals: None,
            texcoords,
        },
        emission: None,
        uniform_emission: desc.emission.clone(),
    })
}

/// Builds the scene `desc` describes, with `settings` (the description's
/// `[render]` settings with the command line's on top). Warnings (unused
/// materials, MTL features, defaults chosen) go to `warnings`.
pub fn build_scene(
    desc: SceneDesc,
    settings: Settings,
    warnings: &mut Warnings,
) -> Result<Scene, SceneError> {
    let mut table = MaterialTable {
        scene: &desc.materials,
        used_scene: vec![false; desc.materials.len()],
        by_key: HashMap::new(),
        materials: Vec::new(),
        textures: TextureCache::default(),
    };
    let mut built = Vec::with_capacity(desc.shapes.len());
    for shape in &desc.shapes {
        built.push(match &shape.kind {
            ShapeKind::Mesh { file } => build_mesh(shape, file, &mut table, warnings)?,
            _ => build_analytic(shape, &mut table)?,
        });
    }
    for (m, used) in desc.materials.iter().zip(&table.used_scene) {
        if !*used {
            warnings.push(format!(
                "{}: material \"{}\" is never used",
                m.desc.loc, m.name
            ));
        }
    }
    let materials = table.materials;
    let geometry_input = Geometry {
        shapes: built.iter().map(|b| b.shape.clone()).collect(),
    };
    let geometry = Arc::new(
        PreparedGeometry::new(&geometry_input)
            .map_err(|e| SceneError::new(Loc::file(&desc.file), "shape", e.to_string()))?,
    );
    let report = geometry.report;
    if report.skipped() > 0 {
        warnings.push(format!(
            "{}: skipped {} degenerate and {} non-finite triangles, {} invalid spheres",
            desc.file.display(),
            report.degenerate_triangles,
            report.non_finite_triangles,
            report.invalid_spheres
        ));
    }
    let shapes: Vec<ShapeInfo> = built.iter().map(|b| b.info.clone()).collect();
    // Lights: `[[light]]` entries, then emissive shapes in shape order.
    let mut lights = scene_lights(&desc.lights)?;
    let emitters: Vec<Emitter<'_>> = built
        .iter()
        .zip(&geometry_input.shapes)
        .enumerate()
        .filter_map(|(geom_id, (b, shape))| {
            let count = match shape {
                Shape::Mesh(m) => m.triangles.len(),
                Shape::Spheres(s) => s.len(),
            };
            let faces = match (&b.uniform_emission, &b.emission) {
                (Some(e), _) => vec![Some(e); count],
                (None, Some(per_face)) => per_face.iter().map(Option::as_ref).collect(),
                (None, None) => return None,
            };
            Some(Emitter {
                geom_id: geom_id as u32,
                shape,
                faces,
                name: &b.info.name,
            })
        })
        .collect();
    lights.extend(shape_lights(&emitters, warnings)?);
    let bounds = framing::bounds(&geometry);
    let lights = light_set(lights, settings.light_selection, &bounds, &desc.file)?;
    let (width, height) = settings.resolution;
    let (camera, auto_camera) = match &desc.camera {
        Some(c) => {
            let camera = Camera::new(c.params, width, height)
                .ok_or_else(|| SceneError::new(c.loc.clone(), "camera", "degenerate camera"))?;
            (camera, false)
        }
        None => (framing::outside_camera(&bounds, width, height), true),
    };
    Ok(Scene {
        desc,
        settings,
        camera,
        auto_camera,
        geometry,
        shapes,
        materials,
        lights,
        bounds,
    })
}
