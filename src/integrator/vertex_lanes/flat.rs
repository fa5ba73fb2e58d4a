//! Which hits the receiver pass ([`super::VertexLanes::prepare_receivers`])
//! can turn into Lambert vertices by itself, without the scalar
//! `Scene::interaction`, `Scene::bsdf` and the copy into the lanes.
//!
//! Such a hit is on a triangle mesh without shading normals (so
//! `Interaction::ns = ng = hit.ng`, never flipped), whose material at
//! that face is one fixed Lambert lobe (no texture, no tangent), and from
//! which no light emits (so the emission the path finds there is black).
//! For it, `Bsdf::at` takes its flat-frame branch — Duff et al.'s frame
//! around `hit.ng`, ωo's local z = ωo·ng — and the pass reproduces that
//! branch, and `Interaction`'s `wo`, `front` and spawn origin, lane by
//! lane. The whole render must also be one whose light samples all go to
//! the lanes ([`FlatSurfaces::fill`]), so that the vertex never needs the
//! `Interaction` the pass did not build.

use crate::accel::PreparedShape;
use crate::bxdf::{Bxdf, Lobe, Sidedness};
use crate::color::Rgb;
use crate::integrator::estimate::MisWeights;
use crate::light::Light;
use crate::scene::{FaceMaterials, Scene};

/// What the receiver pass reads of a flat Lambert surface's material.
#[derive(Clone, Copy, Debug)]
pub(super) struct FlatMaterial {
    /// ρ/π (`Lambert::f`).
    pub(super) f: Rgb,
    /// Whether its back scatters nothing.
    pub(super) one_sided: bool,
}

/// The scene's flat Lambert surfaces, per shape and material (both empty
/// where the render allows none); rebuilt per batch into reused vectors.
#[derive(Debug, Default)]
pub(crate) struct FlatSurfaces {
    /// Per shape, whether its hits may be flat Lambert vertices (not:
    /// spheres, shading normals, or an emitter on it): where the face's
    /// material is in `materials`.
    shapes: Vec<bool>,
    materials: Vec<Option<FlatMaterial>>,
}

impl FlatSurfaces {
    /// Fills the tables for `scene` rendered with the weights `mis`. Flat
    /// vertices are enabled only where every light sample of a Lambert
    /// vertex goes to the lanes (`vertex_lanes::route`): one light sample
    /// per vertex under a strategy that samples lights, every light an
    /// area light sampled by area. (With AOVs, whose first-hit values read
    /// the `Interaction`, the driver does not ask for camera hits.)
    pub(crate) fn fill(&mut self, scene: &Scene, mis: &MisWeights) {
        self.shapes.clear();
        self.materials.clear();
        let lights_in_lanes = scene.lights.lights().iter().all(|light| match light {
            Light::Area(area) => area.samples_by_area(),
            _ => false,
        });
        if !(mis.n_light == 1 && mis.samples_area_lights() && lights_in_lanes) {
            return;
        }
        self.shapes.extend(
            scene
                .geometry
                .shapes
                .iter()
                .zip(&scene.shapes)
                .enumerate()
                .map(|(g, (shape, info))| {
                    matches!(shape, PreparedShape::Mesh(_))
                        && info.normals.is_none()
                        && !scene.lights.emits_from_shape(g as u32)
                }),
        );
        self.materials.extend(scene.materials.iter().map(|m| {
            if m.is_anisotropic() {
                return None;
            }
            match m.fixed_bxdf()? {
                Bxdf::Lobe(Lobe::Lambert(l)) => Some(FlatMaterial {
                    f: l.f(),
                    one_sided: m.sidedness == Sidedness::OneSided,
                }),
                _ => None,
            }
        }));
    }

    /// The flat Lambert material of face `prim_id` of shape `geom_id`, if
    /// a hit there is a flat Lambert vertex.
    #[inline]
    pub(super) fn material(
        &self,
        scene: &Scene,
        geom_id: u32,
        prim_id: u32,
    ) -> Option<FlatMaterial> {
        if !*self.shapes.get(geom_id as usize)? {
            return None;
        }
        let m = match &scene.shapes[geom_id as usize].materials {
            FaceMaterials::Uniform(m) => *m,
            FaceMaterials::PerFace(v) => *v.get(prim_id as usize)?,
        };
        *self.materials.get(m as usize)?
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::prepare_scene;
    use crate::scene::Warnings;

    /// `scene` (a path in the crate) with `overrides`, and its tables.
    fn tables(scene: &str, overrides: &[(&str, &str)]) -> (Scene, FlatSurfaces) {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(scene);
        let overrides: Vec<(String, String)> = overrides
            .iter()
            .map(|&(k, v)| (k.to_string(), v.to_string()))
            .collect();
        let (scene, _) = prepare_scene(&path, &overrides, &mut Warnings::new()).expect("scene");
        let mis = crate::integrator::direct::mis_weights(&scene.settings, 1);
        let mut flat = FlatSurfaces::default();
        flat.fill(&scene, &mis);
        (scene, flat)
    }

    fn shape(scene: &Scene, name: &str) -> u32 {
        let g = scene.shapes.iter().position(|s| s.name == name);
        g.expect("the shape") as u32
    }

    #[test]
    fn the_cornell_boxs_walls_are_flat_and_its_light_is_not() {
        let (scene, flat) = tables("scenes/cornell.toml", &[]);
        for wall in ["floor", "ceiling", "back"] {
            let m = flat.material(&scene, shape(&scene, wall), 0).expect(wall);
            assert!(m.one_sided, "{wall}");
            // ρ/π of the white material.
            assert_eq!(m.f.r, 0.885809 * std::f32::consts::FRAC_1_PI);
        }
        // Light is emitted from the light's shape (its hits add emission).
        assert!(flat.material(&scene, shape(&scene, "light"), 0).is_none());
        // Shapes and faces that do not exist.
        assert!(flat.material(&scene, 99, 0).is_none());
    }

    #[test]
    fn flat_vertices_need_every_light_sample_in_the_lanes() {
        for overrides in [
            [("light_samples", "2"), ("strategy", "power")],
            [("light_samples", "1"), ("strategy", "bsdf")],
        ] {
            let (scene, flat) = tables("scenes/cornell.toml", &overrides);
            let floor = shape(&scene, "floor");
            assert!(flat.material(&scene, floor, 0).is_none(), "{overrides:?}");
        }
        // A point light is sampled in scalar code.
        let (scene, flat) = tables("scenes/light_point.toml", &[]);
        assert!((0..scene.shapes.len() as u32).all(|g| flat.material(&scene, g, 0).is_none()));
    }
}
