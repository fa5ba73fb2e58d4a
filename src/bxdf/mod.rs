//! BxDFs: the scattering models of surfaces, and [`Bsdf`], which places one
//! at a shading point.
//!
//! # Conventions (pbrt-v4 / Mitsuba 3)
//!
//! - **Local shading frame**: every [`Bxdf`] works in a frame whose z axis
//!   is the shading normal, so cos θ = `w.z`, sin²θ = `w.x² + w.y²`. The
//!   outer side of the surface is +z; a dielectric's relative index
//!   η = η_inside / η_outside refers to the −z side as "inside".
//! - **Directions point away from the surface**: `wo` towards the viewer
//!   (the previous path vertex), `wi` towards the light (the next vertex),
//!   both unit vectors.
//! - **`eval(wo, wi, mode)` returns f(wo, wi)** in sr⁻¹, *without* the
//!   cosine factor |cos θi|; it is 0 for delta lobes.
//! - **`sample(wo, uc, u, mode)` returns [`BxdfSample`]** with `f` (not
//!   f/pdf, as pbrt-v4) and `pdf`. For a non-delta lobe `pdf` is a density
//!   per steradian of `wi`, and `f`, `pdf` equal `eval(wo, wi)`,
//!   `pdf(wo, wi)`. For a delta lobe (`flags` contains
//!   [`BxdfFlags::SPECULAR`]) `pdf` is the discrete probability of choosing
//!   that lobe and `f` is the value for which `f · |cos θi| / pdf` is the
//!   path weight, as in pbrt; integrators skip MIS and light sampling for
//!   such samples. `uc` ∈ [0, 1) picks a lobe (reflection vs transmission,
//!   mixture component), `u` ∈ [0, 1)² the direction — one 1-D and one 2-D
//!   dimension in the sampler's contract. `None` means no sample (the
//!   direction fell below the horizon, or the lobe is black there): the
//!   path ends, and that mass is simply missing from `pdf`'s integral.
//! - **`pdf(wo, wi, mode)`** is the density of `sample`'s `wi` per
//!   steradian, 0 for delta lobes. It integrates over the sphere to the
//!   probability that `sample` returns a non-delta direction (≤ 1).
//! - **[`TransportMode`]** says whether the path carries radiance from the
//!   camera (the usual case) or importance from a light (a light tracer):
//!   refraction scales radiance by 1/η² and importance not at all (Veach
//!   1997, §5.2).
//!
//! Models are closed enums with `match` dispatch — [`Lobe`] for a single
//! model, [`Bxdf`] for a lobe or a [`Mixture`] — so the per-shading-point
//! path has no trait objects and no allocation. Constructors validate their
//! parameters and return [`BxdfError`], naming the parameter, so a scene
//! loader reports bad input instead of rendering NaN.
//!
//! Parameters, units and the OBJ/MTL mapping are in `docs/materials.md`;
//! design notes in `src/bxdf/README.md`.

mod ashikhmin_shirley;
mod bsdf;
mod dielectric;
mod fresnel;
mod lambert;
pub mod microfacet;
mod mixture;
mod specular;

pub use ashikhmin_shirley::AshikhminShirley;
pub use bsdf::{Bsdf, BsdfSample, LambertView, LocalBsdf, Sidedness};
pub use dielectric::SmoothDielectric;
pub use fresnel::{Fresnel, Metal, fresnel_complex, fresnel_dielectric, fresnel_schlick};
pub use lambert::Lambert;
pub use microfacet::{
    AnisotropicPhong, Blinn, Masking, MicrofacetDistribution, MicrofacetReflection,
    RoughDielectric, RoughnessMapping, TrowbridgeReitz,
};
pub use mixture::{MAX_COMPONENTS, Mixture};
pub use specular::SpecularReflection;

use crate::color::Rgb;
use glam::{Vec2, Vec3};

/// Which quantity a path carries, for the non-symmetric parts of
/// scattering (refraction; shading normals in [`Bsdf`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum TransportMode {
    /// Camera paths: radiance flows from `wi` to `wo`. Refraction scales
    /// it by 1/η'² (η' the relative index across the interface along the
    /// path), because radiance is flux per projected solid angle and the
    /// solid angle is compressed by η'² (Veach 1997, §5.2; PBRT 4e §9.5.2).
    #[default]
    Radiance,
    /// Light paths: importance (or flux in a particle tracer) flows from
    /// `wo` to `wi`; no 1/η'² factor.
    Importance,
}

