//! [`Bsdf`]: a [`Bxdf`] placed at a shading point — world ↔ local frames,
//! one- or two-sided surfaces, and shading normals without light leaks or
//! black seams.
//!
//! # Shading normals
//!
//! An interpolated normal ns (OBJ `vn`) differs from the true normal ng,
//! which breaks two things (Veach 1997, §5.3): a direction on the lit side
//! of the shading hemisphere may lie behind the actual surface (light
//! leaks through it), and the viewer may lie below the shading horizon
//! although it sees the front of the surface (a one-sided lobe returns 0:
//! black seams at silhouettes). ember's correction has two parts:
//!
//! 1. **Geometric-side test** (Veach 1997 §5.3; PBRT 3e §9.1
//!    `BSDF::f`): whether a pair (ωo, ωi) is a reflection or a
//!    transmission is decided by ng; a lobe contributes only if the
//!    shading frame agrees. No path ever passes through a surface by a
//!    reflection lobe, or bounces off it by a transmission lobe.
//! 2. **Tilting ns towards ng for the current ωo**: if ωo is below the
//!    shading horizon, or its mirror direction about ns lies below the
//!    true surface (margin m = ½ min(ωo·ng, 0.02)), ns is replaced by the
//!    first normal on the arc from ns to ng for which neither holds
//!    (found by bisection; at ng both hold since 2(ωo·ng)ng·ng − ωo·ng =
//!    ωo·ng ≥ m). So ωo is always above the shading horizon and a
//!    mirror's reflection leaves the surface; nothing changes when ns = ng
//!    or when ns is already consistent with ωo, i.e. almost everywhere.
//!
//! Radiance mode then satisfies energy ≤ 1: the lobe's integral over the
//! directions the test keeps is at most its albedo in the (tilted) frame.
//! The price is exact reciprocity, which shading normals break anyway.
//! In [`TransportMode::Importance`] the adjoint BSDF carries Veach's
//! correction |ωo·ns||ωi·ng| / (|ωo·ng||ωi·ns|) (Veach 1997, eq. 5.19;
//! pbrt's `CorrectShadingNormal`), so light tracing and camera tracing
//! estimate the same image wherever the tilt is inactive; the factor is
//! unbounded at grazing ng, as the physics of shading normals demands.
//!
//! Schüßler et al., "Microfacet-based Normal Mapping for Robust Monte
//! Carlo Path Tracing" (SIGGRAPH Asia 2017) solves both problems
//! energy-consistently, but replaces every BxDF by a two-facet
//! microsurface with a stochastic evaluation; it was judged too heavy for
//! interpolated vertex normals, whose deviations are small.
//!
//! # One- and two-sided surfaces
//!
//! The front of a surface is the side ng points to (the caller orients ng:
//! for a mesh with `vn`, flipped to agree with the interpolated normal, as
//! pbrt does; ns is flipped to ng's side if it points the other way).
//! - [`Sidedness::TwoSided`] (OBJ meshes, whose winding is often
//!   inconsistent): a reflection model seen from the back behaves as seen
//!   from the front, with both normals flipped.
//! - [`Sidedness::OneSided`] (Mitsuba's default, and the reference
//!   scenes'): a reflection model seen from the back (ωo·ng < 0) is black.
//!
//! Models with transmission (dielectrics) are inherently two-sided — their
//! back is the inside of the medium — and ignore the choice.

use super::{Bxdf, BxdfFlags, TransportMode};
use crate::color::Rgb;
use crate::geometry::Frame;
use glam::{Vec2, Vec3};

/// Whether a reflection model also scatters on the back of a surface.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Sidedness {
    /// Both sides reflect alike (ember's default; OBJ materials).
    #[default]
    TwoSided,
    /// The back (ωo·ng < 0) is black (Mitsuba's default).
    OneSided,
}

