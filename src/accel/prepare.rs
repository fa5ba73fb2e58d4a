//! Input geometry, and its validation and filtering before any backend sees
//! it.
//!
//! Embree silently ignores primitives that contain NaN, ±∞ or coordinates of
//! magnitude above 1.844e18 (Embree docs, "rtcSetGeometryBuffer"), and
//! zero-area triangles can never be hit. To keep every backend identical, such
//! primitives are removed here, once, and counted in [`PrepareReport`]; the
//! surviving primitives keep their input index as the id every backend
//! reports.

use glam::{Vec3, Vec3A, Vec4};

use super::AccelError;

/// Largest coordinate magnitude Embree accepts (`1.844e18`, about 2^64).
pub const MAX_COORDINATE: f32 = crate::geometry::Ray::MAX_COORDINATE;

/// A triangle mesh as a loader produced it.
#[derive(Clone, Debug, Default)]
pub struct TriangleMesh {
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Vertex indices, three per face, counter-clockwise seen from the side
    /// the geometric normal `(v1 − v0) × (v2 − v0)` points to.
    pub triangles: Vec<[u32; 3]>,
}

/// An analytic sphere.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    /// Center.
    pub center: Vec3,
    /// Radius (> 0).
    pub radius: f32,
}

/// One input shape; its index in [`Geometry::shapes`] is its geometry id.
#[derive(Clone, Debug)]
pub enum Shape {
    /// A triangle mesh.
    Mesh(TriangleMesh),
    /// A group of analytic spheres (primitive id = index in the group).
    Spheres(Vec<Sphere>),
}

/// Everything an accelerator is built over.
#[derive(Clone, Debug, Default)]
pub struct Geometry {
    /// The shapes; geometry id = index.
    pub shapes: Vec<Shape>,
}

/// What [`PreparedGeometry::new`] removed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PrepareReport {
    /// Triangles with exactly zero area (collinear vertices).
    pub degenerate_triangles: usize,
    /// Triangles with a NaN, infinite or too-large (> 1.844e18) coordinate.
    pub non_finite_triangles: usize,
    /// Spheres with a non-finite or too-large center, or a radius that is not
    /// finite and positive.
    pub invalid_spheres: usize,
}

impl PrepareReport {
    /// Total number of primitives removed.
    pub fn skipped(&self) -> usize {
        self.degenerate_triangles + self.non_finite_triangles + self.invalid_spheres
    }
}

/// A validated triangle mesh, in the layout both backends share.
#[derive(Clone, Debug)]
pub struct PreparedMesh {
    /// Vertex positions, 16-byte stride: Embree may read the last element
    /// with a 16-byte load, and the buffer is shared with Embree unchanged.
    pub positions: Vec<Vec3A>,
    /// The kept faces followed by one padding face, for the same 16-byte
    /// load rule; use [`PreparedMesh::triangles`].
    triangle_storage: Vec<[u32; 3]>,
    /// Input face index of each kept face; `None` when none was removed.
    face_ids: Option<Vec<u32>>,
    /// Per kept face, its vertices and what `surface_hit` derives from them
    /// alone, in one cache line ([`Face`]).
    faces: Vec<Face>,
}

/// One kept face as the hit attributes read it: its three vertices and
/// [`super::attributes::face_constants`] (the unit normal and an error
/// term, computed once here instead of at every hit), together in one
/// 64-byte cache line. A hit's face is then one index and one line, not a
/// vertex-index load followed by three position loads and a fourth for
/// the constants. 48 bytes a face more than the constants alone: 3.2 MB
/// for the 66,444 faces of Dabrovic's Sponza.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub(crate) struct Face {
    /// The vertices `v0, v1, v2`, as in `positions`.
    pub(crate) v: [Vec3A; 3],
    /// [`super::attributes::face_constants`] of the vertices.
    pub(crate) constants: Vec4,
}

const _: () = assert!(std::mem::size_of::<Face>() == 64);

