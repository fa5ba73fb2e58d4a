//! [`Bsdf`]: a [`Bxdf`] placed at a shading point — world ↔ local frames,
//! one- or two-sided surfaces, and shading normals without light leaks or
//! black seams.
//!
//! # A surface, and the surface seen from one ωo
//!
//! [`Bsdf`] is the surface: the BxDF (borrowed from the material, never
//! copied per hit), the normals, the tangent and the sidedness. What it
//! computes depends on ωo through the shading frame, which is tilted for
//! each ωo (below), so [`Bsdf::at`] builds that frame once and returns a
//! [`LocalBsdf`], which answers `eval_cos`, `pdf`, `eval_pdf` and `sample`
//! for that ωo from ωi alone. Integrators hold one `LocalBsdf` per path
//! vertex ([`crate::scene::Scene::bsdf`]) and ask it for every light
//! sample and the continuation; `Bsdf`'s own `eval_cos(wo, wi, …)` and
//! friends build the frame per call, for tests and one-off queries.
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

use super::{Bxdf, BxdfFlags, Lobe, TransportMode};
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
    #[inline]
    pub fn is_specular(&self) -> bool {
        self.flags.is_specular()
    }
}

/// A [`Bxdf`] placed at a shading point, for any ωo (see the module doc).
///
/// It borrows the BxDF: a material's fixed BxDF (up to
/// [`super::MAX_COMPONENTS`] lobes inline, ~250 bytes) stays in the
/// material, and the per-hit value is a reference and three vectors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bsdf<'a> {
    bxdf: &'a Bxdf,
    ns: Vec3,
    ng: Vec3,
    tangent: Option<Vec3>,
    sidedness: Sidedness,
}

/// A [`Bsdf`] seen from one outgoing direction ωo ([`Bsdf::at`]): the
/// shading frame tilted for that ωo (module doc), ωo in it, and the
/// BxDF's flags, computed once.
///
/// An integrator asks a vertex's BSDF several questions with the same ωo
/// — light samples' `f` and MIS density, then the continuation's sample —
/// and the frame is the costly part of each (the tilt test, the basis,
/// the projection of ωo), so it is built once per vertex and the queries
/// take only ωi, as Mitsuba 3's BSDFs take a `SurfaceInteraction` whose
/// `wi` is already local. [`LocalBsdf::eval_pdf`] returns the value and
/// the density of one ωi together (pbrt-v4's `f` + `PDF`, Mitsuba's
/// `eval_pdf`), which next-event estimation with MIS needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocalBsdf<'a> {
    bxdf: &'a Bxdf,
    flags: BxdfFlags,
    frame: Frame,
    /// The unit geometric normal (the front).
    ng: Vec3,
    /// ωo in the frame.
    wo: Vec3,
    /// ωo·ng (signed; never 0).
    go: f32,
}

/// A one-lobe Lambert [`LocalBsdf`] as plain numbers
/// ([`LocalBsdf::lambert_view`]): for a world direction `wi`,
/// `eval_pdf` is `(f·|wi·n|, |wi·n|/π)` when `wi` is on `wo`'s side of
/// both the shading frame (`wo_z·(wi·n) > 0`) and the geometric normal
/// (`go·(wi·ng) > 0`), else `(0, 0)`; `sample` draws a cosine-weighted
/// local direction on `wo_z`'s side and maps it with `(s, t, n)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LambertView {
    /// ρ/π.
    pub f: Rgb,
    /// The frame's first tangent (local x).
    pub s: Vec3,
    /// Its second tangent (local y).
    pub t: Vec3,
    /// Its normal (local z).
    pub n: Vec3,
    /// The unit geometric normal.
    pub ng: Vec3,
    /// ωo·ng.
    pub go: f32,
    /// ωo's local z.
    pub wo_z: f32,
}

