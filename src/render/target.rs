//! The renderer's own estimate of its error, for `target_error`: stop
//! once the estimated relative standard error is below a target.
//!
//! Both criteria use the film's per-pixel variance (the scatter between
//! passes, [`crate::film`]) and treat pixels as independent, which holds
//! for the box filter (a sample reaches one pixel; different pixels are
//! independent replicates, the sampler's guarantee). With wider filters
//! neighbouring pixels share samples and the image-mean estimate is low by
//! roughly the filter's footprint in pixels.
//!
//! - **Image mean** (default): for each channel c, the relative standard
//!   error of the mean over pixels, `√(Σₚ var_pc) / Σₚ v_pc`; the largest
//!   over channels whose sum is not zero (0 if all are).
//! - **Percentile q**: each pixel's relative standard error
//!   `rₚ = √(Σ_c var_pc) / max(Σ_c v_pc, δ)`, with the floor
//!   `δ = 0.01 · meanₚ Σ_c v_pc` so that black pixels do not dominate;
//!   the q-th percentile (nearest rank) over pixels.
//!
//! The estimate is trusted only after [`MIN_PASSES_FOR_TARGET`] passes:
//! with fewer, a variance estimate that happens to be low would stop the
//! render early and the stop would favour underestimated errors.

use crate::film::FilmImage;

/// Passes before `target_error` may stop a render.
pub const MIN_PASSES_FOR_TARGET: u32 = 8;

/// The estimated relative standard error of `image` (see the module
/// documentation): of the image mean when `percentile` is `None`, else the
/// `percentile`-th percentile over pixels. `None` without a variance
/// estimate (fewer than 2 passes) or for an empty image.
pub fn estimated_error(image: &FilmImage, percentile: Option<f64>) -> Option<f64> {
    let variance = image.variance.as_ref()?;
    if image.rgb.is_empty() {
        return None;
    }
    match percentile {
        None => {
            let mut worst: f64 = 0.0;
            for c in 0..3 {
                let sum: f64 = image.rgb.iter().map(|p| f64::from(p[c])).sum();
                let var: f64 = variance.iter().map(|v| f64::from(v[c])).sum();
                if sum.abs() > 0.0 {
                    worst = worst.max(var.max(0.0).sqrt() / sum.abs());
                }
            }
            Some(worst)
        }
        Some(q) => {
            let totals: Vec<f64> = image
                .rgb
                .iter()
                .map(|p| f64::from(p.r) + f64::from(p.g) + f64::from(p.b))
                .collect();
            let floor = 0.01 * totals.iter().sum::<f64>() / totals.len() as f64;
            let mut errors: Vec<f64> = totals
                .iter()
                .zip(variance)
                .map(|(&total, v)| {
                    let var = f64::from(v.r) + f64::from(v.g) + f64::from(v.b);
                    let sigma = var.max(0.0).sqrt();
                    if sigma == 0.0 {
                        0.0
                    } else {
                        sigma / total.abs().max(floor).max(f64::MIN_POSITIVE)
                    }
                })
                .collect();
            errors.sort_by(f64::total_cmp);
            let rank = ((q / 100.0) * errors.len() as f64).ceil() as usize;
            Some(errors[rank.clamp(1, errors.len()) - 1])
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::color::Rgb;

    fn image(values: &[f32], variances: &[f32]) -> FilmImage {
        FilmImage {
            width: values.len(),
            height: 1,
            rgb: values.iter().map(|&v| Rgb::new(v, v, v)).collect(),
            variance: Some(variances.iter().map(|&v| Rgb::new(v, v, v)).collect()),
            albedo: None,
            normal: None,
            depth: None,
            samples: vec![1; values.len()],
        }
    }

    #[test]
    fn the_image_mean_error_is_the_root_summed_variance_over_the_sum() {
        let im = image(&[1.0, 2.0, 1.0], &[0.04, 0.04, 0.01]);
        let e = estimated_error(&im, None).unwrap();
        assert!((e - 0.09f64.sqrt() / 4.0).abs() < 1e-7, "{e}");
    }

    #[test]
    fn percentiles_rank_pixels_and_black_pixels_are_floored() {
        let im = image(&[1.0, 1.0, 1.0, 0.0], &[0.01, 0.04, 0.09, 0.0]);
        // Pixel errors √(3v)/3 = 0.0577, 0.115, 0.173 and 0 (black, exact).
        let max = estimated_error(&im, Some(100.0)).unwrap();
        assert!((max - (0.27f64).sqrt() / 3.0).abs() < 1e-6, "{max}");
        let median = estimated_error(&im, Some(50.0)).unwrap();
        assert!((median - (0.03f64).sqrt() / 3.0).abs() < 1e-6, "{median}");
        let mut no_var = im.clone();
        no_var.variance = None;
        assert_eq!(estimated_error(&no_var, None), None);
    }
}