impl PreparedMesh {
    /// The kept faces (indices into `positions`).
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangle_storage[..self.triangle_storage.len() - 1]
    }

    /// The kept faces plus one trailing padding face (for sharing with
    /// Embree, which may read past the last element).
    pub fn padded_triangles(&self) -> &[[u32; 3]] {
        &self.triangle_storage
    }

    /// Number of kept faces.
    pub fn len(&self) -> usize {
        self.triangle_storage.len() - 1
    }

    /// Whether no face was kept.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Input face index of kept face `i` (the id every backend reports).
    pub fn face_id(&self, i: usize) -> u32 {
        match &self.face_ids {
            Some(ids) => ids[i],
            None => i as u32,
        }
    }

    /// Index of the kept face whose input index is `face_id`, if kept.
    pub fn kept_index(&self, face_id: u32) -> Option<usize> {
        match &self.face_ids {
            Some(ids) => find_kept(ids, face_id),
            None => ((face_id as usize) < self.len()).then_some(face_id as usize),
        }
    }

    /// Kept face `i`: its vertices and face constants.
    #[inline]
    pub(crate) fn face(&self, i: usize) -> &Face {
        &self.faces[i]
    }

    /// The three vertices of kept face `i` (its [`Face`]'s copy).
    pub fn vertices(&self, i: usize) -> [Vec3; 3] {
        self.faces[i].v.map(Vec3::from)
    }
}

/// The `k` with `ids[k] == id`, for strictly increasing input ids of kept
/// primitives. Since `ids[k] − k` (primitives skipped before kept `k`)
/// never decreases, `k` lies in `[id − s, id]` with `s = ids[last] − last`,
/// the number skipped before the last kept one: a binary search over that
/// window costs O(log s) steps in adjacent memory instead of O(log n)
/// cache misses over the whole array (`surface_hit` calls this per hit).
fn find_kept(ids: &[u32], id: u32) -> Option<usize> {
    let last = ids.len().checked_sub(1)?;
    let skipped = ids[last] as usize - last;
    let id_index = id as usize;
    let lo = id_index.saturating_sub(skipped).min(ids.len());
    let hi = id_index.min(last) + 1;
    if lo >= hi {
        return None;
    }
    ids[lo..hi].binary_search(&id).ok().map(|k| lo + k)
}

/// A validated group of spheres.
#[derive(Clone, Debug)]
pub struct PreparedSpheres {
    /// Kept spheres as `(x, y, z, radius)`, Embree's `RTC_FORMAT_FLOAT4`
    /// sphere-point layout, shared with Embree unchanged.
    pub spheres: Vec<Vec4>,
    /// Input index of each kept sphere; `None` when none was removed.
    prim_ids: Option<Vec<u32>>,
}

impl PreparedSpheres {
    /// Input index of kept sphere `i`.
    pub fn prim_id(&self, i: usize) -> u32 {
        match &self.prim_ids {
            Some(ids) => ids[i],
            None => i as u32,
        }
    }

    /// Index of the kept sphere whose input index is `prim_id`, if kept.
    pub fn kept_index(&self, prim_id: u32) -> Option<usize> {
        match &self.prim_ids {
            Some(ids) => find_kept(ids, prim_id),
            None => ((prim_id as usize) < self.spheres.len()).then_some(prim_id as usize),
        }
    }

    /// Kept sphere `i`.
    pub fn sphere(&self, i: usize) -> Sphere {
        let s = self.spheres[i];
        Sphere {
            center: s.truncate(),
            radius: s.w,
        }
    }
}

/// One validated shape.
#[derive(Clone, Debug)]
pub enum PreparedShape {
    /// A triangle mesh.
    Mesh(PreparedMesh),
    /// A group of spheres.
    Spheres(PreparedSpheres),
}

/// Validated geometry that every backend builds from.
#[derive(Clone, Debug, Default)]
pub struct PreparedGeometry {
    /// One entry per input shape (same index = geometry id), even if all of
    /// its primitives were removed.
    pub shapes: Vec<PreparedShape>,
    /// What was removed.
    pub report: PrepareReport,
}

fn coordinate_ok(p: Vec3) -> bool {
    p.is_finite() && p.abs().max_element() <= MAX_COORDINATE
}

