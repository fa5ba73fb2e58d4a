//! Bad material input: every key of every material type, when of the
//! wrong type, out of range, NaN, or naming something that does not
//! exist, yields its own error naming the file, line and key — never a
//! panic; and every documented material type builds into a BSDF.

use std::path::PathBuf;

use ember::render::Settings;
use ember::scene::{SceneError, Warnings, build_scene, load_desc, schema::parse_scene};

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("ember-material-errors-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn parse(text: &str) -> Result<ember::scene::SceneDesc, SceneError> {
    parse_scene(&dir().join("bad.toml"), text)
}

/// `text` (a `[materials.m]` body) fails at `line` (1 = the table
/// header), key `materials.m.<key>`, with `words` in the message.
fn fails(body: &str, line: u32, key: &str, words: &str) {
    let text = format!("[materials.m]\n{body}");
    let e = parse(&text).expect_err(&text);
    let msg = e.to_string();
    assert_eq!(e.loc.line, line, "{msg}");
    let full = if key.is_empty() {
        "materials.m".to_string()
    } else {
        format!("materials.m.{key}")
    };
    assert_eq!(e.key, full, "{msg}");
    assert!(msg.contains(words), "{msg}");
    assert!(msg.contains("bad.toml:"), "{msg}");
}

#[test]
fn unknown_types_and_keys() {
    fails("type = \"velvet\"\n", 2, "type", "unknown material type");
    fails(
        "type = \"glossy\"\nroughness = 2\n",
        3,
        "roughness",
        "unknown key",
    );
    fails(
        "type = \"diffuse\"\nexponent = 2\n",
        3,
        "exponent",
        "expected one of",
    );
    fails("type = 3\n", 2, "type", "expected a string");
}

#[test]
fn colours_out_of_range_nan_or_of_the_wrong_type() {
    fails("reflectance = [1.5, 0, 0]\n", 2, "reflectance", "above 1");
    fails(
        "reflectance = [0.5, nan, 0]\n",
        2,
        "reflectance[1]",
        "finite",
    );
    fails("reflectance = -0.5\n", 2, "reflectance", "≥ 0");
    fails(
        "reflectance = true\n",
        2,
        "reflectance",
        "expected an array",
    );
    fails(
        "type = \"mirror\"\nreflectance = [1, 1]\n",
        3,
        "reflectance",
        "3 numbers",
    );
    fails(
        "type = \"glossy\"\nspecular_reflectance = 2\n",
        3,
        "specular_reflectance",
        "above 1",
    );
    fails(
        "type = \"ashikhmin_shirley\"\ndiffuse_reflectance = [0, 0, 7]\n",
        3,
        "diffuse_reflectance",
        "above 1",
    );
    fails(
        "type = \"dielectric\"\nspecular_transmittance = 1.1\n",
        3,
        "specular_transmittance",
        "above 1",
    );
    fails("texture_scale = 2\n", 2, "texture_scale", "above 1");
}

#[test]
fn scalars_out_of_range() {
    fails(
        "type = \"glossy\"\nexponent = -1\n",
        3,
        "exponent",
        "valid range",
    );
    fails(
        "type = \"glossy\"\nexponent = inf\n",
        3,
        "exponent",
        "finite",
    );
    fails(
        "type = \"anisotropic_phong\"\nexponent_v = -3\n",
        3,
        "exponent_v",
        "valid range",
    );
    fails(
        "type = \"ashikhmin_shirley\"\nexponent_u = -3\n",
        3,
        "exponent_u",
        "valid range",
    );
    fails("type = \"dielectric\"\neta = 0\n", 3, "eta", "valid range");
    fails("type = \"glass\"\neta = 1000\n", 3, "eta", "valid range");
    fails(
        "type = \"rough_dielectric\"\nalpha = 20\n",
        3,
        "alpha",
        "valid range",
    );
    fails(
        "type = \"rough_conductor\"\nalpha = -0.1\n",
        3,
        "alpha",
        "≥ 0",
    );
    fails(
        "type = \"rough_conductor\"\nalpha_u = 0.1\n",
        3,
        "alpha_u",
        "both alpha_u and alpha_v",
    );
    fails(
        "type = \"rough_conductor\"\nalpha = 0.1\nalpha_u = 0.2\nalpha_v = 0.2\n",
        3,
        "alpha",
        "not both",
    );
    fails(
        "type = \"rough_conductor\"\nremap_roughness = \"yes\"\n",
        3,
        "remap_roughness",
        "true or false",
    );
}

