//! OBJ/MTL import: the MTL mapping (diffuse, glossy with energy
//! scaling, emission, mirror, glass, warnings once per unmodelled
//! feature), `vt` textures and `vn` normals, scene overrides by name, and
//! `ember render model.obj` defaults (framing, default lights, camera
//! inside closed geometry).

use std::path::{Path, PathBuf};

use glam::{Vec2, Vec3};

use ember::color::Rgb;
use ember::geometry::Ray;
use ember::light::Light;
use ember::render::prepare_scene;
use ember::scene::{MaterialKind, MaterialRef, TextureDesc, Warnings};

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ember-scene-obj-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

const MTL: &str = "\
newmtl matte
Kd 0.5 0.4 0.3
newmtl shiny
Kd 0.8 0.8 0.8
Ks 0.5 0.5 0.5
Ns 100
newmtl lamp
Kd 0 0 0
Ke 4 3 2
newmtl water
illum 7
Ni 1.33
newmtl chrome
illum 3
Ks 0.9 0.9 0.9
newmtl leaf
Kd 0.2 0.6 0.2
map_d mask.png
bump bumps.png
d 0.5
newmtl leaf2
Kd 0.2 0.6 0.2
map_d mask.png
newmtl tex
Kd 1 1 1
map_Kd checker.png
";

/// Seven unit quads side by side along x, one per material, facing +z.
fn write_model(d: &Path) -> PathBuf {
    let names = ["matte", "shiny", "lamp", "water", "chrome", "leaf", "tex"];
    let mut obj = String::from("mtllib m.mtl\n");
    for (i, _) in names.iter().enumerate() {
        let x = 2.0 * i as f32;
        obj += &format!(
            "v {x} 0 0\nv {} 0 0\nv {} 1 0\nv {x} 1 0\n",
            x + 1.0,
            x + 1.0
        );
    }
    obj += "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\nvn 0.6 0 0.8\n";
    for (i, name) in names.iter().enumerate() {
        let b = 4 * i + 1;
        obj += &format!(
            "usemtl {name}\nf {}/1/1 {}/2/2 {}/3/1 {}/4/1\n",
            b,
            b + 1,
            b + 2,
            b + 3
        );
    }
    std::fs::write(d.join("m.mtl"), MTL).unwrap();
    // A 2×2 checker: top-left and bottom-right white (sRGB 255), others
    // sRGB 128 (linear 0.2158605).
    let img = image::RgbImage::from_fn(2, 2, |x, y| {
        if (x + y) % 2 == 0 {
            image::Rgb([255, 255, 255])
        } else {
            image::Rgb([128, 128, 128])
        }
    });
    img.save(d.join("checker.png")).unwrap();
    let p = d.join("model.obj");
    std::fs::write(&p, obj).unwrap();
    p
}

/// The constant colours of a two-component MTL mixture (diffuse first)
/// and its second component.
fn diffuse_and_second(kind: &MaterialKind) -> (Rgb, Rgb, MaterialKind) {
    let MaterialKind::Mixture {
        components,
        weights: None,
    } = kind
    else {
        panic!("{kind:?}")
    };
    let inline = |r: &MaterialRef| match r {
        MaterialRef::Inline(d) => d.kind.clone(),
        other => panic!("{other:?}"),
    };
    let (a, b) = (inline(&components[0]), inline(&components[1]));
    let MaterialKind::Diffuse {
        reflectance: TextureDesc::Constant(kd),
    } = a
    else {
        panic!("{a:?}")
    };
    let ks = match &b {
        MaterialKind::Glossy {
            specular_reflectance: TextureDesc::Constant(c),
            ..
        }
        | MaterialKind::Mirror {
            reflectance: TextureDesc::Constant(c),
        } => *c,
        other => panic!("{other:?}"),
    };
    (kd, ks, b)
}