impl PreparedGeometry {
    /// Validates `geometry`: out-of-range indices are an error; degenerate
    /// and non-finite primitives are removed and counted.
    pub fn new(geometry: &Geometry) -> Result<Self, AccelError> {
        let mut report = PrepareReport::default();
        let mut shapes = Vec::with_capacity(geometry.shapes.len());
        for (shape_index, shape) in geometry.shapes.iter().enumerate() {
            shapes.push(match shape {
                Shape::Mesh(mesh) => {
                    PreparedShape::Mesh(prepare_mesh(shape_index, mesh, &mut report)?)
                }
                Shape::Spheres(spheres) => {
                    PreparedShape::Spheres(prepare_spheres(shape_index, spheres, &mut report)?)
                }
            });
        }
        Ok(PreparedGeometry { shapes, report })
    }

    /// Number of primitives kept, over all shapes.
    pub fn primitive_count(&self) -> usize {
        self.shapes
            .iter()
            .map(|s| match s {
                PreparedShape::Mesh(m) => m.len(),
                PreparedShape::Spheres(s) => s.spheres.len(),
            })
            .sum()
    }
}

/// Whether the triangle has exactly zero area. Evaluated in `f64`, where
/// the products of `f32` edge components are exact: the `f32` cross product
/// can round to zero for thin triangles that do have area, and removing
/// those would open holes between their neighbours.
fn exactly_collinear(a: Vec3, b: Vec3, c: Vec3) -> bool {
    let (a, b, c) = (a.as_dvec3(), b.as_dvec3(), c.as_dvec3());
    (b - a).cross(c - a) == glam::DVec3::ZERO
}

fn prepare_mesh(
    shape: usize,
    mesh: &TriangleMesh,
    report: &mut PrepareReport,
) -> Result<PreparedMesh, AccelError> {
    if mesh.triangles.len() >= u32::MAX as usize {
        return Err(AccelError::TooManyPrimitives {
            shape,
            count: mesh.triangles.len(),
        });
    }
    let vertex_count = mesh.positions.len();
    let mut kept = Vec::with_capacity(mesh.triangles.len() + 1);
    let mut face_ids = Vec::new();
    for (face, tri) in mesh.triangles.iter().enumerate() {
        if let Some(&index) = tri.iter().find(|&&i| i as usize >= vertex_count) {
            return Err(AccelError::IndexOutOfRange {
                shape,
                face,
                index,
                vertex_count,
            });
        }
        let [a, b, c] = tri.map(|i| mesh.positions[i as usize]);
        let keep = if !(coordinate_ok(a) && coordinate_ok(b) && coordinate_ok(c)) {
            report.non_finite_triangles += 1;
            false
        } else if exactly_collinear(a, b, c) {
            report.degenerate_triangles += 1;
            false
        } else {
            true
        };
        if keep {
            kept.push(*tri);
            face_ids.push(face as u32);
        }
    }
    let filtered = kept.len() != mesh.triangles.len();
    let positions: Vec<Vec3A> = mesh.positions.iter().map(|&p| Vec3A::from(p)).collect();
    let faces = kept
        .iter()
        .map(|t| {
            let v = t.map(|k| positions[k as usize]);
            let constants = super::attributes::face_constants(v[0], v[1], v[2]);
            Face { v, constants }
        })
        .collect();
    kept.push([0, 0, 0]);
    Ok(PreparedMesh {
        positions,
        triangle_storage: kept,
        face_ids: filtered.then_some(face_ids),
        faces,
    })
}

