//! Scale and translation invariance: robust ray spawning (offsets bounded
//! by each hit's floating-point error) must work at any scene scale and
//! far from the origin.
//!
//! - The bundled Cornell box (`scenes/cornell.toml`) with every shape and
//!   the camera scaled by 10⁻⁴ and by 10⁵ renders the same image-mean
//!   radiance per channel as at scale 1 within 3σ. Its only light is an
//!   area light, whose radiance does not change with scale (a point
//!   light's intensity would scale with s²).
//! - A diffuse plane lit by a sphere light, with the camera and the light,
//!   translated by (10⁵, 10⁵, 10⁵) renders the same mean as untranslated
//!   within 3σ: no shadow acne (self-shadowed shading points would darken
//!   it by far more than its noise), and every pixel is lit. All its
//!   coordinates are multiples of 2⁻⁷, the f32 spacing at 10⁵, so the
//!   translated scene is exactly the same geometry; what differs is the
//!   precision of every hit point (2⁻⁷ instead of ~10⁻⁷).
//!
//! σ of an image mean is √(Σ var_pixel)/N (pixels are independent under
//! the box filter, passes under the independent sampler). Both renders of
//! a comparison use the same seed: the scene is the same up to rounding,
//! so they trace the same paths and their means differ far less than σ
//! (measured: by < 10⁻⁵ relative) unless something depends on scale or
//! position — acne, leaks or an absolute epsilon shift the mean
//! systematically. With different seeds it is a plain 3σ test (measured
//! before the switch to `path`: |z| ≤ 2.7 at 16–256 spp). Each comparison has a
//! power check: the same mean with the light ×1.05 is rejected.

mod render_support;

use std::path::{Path, PathBuf};

use ember::film::FilmImage;
use render_support::{render_file, scaled_cornell, scratch};

/// The integrator of every render here.
const INTEGRATOR: &str = "path";
/// Samples per pixel of the Cornell box renders (128², the mean to ≈ 0.3%).
const CORNELL_SPP: u32 = 32;
/// Samples per pixel of the plane renders (96², the mean to ≈ 0.03%).
const PLANE_SPP: u32 = 16;

/// Image mean per channel and the variance of that mean.
fn mean_and_variance(image: &FilmImage) -> ([f64; 3], [f64; 3]) {
    let var = image.variance.as_ref().expect("several passes");
    let n = image.rgb.len() as f64;
    let mut mean = [0.0; 3];
    let mut var_mean = [0.0; 3];
    for c in 0..3 {
        mean[c] = image.rgb.iter().map(|p| f64::from(p[c])).sum::<f64>() / n;
        var_mean[c] = var.iter().map(|p| f64::from(p[c])).sum::<f64>() / (n * n);
    }
    (mean, var_mean)
}

/// Per-channel z of the difference of two image means, `a` scaled by
/// `scale`.
fn z_of_means(a: &FilmImage, b: &FilmImage, scale: f64) -> [f64; 3] {
    let ((ma, va), (mb, vb)) = (mean_and_variance(a), mean_and_variance(b));
    std::array::from_fn(|c| (ma[c] * scale - mb[c]) / (va[c] * scale * scale + vb[c]).sqrt())
}

/// Renders `path` with the test settings, `spp` (passes of 1 spp) and
/// `seed`.
fn render(path: &Path, spp: u32, seed: u64, resolution: &str) -> FilmImage {
    let (spp, seed) = (spp.to_string(), seed.to_string());
    let overrides = [
        ("integrator", INTEGRATOR),
        ("spp", spp.as_str()),
        ("pass_spp", "1"),
        ("sampler", "independent"),
        ("seed", seed.as_str()),
        ("resolution", resolution),
        ("accel", "bvh"),
    ];
    let (_, film, stats) = render_file(path, &overrides, None);
    assert_eq!(stats.rejected, 0, "{}: rejected samples", path.display());
    film.image()
}

/// Renders the generated scene `path` (see [`render`]) and deletes it.
fn render_generated(path: PathBuf, spp: u32, seed: u64, resolution: &str) -> FilmImage {
    let image = render(&path, spp, seed, resolution);
    std::fs::remove_file(&path).unwrap();
    image
}

