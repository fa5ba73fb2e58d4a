//! Perspective cameras: pinhole and thin lens, with Mitsuba 3's
//! conventions, and the importance functions a light tracer needs.
//!
//! # Conventions (Mitsuba 3 `perspective` / `thinlens`; the references'
//! `camera.convention`)
//!
//! `forward = normalize(target − origin)`, `left = normalize(up × forward)`,
//! `up' = forward × left`, `right = −left`. Raster position `(x, y)` in
//! `[0, W] × [0, H]`, x from the left, y from the top, maps to the pinhole
//! direction
//!
//! `d = forward + (2x/W − 1)·tan_x·right + (1 − 2y/H)·tan_y·up'`,
//!
//! with `tan_y = tan_x · H/W`. `fov` (degrees) applies to the axis
//! `fov_axis` names: `x` (`tan_x = tan(fov/2)`), `y` (`tan_y = tan(fov/2)`),
//! `smaller`/`larger` (whichever image dimension is smaller/larger; x when
//! square). Camera rays start at the near clip plane and end at the far
//! one (`t` from `near/cos θ` to `far/cos θ` for a unit direction).
//!
//! A thin lens (radius `aperture_radius`, in scene units) focuses the plane
//! at distance `focus_distance` along `forward`: a ray leaves lens point
//! `p_l` toward the point where the pinhole ray of the same raster position
//! meets that plane (PBRT 3e §6.2.3).
//!
//! # Importance (pbrt-v4 `PerspectiveCamera::We`, `PDF_We`, `SampleWi`)
//!
//! With `A = 4·tan_x·tan_y` the area of the image rectangle on the plane at
//! distance 1 and `A_lens = π r²` (1 for a pinhole, where the lens point is
//! a delta), the importance of a ray leaving the lens at angle θ to
//! `forward` is `W_e = 1 / (A · A_lens · cos⁴θ)` inside the image and 0
//! outside, normalized so that `∫_lens ∫_Ω W_e cos θ dω dA = 1`.

use glam::{Vec2, Vec3};

use crate::geometry::Ray;
use crate::sampling::sample_uniform_disk_concentric;

/// Which image axis the field of view applies to.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum FovAxis {
    /// Horizontal.
    X,
    /// Vertical (ember's default).
    #[default]
    Y,
    /// The smaller image dimension.
    Smaller,
    /// The larger image dimension.
    Larger,
}

impl std::str::FromStr for FovAxis {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "x" => Ok(FovAxis::X),
            "y" => Ok(FovAxis::Y),
            "smaller" => Ok(FovAxis::Smaller),
            "larger" => Ok(FovAxis::Larger),
            _ => Err("expected x, y, smaller or larger".into()),
        }
    }
}

/// What defines a camera (before the image size is known).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraParams {
    /// Eye position.
    pub origin: Vec3,
    /// Look-at point.
    pub target: Vec3,
    /// Up hint.
    pub up: Vec3,
    /// Field of view in degrees, along `fov_axis`.
    pub fov_deg: f32,
    /// The axis of `fov_deg`.
    pub fov_axis: FovAxis,
    /// Lens radius (0 = pinhole).
    pub aperture_radius: f32,
    /// Distance of the plane in focus along `forward` (thin lens only).
    pub focus_distance: f32,
    /// Near clip distance along `forward`.
    pub near_clip: f32,
    /// Far clip distance along `forward`.
    pub far_clip: f32,
}

/// A camera ready to generate rays for one image size.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    params: CameraParams,
    forward: Vec3,
    right: Vec3,
    up: Vec3,
    tan_x: f32,
    tan_y: f32,
    width: f32,
    height: f32,
}

/// A direction from a reference point toward the camera lens, with the
/// importance it carries (pbrt-v4 `CameraWiSample`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraWiSample {
    /// Unit direction from the reference point toward `p_lens`.
    pub wi: Vec3,
    /// Distance from the reference point to `p_lens`.
    pub distance: f32,
    /// The point on the lens.
    pub p_lens: Vec3,
    /// Raster position the connection lands at.
    pub raster: Vec2,
    /// Importance `W_e` of the ray from `p_lens` toward the reference point.
    pub we: f32,
    /// Density of choosing `p_lens`, per unit solid angle at the reference
    /// point: `distance² / (cos θ_lens · A_lens)`.
    pub pdf: f32,
}

