//! Each known Embree trap, with a test: ray and geometry masks (Embree 4
//! enables masks with a geometry default of 1), invalid rays (Debian's build
//! has no invalid-ray protection), primitives Embree would silently drop
//! (NaN, ±∞, |x| > 1.844e18) and degenerate ones, MXCSR (FTZ/DAZ only inside
//! the shim), and Embree's own errors becoming `AccelError`s.

mod embree_common;

use embree_common::embree_test;
#[cfg(ember_embree)]
use {
    ember::accel::embree::{
        self, BatchMode, BatchOptions, DeviceConfig, EmbreeAccel, MxcsrPolicy, TraceableRays,
    },
    ember::accel::{
        Accel, AccelError, AccelOptions, Coherence, Geometry, Hit, PreparedGeometry, Shape,
        TriangleMesh,
    },
    ember::geometry::Ray,
    embree_common::*,
    glam::Vec3,
    std::hint::black_box,
    std::sync::Arc,
};

#[cfg(ember_embree)]
fn build(geometry: &Geometry) -> EmbreeAccel {
    let prepared = Arc::new(PreparedGeometry::new(geometry).expect("valid test geometry"));
    EmbreeAccel::build(prepared, &AccelOptions::default()).expect("Embree builds")
}

/// FTZ (bit 15) and DAZ (bit 6).
#[cfg(ember_embree)]
const FTZ_DAZ: u32 = 0x8040;

embree_test! {
    fn ray_and_geometry_masks_are_pinned_so_embree_3_and_4_agree() {
        let accel = build(&mixed_scene());
        let scene = accel.scene();
        let ray = Ray::new(Vec3::new(-1.5, 0.0, 5.0), -Vec3::Z);
        let expected = accel.intersect(&ray).expect("ember's own mask (0xFFFFFFFF) hits");
        // Mask 2 shares no bit with Embree 4's default geometry mask (1): it
        // hits only because the shim sets every geometry mask to 0xFFFFFFFF.
        assert_eq!(scene.intersect_masked(&ray, 0x2), Some(expected));
        assert_eq!(scene.intersect_masked(&ray, 0x8000_0000), Some(expected));
        if scene.device_info().ray_mask_supported {
            // Masks are live (Debian's 3.13.5 and Embree 4 both have them): a
            // ray mask left at 0 would miss everything, which is why the
            // shim writes 0xFFFFFFFF into every ray.
            assert_eq!(scene.intersect_masked(&ray, 0), None);
        }
    }
}

embree_test! {
    fn invalid_rays_miss_without_reaching_embree() {
        let accel = build(&mixed_scene());
        let scene = accel.scene();
        let bad = invalid_rays();
        for ray in &bad {
            assert!(!ray.is_valid());
            assert_eq!(accel.intersect(ray), None, "{ray:?}");
            assert!(!accel.occluded(ray), "{ray:?}");
            assert_eq!(scene.mxcsr_while_tracing(ray), None);
        }
        // All-invalid batches, and invalid rays around valid ones, in every mode.
        let valid = Ray::new(Vec3::new(-1.5, 0.0, 5.0), -Vec3::Z);
        let mut mixed = bad.clone();
        mixed.insert(3, valid);
        mixed.push(valid);
        for rays in [bad.clone(), mixed] {
            for mode in BatchMode::EXPLICIT {
                let info = scene.device_info();
                if mode == BatchMode::Stream && !info.ray_stream {
                    continue;
                }
                let options = BatchOptions { mode, coherent: false };
                let mut hits = vec![Hit { t: 7.0, ..Hit::MISS }; rays.len()];
                scene.intersect_batch(&rays, &mut hits, options).expect("batch");
                let mut occluded = vec![true; rays.len()];
                scene.occluded_batch(&rays, &mut occluded, options).expect("batch");
                for (i, r) in rays.iter().enumerate() {
                    if r.is_valid() {
                        assert!(hits[i].is_hit() && occluded[i], "{mode:?}");
                    } else {
                        assert_eq!(hits[i], Hit::MISS, "{mode:?} {r:?}");
                        assert!(!occluded[i], "{mode:?} {r:?}");
                    }
                }
            }
        }
    }
}

