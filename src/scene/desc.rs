//! Scene descriptions: what a scene file (or an OBJ file alone) says, as
//! plain data with the source location of every item.
//!
//! Descriptions are pure: nothing is loaded or built here. The build step
//! ([`super::build`]) turns them into the runtime [`super::Scene`]: the
//! BxDF and light constructors map [`MaterialKind`] and [`LightKind`] to
//! runtime types, with the `loc` of each description for error messages.

use std::path::PathBuf;

use glam::{Affine3A, Vec3};

use super::camera::CameraParams;
use super::error::Loc;
pub use super::material_desc::{MaterialKind, MaterialRef};
use super::transform::Transform;
use crate::color::Rgb;
use crate::light::{AreaSampling, GoniometricSampling, ProjectionSampling};
use crate::render::Settings;

/// A whole scene as described.
#[derive(Clone, Debug)]
pub struct SceneDesc {
    /// The scene (or OBJ) file.
    pub file: PathBuf,
    /// Short name (the file stem), for output names.
    pub name: String,
    /// Settings from the `[render]` table over the defaults.
    pub settings: Settings,
    /// The camera; `None` = frame the scene automatically.
    pub camera: Option<CameraDesc>,
    /// Named materials defined by the scene (they override OBJ/MTL
    /// materials of the same name).
    pub materials: Vec<NamedMaterial>,
    /// Shapes, in file order (geometry id = index).
    pub shapes: Vec<ShapeDesc>,
    /// Lights that are not shapes.
    pub lights: Vec<LightDesc>,
}

/// A camera as described.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraDesc {
    /// The parameters (every key has a default).
    pub params: CameraParams,
    /// Where the `[camera]` table is.
    pub loc: Loc,
}

/// A material with its name.
#[derive(Clone, Debug, PartialEq)]
pub struct NamedMaterial {
    /// The name shapes refer to.
    pub name: String,
    /// The material.
    pub desc: MaterialDesc,
}

/// A material as described: its kind and sidedness (see
/// [`super::material_desc`] for the kinds).
#[derive(Clone, Debug, PartialEq)]
pub struct MaterialDesc {
    /// What kind, with its parameters.
    pub kind: MaterialKind,
    /// Whether the back side reflects like the front (OBJ materials: true,
    /// since real OBJ files have inconsistent winding; scene materials:
    /// false by default, as Mitsuba's one-sided BSDFs).
    pub two_sided: bool,
    /// Where it was defined (scene file or MTL file and line).
    pub loc: Loc,
}

/// A colour that is constant or read from an image.
#[derive(Clone, Debug, PartialEq)]
pub enum TextureDesc {
    /// One colour everywhere.
    Constant(Rgb),
    /// An 8-bit sRGB image (decoded to linear), looked up at the surface's
    /// `vt` coordinates, bilinear, wrapping; multiplied by `scale`.
    Image {
        /// The image file.
        path: PathBuf,
        /// Channel-wise factor.
        scale: Rgb,
        /// Where it was named.
        loc: Loc,
    },
}

/// Emission of a shape: an area light (meshes and rectangles) or a
/// sphere light (spheres).
#[derive(Clone, Debug, PartialEq)]
pub struct EmissionDesc {
    /// Emitted radiance L [W m⁻² sr⁻¹], per channel.
    pub radiance: Rgb,
    /// Whether the back side emits too (default: front only, along the
    /// geometric normal).
    pub two_sided: bool,
    /// How a mesh or rectangle emitter is sampled from a receiver (S_p);
    /// spheres always sample the cone of their visible cap.
    pub sampling: AreaSampling,
    /// Where it was given.
    pub loc: Loc,
}

/// A shape as described.
#[derive(Clone, Debug, PartialEq)]
pub struct ShapeDesc {
    /// What it is.
    pub kind: ShapeKind,
    /// A name for messages (the `name` key, else `shape[i]`).
    pub name: String,
    /// The material it uses (name, where named). For meshes: `None` = the
    /// OBJ's own materials.
    pub material: Option<(String, Loc)>,
    /// Area emission.
    pub emission: Option<EmissionDesc>,
    /// Object-to-world transform.
    pub transform: Transform,
    /// Where the shape is.
    pub loc: Loc,
}