fn prepare_spheres(
    shape: usize,
    spheres: &[Sphere],
    report: &mut PrepareReport,
) -> Result<PreparedSpheres, AccelError> {
    if spheres.len() >= u32::MAX as usize {
        return Err(AccelError::TooManyPrimitives {
            shape,
            count: spheres.len(),
        });
    }
    let mut kept = Vec::with_capacity(spheres.len());
    let mut ids = Vec::with_capacity(spheres.len());
    for (i, s) in spheres.iter().enumerate() {
        let radius_ok = s.radius.is_finite() && s.radius > 0.0 && s.radius <= MAX_COORDINATE;
        if coordinate_ok(s.center) && radius_ok {
            kept.push(s.center.extend(s.radius));
            ids.push(i as u32);
        } else {
            report.invalid_spheres += 1;
        }
    }
    let filtered = kept.len() != spheres.len();
    Ok(PreparedSpheres {
        spheres: kept,
        prim_ids: filtered.then_some(ids),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quad_with_junk() -> TriangleMesh {
        TriangleMesh {
            positions: vec![
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(1.0, 1.0, 0.0),
                Vec3::new(0.0, 1.0, 0.0),
                Vec3::new(f32::NAN, 0.0, 0.0),
                Vec3::new(2e18, 0.0, 0.0),
            ],
            triangles: vec![
                [0, 1, 2],
                [0, 0, 1], // degenerate
                [0, 4, 1], // NaN
                [0, 2, 3],
                [0, 5, 1], // too large
                [1, 2, 1], // degenerate
            ],
        }
    }

    #[test]
    fn find_kept_equals_binary_search() {
        let ids: Vec<u32> = (0..2000u32)
            .filter(|i| i % 7 != 3 && !(500..530).contains(i))
            .collect();
        for id in 0..2100u32 {
            assert_eq!(find_kept(&ids, id), ids.binary_search(&id).ok(), "{id}");
        }
        assert_eq!(find_kept(&[], 0), None);
        assert_eq!(find_kept(&[5], 5), Some(0));
        assert_eq!(find_kept(&[5], 4), None);
    }

    #[test]
    fn filters_and_keeps_input_face_ids() {
        let g = Geometry {
            shapes: vec![Shape::Mesh(quad_with_junk())],
        };
        let p = PreparedGeometry::new(&g).unwrap();
        assert_eq!(p.report.degenerate_triangles, 2);
        assert_eq!(p.report.non_finite_triangles, 2);
        let PreparedShape::Mesh(m) = &p.shapes[0] else {
            panic!("mesh expected")
        };
        assert_eq!(m.len(), 2);
        assert_eq!(m.padded_triangles().len(), 3);
        assert_eq!((m.face_id(0), m.face_id(1)), (0, 3));
        assert_eq!(m.kept_index(3), Some(1));
        assert_eq!(m.kept_index(1), None);
    }

    #[test]
    fn out_of_range_index_is_an_error_naming_the_face() {
        let mut mesh = quad_with_junk();
        mesh.triangles.push([0, 1, 9]);
        let err = PreparedGeometry::new(&Geometry {
            shapes: vec![Shape::Mesh(mesh)],
        })
        .unwrap_err();
        assert!(matches!(
            err,
            AccelError::IndexOutOfRange {
                face: 6,
                index: 9,
                ..
            }
        ));
    }

    #[test]
    fn invalid_spheres_are_removed() {
        let s = |x: f32, r: f32| Sphere {
            center: Vec3::new(x, 0.0, 0.0),
            radius: r,
        };
        let g = Geometry {
            shapes: vec![Shape::Spheres(vec![
                s(0.0, 1.0),
                s(f32::INFINITY, 1.0),
                s(0.0, 0.0),
                s(0.0, f32::NAN),
                s(3.0, 0.5),
            ])],
        };
        let p = PreparedGeometry::new(&g).unwrap();
        assert_eq!(p.report.invalid_spheres, 3);
        let PreparedShape::Spheres(s) = &p.shapes[0] else {
            panic!("spheres expected")
        };
        assert_eq!(s.spheres.len(), 2);
        assert_eq!(s.prim_id(1), 4);
    }

    #[test]
    fn empty_geometry_is_fine() {
        let p = PreparedGeometry::new(&Geometry::default()).unwrap();
        assert_eq!(p.primitive_count(), 0);
        let p = PreparedGeometry::new(&Geometry {
            shapes: vec![Shape::Mesh(TriangleMesh::default())],
        })
        .unwrap();
        assert_eq!(p.primitive_count(), 0);
    }
}
