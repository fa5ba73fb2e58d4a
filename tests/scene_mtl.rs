//! The MTL → BxDF mapping of `docs/materials.md`, illum by illum: which
//! model each becomes, the albedo scaling (with one warning per file),
//! `Ns`, `Ni` and `Tf`, unknown illum values and illum 5 warned once, and
//! several emissive materials on one mesh as separate area lights.

use glam::Vec3;

use ember::bxdf::{Bxdf, BxdfFlags};
use ember::color::Rgb;
use ember::render::prepare_scene;
use ember::scene::{MaterialKind, MaterialRef, Scene, TextureDesc, Warnings};

const MTL: &str = "\
newmtl flat
illum 1
Kd 0.5 0.5 0.5
Ks 0.5 0.5 0.5
newmtl plain
illum 2
Kd 0.2 0.3 0.4
newmtl gloss
Kd 0.4 0.4 0.4
Ks 0.2 0.2 0.2
newmtl mirror3
illum 3
Kd 0.1 0.1 0.1
Ks 0.8 0.8 0.8
newmtl mirror5
illum 5
Kd 0.1 0.1 0.1
Ks 0.5 0.5 0.5
newmtl glass4
illum 4
Ni 1.4
newmtl glass6
illum 6
Tf 0.9 0.8 0.7
newmtl glass7
illum 7
newmtl odd
illum 9
Kd 0.3 0.3 0.3
newmtl bright
Kd 0.9 0.9 0.9
Ks 0.3 0.3 0.3
Ns 20
newmtl lamp1
Kd 0 0 0
Ke 5 5 5
newmtl lamp2
Kd 0 0 0
Ke 1 2 3
";

const NAMES: [&str; 12] = [
    "flat", "plain", "gloss", "mirror3", "mirror5", "glass4", "glass6", "glass7", "odd", "bright",
    "lamp1", "lamp2",
];

/// One quad per material along x, facing +z; returns the scene.
fn load() -> (Scene, Warnings) {
    // A directory per call: the tests run in parallel and each writes
    // m.obj and m.mtl (a reader between another writer's truncate and write
    // would see an empty file).
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let d = std::env::temp_dir().join(format!("ember-scene-mtl-{}-{n}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let mut obj = String::from("mtllib m.mtl\n");
    for i in 0..NAMES.len() {
        let x = 2.0 * i as f32;
        obj += &format!(
            "v {x} 0 0\nv {} 0 0\nv {} 1 0\nv {x} 1 0\n",
            x + 1.0,
            x + 1.0
        );
    }
    for (i, name) in NAMES.iter().enumerate() {
        let b = 4 * i + 1;
        obj += &format!("usemtl {name}\nf {} {} {} {}\n", b, b + 1, b + 2, b + 3);
    }
    std::fs::write(d.join("m.mtl"), MTL).unwrap();
    std::fs::write(d.join("m.obj"), obj).unwrap();
    let mut warnings = Warnings::new();
    let (scene, _) = prepare_scene(&d.join("m.obj"), &[], &mut warnings).unwrap();
    (scene, warnings)
}

fn kind<'a>(scene: &'a Scene, name: &str) -> &'a MaterialKind {
    &scene
        .materials
        .iter()
        .find(|m| m.name == name)
        .unwrap()
        .desc
        .kind
}

fn bxdf(scene: &Scene, name: &str) -> Bxdf {
    let m = scene.materials.iter().find(|m| m.name == name).unwrap();
    m.bxdf(glam::Vec2::ZERO).unwrap()
}

fn components(k: &MaterialKind) -> Vec<MaterialKind> {
    match k {
        MaterialKind::Mixture { components, .. } => components
            .iter()
            .map(|c| match c {
                MaterialRef::Inline(d) => d.kind.clone(),
                other => panic!("{other:?}"),
            })
            .collect(),
        other => panic!("not a mixture: {other:?}"),
    }
}

