//! Embree batch queries against single-ray queries (every batch mode this
//! library has, coherent and incoherent, with invalid rays mixed in), the
//! native loops against the Rust API, and tracing one committed scene from
//! many rayon threads.

mod embree_common;

use embree_common::embree_test;
#[cfg(ember_embree)]
use {
    ember::accel::embree::{
        BatchMode, BatchOptions, DeviceInfo, EmbreeAccel, MxcsrPolicy, TraceableRays,
    },
    ember::accel::{Accel, AccelError, AccelOptions, Coherence, Geometry, Hit, PreparedGeometry},
    ember::geometry::Ray,
    embree_common::*,
    rayon::prelude::*,
    std::sync::Arc,
};

#[cfg(ember_embree)]
fn build(geometry: &Geometry) -> EmbreeAccel {
    let prepared = Arc::new(PreparedGeometry::new(geometry).expect("valid test geometry"));
    EmbreeAccel::build(prepared, &AccelOptions::default()).expect("Embree builds")
}

/// The modes this library implements.
#[cfg(ember_embree)]
fn supported_modes(info: &DeviceInfo) -> Vec<BatchMode> {
    BatchMode::EXPLICIT
        .into_iter()
        .filter(|m| match m {
            BatchMode::Stream => info.ray_stream,
            BatchMode::Packet4 => info.native_ray4,
            BatchMode::Packet8 => info.native_ray8,
            BatchMode::Packet16 => info.native_ray16,
            _ => true,
        })
        .chain([BatchMode::Auto])
        .collect()
}

/// 4000 random rays with invalid ones at the start, in the middle (alone and
/// in a run) and at the end; the mixed scene has junk faces so id mapping
/// is exercised.
#[cfg(ember_embree)]
fn rays_with_invalid_ones() -> Vec<Ray> {
    let mut rays = random_rays(4000, 11);
    let bad = invalid_rays();
    rays.insert(0, bad[0]);
    rays.insert(1234, bad[1]);
    for (k, r) in bad.iter().enumerate() {
        rays.insert(2000 + k, *r);
    }
    rays.push(bad[4]);
    rays
}

#[cfg(ember_embree)]
fn junk_mixed_scene() -> Geometry {
    let mut g = mixed_scene();
    if let ember::accel::Shape::Mesh(m) = &g.shapes[0] {
        let (junky, _) = with_junk_faces(m);
        g.shapes[0] = ember::accel::Shape::Mesh(junky);
    }
    g
}

embree_test! {
    fn batch_equals_single_in_every_mode() {
        let accel = build(&junk_mixed_scene());
        let scene = accel.scene();
        let rays = rays_with_invalid_ones();
        let single: Vec<Hit> = rays.iter().map(|r| accel.intersect(r).unwrap_or(Hit::MISS)).collect();
        let single_occ: Vec<bool> = rays.iter().map(|r| accel.occluded(r)).collect();
        let hit_count = single.iter().filter(|h| h.is_hit()).count();
        assert!(hit_count > 1000 && hit_count < rays.len() - 500, "{hit_count} hits: test rays too uniform");
        for mode in supported_modes(scene.device_info()) {
            for coherent in [false, true] {
                let options = BatchOptions { mode, coherent };
                let mut hits = vec![Hit { t: -1.0, ..Hit::MISS }; rays.len()];
                scene.intersect_batch(&rays, &mut hits, options).expect("batch");
                let mut occluded = vec![true; rays.len()];
                scene.occluded_batch(&rays, &mut occluded, options).expect("batch");
                for i in 0..rays.len() {
                    let (b, s) = (hits[i], single[i]);
                    // Packet kernels may round differently in the last bits.
                    let same = (b.geom_id, b.prim_id) == (s.geom_id, s.prim_id)
                        && (b.t - s.t).abs() <= 1e-6 * s.t.abs().max(1.0)
                        && (b.u - s.u).abs() <= 1e-5
                        && (b.v - s.v).abs() <= 1e-5
                        && (b.ng - s.ng).length() <= 1e-5 * s.ng.length().max(1.0);
                    assert!(same || (!b.is_hit() && !s.is_hit() && b == s),
                        "{options:?} ray {i} {:?}: batch {b:?} single {s:?}", rays[i]);
                    assert_eq!(occluded[i], single_occ[i], "{options:?} ray {i} {:?}", rays[i]);
                }
            }
        }
    }
}

