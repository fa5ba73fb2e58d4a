//! Embree hits against analytic answers: a closed cube mesh and analytic
//! spheres (t, u, v, ng, geom_id, prim_id in Embree's conventions, with
//! filtered junk primitives in between so input ids are exercised), tnear and
//! tfar, a single triangle, empty scenes and shapes without primitives, build
//! statistics and versions.

mod embree_common;

use embree_common::embree_test;
#[cfg(ember_embree)]
use {
    ember::accel::embree::{self, EmbreeAccel, EmbreeOptions},
    ember::accel::{
        Accel, AccelOptions, BuildQuality, Coherence, Geometry, Hit, PreparedGeometry, Shape,
        Sphere, TriangleMesh,
    },
    ember::geometry::Ray,
    embree_common::*,
    glam::Vec3,
    std::sync::Arc,
};

#[cfg(ember_embree)]
fn build(geometry: &Geometry) -> EmbreeAccel {
    let prepared = Arc::new(PreparedGeometry::new(geometry).expect("valid test geometry"));
    EmbreeAccel::build(prepared, &AccelOptions::default()).expect("Embree builds")
}

#[cfg(ember_embree)]
const CUBE_CENTER: Vec3 = Vec3::new(0.5, -0.25, 0.3);

/// Shapes: 0 empty mesh, 1 cube with junk faces, 2 spheres with invalid ones,
/// 3 an all-degenerate mesh, 4 no spheres. Returns the geometry, the input
/// ids of the cube's real faces, and the cube.
#[cfg(ember_embree)]
fn analytic_scene() -> (Geometry, Vec<u32>, TriangleMesh) {
    let cube = cube(CUBE_CENTER, 1.0);
    let (junky, ids) = with_junk_faces(&cube);
    let s = |x: f32, y: f32, r: f32| Sphere {
        center: Vec3::new(x, y, 0.0),
        radius: r,
    };
    let spheres = vec![
        s(10.0, 0.0, 1.0),
        s(f32::NAN, 0.0, 1.0),
        s(10.0, 4.0, 1.5),
        s(10.0, -4.0, 0.0),
        s(10.0, -4.0, 0.5),
    ];
    let degenerate = TriangleMesh {
        positions: vec![Vec3::ZERO, Vec3::X, Vec3::X * 2.0],
        triangles: vec![[0, 1, 2], [1, 1, 0]],
    };
    let geometry = Geometry {
        shapes: vec![
            Shape::Mesh(TriangleMesh::default()),
            Shape::Mesh(junky),
            Shape::Spheres(spheres),
            Shape::Mesh(degenerate),
            Shape::Spheres(Vec::new()),
        ],
    };
    (geometry, ids, cube)
}

/// Entry parameter of `ray` into the cube (slab test in f64).
#[cfg(ember_embree)]
fn cube_entry(ray: &Ray, center: Vec3, half: f32) -> f64 {
    let (o, d) = (ray.o.as_dvec3(), ray.d.as_dvec3());
    let (lo, hi) = (
        center.as_dvec3() - half as f64,
        center.as_dvec3() + half as f64,
    );
    let (t0, t1) = ((lo - o) / d, (hi - o) / d);
    t0.min(t1).max_element()
}

embree_test! {
    fn closed_mesh_hits_match_analytic_answer() {
        let (geometry, ids, cube) = analytic_scene();
        let accel = build(&geometry);
        let mut rng = rng(1);
        let mut checked = 0;
        for _ in 0..4000 {
            let o = CUBE_CENTER + unit_vector(&mut rng) * 5.0;
            let target = CUBE_CENTER
                + Vec3::new(uniform_in(&mut rng, -1.0, 1.0), uniform_in(&mut rng, -1.0, 1.0), uniform_in(&mut rng, -1.0, 1.0));
            let ray = Ray::new(o, (target - o) * uniform_in(&mut rng, 0.3, 3.0));
            let t = cube_entry(&ray, CUBE_CENTER, 1.0);
            let p = ray.o.as_dvec3() + t * ray.d.as_dvec3();
            // The real face containing p, away from edges and diagonals.
            let found = cube.triangles.iter().enumerate().find_map(|(k, tri)| {
                let verts = tri.map(|i| cube.positions[i as usize]);
                let n = (verts[1] - verts[0]).cross(verts[2] - verts[0]).as_dvec3();
                if n.dot(p - verts[0].as_dvec3()).abs() > 1e-9 {
                    return None;
                }
                let (u, v) = barycentrics(p, verts);
                (u.min(v).min(1.0 - u - v) > 1e-3).then_some((k, u, v, verts))
            });
            let Some((k, u, v, verts)) = found else { continue };
            let hit = accel.intersect(&ray).expect("ray aimed into the cube hits it");
            assert_eq!((hit.geom_id, hit.prim_id), (1, ids[k]), "ray {ray:?}");
            assert!(close(hit.t as f64, t, 1e-5), "t {} vs {t}", hit.t);
            assert!((hit.u as f64 - u).abs() < 1e-4 && (hit.v as f64 - v).abs() < 1e-4,
                "uv ({}, {}) vs ({u}, {v})", hit.u, hit.v);
            let ng = (verts[1] - verts[0]).cross(verts[2] - verts[0]);
            assert!((hit.ng - ng).length() <= 1e-5 * ng.length(), "ng {:?} vs {ng:?}", hit.ng);
            assert!(accel.occluded(&ray));
            checked += 1;
        }
        assert!(checked > 3000, "only {checked} rays checked");
    }
}

