//! Every scene of `scenes/lights/` renders from its file with zero rejected
//! samples and a finite, non-zero image, and where a closed form exists
//! the floor matches it within 3σ of the render's own per-pixel variance
//! (global Z over the pixels where the closed form is exact), with the
//! light ×1.05 as a negative control that must fail:
//!
//! - point, spot, projection, goniometric: L = ρ/π · I(w) cos θ / r² · V,
//!   with I(w) the light's own intensity toward the receiver;
//! - directional: ρ/π · E cos θ · V;
//! - area (rectangle): Lambert's polygon formula;
//! - sphere: ρ/π · π L R² cos α / d²;
//! - constant: ρL · (1 − R² cos α / d²), the sky minus the sphere's cap.

mod render_support;

use glam::{Vec2, Vec3};

use ember::accel::Accel;
use ember::color::Rgb;
use ember::film::FilmImage;
use ember::geometry::spawn::{spawn_ray, spawn_ray_to_point};
use ember::light::Light;
use ember::render::{LoopOptions, ProgressMode, prepare_scene, render};
use ember::scene::{Scene, Warnings};
use render_support::crate_path;

const FLOOR_RHO: Rgb = Rgb::new(0.75, 0.7, 0.65);

fn render_scene(name: &str) -> (Scene, Box<dyn Accel>, FilmImage, u64) {
    let overrides: Vec<(String, String)> = [
        ("resolution", "64x48"),
        ("spp", "64"),
        ("pass_spp", "4"),
        ("sampler", "independent"),
        ("seed", "5"),
        ("accel", "bvh"),
        // The closed forms are direct light only; `path` (now the default)
        // adds the light the occluder and the floor reflect.
        ("integrator", "simple"),
    ]
    .iter()
    .map(|(k, v)| (k.to_string(), v.to_string()))
    .collect();
    let path = crate_path(&format!("scenes/lights/{name}.toml"));
    let mut warnings = Warnings::new();
    let (scene, accel) =
        prepare_scene(&path, &overrides, &mut warnings).unwrap_or_else(|e| panic!("{e}"));
    assert!(warnings.is_empty(), "{name}: {:?}", warnings.messages());
    let integrator = ember::integrator::build(&scene.settings).unwrap();
    let options = LoopOptions {
        progress: ProgressMode::Quiet,
        cancel: None,
    };
    let (film, stats) = render(&scene, accel.as_ref(), integrator.as_ref(), &options).unwrap();
    (scene, accel, film.image(), stats.rejected)
}

/// The closed form per pixel: the mean over 4 × 4 sub-pixel points of
/// `at(p)` where every one hits the floor (geometry 0) and `at` gives a
/// value; `None` (pixel not used) otherwise.
fn analytic(
    scene: &Scene,
    accel: &dyn Accel,
    img: &FilmImage,
    at: impl Fn(Vec3) -> Option<Rgb>,
) -> Vec<Option<Rgb>> {
    let mut out = Vec::with_capacity(img.rgb.len());
    for y in 0..img.height {
        for x in 0..img.width {
            let mut sum = Rgb::BLACK;
            let mut exact = true;
            for k in 0..16 {
                let raster = Vec2::new(
                    x as f32 + (k % 4) as f32 / 4.0 + 0.125,
                    y as f32 + (k / 4) as f32 / 4.0 + 0.125,
                );
                let ray = scene.camera.generate_ray(raster, Vec2::ZERO);
                let value = scene
                    .intersect(accel, &ray)
                    .filter(|it| it.hit.geom_id == 0)
                    .and_then(|it| at(it.hit.p));
                match value {
                    Some(v) => sum += v,
                    None => {
                        exact = false;
                        break;
                    }
                }
            }
            out.push(exact.then_some(sum / 16.0));
        }
    }
    out
}

/// Z = Σ(t − s·a) / √Σ var_t per channel over the pixels with a value.
fn z(img: &FilmImage, a: &[Option<Rgb>], s: f32) -> [f64; 3] {
    let var = img.variance.as_ref().expect("passes give a variance");
    let mut out = [0.0; 3];
    for (c, o) in out.iter_mut().enumerate() {
        let (mut num, mut den) = (0.0, 0.0);
        for (i, a) in a.iter().enumerate() {
            if let Some(a) = a {
                num += f64::from(img.rgb[i][c]) - f64::from(a[c] * s);
                den += f64::from(var[i][c]);
            }
        }
        *o = num / den.sqrt();
    }
    out
}