embree_test! {
    fn trait_batch_methods_match_single_rays() {
        let accel = build(&junk_mixed_scene());
        let rays = rays_with_invalid_ones();
        // The coherence hint changes Embree's traversal, never the answer.
        for coherence in [Coherence::Incoherent, Coherence::Coherent] {
            let mut hits = vec![Hit::MISS; rays.len()];
            accel.intersect_batch(&rays, &mut hits, coherence);
            let mut occluded = vec![false; rays.len()];
            accel.occluded_batch(&rays, &mut occluded, coherence);
            let differing = rays
                .iter()
                .zip(hits.iter().zip(&occluded))
                .filter(|(r, (h, o))| {
                    accel.intersect(r).map(|x| (x.geom_id, x.prim_id)) != h.is_hit().then_some((h.geom_id, h.prim_id))
                        || accel.occluded(r) != **o
                })
                .count();
            assert_eq!(differing, 0, "{coherence:?}");
        }
    }
}

embree_test! {
    fn unsupported_modes_are_errors_not_crashes() {
        let accel = build(&mixed_scene());
        let scene = accel.scene();
        let rays = random_rays(100, 12);
        let mut hits = vec![Hit::MISS; rays.len()];
        let stream = BatchOptions { mode: BatchMode::Stream, coherent: false };
        let result = scene.intersect_batch(&rays, &mut hits, stream);
        if scene.device_info().ray_stream {
            assert!(result.is_ok());
        } else {
            assert!(matches!(result, Err(AccelError::Embree { call: "rtcIntersect1M", .. })), "{result:?}");
            let mut occluded = vec![false; rays.len()];
            let result = scene.occluded_batch(&rays, &mut occluded, stream);
            assert!(matches!(result, Err(AccelError::Embree { call: "rtcOccluded1M", .. })), "{result:?}");
        }
    }
}

embree_test! {
    fn native_loops_compute_what_the_rust_api_does() {
        // No filtered primitive here: native hits carry Embree's ids, which
        // are then the input ids.
        let accel = build(&mixed_scene());
        let scene = accel.scene();
        let rays = random_rays(3000, 13);
        for mode in supported_modes(scene.device_info()) {
            let options = BatchOptions { mode, coherent: mode != BatchMode::Loop };
            let mut api = vec![Hit::MISS; rays.len()];
            scene.intersect_batch(&rays, &mut api, options).expect("batch");
            let mut api_occ = vec![false; rays.len()];
            scene.occluded_batch(&rays, &mut api_occ, options).expect("batch");
            let traceable = TraceableRays::new(&rays).expect("valid rays");
            for policy in [MxcsrPolicy::Untouched, MxcsrPolicy::OncePerCall, MxcsrPolicy::PerQuery] {
                let mut native = vec![Hit::MISS; rays.len()];
                scene.native_intersect(traceable, &mut native, options, policy).expect("native");
                let mut native_occ = vec![false; rays.len()];
                scene.native_occluded(traceable, &mut native_occ, options, policy).expect("native");
                let ids = |h: &[Hit]| h.iter().map(|h| (h.geom_id, h.prim_id)).collect::<Vec<_>>();
                assert_eq!(ids(&native), ids(&api), "{options:?} {policy:?}");
                assert_eq!(native_occ, api_occ, "{options:?} {policy:?}");
            }
        }
    }
}

embree_test! {
    fn native_loop_takes_only_validated_rays() {
        let mut rays = random_rays(10, 14);
        assert!(TraceableRays::new(&rays).is_ok());
        rays[5] = invalid_rays()[0];
        rays[7] = invalid_rays()[1];
        assert_eq!(TraceableRays::new(&rays).map(|r| r.rays().len()), Err(5));
    }
}