/// What kind of scattering a lobe or a sample is: a set of bits.
#[derive(Clone, Copy, Default, PartialEq, Eq, Hash)]
pub struct BxdfFlags(u8);

impl BxdfFlags {
    /// No scattering (a black BxDF).
    pub const NONE: BxdfFlags = BxdfFlags(0);
    /// Scatters into the hemisphere of `wo`.
    pub const REFLECTION: BxdfFlags = BxdfFlags(1);
    /// Scatters into the opposite hemisphere.
    pub const TRANSMISSION: BxdfFlags = BxdfFlags(2);
    /// A broad lobe (Lambert).
    pub const DIFFUSE: BxdfFlags = BxdfFlags(4);
    /// A non-delta lobe narrower than diffuse (microfacets).
    pub const GLOSSY: BxdfFlags = BxdfFlags(8);
    /// A delta lobe: a single direction, f and pdf are Dirac deltas.
    pub const SPECULAR: BxdfFlags = BxdfFlags(16);
    /// Diffuse reflection.
    pub const DIFFUSE_REFLECTION: BxdfFlags = BxdfFlags(1 | 4);
    /// Glossy reflection.
    pub const GLOSSY_REFLECTION: BxdfFlags = BxdfFlags(1 | 8);
    /// Glossy transmission.
    pub const GLOSSY_TRANSMISSION: BxdfFlags = BxdfFlags(2 | 8);
    /// Specular (delta) reflection.
    pub const SPECULAR_REFLECTION: BxdfFlags = BxdfFlags(1 | 16);
    /// Specular (delta) transmission.
    pub const SPECULAR_TRANSMISSION: BxdfFlags = BxdfFlags(2 | 16);

    /// The union of two sets.
    pub const fn union(self, other: BxdfFlags) -> BxdfFlags {
        BxdfFlags(self.0 | other.0)
    }

    /// Whether every bit of `other` is set.
    pub const fn contains(self, other: BxdfFlags) -> bool {
        self.0 & other.0 == other.0
    }

    /// Whether any bit of `other` is set.
    pub const fn intersects(self, other: BxdfFlags) -> bool {
        self.0 & other.0 != 0
    }

    /// No bit set.
    pub const fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// Has a reflection part.
    pub const fn is_reflective(self) -> bool {
        self.intersects(BxdfFlags::REFLECTION)
    }

    /// Has a transmission part.
    pub const fn is_transmissive(self) -> bool {
        self.intersects(BxdfFlags::TRANSMISSION)
    }

    /// Has a delta part.
    pub const fn is_specular(self) -> bool {
        self.intersects(BxdfFlags::SPECULAR)
    }

    /// Has a non-delta part (diffuse or glossy): light sampling and MIS
    /// apply to it.
    pub const fn has_non_specular(self) -> bool {
        self.intersects(BxdfFlags(4 | 8))
    }

    /// The raw bits.
    pub const fn bits(self) -> u8 {
        self.0
    }
}

impl std::ops::BitOr for BxdfFlags {
    type Output = BxdfFlags;
    fn bitor(self, o: BxdfFlags) -> BxdfFlags {
        self.union(o)
    }
}

impl std::fmt::Debug for BxdfFlags {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let names = [
            (BxdfFlags::REFLECTION, "REFLECTION"),
            (BxdfFlags::TRANSMISSION, "TRANSMISSION"),
            (BxdfFlags::DIFFUSE, "DIFFUSE"),
            (BxdfFlags::GLOSSY, "GLOSSY"),
            (BxdfFlags::SPECULAR, "SPECULAR"),
        ];
        let set: Vec<&str> = names
            .iter()
            .filter(|(b, _)| self.intersects(*b))
            .map(|(_, n)| *n)
            .collect();
        if set.is_empty() {
            write!(f, "BxdfFlags(NONE)")
        } else {
            write!(f, "BxdfFlags({})", set.join(" | "))
        }
    }
}

