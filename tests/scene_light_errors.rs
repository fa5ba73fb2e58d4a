//! Bad light input — every key of every `[[light]]` type and of shape
//! `emission`: wrong type, out of range, NaN or negative radiance, missing
//! or unreadable image — yields its own error naming the file, line and
//! key, never a panic; and `light_selection` chooses the selection.

use std::path::PathBuf;

use ember::color::Rgb;
use ember::light::LightSelection;
use ember::render::Settings;
use ember::scene::{Warnings, build_scene, load_desc, schema::parse_scene};

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("ember-light-errors-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Writes a small PNG `name`, atomically (to a file of its own, then a
/// rename): tests run in parallel and rewrite the same image, and a reader
/// between another writer's truncate and write would see an empty file.
fn write_png(name: &str) {
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp = dir().join(format!("{n}-{name}.partial.png"));
    ember::film::png::write_png(&tmp, &[Rgb::gray(0.5); 8], 4, 2, 0.0).unwrap();
    std::fs::rename(&tmp, dir().join(name)).unwrap();
}

/// A `[[light]]` body that fails at `line` (1 = `[[light]]`), key
/// `light[0].<key>`, with `words` in the message.
fn fails(body: &str, line: u32, key: &str, words: &str) {
    write_png("img.png");
    let text = format!("[[light]]\n{body}");
    let e = parse_scene(&dir().join("bad.toml"), &text).expect_err(&text);
    let msg = e.to_string();
    assert_eq!(e.loc.line, line, "{msg}");
    let full = if key.is_empty() {
        "light[0]".to_string()
    } else {
        format!("light[0].{key}")
    };
    assert_eq!(e.key, full, "{msg}");
    assert!(msg.contains(words), "{msg}");
    assert!(msg.contains("bad.toml:"), "{msg}");
}

#[test]
fn types_keys_and_radiometric_values() {
    fails("type = \"laser\"\n", 2, "type", "unknown light type");
    fails("intensity = 1\n", 1, "", "missing required key \"type\"");
    fails("type = \"spot\"\ncutoff = 30\n", 3, "cutoff", "cone_angle");
    fails(
        "type = \"point\"\nintensity = \"bright\"\n",
        3,
        "intensity",
        "expected an array",
    );
    fails(
        "type = \"point\"\nintensity = [1, nan, 1]\n",
        3,
        "intensity[1]",
        "finite",
    );
    fails(
        "type = \"point\"\nposition = [0, 1]\n",
        3,
        "position",
        "3 numbers",
    );
    fails(
        "type = \"constant\"\nradiance = [1, -1, 1]\n",
        3,
        "radiance",
        "≥ 0",
    );
    fails(
        "type = \"directional\"\nirradiance = -2\n",
        3,
        "irradiance",
        "≥ 0",
    );
    fails(
        "type = \"directional\"\ndirection = [0, 0, 0]\n",
        3,
        "direction",
        "zero",
    );
    fails(
        "type = \"spot\"\nintensity = inf\n",
        3,
        "intensity",
        "finite",
    );
}

#[test]
fn angles_scales_and_strategies_out_of_range() {
    fails(
        "type = \"spot\"\ncone_angle = 0\n",
        3,
        "cone_angle",
        "spot light",
    );
    fails(
        "type = \"spot\"\ncone_angle = 200\n",
        3,
        "cone_angle",
        "spot light",
    );
    fails(
        "type = \"spot\"\ncone_delta = -1\n",
        3,
        "cone_delta",
        "spot light",
    );
    let img = "filename = \"img.png\"\n";
    fails(
        &format!("type = \"projection\"\n{img}fov = 180\n"),
        4,
        "fov",
        "projection light",
    );
    fails(
        &format!("type = \"projection\"\n{img}scale = -1\n"),
        4,
        "scale",
        "scale",
    );
    fails(
        &format!("type = \"projection\"\n{img}sampling = \"magic\"\n"),
        4,
        "sampling",
        "expected image or cone",
    );
    fails(
        &format!("type = \"goniometric\"\n{img}sampling = \"cone\"\n"),
        4,
        "sampling",
        "expected map or uniform",
    );
    fails(
        &format!("type = \"envmap\"\n{img}scale = nan\n"),
        4,
        "scale",
        "finite",
    );
    fails(
        "type = \"spot\"\nto_world = { scale = 0 }\n",
        3,
        "to_world",
        "singular",
    );
    fails(
        "type = \"spot\"\nto_world = { look_at = { origin = [0, 1, 0], target = [0, 0, 0] } }\n",
        3,
        "to_world.look_at",
        "parallel",
    );
    fails(
        "type = \"spot\"\nto_world = { look_at = { target = [0, 0, 1] }, translate = [1, 0, 0] }\n",
        3,
        "to_world.look_at",
        "cannot be combined",
    );
}

#[test]
fn image_files_missing_or_unreadable() {
    fails(
        "type = \"envmap\"\n",
        1,
        "",
        "missing required key \"filename\"",
    );
    fails(
        "type = \"envmap\"\nfilename = \"nowhere.exr\"\n",
        3,
        "filename",
        "not found",
    );
    fails(
        "type = \"goniometric\"\nfilename = 3\n",
        3,
        "filename",
        "expected a string",
    );
    // Found at parse time, unreadable at build time: the error still names
    // the key.
    let d = dir();
    std::fs::write(d.join("broken.png"), "not a png").unwrap();
    let scene = d.join("broken.toml");
    std::fs::write(
        &scene,
        "[[light]]\ntype = \"projection\"\nfilename = \"broken.png\"\n",
    )
    .unwrap();
    let desc = load_desc(&scene).unwrap();
    let e = build_scene(desc, Settings::default(), &mut Warnings::new()).unwrap_err();
    assert_eq!(
        (e.loc.line, e.key.as_str()),
        (3, "light[0].filename"),
        "{e}"
    );
    assert!(e.to_string().contains("cannot read image"), "{e}");
    // A NaN texel in an EXR.
    exr::prelude::write_rgb_file(d.join("nan.exr"), 2, 1, |x, _| {
        if x == 1 {
            (f32::NAN, 0.0, 0.0)
        } else {
            (1.0, 1.0, 1.0)
        }
    })
    .unwrap();
    std::fs::write(
        &scene,
        "[[light]]\ntype = \"envmap\"\nfilename = \"nan.exr\"\n",
    )
    .unwrap();
    let desc = load_desc(&scene).unwrap();
    let e = build_scene(desc, Settings::default(), &mut Warnings::new()).unwrap_err();
    assert_eq!(
        (e.loc.line, e.key.as_str()),
        (3, "light[0].filename"),
        "{e}"
    );
    assert!(e.to_string().contains("pixel (1, 0)"), "{e}");
}

fn emission_fails(emission: &str, key: &str, words: &str) {
    let text = format!("[[shape]]\ntype = \"sphere\"\nemission = {emission}\n");
    let e = parse_scene(&dir().join("bad.toml"), &text).expect_err(&text);
    let msg = e.to_string();
    assert_eq!(e.loc.line, 3, "{msg}");
    assert_eq!(e.key, format!("shape[0].emission{key}"), "{msg}");
    assert!(msg.contains(words), "{msg}");
}

#[test]
fn shape_emission() {
    emission_fails("[1, -1, 1]", "", "≥ 0");
    emission_fails("[nan, 0, 0]", "[0]", "finite");
    emission_fails(
        "{ radiance = 1, sampling = \"cone\" }",
        ".sampling",
        "area or spherical",
    );
    emission_fails(
        "{ radiance = 1, two_sided = 1 }",
        ".two_sided",
        "true or false",
    );
    emission_fails("{ radiance = 1, power = 3 }", ".power", "unknown key");
}

fn two_lights(selection: &str) -> ember::scene::Scene {
    let p = dir().join(format!("two-{selection}.toml"));
    std::fs::write(
        &p,
        format!(
            "[render]\nlight_selection = \"{selection}\"\n\
             [[light]]\ntype = \"point\"\nintensity = 1\n\
             [[light]]\ntype = \"point\"\nintensity = 3\nposition = [1, 0, 0]\n\
             [[shape]]\ntype = \"sphere\"\ncenter = [0, -3, 0]\n"
        ),
    )
    .unwrap();
    let desc = load_desc(&p).unwrap();
    let settings = desc.settings.clone();
    build_scene(desc, settings, &mut Warnings::new()).unwrap()
}

#[test]
fn light_selection_is_a_setting() {
    let power = two_lights("power");
    assert_eq!(power.settings.light_selection, LightSelection::Power);
    assert!((power.lights.pmf(0) - 0.25).abs() < 1e-6 && (power.lights.pmf(1) - 0.75).abs() < 1e-6);
    let uniform = two_lights("uniform");
    assert_eq!(uniform.lights.pmf(0), 0.5);
    assert!(!uniform.lights.selector().has_table());
    let e = parse_scene(
        &dir().join("bad.toml"),
        "[render]\nlight_selection = \"random\"\n",
    )
    .unwrap_err();
    assert_eq!(
        (e.loc.line, e.key.as_str()),
        (2, "render.light_selection"),
        "{e}"
    );
    assert!(e.to_string().contains("power or uniform"), "{e}");
    let mut s = Settings::default();
    s.set("light_selection", "uniform").unwrap();
    assert_eq!(s.value_text("light_selection").as_deref(), Some("uniform"));
}

#[test]
fn one_light_has_no_table_and_defaults_follow_docs_lights_md() {
    let p = dir().join("defaults.toml");
    std::fs::write(
        &p,
        "[[light]]\ntype = \"spot\"\n[[shape]]\ntype = \"sphere\"\ncenter = [0, 0, 5]\n",
    )
    .unwrap();
    let desc = load_desc(&p).unwrap();
    match &desc.lights[0].kind {
        ember::scene::LightKind::Spot {
            intensity,
            cone_angle,
            cone_delta,
            ..
        } => assert_eq!(
            (*intensity, *cone_angle, *cone_delta),
            (Rgb::WHITE, 30.0, 5.0)
        ),
        other => panic!("{other:?}"),
    }
    let scene = build_scene(desc, Settings::default(), &mut Warnings::new()).unwrap();
    assert_eq!(scene.lights.len(), 1);
    assert!(!scene.lights.selector().has_table());
}
