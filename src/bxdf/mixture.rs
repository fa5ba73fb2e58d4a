//! Mixtures of BxDFs: several lobes at one surface point.

use super::{Bxdf, BxdfError, BxdfFlags, BxdfSample, Lambert, Lobe, TransportMode};
use crate::color::Rgb;
use crate::sampling::ONE_MINUS_EPSILON;
use glam::{Vec2, Vec3};

/// The most lobes a [`Mixture`] holds (a fixed array: no allocation per
/// shading point).
pub const MAX_COMPONENTS: usize = 4;

/// The "multiple BxDFs" construction (PBRT 1e §10.1 `BSDF`, PBRT 3e
/// §14.1.6 `BSDF::Sample_f`): a surface whose BxDF is the *sum* of its
/// lobes, f = Σ fᵢ (e.g. OBJ's Lambert `Kd` + Blinn `Ks`), sampled by
/// picking lobe i with probability wᵢ (`uc`, remapped to [0, 1) for the
/// lobe's own choice) and sampling it:
///
/// - a non-delta sample returns f = Σⱼ fⱼ(ωo, ωi) over the non-delta
///   lobes and pdf = Σⱼ wⱼ pdfⱼ(ωo, ωi) — the density of the whole
///   one-sample mixture, which is what `pdf` returns, so MIS sees the
///   actual strategy;
/// - a delta sample returns that lobe's f and wᵢ·pᵢ (the probability of
///   choosing it), flagged SPECULAR.
///
/// The weights are selection probabilities only: they do not scale f,
/// so the sum's energy is the lobes' total (keep Σ albedos ≤ 1, as the
/// OBJ mapping does). Any weights > 0 give an unbiased estimator; weights
/// ∝ each lobe's contribution minimise variance. [`Mixture::new`] uses
/// each lobe's [`Lobe::nominal_albedo`] (average over channels), floored
/// at 5% of the largest so no lobe is starved; [`Mixture::with_weights`]
/// takes them explicitly. Either way they are normalised to sum to 1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mixture {
    lobes: [Lobe; MAX_COMPONENTS],
    weights: [f32; MAX_COMPONENTS],
    len: usize,
    /// The union of the lobes' flags ([`Mixture::flags`]), formed once:
    /// every shading point asks for it.
    flags: BxdfFlags,
}

impl Mixture {
    /// The sum of `components` (1 to [`MAX_COMPONENTS`] after flattening
    /// nested mixtures), sampled with weights ∝ nominal albedo.
    pub fn new(components: &[Bxdf]) -> Result<Mixture, BxdfError> {
        let mut lobes = Vec::with_capacity(MAX_COMPONENTS);
        for c in components {
            match c {
                Bxdf::Lobe(l) => lobes.push(*l),
                Bxdf::Mixture(m) => lobes.extend_from_slice(m.lobes()),
            }
        }
        let albedo: Vec<f32> = lobes.iter().map(|l| l.nominal_albedo().average()).collect();
        let max = albedo.iter().copied().fold(0.0f32, f32::max);
        let weighted: Vec<(f32, Lobe)> = if max > 0.0 {
            lobes
                .iter()
                .zip(&albedo)
                .map(|(l, a)| (a.max(0.05 * max), *l))
                .collect()
        } else {
            lobes.iter().map(|l| (1.0, *l)).collect()
        };
        Self::with_weights(&weighted)
    }

    /// The sum of the lobes, lobe i chosen with probability
    /// wᵢ/Σw (each wᵢ finite and > 0).
    pub fn with_weights(components: &[(f32, Lobe)]) -> Result<Mixture, BxdfError> {
        if components.is_empty() || components.len() > MAX_COMPONENTS {
            return Err(BxdfError::MixtureSize {
                count: components.len(),
                max: MAX_COMPONENTS,
            });
        }
        let mut total = 0.0;
        for &(w, _) in components {
            super::check("weight", w, "(0, ∞)", |w| w > 0.0)?;
            total += w;
        }
        let filler = Lobe::Lambert(Lambert::new(Rgb::BLACK)?);
        let mut mixture = Mixture {
            lobes: [filler; MAX_COMPONENTS],
            weights: [0.0; MAX_COMPONENTS],
            len: components.len(),
            flags: BxdfFlags::NONE,
        };
        for (i, &(w, l)) in components.iter().enumerate() {
            mixture.lobes[i] = l;
            mixture.weights[i] = w / total;
            mixture.flags = mixture.flags | l.flags();
        }
        Ok(mixture)
    }

    /// The lobes.
    pub fn lobes(&self) -> &[Lobe] {
        &self.lobes[..self.len]
    }

    /// The normalised selection probabilities, one per lobe.
    pub fn weights(&self) -> &[f32] {
        &self.weights[..self.len]
    }

    fn components(&self) -> impl Iterator<Item = (f32, &Lobe)> {
        self.weights().iter().copied().zip(self.lobes())
    }

    /// Σ fᵢ over the non-delta lobes.
    pub fn eval(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> Rgb {
        self.components()
            .filter(|(_, l)| !l.flags().is_specular())
            .map(|(_, l)| l.eval(wo, wi, mode))
            .sum()
    }

    /// Picks a lobe by weight with `uc`, samples it (see the type doc).
    pub fn sample(&self, wo: Vec3, uc: f32, u: Vec2, mode: TransportMode) -> Option<BxdfSample> {
        // Choose lobe i: the last whose cumulative weight does not exceed uc.
        let mut start = 0.0;
        let mut chosen = self.len - 1;
        for (i, &w) in self.weights().iter().enumerate() {
            if uc < start + w || i == self.len - 1 {
                chosen = i;
                break;
            }
            start += w;
        }
        let w = self.weights[chosen];
        let uc_remapped = ((uc - start) / w).clamp(0.0, ONE_MINUS_EPSILON);
        let lobe = &self.lobes[chosen];
        let mut s = lobe.sample(wo, uc_remapped, u, mode)?;
        if s.flags.is_specular() {
            s.pdf *= w;
            return Some(s);
        }
        (s.f, s.pdf) = self.eval_pdf(wo, s.wi, mode);
        if s.pdf > 0.0 { Some(s) } else { None }
    }

    /// Σ wᵢ pdfᵢ over the non-delta lobes.
    pub fn pdf(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> f32 {
        self.components()
            .filter(|(_, l)| !l.flags().is_specular())
            .map(|(w, l)| w * l.pdf(wo, wi, mode))
            .sum()
    }

    /// (`eval`, `pdf`) in one pass over the lobes.
    pub fn eval_pdf(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> (Rgb, f32) {
        let mut f = Rgb::BLACK;
        let mut pdf = 0.0;
        for (w, l) in self.components() {
            if !l.flags().is_specular() {
                let (fl, pl) = l.eval_pdf(wo, wi, mode);
                f += fl;
                pdf += w * pl;
            }
        }
        (f, pdf)
    }

    /// The union of the lobes' flags.
    #[inline]
    pub fn flags(&self) -> BxdfFlags {
        self.flags
    }

    /// Σ of the lobes' nominal albedos.
    pub fn nominal_albedo(&self) -> Rgb {
        self.lobes().iter().map(|l| l.nominal_albedo()).sum()
    }
}
