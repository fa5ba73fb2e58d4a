//! Measures the default for area-light sampling (`docs/lights.md`):
//!
//! ```text
//! cargo run --release --example area_sampling [scene.toml] [spp]
//! ```
//!
//! Renders the scene (default: the Cornell box, 64 spp in 16 passes,
//! independent sampler, the `simple` integrator) once with every emissive
//! mesh sampled uniformly by area and once by spherical triangles, and
//! prints per strategy: the mean per-pixel variance V of the image (from
//! the scatter between passes, averaged over pixels and channels), the
//! render time T, the efficiency 1/(V·T) relative to area sampling, and the
//! global Z of the difference between the two images (both are unbiased,
//! so |Z| should stay below ~3). Times depend on the machine; run it on a
//! quiet one for the table.

use std::path::PathBuf;

use ember::accel::{self, AccelOptions};
use ember::film::FilmImage;
use ember::light::AreaSampling;
use ember::render::{LoopOptions, ProgressMode, render};
use ember::scene::{Warnings, build_scene, framing, load_desc};

fn render_with(path: &std::path::Path, spp: &str, sampling: AreaSampling) -> (FilmImage, f64) {
    let mut desc = load_desc(path).expect("scene");
    for s in &mut desc.shapes {
        if let Some(e) = &mut s.emission {
            e.sampling = sampling;
        }
    }
    let mut settings = desc.settings.clone();
    for (k, v) in [
        ("spp", spp),
        ("pass_spp", "4"),
        ("sampler", "independent"),
        ("integrator", "simple"),
        ("seed", "7"),
    ] {
        settings.set(k, v).expect("setting");
    }
    let mut warnings = Warnings::new();
    let mut scene = build_scene(desc, settings, &mut warnings).expect("build");
    let accel = accel::build(scene.geometry.clone(), &AccelOptions::default()).expect("accel");
    framing::complete_defaults(&mut scene, accel.as_ref(), &mut warnings);
    let integrator = ember::integrator::build(&scene.settings).expect("integrator");
    let options = LoopOptions {
        progress: ProgressMode::Quiet,
        cancel: None,
    };
    let (film, stats) =
        render(&scene, accel.as_ref(), integrator.as_ref(), &options).expect("render");
    (film.image(), stats.wall.as_secs_f64())
}

fn mean_variance(img: &FilmImage) -> f64 {
    let v = img.variance.as_ref().expect("passes give a variance");
    let sum: f64 = v.iter().map(|c| f64::from(c.r + c.g + c.b) / 3.0).sum();
    sum / v.len() as f64
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let path = args.get(1).map_or_else(
        || PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell.toml"),
        PathBuf::from,
    );
    let spp = args.get(2).map_or("64", String::as_str);
    // Warm up caches and threads once.
    render_with(&path, "4", AreaSampling::Area);
    let (a, ta) = render_with(&path, spp, AreaSampling::Area);
    let (s, ts) = render_with(&path, spp, AreaSampling::SphericalTriangle);
    let (va, vs) = (mean_variance(&a), mean_variance(&s));
    let z = {
        let (mut num, mut den) = (0.0f64, 0.0f64);
        let (vsa, vss) = (a.variance.as_ref().unwrap(), s.variance.as_ref().unwrap());
        for i in 0..a.rgb.len() {
            num += f64::from(s.rgb[i].g - a.rgb[i].g);
            den += f64::from(vsa[i].g + vss[i].g);
        }
        num / den.sqrt()
    };
    println!("scene {} at {spp} spp (simple integrator)", path.display());
    println!(
        "| sampling | mean pixel variance V | time T [s] | V ratio (area/this) | efficiency 1/(V·T) vs area |"
    );
    println!("| --- | --- | --- | --- | --- |");
    println!("| area | {va:.4e} | {ta:.3} | 1 | 1 |");
    println!(
        "| spherical | {vs:.4e} | {ts:.3} | {:.2} | {:.2} |",
        va / vs,
        (va * ta) / (vs * ts)
    );
    println!("Z of (spherical − area), green: {z:.2}");
}
