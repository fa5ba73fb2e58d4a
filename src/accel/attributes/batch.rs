//! [`surface_hit`] for many hits at once: the triangle arithmetic runs on
//! [`WIDTH`] lanes per step, in structure-of-arrays form, so that the
//! compiler vectorises it (four lanes per SSE instruction on the crate's
//! baseline, eight with AVX), with the same bits as the one-hit routine.
//!
//! Per chunk of [`WIDTH`] hits:
//!
//! 1. *gather* (scalar): each triangle hit's ray and vertices (the mesh's
//!    per-face record, [`Face`]: one index, one cache line), one row of
//!    lanes per world axis (every lane's stores at fixed offsets);
//! 2. *kernel* (vectorised): each ray's dominant axis, and the axes of the
//!    ray and of the vertices relative to its origin permuted by selects so
//!    that it is the third, as [`TriangleRay`] permutes them; the
//!    watertight test of [`TriangleRay`] — the
//!    shear constants, the shear, edge functions, determinant, `t` and
//!    barycentrics — then `p = Σ bᵢ·vᵢ` and its error bound (Woop, Benthin
//!    & Wald, JCGT 2013; pbrt-v4 §6.8.5), with the same IEEE operations in
//!    the same order as [`TriangleRay`] and [`surface_hit`] (no fused
//!    multiply-add); `p` and its bound are per-axis sums of the vertices,
//!    the same bits in any axis order;
//! 3. *scatter* (scalar): the [`SurfaceHit`]s.
//!
//! A lane is *exact* when the scalar routine would take the plain path for
//! it: all three edge functions of one strict sign (no `f64` fallback for
//! an edge function that is exactly zero, and inside), a non-zero
//! determinant and a `t` that is not NaN. Every other hit — the fallbacks,
//! a test that misses (the backend's clamped barycentrics are used then),
//! spheres — is recomputed by [`surface_hit`] itself, so every result is
//! [`surface_hit`]'s, bit for bit.
//!
//! # The AVX instance, and what it measured
//!
//! [`surface_hits`] runs the passes compiled with AVX when the CPU has it
//! (`is_x86_feature_detected!`, checked per call; the one `unsafe` call
//! here), so that the kernel's loop runs on 256-bit vectors: the same IEEE
//! operations lane by lane (no fused multiply-add is enabled), the same
//! bits on every CPU (the unit test checks both instances). Callgrind,
//! Cornell box, independent sampler, instructions per sample
//! (`--spp 4` − `--spp 2`): one `surface_hit` per lane 9,496 (692 of them
//! in `surface_hit`); this module with the SSE baseline only 9,588 (785:
//! gathering and scattering the lanes cost more than the four-wide
//! arithmetic saves); with AVX 9,437 (641). Per hit that is ~200
//! instructions against ~220, most of them the gather and scatter (loads,
//! bounds checks, one store per coordinate). Time (1 thread, `--spp 16`,
//! interleaved with the scalar build, 8 and 10 pairs, median of the CPU
//! time ratios): 1.003 and 1.020, within this shared machine's noise. On
//! top of the vertex lanes (`integrator::vertex_lanes`), where the batched
//! loop no longer waited on other results read back from memory, it made
//! the renderer 1.04–1.06× faster (8 pairs each; the loop reads the
//! attributes long after their stores, where it waited on `surface_hit`'s
//! freshly stored result), 8,597 → 8,521 instructions a sample, and the
//! AVX instance 1.015× faster than the SSE one (`docs/benchmarks.md`,
//! "Lambert vertices eight lanes at a time").
//!
//! # Where the gather waited (feat/hitgather)
//!
//! `perf annotate -l` (Cornell box, 32 spp, one thread) of the earlier
//! form, which permuted each lane's axes as it gathered them: the samples
//! sat on the per-lane permutation — the dominant axis (branch-free
//! already, `cmov`), then a table load of the lane's three row offsets,
//! their shifts and extracts, on which the addresses of all fifteen
//! coordinate stores of the lane depended (~25% of the function's
//! samples) — then on the dependent loads of the face (vertex indices,
//! then positions and constants through the mesh) and on the 48-byte
//! per-lane records (row offsets, constants) stored for the scatter pass.
//! Now the lanes go to fixed offsets and the kernel permutes whole rows
//! with selects (`p` and its bound need no permutation), the face is one
//! 64-byte record, the lanes are indexed (no iterator state, no bounds
//! checks) and the scatter pass gets a reference to each face. Callgrind,
//! instructions per sample as above: 7,255 → 7,142 (fixed offsets) →
//! 7,090 (face records) → 7,026 (indexing), this function 632 → 422.
//!
//! Measured and not kept: appending the results instead of `resize`
//! then overwrite (`extend`: 466 → 549 instructions; `push`: 508); a
//! kernel that reads the rays from the batch and the vertices through the
//! face references, with no gather stores at all (LLVM left that loop
//! scalar: 991).
//!
//! [`TriangleRay`]: crate::geometry::TriangleRay

