//! The `ember render` binary: writes EXR + PNG with the summary, honours
//! `--no-png`, and on bad input exits non-zero with the message (file,
//! line, key) — never a panic.

use std::path::PathBuf;
use std::process::Command;

use ember::film::exr::read_exr;

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ember-cli-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn ember() -> Command {
    Command::new(env!("CARGO_BIN_EXE_ember"))
}

fn cornell() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell.toml")
}

#[test]
fn renders_the_cornell_box_to_exr_and_png() {
    let d = dir("ok");
    let exr = d.join("box.exr");
    let out = ember()
        .args([
            "render",
            "--spp",
            "4",
            "--resolution",
            "32x32",
            "--seed",
            "3",
            "--quiet",
            "-o",
        ])
        .arg(&exr)
        .arg(cornell())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(d.join("box.png").is_file(), "{stderr}");
    for words in [
        "samples/s",
        "rays/s",
        "camera",
        "shadow",
        "accelerator",
        "rejected samples 0",
    ] {
        assert!(stderr.contains(words), "summary lacks {words}: {stderr}");
    }
    let img = read_exr(&exr).unwrap();
    assert_eq!((img.width, img.height), (32, 32));
    let a = &img.attributes;
    assert_eq!(a.get("ember/spp").map(String::as_str), Some("4"));
    assert_eq!(a.get("ember/seed").map(String::as_str), Some("3"));
    assert_eq!(
        a.get("ember/rejected_samples").map(String::as_str),
        Some("0")
    );
    for key in [
        "version",
        "scene",
        "integrator",
        "sampler",
        "accelerator",
        "render_time_s",
    ] {
        assert!(
            a.contains_key(&format!("ember/{key}")),
            "missing {key}: {a:?}"
        );
    }
    assert!(img.channels.contains_key("variance.R"));
}

#[test]
fn no_png_and_aov_layers() {
    let d = dir("aov");
    let exr = d.join("a.exr");
    let out = ember()
        .args([
            "render",
            "--spp",
            "2",
            "--resolution",
            "16x16",
            "--no-png",
            "--quiet",
            "--set",
            "aovs=albedo,normal,depth,samples",
            "-o",
        ])
        .arg(&exr)
        .arg(cornell())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(!d.join("a.png").exists());
    let img = read_exr(&exr).unwrap();
    for c in ["albedo.R", "normal.X", "depth.Z", "samples.N"] {
        assert!(
            img.channels.contains_key(c),
            "{c}: {:?}",
            img.channels.keys()
        );
    }
}

#[test]
fn a_bad_scene_exits_non_zero_with_the_message() {
    let d = dir("bad");
    let scene = d.join("broken.toml");
    std::fs::write(&scene, "[camera]\nfov = 40\nzoom = 2\n").unwrap();
    let out = ember()
        .args(["render", "--quiet"])
        .arg(&scene)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("broken.toml:3:1: camera.zoom: unknown key"),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");

    // A bad flag value names the setting.
    let out = ember()
        .args(["render", "--quiet", "--spp", "zero"])
        .arg(cornell())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("setting \"spp\" = \"zero\""), "{stderr}");

    // A missing scene file.
    let out = ember()
        .args(["render", "--quiet", "/nonexistent/x.toml"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("/nonexistent/x.toml"), "{stderr}");
}

#[test]
fn renders_a_bare_obj_and_says_what_it_chose() {
    let d = dir("obj");
    let obj = d.join("tri.obj");
    std::fs::write(&obj, "v -1 0 0\nv 1 0 0\nv 0 2 0\nf 1 2 3\n").unwrap();
    let out = ember()
        .current_dir(&d)
        .args(["render", "--spp", "1", "--resolution", "16x12", "--plain"])
        .arg(&obj)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("constant white environment"), "{stderr}");
    assert!(
        d.join("tri.exr").is_file() && d.join("tri.png").is_file(),
        "default output name"
    );
}

#[test]
fn adaptive_flag_reports_its_counts_and_refuses_a_stratified_sampler() {
    let d = dir("adaptive");
    let exr = d.join("cornell-adaptive.exr");
    let out = ember()
        .args(["render", "--no-png", "--adaptive", "--spp", "8"])
        .args(["--resolution", "32x32", "--threads", "2", "-o"])
        .arg(&exr)
        .arg(cornell())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(stderr.contains("adaptive: a pilot of 2 spp"), "{stderr}");
    assert!(read_exr(&exr).is_ok());

    let out = ember()
        .args([
            "render",
            "--quiet",
            "--no-png",
            "--adaptive",
            "--sampler",
            "stratified",
        ])
        .args(["-o"])
        .arg(&exr)
        .arg(cornell())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("setting \"adaptive\"") && stderr.contains("stratified"),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
}
