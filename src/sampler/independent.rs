//! The independent sampler: every value an independent uniform variate.
//!
//! PCG32 (O'Neill 2014; the XSH RR 64/32 generator of `rand_pcg::Pcg32`,
//! value for value) with one stream per pixel and a fixed offset per
//! (sample, dimension), as pbrt-v4's `IndependentSampler`: the stream is
//! selected by a hash of (seed, pixel) — never the raw pixel index, since
//! PCG streams with nearby increments may be correlated — and the generator
//! is advanced to `sample_index · 2^16 + dimension`. The values are
//! therefore pure functions of (seed, pixel, sample index, dimension);
//! dimensions beyond 2^16 move to a further stream keyed by
//! `dimension / 2^16`, so there is no limit and no overlap between samples
//! for sample indices below 2^48.
//!
//! Cost per sample: the jump to `sample_index · 2^16` composes the
//! precomputed 2^16-step map of the LCG (Brown 1994) `⌈log₂(index + 1)⌉`
//! times instead of squaring from one step, and the pixel's stream is
//! reused while the render loop stays on one pixel. `next_1d` is one LCG
//! step and the output permutation.

use glam::{UVec2, Vec2};

use super::PassCursor;
use super::hash::{hash2, mix64, pixel_key, unit_f32};

/// Dimensions per sample in one PCG stream (`2^16`).
const DIMENSIONS_PER_STREAM: u64 = 1 << 16;

/// The multiplier of PCG's 64-bit LCG (O'Neill 2014, as `rand_pcg`).
const PCG_MULTIPLIER: u64 = 6_364_136_223_846_793_005;

/// The affine map `x ↦ a·x + c·b` of `steps` steps of the LCG
/// `x ↦ m·x + c` starting from (m, c = `plus`), as `(a, b·plus)`: Brown's
/// square-and-multiply jump ("Random Number Generation with Arbitrary
/// Stride", Trans. Am. Nucl. Soc. 1994; the algorithm of
/// `rand_pcg::Pcg32::advance`). Linear in `plus`, so the map for
/// increment c is `(a, c·b)` with `b` computed once for `plus = 1`.
#[inline]
const fn lcg_jump(mult: u64, plus: u64, steps: u64) -> (u64, u64) {
    let (mut acc_mult, mut acc_plus) = (1u64, 0u64);
    let (mut cur_mult, mut cur_plus) = (mult, plus);
    let mut n = steps;
    while n > 0 {
        if n & 1 == 1 {
            acc_mult = acc_mult.wrapping_mul(cur_mult);
            acc_plus = acc_plus.wrapping_mul(cur_mult).wrapping_add(cur_plus);
        }
        cur_plus = cur_mult.wrapping_add(1).wrapping_mul(cur_plus);
        cur_mult = cur_mult.wrapping_mul(cur_mult);
        n /= 2;
    }
    (acc_mult, acc_plus)
}

/// [`lcg_jump`] of one sample's worth of steps (2^16) for increment 1.
const SAMPLE_STRIDE: (u64, u64) = lcg_jump(PCG_MULTIPLIER, 1, DIMENSIONS_PER_STREAM);

/// PCG32, XSH RR 64/32: the generator and the values of
/// `rand_pcg::Pcg32` (tested against it), with direct access to the jump.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Pcg32 {
    state: u64,
    /// The LCG increment (odd).
    increment: u64,
}

impl Pcg32 {
    /// `rand_pcg::Pcg32::new(state, stream)`.
    #[inline]
    fn new(state: u64, stream: u64) -> Pcg32 {
        let increment = (stream << 1) | 1;
        let mut pcg = Pcg32 {
            state: state.wrapping_add(increment),
            increment,
        };
        pcg.step();
        pcg
    }

    #[inline]
    fn step(&mut self) {
        self.state = self
            .state
            .wrapping_mul(PCG_MULTIPLIER)
            .wrapping_add(self.increment);
    }

    /// The next output: XSH RR of the current state, then one step.
    #[inline]
    fn next_u32(&mut self) -> u32 {
        let state = self.state;
        self.step();
        let rot = (state >> 59) as u32;
        let xsh = (((state >> 18) ^ state) >> 27) as u32;
        xsh.rotate_right(rot)
    }

    /// Advances by `delta` outputs.
    #[inline]
    fn advance(&mut self, delta: u64) {
        let (a, b) = lcg_jump(PCG_MULTIPLIER, self.increment, delta);
        self.state = a.wrapping_mul(self.state).wrapping_add(b);
    }

    /// Advances by `samples · 2^16` outputs (mod 2^64, the LCG's period:
    /// the same state as `advance(samples.wrapping_mul(2^16))`), composing
    /// the one-sample map [`SAMPLE_STRIDE`].
    #[inline]
    fn advance_samples(&mut self, samples: u64) {
        let (stride_mult, stride_plus) = SAMPLE_STRIDE;
        let (a, b) = lcg_jump(
            stride_mult,
            stride_plus.wrapping_mul(self.increment),
            samples,
        );
        self.state = a.wrapping_mul(self.state).wrapping_add(b);
    }
}

/// Independent uniform values from PCG32.
#[derive(Clone, Debug)]
pub struct IndependentSampler {
    cursor: PassCursor,
    /// Hash of (seed, pixel) for the current pixel.
    stream_key: u64,
    /// The pixel whose stream (at sample 0, dimension 0) is `pixel_stream`.
    stream_pixel: Option<UVec2>,
    /// The generator at (current pixel, sample 0, dimension 0).
    pixel_stream: Pcg32,
    /// Positioned at (sample index, `cursor.dimension`).
    rng: Pcg32,
}