#![allow(unsafe_code)]
#![deny(clippy::undocumented_unsafe_blocks)]

use glam::Vec3;

use super::{SurfaceHit, surface_hit};
use crate::accel::prepare::Face;
use crate::accel::{Hit, PreparedGeometry, PreparedShape};
use crate::geometry::Ray;
use crate::geometry::float::gamma;

/// Lanes per chunk: two SSE vectors (one AVX vector).
pub const WIDTH: usize = 8;

/// One value per lane.
type Lanes = [f32; WIDTH];

/// Three coordinates per lane in world axes: row `a` (lanes `a·WIDTH..`)
/// is axis `a`. Every lane's coordinates go to fixed offsets, whatever its
/// ray's dominant axis: the kernel permutes them with selects.
type Rows = [f32; 3 * WIDTH];

/// The kernel's input for one chunk.
#[derive(Clone, Copy)]
#[repr(align(32))]
struct Input {
    /// Ray origin and direction.
    o: Rows,
    d: Rows,
    /// The triangle's vertices `v0, v1, v2`, as stored.
    v: [Rows; 3],
    /// The face's error term γ(7)·max‖vᵢ‖∞ (`face_constants`).
    face_error: Lanes,
}

/// The kernel's output for one chunk.
#[derive(Clone, Copy)]
#[repr(align(32))]
struct Output {
    t: Lanes,
    /// The barycentric weights of `v1`, `v2`.
    uv: [Lanes; 2],
    p: Rows,
    p_error: Rows,
    /// Whether the lane's values are `surface_hit`'s (module doc).
    exact: [bool; WIDTH],
}

/// Per lane, the face whose hit goes through the kernel (`None`: a miss,
/// past the end, or a hit that [`surface_hit`] computes).
type Faces<'g> = [Option<&'g Face>; WIDTH];

/// Sets `out[k]` to `surface_hit(geometry, &rays[k], &hits[k])` for every
/// hit `hits[k]` (`out` is resized to `hits.len()`; its values at misses
/// are unspecified).
///
/// # Panics
/// If the lengths differ, or as [`surface_hit`] does.
pub fn surface_hits(
    geometry: &PreparedGeometry,
    rays: &[Ray],
    hits: &[Hit],
    out: &mut Vec<SurfaceHit>,
) {
    assert_eq!(rays.len(), hits.len(), "one ray per hit");
    #[cfg(target_arch = "x86_64")]
    if is_x86_feature_detected!("avx") {
        // SAFETY: the CPU has AVX, the one feature `surface_hits_avx` is
        // compiled with (checked just above); the arguments are ordinary
        // references.
        unsafe { surface_hits_avx(geometry, rays, hits, out) };
        return;
    }
    surface_hits_with(geometry, rays, hits, out);
}

/// [`surface_hits_with`] compiled with AVX: the kernel's loop runs on
/// 256-bit vectors (eight lanes per instruction). The same IEEE operations
/// (no fused multiply-add is enabled), so the same bits.
///
/// # Safety
///
/// The CPU must have AVX.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn surface_hits_avx(
    geometry: &PreparedGeometry,
    rays: &[Ray],
    hits: &[Hit],
    out: &mut Vec<SurfaceHit>,
) {
    surface_hits_with(geometry, rays, hits, out);
}

