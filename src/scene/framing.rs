//! Defaults for scenes that do not say: a camera that frames the bounds,
//! and lights when there are none.
//!
//! `ember render model.obj` has no camera and often no lights. The camera
//! looks at the center of the bounds from the front-right-above direction
//! `(1, 1, 2.5)` (y up), far enough that the bounding sphere fits the
//! 40° vertical field of view. A scene with no light at all gets a constant
//! white environment (radiance 1). When the camera turns out to sit inside
//! closed geometry (95% of 64 probe rays from the bounds' center hit a
//! surface, mostly on the side facing the center, as in the conference
//! room — a closed solid like the bunny is seen from its back faces and
//! keeps the outside camera), it moves to that center, looks
//! along the longer horizontal axis with a 60° field of view, and a point
//! light is put at the camera — each choice said on stderr.

use glam::Vec3;

use super::camera::{Camera, CameraParams, FovAxis};
use super::error::Warnings;
use super::runtime::Scene;
use crate::accel::{Accel, PreparedGeometry, PreparedShape};
use crate::color::Rgb;
use crate::geometry::{Aabb, Ray};
use crate::light::{ConstantEnvLight, PointLight, PointLightParams};
use crate::sampling::sample_uniform_sphere;

/// Bounds of every kept primitive.
pub fn bounds(g: &PreparedGeometry) -> Aabb {
    let mut b = Aabb::EMPTY;
    for shape in &g.shapes {
        match shape {
            PreparedShape::Mesh(m) => {
                for i in 0..m.len() {
                    for v in m.vertices(i) {
                        b = b.grow(v);
                    }
                }
            }
            PreparedShape::Spheres(s) => {
                for i in 0..s.spheres.len() {
                    let s = s.sphere(i);
                    b = b
                        .grow(s.center - Vec3::splat(s.radius))
                        .grow(s.center + Vec3::splat(s.radius));
                }
            }
        }
    }
    b
}

fn bounding_sphere(b: &Aabb) -> (Vec3, f32) {
    if b.is_empty() {
        return (Vec3::ZERO, 1.0);
    }
    let r = 0.5 * b.extent().length();
    (b.center(), if r > 0.0 { r } else { 1.0 })
}

/// A camera outside the bounds that frames them.
pub fn outside_camera(b: &Aabb, width: u32, height: u32) -> Camera {
    let (center, radius) = bounding_sphere(b);
    let fov_deg: f32 = 40.0;
    let half =
        (fov_deg.to_radians() * 0.5).min(fov_deg.to_radians() * 0.5 * width as f32 / height as f32);
    let distance = radius / half.sin() * 1.05;
    let dir = Vec3::new(1.0, 1.0, 2.5).normalize();
    let params = CameraParams {
        origin: center + distance * dir,
        target: center,
        up: Vec3::Y,
        fov_deg,
        fov_axis: FovAxis::Smaller,
        aperture_radius: 0.0,
        focus_distance: distance,
        near_clip: 0.0,
        far_clip: f32::INFINITY,
    };
    Camera::new(params, width, height).unwrap_or_else(|| unreachable_camera(width, height))
}

fn unreachable_camera(width: u32, height: u32) -> Camera {
    let params = CameraParams {
        origin: Vec3::new(0.0, 0.0, 5.0),
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_deg: 40.0,
        fov_axis: FovAxis::Y,
        aperture_radius: 0.0,
        focus_distance: 5.0,
        near_clip: 0.0,
        far_clip: f32::INFINITY,
    };
    Camera::new(params, width.max(1), height.max(1)).expect("a fixed valid camera")
}

/// What probe rays from a point see.
struct Enclosure {
    /// Fraction of rays that hit something.
    hit: f32,
    /// Fraction of the hits on the front side of a face (`ng · d < 0`).
    front: f32,
    /// Mean hit distance.
    distance: f32,
}

/// Casts `n` probe rays from `p` (a fixed spherical Fibonacci set).
fn enclosure(accel: &dyn Accel, p: Vec3, n: u32) -> Enclosure {
    let (mut hits, mut front) = (0, 0);
    let mut distance = 0.0;
    for i in 0..n {
        let u = glam::Vec2::new((i as f32 + 0.5) / n as f32, (i as f32 * 0.618_034).fract());
        let ray = Ray::new(p, sample_uniform_sphere(u));
        if let Some(h) = accel.intersect(&ray) {
            hits += 1;
            distance += h.t;
            if h.ng.dot(ray.d) < 0.0 {
                front += 1;
            }
        }
    }
    Enclosure {
        hit: hits as f32 / n as f32,
        front: if hits > 0 {
            front as f32 / hits as f32
        } else {
            0.0
        },
        distance: if hits > 0 {
            distance / hits as f32
        } else {
            0.0
        },
    }
}

/// Completes a scene that left things out: with an automatic camera,
/// checks whether the model encloses its center (then moves the camera
/// inside and adds a point light there); with no light at all, adds a
/// constant white environment. Says what it chose in `warnings`.
pub fn complete_defaults(scene: &mut Scene, accel: &dyn Accel, warnings: &mut Warnings) {
    let (width, height) = scene.settings.resolution;
    let no_lights = scene.lights.is_empty();
    if scene.auto_camera && !scene.bounds.is_empty() {
        let center = scene.bounds.center();
        let probe = enclosure(accel, center, 64);
        let (fraction, mean_distance) = (probe.hit, probe.distance);
        // Enclosed, and by surfaces facing the center: a room seen from
        // inside, not the inside of a closed solid (whose faces point away).
        if fraction >= 0.95 && probe.front >= 0.5 {
            let e = scene.bounds.extent();
            let look = if e.x >= e.z { Vec3::X } else { Vec3::NEG_Z };
            let params = CameraParams {
                origin: center,
                target: center + look,
                up: Vec3::Y,
                fov_deg: 60.0,
                fov_axis: FovAxis::Larger,
                aperture_radius: 0.0,
                focus_distance: 1.0,
                near_clip: 0.0,
                far_clip: f32::INFINITY,
            };
            if let Some(c) = Camera::new(params, width, height) {
                scene.camera = c;
                warnings.push(format!(
                    "the model encloses its center ({:.0}% of probe rays hit): camera placed inside at {center}",
                    fraction * 100.0
                ));
            }
            if no_lights {
                // Radiance ≈ ρ/π · I/d² ≈ 0.5 at the mean probe distance d
                // for ρ ≈ 0.5.
                let intensity = Rgb::gray(std::f32::consts::PI * mean_distance * mean_distance);
                let light = PointLight::new(PointLightParams {
                    position: center,
                    intensity,
                });
                if let Some(e) = light.ok().and_then(|l| scene.add_light(l.into()).err()) {
                    warnings.push(format!("could not add a default light: {e}"));
                    return;
                }
                warnings.push(format!(
                    "no lights in the scene and the camera is inside closed geometry: added a point light of intensity {:.3} W/sr at the camera",
                    intensity.r
                ));
                return;
            }
        }
    }
    if no_lights {
        let added = ConstantEnvLight::new(Rgb::WHITE)
            .map_err(|e| e.to_string())
            .and_then(|l| scene.add_light(l.into()).map_err(|e| e.to_string()));
        warnings.push(match added {
            Ok(()) => {
                "no lights in the scene: added a constant white environment (radiance 1)".into()
            }
            Err(e) => format!("could not add a default environment: {e}"),
        });
    }
}
