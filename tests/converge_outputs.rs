//! `ember converge` end to end on a tiny scene (the Cornell box at 24×24):
//! the CSV, JSON, SVG and PNG files exist with the expected rows, the
//! reference is rendered once and then reused from the cache (said on
//! stderr), `--clamp` adds the clamped combinations, and bad arguments are
//! errors, not panics.

mod converge_support;

use std::process::{Command, Output};

use converge_support::{crate_path, scratch};

fn converge(dir: &std::path::Path, extra: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ember"))
        .arg("converge")
        .arg(crate_path("scenes/cornell.toml"))
        .args(["--set", "resolution=24x24", "--threads", "2"])
        .args(["--reference-spp", "64", "--spp", "4,16"])
        .arg("-o")
        .arg(dir)
        .args(extra)
        .output()
        .unwrap()
}

#[test]
fn converge_writes_csv_json_svg_and_png_with_the_expected_rows() {
    let dir = scratch("converge_outputs");
    let out = converge(
        &dir,
        &["--vary", "sampler=independent,qmc", "--repeat", "2"],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("no reference given: rendering one at 64 spp"),
        "{stderr}"
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("sampler=qmc") && stdout.contains("fit sampler=independent"));

    // CSV: header + 2 samplers × 2 budgets × 2 repeats.
    let csv = std::fs::read_to_string(dir.join("converge.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 1 + 8, "{csv}");
    let header: Vec<&str> = lines[0].split(',').collect();
    for column in [
        "combination",
        "sampler",
        "spp",
        "wall_s",
        "rmse",
        "rel_mse",
        "efficiency",
    ] {
        assert!(header.contains(&column), "{column} missing: {header:?}");
    }
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let spp: Vec<&str> = lines[1..]
        .iter()
        .map(|l| l.split(',').nth(col("spp")).unwrap())
        .collect();
    assert_eq!(spp, ["4", "4", "16", "16", "4", "4", "16", "16"]);
    for line in &lines[1..] {
        let rmse: f64 = line.split(',').nth(col("rmse")).unwrap().parse().unwrap();
        assert!(rmse.is_finite() && rmse > 0.0, "{line}");
    }

    // JSON: the same rows, a summary per (combination, budget), fits.
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("converge.json")).unwrap()).unwrap();
    assert_eq!(json["rows"].as_array().unwrap().len(), 8);
    assert_eq!(json["summary"].as_array().unwrap().len(), 4);
    assert_eq!(json["reference"]["kind"], "rendered");
    assert_eq!(json["varied"][0], "sampler");

    // Plots: SVG text, PNG of the documented size.
    for stem in ["rmse_vs_time", "rmse_vs_spp"] {
        let svg = std::fs::read_to_string(dir.join(format!("{stem}.svg"))).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.contains("sampler=qmc"),
            "{stem}.svg"
        );
        let (w, h, _) = ember::film::png::read_png(&dir.join(format!("{stem}.png"))).unwrap();
        assert_eq!((w, h), (900, 600));
    }

    // Second run: the cached reference is reused.
    let again = converge(&dir, &["--clamp", "2"]);
    let stderr = String::from_utf8_lossy(&again.stderr);
    assert!(again.status.success(), "{stderr}");
    assert!(stderr.contains("using the cached reference"), "{stderr}");
    let csv = std::fs::read_to_string(dir.join("converge.csv")).unwrap();
    assert!(
        csv.lines().nth(1).unwrap().starts_with("clamp=0,0,"),
        "{csv}"
    );
    assert!(csv.contains("clamp=2,2,"));
}

#[test]
fn bad_arguments_are_errors() {
    let dir = scratch("converge_errors");
    for extra in [
        &["--vary", "sampler=sobol9"][..],
        &["--vary", "spp=1,2"],
        &["--repeat", "0"],
        &["--clamp", "2", "--vary", "clamp=1"],
        &["--time-limits", "0"],
    ] {
        let out = converge(&dir, extra);
        assert_eq!(out.status.code(), Some(1), "{extra:?}");
        assert!(
            String::from_utf8_lossy(&out.stderr).contains("error"),
            "{extra:?}"
        );
    }
}