#[test]
fn mtl_materials_map_to_ember_materials() {
    let d = dir("map");
    let model = write_model(&d);
    let mut warnings = Warnings::new();
    let (scene, accel) = prepare_scene(&model, &[], &mut warnings).unwrap();
    let kind = |name: &str| {
        scene
            .materials
            .iter()
            .find(|m| m.name == name)
            .unwrap_or_else(|| panic!("{name} not built"))
            .desc
            .kind
            .clone()
    };
    assert_eq!(
        kind("matte"),
        MaterialKind::Diffuse {
            reflectance: TextureDesc::Constant(Rgb::new(0.5, 0.4, 0.3))
        }
    );
    // illum 2 with Ks: diffuse + Blinn, scaled so that Kd + Ks = 1.
    let (kd, ks, second) = diffuse_and_second(&kind("shiny"));
    assert!(
        (kd.r + ks.r - 1.0).abs() < 1e-6,
        "scaled to albedo 1: {kd:?} + {ks:?}"
    );
    assert!((kd.r / ks.r - 1.6).abs() < 1e-5);
    match second {
        MaterialKind::Glossy {
            exponent, fresnel, ..
        } => {
            assert_eq!(exponent, 100.0);
            assert_eq!(fresnel, ember::bxdf::Fresnel::One);
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(
        kind("water"),
        MaterialKind::Dielectric {
            eta: 1.33,
            specular_reflectance: Rgb::WHITE,
            specular_transmittance: Rgb::WHITE
        }
    );
    // illum 3: diffuse (Kd 0.8 by default) + mirror Ks 0.9, scaled by 1/1.7.
    let (kd, ks, second) = diffuse_and_second(&kind("chrome"));
    assert!((kd.r - 0.8 / 1.7).abs() < 1e-6 && (ks.r - 0.9 / 1.7).abs() < 1e-6);
    assert!(matches!(second, MaterialKind::Mirror { .. }), "{second:?}");
    assert!(
        scene.materials.iter().all(|m| m.two_sided()),
        "OBJ materials are two-sided"
    );
    // `leaf2` is never used by a face: not built.
    assert!(scene.materials.iter().all(|m| m.name != "leaf2"));
    // One area light for the lamp quad's faces (4 and 5); two-sided.
    let areas: Vec<_> = scene
        .lights
        .lights()
        .iter()
        .filter(|l| matches!(l, Light::Area(_)))
        .collect();
    assert_eq!(areas.len(), 1);
    let lamp = scene.lights.emitter(0, 4).expect("face 4 emits");
    assert_eq!(scene.lights.emitter(0, 5), Some(lamp));
    assert!(scene.lights.emitter(0, 0).is_none() && scene.lights.emitter(0, 6).is_none());
    let l = &scene.lights.lights()[lamp];
    for n in [Vec3::Z, Vec3::NEG_Z] {
        assert_eq!(
            l.l_emit(Vec3::ZERO, n, (0.0, 0.0), Vec3::Z),
            Rgb::new(4.0, 3.0, 2.0)
        );
    }
    // Warnings: Kd + Ks scaled (one message for the file), and each
    // unmodelled feature once.
    let msgs = warnings.messages().join("\n");
    assert_eq!(msgs.matches("scaled down").count(), 1, "{msgs}");
    assert!(
        msgs.contains("2 material(s) with Kd + Ks above 1")
            && msgs.contains("\"shiny\" (Kd + Ks = 1.300, ")
            && msgs.contains("m.mtl:3"),
        "{msgs}"
    );
    assert_eq!(msgs.matches("map_d").count(), 1, "{msgs}");
    assert_eq!(msgs.matches("bump").count(), 1, "{msgs}");
    assert_eq!(msgs.matches("d < 1").count(), 1, "{msgs}");
    // Emission exists, so no default light was added.
    assert!(!scene.has_environment());
    drop(accel);
}

#[test]
fn textures_use_vt_and_normals_use_vn() {
    let d = dir("tex");
    let model = write_model(&d);
    let (scene, accel) = prepare_scene(&model, &[], &mut Warnings::new()).unwrap();
    let hit = |x: f32, y: f32| {
        let ray = Ray::new(Vec3::new(x, y, 5.0), Vec3::NEG_Z);
        scene.intersect(accel.as_ref(), &ray).expect("hit")
    };
    // The textured quad spans x ∈ [12, 13]: texel centers at u, v = ¼, ¾.
    let at = |u: f32, v: f32| {
        let it = hit(12.0 + u, v);
        assert!((it.uv - Vec2::new(u, v)).length() < 1e-4);
        scene.material(&it).albedo(it.uv)
    };
    let dark = 0.215_860_5;
    assert!((at(0.25, 0.75).r - 1.0).abs() < 1e-5); // top-left texel
    assert!((at(0.75, 0.75).r - dark).abs() < 1e-5); // top-right
    assert!((at(0.25, 0.25).r - dark).abs() < 1e-5); // bottom-left
    assert!((at(0.5, 0.5).r - (1.0 + dark) / 2.0).abs() < 1e-4); // bilinear
    // vn: corner 2 (x = 1, y = 0) has normal (0.6, 0, 0.8), the others +z.
    let it = hit(0.999, 0.001);
    assert!(
        (it.ns - Vec3::new(0.6, 0.0, 0.8)).length() < 0.01,
        "{}",
        it.ns
    );
    let it = hit(0.01, 0.99);
    assert!((it.ns - Vec3::Z).length() < 0.01, "{}", it.ns);
}

#[test]
fn scene_materials_override_mtl_materials_by_name() {
    let d = dir("override");
    write_model(&d);
    let scene_file = d.join("s.toml");
    std::fs::write(
        &scene_file,
        "[materials.matte]\nreflectance = [0.1, 0.2, 0.3]\n[[shape]]\ntype = \"mesh\"\nfile = \"model.obj\"\n",
    )
    .unwrap();
    let (scene, _) = prepare_scene(&scene_file, &[], &mut Warnings::new()).unwrap();
    let matte = scene.materials.iter().find(|m| m.name == "matte").unwrap();
    assert_eq!(
        matte.desc.kind,
        MaterialKind::diffuse(Rgb::new(0.1, 0.2, 0.3))
    );
    assert!(!matte.two_sided(), "the scene's definition wins, one-sided");
}

#[test]
fn a_bare_model_gets_a_framing_camera_and_a_default_environment() {
    let d = dir("bare");
    let p = d.join("tri.obj");
    std::fs::write(&p, "v -1 0 0\nv 1 0 0\nv 0 2 0\nf 1 2 3\n").unwrap();
    let mut warnings = Warnings::new();
    let (scene, accel) =
        prepare_scene(&p, &[("resolution".into(), "64x48".into())], &mut warnings).unwrap();
    assert!(scene.auto_camera);
    assert_eq!(scene.environment_radiance(Vec3::X), Rgb::WHITE);
    assert!(
        warnings
            .messages()
            .iter()
            .any(|m| m.contains("constant white environment")),
        "{:?}",
        warnings.messages()
    );
    // The center ray goes to the bounds' center, and every corner of the
    // bounds projects into the image.
    let center = scene.bounds.center();
    let ray = scene.camera.generate_ray(Vec2::new(32.0, 24.0), Vec2::ZERO);
    assert!(((center - ray.o).normalize() - ray.d).length() < 1e-4);
    for c in 0..8 {
        let (lo, hi) = (scene.bounds.min, scene.bounds.max);
        let corner = Vec3::new(
            if c & 1 == 0 { lo.x } else { hi.x },
            if c & 2 == 0 { lo.y } else { hi.y },
            if c & 4 == 0 { lo.z } else { hi.z },
        );
        assert!(
            scene.camera.project(corner).is_some(),
            "corner {corner} outside the image"
        );
    }
    drop(accel);
}

/// The corners of the box [−2, 2] × [−1, 1] × [−3, 3] followed by `faces`.
fn box_obj(faces: &str) -> String {
    let mut obj = String::new();
    for z in [-3.0, 3.0] {
        for y in [-1.0, 1.0] {
            for x in [-2.0, 2.0] {
                obj += &format!("v {x} {y} {z}\n");
            }
        }
    }
    obj + faces
}

#[test]
fn a_camera_inside_closed_geometry_gets_a_light_at_the_camera() {
    // A closed box, faces inward, no materials or lights: like the
    // conference room.
    let d = dir("room");
    let p = d.join("room.obj");
    let obj = box_obj("f 1 2 4 3\nf 5 7 8 6\nf 1 5 6 2\nf 3 4 8 7\nf 1 3 7 5\nf 2 6 8 4\n");
    std::fs::write(&p, obj).unwrap();
    let mut warnings = Warnings::new();
    let (scene, _) = prepare_scene(&p, &[], &mut warnings).unwrap();
    let msgs = warnings.messages().join("\n");
    assert!(msgs.contains("camera placed inside"), "{msgs}");
    assert!(msgs.contains("point light"), "{msgs}");
    assert!(!scene.has_environment());
    match scene.lights.lights() {
        [Light::Point(p)] => {
            assert_eq!(p.position(), scene.camera.params().origin);
            assert!(p.intensity().r > 0.0);
        }
        other => panic!("{other:?}"),
    }
    assert!(scene.bounds.contains_point(scene.camera.params().origin));
}

#[test]
fn a_closed_solid_keeps_the_outside_camera() {
    // The same box with outward faces: a solid, like the bunny, whose
    // inside is seen from the back of its faces.
    let d = dir("solid");
    let p = d.join("solid.obj");
    let obj = box_obj("f 3 4 2 1\nf 6 8 7 5\nf 2 6 5 1\nf 7 8 4 3\nf 5 7 3 1\nf 4 8 6 2\n");
    std::fs::write(&p, obj).unwrap();
    let mut warnings = Warnings::new();
    let (scene, _) = prepare_scene(&p, &[], &mut warnings).unwrap();
    assert!(!scene.bounds.contains_point(scene.camera.params().origin));
    assert_eq!(scene.environment_radiance(Vec3::Y), Rgb::WHITE);
    assert_eq!(scene.lights.len(), 1, "{:?}", warnings.messages());
}
