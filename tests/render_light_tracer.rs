//! The light tracer (`light`) validated against `simple` (light-sampling
//! direct lighting) on every light type, and its splat accounting.
//!
//! - **Every light's S_r.** On each scene of `scenes/lights/` (one per light
//!   type: point, spot, projection, goniometric, directional, area
//!   rectangle, sphere, constant environment, environment map) and on a
//!   mesh area light (an emissive octahedron, written here), `light` with
//!   `max_depth = 2` — light paths from S_r, one bounce, connected to the
//!   camera — and `simple` — camera paths with S_p — estimate the same
//!   direct-lighting image. Block means over a 4 × 3 grid from independent
//!   replicate renders agree (Welch t per block and channel, Šidák at 1%
//!   family-wise; global Z within ±3): see `render_support/regions.rs`.
//!   Negative control: the light tracer's image ×1.05 must disagree.
//! - **Splat accounting.** The film scales splats by image pixels / light
//!   paths per pass: changing spp, pass_spp, the crop window, or the light
//!   paths per camera sample must leave the light-traced image unchanged.
//!   Negative controls: an integrator that miscounts its light paths (says
//!   2, traces 1), and a render with `light_scale = 1.05`, must disagree.
//! - No render rejects a sample or a splat (NaN, ∞, negative).

#[path = "render_support/regions.rs"]
mod regions;
mod render_support;

use render_support::write_atomic;

use std::path::Path;

use ember::accel::Accel;
use ember::film::FilmImage;
use ember::geometry::Ray;
use ember::integrator::{Integrator, LiSample, LightTracer, SimpleDirect, TraceContext};
use ember::render::prepare_scene;
use ember::scene::{Scene, Warnings};
use regions::{RegionEstimates, RegionGrid, compare_regions, replicate};
use render_support::crate_path;

const GRID: RegionGrid = RegionGrid {
    columns: 4,
    rows: 3,
};

/// Replicates per estimate.
const REPLICATES: u64 = 16;

fn load(path: &Path, overrides: &[(&str, &str)]) -> (Scene, Box<dyn Accel>) {
    let all: Vec<(String, String)> = [
        ("resolution", "64x48"),
        ("max_depth", "2"),
        ("accel", "bvh"),
    ]
    .iter()
    .chain(overrides)
    .map(|(k, v)| (k.to_string(), v.to_string()))
    .collect();
    prepare_scene(path, &all, &mut Warnings::new()).unwrap_or_else(|e| panic!("{e}"))
}

/// `integrator` on `path` with `overrides`, `REPLICATES` renders from
/// seed `first_seed`.
fn estimate(
    path: &Path,
    overrides: &[(&str, &str)],
    integrator: &dyn Integrator,
    first_seed: u64,
) -> RegionEstimates {
    let (scene, accel) = load(path, overrides);
    let est = replicate(
        &scene,
        accel.as_ref(),
        integrator,
        GRID,
        first_seed..first_seed + REPLICATES,
    );
    assert_eq!(est.rejected, 0, "{}: rejected samples", path.display());
    est
}

/// `light` and `simple` agree on `path`; `light` ×1.05 does not.
fn check_light_type(name: &str, path: &Path) {
    let simple = estimate(
        path,
        &[("spp", "4"), ("pass_spp", "4")],
        &SimpleDirect,
        1000,
    );
    let light = estimate(
        path,
        &[("spp", "16"), ("pass_spp", "16")],
        &LightTracer::default(),
        2000,
    );
    let same = compare_regions(&simple, &light, 1.0);
    let brighter = compare_regions(&simple, &light, 1.05);
    eprintln!(
        "{name}: mean {:.4}; {}\n{name} ×1.05: {}",
        simple.overall_mean(),
        same.summary(),
        brighter.summary()
    );
    assert!(simple.overall_mean() > 0.0, "{name}: black image");
    assert!(same.agrees(), "{name}: light ≠ simple: {}", same.summary());
    assert!(
        !brighter.agrees(),
        "{name}: light ×1.05 not rejected: {}",
        brighter.summary()
    );
}

fn scene_file(name: &str) -> std::path::PathBuf {
    crate_path(&format!("scenes/lights/{name}.toml"))
}

#[test]
fn point_light() {
    check_light_type("point", &scene_file("point"));
}

