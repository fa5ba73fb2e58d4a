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
        let n = self.bins.len();
        // n ≤ 2³², so the bin fits a u32 (and its conversions to and from
        // f64 are single instructions, unlike usize's).
        let scaled = f64::from(u) * self.len_f64;
        let offset = (scaled as u32).min((n - 1) as u32);
        let up = (scaled - f64::from(offset)).clamp(0.0, 1.0);
        let offset = offset as usize;
        let bin = self.bins[offset];
        let q = f64::from(bin.q);
        let (index, u_remapped) = if up < q {
            (offset, up / q)
        } else {
            (bin.alias as usize, (up - q) / (1.0 - q))
        };
        Some(AliasSample {
            index,
            pmf: self.bins[index].pmf,
            u_remapped: (u_remapped as f32).min(ONE_MINUS_EPSILON),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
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