/// A sampled scattering direction (see the module doc for the meaning of
/// `f` and `pdf` for delta lobes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BxdfSample {
    /// The sampled direction, unit length, local frame.
    pub wi: Vec3,
    /// f(wo, wi) in sr⁻¹ (cosine not included).
    pub f: Rgb,
    /// Density per steradian of `wi`, or the discrete probability of a
    /// delta lobe.
    pub pdf: f32,
    /// The kind of lobe sampled.
    pub flags: BxdfFlags,
    /// The relative index of refraction η' crossed by the path: η (or
    /// 1/η when leaving the inside) for transmission, 1 for reflection
    /// (pbrt-v4's `etap`; integrators track Π η'² for Russian roulette).
    pub eta: f32,
}

impl BxdfSample {
    /// Whether the sample is from a delta lobe.
    pub fn is_specular(&self) -> bool {
        self.flags.is_specular()
    }

    /// The Monte Carlo weight f · |cos θi| / pdf (0 if pdf is 0).
    pub fn weight(&self) -> Rgb {
        if self.pdf > 0.0 {
            self.f * (self.wi.z.abs() / self.pdf)
        } else {
            Rgb::BLACK
        }
    }
}

/// Why a BxDF parameter was refused.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum BxdfError {
    /// A scalar parameter is outside its valid range (or NaN).
    #[error("{name} = {value} is outside its valid range {range}")]
    InvalidParameter {
        /// Parameter name, as in `docs/materials.md`.
        name: &'static str,
        /// The value.
        value: f32,
        /// The valid range, as text.
        range: &'static str,
    },
    /// A colour parameter has a channel outside its valid range (or NaN).
    #[error("{name} = ({}, {}, {}) has a channel outside {range}", value.r, value.g, value.b)]
    InvalidColor {
        /// Parameter name, as in `docs/materials.md`.
        name: &'static str,
        /// The value.
        value: Rgb,
        /// The valid range of each channel, as text.
        range: &'static str,
    },
    /// A mixture needs 1 to [`MAX_COMPONENTS`] components.
    #[error("a mixture takes 1 to {max} components, got {count}")]
    MixtureSize {
        /// Components given (after flattening nested mixtures).
        count: usize,
        /// The limit.
        max: usize,
    },
}

/// A scalar parameter that must satisfy `ok`.
pub(crate) fn check(
    name: &'static str,
    value: f32,
    range: &'static str,
    ok: impl Fn(f32) -> bool,
) -> Result<f32, BxdfError> {
    if value.is_finite() && ok(value) {
        Ok(value)
    } else {
        Err(BxdfError::InvalidParameter { name, value, range })
    }
}

/// A reflectance-like colour: every channel finite and in [0, 1].
pub(crate) fn check_unit_color(name: &'static str, value: Rgb) -> Result<Rgb, BxdfError> {
    let ok = |c: f32| c.is_finite() && (0.0..=1.0).contains(&c);
    if ok(value.r) && ok(value.g) && ok(value.b) {
        Ok(value)
    } else {
        Err(BxdfError::InvalidColor {
            name,
            value,
            range: "[0, 1]",
        })
    }
}

/// Whether `a` and `b` lie strictly on the same side of the z = 0 plane.
#[inline]
pub fn same_hemisphere(a: Vec3, b: Vec3) -> bool {
    a.z * b.z > 0.0
}

/// The mirror direction of `wo` about the unit normal `n`: 2(wo·n)n − wo.
#[inline]
pub fn reflect(wo: Vec3, n: Vec3) -> Vec3 {
    2.0 * wo.dot(n) * n - wo
}

