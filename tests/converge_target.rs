//! The adaptive stops, judged statistically (no timing thresholds):
//!
//! - `target_error`: the render stops by the target, its own estimate is
//!   below it, and the estimate is honest — the image mean's actual
//!   relative error against the Mitsuba reference (65 536 spp) is within
//!   4 × √(E² + reference error²) in every channel.
//! - `time_limit`: passes start at 1 spp and never exceed the steady size,
//!   the spp is the sum of the pass sizes, and the image of unequal,
//!   size-weighted passes is unbiased with a correct variance: |Z| < 4
//!   against the reference and a robust spread of z near 1.

mod converge_support;

use converge_support::{crate_path, references, rgb};
use ember::analysis::runner::Prepared;
use ember::render::StopReason;

fn prepared(extra: &[(&str, &str)]) -> Prepared {
    let mut settings = vec![
        ("threads".to_string(), "2".to_string()),
        ("accel".to_string(), "bvh".to_string()),
        ("sampler".to_string(), "independent".to_string()),
    ];
    settings.extend(extra.iter().map(|(k, v)| (k.to_string(), v.to_string())));
    Prepared::new(
        &crate_path("scenes/light_sphere.toml"),
        &settings,
        &mut |_| {},
    )
    .unwrap()
}

/// The Mitsuba reference of the scene and its variance.
fn reference() -> (Vec<ember::color::Rgb>, Vec<ember::color::Rgb>) {
    let refs = references().join("light_sphere");
    (
        rgb(&refs.join("reference.exr")),
        rgb(&refs.join("reference_var.exr")),
    )
}

#[test]
fn target_error_stops_with_an_honest_estimate() {
    let (r, vr) = reference();
    let target = 2e-3;
    let mut p = prepared(&[("pass_spp", "2")]);
    let out = p
        .render(&[
            ("spp", "100000".into()),
            ("target_error", target.to_string()),
            ("seed", "5".into()),
        ])
        .unwrap();
    assert_eq!(out.stats.stop, StopReason::TargetError);
    let estimate = out.stats.estimated_error.unwrap();
    assert!(estimate <= target, "{estimate}");
    for c in 0..3 {
        let sum_t: f64 = out.image.rgb.iter().map(|p| f64::from(p[c])).sum();
        let sum_r: f64 = r.iter().map(|p| f64::from(p[c])).sum();
        let var_r: f64 = vr.iter().map(|p| f64::from(p[c])).sum();
        let actual = (sum_t - sum_r).abs() / sum_r;
        let bound = 4.0 * (target * target + var_r / (sum_r * sum_r)).sqrt();
        eprintln!(
            "channel {c}: actual relative error {actual:.2e}, bound {bound:.2e}, {} spp",
            out.stats.spp
        );
        assert!(actual <= bound, "channel {c}: {actual} > {bound}");
    }
    // A percentile target stops too, later than the image-mean one.
    let pct = p
        .render(&[
            ("spp", "100000".into()),
            ("target_error", "0.2".into()),
            ("target_percentile", "90".into()),
            ("seed", "6".into()),
        ])
        .unwrap();
    assert_eq!(pct.stats.stop, StopReason::TargetError);
    assert!(pct.stats.estimated_error.unwrap() <= 0.2);
}

#[test]
fn time_limited_passes_are_unbiased_and_their_variance_is_right() {
    let (r, vr) = reference();
    let mut p = prepared(&[]);
    let out = p
        .render(&[
            ("spp", u32::MAX.to_string()),
            ("time_limit", "1.5".into()),
            ("seed", "9".into()),
        ])
        .unwrap();
    let s = &out.stats;
    assert_eq!(s.stop, StopReason::TimeLimit);
    assert_eq!(s.pass_sizes[0], 1);
    assert!(s.pass_sizes.iter().all(|&n| n <= s.pass_spp));
    assert_eq!(
        s.spp,
        s.pass_sizes.iter().map(|&n| u64::from(n)).sum::<u64>()
    );
    eprintln!(
        "time limit 1.5 s: wall {:.3} s, {} spp in passes {:?}",
        s.wall.as_secs_f64(),
        s.spp,
        s.pass_sizes
    );
    let vt = out.image.variance.as_ref().expect("several passes");
    let mut z_pixels = Vec::new();
    for c in 0..3 {
        let (mut num, mut den) = (0.0, 0.0);
        for i in 0..r.len() {
            let d = f64::from(out.image.rgb[i][c]) - f64::from(r[i][c]);
            let v = f64::from(vt[i][c]) + f64::from(vr[i][c]);
            num += d;
            den += v;
            if v > 0.0 {
                z_pixels.push(d / v.sqrt());
            }
        }
        let z = num / den.sqrt();
        eprintln!("channel {c}: Z = {z:.2}");
        assert!(z.abs() < 4.0, "channel {c}: Z = {z}");
    }
    z_pixels.sort_by(f64::total_cmp);
    let median = z_pixels[z_pixels.len() / 2];
    let mut dev: Vec<f64> = z_pixels.iter().map(|z| (z - median).abs()).collect();
    dev.sort_by(f64::total_cmp);
    let spread = 1.4826 * dev[dev.len() / 2];
    eprintln!("robust spread of z: {spread:.3}");
    assert!((0.85..1.15).contains(&spread), "spread {spread}");
}