embree_test! {
    fn dropped_primitives_are_counted_never_hit_and_ids_stay_the_input_ones() {
        // Faces: 0 ok, 1 NaN vertex, 2 huge (> 1.844e18) vertex, 3 degenerate,
        // 4 infinite vertex, 5 ok. Each bad face would cover the probe point
        // of the good one after it if Embree kept it.
        let mesh = TriangleMesh {
            positions: vec![
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(0.0, 1.0, 0.0),
                Vec3::new(f32::NAN, 0.0, 1.0),
                Vec3::new(2.0e18, 0.0, 1.0),
                Vec3::new(0.0, f32::INFINITY, 1.0),
                Vec3::new(0.0, 0.0, 2.0),
                Vec3::new(1.0, 0.0, 2.0),
                Vec3::new(0.0, 1.0, 2.0),
                Vec3::new(-1e18, -1e18, 1.5),
                Vec3::new(1e18, -1e18, 1.5),
                Vec3::new(0.0, 1e18, 1.5),
            ],
            triangles: vec![[0, 1, 2], [3, 7, 8], [4, 7, 8], [6, 6, 7], [5, 7, 8], [6, 7, 8], [9, 10, 11]],
        };
        let prepared = PreparedGeometry::new(&Geometry { shapes: vec![Shape::Mesh(mesh)] }).expect("valid");
        assert_eq!(prepared.report.non_finite_triangles, 3);
        assert_eq!(prepared.report.degenerate_triangles, 1);
        let accel = EmbreeAccel::build(Arc::new(prepared), &AccelOptions::default()).expect("build");
        assert_eq!(accel.stats().primitives, 3);
        // From above: the z = 2 face (input 5) first, then the big z = 1.5
        // one (input 6, coordinates near but below the limit), then input 0.
        let down = |tnear: f32| Ray::segment(Vec3::new(0.2, 0.2, 3.0), -Vec3::Z, tnear, f32::INFINITY);
        let ids: Vec<u32> = [0.0, 1.2, 1.7].iter().map(|&t| accel.intersect(&down(t)).expect("hit").prim_id).collect();
        assert_eq!(ids, vec![5, 6, 0]);
        let mut hits = vec![Hit::MISS; 3];
        accel.intersect_batch(&[down(0.0), down(1.2), down(1.7)], &mut hits, Coherence::Coherent);
        assert_eq!(hits.iter().map(|h| h.prim_id).collect::<Vec<_>>(), vec![5, 6, 0]);
    }
}

embree_test! {
    fn mxcsr_is_set_while_tracing_and_restored_after_every_call() {
        let accel = build(&mixed_scene());
        let scene = accel.scene();
        let before = embree::mxcsr();
        assert_eq!(before & FTZ_DAZ, 0, "Rust runs without FTZ/DAZ");
        let ray = Ray::new(Vec3::new(-1.5, 0.0, 5.0), -Vec3::Z);
        // Positive control: the shim really changes MXCSR while tracing...
        assert_eq!(scene.mxcsr_while_tracing(&ray).expect("valid") & FTZ_DAZ, FTZ_DAZ);
        assert_eq!(embree::mxcsr(), before);
        // ... and every entry point restores it.
        let rays = random_rays(300, 21);
        let mut hits = vec![Hit::MISS; rays.len()];
        let mut occluded = vec![false; rays.len()];
        let _ = accel.intersect(&ray);
        assert_eq!(embree::mxcsr(), before, "intersect");
        let _ = accel.occluded(&ray);
        assert_eq!(embree::mxcsr(), before, "occluded");
        for mode in BatchMode::EXPLICIT {
            if mode == BatchMode::Stream && !scene.device_info().ray_stream {
                continue;
            }
            let options = BatchOptions { mode, coherent: true };
            scene.intersect_batch(&rays, &mut hits, options).expect("batch");
            assert_eq!(embree::mxcsr(), before, "{mode:?}");
            scene.occluded_batch(&rays, &mut occluded, options).expect("batch");
            assert_eq!(embree::mxcsr(), before, "{mode:?}");
            let traceable = TraceableRays::new(&rays).expect("valid rays");
            for policy in [MxcsrPolicy::OncePerCall, MxcsrPolicy::PerQuery] {
                scene.native_intersect(traceable, &mut hits, options, policy).expect("native");
                scene.native_occluded(traceable, &mut occluded, options, policy).expect("native");
                assert_eq!(embree::mxcsr(), before, "{mode:?} {policy:?}");
            }
        }
        // Denormals survive arithmetic after tracing (FTZ/DAZ would flush them).
        let tiny = black_box(f32::MIN_POSITIVE);
        assert!(black_box(tiny / 4.0) > 0.0, "FTZ left on");
        assert!(black_box(black_box(1.0e-40_f32) * 2.0) > 0.0, "DAZ left on");
        // Same on another thread, after tracing there.
        std::thread::scope(|s| {
            s.spawn(|| {
                let before = embree::mxcsr();
                let _ = accel.intersect(&ray);
                assert_eq!(embree::mxcsr(), before);
                assert!(black_box(black_box(1.0e-40_f32) * 2.0) > 0.0);
            });
        });
    }
}

embree_test! {
    fn embree_errors_become_accel_errors() {
        // Embree rejects a malformed value with RTC_ERROR_UNKNOWN.
        let err = embree::Device::from_config_string("threads=1,verbose=loud").expect_err("malformed");
        assert!(matches!(&err, AccelError::Embree { call: "rtcNewDevice", message } if message.contains("RTC_ERROR_UNKNOWN")), "{err}");
        assert!(embree::Device::from_config_string("threads=1\0").is_err());
        // Option injection through the ISA name is refused before Embree.
        let injected = DeviceConfig { threads: None, isa: Some("avx2,threads=64".into()) };
        assert!(matches!(embree::Device::new(&injected), Err(AccelError::Embree { .. })));
        println!("{err}");
    }
}
