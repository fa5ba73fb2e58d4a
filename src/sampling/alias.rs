//! Walker's alias method: O(1) sampling of a discrete distribution given by
//! weights (for light selection by power), built in O(n) by Vose's
//! algorithm.
//!
//! Each of the n bins holds a probability q_i and an alias a_i: pick a bin
//! uniformly, keep it with probability q_i, else take its alias. Vose's
//! construction scales the probabilities by n, then repeatedly pairs a bin
//! below 1 ("small") with one at or above 1 ("large"): the small bin keeps
//! its scaled probability as q and names the large one as alias; the large
//! one gives up 1 − q and is re-filed (A. J. Walker, "An efficient method
//! for generating discrete random variables with general distributions",
//! ACM TOMS 3(3), 1977; M. D. Vose, "A linear algorithm for generating
//! random numbers with a given distribution", IEEE TSE 17(9), 1991;
//! PBRT 4e §A.1). The construction runs in f64 so that the leftovers
//! pinned to q = 1 carry only rounding-level error.

use super::{ONE_MINUS_EPSILON, SamplingError, check_table};
use crate::lanes::{D8, F8, LANES};

/// 2⁵²: a float in [0, 2⁵²) plus it has its integer part in the low bits.
const TWO_POW_52: f64 = 4_503_599_627_370_496.0;

/// An alias table over n weights.
#[derive(Clone, Debug, PartialEq)]
pub struct AliasTable {
    bins: Vec<AliasBin>,
    /// `bins.len()` as f64.
    len_f64: f64,
    /// False when every weight is zero: nothing can be sampled.
    has_mass: bool,
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct AliasBin {
    /// Probability of keeping this bin once it is picked.
    q: f32,
    /// The bin taken otherwise.
    alias: u32,
    /// This bin's own probability w_i / Σw.
    pmf: f32,
    /// The alias's probability (a copy of its `pmf`): a sample reads the
    /// chosen index's probability from the bin it already loaded, not
    /// with a second, dependent load.
    alias_pmf: f32,
}

/// A sample of an [`AliasTable`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AliasSample {
    /// The chosen index.
    pub index: usize,
    /// Its probability w_i / Σw.
    pub pmf: f32,
    /// A fresh uniform sample in [0, 1) recovered from the unused part of u.
    pub u_remapped: f32,
}

impl AliasTable {
    /// The table for `weights` (non-negative, finite; at most 2³² entries).
    /// All-zero weights give a table that samples nothing.
    pub fn new(weights: &[f32]) -> Result<Self, SamplingError> {
        check_table(weights)?;
        let n = weights.len();
        let sum: f64 = weights.iter().map(|&w| f64::from(w)).sum();
        let mut bins: Vec<AliasBin> = (0..n)
            .map(|i| AliasBin {
                q: 0.0,
                alias: i as u32,
                pmf: 0.0,
                alias_pmf: 0.0,
            })
            .collect();
        if sum <= 0.0 {
            return Ok(Self {
                bins,
                len_f64: n as f64,
                has_mass: false,
            });
        }
        let pmf: Vec<f64> = weights.iter().map(|&w| f64::from(w) / sum).collect();
        // Scaled probabilities n·p_i, split into the two worklists.
        let mut scaled: Vec<f64> = pmf.iter().map(|p| p * n as f64).collect();
        let (mut small, mut large): (Vec<usize>, Vec<usize>) =
            (0..n).partition(|&i| scaled[i] < 1.0);
        while let (Some(&s), Some(&l)) = (small.last(), large.last()) {
            small.pop();
            large.pop();
            bins[s].q = scaled[s] as f32;
            bins[s].alias = l as u32;
            // The large bin gives up the 1 − q it covers in bin s.
            scaled[l] += scaled[s] - 1.0;
            if scaled[l] < 1.0 {
                small.push(l);
            } else {
                large.push(l);
            }
        }
        // Whatever remains is 1 up to rounding.
        for i in small.into_iter().chain(large) {
            bins[i].q = 1.0;
            bins[i].alias = i as u32;
        }
        for (bin, p) in bins.iter_mut().zip(pmf) {
            bin.pmf = p as f32;
        }
        let pmfs: Vec<f32> = bins.iter().map(|b| b.pmf).collect();
        for bin in &mut bins {
            bin.alias_pmf = pmfs[bin.alias as usize];
        }
        Ok(Self {
            bins,
            len_f64: n as f64,
            has_mass: true,
        })
    }

