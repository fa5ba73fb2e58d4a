//! Choosing one light per shading point (PBRT 4e §12.6).
//!
//! - `Uniform`: each of n lights with probability 1/n;
//! - `Power` (default): probability ∝ Φ (the average of the channels of
//!   [`super::Light::power`], as pbrt-v4's `PowerLightSampler`), through an
//!   alias table (O(1) per sample). Lights of zero power are never chosen;
//!   if every light has zero power the choice falls back to uniform.
//!
//! With a single light there is no table at all: it is chosen with
//! probability 1 and `u` passes through unchanged. Directional and
//! infinite lights must have their scene bounds set (`preprocess`) before
//! the selector is built, since their power depends on them.

use super::{Light, LightError};
use crate::lanes::{F8, LANES};
use crate::sampling::{AliasTable, ONE_MINUS_EPSILON};

/// Which light-selection strategy a scene uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LightSelection {
    /// Every light equally likely.
    Uniform,
    /// Proportional to emitted power.
    #[default]
    Power,
}

/// A chosen light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SelectedLight {
    /// Index into the light list.
    pub index: usize,
    /// Probability of that choice.
    pub pmf: f32,
    /// The unused part of `u`, rescaled to [0, 1).
    pub u_remapped: f32,
}

/// The tag is an explicit byte (`repr(u8)`), as [`Light`]'s: read
/// directly rather than decoded from a niche of the table's `Vec`.
#[derive(Clone, Debug, PartialEq)]
#[repr(u8)]
enum Strategy {
    Empty,
    Single,
    Uniform(usize),
    Power(AliasTable),
}

/// Eight chosen lights, one per lane ([`LightSelector::pick_lanes`]):
/// [`SelectedLight`]'s index (a u32: a scene has fewer than 2³² lights)
/// and probability.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightPicks {
    /// Indices into the light list.
    pub index: [u32; LANES],
    /// Probabilities of those choices.
    pub pmf: F8,
}

/// The uniform choice among `n` lights for u: ⌊u·n⌋ (at most n − 1), and
/// u·n.
#[inline(always)]
fn uniform_index(u: f32, n: usize) -> (usize, f64) {
    let scaled = f64::from(u) * n as f64;
    ((scaled as usize).min(n - 1), scaled)
}

/// Picks a light by the scene's [`LightSelection`].
#[derive(Clone, Debug, PartialEq)]
pub struct LightSelector {
    strategy: Strategy,
}

impl LightSelector {
    /// The selector over `lights` (powers are read once, here).
    pub fn new(selection: LightSelection, lights: &[Light]) -> Result<Self, LightError> {
        let strategy = match (lights.len(), selection) {
            (0, _) => Strategy::Empty,
            (1, _) => Strategy::Single,
            (n, LightSelection::Uniform) => Strategy::Uniform(n),
            (n, LightSelection::Power) => {
                let weights: Vec<f32> = lights
                    .iter()
                    .map(|l| l.power().average().min(f32::MAX))
                    .collect();
                if weights.iter().all(|&w| w == 0.0) {
                    Strategy::Uniform(n)
                } else {
                    Strategy::Power(AliasTable::new(&weights)?)
                }
            }
        };
        Ok(Self { strategy })
    }

    /// Number of lights.
    pub fn len(&self) -> usize {
        match &self.strategy {
            Strategy::Empty => 0,
            Strategy::Single => 1,
            Strategy::Uniform(n) => *n,
            Strategy::Power(t) => t.len(),
        }
    }

    /// Whether there is no light to choose.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Whether a table is used (false for zero or one light, and uniform).
    pub fn has_table(&self) -> bool {
        matches!(self.strategy, Strategy::Power(_))
    }

    /// A light for u ∈ [0, 1); None without lights.
    #[inline]
    pub fn sample(&self, u: f32) -> Option<SelectedLight> {
        match &self.strategy {
            Strategy::Empty => None,
            Strategy::Single => Some(SelectedLight {
                index: 0,
                pmf: 1.0,
                u_remapped: u,
            }),
            Strategy::Uniform(n) => {
                let (index, scaled) = uniform_index(u, *n);
                Some(SelectedLight {
                    index,
                    pmf: 1.0 / *n as f32,
                    u_remapped: ((scaled - index as f64) as f32).clamp(0.0, ONE_MINUS_EPSILON),
                })
            }
            Strategy::Power(table) => table.sample(u).map(|s| SelectedLight {
                index: s.index,
                pmf: s.pmf,
                u_remapped: s.u_remapped,
            }),
        }
    }

    /// [`LightSelector::sample`]'s choice for each lane of `u`: lane i
    /// gets the index and probability that `sample(u.0[i])` gives, bit for
    /// bit, the Power strategy's alias picks made eight at a time
    /// ([`AliasTable::sample_lanes`]). The remapped part of u is not
    /// computed: the batched path tracer, the caller, draws its point on
    /// the light from other dimensions. None without lights.
    #[inline(always)]
    pub fn pick_lanes(&self, u: F8) -> Option<LightPicks> {
        match &self.strategy {
            Strategy::Empty => None,
            Strategy::Single => Some(LightPicks {
                index: [0; LANES],
                pmf: F8::splat(1.0),
            }),
            Strategy::Uniform(n) => Some(LightPicks {
                index: std::array::from_fn(|i| uniform_index(u.0[i], *n).0 as u32),
                pmf: F8::splat(1.0 / *n as f32),
            }),
            Strategy::Power(table) => table.sample_lanes(u).map(|s| LightPicks {
                index: s.index,
                pmf: s.pmf,
            }),
        }
    }

    /// Probability of choosing light `index` (0 out of range).
    #[inline]
    pub fn pmf(&self, index: usize) -> f32 {
        match &self.strategy {
            Strategy::Empty => 0.0,
            Strategy::Single => f32::from(u8::from(index == 0)),
            Strategy::Uniform(n) if index < *n => 1.0 / *n as f32,
            Strategy::Uniform(_) => 0.0,
            Strategy::Power(table) => table.pmf(index),
        }
    }
}