#[test]
fn illum_values_map_to_their_models() {
    let (scene, _) = load();
    // illum 1: diffuse only, whatever Ks says; illum 2 without Ks: diffuse.
    assert_eq!(*kind(&scene, "flat"), MaterialKind::diffuse(Rgb::gray(0.5)));
    assert_eq!(
        *kind(&scene, "plain"),
        MaterialKind::diffuse(Rgb::new(0.2, 0.3, 0.4))
    );
    // illum 2 with Ks: diffuse + Blinn (Ns absent → 10, F = 1), unscaled.
    let c = components(kind(&scene, "gloss"));
    assert_eq!(c[0], MaterialKind::diffuse(Rgb::gray(0.4)));
    match &c[1] {
        MaterialKind::Glossy {
            exponent,
            specular_reflectance: TextureDesc::Constant(ks),
            fresnel,
        } => {
            assert_eq!((*exponent, *ks), (10.0, Rgb::gray(0.2)));
            assert_eq!(*fresnel, ember::bxdf::Fresnel::One);
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(
        bxdf(&scene, "gloss").flags(),
        BxdfFlags::DIFFUSE_REFLECTION | BxdfFlags::GLOSSY_REFLECTION
    );
    // illum 3 and 5: diffuse + mirror.
    for name in ["mirror3", "mirror5"] {
        let c = components(kind(&scene, name));
        assert!(matches!(c[1], MaterialKind::Mirror { .. }), "{name}: {c:?}");
        let f = bxdf(&scene, name).flags();
        assert!(f.is_specular() && f.has_non_specular(), "{name}: {f:?}");
    }
    // illum 4, 6, 7: smooth dielectric, Ni (default 1.5) and Tf.
    let dielectric = |name: &str| match kind(&scene, name) {
        MaterialKind::Dielectric {
            eta,
            specular_transmittance,
            ..
        } => (*eta, *specular_transmittance),
        other => panic!("{name}: {other:?}"),
    };
    assert_eq!(dielectric("glass4"), (1.4, Rgb::WHITE));
    assert_eq!(dielectric("glass6"), (1.5, Rgb::new(0.9, 0.8, 0.7)));
    assert_eq!(dielectric("glass7"), (1.5, Rgb::WHITE));
    assert_eq!(
        bxdf(&scene, "glass7").flags(),
        BxdfFlags::SPECULAR_REFLECTION | BxdfFlags::SPECULAR_TRANSMISSION
    );
    // Unknown illum: as illum 2.
    assert_eq!(*kind(&scene, "odd"), MaterialKind::diffuse(Rgb::gray(0.3)));
}

#[test]
fn albedo_is_scaled_to_one_with_one_warning_per_file() {
    let (scene, warnings) = load();
    let c = components(kind(&scene, "bright"));
    let (
        MaterialKind::Diffuse {
            reflectance: TextureDesc::Constant(kd),
        },
        MaterialKind::Glossy {
            specular_reflectance: TextureDesc::Constant(ks),
            exponent,
            ..
        },
    ) = (&c[0], &c[1])
    else {
        panic!("{c:?}")
    };
    assert!((kd.g + ks.g - 1.0).abs() < 1e-6 && (kd.g / ks.g - 3.0).abs() < 1e-5);
    assert_eq!(*exponent, 20.0);
    // The mixture's nominal albedo is then at most 1.
    assert!(bxdf(&scene, "bright").nominal_albedo().max_channel() <= 1.0 + 1e-6);
    let msgs = warnings.messages();
    let scaled: Vec<_> = msgs.iter().filter(|m| m.contains("scaled down")).collect();
    assert_eq!(scaled.len(), 1, "{msgs:?}");
    assert!(
        scaled[0].contains("1 material(s)") && scaled[0].contains("\"bright\" (Kd + Ks = 1.200"),
        "{msgs:?}"
    );
    assert_eq!(
        msgs.iter().filter(|m| m.contains("illum 9")).count(),
        1,
        "{msgs:?}"
    );
    assert_eq!(
        msgs.iter().filter(|m| m.contains("illum 5")).count(),
        1,
        "{msgs:?}"
    );
    // Tf is used by glass: not reported as unmodelled.
    assert!(!msgs.iter().any(|m| m.contains("Tf")), "{msgs:?}");
}

#[test]
fn two_emissive_materials_on_one_mesh_are_two_area_lights() {
    let (scene, _) = load();
    // Faces 20, 21 are lamp1, 22, 23 lamp2 (two triangles per quad).
    let l1 = scene.lights.emitter(0, 20).expect("lamp1 emits");
    let l2 = scene.lights.emitter(0, 22).expect("lamp2 emits");
    assert_ne!(l1, l2);
    assert_eq!(scene.lights.emitter(0, 21), Some(l1));
    assert_eq!(scene.lights.emitter(0, 23), Some(l2));
    assert!(scene.lights.emitter(0, 0).is_none());
    let lights = scene.lights.lights();
    let le = |i: usize| lights[i].l_emit(Vec3::ZERO, Vec3::Z, (0.0, 0.0), Vec3::NEG_Z);
    assert_eq!((le(l1), le(l2)), (Rgb::gray(5.0), Rgb::new(1.0, 2.0, 3.0)));
    // Power-proportional selection: Φ = 2πLA per two-sided unit quad.
    let (p1, p2) = (scene.lights.pmf(l1), scene.lights.pmf(l2));
    assert!((p1 / p2 - 5.0 / 2.0).abs() < 1e-4, "{p1} {p2}");
}