impl IndependentSampler {
    /// An independent sampler; `samples_per_pass` is recorded (it does not
    /// change the values).
    pub fn new(samples_per_pass: u32, seed: u64) -> IndependentSampler {
        IndependentSampler {
            cursor: PassCursor::new(samples_per_pass, seed),
            stream_key: 0,
            stream_pixel: None,
            pixel_stream: Pcg32::new(0, 0),
            rng: Pcg32::new(0, 0),
        }
    }

    pub(crate) fn cursor(&self) -> &PassCursor {
        &self.cursor
    }

    /// The stream of dimension block `block` (dimensions
    /// `block · 2^16 …`) of the current pixel, at sample 0.
    fn block_stream(&self, block: u64) -> Pcg32 {
        let key = if block == 0 {
            self.stream_key
        } else {
            hash2(self.stream_key, block)
        };
        Pcg32::new(mix64(key ^ 0x5851_f42d_4c95_7f2d), key)
    }

    /// A generator at (current pixel and sample, `dimension`).
    #[cold]
    fn generator_at(&self, dimension: u32) -> Pcg32 {
        let mut rng = self.block_stream(u64::from(dimension) / DIMENSIONS_PER_STREAM);
        rng.advance_samples(self.cursor.sample_index);
        rng.advance(u64::from(dimension) % DIMENSIONS_PER_STREAM);
        rng
    }

    #[inline]
    pub(crate) fn start(&mut self, pixel: UVec2, sample_index: u64) {
        self.cursor.start_position(pixel, sample_index);
        if self.stream_pixel != Some(pixel) {
            self.stream_key = pixel_key(self.cursor.seed, pixel.x, pixel.y);
            self.pixel_stream = self.block_stream(0);
            self.stream_pixel = Some(pixel);
        }
        self.rng = self.pixel_stream;
        self.rng.advance_samples(sample_index);
        let u = unit_f32(self.rng.next_u32());
        let v = unit_f32(self.rng.next_u32());
        self.cursor.pixel_2d = Vec2::new(u, v);
    }

    #[inline]
    pub(crate) fn next_1d(&mut self) -> f32 {
        // Invariant: `rng` is positioned at `cursor.dimension`.
        let u = unit_f32(self.rng.next_u32());
        let d = self.cursor.dimension.wrapping_add(1);
        self.cursor.dimension = d;
        if u64::from(d) % DIMENSIONS_PER_STREAM == 0 {
            // Crossing into the next stream block (or wrapping around).
            self.rng = self.generator_at(d);
        }
        u
    }

    #[inline]
    pub(crate) fn next_2d(&mut self) -> Vec2 {
        let u = self.next_1d();
        let v = self.next_1d();
        Vec2::new(u, v)
    }

    pub(crate) fn set_dimension(&mut self, dimension: u32) {
        let current = self.cursor.dimension;
        let same_block = u64::from(dimension) / DIMENSIONS_PER_STREAM
            == u64::from(current) / DIMENSIONS_PER_STREAM;
        if dimension >= current && same_block {
            self.rng.advance(u64::from(dimension - current));
        } else {
            self.rng = self.generator_at(dimension);
        }
        self.cursor.dimension = dimension;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_core::Rng;

    /// The generator, its jumps and the sampler's values are those of
    /// `rand_pcg::Pcg32` advanced to `index · 2^16 + dimension` (the
    /// sampler before its jump was precomputed).
    #[test]
    fn values_equal_rand_pcg_advanced_to_the_sample() {
        for (state, stream) in [(0u64, 0u64), (0x0123_4567, 99), (u64::MAX, u64::MAX)] {
            let (mut ours, mut theirs) = (
                Pcg32::new(state, stream),
                rand_pcg::Pcg32::new(state, stream),
            );
            for _ in 0..100 {
                assert_eq!(ours.next_u32(), theirs.next_u32());
            }
            for samples in [0u64, 1, 2, 3, 1000, (1 << 48) + 5, u64::MAX] {
                let (mut a, mut b) = (ours, theirs.clone());
                a.advance_samples(samples);
                b.advance(samples.wrapping_mul(DIMENSIONS_PER_STREAM));
                assert_eq!(a.next_u32(), b.next_u32(), "{samples} samples");
                let (mut a, mut b) = (ours, theirs.clone());
                a.advance(samples);
                b.advance(samples);
                assert_eq!(a.next_u32(), b.next_u32(), "advance {samples}");
            }
        }
        let seed = 7;
        let mut s = IndependentSampler::new(4, seed);
        for (pixel, index) in [
            (UVec2::new(3, 5), 0u64),
            (UVec2::new(3, 5), 9),
            (UVec2::new(0, 1), 9),
        ] {
            s.start(pixel, index);
            let key = pixel_key(seed, pixel.x, pixel.y);
            let mut reference = rand_pcg::Pcg32::new(mix64(key ^ 0x5851_f42d_4c95_7f2d), key);
            reference.advance(index * DIMENSIONS_PER_STREAM);
            let film = Vec2::new(
                unit_f32(reference.next_u32()),
                unit_f32(reference.next_u32()),
            );
            assert_eq!(s.cursor().pixel_2d, film);
            for _ in 0..10 {
                assert_eq!(s.next_1d(), unit_f32(reference.next_u32()));
            }
        }
    }
}