/// [`surface_hits`] for equal lengths, inlined into each instruction-set
/// instance.
#[inline(always)]
fn surface_hits_with(
    geometry: &PreparedGeometry,
    rays: &[Ray],
    hits: &[Hit],
    out: &mut Vec<SurfaceHit>,
) {
    out.resize(hits.len(), MISS_PLACEHOLDER);
    let mut input = Input {
        o: [0.0; 3 * WIDTH],
        d: [1.0; 3 * WIDTH],
        v: [[0.0; 3 * WIDTH]; 3],
        face_error: [0.0; WIDTH],
    };
    let mut output = Output {
        t: [0.0; WIDTH],
        uv: [[0.0; WIDTH]; 2],
        p: [0.0; 3 * WIDTH],
        p_error: [0.0; 3 * WIDTH],
        exact: [false; WIDTH],
    };
    let n = hits.len().min(rays.len()).min(out.len());
    for start in (0..n).step_by(WIDTH) {
        let end = n.min(start + WIDTH);
        let (rays, hits) = (&rays[start..end], &hits[start..end]);
        let faces = gather(geometry, rays, hits, &mut input);
        kernel(&input, &mut output);
        scatter(geometry, rays, hits, &faces, &output, &mut out[start..end]);
    }
}

/// What `out` holds at misses.
const MISS_PLACEHOLDER: SurfaceHit = SurfaceHit {
    t: f32::INFINITY,
    p: Vec3::ZERO,
    p_error: Vec3::ZERO,
    ng: Vec3::ZERO,
    uv: (0.0, 0.0),
    geom_id: Hit::INVALID_ID,
    prim_id: Hit::INVALID_ID,
};

/// Stores `v` as lane `l` of `rows`.
#[inline(always)]
fn put(rows: &mut Rows, l: usize, v: Vec3) {
    let l = l % WIDTH;
    rows[l] = v.x;
    rows[WIDTH + l] = v.y;
    rows[2 * WIDTH + l] = v.z;
}

/// Lane `l` of `rows`.
#[inline(always)]
fn get(rows: &Rows, l: usize) -> Vec3 {
    let l = l % WIDTH;
    Vec3::new(rows[l], rows[WIDTH + l], rows[2 * WIDTH + l])
}

/// Pass 1: the kernel's input for the triangle hits of one chunk (at most
/// [`WIDTH`] lanes), and each lane's face if it goes through the kernel.
/// Other lanes keep stale inputs, whose results are ignored.
#[inline(always)]
fn gather<'g>(
    geometry: &'g PreparedGeometry,
    rays: &[Ray],
    hits: &[Hit],
    input: &mut Input,
) -> Faces<'g> {
    let mut faces = [None; WIDTH];
    // Indexed below the shortest length: no bounds checks, no iterator
    // state (callgrind: ~25 instructions a lane for `zip`/`take`/indexing).
    let n = rays.len().min(hits.len()).min(WIDTH);
    for l in 0..n {
        let (ray, hit) = (&rays[l], &hits[l]);
        let Some(PreparedShape::Mesh(mesh)) = geometry.shapes.get(hit.geom_id as usize) else {
            // A miss (its id is out of range) or a sphere.
            continue;
        };
        let Some(face) = mesh.kept_index(hit.prim_id).map(|i| mesh.face(i)) else {
            continue;
        };
        put(&mut input.o, l, ray.o);
        put(&mut input.d, l, ray.d);
        for (rows, &v) in input.v.iter_mut().zip(&face.v) {
            put(rows, l, v.into());
        }
        input.face_error[l] = face.constants.w;
        faces[l] = Some(face);
    }
    faces
}