fn check_closed_form(name: &str, img: &FilmImage, a: &[Option<Rgb>], min_pixels: usize) {
    let used = a.iter().filter(|x| x.is_some()).count();
    let lit = a.iter().flatten().filter(|c| !c.is_black()).count();
    let zs = z(img, a, 1.0);
    let wrong = z(img, a, 1.05);
    eprintln!("{name}: {used} pixels ({lit} lit), Z = {zs:.2?}, light ×1.05: {wrong:.2?}");
    assert!(
        used >= min_pixels && lit >= min_pixels / 2,
        "{name}: {used} pixels, {lit} lit"
    );
    assert!(zs.iter().all(|z| z.abs() < 3.0), "{name}: Z = {zs:?}");
    assert!(
        wrong.iter().all(|z| z.abs() > 3.0),
        "{name}: negative control passed: {wrong:?}"
    );
}

/// Floor radiance from a point-like light, with visibility; pixels on a
/// texel edge of an image light are dropped (`piecewise`: the 4 × 4 rule
/// is exact only for smooth intensities).
fn point_like(name: &str, piecewise: bool) {
    let (scene, accel, img, rejected) = render_scene(name);
    assert_eq!(rejected, 0);
    let light = &scene.lights.lights()[0];
    let position = match light {
        Light::Point(l) => l.position(),
        Light::Spot(l) => l.position(),
        Light::Projection(l) => l.position(),
        Light::Goniometric(l) => l.position(),
        other => panic!("{name}: {}", other.type_name()),
    };
    let intensity_at = |p: Vec3| light.intensity((p - position).normalize());
    let raw = analytic(&scene, accel.as_ref(), &img, |p| {
        let to = position - p;
        let r2 = to.length_squared();
        let wi = to / r2.sqrt();
        let blocked = accel.occluded(&spawn_ray_to_point(p, Vec3::splat(1e-4), Vec3::Y, position));
        let e = if blocked {
            Rgb::BLACK
        } else {
            intensity_at(p) * (wi.y / r2)
        };
        Some(FLOOR_RHO * e * std::f32::consts::FRAC_1_PI)
    });
    // Drop pixels whose footprint straddles a shadow edge or a texel edge.
    let mut a = raw;
    for y in 0..img.height {
        for x in 0..img.width {
            let i = y * img.width + x;
            if a[i].is_none() {
                continue;
            }
            let mut values = Vec::new();
            for k in 0..16 {
                let raster = Vec2::new(
                    x as f32 + (k % 4) as f32 / 4.0 + 0.125,
                    y as f32 + (k / 4) as f32 / 4.0 + 0.125,
                );
                let ray = scene.camera.generate_ray(raster, Vec2::ZERO);
                let it = scene.intersect(accel.as_ref(), &ray).unwrap();
                let p = it.hit.p;
                let visible =
                    !accel.occluded(&spawn_ray_to_point(p, Vec3::splat(1e-4), Vec3::Y, position));
                values.push((visible, intensity_at(p)));
            }
            let mixed = values.iter().any(|v| v.0 != values[0].0);
            let edge = piecewise && values.iter().any(|v| v.1 != values[0].1);
            if mixed || edge {
                a[i] = None;
            }
        }
    }
    check_closed_form(name, &img, &a, 400);
}

#[test]
fn point_light_floor_matches_the_inverse_square_law() {
    point_like("point", false);
}

#[test]
fn spot_light_floor_matches_its_falloff() {
    point_like("spot", false);
}

#[test]
fn projection_light_floor_matches_the_projected_texels() {
    point_like("projection", true);
}

#[test]
fn goniometric_light_floor_matches_its_diagram() {
    point_like("goniometric", true);
}

