//! The error of a render against a reference image, and how well the
//! renderer's own variance estimate predicts it.
//!
//! Over the N counted values (pixels × 3 channels, or the pixels a mask
//! keeps) of a render t with per-pixel variance estimate var_t, against a
//! reference r with variance var_r (0 for an exact one):
//!
//! - `mse = Σ (t − r)² / N`, `rmse = √mse`;
//! - `rel_mse = Σ (t − r)² / (r² + ε) / N` with ε = [`REL_MSE_EPSILON`]
//!   (Rousselle et al. 2011; ε keeps black pixels from dominating);
//! - `mean_variance = Σ var_t / N` (the renderer's estimate of its own
//!   MSE) and `reference_variance = Σ var_r / N`;
//! - `predicted_mse = mean_variance + reference_variance`: for an unbiased
//!   render independent of the reference, `E[(t − r)²] = var_t + var_r`
//!   per value, so `predicted / measured ≈ 1`; a ratio below 1 means error
//!   the variance does not explain — bias (e.g. clamping), or an
//!   underestimated variance;
//! - `excess_mse = mse − predicted_mse`: an estimate of the squared bias
//!   per value, the floor a biased render converges to;
//! - `z = Σ (t − r) / √Σ (var_t + var_r)` per channel: the global bias
//!   statistic of `../shared/references/README.md`, ~N(0, 1) for an
//!   unbiased render.

use crate::Error;
use crate::color::Rgb;
use crate::film::FilmImage;
use crate::stats::metrics;

/// ε of the relative MSE.
pub const REL_MSE_EPSILON: f64 = 1e-2;

/// A reference image: values, variance if known, and which pixels count.
#[derive(Clone, Debug)]
pub struct ReferenceImage {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Pixel values.
    pub rgb: Vec<Rgb>,
    /// Variance of each pixel value (`None` = exact or unknown).
    pub variance: Option<Vec<Rgb>>,
    /// Pixels that count (`None` = all).
    pub mask: Option<Vec<bool>>,
}

impl ReferenceImage {
    /// The reference for a render of `window` (`[x0, y0, x1, y1)`, the
    /// `crop` setting) of an image of `resolution`: cropped when the
    /// reference is the full image, itself when it already has the
    /// window's size.
    pub fn for_window(&self, resolution: (u32, u32), window: Option<[u32; 4]>) -> ReferenceImage {
        let full = (resolution.0 as usize, resolution.1 as usize);
        let Some([x0, y0, x1, y1]) = window else {
            return self.clone();
        };
        if (self.width, self.height) != full {
            return self.clone();
        }
        let (x1, y1) = ((x1 as usize).min(full.0), (y1 as usize).min(full.1));
        let (x0, y0) = ((x0 as usize).min(x1), (y0 as usize).min(y1));
        let pick = |v: &[Rgb]| -> Vec<Rgb> {
            (y0..y1)
                .flat_map(|y| (x0..x1).map(move |x| (x, y)))
                .map(|(x, y)| v[y * self.width + x])
                .collect()
        };
        ReferenceImage {
            width: x1 - x0,
            height: y1 - y0,
            rgb: pick(&self.rgb),
            variance: self.variance.as_deref().map(pick),
            mask: self.mask.as_ref().map(|m| {
                (y0..y1)
                    .flat_map(|y| (x0..x1).map(move |x| m[y * self.width + x]))
                    .collect()
            }),
        }
    }
}

/// Error metrics of one render (see the module documentation).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ErrorMetrics {
    /// Values counted (pixels × channels).
    pub values: usize,
    /// Mean squared error.
    pub mse: f64,
    /// Root mean squared error.
    pub rmse: f64,
    /// Relative MSE (ε = [`REL_MSE_EPSILON`]).
    pub rel_mse: f64,
    /// Mean of the render's per-pixel variance estimate (`None` with fewer
    /// than two passes).
    pub mean_variance: Option<f64>,
    /// Mean of the reference's variance (`None` if unknown).
    pub reference_variance: Option<f64>,
    /// `mean_variance + reference_variance`.
    pub predicted_mse: Option<f64>,
    /// `predicted_mse / mse`.
    pub predicted_over_measured: Option<f64>,
    /// `mse − predicted_mse`.
    pub excess_mse: Option<f64>,
    /// Global bias statistic per channel.
    pub z: Option<[f64; 3]>,
}