impl<'a> Bsdf<'a> {
    /// `bxdf` at a point with shading normal `ns`, geometric normal `ng`
    /// (its side is the front), an optional tangent giving the local x
    /// axis (anisotropic lobes: αₓ, eₓ along it; e.g. ∂p/∂u), and the
    /// sidedness. Normals need not be unit; a zero or non-finite `ns` is
    /// replaced by `ng`, and `ns` is flipped to `ng`'s side.
    #[inline]
    pub fn new(
        bxdf: &'a Bxdf,
        ns: Vec3,
        ng: Vec3,
        tangent: Option<Vec3>,
        sidedness: Sidedness,
    ) -> Bsdf<'a> {
        let ng = ng.try_normalize().unwrap_or(Vec3::Z);
        let mut ns = ns.try_normalize().unwrap_or(ng);
        if ns.dot(ng) < 0.0 {
            ns = -ns;
        }
        Bsdf::from_unit_normals(bxdf, ns, ng, tangent, sidedness)
    }

    /// [`Bsdf::new`] for normals the caller guarantees unit, finite, and
    /// with `ns` on `ng`'s side (as [`crate::scene::Interaction`] holds
    /// them), without normalising them again.
    #[inline]
    pub fn from_unit_normals(
        bxdf: &'a Bxdf,
        ns: Vec3,
        ng: Vec3,
        tangent: Option<Vec3>,
        sidedness: Sidedness,
    ) -> Bsdf<'a> {
        debug_assert!((ng.length() - 1.0).abs() < 1e-4 && (ns.length() - 1.0).abs() < 1e-4);
        debug_assert!(ns.dot(ng) >= 0.0, "ns {ns} behind ng {ng}");
        Bsdf {
            bxdf,
            ns,
            ng,
            tangent,
            sidedness,
        }
    }

    /// The BxDF.
    pub fn bxdf(&self) -> &'a Bxdf {
        self.bxdf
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

    /// The BSDF seen from `wo` (world, unit): `None` where the surface is
    /// black for `wo` — one-sided and seen from the back, or `wo` in the
    /// geometric or (tilted) shading plane, or not finite.
    #[inline]
    pub fn at(&self, wo: Vec3) -> Option<LocalBsdf<'a>> {
        let go = wo.dot(self.ng);
        // Finite and non-zero (NaN fails both comparisons).
        if !(go.abs() > 0.0 && go.abs() < f32::INFINITY) {
            return None;
        }
        let flags = self.bxdf.flags();
        if go < 0.0 && self.sidedness == Sidedness::OneSided && !flags.is_transmissive() {
            return None;
        }
        // Without a shading normal (ns = ng, every flat mesh) ns is always
        // valid for the tilt — wo·ns = wo·ng and 2(wo·ng) − wo·ng ≥ m — and
        // side·(side·ns) = ns exactly, so the test is skipped; without a
        // tangent too, the frame is Duff et al.'s around ns, and ωo's
        // local z is wo·ns = wo·ng = go, the same product of the same
        // bits, already known to be non-zero. That is the common case,
        // kept here; the rest is out of line. The normals are compared
        // bit for bit (three integer comparisons, not six float ones):
        // normals equal but for the sign of a zero take the other branch,
        // which builds the same frame from `ns`.
        let (frame, wo_local) = if same_bits(self.ns, self.ng) && self.tangent.is_none() {
            let frame = Frame::from_normal(self.ns);
            (frame, Vec3::new(wo.dot(frame.s), wo.dot(frame.t), go))
        } else {
            let frame = self.oriented_frame(wo, go);
            let wo_local = frame.to_local(wo);
            if wo_local.z == 0.0 {
                return None;
            }
            (frame, wo_local)
        };
        Some(LocalBsdf {
            bxdf: self.bxdf,
            flags,
            frame,
            ng: self.ng,
            wo: wo_local,
            go,
        })
    }

    /// The frame of [`Bsdf::at`] for `wo` (with `go` = wo·ng, finite and
    /// non-zero) where a shading normal or a tangent is present: `ns`
    /// tilted for `wo` (module doc), on `wo`'s side, and the tangent
    /// projected into its plane as the local x axis (Duff et al.'s frame
    /// when there is none, or it is parallel to the normal). Out of line:
    /// the bisection would otherwise make every caller of `at` carry its
    /// registers.
    #[inline(never)]
    fn oriented_frame(&self, wo: Vec3, go: f32) -> Frame {
        let side = go.signum();
        let n = if self.ns == self.ng {
            self.ns
        } else {
            side * tilt(side * self.ns, side * self.ng, wo)
        };
        match self
            .tangent
            .and_then(|t| (t - t.dot(n) * n).try_normalize())
        {
            Some(s) => Frame {
                s,
                t: n.cross(s),
                n,
            },
            None => Frame::from_normal(n),
        }
    }

    /// The shading normal actually used for `wo` (after the tilt), on
    /// `wo`'s side; None where the surface is black for `wo`.
    pub fn shading_normal_for(&self, wo: Vec3) -> Option<Vec3> {
        self.at(wo).map(|l| l.shading_normal())
    }

    /// [`LocalBsdf::eval_cos`] for `wo`: 0 where the surface is black
    /// for it. Builds the frame; prefer [`Bsdf::at`] for several
    /// queries with one `wo`.
    #[inline]
    pub fn eval_cos(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> Rgb {
        self.at(wo)
            .map_or(Rgb::BLACK, |local| local.eval_cos(wi, mode))
    }

    /// [`LocalBsdf::pdf`] for `wo` (0 where the surface is black for it).
    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> f32 {
        self.at(wo).map_or(0.0, |local| local.pdf(wi, mode))
    }

    /// [`LocalBsdf::sample`] for `wo` (None where the surface is black
    /// for it).
    #[inline]
    pub fn sample(&self, wo: Vec3, uc: f32, u: Vec2, mode: TransportMode) -> Option<BsdfSample> {
        self.at(wo)?.sample(uc, u, mode)
    }
}