embree_test! {
    fn one_committed_scene_traced_from_many_rayon_threads() {
        let accel = Arc::new(build(&junk_mixed_scene()));
        let rays = random_rays(20_000, 15);
        let sequential: Vec<Option<(u32, u32, u32)>> =
            rays.iter().map(|r| accel.intersect(r).map(|h| (h.geom_id, h.prim_id, h.t.to_bits()))).collect();
        let sequential_occ: Vec<bool> = rays.iter().map(|r| accel.occluded(r)).collect();
        // More threads than cores, so queries really interleave.
        let pool = rayon::ThreadPoolBuilder::new().num_threads(6).build().expect("pool");
        let (parallel, parallel_occ, batched) = pool.install(|| {
            let parallel: Vec<_> =
                rays.par_iter().map(|r| accel.intersect(r).map(|h| (h.geom_id, h.prim_id, h.t.to_bits()))).collect();
            let parallel_occ: Vec<bool> = rays.par_iter().map(|r| accel.occluded(r)).collect();
            let mut batched = vec![Hit::MISS; rays.len()];
            batched.par_chunks_mut(256).zip(rays.par_chunks(256)).for_each(|(hits, rays)| {
                accel.intersect_batch(rays, hits, Coherence::Incoherent);
            });
            (parallel, parallel_occ, batched)
        });
        assert_eq!(parallel, sequential);
        assert_eq!(parallel_occ, sequential_occ);
        let batched_ids: Vec<_> = batched.iter().map(|h| h.is_hit().then_some((h.geom_id, h.prim_id))).collect();
        let sequential_ids: Vec<_> = sequential.iter().map(|h| h.map(|(g, p, _)| (g, p))).collect();
        assert_eq!(batched_ids, sequential_ids);
    }
}

embree_test! {
    /// The packet modes check validity in the shim, four lanes at a time or
    /// lane by lane in a partial packet's tail: every invalid kind and the
    /// valid boundary cases, in every lane of batches that end on a full
    /// group of four and one past it, must be answered as the single-ray
    /// path (which filters in Rust with `Ray::is_valid`) answers them.
    fn every_invalid_kind_in_every_lane_matches_single_rays() {
        let accel = build(&junk_mixed_scene());
        let scene = accel.scene();
        let o = glam::Vec3::new(0.0, 0.0, -5.0);
        let d = glam::Vec3::Z;
        let above = f32::from_bits(Ray::MAX_COORDINATE.to_bits() + 1);
        let mut special = invalid_rays();
        special.extend([
            Ray::segment(o, d, -0.0, 10.0),
            Ray::segment(o, d, 3.0, 3.0),
            Ray::segment(o, d, 0.0, -0.0),
            Ray::segment(o, d, 0.0, f32::INFINITY),
            Ray::new(glam::Vec3::new(Ray::MAX_COORDINATE, 0.0, -5.0), d),
            Ray::new(o, glam::Vec3::new(0.0, -Ray::MAX_COORDINATE, 1.0)),
            Ray::new(glam::Vec3::new(0.0, -above, -5.0), d),
            Ray::new(o, glam::Vec3::new(above, 0.0, 1.0)),
            Ray::new(o, glam::Vec3::new(-0.0, 0.0, -0.0)),
            Ray::segment(o, d, -f32::MIN_POSITIVE, 10.0),
            Ray::segment(o, d, 0.0, -f32::MIN_POSITIVE),
        ]);
        assert!(special.iter().any(|r| r.is_valid()) && special.iter().any(|r| !r.is_valid()));
        let base = random_rays(20, 5);
        for mode in supported_modes(scene.device_info()) {
            let options = BatchOptions { mode, coherent: false };
            for n in [19, 20] {
                for lane in 0..n {
                    for s in &special {
                        let mut rays = base[..n].to_vec();
                        rays[lane] = *s;
                        let mut hits = vec![Hit { t: -1.0, ..Hit::MISS }; n];
                        scene.intersect_batch(&rays, &mut hits, options).expect("batch");
                        let mut occluded = vec![true; n];
                        scene.occluded_batch(&rays, &mut occluded, options).expect("batch");
                        for (i, r) in rays.iter().enumerate() {
                            let single = accel.intersect(r).unwrap_or(Hit::MISS);
                            let ids = |h: &Hit| (h.geom_id, h.prim_id);
                            assert_eq!(ids(&hits[i]), ids(&single), "{mode:?} n {n} lane {lane} ray {i} {r:?}");
                            if !single.is_hit() {
                                assert_eq!(hits[i], Hit::MISS, "{mode:?} ray {i} {r:?}");
                            }
                            assert_eq!(occluded[i], accel.occluded(r), "{mode:?} n {n} ray {i} {r:?}");
                        }
                    }
                }
            }
        }
    }
}