    /// Number of entries.
    pub fn len(&self) -> usize {
        self.bins.len()
    }

    /// Always false: a table has at least one entry.
    pub fn is_empty(&self) -> bool {
        self.bins.is_empty()
    }

    /// Probability of `index` (0 out of range or for all-zero weights).
    #[inline]
    pub fn pmf(&self, index: usize) -> f32 {
        self.bins.get(index).map_or(0.0, |b| b.pmf)
    }

    /// Samples an index with probability w_i / Σw in O(1); None if all
    /// weights are zero.
    ///
    /// u · n picks the bin and its fractional part decides bin or alias, so
    /// only 24 − log₂ n bits of u are left for that choice (ample for light
    /// selection; use a second sample for millions of entries).
    #[inline]
    pub fn sample(&self, u: f32) -> Option<AliasSample> {
        if !self.has_mass {
            return None;
        }
        let (offset, up) = self.locate(u);
        let (index, pmf, u_remapped) = keep_or_alias(offset, up, &self.bins[offset as usize]);
        Some(AliasSample {
            index: index as usize,
            pmf,
            u_remapped,
        })
    }

    /// [`AliasTable::sample`] of each lane of `u` (None if all weights
    /// are zero): lane i gets the index, probability and remapped sample
    /// that `sample(u.0[i])` gives, bit for bit. The same IEEE operations
    /// on [`crate::lanes`] types, each branch a select, so that each step
    /// is a few SIMD instructions for the eight lanes and their chains of
    /// f64 operations (the bin, the division) overlap
    /// (`integrator::vertex_lanes`); only the bins are loaded lane by
    /// lane.
    #[inline(always)]
    pub fn sample_lanes(&self, u: F8) -> Option<AliasLanes> {
        if !self.has_mass {
            return None;
        }
        let zero = D8::splat(0.0);
        let one = D8::splat(1.0);
        // `locate`: the bin `(scaled as u32).min(last)` is ⌊scaled⌋
        // clamped to [0, last] (NaN: 0), here clamped first (exact: last
        // is an integer) and truncated; its bits are those of
        // 2⁵² + bin, exact below 2⁵², whose low 32 are the bin.
        let scaled = u.to_f64() * D8::splat(self.len_f64);
        let last = D8::splat(f64::from((self.bins.len() - 1) as u32));
        let bin = D8::select(scaled.gt(last), last, scaled);
        let bin = D8::select(bin.gt(zero), bin, zero).trunc();
        let bits = (bin + D8::splat(TWO_POW_52)).to_bits();
        let offset: [u32; LANES] = std::array::from_fn(|i| bits[i] as u32);
        let up = scaled - bin;
        let up = D8::select(up.lt(zero), zero, up);
        let up = D8::select(up.gt(one), one, up);
        // `keep_or_alias`.
        let bins: [AliasBin; LANES] = std::array::from_fn(|i| self.bins[offset[i] as usize]);
        let q = F8(std::array::from_fn(|i| bins[i].q)).to_f64();
        let keep = up.lt(q);
        let num = D8::select(keep, up, up - q);
        let den = D8::select(keep, q, one - q);
        let remapped = (num / den).to_f32();
        let below_one = F8::splat(ONE_MINUS_EPSILON);
        let pmf = F8(std::array::from_fn(|i| bins[i].pmf));
        let alias_pmf = F8(std::array::from_fn(|i| bins[i].alias_pmf));
        Some(AliasLanes {
            index: std::array::from_fn(|i| (offset[i] & keep.0[i]) | (bins[i].alias & !keep.0[i])),
            pmf: F8::select(keep, pmf, alias_pmf),
            // `f32::min`: `ONE_MINUS_EPSILON` for NaN too.
            u_remapped: F8::select(remapped.lt(below_one), remapped, below_one),
        })
    }

    /// The bin that u ∈ [0, 1) picks, and u's position `up` ∈ [0, 1] in
    /// it: the first step of a sample. The bin fits a u32 (n ≤ 2³²), whose
    /// conversions to and from f64 are single instructions, unlike
    /// usize's.
    #[inline(always)]
    fn locate(&self, u: f32) -> (u32, f64) {
        let last = (self.bins.len() - 1) as u32;
        let scaled = f64::from(u) * self.len_f64;
        let offset = (scaled as u32).min(last);
        let up = (scaled - f64::from(offset)).clamp(0.0, 1.0);
        (offset, up)
    }
}