impl<'a> LocalBsdf<'a> {
    /// The BxDF.
    pub fn bxdf(&self) -> &'a Bxdf {
        self.bxdf
    }

    /// The kinds of scattering the BxDF can produce.
    #[inline]
    pub fn flags(&self) -> BxdfFlags {
        self.flags
    }

    /// Whether light sampling and MIS apply (a diffuse or glossy part).
    #[inline]
    pub fn has_non_specular(&self) -> bool {
        self.flags.has_non_specular()
    }

    /// The shading normal used for ωo (after the tilt), on ωo's side.
    pub fn shading_normal(&self) -> Vec3 {
        self.frame.n * self.go.signum()
    }

    /// The geometric-side test for a local pair, and the cosine factor:
    /// |wi_l.z| in radiance mode, |wo_l.z||wi·ng|/|wo·ng| in importance
    /// mode. 0 when the sides disagree.
    #[inline]
    fn cos_factor(&self, wi_local: Vec3, gi: f32, mode: TransportMode) -> f32 {
        if gi == 0.0 || wi_local.z == 0.0 || !gi.is_finite() {
            return 0.0;
        }
        let geometric_reflection = self.go * gi > 0.0;
        let shading_reflection = self.wo.z * wi_local.z > 0.0;
        if geometric_reflection != shading_reflection {
            return 0.0;
        }
        match mode {
            TransportMode::Radiance => wi_local.z.abs(),
            TransportMode::Importance => self.wo.z.abs() * gi.abs() / self.go.abs(),
        }
    }

    /// f(ωo, ωi)·|ωi·ns| in radiance mode (the adjoint, corrected, in
    /// importance mode) for the world direction `wi`; 0 for delta lobes.
    #[inline]
    pub fn eval_cos(&self, wi: Vec3, mode: TransportMode) -> Rgb {
        let wi_local = self.frame.to_local(wi);
        let c = self.cos_factor(wi_local, wi.dot(self.ng), mode);
        if c == 0.0 {
            return Rgb::BLACK;
        }
        self.bxdf.eval(self.wo, wi_local, mode) * c
    }

    /// The density of [`LocalBsdf::sample`] per steradian of the world
    /// direction `wi`.
    #[inline]
    pub fn pdf(&self, wi: Vec3, mode: TransportMode) -> f32 {
        let wi_local = self.frame.to_local(wi);
        if self.cos_factor(wi_local, wi.dot(self.ng), mode) == 0.0 {
            return 0.0;
        }
        self.bxdf.pdf(self.wo, wi_local, mode)
    }

    /// ([`LocalBsdf::eval_cos`], [`LocalBsdf::pdf`]) of `wi` from one
    /// projection, one side test and one BxDF evaluation
    /// ([`Bxdf::eval_pdf`]); the same values as the two calls.
    #[inline]
    pub fn eval_pdf(&self, wi: Vec3, mode: TransportMode) -> (Rgb, f32) {
        let wi_local = self.frame.to_local(wi);
        let c = self.cos_factor(wi_local, wi.dot(self.ng), mode);
        if c == 0.0 {
            return (Rgb::BLACK, 0.0);
        }
        let (f, pdf) = self.bxdf.eval_pdf(self.wo, wi_local, mode);
        (f * c, pdf)
    }

    /// Whether the BxDF is one Lambert lobe (what
    /// [`LocalBsdf::lambert_view`] needs), without building the view.
    #[inline]
    pub fn is_lambert(&self) -> bool {
        matches!(self.bxdf, Bxdf::Lobe(Lobe::Lambert(_)))
    }

    /// What [`LocalBsdf::eval_pdf`] reads when the BxDF is one Lambert
    /// lobe (`None` otherwise), for kernels that evaluate many receivers
    /// at once with the same operations (`integrator::vertex_lanes`).
    #[inline]
    pub fn lambert_view(&self) -> Option<LambertView> {
        match self.bxdf {
            Bxdf::Lobe(Lobe::Lambert(l)) => Some(LambertView {
                f: l.f(),
                s: self.frame.s,
                t: self.frame.t,
                n: self.frame.n,
                ng: self.ng,
                go: self.go,
                wo_z: self.wo.z,
            }),
            _ => None,
        }
    }

    /// Samples ωi, `uc` and `u` as for [`Bxdf::sample`]. None where the
    /// BxDF gives no sample or the geometric-side test rejects it.
    #[inline]
    pub fn sample(&self, uc: f32, u: Vec2, mode: TransportMode) -> Option<BsdfSample> {
        let s = self.bxdf.sample(self.wo, uc, u, mode)?;
        let wi = self.frame.to_world(s.wi);
        let c = self.cos_factor(s.wi, wi.dot(self.ng), mode);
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

/// Whether `a` and `b` have the same bits (`==` without the float
/// comparisons' special cases for ±0 and NaN).
#[inline]
fn same_bits(a: Vec3, b: Vec3) -> bool {
    a.to_array().map(f32::to_bits) == b.to_array().map(f32::to_bits)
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