/// Pass 2: the triangle arithmetic on every lane (module doc), in the
/// order of [`TriangleRay`] and [`surface_hit`]. Straight-line per lane,
/// so that the loop vectorises: the dominant axis and the permutation of
/// the axes are selects.
///
/// [`TriangleRay`]: crate::geometry::TriangleRay
#[inline(always)]
fn kernel(input: &Input, out: &mut Output) {
    const X: usize = 0;
    const Y: usize = WIDTH;
    const Z: usize = 2 * WIDTH;
    let g7 = gamma(7);
    let (o, d, [v0, v1, v2]) = (&input.o, &input.d, &input.v);
    for l in 0..WIDTH {
        // The dominant axis kz, ties to the lowest index, as
        // `TriangleRay::new` chooses it.
        let (ax, ay, az) = (d[X + l].abs(), d[Y + l].abs(), d[Z + l].abs());
        let k0 = (ax >= ay) & (ax >= az);
        let k1 = !k0 & (ay >= az);
        // `(x, y, z)` permuted so that the third is axis kz: the first is
        // axis kz + 1, the second kz + 2 (mod 3).
        let permute = |x: f32, y: f32, z: f32| {
            let first = if k0 {
                y
            } else if k1 {
                z
            } else {
                x
            };
            let second = if k0 {
                z
            } else if k1 {
                x
            } else {
                y
            };
            let third = if k0 {
                x
            } else if k1 {
                y
            } else {
                z
            };
            (first, second, third)
        };
        let (dx, dy, dz) = permute(d[X + l], d[Y + l], d[Z + l]);
        // Shear constants (`TriangleRay::new`).
        let (sx, sy, sz) = (dx / dz, dy / dz, 1.0 / dz);
        // Vertices relative to the origin (per axis, so in any order),
        // permuted, sheared.
        let rel = |v: &Rows| {
            permute(
                v[X + l] - o[X + l],
                v[Y + l] - o[Y + l],
                v[Z + l] - o[Z + l],
            )
        };
        let ((ax, ay, az), (bx, by, bz), (cx, cy, cz)) = (rel(v0), rel(v1), rel(v2));
        let ax = ax - sx * az;
        let ay = ay - sy * az;
        let bx = bx - sx * bz;
        let by = by - sy * bz;
        let cx = cx - sx * cz;
        let cy = cy - sy * cz;
        // Edge functions, determinant, scaled distance.
        let u = cx * by - cy * bx;
        let v = ax * cy - ay * cx;
        let w = bx * ay - by * ax;
        let det = u + v + w;
        let t_scaled = u * (sz * az) + v * (sz * bz) + w * (sz * cz);
        let rcp_det = 1.0 / det;
        let t = t_scaled * rcp_det;
        let positive = (u > 0.0) & (v > 0.0) & (w > 0.0);
        let negative = (u < 0.0) & (v < 0.0) & (w < 0.0);
        // `t == t`: not NaN, the scalar test's `t ∈ [−∞, ∞]`.
        #[allow(clippy::eq_op)]
        let t_ok = t == t;
        out.exact[l] = (positive | negative) & (det != 0.0) & t_ok;
        out.t[l] = t;
        let (b0, b1, b2) = (u * rcp_det, v * rcp_det, w * rcp_det);
        out.uv[0][l] = b1;
        out.uv[1][l] = b2;
        // The point and its bound, axis by axis, in world axes.
        for j in [X, Y, Z] {
            let (w0, w1, w2) = (b0 * v0[j + l], b1 * v1[j + l], b2 * v2[j + l]);
            out.p[j + l] = w0 + w1 + w2;
            let abs_sum = w0.abs() + w1.abs() + w2.abs();
            out.p_error[j + l] = g7 * abs_sum + input.face_error[l];
        }
    }
}