/// The second step of a sample: bin `offset` (its `bin`) is kept where
/// `up` < q, its alias taken otherwise; the index, its probability, and
/// `up` rescaled to [0, 1) within the part of the bin that chose it
/// (up/q, or (up − q)/(1 − q)). Selects, then one division: the same IEEE
/// operations as branching to one of the two divisions.
#[inline(always)]
fn keep_or_alias(offset: u32, up: f64, bin: &AliasBin) -> (u32, f32, f32) {
    let q = f64::from(bin.q);
    let keep = up < q;
    let (index, pmf) = if keep {
        (offset, bin.pmf)
    } else {
        (bin.alias, bin.alias_pmf)
    };
    let num = if keep { up } else { up - q };
    let den = if keep { q } else { 1.0 - q };
    (index, pmf, ((num / den) as f32).min(ONE_MINUS_EPSILON))
}

/// Eight samples of an [`AliasTable`], one per lane
/// ([`AliasTable::sample_lanes`]): [`AliasSample`]'s fields.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AliasLanes {
    /// The chosen indices.
    pub index: [u32; LANES],
    /// Their probabilities w_i / Σw.
    pub pmf: F8,
    /// The remapped samples in [0, 1).
    pub u_remapped: F8,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::float::{next_float_down, next_float_up};
    use crate::sampling::test_support::{CHI2_TEST_COUNT, EXTREME_U, uniform_points};
    use crate::stats::chi2::{ChiSquareTest, Line};

    /// Odd length, spread over six orders of magnitude, with zeros.
    const WEIGHTS: [f32; 15] = [
        3.0, 0.0, 1.0, 1e-3, 7.5, 0.0, 2.0, 2.0, 40.0, 1e-6, 0.5, 0.0, 11.0, 6.0, 0.25,
    ];

    #[test]
    fn bad_input_is_an_error() {
        assert_eq!(AliasTable::new(&[]), Err(SamplingError::Empty));
        assert_eq!(
            AliasTable::new(&[1.0, -1.0]),
            Err(SamplingError::InvalidValue {
                index: 1,
                value: -1.0
            })
        );
        assert!(AliasTable::new(&[f32::NAN]).is_err());
    }

    #[test]
    fn zero_weights_sample_nothing() {
        let t = AliasTable::new(&[0.0; 4]).unwrap();
        for u in EXTREME_U {
            assert_eq!(t.sample(u), None);
        }
        assert_eq!(t.pmf(2), 0.0);
    }

    #[test]
    fn single_entry_and_uniform_tables() {
        let one = AliasTable::new(&[5.0]).unwrap();
        for u in EXTREME_U {
            let s = one.sample(u).unwrap();
            assert_eq!((s.index, s.pmf), (0, 1.0));
            assert!((s.u_remapped - u).abs() < 1e-6);
        }
        let flat = AliasTable::new(&[1.0; 8]).unwrap();
        assert!((0..8).all(|i| flat.pmf(i) == 0.125));
    }

    /// The table's probabilities, recovered from the bins, equal the pmf.
    #[test]
    fn bins_reconstruct_the_pmf() {
        let t = AliasTable::new(&WEIGHTS).unwrap();
        let n = t.len() as f64;
        let mut mass = vec![0.0f64; t.len()];
        for (i, b) in t.bins.iter().enumerate() {
            mass[i] += f64::from(b.q) / n;
            mass[b.alias as usize] += (1.0 - f64::from(b.q)) / n;
        }
        let total: f64 = WEIGHTS.iter().map(|&w| f64::from(w)).sum();
        for (i, m) in mass.iter().enumerate() {
            let p = f64::from(WEIGHTS[i]) / total;
            assert!((m - p).abs() < 1e-7, "entry {i}: {m} vs {p}");
        }
    }

    #[test]
    fn samples_have_their_pmf_and_skip_zeros() {
        let t = AliasTable::new(&WEIGHTS).unwrap();
        for u in uniform_points(5000, 15)
            .into_iter()
            .map(|u| u.x)
            .chain(EXTREME_U)
        {
            let s = t.sample(u).unwrap();
            assert!(
                WEIGHTS[s.index] > 0.0,
                "u {u} chose zero weight {}",
                s.index
            );
            assert_eq!(s.pmf, t.pmf(s.index));
            assert!((0.0..1.0).contains(&s.u_remapped));
        }
    }

    /// Eight-lane batches of `us`, the last one padded with 0.
    fn batches(us: &[f32]) -> impl Iterator<Item = F8> + '_ {
        us.chunks(LANES)
            .map(|c| F8(std::array::from_fn(|i| c.get(i).copied().unwrap_or(0.0))))
    }

    /// The samples the lane form is compared on for table `t`: random
    /// values, the edges of [0, 1) and beyond (0, −0, the smallest
    /// subnormal, 1 − ε/2, 1, NaN, ±∞, negatives), and each bin's bounds
    /// k/n with their neighbouring floats.
    fn lane_test_samples(t: &AliasTable) -> Vec<f32> {
        let mut us: Vec<f32> = uniform_points(500, 3).into_iter().map(|u| u.x).collect();
        us.extend([
            0.0,
            -0.0,
            1e-45,
            ONE_MINUS_EPSILON,
            1.0,
            1.5,
            -0.25,
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
        ]);
        let n = t.len();
        for k in 0..=n {
            let b = k as f32 / n as f32;
            us.extend([b, next_float_up(b), next_float_down(b)]);
        }
        us
    }

    /// `sample_lanes` gives every lane what `sample` gives, bit for bit:
    /// tables with zero weights, one entry, equal and uneven weights.
    #[test]
    fn lanes_are_the_scalar_samples_bit_for_bit() {
        let uneven: Vec<f32> = (0..100).map(|i| ((i * 37) % 11) as f32).collect();
        let tables: [&[f32]; 5] = [
            &WEIGHTS,
            &[5.0],
            &[1.0; 8],
            &[0.0, 2.0, 0.0, 1e-30, 3.0],
            &uneven,
        ];
        for weights in tables {
            let t = AliasTable::new(weights).unwrap();
            let us = lane_test_samples(&t);
            for u in batches(&us) {
                let lanes = t.sample_lanes(u).unwrap();
                for i in 0..LANES {
                    let s = t.sample(u.0[i]).unwrap();
                    let what = format!("weights {weights:?}, u {:e}", u.0[i]);
                    assert_eq!(lanes.index[i] as usize, s.index, "{what}");
                    assert_eq!(lanes.pmf.0[i].to_bits(), s.pmf.to_bits(), "{what}");
                    assert_eq!(
                        lanes.u_remapped.0[i].to_bits(),
                        s.u_remapped.to_bits(),
                        "{what}"
                    );
                }
            }
        }
        let nothing = AliasTable::new(&[0.0; 3]).unwrap();
        assert_eq!(nothing.sample_lanes(F8::splat(0.5)), None);
    }

    /// The comparison above tells samples apart: against the scalar
    /// samples of the next float up, the lanes differ (in the remapped
    /// value, mostly).
    #[test]
    fn lanes_comparison_negative_control() {
        let t = AliasTable::new(&WEIGHTS).unwrap();
        let us = lane_test_samples(&t);
        let mut differ = 0;
        for u in batches(&us) {
            let lanes = t.sample_lanes(u).unwrap();
            for i in 0..LANES {
                let s = t.sample(next_float_up(u.0[i])).unwrap();
                differ += usize::from(lanes.u_remapped.0[i].to_bits() != s.u_remapped.to_bits());
            }
        }
        assert!(differ > us.len() / 2, "{differ} of {}", us.len());
    }

    /// One chi-square cell per entry: index i is reported as the point
    /// i + ½ of [0, n], and the zero-weight entries are zero-pdf cells.
    #[test]
    #[cfg_attr(debug_assertions, ignore = "statistical; run with --release")]
    fn chi_square() {
        let t = AliasTable::new(&WEIGHTS).unwrap();
        ChiSquareTest::new(
            "alias_table",
            Line::new(0.0, WEIGHTS.len() as f64),
            |s| t.sample(s.next_f32()).map(|a| a.index as f64 + 0.5),
            |x: f64| t.pmf(x as usize),
        )
        .resolution(WEIGHTS.len(), 1)
        .test_count(CHI2_TEST_COUNT)
        .assert();
    }
}
