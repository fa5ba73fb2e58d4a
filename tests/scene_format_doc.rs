//! Every TOML example in `docs/scene-format.md`, `docs/materials.md` and
//! `docs/lights.md` parses (and builds, with a sphere to hang the
//! materials on), and every bundled scene in `scenes/` parses and builds.

use std::path::PathBuf;

use ember::render::Settings;
use ember::scene::{Warnings, build_scene, load_desc, schema::parse_scene};

fn manifest() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The fenced ```toml blocks of a Markdown file, with their first line.
fn toml_blocks(markdown: &str) -> Vec<(usize, String)> {
    let mut blocks = Vec::new();
    let mut current: Option<(usize, String)> = None;
    for (i, line) in markdown.lines().enumerate() {
        match (&mut current, line.trim_start()) {
            (None, l) if l.starts_with("```toml") => current = Some((i + 2, String::new())),
            (Some(_), l) if l.starts_with("```") => blocks.push(current.take().unwrap()),
            (Some((_, text)), _) => {
                text.push_str(line);
                text.push('\n');
            }
            (None, _) => {}
        }
    }
    blocks
}

#[test]
fn every_documented_example_parses_and_builds() {
    for (doc, min_blocks) in [
        ("docs/scene-format.md", 9),
        ("docs/materials.md", 1),
        ("docs/lights.md", 3),
    ] {
        let doc_path = manifest().join(doc);
        let text = std::fs::read_to_string(&doc_path).unwrap();
        let blocks = toml_blocks(&text);
        assert!(
            blocks.len() >= min_blocks,
            "{doc}: only {} TOML blocks found",
            blocks.len()
        );
        for (line, block) in &blocks {
            let desc = parse_scene(&doc_path, block)
                .unwrap_or_else(|e| panic!("{doc}, block at line {line}: {e}"));
            // Build it too, with every material on some shape.
            let mut desc = desc;
            for m in &desc.materials.clone() {
                desc.shapes.push(ember::scene::ShapeDesc {
                    kind: ember::scene::ShapeKind::Sphere {
                        center: glam::Vec3::ZERO,
                        radius: 1.0,
                    },
                    name: m.name.clone(),
                    material: Some((m.name.clone(), m.desc.loc.clone())),
                    emission: None,
                    transform: ember::scene::Transform::IDENTITY,
                    loc: m.desc.loc.clone(),
                });
            }
            let settings = desc.settings.clone();
            if let Err(e) = build_scene(desc, settings, &mut Warnings::new()) {
                panic!("{doc}, block at line {line} does not build: {e}");
            }
        }
    }
}

#[test]
fn the_complete_example_builds() {
    let doc_path = manifest().join("docs/scene-format.md");
    let doc = std::fs::read_to_string(&doc_path).unwrap();
    let (_, first) = &toml_blocks(&doc)[0];
    let desc = parse_scene(&doc_path, first).unwrap();
    let settings = desc.settings.clone();
    assert_eq!(settings.resolution, (320, 240));
    let scene = build_scene(desc, settings, &mut Warnings::new()).unwrap();
    assert_eq!(scene.shapes.len(), 2);
    assert_eq!(scene.lights.len(), 1);
    assert_eq!(scene.lights.lights()[0].type_name(), "point");
}

#[test]
fn bundled_scenes_parse_and_build() {
    let mut found = 0;
    let dirs = ["scenes", "scenes/lights"];
    let entries = dirs
        .iter()
        .flat_map(|d| std::fs::read_dir(manifest().join(d)).unwrap());
    for entry in entries {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            found += 1;
            let desc = load_desc(&path).unwrap_or_else(|e| panic!("{e}"));
            let settings: Settings = desc.settings.clone();
            let mut warnings = Warnings::new();
            build_scene(desc, settings, &mut warnings).unwrap_or_else(|e| panic!("{e}"));
            assert!(
                warnings.is_empty(),
                "{}: {:?}",
                path.display(),
                warnings.messages()
            );
        }
    }
    assert!(found >= 16, "scenes/ has {found} scene files");
}

#[test]
fn cornell_translates_the_reference_exactly() {
    let desc = load_desc(&manifest().join("scenes/cornell.toml")).unwrap();
    let c = desc.camera.as_ref().unwrap().params;
    assert_eq!(c.origin.to_array(), [0.0, 0.0, 3.9]);
    assert_eq!(c.fov_deg, 39.3077);
    assert_eq!(c.fov_axis, ember::scene::FovAxis::Smaller);
    assert_eq!(desc.settings.resolution, (256, 256));
    assert_eq!(desc.settings.max_depth, 8);
    assert_eq!(desc.settings.rr_depth, 5);
    assert_eq!(desc.settings.filter, ember::film::FilterKind::Box);
    assert_eq!(desc.shapes.len(), 8);
    let light = &desc.shapes[0];
    let e = light.emission.as_ref().unwrap();
    assert_eq!(e.radiance.to_array(), [18.387, 13.9873, 6.75357]);
    assert!(!e.two_sided);
    let white = desc.materials.iter().find(|m| m.name == "white").unwrap();
    assert!(!white.desc.two_sided);
    assert_eq!(
        white.desc.kind,
        ember::scene::MaterialKind::Diffuse {
            reflectance: ember::scene::TextureDesc::Constant(ember::color::Rgb::new(
                0.885809, 0.698859, 0.666422
            ))
        }
    );
}
