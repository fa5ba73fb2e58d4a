//! Multiple importance sampling weights: the balance and power heuristics
//! (E. Veach, L. J. Guibas, "Optimally combining sampling techniques for
//! Monte Carlo rendering", SIGGRAPH 1995; Veach's thesis, 1997, §9.2).
//!
//! A sample x drawn by strategy i (one of several, strategy j taking n_j
//! samples with density p_j) gets the weight
//! w_i(x) = (n_i p_i(x))^β / Σ_j (n_j p_j(x))^β,
//! β = 1 for the balance heuristic, β = 2 for the power heuristic. The
//! weights of all strategies sum to 1 wherever any density is positive,
//! which keeps the combined estimator unbiased.
//!
//! Robustness: the sums are formed in f64, where (n·p)² cannot overflow for
//! any finite f32 density and u32 count (≤ 2·10⁹⁶). A density of +∞ marks a
//! delta strategy (a specular lobe, a point light): the infinite terms share
//! the weight equally and finite ones get 0. A zero density or count gets
//! weight 0, and when all terms are zero every weight is 0 (no strategy
//! could have produced x). NaN or negative densities are programmer errors:
//! they trip a debug assertion and count as 0 in release builds.

/// Balance-heuristic weight (β = 1) of strategy f against strategy g.
#[inline]
pub fn balance_heuristic(n_f: u32, pdf_f: f32, n_g: u32, pdf_g: f32) -> f32 {
    weight_of_two::<1>(n_f, pdf_f, n_g, pdf_g)
}

/// Power-heuristic weight (β = 2) of strategy f against strategy g.
#[inline]
pub fn power_heuristic(n_f: u32, pdf_f: f32, n_g: u32, pdf_g: f32) -> f32 {
    weight_of_two::<2>(n_f, pdf_f, n_g, pdf_g)
}

/// [`weight`] for two strategies, f the first: the same rules and the
/// same f64 operations in the same order (so the same values), written
/// out for the path tracer, which asks it twice per vertex — the slices
/// and the counting loop of the general form cost about twice as much.
#[inline]
fn weight_of_two<const BETA: i32>(n_f: u32, pdf_f: f32, n_g: u32, pdf_g: f32) -> f32 {
    let term = |n: u32, pdf: f32| -> f64 {
        debug_assert!(pdf >= 0.0, "MIS density {pdf} is negative or NaN");
        if n == 0 || pdf.is_nan() || pdf <= 0.0 {
            0.0
        } else {
            f64::from(n) * f64::from(pdf)
        }
    };
    let (f, g) = (term(n_f, pdf_f), term(n_g, pdf_g));
    if f.is_infinite() || g.is_infinite() {
        return match (f.is_infinite(), g.is_infinite()) {
            (true, true) => 0.5,
            (true, false) => 1.0,
            _ => 0.0,
        };
    }
    if f == 0.0 {
        return 0.0;
    }
    (f.powi(BETA) / (f.powi(BETA) + g.powi(BETA))) as f32
}

/// Balance-heuristic weight of strategy `i` among `counts.len()` strategies
/// with sample counts `counts` and densities `pdfs` at the sample.
///
/// # Panics
/// If the slices differ in length or `i` is out of range (caller bugs).
#[inline]
pub fn balance_heuristic_multi(i: usize, counts: &[u32], pdfs: &[f32]) -> f32 {
    weight::<1>(i, counts, pdfs)
}

/// Power-heuristic weight (β = 2) of strategy `i`; see
/// [`balance_heuristic_multi`].
///
/// # Panics
/// If the slices differ in length or `i` is out of range (caller bugs).
#[inline]
pub fn power_heuristic_multi(i: usize, counts: &[u32], pdfs: &[f32]) -> f32 {
    weight::<2>(i, counts, pdfs)
}

