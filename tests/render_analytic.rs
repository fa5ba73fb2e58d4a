//! Renders of analytic scenes match their closed forms within the
//! renderer's own per-pixel variance estimate, with negative controls; a
//! splatting integrator plugged into the same interface agrees with the
//! camera-path render; the Cornell box renders with zero rejected samples.

mod render_support;

use std::path::PathBuf;

use glam::{Vec2, Vec3};

use ember::color::Rgb;
use ember::film::FilmImage;
use ember::geometry::Ray;
use ember::integrator::{Integrator, LiSample, TraceContext};
use ember::scene::Scene;
use render_support::{crate_path, render_file};

fn write_scene(name: &str, text: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ember-render-analytic-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    // A file of its own per call: tests run in parallel and some write the
    // same name, and a reader between another writer's truncate and write
    // would load an empty scene (which renders the default sky).
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let p = d.join(format!("{n}-{name}"));
    std::fs::write(&p, text).unwrap();
    p
}

fn render_with(
    path: &std::path::Path,
    integrator: Option<&dyn Integrator>,
) -> (Scene, FilmImage, u64) {
    let (scene, film, stats) = render_file(path, &[], integrator);
    (scene, film.image(), stats.rejected)
}

/// Global bias statistic Z = Σ(t − a) / √Σ var_t over `pixels`, per channel.
fn z(img: &FilmImage, analytic: &[Option<Rgb>], scale: f32) -> [f64; 3] {
    let var = img.variance.as_ref().unwrap();
    let mut out = [0.0; 3];
    for (c, o) in out.iter_mut().enumerate() {
        let (mut num, mut den) = (0.0, 0.0);
        for (i, a) in analytic.iter().enumerate() {
            if let Some(a) = a {
                num += f64::from(img.rgb[i][c]) - f64::from(a[c] * scale);
                den += f64::from(var[i][c]);
            }
        }
        *o = num / den.sqrt();
    }
    out
}

const SPHERE_LIGHT: &str = r#"
[render]
resolution = [48, 48]
spp = 64
pass_spp = 4
sampler = "independent"
seed = 3

[camera]
origin = [0, 4, 0.001]
target = [0, 0, 0]
fov = 40

[materials.plane]
reflectance = [0.8, 0.6, 0.4]

[[shape]]
type = "rectangle"
material = "plane"
transform = { scale = 3, rotate = { axis = [1, 0, 0], degrees = -90 } }

[[shape]]
type = "sphere"
center = [0.4, 1.2, -0.3]
radius = 0.25
emission = [5, 4, 3]
"#;

/// A diffuse plane under a sphere light: E = π L R² cos α / d² (the sphere
/// is above every receiver's horizon), L_plane = ρ/π · E, averaged over
/// each pixel's footprint with 4×4 sub-pixel rays.
#[test]
fn plane_under_a_sphere_light_matches_the_closed_form_within_3_sigma() {
    let path = write_scene("sphere_light.toml", SPHERE_LIGHT);
    let (scene, img, rejected) = render_with(&path, None);
    assert_eq!(rejected, 0);
    let (center, radius, l) = (Vec3::new(0.4, 1.2, -0.3), 0.25f32, Rgb::new(5.0, 4.0, 3.0));
    let rho = Rgb::new(0.8, 0.6, 0.4);
    let hits_sphere = |r: &Ray| {
        ember::geometry::sphere_roots(r.o, r.d, center, radius).is_some_and(|(_, t1)| t1 > 0.0)
    };
    let mut analytic = Vec::new();
    for y in 0..48 {
        for x in 0..48 {
            let mut sum = Rgb::BLACK;
            let mut exact = true;
            for k in 0..16 {
                let raster = Vec2::new(
                    x as f32 + (k % 4) as f32 / 4.0 + 0.125,
                    y as f32 + (k / 4) as f32 / 4.0 + 0.125,
                );
                let ray = scene.camera.generate_ray(raster, Vec2::ZERO);
                let t = -ray.o.y / ray.d.y;
                let p = ray.at(t);
                if hits_sphere(&ray) || t.is_nan() || t <= 0.0 || p.x.abs() > 3.0 || p.z.abs() > 3.0
                {
                    exact = false;
                    break;
                }
                let to = center - p;
                let d2 = to.length_squared();
                let cos = to.y / d2.sqrt();
                sum += rho * (l * (radius * radius * cos / d2));
            }
            analytic.push(exact.then_some(sum / 16.0));
        }
    }
    let used = analytic.iter().filter(|a| a.is_some()).count();
    assert!(used > 1500, "{used} analytic pixels");
    let zs = z(&img, &analytic, 1.0);
    let wrong = z(&img, &analytic, 1.05);
    // Per-pixel z: the variance estimate predicts the error's spread.
    let var = img.variance.as_ref().unwrap();
    let mut beyond = 0;
    for (i, a) in analytic.iter().enumerate() {
        if let Some(a) = a {
            let zp = (img.rgb[i].g - a.g) / var[i].g.sqrt();
            if zp.abs() > 3.0 {
                beyond += 1;
            }
        }
    }
    let (mut st, mut sa) = (0.0f64, 0.0f64);
    for (i, a) in analytic.iter().enumerate() {
        if let Some(a) = a {
            st += f64::from(img.rgb[i].g);
            sa += f64::from(a.g);
        }
    }
    eprintln!("mean ratio render/analytic (green) = {}", st / sa);
    eprintln!(
        "sphere light: Z = {zs:.2?}, light x1.05: {wrong:.2?}, |z| > 3 in {beyond} of {used} pixels"
    );
    assert!(zs.iter().all(|z| z.abs() < 3.0), "Z = {zs:?}");
    assert!(
        wrong.iter().all(|z| z.abs() > 3.0),
        "negative control passed: {wrong:?}"
    );
    // 16 passes: z follows a t distribution with 15 dof, P(|t| > 3) ≈ 0.9%.
    assert!(beyond < used / 30, "{beyond} of {used} pixels beyond 3σ");
}

