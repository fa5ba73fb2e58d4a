//! `ember compare`: are two renders of one scene with different settings
//! the same image up to noise?
//!
//! Both renders estimate their per-pixel variance from passes. For every
//! pixel value (pixel × channel) with `var_a + var_b > 0`,
//! `z = (a − b) / √(var_a + var_b)`; values with zero variance on both
//! sides count only if they differ (then |z| = ∞). Reported:
//!
//! - per channel the global bias statistic `Z = Σ(a − b) / √Σ(var_a + var_b)`
//!   (`../shared/references/README.md`), ~N(0, 1) when the two agree and
//!   pixels are independent (box filter);
//! - the fraction of |z| > 3 and the fraction expected if they agree:
//!   z divides by *estimated* variances, so it follows Student's t with
//!   the Welch–Satterthwaite degrees of freedom
//!   `ν = (var_a + var_b)² / (var_a²/(K_a − 1) + var_b²/(K_b − 1))`
//!   rather than N(0, 1) (0.27%); the expectation is the mean of
//!   `P(|t_ν| > 3)` over the values;
//! - the robust spread `1.4826 · MAD(z)` (≈ 1 when the variance estimates
//!   are right), the relative MSE between the two
//!   `mean (a − b)² / (((a + b)/2)² + ε)`, and the ratios (A over B) of
//!   wall time, samples/s and rays/s.
//!
//! # The rule (exit code)
//!
//! The two **disagree** if any channel has |Z| > [`Rule::z_limit`] (4: a
//! false alarm with probability ≈ 2·10⁻⁴ over three channels), or if the
//! count of |z| > 3 exceeds `max(f · n·p₀, n·p₀ + 5·√(n·p₀) + 5)` with
//! `p₀` the expected fraction and f = [`Rule::tail_factor`] (3), which
//! catches a local difference that the global Z averages away while
//! allowing for the heavier-than-t tails of skewed pixel distributions at
//! low spp. Renders must have at least two passes each.

use std::path::PathBuf;

use super::image_error::REL_MSE_EPSILON;
use super::runner::{Prepared, Rendered};
use super::student_t::two_sided_tail;
use crate::Error;
use crate::color::Rgb;
use crate::film::FilmImage;

/// The statistical bound of [`compare`] (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Rule {
    /// Largest |Z| per channel that still agrees.
    pub z_limit: f64,
    /// Allowed multiple of the expected count of |z| > 3.
    pub tail_factor: f64,
}

impl Default for Rule {
    fn default() -> Self {
        Rule {
            z_limit: 4.0,
            tail_factor: 3.0,
        }
    }
}

/// What to compare.
#[derive(Clone, Debug)]
pub struct CompareOptions {
    /// The scene file.
    pub scene: PathBuf,
    /// Settings of both renders (`--set`, `--spp`, `--threads`).
    pub settings: Vec<(String, String)>,
    /// Settings of render A (over `settings`).
    pub a: Vec<(String, String)>,
    /// Settings of render B.
    pub b: Vec<(String, String)>,
    /// Use one seed for both (bit-identical images expected, e.g. for two
    /// backends); by default B's seed differs, so the two are independent.
    pub same_seed: bool,
    /// The bound.
    pub rule: Rule,
}

/// One side of a comparison.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Side {
    /// `key=value …` of this side.
    pub label: String,
    /// The seed.
    pub seed: u64,
    /// The accelerator.
    pub accelerator: String,
    /// The sampler.
    pub sampler: String,
    /// Whether the sampler's passes are one sequence (`qmc`): its variance
    /// across passes overestimates the error, so the z-scores are too small
    /// and the test is conservative.
    pub conservative_variance: bool,
    /// Accelerator build time, seconds.
    pub build_s: f64,
    /// Render wall time, seconds.
    pub wall_s: f64,
    /// Samples per pixel.
    pub spp: u64,
    /// Passes.
    pub passes: u32,
    /// Camera samples per second.
    pub samples_per_s: f64,
    /// Rays per second.
    pub rays_per_s: f64,
}

/// The statistics and the verdict.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Comparison {
    /// Render A.
    pub a: Side,
    /// Render B.
    pub b: Side,
    /// Pixel values compared.
    pub values: usize,
    /// Global bias statistic per channel (R, G, B).
    pub z: [f64; 3],
    /// Fraction of |z| > 3.
    pub beyond_3_sigma: f64,
    /// The fraction expected if the two agree.
    pub expected_beyond_3_sigma: f64,
    /// The largest count of |z| > 3 that agrees.
    pub beyond_3_sigma_limit: f64,
    /// `1.4826 · MAD(z)`.
    pub robust_spread: f64,
    /// Relative MSE between the two.
    pub rel_mse: f64,
    /// Largest |a − b| over all values.
    pub max_abs_difference: f64,
    /// Wall time A / B.
    pub time_ratio: f64,
    /// Samples/s A / B.
    pub samples_per_s_ratio: f64,
    /// Rays/s A / B.
    pub rays_per_s_ratio: f64,
    /// The bound applied.
    pub rule: Rule,
    /// Whether they agree.
    pub agree: bool,
    /// Why not (empty when they agree).
    pub reasons: Vec<String>,
}

