//! Student's t tail probabilities, for the expected fraction of |z| > 3
//! when z is a difference divided by an *estimated* standard deviation.
//!
//! `P(|T_ν| > t) = I_x(ν/2, ½)` with `x = ν / (ν + t²)` (Abramowitz &
//! Stegun 26.7.1 and 26.5.27), where `I_x(a, b)` is the regularized
//! incomplete beta function, evaluated by its continued fraction (A&S
//! 26.5.8) with the modified Lentz method.

use crate::stats::special::{ln_gamma, regularized_gamma_q};

/// Two-sided tail `P(|T| > t)` of Student's t with `dof` degrees of
/// freedom (`dof` may be fractional, e.g. Welch–Satterthwaite); `dof = ∞`
/// gives the normal tail. NaN on invalid input.
pub fn two_sided_tail(t: f64, dof: f64) -> f64 {
    if dof.is_nan() || dof <= 0.0 || t.is_nan() {
        return f64::NAN;
    }
    let t = t.abs();
    if dof.is_infinite() {
        return erfc_normal_tail(t);
    }
    let x = dof / (dof + t * t);
    regularized_beta(x, dof / 2.0, 0.5)
}

/// `P(|Z| > t)` of a standard normal: `erfc(t/√2) = Q(½, t²/2)`.
fn erfc_normal_tail(t: f64) -> f64 {
    regularized_gamma_q(0.5, t * t / 2.0)
}

/// The regularized incomplete beta function `I_x(a, b)`.
pub fn regularized_beta(x: f64, a: f64, b: f64) -> f64 {
    if !((0.0..=1.0).contains(&x) && a > 0.0 && b > 0.0) {
        return f64::NAN;
    }
    if x == 0.0 || x == 1.0 {
        return x;
    }
    let ln_front = ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln();
    let front = ln_front.exp();
    // The continued fraction converges fast for x < (a + 1) / (a + b + 2);
    // otherwise use the symmetry I_x(a, b) = 1 − I_{1−x}(b, a).
    if x < (a + 1.0) / (a + b + 2.0) {
        front * continued_fraction(x, a, b) / a
    } else {
        1.0 - front * continued_fraction(1.0 - x, b, a) / b
    }
}

/// The continued fraction of A&S 26.5.8 by the modified Lentz method.
fn continued_fraction(x: f64, a: f64, b: f64) -> f64 {
    const TINY: f64 = 1e-300;
    let mut c = 1.0;
    let mut d = 1.0 - (a + b) * x / (a + 1.0);
    d = if d.abs() < TINY { TINY } else { d };
    d = 1.0 / d;
    let mut h = d;
    for m in 1..=10_000 {
        let m = f64::from(m);
        let m2 = 2.0 * m;
        // Even step.
        let num = m * (b - m) * x / ((a + m2 - 1.0) * (a + m2));
        d = 1.0 + num * d;
        d = if d.abs() < TINY { TINY } else { d };
        c = 1.0 + num / c;
        c = if c.abs() < TINY { TINY } else { c };
        d = 1.0 / d;
        h *= d * c;
        // Odd step.
        let num = -(a + m) * (a + b + m) * x / ((a + m2) * (a + m2 + 1.0));
        d = 1.0 + num * d;
        d = if d.abs() < TINY { TINY } else { d };
        c = 1.0 + num / c;
        c = if c.abs() < TINY { TINY } else { c };
        d = 1.0 / d;
        let delta = d * c;
        h *= delta;
        if (delta - 1.0).abs() < 1e-14 {
            break;
        }
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tails_match_closed_forms_and_tables() {
        // ν = 1 (Cauchy): P(|T| > t) = 1 − 2 atan(t)/π.
        for t in [0.5, 1.0, 3.0, 10.0] {
            let exact = 1.0 - 2.0 * f64::atan(t) / std::f64::consts::PI;
            assert!((two_sided_tail(t, 1.0) - exact).abs() < 1e-12, "t = {t}");
        }
        // ν = 2: P(|T| > t) = 1 − t / √(2 + t²).
        for t in [0.5, 3.0] {
            let exact = 1.0 - t / (2.0f64 + t * t).sqrt();
            assert!((two_sided_tail(t, 2.0) - exact).abs() < 1e-12);
        }
        // Normal: P(|Z| > 3) = 0.0026998.
        assert!((two_sided_tail(3.0, f64::INFINITY) - 0.002_699_8).abs() < 1e-6);
        // Tables: t_{0.975, 10} = 2.228, t_{0.995, 30} = 2.750.
        assert!((two_sided_tail(2.228, 10.0) - 0.05).abs() < 1e-4);
        assert!((two_sided_tail(2.750, 30.0) - 0.01).abs() < 1e-4);
        assert!(two_sided_tail(1.0, 0.0).is_nan());
    }
}
