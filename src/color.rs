//! Linear RGB colour (Rec. 709 primaries), the renderer's spectrum type.
//!
//! ember renders in linear RGB, as Mitsuba 3's `*_rgb` variants do: every
//! colour is a triple used as it is per channel (no spectral upsampling). A
//! newtype rather than `glam::Vec3`, so a colour is never mistaken for a
//! direction.

use std::ops::{Add, AddAssign, Div, DivAssign, Index, Mul, MulAssign, Sub};

/// A linear RGB triple: radiance, reflectance, throughput, …
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Rgb {
    /// Red.
    pub r: f32,
    /// Green.
    pub g: f32,
    /// Blue.
    pub b: f32,
}

impl Rgb {
    /// Black.
    pub const BLACK: Rgb = Rgb::gray(0.0);
    /// White (1, 1, 1).
    pub const WHITE: Rgb = Rgb::gray(1.0);

    /// A colour from its channels.
    pub const fn new(r: f32, g: f32, b: f32) -> Self {
        Rgb { r, g, b }
    }

    /// All three channels equal to `v`.
    pub const fn gray(v: f32) -> Self {
        Rgb { r: v, g: v, b: v }
    }

    /// From `[r, g, b]`.
    pub const fn from_array(c: [f32; 3]) -> Self {
        Rgb::new(c[0], c[1], c[2])
    }

    /// As `[r, g, b]`.
    pub const fn to_array(self) -> [f32; 3] {
        [self.r, self.g, self.b]
    }

    /// Whether every channel is exactly zero. The three comparisons are
    /// combined without short-circuiting: no branch per channel.
    #[inline]
    pub fn is_black(self) -> bool {
        (self.r == 0.0) & (self.g == 0.0) & (self.b == 0.0)
    }

    /// Whether every channel is finite: `c · 0` is ±0 for a finite `c` and
    /// NaN for ±∞ or NaN, so the sum of the three products is zero exactly
    /// when all three are finite (five float operations and one compare
    /// instead of a bit test per channel, for any FTZ/DAZ mode).
    #[inline]
    pub fn is_finite(self) -> bool {
        self.r * 0.0 + self.g * 0.0 + self.b * 0.0 == 0.0
    }

    /// Whether any channel is negative (no branch per channel).
    #[inline]
    pub fn has_negative(self) -> bool {
        (self.r < 0.0) | (self.g < 0.0) | (self.b < 0.0)
    }

    /// The largest channel.
    pub fn max_channel(self) -> f32 {
        self.r.max(self.g).max(self.b)
    }

    /// Mean of the channels.
    pub fn average(self) -> f32 {
        (self.r + self.g + self.b) / 3.0
    }

    /// Luminance Y of linear Rec. 709 RGB (ITU-R BT.709 weights).
    pub fn luminance(self) -> f32 {
        0.2126 * self.r + 0.7152 * self.g + 0.0722 * self.b
    }

    /// Channel-wise map.
    pub fn map(self, f: impl Fn(f32) -> f32) -> Rgb {
        Rgb::new(f(self.r), f(self.g), f(self.b))
    }

    /// Channel-wise exponential `e^c`.
    pub fn exp(self) -> Rgb {
        self.map(f32::exp)
    }

    /// Channel-wise square root.
    pub fn sqrt(self) -> Rgb {
        self.map(f32::sqrt)
    }

    /// Channel-wise clamp to `[lo, hi]`.
    pub fn clamp(self, lo: f32, hi: f32) -> Rgb {
        self.map(|c| c.clamp(lo, hi))
    }
}

impl Add for Rgb {
    type Output = Rgb;
    fn add(self, o: Rgb) -> Rgb {
        Rgb::new(self.r + o.r, self.g + o.g, self.b + o.b)
    }
}

impl AddAssign for Rgb {
    fn add_assign(&mut self, o: Rgb) {
        *self = *self + o;
    }
}

impl Sub for Rgb {
    type Output = Rgb;
    fn sub(self, o: Rgb) -> Rgb {
        Rgb::new(self.r - o.r, self.g - o.g, self.b - o.b)
    }
}

impl Mul for Rgb {
    type Output = Rgb;
    fn mul(self, o: Rgb) -> Rgb {
        Rgb::new(self.r * o.r, self.g * o.g, self.b * o.b)
    }
}

impl MulAssign for Rgb {
    fn mul_assign(&mut self, o: Rgb) {
        *self = *self * o;
    }
}

impl Mul<f32> for Rgb {
    type Output = Rgb;
    fn mul(self, s: f32) -> Rgb {
        Rgb::new(self.r * s, self.g * s, self.b * s)
    }
}

impl Mul<Rgb> for f32 {
    type Output = Rgb;
    fn mul(self, c: Rgb) -> Rgb {
        c * self
    }
}

impl MulAssign<f32> for Rgb {
    fn mul_assign(&mut self, s: f32) {
        *self = *self * s;
    }
}

impl Div for Rgb {
    type Output = Rgb;
    /// Channel-wise division; a zero divisor channel gives 0 (not NaN/∞),
    /// which is what throughput ratios want.
    fn div(self, o: Rgb) -> Rgb {
        let d = |a: f32, b: f32| if b == 0.0 { 0.0 } else { a / b };
        Rgb::new(d(self.r, o.r), d(self.g, o.g), d(self.b, o.b))
    }
}

impl Div<f32> for Rgb {
    type Output = Rgb;
    fn div(self, s: f32) -> Rgb {
        self * (1.0 / s)
    }
}

impl DivAssign<f32> for Rgb {
    fn div_assign(&mut self, s: f32) {
        *self = *self / s;
    }
}

impl Index<usize> for Rgb {
    type Output = f32;
    fn index(&self, i: usize) -> &f32 {
        match i {
            0 => &self.r,
            1 => &self.g,
            2 => &self.b,
            _ => panic!("Rgb channel index {i} out of range"),
        }
    }
}

impl std::iter::Sum for Rgb {
    fn sum<I: Iterator<Item = Rgb>>(iter: I) -> Rgb {
        iter.fold(Rgb::BLACK, |a, b| a + b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arithmetic_and_division_by_zero_channels() {
        let a = Rgb::new(1.0, 2.0, 3.0);
        assert_eq!(a * 2.0, Rgb::new(2.0, 4.0, 6.0));
        assert_eq!(a / Rgb::new(2.0, 0.0, 3.0), Rgb::new(0.5, 0.0, 1.0));
        assert_eq!(a.max_channel(), 3.0);
        assert!((Rgb::WHITE.luminance() - 1.0).abs() < 1e-6);
        assert!(!Rgb::new(f32::NAN, 0.0, 0.0).is_finite());
    }

    #[test]
    fn predicates_agree_with_the_per_channel_definitions() {
        let values = [
            0.0,
            -0.0,
            1.0,
            -2.5,
            f32::MIN_POSITIVE,
            -f32::MIN_POSITIVE / 4.0,
            f32::MAX,
            f32::MIN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
        ];
        for &r in &values {
            for &g in &values {
                for &b in &values {
                    let c = Rgb::new(r, g, b);
                    let all = [r, g, b];
                    assert_eq!(c.is_finite(), all.iter().all(|v| v.is_finite()), "{c:?}");
                    assert_eq!(c.is_black(), all.iter().all(|&v| v == 0.0), "{c:?}");
                    assert_eq!(c.has_negative(), all.iter().any(|&v| v < 0.0), "{c:?}");
                }
            }
        }
    }
}