fn label(pairs: &[(String, String)]) -> String {
    if pairs.is_empty() {
        return "base".into();
    }
    let parts: Vec<String> = pairs.iter().map(|(k, v)| format!("{k}={v}")).collect();
    parts.join(" ")
}

fn side(label: String, prepared: &Prepared, r: &Rendered) -> Side {
    let wall = r.stats.wall.as_secs_f64().max(1e-9);
    Side {
        label,
        seed: r.settings.seed,
        accelerator: prepared.backend(),
        sampler: r.settings.sampler.name().to_string(),
        conservative_variance: r.settings.sampler.spans_passes(),
        build_s: prepared.build_time.as_secs_f64(),
        wall_s: wall,
        spp: r.stats.spp,
        passes: r.stats.passes,
        samples_per_s: r.stats.samples as f64 / wall,
        rays_per_s: r.stats.rays.total() as f64 / wall,
    }
}

/// Renders A and B and compares them; `notify` hears warnings. Returns
/// the comparison and both renders.
pub fn compare(
    options: &CompareOptions,
    notify: &mut dyn FnMut(&str),
) -> Result<(Comparison, Rendered, Rendered), Error> {
    let with = |extra: &[(String, String)]| {
        let mut s = options.settings.clone();
        s.extend(extra.iter().cloned());
        s
    };
    let mut prepared_a = Prepared::new(&options.scene, &with(&options.a), notify)?;
    let mut prepared_b = Prepared::new(&options.scene, &with(&options.b), notify)?;
    let seed_a = prepared_a.settings().seed;
    let mut seed_b = prepared_b.settings().seed;
    if !options.same_seed && seed_b == seed_a {
        seed_b = seed_a.wrapping_add(1);
    }
    let a = prepared_a.render(&[("seed", seed_a.to_string())])?;
    let b = prepared_b.render(&[("seed", seed_b.to_string())])?;
    let side_a = side(label(&options.a), &prepared_a, &a);
    let side_b = side(label(&options.b), &prepared_b, &b);
    let comparison = statistics(&a.image, &b.image, side_a, side_b, options.rule)?;
    Ok((comparison, a, b))
}

/// The per-pixel z of every value (see the module documentation), as an
/// image (for `z.exr`); 0 where both are exact and equal.
pub fn z_image(a: &FilmImage, b: &FilmImage) -> Option<Vec<Rgb>> {
    let (va, vb) = (a.variance.as_ref()?, b.variance.as_ref()?);
    Some(
        (0..a.rgb.len())
            .map(|i| {
                let z = |c: usize| {
                    let d = f64::from(a.rgb[i][c]) - f64::from(b.rgb[i][c]);
                    let v = f64::from(va[i][c]) + f64::from(vb[i][c]);
                    if v > 0.0 {
                        (d / v.sqrt()) as f32
                    } else if d == 0.0 {
                        0.0
                    } else {
                        f32::INFINITY.copysign(d as f32)
                    }
                };
                Rgb::new(z(0), z(1), z(2))
            })
            .collect(),
    )
}

fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    }
}