/// A toy light tracer: each camera sample picks a point on the (only,
/// emissive) area light and splats its emitted radiance onto the film
/// through [`ember::scene::Camera::sample_wi`] (one light path of one
/// vertex per sample). It exists to prove the splatting path of the
/// integrator interface: importance, pdf and splat scale together.
struct SplatEmitters {
    scale: f32,
}

impl Integrator for SplatEmitters {
    fn name(&self) -> &'static str {
        "splat-test"
    }

    fn li(&self, _ray: &Ray, cx: &mut TraceContext<'_>) -> LiSample {
        let u_point = cx.sampler.next_2d();
        let u_dir = cx.sampler.next_2d();
        let u_lens = cx.sampler.next_2d();
        let Some(light) = cx.scene.lights.lights().first() else {
            return LiSample::default();
        };
        // A point on the emitter by area (S_r's position; its direction is
        // not used).
        let Some(s) = light.sample_le(u_point, u_dir) else {
            return LiSample::default();
        };
        let (p, n) = (s.ray.o, s.n.unwrap_or(Vec3::Z));
        let Some(c) = cx.scene.camera.sample_wi(p, u_lens) else {
            return LiSample::default();
        };
        let cos_y = c.wi.dot(n);
        let le = light.l_emit(p, n, (0.0, 0.0), c.wi);
        if cos_y <= 0.0 {
            return LiSample::default();
        }
        let ray = ember::geometry::spawn::spawn_ray_to_point(p, Vec3::splat(1e-6), n, c.p_lens);
        if !cx.occluded(&ray) {
            cx.splat(
                c.raster,
                le * (self.scale * c.we * cos_y / (s.pdf_pos * c.pdf)),
            );
        }
        LiSample::default()
    }

    fn light_paths_per_sample(&self) -> u32 {
        1
    }
}

const EMITTER: &str = r#"
[render]
resolution = [32, 24]
spp = 64
pass_spp = 4
sampler = "independent"

[camera]
origin = [0, 0, 3]
target = [0, 0, 0]
fov = 40
aperture_radius = 0.05
focus_distance = 3

[[shape]]
type = "rectangle"
emission = [2, 1, 0.5]
transform = { scale = [0.6, 0.4, 1], rotate = { axis = [0, 0, 1], degrees = 20 } }
"#;

#[test]
fn a_splatting_integrator_agrees_with_camera_rays() {
    let path = write_scene("emitter.toml", EMITTER);
    let (_, camera_img, _) = render_with(&path, None);
    let (_, splat_img, rejected) = render_with(&path, Some(&SplatEmitters { scale: 1.0 }));
    let (_, wrong_img, _) = render_with(&path, Some(&SplatEmitters { scale: 1.05 }));
    assert_eq!(rejected, 0);
    // Compare the image totals, each with its own variance estimate.
    let total = |img: &FilmImage, c: usize| -> (f64, f64) {
        let v = img.variance.as_ref().unwrap();
        (
            img.rgb.iter().map(|p| f64::from(p[c])).sum(),
            v.iter().map(|p| f64::from(p[c])).sum(),
        )
    };
    for c in 0..3 {
        let (a, va) = total(&camera_img, c);
        let (b, vb) = total(&splat_img, c);
        let (w, vw) = total(&wrong_img, c);
        let zc = (b - a) / (va + vb).sqrt();
        let zw = (w - a) / (va + vw).sqrt();
        eprintln!("channel {c}: camera {a:.3}, splat {b:.3}, Z {zc:.2}; x1.05 Z {zw:.2}");
        assert!(zc.abs() < 3.0, "channel {c}: Z = {zc}");
        assert!(
            zw.abs() > 3.0,
            "channel {c}: negative control passed, Z = {zw}"
        );
    }
}

#[test]
fn cornell_box_at_low_spp_has_no_rejected_samples() {
    let overrides = [("spp", "4"), ("resolution", "64x64")];
    let (_, film, stats) = render_file(&crate_path("scenes/cornell.toml"), &overrides, None);
    assert_eq!(stats.rejected, 0);
    assert_eq!(film.rejected(), 0);
    assert!(stats.rays.camera == 64 * 64 * 4 && stats.rays.shadow > 0);
    assert!(film.image().rgb.iter().all(|c| c.is_finite()));
}