/// A sampled direction in world space. Unlike [`super::BxdfSample`],
/// the value includes the cosine (and, in importance mode, the shading
/// normal correction): `f_cos` is the factor of the rendering equation's
/// integrand, so the path throughput is multiplied by `f_cos / pdf`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BsdfSample {
    /// The sampled direction, unit, world space.
    pub wi: Vec3,
    /// f(ωo, ωi)·|ωi·ns| (radiance), or the adjoint with Veach's
    /// correction (importance); for delta lobes the value whose ratio to
    /// `pdf` is the path weight.
    pub f_cos: Rgb,
    /// Density per steradian of `wi`, or a delta lobe's discrete
    /// probability.
    pub pdf: f32,
    /// The kind of lobe sampled.
    pub flags: BxdfFlags,
    /// Relative index crossed (1 for reflection).
    pub eta: f32,
}

impl BsdfSample {
    /// The throughput factor f_cos / pdf.
    #[inline]
    pub fn weight(&self) -> Rgb {
        if self.pdf > 0.0 {
            self.f_cos * (1.0 / self.pdf)
        } else {
            Rgb::BLACK
        }
    }

    /// Whether the sample is from a delta lobe (skip MIS and light
    /// sampling).
    pub fn is_specular(&self) -> bool {
        self.flags.is_specular()
    }
}

/// A [`Bxdf`] at a shading point (see the module doc).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bsdf {
    bxdf: Bxdf,
    ns: Vec3,
    ng: Vec3,
    tangent: Option<Vec3>,
    sidedness: Sidedness,
}

/// The local frame for one ωo.
struct Local {
    frame: Frame,
    /// ωo in the frame.
    wo: Vec3,
    /// ωo·ng (signed; never 0).
    go: f32,
}

impl Bsdf {
    /// `bxdf` at a point with shading normal `ns`, geometric normal `ng`
    /// (its side is the front), an optional tangent giving the local x
    /// axis (anisotropic lobes: αₓ, eₓ along it; e.g. ∂p/∂u), and the
    /// sidedness. Normals need not be unit; a zero or non-finite `ns` is
    /// replaced by `ng`, and `ns` is flipped to `ng`'s side.
    #[inline]
    pub fn new(
        bxdf: Bxdf,
        ns: Vec3,
        ng: Vec3,
        tangent: Option<Vec3>,
        sidedness: Sidedness,
    ) -> Bsdf {
        let ng = ng.try_normalize().unwrap_or(Vec3::Z);
        let mut ns = ns.try_normalize().unwrap_or(ng);
        if ns.dot(ng) < 0.0 {
            ns = -ns;
        }
        Bsdf {
            bxdf,
            ns,
            ng,
            tangent,
            sidedness,
        }
    }

    /// The BxDF.
    pub fn bxdf(&self) -> &Bxdf {
        &self.bxdf
    }

    /// The (unit) shading normal, on the front side.
    pub fn shading_normal(&self) -> Vec3 {
        self.ns
    }

    /// The (unit) geometric normal: the front.
    pub fn geometric_normal(&self) -> Vec3 {
        self.ng
    }

    /// The kinds of scattering the BxDF can produce.
    #[inline]
    pub fn flags(&self) -> BxdfFlags {
        self.bxdf.flags()
    }

    /// Whether light sampling and MIS apply (a diffuse or glossy part).
    #[inline]
    pub fn has_non_specular(&self) -> bool {
        self.bxdf.has_non_specular()
    }

    /// See [`super::Lobe::nominal_albedo`].
    pub fn nominal_albedo(&self) -> Rgb {
        self.bxdf.nominal_albedo()
    }

    /// The shading normal actually used for `wo` (after the tilt), on
    /// `wo`'s side; None where the surface is black for `wo`.
    pub fn shading_normal_for(&self, wo: Vec3) -> Option<Vec3> {
        self.local(wo).map(|l| l.frame.n * l.go.signum())
    }

    #[inline]
    fn local(&self, wo: Vec3) -> Option<Local> {
        let go = wo.dot(self.ng);
        if !go.is_finite() || go == 0.0 {
            return None;
        }
        let side = go.signum();
        if side < 0.0
            && self.sidedness == Sidedness::OneSided
            && !self.bxdf.flags().is_transmissive()
        {
            return None;
        }
        let n = side * tilt(side * self.ns, side * self.ng, wo);
        let frame = match self
            .tangent
            .and_then(|t| (t - t.dot(n) * n).try_normalize())
        {
            Some(s) => Frame {
                s,
                t: n.cross(s),
                n,
            },
            None => Frame::from_normal(n),
        };
        let wo_local = frame.to_local(wo);
        if wo_local.z == 0.0 {
            return None;
        }
        Some(Local {
            frame,
            wo: wo_local,
            go,
        })
    }