/// The three channels of every counted pixel, flattened.
fn flatten(values: &[Rgb], mask: Option<&[bool]>) -> Vec<f64> {
    values
        .iter()
        .enumerate()
        .filter(|(i, _)| mask.is_none_or(|m| m[*i]))
        .flat_map(|(_, p)| [f64::from(p.r), f64::from(p.g), f64::from(p.b)])
        .collect()
}

/// Measures `image` against `reference` (same size); fails on a size
/// mismatch, an empty mask, or a non-finite value.
pub fn measure(image: &FilmImage, reference: &ReferenceImage) -> Result<ErrorMetrics, Error> {
    if (image.width, image.height) != (reference.width, reference.height) {
        return Err(Error::Invalid(format!(
            "the render is {}x{} but the reference is {}x{}",
            image.width, image.height, reference.width, reference.height
        )));
    }
    let mask = reference.mask.as_deref();
    let t = flatten(&image.rgb, mask);
    let r = flatten(&reference.rgb, mask);
    if t.is_empty() {
        return Err(Error::Invalid("the mask keeps no pixel".into()));
    }
    let non_finite = || Error::Invalid("a pixel value is NaN or infinite".into());
    let mse = metrics::mse(&t, &r).ok_or_else(non_finite)?;
    let rel_mse = metrics::relative_mse(&t, &r, REL_MSE_EPSILON).ok_or_else(non_finite)?;
    let n = t.len() as f64;
    let mean = |v: &[f64]| v.iter().sum::<f64>() / n;
    let var_t = image.variance.as_ref().map(|v| flatten(v, mask));
    let var_r = reference.variance.as_ref().map(|v| flatten(v, mask));
    let mean_variance = var_t.as_deref().map(mean);
    let reference_variance = var_r.as_deref().map(mean);
    let predicted = mean_variance.map(|v| v + reference_variance.unwrap_or(0.0));
    let z = var_t.as_ref().map(|vt| {
        let mut z = [0.0; 3];
        for (c, zc) in z.iter_mut().enumerate() {
            let (mut num, mut den) = (0.0, 0.0);
            for i in (c..t.len()).step_by(3) {
                num += t[i] - r[i];
                den += vt[i] + var_r.as_ref().map_or(0.0, |v| v[i]);
            }
            *zc = if den > 0.0 {
                num / den.sqrt()
            } else if num == 0.0 {
                0.0
            } else {
                f64::INFINITY.copysign(num)
            };
        }
        z
    });
    Ok(ErrorMetrics {
        values: t.len(),
        mse,
        rmse: mse.sqrt(),
        rel_mse,
        mean_variance,
        reference_variance,
        predicted_mse: predicted,
        predicted_over_measured: predicted.map(|p| p / mse),
        excess_mse: predicted.map(|p| mse - p),
        z,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn image(values: &[f32], variance: Option<&[f32]>) -> FilmImage {
        let rgb = |v: &[f32]| v.iter().map(|&x| Rgb::new(x, x, x)).collect::<Vec<_>>();
        FilmImage {
            width: values.len(),
            height: 1,
            rgb: rgb(values),
            variance: variance.map(rgb),
            albedo: None,
            normal: None,
            depth: None,
            samples: vec![1; values.len()],
        }
    }

    #[test]
    fn metrics_match_a_hand_computation() {
        let t = image(&[1.0, 3.0], Some(&[0.5, 1.5]));
        let reference = ReferenceImage {
            width: 2,
            height: 1,
            rgb: vec![Rgb::new(2.0, 2.0, 2.0), Rgb::new(2.0, 2.0, 2.0)],
            variance: Some(vec![Rgb::new(0.0, 0.0, 0.0), Rgb::new(1.0, 1.0, 1.0)]),
            mask: None,
        };
        let m = measure(&t, &reference).unwrap();
        assert_eq!(m.values, 6);
        assert_eq!(m.mse, 1.0);
        assert_eq!(m.mean_variance, Some(1.0));
        assert_eq!(m.reference_variance, Some(0.5));
        assert_eq!(m.predicted_over_measured, Some(1.5));
        assert_eq!(m.excess_mse, Some(-0.5));
        assert_eq!(m.z, Some([0.0; 3]));
        let masked = ReferenceImage {
            mask: Some(vec![false, true]),
            ..reference.clone()
        };
        let m = measure(&t, &masked).unwrap();
        assert_eq!((m.values, m.mse), (3, 1.0));
        assert_eq!(m.z.unwrap()[0], 1.0 / 2.5f64.sqrt());
        let wrong = image(&[1.0], None);
        assert!(measure(&wrong, &reference).is_err());
        let nan = image(&[f32::NAN, 1.0], None);
        assert!(measure(&nan, &reference).is_err());
    }
}