#[test]
fn directional_light_floor_matches_e_cos_theta() {
    let (scene, accel, img, rejected) = render_scene("directional");
    assert_eq!(rejected, 0);
    let Light::Directional(l) = &scene.lights.lights()[0] else {
        panic!("not directional")
    };
    let wi = -l.direction();
    let e = Rgb::new(2.6, 2.5, 2.3) * wi.y;
    let visible = |p: Vec3| !accel.occluded(&spawn_ray(p, Vec3::splat(1e-4), Vec3::Y, wi));
    let mut a = analytic(&scene, accel.as_ref(), &img, |p| {
        Some(FLOOR_RHO * e * (f32::from(u8::from(visible(p))) / std::f32::consts::PI))
    });
    // Shadow-edge pixels (some sub-pixel points lit, some not) are dropped.
    let full = FLOOR_RHO.g * e.g / std::f32::consts::PI;
    for v in a.iter_mut() {
        if v.is_some_and(|c| c.g > 1e-6 * full && c.g < (1.0 - 1e-6) * full) {
            *v = None;
        }
    }
    check_closed_form("directional", &img, &a, 400);
}

#[test]
fn sphere_light_floor_matches_the_cap_formula() {
    let (scene, accel, img, rejected) = render_scene("sphere");
    assert_eq!(rejected, 0);
    let (c, r, l) = (Vec3::new(-0.3, 0.9, 0.1), 0.3f32, Rgb::new(6.0, 5.0, 4.0));
    let a = analytic(&scene, accel.as_ref(), &img, |p| {
        let to = c - p;
        let d2 = to.length_squared();
        Some(FLOOR_RHO * l * (r * r * (to.y / d2.sqrt()) / d2))
    });
    check_closed_form("sphere", &img, &a, 1000);
}

#[test]
fn constant_environment_floor_is_the_sky_minus_the_spheres_cap() {
    let (scene, accel, img, rejected) = render_scene("constant");
    assert_eq!(rejected, 0);
    let (c, r, l) = (Vec3::new(0.0, 0.6, 0.0), 0.6f32, Rgb::new(0.9, 0.95, 1.0));
    let a = analytic(&scene, accel.as_ref(), &img, |p| {
        let to = c - p;
        let d2 = to.length_squared();
        Some(FLOOR_RHO * l * (1.0 - r * r * (to.y / d2.sqrt()) / d2))
    });
    check_closed_form("constant", &img, &a, 1000);
}

/// Irradiance at `p` (normal +y) from a one-sided polygon of radiance `l`
/// with normal `n_l`, by Lambert's formula E = L/2 Σ Θᵢ (n·ĝᵢ), ĝᵢ the
/// unit normal of the plane through p and edge i (Baum et al. 1989).
fn polygon_irradiance(p: Vec3, corners: &[Vec3], n_l: Vec3, l: Rgb) -> Rgb {
    if (p - corners[0]).dot(n_l) <= 0.0 {
        return Rgb::BLACK;
    }
    let mut sum = 0.0f64;
    for i in 0..corners.len() {
        let a = (corners[i] - p).as_dvec3().normalize();
        let b = (corners[(i + 1) % corners.len()] - p)
            .as_dvec3()
            .normalize();
        let theta = a.dot(b).clamp(-1.0, 1.0).acos();
        sum += theta * a.cross(b).normalize().y;
    }
    l * (0.5 * sum.abs()) as f32
}

#[test]
fn area_light_floor_matches_lamberts_polygon_formula() {
    let (scene, accel, img, rejected) = render_scene("area");
    assert_eq!(rejected, 0);
    let t = scene.desc.shapes[1].transform;
    let corners: Vec<Vec3> = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
        .iter()
        .map(|&(x, y)| t.point(Vec3::new(x, y, 0.0)))
        .collect();
    let n_l = t.normal(Vec3::Z).normalize();
    let l = Rgb::new(6.0, 5.5, 5.0);
    let a = analytic(&scene, accel.as_ref(), &img, |p| {
        Some(FLOOR_RHO * polygon_irradiance(p, &corners, n_l, l) * std::f32::consts::FRAC_1_PI)
    });
    check_closed_form("area", &img, &a, 1000);
}

#[test]
fn every_light_scene_renders_finite_and_non_zero() {
    let mut found = 0;
    for entry in std::fs::read_dir(crate_path("scenes/lights")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        found += 1;
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        let (_, _, img, rejected) = render_scene(&name);
        assert_eq!(rejected, 0, "{name}");
        let mean: f64 =
            img.rgb.iter().map(|c| f64::from(c.average())).sum::<f64>() / img.rgb.len() as f64;
        assert!(
            img.rgb.iter().all(|c| c.is_finite()) && mean > 1e-3,
            "{name}: mean {mean}"
        );
    }
    assert!(found >= 9, "scenes/lights has {found} scenes");
}