    /// The geometric-side test for a local pair, and the cosine factor:
    /// |wi_l.z| in radiance mode, |wo_l.z||wi·ng|/|wo·ng| in importance
    /// mode. 0 when the sides disagree.
    #[inline]
    fn cos_factor(local: &Local, wi_local: Vec3, gi: f32, mode: TransportMode) -> f32 {
        if gi == 0.0 || wi_local.z == 0.0 || !gi.is_finite() {
            return 0.0;
        }
        let geometric_reflection = local.go * gi > 0.0;
        let shading_reflection = local.wo.z * wi_local.z > 0.0;
        if geometric_reflection != shading_reflection {
            return 0.0;
        }
        match mode {
            TransportMode::Radiance => wi_local.z.abs(),
            TransportMode::Importance => local.wo.z.abs() * gi.abs() / local.go.abs(),
        }
    }

    /// f(ωo, ωi)·|ωi·ns| in radiance mode (the adjoint, corrected, in
    /// importance mode), world directions; 0 for delta lobes.
    #[inline]
    pub fn eval_cos(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> Rgb {
        let Some(local) = self.local(wo) else {
            return Rgb::BLACK;
        };
        let wi_local = local.frame.to_local(wi);
        let c = Self::cos_factor(&local, wi_local, wi.dot(self.ng), mode);
        if c == 0.0 {
            return Rgb::BLACK;
        }
        self.bxdf.eval(local.wo, wi_local, mode) * c
    }

    /// The density of [`Bsdf::sample`] per steradian of world `wi`.
    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> f32 {
        let Some(local) = self.local(wo) else {
            return 0.0;
        };
        let wi_local = local.frame.to_local(wi);
        if Self::cos_factor(&local, wi_local, wi.dot(self.ng), mode) == 0.0 {
            return 0.0;
        }
        self.bxdf.pdf(local.wo, wi_local, mode)
    }

    /// Samples ωi for `wo` (world), `uc` and `u` as for [`Bxdf::sample`].
    /// None where the BxDF gives no sample or the geometric-side test
    /// rejects it.
    #[inline]
    pub fn sample(&self, wo: Vec3, uc: f32, u: Vec2, mode: TransportMode) -> Option<BsdfSample> {
        let local = self.local(wo)?;
        let s = self.bxdf.sample(local.wo, uc, u, mode)?;
        let wi = local.frame.to_world(s.wi);
        let c = Self::cos_factor(&local, s.wi, wi.dot(self.ng), mode);
        if c == 0.0 {
            return None;
        }
        Some(BsdfSample {
            wi,
            f_cos: s.f * c,
            pdf: s.pdf,
            flags: s.flags,
            eta: s.eta,
        })
    }
}

/// The shading normal for `wo`, all three on the same side (wo·ng > 0,
/// ns·ng ≥ 0): `ns` itself if wo·ns > 0 and the mirror direction of `wo`
/// about it is at least m = ½ min(wo·ng, 0.02) above the surface; else the
/// first normal on the arc from ns to ng that satisfies both (bisection,
/// 24 steps: the arc parameter to 6·10⁻⁸).
#[inline]
fn tilt(ns: Vec3, ng: Vec3, wo: Vec3) -> Vec3 {
    let go = wo.dot(ng);
    let margin = 0.5 * go.min(0.02);
    let valid = |n: Vec3| {
        let c = wo.dot(n);
        c > 0.0 && 2.0 * c * n.dot(ng) - go >= margin
    };
    if valid(ns) {
        return ns;
    }
    let along = |t: f32| (ns + t * (ng - ns)).normalize();
    let (mut lo, mut hi) = (0.0f32, 1.0f32);
    for _ in 0..24 {
        let mid = 0.5 * (lo + hi);
        if valid(along(mid)) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let n = along(hi);
    if valid(n) { n } else { ng }
}