impl Camera {
    /// The camera of `params` for an image of `width`×`height` pixels.
    /// `None` if the parameters are degenerate (origin = target, up
    /// parallel to the view direction, fov outside (0°, 180°)).
    pub fn new(params: CameraParams, width: u32, height: u32) -> Option<Camera> {
        let forward = (params.target - params.origin).normalize_or_zero();
        let left = params.up.cross(forward).normalize_or_zero();
        if forward == Vec3::ZERO || left == Vec3::ZERO || width == 0 || height == 0 {
            return None;
        }
        if !(params.fov_deg > 0.0 && params.fov_deg < 180.0) {
            return None;
        }
        let up = forward.cross(left);
        let (w, h) = (width as f32, height as f32);
        let aspect = w / h;
        let t = (params.fov_deg.to_radians() * 0.5).tan();
        let axis = match params.fov_axis {
            FovAxis::Smaller if aspect > 1.0 => FovAxis::Y,
            FovAxis::Smaller => FovAxis::X,
            FovAxis::Larger if aspect > 1.0 => FovAxis::X,
            FovAxis::Larger => FovAxis::Y,
            a => a,
        };
        let (tan_x, tan_y) = match axis {
            FovAxis::X => (t, t / aspect),
            _ => (t * aspect, t),
        };
        Some(Camera {
            params,
            forward,
            right: -left,
            up,
            tan_x,
            tan_y,
            width: w,
            height: h,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &CameraParams {
        &self.params
    }

    /// Unit view direction.
    pub fn forward(&self) -> Vec3 {
        self.forward
    }

    /// Unit image-right direction.
    pub fn right(&self) -> Vec3 {
        self.right
    }

    /// Unit image-up direction.
    pub fn up(&self) -> Vec3 {
        self.up
    }

    /// Half-angle tangents `(tan_x, tan_y)` of the horizontal and vertical
    /// fields of view.
    pub fn tan_half_fov(&self) -> (f32, f32) {
        (self.tan_x, self.tan_y)
    }

    /// Whether the camera has a lens of non-zero radius.
    pub fn is_thin_lens(&self) -> bool {
        self.params.aperture_radius > 0.0
    }

    fn lens_area(&self) -> f32 {
        if self.is_thin_lens() {
            std::f32::consts::PI * self.params.aperture_radius * self.params.aperture_radius
        } else {
            1.0
        }
    }

    /// The unnormalized pinhole direction through raster position `raster`.
    fn pinhole_direction(&self, raster: Vec2) -> Vec3 {
        let sx = 2.0 * raster.x / self.width - 1.0;
        let sy = 1.0 - 2.0 * raster.y / self.height;
        self.forward + sx * self.tan_x * self.right + sy * self.tan_y * self.up
    }

    fn lens_point(&self, u_lens: Vec2) -> Vec3 {
        if !self.is_thin_lens() {
            return self.params.origin;
        }
        let d = self.params.aperture_radius * sample_uniform_disk_concentric(u_lens);
        self.params.origin + d.x * self.right + d.y * self.up
    }

    /// The camera ray through raster position `raster` (pixels, full
    /// image); `u_lens` picks the lens point (ignored by a pinhole). The
    /// direction is unit length; `t` runs over the clip range.
    ///
    /// A pinhole never touches `u_lens` (its dimensions are still drawn by
    /// the caller, keeping the dimension layout of a thin lens). Its
    /// direction `d` has forward component 1, so cos θ = 1/|d| and the clip
    /// range is `near·|d|` … `far·|d|`: one square root and one division
    /// per ray.
    #[inline]
    pub fn generate_ray(&self, raster: Vec2, u_lens: Vec2) -> Ray {
        let d = self.pinhole_direction(raster);
        if !self.is_thin_lens() {
            let len = d.length();
            return Ray::segment(
                self.params.origin,
                d * (1.0 / len),
                self.params.near_clip * len,
                self.params.far_clip * len,
            );
        }
        // `d` has forward component 1: the focus plane is at t = focus.
        let p_focus = self.params.origin + self.params.focus_distance * d;
        let o = self.lens_point(u_lens);
        let dir = (p_focus - o).normalize();
        let inv_cos = 1.0 / dir.dot(self.forward);
        Ray::segment(
            o,
            dir,
            self.params.near_clip * inv_cos,
            self.params.far_clip * inv_cos,
        )
    }

    /// Raster position of the world point `p` seen through the lens
    /// center; `None` behind the camera or outside the image.
    pub fn project(&self, p: Vec3) -> Option<Vec2> {
        self.raster_of_direction(p - self.params.origin)
    }

    /// Raster position of the pinhole direction `d` (any length).
    fn raster_of_direction(&self, d: Vec3) -> Option<Vec2> {
        let z = d.dot(self.forward);
        if z.is_nan() || z <= 0.0 {
            return None;
        }
        let sx = d.dot(self.right) / (z * self.tan_x);
        let sy = d.dot(self.up) / (z * self.tan_y);
        let raster = Vec2::new(
            (sx + 1.0) * 0.5 * self.width,
            (1.0 - sy) * 0.5 * self.height,
        );
        let inside =
            raster.x >= 0.0 && raster.x < self.width && raster.y >= 0.0 && raster.y < self.height;
        inside.then_some(raster)
    }

    /// Raster position where the ray leaving lens point `p_lens` in unit
    /// direction `w` lands (through the focus plane for a thin lens).
    pub fn raster_of_ray(&self, p_lens: Vec3, w: Vec3) -> Option<Vec2> {
        let cos = w.dot(self.forward);
        if cos.is_nan() || cos <= 0.0 {
            return None;
        }
        if self.is_thin_lens() {
            let p_focus = p_lens + (self.params.focus_distance / cos) * w;
            self.project(p_focus)
        } else {
            self.raster_of_direction(w)
        }
    }

    /// Importance `W_e` of the ray leaving `p_lens` in unit direction `w`,
    /// and the raster position it lands at; `None` outside the image.
    pub fn we(&self, p_lens: Vec3, w: Vec3) -> Option<(f32, Vec2)> {
        let raster = self.raster_of_ray(p_lens, w)?;
        let cos = w.dot(self.forward);
        let a = 4.0 * self.tan_x * self.tan_y;
        let cos2 = cos * cos;
        Some((1.0 / (a * self.lens_area() * cos2 * cos2), raster))
    }

    /// Densities of a camera ray `(p_lens, w)`: `(pdf_pos, pdf_dir)`, per
    /// unit lens area and per unit solid angle (0 outside the image).
    pub fn pdf_we(&self, p_lens: Vec3, w: Vec3) -> (f32, f32) {
        if self.raster_of_ray(p_lens, w).is_none() {
            return (0.0, 0.0);
        }
        let cos = w.dot(self.forward);
        let a = 4.0 * self.tan_x * self.tan_y;
        (1.0 / self.lens_area(), 1.0 / (a * cos * cos * cos))
    }

    /// Samples a point on the lens as seen from `p_ref` (`u` picks the lens
    /// point): the connection a light tracer splats. `None` if the
    /// connection misses the image or `p_ref` is behind the camera.
    pub fn sample_wi(&self, p_ref: Vec3, u: Vec2) -> Option<CameraWiSample> {
        let p_lens = self.lens_point(u);
        let to_lens = p_lens - p_ref;
        let distance = to_lens.length();
        if distance.is_nan() || distance <= 0.0 {
            return None;
        }
        let wi = to_lens / distance;
        let (we, raster) = self.we(p_lens, -wi)?;
        let cos_lens = (-wi).dot(self.forward);
        let pdf = distance * distance / (cos_lens * self.lens_area());
        Some(CameraWiSample {
            wi,
            distance,
            p_lens,
            raster,
            we,
            pdf,
        })
    }
}