/// The refracted direction of `wi` through a surface with unit normal `n`
/// and relative index `eta` = η on the side opposite `n` / η on the side
/// of `n` (Snell's law, PBRT 4e §9.3.2). If `wi` is on the side opposite
/// `n`, the interface is seen from the inside and 1/η is used. Returns the
/// transmitted direction (unit, on the other side) and the relative index
/// η' actually crossed, or `None` on total internal reflection.
#[inline]
pub fn refract(wi: Vec3, n: Vec3, eta: f32) -> Option<(Vec3, f32)> {
    let mut cos_i = wi.dot(n);
    let (mut eta, mut n) = (eta, n);
    if cos_i < 0.0 {
        eta = 1.0 / eta;
        cos_i = -cos_i;
        n = -n;
    }
    let sin2_i = ((1.0 - cos_i) * (1.0 + cos_i)).max(0.0);
    let sin2_t = sin2_i / (eta * eta);
    if sin2_t >= 1.0 {
        return None;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    let wt = -wi / eta + (cos_i / eta - cos_t) * n;
    Some((wt, eta))
}

/// Mirrors a direction through the z = 0 plane.
#[inline]
pub(crate) fn flip_z(w: Vec3) -> Vec3 {
    Vec3::new(w.x, w.y, -w.z)
}

/// A single scattering model. All are reflection models that work on both
/// sides of the local frame (mirrored into the upper hemisphere when `wo`
/// is below it), except the dielectrics, for which the sides differ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Lobe {
    /// Lambertian diffuse reflection.
    Lambert(Lambert),
    /// Perfect specular reflection (mirror, smooth conductor).
    Specular(SpecularReflection),
    /// Smooth dielectric (glass): specular reflection and refraction.
    Dielectric(SmoothDielectric),
    /// Torrance–Sparrow microfacet reflection (Blinn, Ashikhmin–Shirley
    /// anisotropic Phong, GGX).
    Microfacet(MicrofacetReflection),
    /// Rough dielectric: GGX microfacet reflection and refraction.
    RoughDielectric(RoughDielectric),
    /// Ashikhmin–Shirley coupled diffuse substrate and glossy coat.
    AshikhminShirley(AshikhminShirley),
}

macro_rules! dispatch {
    ($self:expr, $l:ident => $body:expr) => {
        match $self {
            Lobe::Lambert($l) => $body,
            Lobe::Specular($l) => $body,
            Lobe::Dielectric($l) => $body,
            Lobe::Microfacet($l) => $body,
            Lobe::RoughDielectric($l) => $body,
            Lobe::AshikhminShirley($l) => $body,
        }
    };
}

impl Lobe {
    /// f(wo, wi) in sr⁻¹, without the cosine; 0 for delta lobes.
    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> Rgb {
        dispatch!(self, l => l.eval(wo, wi, mode))
    }

    /// Samples `wi` given `wo` (see the module doc). Always inlined, as
    /// [`Lobe::eval_pdf`]: the dispatch is a jump, and a call with the
    /// sample returned through memory cost as much as Lambert's sampling.
    #[inline(always)]
    pub fn sample(&self, wo: Vec3, uc: f32, u: Vec2, mode: TransportMode) -> Option<BxdfSample> {
        dispatch!(self, l => l.sample(wo, uc, u, mode))
    }

    /// Density of [`Lobe::sample`] per steradian of `wi`; 0 for delta lobes.
    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> f32 {
        dispatch!(self, l => l.pdf(wo, wi, mode))
    }

    /// (`eval`, `pdf`) of one pair, bit for bit the two calls' values.
    /// The models whose two functions share work (the hemisphere test;
    /// the half vector and the smooth-limit test of the microfacet
    /// models) compute it once; the delta lobes skip both.
    #[inline(always)]
    pub fn eval_pdf(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> (Rgb, f32) {
        match self {
            Lobe::Lambert(l) => l.eval_pdf(wo, wi),
            Lobe::Microfacet(l) => l.eval_pdf(wo, wi),
            Lobe::RoughDielectric(l) => l.eval_pdf(wo, wi, mode),
            Lobe::Specular(_) | Lobe::Dielectric(_) => (Rgb::BLACK, 0.0),
            Lobe::AshikhminShirley(l) => (l.eval(wo, wi, mode), l.pdf(wo, wi, mode)),
        }
    }

    /// The kinds of scattering this lobe can produce.
    #[inline]
    pub fn flags(&self) -> BxdfFlags {
        dispatch!(self, l => l.flags())
    }

    /// A cheap colour summary at normal incidence — the reflectance (plus
    /// transmittance) parameters times the normal-incidence Fresnel term.
    /// For albedo AOVs and mixture weights; it is *not* the directional
    /// albedo ∫ f cos θi dωi, which the tests measure.
    pub fn nominal_albedo(&self) -> Rgb {
        dispatch!(self, l => l.nominal_albedo())
    }
}

/// A surface's scattering model: one [`Lobe`] or a [`Mixture`] of up to
/// [`MAX_COMPONENTS`] lobes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bxdf {
    /// A single model.
    Lobe(Lobe),
    /// A weighted choice among models, f the sum (see [`Mixture`]).
    Mixture(Mixture),
}