embree_test! {
    fn sphere_hits_match_analytic_answer() {
        let (geometry, _, _) = analytic_scene();
        let accel = build(&geometry);
        // Input index → (center, radius) of the valid spheres.
        let spheres = [(0u32, Vec3::new(10.0, 0.0, 0.0), 1.0f32), (2, Vec3::new(10.0, 4.0, 0.0), 1.5), (4, Vec3::new(10.0, -4.0, 0.0), 0.5)];
        let mut rng = rng(2);
        let mut hits_per_sphere = [0; 3];
        for i in 0..3000 {
            let (_, c, r) = spheres[i % 3];
            let o = Vec3::new(16.0, uniform_in(&mut rng, -6.0, 6.0), uniform_in(&mut rng, -6.0, 6.0));
            let target = c + unit_vector(&mut rng) * r * uniform(&mut rng).sqrt();
            let ray = Ray::new(o, (target - o) * uniform_in(&mut rng, 0.2, 2.0));
            let expected = spheres
                .iter()
                .enumerate()
                .filter_map(|(j, &(id, c, r))| ray_sphere(&ray, c, r).map(|t| (t, j, id, c, r)))
                .min_by(|a, b| a.0.total_cmp(&b.0));
            let (t, j, id, c, r) = expected.expect("aimed at a sphere");
            let hit = accel.intersect(&ray).expect("ray aimed at a sphere hits");
            assert_eq!((hit.geom_id, hit.prim_id), (2, id), "ray {ray:?}");
            assert!(close(hit.t as f64, t, 1e-4), "t {} vs {t}", hit.t);
            assert_eq!((hit.u, hit.v), (0.0, 0.0));
            // Embree's sphere normal is p − center (length r).
            let p = ray.o.as_dvec3() + t * ray.d.as_dvec3();
            let n = p - c.as_dvec3();
            assert!((hit.ng.as_dvec3() - n).length() <= 1e-3 * r as f64, "ng {:?} vs {n:?}", hit.ng);
            hits_per_sphere[j] += 1;
        }
        assert!(hits_per_sphere.iter().all(|&n| n > 500), "{hits_per_sphere:?}");
    }
}

embree_test! {
    fn tnear_and_tfar_bound_the_segment() {
        let (geometry, ids, cube) = analytic_scene();
        let accel = build(&geometry);
        let o = Vec3::new(-5.0, 0.1, 0.2);
        let d = Vec3::new(2.0, 0.0, 0.0);
        let entry = (CUBE_CENTER.x - 1.0 - o.x) / d.x;
        let exit = (CUBE_CENTER.x + 1.0 - o.x) / d.x;
        let seg = |tnear: f32, tfar: f32| Ray::segment(o, d, tnear, tfar);

        assert!(accel.intersect(&seg(0.0, entry * 0.999)).is_none());
        assert!(!accel.occluded(&seg(0.0, entry * 0.999)));
        let near = accel.intersect(&seg(0.0, entry * 1.001)).expect("hit before tfar");
        assert!(close(near.t as f64, entry as f64, 1e-6));
        assert!(accel.occluded(&seg(0.0, entry * 1.001)));
        assert!(near.ng.dot(d) < 0.0, "entering the −x face");

        // Starting past the entry: the exit (+x) face, seen from inside.
        let far = accel.intersect(&seg(entry * 1.001, f32::INFINITY)).expect("exit face");
        assert!(close(far.t as f64, exit as f64, 1e-6));
        assert!(far.ng.dot(d) > 0.0, "outward normal of the +x face");
        let k = ids.iter().position(|&id| id == far.prim_id).expect("a real face");
        let [a, b, c] = cube.triangles[k].map(|i| cube.positions[i as usize].x);
        assert!(a == b && b == c && a == CUBE_CENTER.x + 1.0);

        // Past the exit the next thing on this line is sphere 0 (x = 9).
        let next = accel.intersect(&seg(exit * 1.001, f32::INFINITY)).expect("sphere");
        assert_eq!((next.geom_id, next.prim_id), (2, 0));
        assert!(accel.intersect(&seg(exit * 1.001, next.t * 0.999)).is_none());
    }
}

