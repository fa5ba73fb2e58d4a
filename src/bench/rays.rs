//! The three ray sets `ember bench` traces, generated deterministically
//! from the scene alone (no clock, no thread count), so every backend and
//! every run sees bit-identical rays:
//!
//! - **primary**: a pinhole camera framed automatically on the scene's
//!   bounds, in 32×32-pixel tiles with Morton order inside a tile (so
//!   neighbouring rays are consecutive, as a tiled renderer issues them);
//! - **bounce**: one cosine-distributed direction (Malley's method, PBRT 3e
//!   §13.6.3) from every primary hit, spawned robustly off the surface on
//!   the side the camera sees — incoherent rays;
//! - **shadow**: from every primary hit to a uniformly chosen point of a
//!   small quad light near the top of the scene — coherent occlusion rays.
//!
//! The bounce and shadow sets are made from the built-in BVH's primary hits
//! and [`surface_hit`], which is pure Rust and available in every build.

use glam::{Vec2, Vec3};
use rayon::prelude::*;

use crate::accel::{Accel, surface_hit};
use crate::geometry::{Aabb, Frame, Ray};
use crate::sampler::hash::{hash2, unit_f32};
use crate::sampling::{sample_cosine_hemisphere, sample_uniform_sphere};

/// Side of a square pixel tile in the primary ray order.
pub const TILE: usize = 32;

/// Where the camera goes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Placement {
    /// Inside when the scene encloses the interior viewpoint (see
    /// [`choose_placement`]), outside otherwise.
    #[default]
    Auto,
    /// Inside the bounds, looking along the longest horizontal axis (for
    /// rooms: Sponza's atrium, the conference room).
    Inside,
    /// Outside, framing the bounding sphere (for objects: the bunny).
    Outside,
}

impl std::str::FromStr for Placement {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "auto" => Ok(Placement::Auto),
            "inside" => Ok(Placement::Inside),
            "outside" => Ok(Placement::Outside),
            _ => Err(format!(
                "unknown camera placement '{s}' (expected auto, inside or outside)"
            )),
        }
    }
}

/// A pinhole camera: `eye`, an orthonormal `(right, up, forward)` basis and
/// the tangent of half the vertical (= horizontal) field of view.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pinhole {
    /// Centre of projection.
    pub eye: Vec3,
    /// Viewing direction (unit).
    pub forward: Vec3,
    /// Image x axis (unit).
    pub right: Vec3,
    /// Image y axis (unit).
    pub up: Vec3,
    /// tan(fov / 2).
    pub tan_half_fov: f32,
}

impl Pinhole {
    /// A camera at `eye` looking along `forward`, +y up, field of view
    /// `fov_degrees`.
    pub fn looking(eye: Vec3, forward: Vec3, fov_degrees: f32) -> Pinhole {
        let forward = forward.normalize();
        let helper = if forward.y.abs() > 0.99 {
            Vec3::Z
        } else {
            Vec3::Y
        };
        let right = forward.cross(helper).normalize();
        let up = right.cross(forward);
        Pinhole {
            eye,
            forward,
            right,
            up,
            tan_half_fov: (0.5 * fov_degrees).to_radians().tan(),
        }
    }

    /// Outside the scene: the bounding sphere fits a 50° field of view,
    /// seen from a direction above and to the side of its +z face.
    pub fn framing(bounds: &Aabb) -> Pinhole {
        let from = Vec3::new(0.35, 0.25, 1.0).normalize();
        let radius = 0.5 * bounds.extent().length();
        let half = 25.0f32.to_radians();
        let eye = bounds.center() + from * (radius / half.sin());
        Pinhole::looking(eye, -from, 50.0)
    }

    /// Inside the bounds: a tenth of the way along the longest horizontal
    /// axis, a third of the way up, looking along that axis, 60° field of
    /// view (down Sponza's atrium; across the conference room).
    pub fn interior(bounds: &Aabb) -> Pinhole {
        let size = bounds.extent();
        let axis = if size.x >= size.z { Vec3::X } else { Vec3::Z };
        let mut eye = bounds.center() - axis * (0.4 * size.dot(axis));
        eye.y = bounds.min.y + size.y / 3.0;
        Pinhole::looking(eye, axis, 60.0)
    }

    /// The primary ray through pixel `(x, y)`'s centre of a `width × height`
    /// image (square pixels, vertical field of view).
    pub fn ray(&self, x: usize, y: usize, width: usize, height: usize) -> Ray {
        let aspect = width as f32 / height as f32;
        let sx = (2.0 * (x as f32 + 0.5) / width as f32 - 1.0) * self.tan_half_fov * aspect;
        let sy = (1.0 - 2.0 * (y as f32 + 0.5) / height as f32) * self.tan_half_fov;
        let d = self.forward + sx * self.right + sy * self.up;
        Ray::new(self.eye, d.normalize())
    }
}

