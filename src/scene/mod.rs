//! Scene input: the TOML scene format, OBJ/MTL import, the camera,
//! textures, and the build step from descriptions to the runtime scene.
//!
//! The flow is two steps, so that other modules can map the same
//! descriptions to their own types:
//!
//! 1. [`load_desc`]: a scene file (`.toml`) or a bare model (`.obj`) →
//!    [`SceneDesc`], pure data with a source location on every item
//!    ([`schema`] for TOML; a model gets one mesh shape and no camera);
//! 2. [`build_scene`]: [`SceneDesc`] + [`Settings`] → [`Scene`] (meshes
//!    loaded and transformed, materials resolved by name and compiled to
//!    BxDF templates, lights and emissive shapes gathered in a
//!    [`crate::light::LightSet`], geometry validated), then, once an
//!    accelerator exists, [`framing::complete_defaults`] for what the
//!    scene left out.
//!
//! What integrators call on the built scene is in [`runtime`]'s module
//! doc.
//!
//! Errors name file, line, column and key ([`SceneError`]); warnings are
//! collected in [`Warnings`] for the command line to print.
//!
//! [`Settings`]: crate::render::Settings

pub mod build;
pub mod camera;
pub mod desc;
mod error;
pub mod framing;
mod lights;
pub mod material;
pub mod material_desc;
pub mod mtl;
pub mod obj;
pub mod runtime;
pub mod schema;
mod schema_light;
mod schema_material;
pub mod texture;
mod toml_reader;
pub mod transform;

use std::path::Path;

pub use build::build_scene;
pub use camera::{Camera, CameraParams, CameraWiSample, FovAxis};
pub use desc::*;
pub use error::{Loc, SceneError, Warnings, resolve_relative};
pub use material::Material;
pub use runtime::{FaceMaterials, Interaction, Scene, ShapeInfo};
pub use schema_light::DEFAULT_AREA_SAMPLING;
pub use transform::Transform;

use crate::render::Settings;

/// Reads the description of `path`: a TOML scene file, or an OBJ model
/// rendered on its own (one mesh with its MTL materials, an automatic
/// camera, default lights).
pub fn load_desc(path: &Path) -> Result<SceneDesc, SceneError> {
    let is_obj = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("obj"));
    if is_obj {
        if !path.is_file() {
            return Err(SceneError::new(Loc::file(path), "", "file not found"));
        }
        return Ok(SceneDesc {
            file: path.to_path_buf(),
            name: path
                .file_stem()
                .map_or("model".into(), |s| s.to_string_lossy().into_owned()),
            settings: Settings::default(),
            camera: None,
            materials: Vec::new(),
            shapes: vec![ShapeDesc {
                kind: ShapeKind::Mesh {
                    file: path.to_path_buf(),
                },
                name: "model".into(),
                material: None,
                emission: None,
                transform: Transform::IDENTITY,
                loc: Loc::file(path),
            }],
            lights: Vec::new(),
        });
    }
    let text = std::fs::read_to_string(path).map_err(|e| {
        SceneError::new(
            Loc::file(path),
            "",
            format!("cannot read the scene file: {e}"),
        )
    })?;
    schema::parse_scene(path, &text)
}