#[test]
fn cornell_box_scaled_by_1e_minus_4_and_1e5_renders_the_same_mean() {
    let resolution = "128x128";
    let unit = render_generated(scaled_cornell(1.0), CORNELL_SPP, 1, resolution);
    let (m1, v1) = mean_and_variance(&unit);
    eprintln!("scale 1: mean {m1:.5?} ± {:.5?}", v1.map(f64::sqrt));
    for s in [1e-4, 1e5] {
        let image = render_generated(scaled_cornell(s), CORNELL_SPP, 1, resolution);
        let (m, v) = mean_and_variance(&image);
        let z = z_of_means(&image, &unit, 1.0);
        let z_brighter = z_of_means(&image, &unit, 1.05);
        eprintln!(
            "scale {s:e}: mean {m:.5?} ± {:.5?}, ratio to scale 1 {:.7?}, z {z:.2?}, \
             light ×1.05: z {z_brighter:.1?}",
            v.map(f64::sqrt),
            std::array::from_fn::<f64, 3, _>(|c| m[c] / m1[c])
        );
        assert!(z.iter().all(|z| z.abs() < 3.0), "scale {s:e}: z {z:?}");
        assert!(
            z_brighter.iter().all(|z| z.abs() > 3.0),
            "scale {s:e}: the power check passed a 5% brighter light: {z_brighter:?}"
        );
    }
}

/// A diffuse plane (128 × 128, normal +y) lit by a large, distant sphere
/// light behind the camera, everything translated by `(t, t, t)`. The
/// light is far (≈ 50 units) so the irradiance hardly changes over the
/// f32 position error at 10⁵ (2⁻⁷ per coordinate): a light at distance ≈ 4
/// showed a real +6·10⁻⁴ relative difference at 256 spp from that error
/// alone, which no offset rule can remove.
fn plane_scene(t: f64) -> PathBuf {
    let p = |x: f64, y: f64, z: f64| format!("[{}, {}, {}]", x + t, y + t, z + t);
    let text = format!(
        r#"
[render]
max_depth = 8

[camera]
origin = {origin}
target = {target}
up = [0, 1, 0]
fov = 50
fov_axis = "y"

[materials.plane]
reflectance = [0.8, 0.6, 0.4]

[[shape]]
type = "rectangle"
material = "plane"
transform = {{ matrix = [64, 0, 0, {t}, 0, 0, 1, {t}, 0, -64, 0, {t}, 0, 0, 0, 1] }}

[[shape]]
type = "sphere"
center = {light}
radius = 8
emission = [50, 40, 30]
"#,
        origin = p(0.0, 2.0, 3.0),
        target = p(0.0, 0.0, 0.0),
        light = p(4.0, 32.0, 40.0),
    );
    let path = scratch(&format!("plane-at-{t:e}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn plane_translated_to_1e5_shows_no_acne() {
    let resolution = "96x96";
    let here = render_generated(plane_scene(0.0), PLANE_SPP, 1, resolution);
    let far = render_generated(plane_scene(1e5), PLANE_SPP, 1, resolution);
    let (m0, v0) = mean_and_variance(&here);
    let (m, v) = mean_and_variance(&far);
    let z = z_of_means(&far, &here, 1.0);
    let z_brighter = z_of_means(&far, &here, 1.05);
    let dark = far.rgb.iter().filter(|c| c.average() <= 0.0).count();
    eprintln!(
        "plane at 0: mean {m0:.5?} ± {:.5?}; at 1e5: mean {m:.5?} ± {:.5?}, z {z:.2?}, \
         light ×1.05: z {z_brighter:.1?}; {dark} black pixels at 1e5",
        v0.map(f64::sqrt),
        v.map(f64::sqrt)
    );
    assert_eq!(dark, 0, "black pixels on the translated plane");
    assert!(here.rgb.iter().all(|c| c.average() > 0.0));
    assert!(z.iter().all(|z| z.abs() < 3.0), "z {z:?}");
    assert!(
        z_brighter.iter().all(|z| z.abs() > 3.0),
        "the power check passed a 5% brighter light: {z_brighter:?}"
    );
}
