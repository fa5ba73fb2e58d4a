//! Orthonormal frames around a normal.

use glam::Vec3;

/// A right-handed orthonormal basis `(s, t, n)`; the local shading frame has
/// `z = n`, so `cos θ = w.z` for a local direction `w` (DESIGN.md).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// First tangent.
    pub s: Vec3,
    /// Second tangent, `n × s`.
    pub t: Vec3,
    /// The normal (local z).
    pub n: Vec3,
}

impl Frame {
    /// The frame around the unit vector `n`, by the branchless construction
    /// of Duff et al., "Building an Orthonormal Basis, Revisited", JCGT 6(1),
    /// 2017 (Listing 3); continuous except across `n.z = 0` sign changes and
    /// accurate for `n` near `−z`, unlike Frisvad 2012.
    #[inline]
    pub fn from_normal(n: Vec3) -> Self {
        let sign = 1.0f32.copysign(n.z);
        let a = -1.0 / (sign + n.z);
        let b = n.x * n.y * a;
        let s = Vec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
        let t = Vec3::new(b, sign + n.y * n.y * a, -n.y);
        Frame { s, t, n }
    }

    /// `v` in this frame's coordinates.
    #[inline]
    pub fn to_local(&self, v: Vec3) -> Vec3 {
        Vec3::new(v.dot(self.s), v.dot(self.t), v.dot(self.n))
    }

    /// The world vector with local coordinates `v`.
    #[inline]
    pub fn to_world(&self, v: Vec3) -> Vec3 {
        v.x * self.s + v.y * self.t + v.z * self.n
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orthonormal_and_right_handed() {
        let normals = [
            Vec3::Z,
            Vec3::NEG_Z,
            Vec3::X,
            Vec3::new(0.0, 0.0, -0.0),
            Vec3::new(1e-8, -1e-8, -1.0).normalize(),
            Vec3::new(0.3, -0.5, 0.2).normalize(),
            Vec3::new(-0.7, 0.1, -0.05).normalize(),
        ];
        for n in normals {
            let n = if n == Vec3::new(0.0, 0.0, -0.0) {
                Vec3::NEG_Z
            } else {
                n
            };
            let f = Frame::from_normal(n);
            for (x, y) in [(f.s, f.t), (f.t, f.n), (f.n, f.s)] {
                assert!(x.dot(y).abs() < 1e-6, "{n}");
            }
            for x in [f.s, f.t, f.n] {
                assert!((x.length() - 1.0).abs() < 1e-6, "{n}");
            }
            assert!((f.s.cross(f.t) - f.n).length() < 1e-6, "{n}");
            let v = Vec3::new(0.2, -0.4, 0.9);
            assert!((f.to_world(f.to_local(v)) - v).length() < 1e-6);
            assert!((f.to_local(n) - Vec3::Z).length() < 1e-6);
        }
    }
}