/// The pixels of a `width × height` image in tile order: 32×32 tiles row by
/// row, and inside a tile the Morton (Z-order) curve, so that any run of
/// 4^k consecutive rays covers a 2^k × 2^k block.
pub fn tile_order(width: usize, height: usize) -> Vec<(usize, usize)> {
    let mut pixels = Vec::with_capacity(width * height);
    for ty in (0..height).step_by(TILE) {
        for tx in (0..width).step_by(TILE) {
            for m in 0..(TILE * TILE) as u32 {
                let (x, y) = (
                    tx + deinterleave(m) as usize,
                    ty + deinterleave(m >> 1) as usize,
                );
                if x < width && y < height {
                    pixels.push((x, y));
                }
            }
        }
    }
    pixels
}

/// The even bits of `m`, packed (the x of a Morton code).
fn deinterleave(m: u32) -> u32 {
    let mut x = m & 0x5555_5555;
    x = (x | (x >> 1)) & 0x3333_3333;
    x = (x | (x >> 2)) & 0x0f0f_0f0f;
    x = (x | (x >> 4)) & 0x00ff_00ff;
    (x | (x >> 8)) & 0x0000_ffff
}

/// Two uniform numbers in `[0, 1)` for sample `i` of stream `seed`.
fn uniform2(seed: u64, i: usize) -> Vec2 {
    let h = hash2(seed, i as u64);
    Vec2::new(unit_f32((h >> 32) as u32), unit_f32(h as u32))
}

/// How enclosed the interior viewpoint is: the fraction of `probes`
/// uniformly distributed directions from it that hit something, and the
/// fraction of those hits that are front-facing (`ng · d < 0`).
pub fn enclosure(accel: &dyn Accel, bounds: &Aabb, probes: usize) -> (f64, f64) {
    let eye = Pinhole::interior(bounds).eye;
    let (mut hits, mut front) = (0usize, 0usize);
    for i in 0..probes {
        let d = sample_uniform_sphere(uniform2(0xe7c1_05ed, i));
        if let Some(hit) = accel.intersect(&Ray::new(eye, d)) {
            hits += 1;
            front += usize::from(hit.ng.dot(d) < 0.0);
        }
    }
    (
        hits as f64 / probes.max(1) as f64,
        front as f64 / hits.max(1) as f64,
    )
}

/// [`Placement::Auto`]'s rule: inside when at least 80% of the directions
/// from the interior viewpoint hit the scene and at least a quarter of those
/// hits are front-facing — a room, whose walls face the viewer (Sponza: all
/// front-facing; the conference room, whose faces are wound both ways: 47%)
/// — outside otherwise: an object, or a closed object whose bounds put the
/// viewpoint inside it (the bunny: every direction hits, all from behind). Returns the placement and the
/// enclosure measured (fraction hit, fraction of hits front-facing).
pub fn choose_placement(
    accel: &dyn Accel,
    bounds: &Aabb,
    asked: Placement,
) -> (Placement, (f64, f64)) {
    let (enclosed, front) = enclosure(accel, bounds, 4096);
    let placement = match asked {
        Placement::Auto if enclosed >= 0.8 && front >= 0.25 => Placement::Inside,
        Placement::Auto => Placement::Outside,
        p => p,
    };
    (placement, (enclosed, front))
}

/// A rectangular light facing down, `size` wide in x and z, centred at
/// `center`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuadLight {
    /// Centre of the quad.
    pub center: Vec3,
    /// Extent along x and z.
    pub size: Vec2,
}

impl QuadLight {
    /// A tenth of the scene's horizontal size, centred over it: just under
    /// the top of the bounds for rooms (a ceiling light), a quarter of the
    /// height above them for objects.
    pub fn for_scene(bounds: &Aabb, placement: Placement) -> QuadLight {
        let e = bounds.extent();
        let y = match placement {
            Placement::Inside => bounds.min.y + 0.95 * e.y,
            _ => bounds.max.y + 0.25 * e.y,
        };
        let c = bounds.center();
        QuadLight {
            center: Vec3::new(c.x, y, c.z),
            size: Vec2::new(0.1 * e.x, 0.1 * e.z),
        }
    }

    /// The point of the quad at `u ∈ [0, 1)²` (uniform by area).
    pub fn point(&self, u: Vec2) -> Vec3 {
        let offset = (u - Vec2::splat(0.5)) * self.size;
        self.center + Vec3::new(offset.x, 0.0, offset.y)
    }
}