impl Bxdf {
    /// f(wo, wi) in sr⁻¹, without the cosine; 0 for delta lobes.
    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> Rgb {
        match self {
            Bxdf::Lobe(l) => l.eval(wo, wi, mode),
            Bxdf::Mixture(m) => m.eval(wo, wi, mode),
        }
    }

    /// Samples `wi` given `wo`, with `uc` for the lobe choice and `u` for
    /// the direction (see the module doc for `f` and `pdf`).
    #[inline]
    pub fn sample(&self, wo: Vec3, uc: f32, u: Vec2, mode: TransportMode) -> Option<BxdfSample> {
        match self {
            Bxdf::Lobe(l) => l.sample(wo, uc, u, mode),
            Bxdf::Mixture(m) => m.sample(wo, uc, u, mode),
        }
    }

    /// Density of [`Bxdf::sample`] per steradian of `wi`; 0 for delta
    /// lobes.
    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> f32 {
        match self {
            Bxdf::Lobe(l) => l.pdf(wo, wi, mode),
            Bxdf::Mixture(m) => m.pdf(wo, wi, mode),
        }
    }

    /// (`eval`, `pdf`) of one pair in one call, the same values as the
    /// two calls: next-event estimation with MIS needs both for every
    /// light sample (pbrt-v4 calls `f` and `PDF`; Mitsuba 3 has
    /// `eval_pdf` for the shared work).
    #[inline]
    pub fn eval_pdf(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> (Rgb, f32) {
        match self {
            Bxdf::Lobe(l) => l.eval_pdf(wo, wi, mode),
            Bxdf::Mixture(m) => m.eval_pdf(wo, wi, mode),
        }
    }

    /// The kinds of scattering this BxDF can produce.
    #[inline]
    pub fn flags(&self) -> BxdfFlags {
        match self {
            Bxdf::Lobe(l) => l.flags(),
            Bxdf::Mixture(m) => m.flags(),
        }
    }

    /// Whether any part is diffuse or glossy: only then do light sampling
    /// and MIS apply.
    pub fn has_non_specular(&self) -> bool {
        self.flags().has_non_specular()
    }

    /// Whether every part is a delta lobe.
    pub fn is_specular_only(&self) -> bool {
        let f = self.flags();
        f.is_specular() && !f.has_non_specular()
    }

    /// See [`Lobe::nominal_albedo`]; a mixture sums its components'.
    pub fn nominal_albedo(&self) -> Rgb {
        match self {
            Bxdf::Lobe(l) => l.nominal_albedo(),
            Bxdf::Mixture(m) => m.nominal_albedo(),
        }
    }
}

macro_rules! impl_from_model {
    ($($t:ident),*) => {$(
        impl From<$t> for Lobe {
            fn from(m: $t) -> Lobe {
                Lobe::$t(m)
            }
        }
        impl From<$t> for Bxdf {
            fn from(m: $t) -> Bxdf {
                Bxdf::Lobe(Lobe::$t(m))
            }
        }
    )*};
}

impl_from_model!(Lambert, AshikhminShirley, RoughDielectric);

impl From<SpecularReflection> for Lobe {
    fn from(m: SpecularReflection) -> Lobe {
        Lobe::Specular(m)
    }
}
impl From<SpecularReflection> for Bxdf {
    fn from(m: SpecularReflection) -> Bxdf {
        Bxdf::Lobe(Lobe::Specular(m))
    }
}
impl From<SmoothDielectric> for Lobe {
    fn from(m: SmoothDielectric) -> Lobe {
        Lobe::Dielectric(m)
    }
}
impl From<SmoothDielectric> for Bxdf {
    fn from(m: SmoothDielectric) -> Bxdf {
        Bxdf::Lobe(Lobe::Dielectric(m))
    }
}
impl From<MicrofacetReflection> for Lobe {
    fn from(m: MicrofacetReflection) -> Lobe {
        Lobe::Microfacet(m)
    }
}
impl From<MicrofacetReflection> for Bxdf {
    fn from(m: MicrofacetReflection) -> Bxdf {
        Bxdf::Lobe(Lobe::Microfacet(m))
    }
}
impl From<Lobe> for Bxdf {
    fn from(l: Lobe) -> Bxdf {
        Bxdf::Lobe(l)
    }
}
impl From<Mixture> for Bxdf {
    fn from(m: Mixture) -> Bxdf {
        Bxdf::Mixture(m)
    }
}