#[test]
fn conductors_fresnel_and_masking() {
    fails(
        "type = \"conductor\"\nmaterial = \"Unobtainium\"\n",
        3,
        "material",
        "unknown metal",
    );
    fails(
        "type = \"conductor\"\neta = [1, 1, 1]\n",
        3,
        "eta",
        "needs both eta and k",
    );
    fails(
        "type = \"conductor\"\nmaterial = \"Au\"\nk = 1\n",
        3,
        "material",
        "not both",
    );
    fails(
        "type = \"conductor\"\neta = [1, 0, 1]\nk = 1\n",
        3,
        "eta",
        "(0, 100]",
    );
    fails(
        "type = \"rough_conductor\"\neta = 1\nk = 200\n",
        4,
        "k",
        "[0, 100]",
    );
    fails(
        "type = \"glossy\"\nfresnel = \"fancy\"\n",
        3,
        "fresnel",
        "unknown fresnel",
    );
    fails(
        "type = \"glossy\"\nfresnel = \"schlick\"\nf0 = 3\n",
        4,
        "f0",
        "above 1",
    );
    fails(
        "type = \"glossy\"\nfresnel = \"dielectric\"\neta = -1\n",
        4,
        "eta",
        "valid range",
    );
    fails(
        "type = \"rough_dielectric\"\nmasking = \"smith\"\n",
        3,
        "masking",
        "unknown masking",
    );
}

#[test]
fn textures_mixtures_and_wrappers() {
    fails(
        "reflectance = \"missing.png\"\n",
        2,
        "reflectance",
        "not found",
    );
    fails(
        "reflectance = { texture = \"missing.png\" }\n",
        2,
        "reflectance.texture",
        "not found",
    );
    fails(
        "reflectance = { file = \"x.png\" }\n",
        2,
        "reflectance",
        "missing required key \"texture\"",
    );
    fails(
        "type = \"mixture\"\n",
        1,
        "",
        "missing required key \"components\"",
    );
    fails(
        "type = \"mixture\"\ncomponents = []\n",
        3,
        "components",
        "1 to 4 components",
    );
    fails(
        "type = \"mixture\"\ncomponents = [\"a\", \"b\"]\nweights = [1]\n",
        4,
        "weights",
        "1 weights for 2 components",
    );
    fails(
        "type = \"mixture\"\ncomponents = [\"a\", \"b\"]\nweights = [1, 0]\n",
        4,
        "weights[1]",
        "> 0",
    );
    fails(
        "type = \"mixture\"\ncomponents = [{ type = \"glossy\", exponent = -2 }]\n",
        3,
        "components[0].exponent",
        "valid range",
    );
    fails(
        "type = \"mixture\"\ncomponents = [3]\n",
        3,
        "components[0]",
        "expected a string",
    );
    fails(
        "type = \"two_sided\"\n",
        1,
        "",
        "missing required key \"material\"",
    );
}

/// Builds `text` (a full scene) and returns the build error.
fn build_error(text: &str) -> SceneError {
    // A file per call: tests run in parallel, each with its own text.
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let p = dir().join(format!("build-{n}.toml"));
    std::fs::write(&p, text).unwrap();
    let desc = load_desc(&p).unwrap_or_else(|e| panic!("parse: {e}"));
    build_scene(desc, Settings::default(), &mut Warnings::new()).expect_err(text)
}

