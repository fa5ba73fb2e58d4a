//! `ember compare` on the Cornell box: Embree and the built-in BVH agree
//! within the statistical bound (independent seeds, 16 passes of 1 spp),
//! and a deliberately changed light (every emitter ×1.05) is rejected —
//! through the library and through the binary's exit code (0 agree,
//! 3 disagree). The t-based expected fraction of |z| > 3 is checked
//! against the observed one for the agreeing pair. Adaptive and uniform
//! sampling agree too (the path tracer at 64 spp), and a brighter light
//! under adaptive sampling is rejected.

mod converge_support;

use std::process::Command;

use converge_support::crate_path;
use ember::analysis::{CompareOptions, Rule, compare, parse_pairs};
use ember::cli::DISAGREE_EXIT_CODE;

fn options(a: &str, b: &str) -> CompareOptions {
    CompareOptions {
        scene: crate_path("scenes/cornell.toml"),
        settings: vec![
            ("spp".into(), "16".into()),
            ("threads".into(), "2".into()),
            ("resolution".into(), "128x128".into()),
            // The t-based tail check below assumes near-normal pass means;
            // the path tracer's heavy-tailed samples (16 passes of 1 spp)
            // break it, so this backend test keeps the direct integrator.
            ("integrator".into(), "simple".into()),
            // The tail check needs an unbiased variance: independent passes
            // (the default `qmc` is one sequence; its variance is
            // conservative).
            ("sampler".into(), "independent".into()),
        ],
        a: parse_pairs(a).unwrap(),
        b: parse_pairs(b).unwrap(),
        same_seed: false,
        rule: Rule::default(),
    }
}

#[test]
#[cfg_attr(not(ember_embree), ignore = "built without Embree: no second backend")]
fn embree_and_the_bvh_agree() {
    let (c, _, _) = compare(&options("accel=embree", "accel=bvh"), &mut |_| {}).unwrap();
    eprintln!("{}", c.text());
    assert!(c.agree, "{:?}", c.reasons);
    assert_eq!(
        (c.a.accelerator.as_str(), c.b.accelerator.as_str()),
        ("embree", "bvh")
    );
    assert_ne!(c.a.seed, c.b.seed);
    // The expected tail fraction describes the observed one: within 5σ of
    // the binomial count.
    let n = c.values as f64;
    let sigma = (n * c.expected_beyond_3_sigma).sqrt();
    let diff = (c.beyond_3_sigma - c.expected_beyond_3_sigma) * n;
    assert!(
        diff.abs() < 5.0 * sigma + 5.0,
        "observed {} expected {}",
        c.beyond_3_sigma,
        c.expected_beyond_3_sigma
    );
    assert!((0.9..1.1).contains(&c.robust_spread), "{}", c.robust_spread);
}

#[test]
fn a_light_five_percent_brighter_is_rejected() {
    let (c, _, _) = compare(
        &options("accel=bvh", "accel=bvh,light_scale=1.05"),
        &mut |_| {},
    )
    .unwrap();
    eprintln!("{}", c.text());
    assert!(!c.agree);
    assert!(c.z.iter().all(|z| *z < -4.0), "{:?}", c.z);
    // The same render twice with independent seeds agrees.
    let (same, _, _) = compare(&options("accel=bvh", "accel=bvh"), &mut |_| {}).unwrap();
    assert!(same.agree, "{:?}", same.reasons);
}

#[test]
fn the_binary_exits_non_zero_when_renders_disagree() {
    let run = |b: &str| {
        Command::new(env!("CARGO_BIN_EXE_ember"))
            .args([
                "compare",
                crate_path("scenes/cornell.toml").to_str().unwrap(),
            ])
            .args([
                "--a",
                "accel=bvh",
                "--b",
                b,
                "--spp",
                "32",
                "--threads",
                "2",
            ])
            .args(["--set", "resolution=64x64"])
            .output()
            .unwrap()
    };
    let agree = run("accel=bvh");
    let stdout = String::from_utf8_lossy(&agree.stdout);
    assert_eq!(agree.status.code(), Some(0), "{stdout}");
    assert!(stdout.contains("verdict: AGREE"));
    let disagree = run("accel=bvh,light_scale=1.05");
    assert_eq!(disagree.status.code(), Some(DISAGREE_EXIT_CODE));
    assert!(String::from_utf8_lossy(&disagree.stdout).contains("verdict: DISAGREE"));
    let bad = run("accel=quantum");
    assert_eq!(bad.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("accel"));
}

/// Adaptive sampling is unbiased on the real scene: the path tracer's
/// Cornell box with and without it agrees, pixel by pixel through each
/// render's variance estimate, while a light 3% brighter under adaptive
/// sampling is rejected.
#[test]
fn adaptive_and_uniform_path_tracing_agree() {
    let with = |b: &str| {
        let mut o = options("adaptive=off", b);
        o.settings.retain(|(k, _)| k != "integrator" && k != "spp");
        o.settings.push(("spp".into(), "64".into()));
        let (c, _, _) = compare(&o, &mut |_| {}).unwrap();
        eprintln!("{}", c.text());
        c
    };
    let c = with("adaptive=on");
    assert!(c.agree, "{:?}", c.reasons);
    let brighter = with("adaptive=on,light_scale=1.03");
    assert!(!brighter.agree);
    assert!(brighter.z.iter().all(|z| *z < -4.0), "{:?}", brighter.z);
}