/// The shape kinds.
#[derive(Clone, Debug, PartialEq)]
pub enum ShapeKind {
    /// An OBJ mesh (with its MTL materials).
    Mesh {
        /// The OBJ file.
        file: PathBuf,
    },
    /// An analytic sphere (the transform may rotate, scale uniformly and
    /// translate it).
    Sphere {
        /// Center, before the transform.
        center: Vec3,
        /// Radius, before the transform.
        radius: f32,
    },
    /// Mitsuba's `rectangle`: the square `[−1, 1]²` at z = 0, normal +z,
    /// then transformed.
    Rectangle,
}

/// A light that is not a shape.
#[derive(Clone, Debug, PartialEq)]
pub struct LightDesc {
    /// What kind.
    pub kind: LightKind,
    /// Where it is.
    pub loc: Loc,
    /// Where its image file is named (image-based lights), for errors
    /// found while loading it.
    pub file_loc: Option<Loc>,
}

/// The light kinds, with every parameter of `src/light/` (names and
/// defaults as `docs/lights.md`; `to_world` already includes the
/// scene-file transform).
#[derive(Clone, Debug, PartialEq)]
pub enum LightKind {
    /// Isotropic point light.
    Point {
        /// World position.
        position: Vec3,
        /// Radiant intensity I [W/sr].
        intensity: Rgb,
    },
    /// Spot light (pbrt-v4 smooth-step falloff).
    Spot {
        /// Local origin → apex, local +z → axis.
        to_world: Affine3A,
        /// Intensity I [W/sr] on the axis.
        intensity: Rgb,
        /// Cut-off half-angle θ_end, degrees.
        cone_angle: f32,
        /// Width of the falloff band, degrees.
        cone_delta: f32,
    },
    /// Projector of an image (pbrt-v4 `ProjectionLight`).
    Projection {
        /// Local origin → position, +z → view direction, +y → image up.
        to_world: Affine3A,
        /// The image file.
        filename: PathBuf,
        /// Field of view of the shorter image side, degrees.
        fov: f32,
        /// Texel × scale = I [W/sr].
        scale: f32,
        /// S_r strategy.
        sampling: ProjectionSampling,
    },
    /// Point light with an equirectangular intensity diagram.
    Goniometric {
        /// Local origin → position, local +y → the diagram's pole.
        to_world: Affine3A,
        /// The image file.
        filename: PathBuf,
        /// Texel × scale = I [W/sr].
        scale: f32,
        /// S_r strategy.
        sampling: GoniometricSampling,
    },
    /// Directional (distant) light.
    Directional {
        /// Direction the light travels in (unit).
        direction: Vec3,
        /// Irradiance E [W/m²] on a surface facing the light.
        irradiance: Rgb,
    },
    /// Constant environment: radiance from every direction at infinity.
    Constant {
        /// Radiance L [W m⁻² sr⁻¹].
        radiance: Rgb,
    },
    /// Environment map (equirectangular image, Mitsuba's mapping).
    EnvMap {
        /// The image file (EXR, HDR, PNG/JPEG).
        filename: PathBuf,
        /// Factor on every texel.
        scale: f32,
        /// Rotation of the map (translation and scale ignored).
        to_world: Affine3A,
    },
}

impl LightKind {
    /// The scene-file `type` name.
    pub fn type_name(&self) -> &'static str {
        match self {
            LightKind::Point { .. } => "point",
            LightKind::Spot { .. } => "spot",
            LightKind::Projection { .. } => "projection",
            LightKind::Goniometric { .. } => "goniometric",
            LightKind::Directional { .. } => "directional",
            LightKind::Constant { .. } => "constant",
            LightKind::EnvMap { .. } => "envmap",
        }
    }
}
