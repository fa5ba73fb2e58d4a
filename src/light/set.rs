//! All lights of a scene, with what an integrator asks of them: pick one
//! ([`LightSelector`]), find the emitter a ray hit, list the lights at
//! infinity an escaped ray sees.
//!
//! Emitters are indexed by geometry id in a dense table (geometry ids are
//! shape indices), so [`LightSet::emitter`] costs an array lookup per hit,
//! not a hash. A mesh may carry several area lights on disjoint sets of
//! faces (an OBJ with several emissive MTL materials: one light per
//! radiance); then the faces decide which.

use super::{BoundingSphere, Light, LightError, LightSelection, LightSelector, SelectedLight};
use crate::accel::Hit;
use crate::geometry::Aabb;

/// The lights of a scene.
#[derive(Clone, Debug)]
pub struct LightSet {
    lights: Vec<Light>,
    selector: LightSelector,
    /// geom_id → indices of the lights attached to that shape (area lights
    /// on disjoint faces, or sphere lights on distinct primitives).
    by_shape: Vec<Vec<usize>>,
    infinite: Vec<usize>,
}

/// Whether light `l` emits from primitive `prim_id` of its shape.
fn covers(l: &Light, prim_id: u32) -> bool {
    match l {
        Light::Area(a) => a.emits(prim_id),
        Light::Sphere(s) => s.shape_id().1 == prim_id,
        _ => false,
    }
}

impl LightSet {
    /// Preprocesses every light with the bounding sphere of `scene_bounds`
    /// (the geometry's bounds), builds the selector, and indexes the
    /// emitters by shape. Two lights that emit from the same primitive
    /// are an error.
    pub fn new(
        mut lights: Vec<Light>,
        selection: LightSelection,
        scene_bounds: &Aabb,
    ) -> Result<Self, LightError> {
        let sphere = BoundingSphere::from_aabb(scene_bounds);
        let mut by_shape: Vec<Vec<usize>> = Vec::new();
        let mut infinite = Vec::new();
        for i in 0..lights.len() {
            lights[i].preprocess(&sphere);
            let geom_id = match &lights[i] {
                Light::Area(a) => Some(a.geom_id()),
                Light::Sphere(s) => Some(s.shape_id().0).filter(|&g| g != Hit::INVALID_ID),
                Light::ConstantEnv(_) | Light::EnvMap(_) => {
                    infinite.push(i);
                    None
                }
                _ => None,
            };
            let Some(g) = geom_id else { continue };
            let g = g as usize;
            if by_shape.len() <= g {
                by_shape.resize_with(g + 1, Vec::new);
            }
            let light = &lights[i];
            let duplicate = by_shape[g].iter().any(|&j| overlaps(&lights[j], light));
            by_shape[g].push(i);
            if duplicate {
                return Err(LightError::InvalidParameter {
                    light: light.type_name(),
                    name: "shape",
                    value: format!("light {i}"),
                    expected: "at most one emitter per primitive",
                });
            }
        }
        Ok(Self {
            selector: LightSelector::new(selection, &lights)?,
            lights,
            by_shape,
            infinite,
        })
    }

    /// The lights, in input order.
    #[inline]
    pub fn lights(&self) -> &[Light] {
        &self.lights
    }

    /// Number of lights.
    pub fn len(&self) -> usize {
        self.lights.len()
    }

    /// Whether the scene has no light.
    pub fn is_empty(&self) -> bool {
        self.lights.is_empty()
    }

    /// Picks a light for u ∈ [0, 1).
    #[inline]
    pub fn sample(&self, u: f32) -> Option<(SelectedLight, &Light)> {
        let s = self.selector.sample(u)?;
        Some((s, &self.lights[s.index]))
    }

    /// Probability that [`LightSet::sample`] picks light `index`.
    #[inline]
    pub fn pmf(&self, index: usize) -> f32 {
        self.selector.pmf(index)
    }

    /// The selector.
    pub fn selector(&self) -> &LightSelector {
        &self.selector
    }

    /// Index of the light that emits from primitive `prim_id` of shape
    /// `geom_id` (what a ray hit), if any.
    #[inline]
    pub fn emitter(&self, geom_id: u32, prim_id: u32) -> Option<usize> {
        self.by_shape
            .get(geom_id as usize)?
            .iter()
            .copied()
            .find(|&i| covers(&self.lights[i], prim_id))
    }

    /// Whether some light emits from a primitive of shape `geom_id`.
    #[inline]
    pub fn emits_from_shape(&self, geom_id: u32) -> bool {
        self.by_shape
            .get(geom_id as usize)
            .is_some_and(|lights| !lights.is_empty())
    }

    /// Indices of the lights at infinity (environment lights).
    #[inline]
    pub fn infinite(&self) -> &[usize] {
        &self.infinite
    }
}

/// Whether two lights on the same shape emit from a common primitive.
fn overlaps(a: &Light, b: &Light) -> bool {
    match (a, b) {
        (Light::Area(x), Light::Area(y)) => x.shares_faces(y),
        (Light::Sphere(x), Light::Sphere(y)) => x.shape_id() == y.shape_id(),
        _ => true,
    }
}