/// Compares two images with variances (the statistics of [`compare`]).
pub fn statistics(
    a: &FilmImage,
    b: &FilmImage,
    side_a: Side,
    side_b: Side,
    rule: Rule,
) -> Result<Comparison, Error> {
    if (a.width, a.height) != (b.width, b.height) {
        return Err(Error::Invalid(format!(
            "A is {}x{} but B is {}x{}",
            a.width, a.height, b.width, b.height
        )));
    }
    let (Some(va), Some(vb)) = (&a.variance, &b.variance) else {
        return Err(Error::Invalid(
            "compare needs a variance estimate: render at least two passes (spp ≥ 2 · pass_spp)"
                .into(),
        ));
    };
    let dof_a = f64::from(side_a.passes.max(2) - 1);
    let dof_b = f64::from(side_b.passes.max(2) - 1);
    let mut z_all = Vec::with_capacity(a.rgb.len() * 3);
    let (mut num, mut den) = ([0.0f64; 3], [0.0f64; 3]);
    let (mut expected, mut beyond, mut rel, mut max_diff) = (0.0, 0usize, 0.0, 0.0f64);
    for i in 0..a.rgb.len() {
        for c in 0..3 {
            let (x, y) = (f64::from(a.rgb[i][c]), f64::from(b.rgb[i][c]));
            let (vx, vy) = (f64::from(va[i][c]), f64::from(vb[i][c]));
            if !(x.is_finite() && y.is_finite() && vx.is_finite() && vy.is_finite()) {
                return Err(Error::Invalid(format!(
                    "pixel {i} channel {c}: a value or variance is NaN or infinite"
                )));
            }
            let d = x - y;
            let v = vx + vy;
            num[c] += d;
            den[c] += v;
            max_diff = max_diff.max(d.abs());
            let mean = 0.5 * (x + y);
            rel += d * d / (mean * mean + REL_MSE_EPSILON);
            if v > 0.0 {
                let z = d / v.sqrt();
                let dof = v * v / (vx * vx / dof_a + vy * vy / dof_b);
                expected += two_sided_tail(3.0, dof);
                beyond += usize::from(z.abs() > 3.0);
                z_all.push(z);
            } else if d != 0.0 {
                beyond += 1;
                z_all.push(f64::INFINITY.copysign(d));
            }
        }
    }
    let n = z_all.len();
    let z: [f64; 3] = std::array::from_fn(|c| {
        if den[c] > 0.0 {
            num[c] / den[c].sqrt()
        } else if num[c] == 0.0 {
            0.0
        } else {
            f64::INFINITY.copysign(num[c])
        }
    });
    let expected_fraction = if n > 0 { expected / n as f64 } else { 0.0 };
    let mu = expected;
    let limit = (rule.tail_factor * mu).max(mu + 5.0 * mu.sqrt() + 5.0);
    let center = median(&mut z_all.clone());
    let mut deviations: Vec<f64> = z_all.iter().map(|z| (z - center).abs()).collect();
    let spread = 1.4826 * median(&mut deviations);
    let mut reasons = Vec::new();
    for (c, name) in ["R", "G", "B"].iter().enumerate() {
        if z[c].is_nan() || z[c].abs() > rule.z_limit {
            reasons.push(format!(
                "channel {name}: |Z| = {:.2} > {}",
                z[c].abs(),
                rule.z_limit
            ));
        }
    }
    if beyond as f64 > limit {
        reasons.push(format!(
            "{beyond} values beyond 3σ ({:.3}%), more than the limit {limit:.0} (expected {:.3}%)",
            100.0 * beyond as f64 / n.max(1) as f64,
            100.0 * expected_fraction
        ));
    }
    Ok(Comparison {
        values: n,
        z,
        beyond_3_sigma: beyond as f64 / n.max(1) as f64,
        expected_beyond_3_sigma: expected_fraction,
        beyond_3_sigma_limit: limit,
        robust_spread: spread,
        rel_mse: rel / (a.rgb.len() * 3).max(1) as f64,
        max_abs_difference: max_diff,
        time_ratio: side_a.wall_s / side_b.wall_s,
        samples_per_s_ratio: side_a.samples_per_s / side_b.samples_per_s,
        rays_per_s_ratio: side_a.rays_per_s / side_b.rays_per_s,
        rule,
        agree: reasons.is_empty(),
        reasons,
        a: side_a,
        b: side_b,
    })
}

impl Comparison {
    /// The human-readable report (stdout).
    pub fn text(&self) -> String {
        let side = |name: &str, s: &Side| {
            format!(
                "{name}: {} — {} spp in {} passes, {:.3} s ({} built in {:.1} ms), {:.3} M samples/s, {:.3} M rays/s, seed {}\n",
                s.label,
                s.spp,
                s.passes,
                s.wall_s,
                s.accelerator,
                s.build_s * 1e3,
                s.samples_per_s / 1e6,
                s.rays_per_s / 1e6,
                s.seed
            )
        };
        let mut out = side("A", &self.a) + &side("B", &self.b);
        let conservative: Vec<String> = [&self.a, &self.b]
            .into_iter()
            .filter(|s| s.conservative_variance)
            .map(|s| format!("{} ({})", s.label, s.sampler))
            .collect();
        if !conservative.is_empty() {
            out += &format!(
                "note: the variance across passes overestimates the error of {}, whose sampler makes a pixel's passes one sequence: |z| is too small and the test conservative (an exact test: --set sampler=qmc-passes or independent)\n",
                conservative.join(", ")
            );
        }
        out += &format!(
            "values compared: {}\nZ (R, G, B): {:+.2} {:+.2} {:+.2} (limit ±{})\n",
            self.values, self.z[0], self.z[1], self.z[2], self.rule.z_limit
        );
        out += &format!(
            "|z| > 3: {:.3}% (expected {:.3}%, limit {:.0} values)\nrobust spread 1.4826·MAD(z): {:.3}\nrelative MSE A vs B: {:.3e}; max |A − B|: {:.3e}\n",
            100.0 * self.beyond_3_sigma,
            100.0 * self.expected_beyond_3_sigma,
            self.beyond_3_sigma_limit,
            self.robust_spread,
            self.rel_mse,
            self.max_abs_difference
        );
        out += &format!(
            "A/B: time {:.3}, samples/s {:.3}, rays/s {:.3}\n",
            self.time_ratio, self.samples_per_s_ratio, self.rays_per_s_ratio
        );
        if self.agree {
            out += "verdict: AGREE (within the statistical bound)\n";
        } else {
            out += "verdict: DISAGREE\n";
            for r in &self.reasons {
                out += &format!("  {r}\n");
            }
        }
        out
    }
}
