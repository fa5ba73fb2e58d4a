//! Regenerates the small images the bundled scenes and the docs use:
//!
//! ```text
//! cargo run --release --example make_scene_images
//! ```
//!
//! Every image is procedural (no external data), so this file is their
//! provenance; `scenes/lights/PROVENANCE.md` says the same.
//!
//! - `scenes/textures/checker.png`: 64 × 64 sRGB checker of 8 × 8 tiles of
//!   8 × 8 pixels (white and 50% grey);
//! - `scenes/lights/slide.png`: 32 × 24 projector slide, four coloured
//!   quadrants (top-left red, top-right green, bottom-left blue,
//!   bottom-right white) inside a dark frame, with a white arrow pointing up
//!   in the top half — orientation shows at a glance;
//! - `scenes/lights/goniometric.png`: 32 × 16 equirectangular intensity
//!   diagram (pole = local +y): a downward lobe 0.2 + 0.8 max(0, −cos θ)²
//!   modulated by four brighter azimuthal stripes;
//! - `scenes/lights/sky.exr`: 64 × 32 equirectangular HDR sky in Mitsuba's
//!   mapping (row 0 = +y): a blue gradient above the horizon, dark brown
//!   ground below, and a 2 × 2-texel sun of radiance 200 at 35° elevation
//!   — a hot spot importance sampling must find.

use std::f32::consts::PI;
use std::path::Path;

fn srgb8(linear: f32) -> u8 {
    let c = linear.clamp(0.0, 1.0);
    let s = if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0).round() as u8
}

fn save_png(path: &Path, w: u32, h: u32, f: impl Fn(u32, u32) -> [f32; 3]) {
    let img = image::RgbImage::from_fn(w, h, |x, y| {
        let c = f(x, y);
        image::Rgb([srgb8(c[0]), srgb8(c[1]), srgb8(c[2])])
    });
    img.save(path).expect("write PNG");
    println!("wrote {}", path.display());
}

/// Unit direction of texel center (x, y) in Mitsuba's equirectangular
/// mapping: d = (sin φ sin θ, cos θ, −cos φ sin θ), φ = 2πu, θ = πv.
fn texel_direction(x: u32, y: u32, w: u32, h: u32) -> [f32; 3] {
    let phi = 2.0 * PI * (x as f32 + 0.5) / w as f32;
    let theta = PI * (y as f32 + 0.5) / h as f32;
    [
        phi.sin() * theta.sin(),
        theta.cos(),
        -phi.cos() * theta.sin(),
    ]
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    std::fs::create_dir_all(root.join("textures")).expect("mkdir");
    std::fs::create_dir_all(root.join("lights")).expect("mkdir");

    save_png(&root.join("textures/checker.png"), 64, 64, |x, y| {
        if (x / 8 + y / 8) % 2 == 0 {
            [1.0; 3]
        } else {
            [0.5; 3]
        }
    });

    save_png(&root.join("lights/slide.png"), 32, 24, |x, y| {
        if x < 2 || y < 2 || x >= 30 || y >= 22 {
            return [0.02; 3];
        }
        // Arrow: a shaft and a head pointing to the top edge.
        let cx = x as i32 - 16;
        let shaft = cx.abs() <= 1 && (6..=11).contains(&y);
        let head = (2..=6).contains(&y) && cx.unsigned_abs() <= (y - 2);
        if shaft || head {
            return [1.0; 3];
        }
        match (x < 16, y < 12) {
            (true, true) => [0.9, 0.1, 0.05],
            (false, true) => [0.1, 0.8, 0.1],
            (true, false) => [0.1, 0.2, 0.9],
            (false, false) => [0.8; 3],
        }
    });

    save_png(&root.join("lights/goniometric.png"), 32, 16, |x, y| {
        let d = texel_direction(x, y, 32, 16);
        let down = (-d[1]).max(0.0);
        let stripe = if (x / 4) % 2 == 0 { 1.0 } else { 0.6 };
        let i = (0.2 + 0.8 * down * down) * stripe;
        [i, i * 0.9, i * 0.75]
    });

    let (w, h) = (64usize, 32usize);
    let sun_u = 0.3f32;
    let sun_v = (90.0f32 - 35.0) / 180.0;
    let (sx, sy) = ((sun_u * w as f32) as usize, (sun_v * h as f32) as usize);
    let sky = move |x: usize, y: usize| -> (f32, f32, f32) {
        if (x == sx || x == sx + 1) && (y == sy || y == sy + 1) {
            return (200.0, 180.0, 150.0);
        }
        let d = texel_direction(x as u32, y as u32, w as u32, h as u32);
        if d[1] < 0.0 {
            return (0.12, 0.09, 0.06);
        }
        let t = d[1];
        (0.9 - 0.6 * t, 1.0 - 0.45 * t, 1.2 - 0.1 * t)
    };
    let path = root.join("lights/sky.exr");
    exr::prelude::write_rgb_file(&path, w, h, sky).expect("write EXR");
    println!("wrote {}", path.display());
}