#[test]
fn spot_light() {
    check_light_type("spot", &scene_file("spot"));
}

#[test]
fn projection_light() {
    check_light_type("projection", &scene_file("projection"));
}

#[test]
fn goniometric_light() {
    check_light_type("goniometric", &scene_file("goniometric"));
}

#[test]
fn directional_light() {
    check_light_type("directional", &scene_file("directional"));
}

#[test]
fn rectangle_area_light() {
    check_light_type("area (rectangle)", &scene_file("area"));
}

#[test]
fn sphere_light() {
    check_light_type("sphere", &scene_file("sphere"));
}

#[test]
fn constant_environment() {
    check_light_type("constant", &scene_file("constant"));
}

#[test]
fn environment_map() {
    check_light_type("envmap", &scene_file("envmap"));
}

/// A floor under an emissive octahedron (8 one-sided triangles facing
/// every way, so S_r picks triangles by area and emits on each winding
/// normal's side).
#[test]
fn mesh_area_light() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("light_tracer_mesh");
    std::fs::create_dir_all(&dir).unwrap();
    let mut obj = String::new();
    for v in [
        [1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0],
    ] {
        obj += &format!("v {} {} {}\n", v[0], v[1], v[2]);
    }
    // Outward winding: (x, y, z) octants in counter-clockwise order.
    for f in [
        [1, 3, 5],
        [3, 2, 5],
        [2, 4, 5],
        [4, 1, 5],
        [3, 1, 6],
        [2, 3, 6],
        [4, 2, 6],
        [1, 4, 6],
    ] {
        obj += &format!("f {} {} {}\n", f[0], f[1], f[2]);
    }
    write_atomic(dir.join("octahedron.obj"), obj).unwrap();
    let toml = r#"
[camera]
origin = [0, 3, 4.5]
target = [0, 0.3, 0]
fov = 40

[materials.floor]
reflectance = [0.75, 0.7, 0.65]

[[shape]]
type = "rectangle"
material = "floor"
transform = { scale = 3, rotate = { axis = [1, 0, 0], degrees = -90 } }

[[shape]]
type = "mesh"
file = "octahedron.obj"
emission = [4, 3.5, 3]
transform = { scale = [0.5, 0.3, 0.4], rotate = { axis = [0, 0, 1], degrees = 25 }, translate = [0.2, 0.9, 0] }
"#;
    let path = dir.join("octahedron.toml");
    write_atomic(&path, toml).unwrap();
    check_light_type("area (mesh)", &path);
}

/// The light-traced image of the area-light scene under `overrides`.
fn light_traced(
    overrides: &[(&str, &str)],
    integrator: &dyn Integrator,
    seed: u64,
) -> RegionEstimates {
    estimate(&scene_file("area"), overrides, integrator, seed)
}

#[test]
fn splats_scale_with_spp_and_passes() {
    let one_pass = light_traced(
        &[("spp", "16"), ("pass_spp", "16")],
        &LightTracer::default(),
        10,
    );
    let variants: [(&str, &[(&str, &str)]); 3] = [
        ("16 passes of 1", &[("spp", "16"), ("pass_spp", "1")]),
        ("2 passes of 2", &[("spp", "4"), ("pass_spp", "2")]),
        ("1 pass of 64", &[("spp", "64"), ("pass_spp", "64")]),
    ];
    for (i, (what, overrides)) in variants.iter().enumerate() {
        let other = light_traced(overrides, &LightTracer::default(), 100 + 100 * i as u64);
        let a = compare_regions(&one_pass, &other, 1.0);
        eprintln!("1 pass of 16 vs {what}: {}", a.summary());
        assert!(a.agrees(), "{what}: {}", a.summary());
    }
    // Two light paths per camera sample: the splat scale halves.
    let two = light_traced(
        &[("spp", "16"), ("pass_spp", "16")],
        &LightTracer::new(2),
        500,
    );
    let a = compare_regions(&one_pass, &two, 1.0);
    eprintln!("1 vs 2 light paths per sample: {}", a.summary());
    assert!(a.agrees(), "2 paths per sample: {}", a.summary());
}

/// Says it traces two light paths per camera sample but traces one: its
/// splats are scaled by half.
struct MiscountedPaths(LightTracer);