/// The three ray sets and how they were made.
#[derive(Clone, Debug)]
pub struct RaySets {
    /// Camera rays, tile order.
    pub primary: Vec<Ray>,
    /// Cosine-distributed bounces from the primary hits, in pixel order.
    pub bounce: Vec<Ray>,
    /// Rays from the primary hits to the quad light, in pixel order.
    pub shadow: Vec<Ray>,
    /// The camera used.
    pub camera: Pinhole,
    /// Where it was placed.
    pub placement: Placement,
    /// [`enclosure`] of the interior viewpoint: fraction of directions that
    /// hit, fraction of those hits front-facing.
    pub enclosure: (f64, f64),
    /// The shadow rays' light.
    pub light: QuadLight,
    /// Generated rays that failed [`Ray::is_valid`] and were dropped.
    pub dropped: usize,
}

/// Generates the three sets for a `width × height` camera, tracing the
/// primary rays with `accel` (in parallel; the result does not depend on
/// the thread count: every ray's random numbers are a hash of its index).
pub fn generate(accel: &dyn Accel, width: usize, height: usize, asked: Placement) -> RaySets {
    let geometry = accel.geometry();
    let bounds = crate::scene::framing::bounds(geometry);
    let (placement, enclosed) = choose_placement(accel, &bounds, asked);
    let camera = match placement {
        Placement::Inside => Pinhole::interior(&bounds),
        _ => Pinhole::framing(&bounds),
    };
    let light = QuadLight::for_scene(&bounds, placement);
    let primary: Vec<Ray> = tile_order(width, height)
        .into_par_iter()
        .map(|(x, y)| camera.ray(x, y, width, height))
        .collect();
    let secondary: Vec<Option<(Ray, Ray)>> = primary
        .par_iter()
        .enumerate()
        .map(|(i, ray)| {
            let hit = accel.intersect(ray)?;
            let sh = surface_hit(geometry, ray, &hit);
            // The side the camera sees.
            let n = if sh.ng.dot(ray.d) > 0.0 {
                -sh.ng
            } else {
                sh.ng
            };
            let w = Frame::from_normal(n).to_world(sample_cosine_hemisphere(uniform2(1, i)));
            Some((
                sh.spawn_ray(w),
                sh.spawn_ray_to(light.point(uniform2(2, i))),
            ))
        })
        .collect();
    let generated = secondary.iter().flatten().count() * 2 + primary.len();
    let keep = |r: &Ray| r.is_valid();
    let primary: Vec<Ray> = primary.into_iter().filter(keep).collect();
    let bounce: Vec<Ray> = secondary
        .iter()
        .flatten()
        .map(|p| p.0)
        .filter(keep)
        .collect();
    let shadow: Vec<Ray> = secondary
        .iter()
        .flatten()
        .map(|p| p.1)
        .filter(keep)
        .collect();
    let dropped = generated - primary.len() - bounce.len() - shadow.len();
    RaySets {
        primary,
        bounce,
        shadow,
        camera,
        placement,
        enclosure: enclosed,
        light,
        dropped,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tile_order_visits_every_pixel_once() {
        for (w, h) in [(64, 64), (70, 33), (1, 1), (32, 96)] {
            let mut seen = vec![false; w * h];
            let order = tile_order(w, h);
            assert_eq!(order.len(), w * h);
            for (x, y) in order {
                assert!(!seen[y * w + x], "({x}, {y}) twice");
                seen[y * w + x] = true;
            }
        }
    }

    #[test]
    fn morton_runs_are_square_blocks() {
        let order = tile_order(64, 64);
        for block in order.chunks(16) {
            let xs: Vec<_> = block.iter().map(|p| p.0).collect();
            let ys: Vec<_> = block.iter().map(|p| p.1).collect();
            assert_eq!(xs.iter().max().unwrap() - xs.iter().min().unwrap(), 3);
            assert_eq!(ys.iter().max().unwrap() - ys.iter().min().unwrap(), 3);
        }
    }

    #[test]
    fn camera_rays_span_the_field_of_view() {
        let cam = Pinhole::looking(Vec3::ZERO, Vec3::Z, 90.0);
        let corner = cam.ray(0, 0, 2, 2);
        // Pixel centres of a 2×2 image sit at ±tan(45°)/2 = ±0.5.
        let d = corner.d / corner.d.z;
        assert!(
            (d.x.abs() - 0.5).abs() < 1e-6 && (d.y - 0.5).abs() < 1e-6,
            "{d}"
        );
    }
}