embree_test! {
    fn single_triangle() {
        let mesh = TriangleMesh {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y],
            triangles: vec![[0, 1, 2]],
        };
        let accel = build(&Geometry { shapes: vec![Shape::Mesh(mesh)] });
        let hit = accel
            .intersect(&Ray::new(Vec3::new(0.25, 0.5, 2.0), Vec3::new(0.0, 0.0, -0.5)))
            .expect("hit");
        assert!((hit.t - 4.0).abs() < 1e-6);
        assert!((hit.u - 0.25).abs() < 1e-6 && (hit.v - 0.5).abs() < 1e-6);
        assert_eq!(hit.ng, Vec3::Z);
        assert_eq!((hit.geom_id, hit.prim_id), (0, 0));
        assert!(accel.intersect(&Ray::new(Vec3::new(0.75, 0.5, 2.0), -Vec3::Z)).is_none());
        assert_eq!(accel.stats().primitives, 1);
    }
}

embree_test! {
    fn empty_scenes_and_shapes_without_primitives_miss_everything() {
        let all_dropped = Geometry {
            shapes: vec![
                Shape::Mesh(TriangleMesh::default()),
                Shape::Mesh(TriangleMesh { positions: vec![Vec3::ZERO, Vec3::X], triangles: vec![[0, 1, 1]] }),
                Shape::Spheres(Vec::new()),
                Shape::Spheres(vec![Sphere { center: Vec3::ZERO, radius: -1.0 }]),
            ],
        };
        for geometry in [Geometry::default(), all_dropped] {
            let accel = build(&geometry);
            assert_eq!(accel.stats().primitives, 0);
            let rays = random_rays(500, 3);
            let mut hits = vec![Hit::MISS; rays.len()];
            accel.intersect_batch(&rays, &mut hits, Coherence::Incoherent);
            let mut occluded = vec![true; rays.len()];
            accel.occluded_batch(&rays, &mut occluded, Coherence::Incoherent);
            for (i, ray) in rays.iter().enumerate() {
                assert!(accel.intersect(ray).is_none());
                assert!(!accel.occluded(ray));
                assert_eq!(hits[i], Hit::MISS);
                assert!(!occluded[i]);
            }
        }
    }
}

embree_test! {
    fn every_build_quality_and_the_robust_flag_give_the_same_hits() {
        let geometry = Arc::new(PreparedGeometry::new(&mixed_scene()).expect("valid"));
        let rays = random_rays(2000, 4);
        let reference: Vec<Option<Hit>> = {
            let accel = EmbreeAccel::build(geometry.clone(), &AccelOptions::default()).expect("build");
            rays.iter().map(|r| accel.intersect(r)).collect()
        };
        for quality in [BuildQuality::Low, BuildQuality::Medium, BuildQuality::High] {
            for robust in [false, true] {
                let options = AccelOptions { quality, robust, threads: Some(1), ..AccelOptions::default() };
                let accel = EmbreeAccel::build(geometry.clone(), &options).expect("build");
                let differing = rays
                    .iter()
                    .zip(&reference)
                    .filter(|(r, h)| accel.intersect(r).map(|x| (x.geom_id, x.prim_id)) != h.map(|x| (x.geom_id, x.prim_id)))
                    .count();
                // Different BVHs may break exact ties (shared edges) differently.
                assert!(differing <= 2, "{quality:?} robust={robust}: {differing} rays differ");
            }
        }
    }
}

embree_test! {
    fn build_stats_report_time_memory_and_primitives() {
        let geometry = Arc::new(PreparedGeometry::new(&mixed_scene()).expect("valid"));
        let accel = EmbreeAccel::build_with(geometry.clone(), &EmbreeOptions::default()).expect("build");
        let stats = accel.stats();
        assert_eq!(stats.primitives, geometry.primitive_count());
        assert!(stats.build_time.as_nanos() > 0);
        // A BVH over ~2200 primitives takes kilobytes; Embree's monitor saw it.
        assert!(stats.memory_bytes > 16 * 1024, "memory {}", stats.memory_bytes);
        assert!(accel.build_peak_bytes() >= stats.memory_bytes);
        println!(
            "{} primitives: build {:?}, {} bytes held ({:.1} per primitive), peak {} bytes",
            stats.primitives,
            stats.build_time,
            stats.memory_bytes,
            stats.memory_bytes as f64 / stats.primitives as f64,
            accel.build_peak_bytes()
        );
    }
}

embree_test! {
    fn versions_are_reported_and_consistent() {
        let library = embree::version().expect("device");
        let header = embree::header_version();
        let info = embree::device_info().expect("device");
        println!("Embree library {library}, headers {header}, found by build.rs as: {}", embree::BUILD_SOURCE);
        println!("{info:?}");
        assert_eq!(library.major, header.major, "headers and library of one major version");
        assert!(header <= library, "headers {header} newer than library {library}");
        assert_eq!(cfg!(ember_embree4), header.major >= 4);
        assert!(!info.backface_culling, "ember's hit semantics assume no back-face culling");
    }
}