impl Integrator for MiscountedPaths {
    fn name(&self) -> &'static str {
        "miscounted"
    }

    fn li(&self, ray: &Ray, cx: &mut TraceContext<'_>) -> LiSample {
        self.0.li(ray, cx)
    }

    fn light_paths_per_sample(&self) -> u32 {
        2
    }
}

#[test]
fn splat_accounting_negative_controls() {
    let base = light_traced(
        &[("spp", "16"), ("pass_spp", "16")],
        &LightTracer::default(),
        10,
    );
    let miscounted = light_traced(
        &[("spp", "16"), ("pass_spp", "16")],
        &MiscountedPaths(LightTracer::default()),
        700,
    );
    let a = compare_regions(&base, &miscounted, 1.0);
    eprintln!("miscounted light paths: {}", a.summary());
    assert!(
        !a.agrees(),
        "miscounted paths not rejected: {}",
        a.summary()
    );
    let brighter = light_traced(
        &[("spp", "16"), ("pass_spp", "16"), ("light_scale", "1.05")],
        &LightTracer::default(),
        800,
    );
    let a = compare_regions(&base, &brighter, 1.0);
    eprintln!("light_scale 1.05: {}", a.summary());
    assert!(
        !a.agrees(),
        "light_scale 1.05 not rejected: {}",
        a.summary()
    );
    // ... and the scale is exactly what makes them agree again.
    let a = compare_regions(&base, &brighter, 1.0 / 1.05);
    assert!(a.agrees(), "light_scale 1.05, rescaled: {}", a.summary());
}

/// The pixels `[x0, x1) × [y0, y1)` of `img` as an image of their own.
fn window(img: &FilmImage, [x0, y0, x1, y1]: [usize; 4]) -> FilmImage {
    let mut out = img.clone();
    out.width = x1 - x0;
    out.height = y1 - y0;
    out.rgb = (y0..y1)
        .flat_map(|y| (x0..x1).map(move |x| (x, y)))
        .map(|(x, y)| img.rgb[y * img.width + x])
        .collect();
    out.variance = None;
    out
}

#[test]
fn splats_scale_with_the_crop_window() {
    let crop = [16, 12, 48, 36];
    let (scene, accel) = load(&scene_file("area"), &[("spp", "16"), ("pass_spp", "16")]);
    let light = LightTracer::default();
    let mut full = RegionEstimates::new(GRID);
    let mut cropped = RegionEstimates::new(GRID);
    let mut s = scene.clone();
    let options = ember::render::LoopOptions {
        progress: ember::render::ProgressMode::Quiet,
        cancel: None,
    };
    for seed in 0..REPLICATES {
        s.settings.seed = seed;
        s.settings.crop = None;
        let (film, stats) = ember::render::render(&s, accel.as_ref(), &light, &options).unwrap();
        assert_eq!(stats.rejected, 0);
        full.add_image(&window(&film.image(), crop));
        s.settings.seed = 1000 + seed;
        s.settings.crop = Some(crop.map(|v| v as u32));
        let (film, stats) = ember::render::render(&s, accel.as_ref(), &light, &options).unwrap();
        assert_eq!(stats.rejected, 0);
        let img = film.image();
        assert_eq!((img.width, img.height), (32, 24));
        cropped.add_image(&img);
    }
    let a = compare_regions(&full, &cropped, 1.0);
    eprintln!("full vs crop {crop:?}: {}", a.summary());
    assert!(a.agrees(), "crop: {}", a.summary());
}

/// `scenes/lights/area.toml` with `camera_keys` added to its `[camera]`,
/// written to a scratch file.
fn area_scene_with_camera(name: &str, camera_keys: &str) -> std::path::PathBuf {
    let text = std::fs::read_to_string(scene_file("area")).unwrap();
    let text = text.replacen("fov = 40\n", &format!("fov = 40\n{camera_keys}\n"), 1);
    assert!(text.contains(camera_keys), "the scene's camera changed");
    let path = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("light_tracer_{name}.toml"));
    write_atomic(&path, text).unwrap();
    path
}

/// A thin lens: `Camera::sample_wi`'s lens density and importance.
#[test]
fn thin_lens_camera() {
    let path = area_scene_with_camera("thin_lens", "aperture_radius = 0.2\nfocus_distance = 3.5");
    check_light_type("area, thin lens", &path);
}