#[test]
fn names_are_resolved_at_build_with_their_location() {
    let sphere = "[[shape]]\ntype = \"sphere\"\nmaterial = \"m\"\n";
    let e = build_error(&format!(
        "[materials.m]\ntype = \"mixture\"\ncomponents = [\"nowhere\"]\n{sphere}"
    ));
    assert_eq!(e.loc.line, 3, "{e}");
    assert!(
        e.to_string().contains("no material named \"nowhere\""),
        "{e}"
    );
    let e = build_error(&format!(
        "[materials.m]\ntype = \"two_sided\"\nmaterial = \"m\"\n{sphere}"
    ));
    assert!(e.to_string().contains("refers to itself"), "{e}");
    // Five lobes after flattening a nested mixture.
    let e = build_error(&format!(
        "[materials.m]\ntype = \"mixture\"\ncomponents = [\"n\", \"n\", \"n\"]\n\
         [materials.n]\ntype = \"mixture\"\ncomponents = [\"d\", \"d\"]\n\
         [materials.d]\nreflectance = 0.1\n{sphere}"
    ));
    assert!(e.to_string().contains("1 to 4 components, got 6"), "{e}");
    assert_eq!(e.key, "materials.m", "{e}");
    let e = build_error(&format!(
        "[materials.m]\ntype = \"mixture\"\ncomponents = [\"n\", \"d\"]\nweights = [1, 1]\n\
         [materials.n]\ntype = \"mixture\"\ncomponents = [\"d\", \"d\"]\n\
         [materials.d]\nreflectance = 0.1\n{sphere}"
    ));
    assert!(e.to_string().contains("list its lobes instead"), "{e}");
}

#[test]
fn every_material_type_builds_a_bsdf() {
    let d = dir();
    ember::film::png::write_png(
        &d.join("t.png"),
        &[ember::color::Rgb::gray(0.5); 4],
        2,
        2,
        0.0,
    )
    .unwrap();
    let types = [
        ("diffuse", "reflectance = \"t.png\""),
        ("mirror", ""),
        ("conductor", "material = \"Cu\""),
        ("dielectric", ""),
        ("glass", "eta = 1.33"),
        ("glossy", "fresnel = \"conductor\""),
        ("anisotropic_phong", "exponent_u = 5\nexponent_v = 50"),
        ("ashikhmin_shirley", "specular_reflectance = \"t.png\""),
        ("rough_conductor", "alpha_u = 0.1\nalpha_v = 0.3"),
        ("rough_dielectric", "masking = \"separable\""),
        ("mixture", "components = [\"base\", { type = \"glossy\" }]"),
        ("two_sided", "material = \"base\""),
    ];
    let mut text = String::from("[materials.base]\nreflectance = 0.3\ntwo_sided = true\n");
    for (i, (ty, body)) in types.iter().enumerate() {
        text += &format!("[materials.m{i}]\ntype = \"{ty}\"\n{body}\n");
        text += &format!(
            "[[shape]]\ntype = \"sphere\"\ncenter = [{}, 0, 0]\nmaterial = \"m{i}\"\n",
            3 * i
        );
    }
    text += "[[shape]]\ntype = \"sphere\"\ncenter = [0, 5, 0]\nmaterial = \"base\"\n";
    let p = d.join("all.toml");
    std::fs::write(&p, &text).unwrap();
    let desc = load_desc(&p).unwrap_or_else(|e| panic!("{e}"));
    let mut warnings = Warnings::new();
    let scene = build_scene(desc, Settings::default(), &mut warnings).unwrap();
    assert!(warnings.is_empty(), "{:?}", warnings.messages());
    for (i, (ty, _)) in types.iter().enumerate() {
        let m = scene
            .materials
            .iter()
            .find(|m| m.name == format!("m{i}"))
            .unwrap();
        let bxdf = m
            .bxdf(glam::Vec2::new(0.3, 0.6))
            .unwrap_or_else(|| panic!("{ty}"));
        assert!(bxdf.nominal_albedo().is_finite(), "{ty}");
        assert_eq!(m.two_sided(), *ty == "two_sided", "{ty}");
        assert_eq!(
            m.is_anisotropic(),
            ["anisotropic_phong", "rough_conductor"].contains(ty),
            "{ty}"
        );
    }
}