/// (n_i p_i)^β / Σ (n_j p_j)^β with the delta and zero rules above. β is
/// a constant parameter so that `powi` compiles to multiplications (the
/// same values as the `__powidf2` call it replaces, without the call).
#[inline]
fn weight<const BETA: i32>(i: usize, counts: &[u32], pdfs: &[f32]) -> f32 {
    assert_eq!(counts.len(), pdfs.len(), "one sample count per density");
    assert!(i < pdfs.len(), "strategy {i} of {}", pdfs.len());
    let term = |j: usize| -> f64 {
        let pdf = pdfs[j];
        debug_assert!(
            pdf >= 0.0,
            "MIS density {pdf} of strategy {j} is negative or NaN"
        );
        if counts[j] == 0 || pdf.is_nan() || pdf <= 0.0 {
            0.0
        } else {
            f64::from(counts[j]) * f64::from(pdf)
        }
    };
    let deltas = (0..pdfs.len()).filter(|&j| term(j).is_infinite()).count();
    if deltas > 0 {
        return if term(i).is_infinite() {
            1.0 / deltas as f32
        } else {
            0.0
        };
    }
    let own = term(i);
    if own == 0.0 {
        return 0.0;
    }
    let total: f64 = (0..pdfs.len()).map(|j| term(j).powi(BETA)).sum();
    (own.powi(BETA) / total) as f32
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::test_support::uniform_points;

    #[test]
    fn two_strategy_closed_forms() {
        assert_eq!(balance_heuristic(1, 1.0, 1, 3.0), 0.25);
        assert_eq!(power_heuristic(1, 1.0, 1, 3.0), 0.1);
        // Counts weight the densities: 2·1 vs 1·2.
        assert_eq!(balance_heuristic(2, 1.0, 1, 2.0), 0.5);
        assert_eq!(power_heuristic(4, 0.5, 1, 1.0), 0.8);
    }

    #[test]
    fn two_strategy_form_is_the_general_one() {
        let points = uniform_points(4000, 23);
        let mut pdfs: Vec<f32> = points
            .iter()
            .flat_map(|p| [10f32.powf(40.0 * p.x - 20.0), p.y])
            .collect();
        pdfs.extend([0.0, f32::INFINITY, f32::MAX, f32::MIN_POSITIVE, 1e-45]);
        for (k, pair) in pdfs.windows(2).enumerate() {
            let (n_f, n_g) = ((k % 3) as u32, 1 + (k % 2) as u32);
            for (f, g) in [(pair[0], pair[1]), (pair[1], pair[0])] {
                let counts = [n_f, n_g];
                let densities = [f, g];
                assert_eq!(
                    power_heuristic(n_f, f, n_g, g).to_bits(),
                    power_heuristic_multi(0, &counts, &densities).to_bits(),
                    "power {counts:?} {densities:?}"
                );
                assert_eq!(
                    balance_heuristic(n_f, f, n_g, g).to_bits(),
                    balance_heuristic_multi(0, &counts, &densities).to_bits(),
                    "balance {counts:?} {densities:?}"
                );
            }
        }
        // Both deltas share the weight.
        assert_eq!(power_heuristic(1, f32::INFINITY, 2, f32::INFINITY), 0.5);
    }

    #[test]
    fn weights_sum_to_one() {
        let points = uniform_points(2000, 17);
        for pair in points.chunks_exact(2) {
            // Densities over 20 orders of magnitude, counts 1..=4.
            let pdfs = [
                10f32.powf(20.0 * pair[0].x - 10.0),
                10f32.powf(20.0 * pair[0].y - 10.0),
                10f32.powf(20.0 * pair[1].x - 10.0),
            ];
            let counts = [1 + (pair[1].y * 4.0) as u32, 1, 3];
            for heuristic in [balance_heuristic_multi, power_heuristic_multi] {
                let sum: f32 = (0..3).map(|i| heuristic(i, &counts, &pdfs)).sum();
                assert!((sum - 1.0).abs() < 1e-6, "{pdfs:?} {counts:?}: Σw = {sum}");
            }
            let f = power_heuristic(counts[0], pdfs[0], 1, pdfs[1]);
            let g = power_heuristic(1, pdfs[1], counts[0], pdfs[0]);
            assert!((f + g - 1.0).abs() < 1e-6);
        }
    }

    #[test]
    fn huge_densities_do_not_overflow() {
        // (1e30)² overflows f32; the weights must not become NaN.
        assert_eq!(power_heuristic(1, 1e30, 1, 1e30), 0.5);
        assert_eq!(
            power_heuristic(1, f32::MAX, 1000, f32::MAX),
            1.0 / 1_000_001.0
        );
        let w = power_heuristic(1, 1e30, 1, 1e-30);
        assert_eq!(w, 1.0);
        assert_eq!(power_heuristic(1, 1e-30, 1, 1e30), 0.0);
        // Subnormal densities keep their ratio.
        let tiny = f32::from_bits(1);
        assert_eq!(balance_heuristic(1, tiny, 1, tiny), 0.5);
    }

    #[test]
    fn deltas_and_zeros() {
        let inf = f32::INFINITY;
        // A delta strategy takes the whole weight; a finite one gets none.
        assert_eq!(power_heuristic(1, inf, 1, 0.3), 1.0);
        assert_eq!(power_heuristic(1, 0.3, 1, inf), 0.0);
        assert_eq!(
            balance_heuristic_multi(0, &[1, 1, 1], &[inf, 2.0, inf]),
            0.5
        );
        assert_eq!(
            balance_heuristic_multi(1, &[1, 1, 1], &[inf, 2.0, inf]),
            0.0
        );
        // A strategy that cannot produce x, or takes no samples, gets 0.
        assert_eq!(balance_heuristic(1, 0.0, 1, 2.0), 0.0);
        assert_eq!(power_heuristic(0, 5.0, 1, 2.0), 0.0);
        assert_eq!(power_heuristic(1, 5.0, 1, 0.0), 1.0);
        // Nobody could have produced x: all weights 0, never NaN.
        assert_eq!(power_heuristic(1, 0.0, 1, 0.0), 0.0);
        assert_eq!(power_heuristic_multi(2, &[1, 1, 1], &[0.0; 3]), 0.0);
    }

    #[test]
    #[should_panic(expected = "one sample count per density")]
    fn mismatched_slices_are_a_bug() {
        balance_heuristic_multi(0, &[1, 2], &[1.0]);
    }
}