/// Near and far clip planes that cut through the floor: connections
/// outside the clip range are not splatted, and the shadow ray stops at
/// the near plane, as camera rays start there.
#[test]
fn clip_range() {
    let path = area_scene_with_camera("clip", "near_clip = 4.2\nfar_clip = 5.6");
    check_light_type("area, clipped", &path);
}

/// One segment: `light` renders only the emission seen directly (the
/// light sphere), as `simple` does.
#[test]
fn emitters_seen_directly() {
    let path = scene_file("sphere");
    let one = [("max_depth", "1"), ("spp", "4"), ("pass_spp", "4")];
    let simple = estimate(&path, &one, &SimpleDirect, 3000);
    let light = estimate(&path, &one, &LightTracer::default(), 4000);
    let a = compare_regions(&simple, &light, 1.0);
    eprintln!(
        "max_depth 1: mean {:.4}; {}",
        simple.overall_mean(),
        a.summary()
    );
    assert!(simple.overall_mean() > 0.0, "the light is in view");
    assert!(a.agrees(), "max_depth 1: {}", a.summary());
}

/// A 6 × 6 floor mesh whose vertex normals all lean 10° toward +x (or
/// are absent, `lean = None`).
fn leaning_floor_obj(lean: Option<f32>) -> String {
    let mut obj = String::from("v -3 0 -3\nv 3 0 -3\nv 3 0 3\nv -3 0 3\n");
    match lean {
        Some(deg) => {
            let (s, c) = deg.to_radians().sin_cos();
            obj += &format!("vn {s} {c} 0\nf 1//1 4//1 3//1\nf 1//1 3//1 2//1\n");
        }
        None => obj += "f 1 4 3\nf 1 3 2\n",
    }
    obj
}

/// The point-light scene with the floor replaced by a mesh whose shading
/// normals lean by `lean` degrees.
fn leaning_floor_scene(name: &str, lean: Option<f32>) -> std::path::PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("light_tracer_{name}"));
    std::fs::create_dir_all(&dir).unwrap();
    write_atomic(dir.join("floor.obj"), leaning_floor_obj(lean)).unwrap();
    let text = std::fs::read_to_string(scene_file("point")).unwrap();
    let rectangle = "type = \"rectangle\"\nmaterial = \"floor\"\ntransform = { scale = 3, rotate = { axis = [1, 0, 0], degrees = -90 } }";
    assert!(text.contains(rectangle), "point.toml's floor changed");
    let text = text.replacen(
        rectangle,
        "type = \"mesh\"\nfile = \"floor.obj\"\nmaterial = \"floor\"",
        1,
    );
    let path = dir.join("scene.toml");
    write_atomic(&path, text).unwrap();
    path
}

/// Shading normals: a floor whose vertex normals lean 10° from the true
/// normal, under a point light, seen and lit well above both horizons
/// (so `Bsdf`'s tilt never acts). `simple` evaluates f·|ωi·ns| in radiance
/// mode; the light tracer's adjoint carries Veach's correction
/// |ωo·ns||ωi·ng|/(|ωo·ng||ωi·ns|) — the two agree only if it is right.
/// Control: the same floor without vertex normals renders differently.
#[test]
fn shading_normals() {
    let leaning = leaning_floor_scene("leaning_normals", Some(10.0));
    check_light_type("leaning shading normals", &leaning);
    let flat = estimate(
        &leaning_floor_scene("flat_normals", None),
        &[("spp", "4"), ("pass_spp", "4")],
        &SimpleDirect,
        5000,
    );
    let light = estimate(
        &leaning,
        &[("spp", "16"), ("pass_spp", "16")],
        &LightTracer::default(),
        6000,
    );
    let a = compare_regions(&flat, &light, 1.0);
    eprintln!("flat floor vs leaning normals: {}", a.summary());
    assert!(
        !a.agrees(),
        "the leaning normals change nothing: {}",
        a.summary()
    );
}

/// Glossy, anisotropic, textured and mixture BSDFs in importance mode:
/// `scenes/materials.toml` at `max_depth = 2` (its delta materials are
/// black for both integrators at that depth).
#[test]
fn glossy_materials() {
    check_light_type("materials", &crate_path("scenes/materials.toml"));
}