/// Pass 3: the chunk's results: the kernel's where exact, [`surface_hit`]'s
/// at other hits.
#[inline(always)]
fn scatter(
    geometry: &PreparedGeometry,
    rays: &[Ray],
    hits: &[Hit],
    faces: &Faces<'_>,
    r: &Output,
    out: &mut [SurfaceHit],
) {
    let n = rays.len().min(hits.len()).min(out.len()).min(WIDTH);
    for l in 0..n {
        let (ray, hit) = (&rays[l], &hits[l]);
        match faces[l] {
            Some(face) if r.exact[l] => {
                out[l] = SurfaceHit {
                    t: r.t[l],
                    p: get(&r.p, l),
                    p_error: get(&r.p_error, l),
                    ng: face.constants.truncate(),
                    uv: (r.uv[0][l], r.uv[1][l]),
                    geom_id: hit.geom_id,
                    prim_id: hit.prim_id,
                };
            }
            None if !hit.is_hit() => {}
            _ => out[l] = surface_hit(geometry, ray, hit),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::{Geometry, Shape, Sphere, TriangleMesh};
    use crate::geometry::intersect_triangle;

    /// SplitMix64: a small deterministic generator for the test cases.
    struct Rng(u64);

    impl Rng {
        fn next(&mut self) -> u64 {
            self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^ (z >> 31)
        }

        /// Uniform in [0, 1).
        fn unit(&mut self) -> f32 {
            (self.next() >> 40) as f32 / (1u64 << 24) as f32
        }

        fn range(&mut self, lo: f32, hi: f32) -> f32 {
            lo + (hi - lo) * self.unit()
        }

        fn below(&mut self, n: usize) -> usize {
            (self.next() % n as u64) as usize
        }

        fn vec(&mut self, scale: f32) -> Vec3 {
            Vec3::new(
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
            ) * scale
        }
    }

    /// Every field's bits, so that `-0.0 ≠ 0.0` and NaN equals itself.
    fn bits(h: &SurfaceHit) -> [u32; 14] {
        let v = |v: Vec3| [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()];
        let [p, e, n] = [v(h.p), v(h.p_error), v(h.ng)];
        [
            h.t.to_bits(),
            p[0],
            p[1],
            p[2],
            e[0],
            e[1],
            e[2],
            n[0],
            n[1],
            n[2],
            h.uv.0.to_bits(),
            h.uv.1.to_bits(),
            h.geom_id,
            h.prim_id,
        ]
    }

    /// Triangles at many scales, axis-aligned ones with exact vertex and
    /// edge hits, a fan sharing edges, a mesh with a removed (degenerate)
    /// face so that ids and indices differ, and spheres.
    fn geometry(rng: &mut Rng) -> Geometry {
        let mut shapes = Vec::new();
        for scale in [1.0, 1e-3, 1e-20, 1e4, 1e15] {
            let mut mesh = TriangleMesh::default();
            for f in 0..40 {
                let base = mesh.positions.len() as u32;
                let center = rng.vec(scale);
                for _ in 0..3 {
                    mesh.positions.push(center + rng.vec(scale));
                }
                if f == 7 {
                    // Degenerate: removed by `PreparedGeometry::new`.
                    mesh.positions[base as usize + 2] = mesh.positions[base as usize];
                }
                mesh.triangles.push([base, base + 1, base + 2]);
            }
            shapes.push(Shape::Mesh(mesh));
        }
        // Axis-aligned unit triangles in each plane, both windings, and a
        // fan around the origin sharing its edges.
        let mut mesh = TriangleMesh::default();
        for axis in 0..3 {
            let e = |i: usize| Vec3::AXES[(axis + i) % 3];
            let base = mesh.positions.len() as u32;
            mesh.positions.extend([Vec3::ZERO, e(1), e(2), e(1) + e(2)]);
            mesh.triangles
                .extend([[base, base + 1, base + 2], [base + 3, base + 2, base + 1]]);
        }
        let center = mesh.positions.len() as u32;
        mesh.positions.push(Vec3::new(0.0, 0.0, 0.25));
        for k in 0..6 {
            let a = k as f32 * std::f32::consts::TAU / 6.0;
            mesh.positions.push(Vec3::new(a.cos(), a.sin(), 0.0));
        }
        for k in 0..6 {
            mesh.triangles
                .push([center, center + 1 + k, center + 1 + (k + 1) % 6]);
        }
        shapes.push(Shape::Mesh(mesh));
        shapes.push(Shape::Spheres(vec![
            Sphere {
                center: Vec3::ZERO,
                radius: 1.0,
            },
            Sphere {
                center: Vec3::new(3.0, 0.5, -2.0),
                radius: 0.25,
            },
        ]));
        Geometry { shapes }
    }

    /// A ray toward a point of face `f` of `mesh` (inside, on an edge, at
    /// a vertex, or outside), from a random origin or along an axis with
    /// `±0` components, or with tied direction components.
    fn ray_toward(rng: &mut Rng, [v0, v1, v2]: [Vec3; 3]) -> Ray {
        let scale = v0.abs().max(v1.abs()).max(v2.abs()).max_element();
        let target = match rng.below(6) {
            0 => v0,
            1 => v1,
            2 => 0.5 * (v1 + v2),
            3 => {
                let (a, b) = (rng.unit(), rng.unit());
                v0 + a * (v1 - v0) + (1.0 - a) * b * (v2 - v0)
            }
            4 => v0 + 1.5 * (v1 - v0),
            _ => v2 + rng.range(-0.01, 0.01) * (v1 - v0),
        };
        match rng.below(4) {
            0 => {
                // Along an axis, with signed zeros elsewhere.
                let axis = rng.below(3);
                let mut d = [0.0f32; 3];
                for (i, c) in d.iter_mut().enumerate() {
                    let sign = if rng.below(2) == 0 { 1.0 } else { -1.0 };
                    *c = sign * if i == axis { 1.0 } else { 0.0 };
                }
                let d = Vec3::from_array(d);
                Ray::new(target - d * (2.0 * scale), d)
            }
            1 => {
                // Two components of equal magnitude (the dominant axis
                // tie), the third smaller.
                let mut d = [rng.range(-0.5, 0.5); 3];
                let [i, j] = [rng.below(3), rng.below(3)];
                d[i] = if rng.below(2) == 0 { 1.0 } else { -1.0 };
                d[j] = if rng.below(2) == 0 { 1.0 } else { -1.0 };
                let d = Vec3::from_array(d);
                Ray::new(target - d * (2.0 * scale), d)
            }
            _ => {
                let o = target + rng.vec(3.0 * scale);
                Ray::new(o, target - o)
            }
        }
    }

    #[test]
    fn batched_attributes_are_surface_hit_bit_for_bit() {
        let mut rng = Rng(7);
        let prepared = PreparedGeometry::new(&geometry(&mut rng)).unwrap();
        let (mut rays, mut hits) = (Vec::new(), Vec::new());
        let mut plain = 0;
        for _ in 0..20_000 {
            let geom_id = rng.below(prepared.shapes.len());
            let (ray, prim_id) = match &prepared.shapes[geom_id] {
                PreparedShape::Mesh(mesh) => {
                    let i = rng.below(mesh.len());
                    let prim_id = (0..u32::MAX).find(|&id| mesh.kept_index(id) == Some(i));
                    let ray = ray_toward(&mut rng, mesh.vertices(i));
                    let [v0, v1, v2] = mesh.vertices(i);
                    plain += usize::from(intersect_triangle(&ray, v0, v1, v2).is_some());
                    (ray, prim_id.unwrap())
                }
                PreparedShape::Spheres(_) => {
                    let o = rng.vec(4.0);
                    (Ray::new(o, -o), rng.below(2) as u32)
                }
            };
            let hit = Hit {
                t: rng.range(0.0, 2.0),
                u: rng.range(-0.2, 1.2),
                v: rng.range(-0.2, 1.2),
                ng: Vec3::Z,
                geom_id: geom_id as u32,
                prim_id,
            };
            rays.push(ray);
            // Some misses between the hits.
            hits.push(if rng.below(10) == 0 { Hit::MISS } else { hit });
        }
        // Most rays take the plain path of the test, many do not.
        assert!(plain > 5_000 && plain < 15_000, "{plain} plain hits");
        let mut out = Vec::new();
        // Batches of every length modulo the chunk width.
        let mut start = 0;
        for len in (0..).map(|k| 1 + k % (3 * WIDTH)) {
            if start >= rays.len() {
                break;
            }
            let end = (start + len).min(rays.len());
            let (rays, hits) = (&rays[start..end], &hits[start..end]);
            // The entry point (AVX where the CPU has it), then the baseline
            // instance.
            for avx in [true, false] {
                if avx {
                    surface_hits(&prepared, rays, hits, &mut out);
                } else {
                    out.clear();
                    surface_hits_with(&prepared, rays, hits, &mut out);
                }
                assert_eq!(out.len(), end - start);
                for ((ray, hit), got) in rays.iter().zip(hits).zip(&out) {
                    if hit.is_hit() {
                        let want = surface_hit(&prepared, ray, hit);
                        assert_eq!(
                            bits(got),
                            bits(&want),
                            "{ray:?} {hit:?}: {got:?} != {want:?}"
                        );
                    }
                }
            }
            start = end;
        }
    }
}
