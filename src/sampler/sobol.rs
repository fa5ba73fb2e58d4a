//! The Sobol' sampler: Owen-scrambled Sobol' points, N per pixel per pass.
//!
//! Sobol' (1967) points in base 2 with Joe & Kuo's direction numbers
//! (S. Joe, F. Y. Kuo, "Constructing Sobol sequences with better
//! two-dimensional projections", SIAM J. Sci. Comput. 30, 2008; file
//! `new-joe-kuo-6.21201`), generated here from the primitive polynomials and
//! initial values `m_k` (their first 31 rows, the published data) by the
//! recurrence of Bratley & Fox (ACM TOMS Algorithm 659, 1988). Each
//! coordinate is Owen-scrambled ([`owen_scramble_reversed`]) with its own key per
//! (seed, pixel, pass, dimension), so passes and pixels are independent
//! replicates of a randomized net and every sample is uniform on its domain.
//! For smooth integrands the variance of a pass mean falls as fast as
//! `N^-3` in 2D (Owen 1997, for a (0, m, 2)-net; RMSE `N^-1.5`) when N is a
//! power of two; other N work, with less benefit.
//!
//! Cost per value (the hot path of a QMC render): the direction numbers are
//! stored bit-reversed, so a point comes out in the bit order the scramble
//! works in and one bit reversal remains — one 64-bit reversal for both
//! values of a 2D draw, three byte-table lookups for a 1D value — and the
//! points of the first 64 indices are tabulated (one load instead of a
//! loop over the index's bits); the scramble key is one `mix64` of the
//! pass key and a tabulated word per dimension, and the pass key is
//! hashed once per pixel and pass; the first 32 dimensions of the global
//! layout are drawn inline without a call, and the shuffled index of a
//! padding block is computed once per block and sample (the 32
//! dimensions of a block share it).
//!
//! Two layouts of the sampler's dimensions onto Sobol' dimensions
//! ([`SobolLayout`]); `qmc` uses [`SobolLayout::Global`], chosen by
//! measurement (`docs/sampling.md`):
//!
//! - **Global**: sampler dimension `d` is Sobol' dimension `d mod 32`, one
//!   32-dimensional Sobol' point per sample; dimensions beyond 32 repeat the
//!   32 Sobol' dimensions under a random index shuffle per block of 32
//!   (padding). All dimensions of a block are jointly low-discrepancy, so
//!   integrands that couple dimensions (film position × lens × light × BSDF)
//!   converge faster than `N^-1/2` as a whole. Measured: 7–13× lower RMSE than
//!   padded pairs at N = 1024 on smooth 4D and 6D integrands, 1.7× on a 4D
//!   discontinuous one.
//! - **Padded pairs** (Burley 2020, "Practical Hash-based Owen Scrambling",
//!   §4; the idea of pbrt-v4's `PaddedSobolSampler`): every draw — a
//!   `next_2d` pair or a `next_1d` — is Sobol' dimensions (0, 1), a
//!   (0, 2)-sequence whose first `2^m` points form a (0, m, 2)-net, the best
//!   2D point set base 2 offers, and draws are decorrelated by a random index
//!   permutation per draw ([`permutation_element`]). Each 2D draw alone is
//!   better than under the global layout (1.8× lower RMSE at dimensions 2–3,
//!   3.1× at dimensions 20–21, smooth 2D integrand, N = 1024) but draws are
//!   paired at random, like Latin hypercube sampling, so coupled integrands
//!   converge as `N^-1/2`.

use glam::Vec2;

use super::hash::{
    hash2, hash2_prehashed, owen_scramble_in_reversed_order, owen_scramble_reversed,
    permutation_element, reverse_pair, unit_f32, unit_f32_reversed, word_hash,
};
use super::{PassCursor, PointSetSampler};

/// Sobol' dimensions implemented (Joe & Kuo dimensions 1–32).
pub const SOBOL_DIMENSIONS: usize = 32;

/// Joe & Kuo's primitive polynomials for Sobol' dimensions 1–31 (their
/// dimensions 2–32), as (degree s, interior coefficients a — a_1 is the most
/// significant of its s − 1 bits —, initial direction integers m_1 … m_s).
/// Dimension 0 is the van der Corput sequence (all m_k = 1).
const JOE_KUO: [(u32, u32, [u32; 7]); SOBOL_DIMENSIONS - 1] = [
    (1, 0, [1, 0, 0, 0, 0, 0, 0]),
    (2, 1, [1, 3, 0, 0, 0, 0, 0]),
    (3, 1, [1, 3, 1, 0, 0, 0, 0]),
    (3, 2, [1, 1, 1, 0, 0, 0, 0]),
    (4, 1, [1, 1, 3, 3, 0, 0, 0]),
    (4, 4, [1, 3, 5, 13, 0, 0, 0]),
    (5, 2, [1, 1, 5, 5, 17, 0, 0]),
    (5, 4, [1, 1, 5, 5, 5, 0, 0]),
    (5, 7, [1, 1, 7, 11, 19, 0, 0]),
    (5, 11, [1, 1, 5, 1, 1, 0, 0]),
    (5, 13, [1, 1, 1, 3, 11, 0, 0]),
    (5, 14, [1, 3, 5, 5, 31, 0, 0]),
    (6, 1, [1, 3, 3, 9, 7, 49, 0]),
    (6, 13, [1, 1, 1, 15, 21, 21, 0]),
    (6, 16, [1, 3, 1, 13, 27, 49, 0]),
    (6, 19, [1, 1, 1, 15, 7, 5, 0]),
    (6, 22, [1, 3, 1, 15, 13, 25, 0]),
    (6, 25, [1, 1, 5, 5, 19, 61, 0]),
    (7, 1, [1, 3, 7, 11, 23, 15, 103]),
    (7, 4, [1, 3, 7, 13, 13, 15, 69]),
    (7, 7, [1, 1, 3, 13, 7, 35, 63]),
    (7, 8, [1, 3, 5, 9, 1, 25, 53]),
    (7, 14, [1, 3, 1, 13, 9, 35, 107]),
    (7, 19, [1, 3, 1, 5, 27, 61, 31]),
    (7, 21, [1, 1, 5, 11, 19, 41, 61]),
    (7, 28, [1, 3, 5, 3, 3, 13, 69]),
    (7, 31, [1, 1, 7, 13, 1, 19, 1]),
    (7, 32, [1, 3, 7, 5, 13, 19, 59]),
    (7, 37, [1, 1, 3, 9, 25, 29, 41]),
    (7, 41, [1, 3, 5, 13, 23, 1, 55]),
    (7, 42, [1, 3, 7, 3, 13, 59, 17]),
];

/// The 32 direction numbers `v_k = m_k / 2^k` (as 32-bit fractions) of one
/// dimension, by the recurrence
/// `m_k = 2 a_1 m_{k−1} ⊕ 4 a_2 m_{k−2} ⊕ … ⊕ 2^{s−1} a_{s−1} m_{k−s+1}
///        ⊕ 2^s m_{k−s} ⊕ m_{k−s}`.
const fn direction_numbers(s: u32, a: u32, m_init: [u32; 7]) -> [u32; 32] {
    let s = s as usize;
    let mut m = [0u64; 32];
    let mut k = 0;
    while k < 32 {
        m[k] = if k < s {
            m_init[k] as u64
        } else {
            let mut v = m[k - s] ^ (m[k - s] << s);
            let mut j = 1;
            while j < s {
                if (a >> (s - 1 - j)) & 1 == 1 {
                    v ^= m[k - j] << j;
                }
                j += 1;
            }
            v
        };
        k += 1;
    }
    let mut v = [0u32; 32];
    let mut k = 0;
    while k < 32 {
        v[k] = (m[k] << (31 - k)) as u32;
        k += 1;
    }
    v
}

/// Direction numbers of every implemented dimension, built at compile time.
const DIRECTIONS: [[u32; 32]; SOBOL_DIMENSIONS] = {
    let mut table = [[0u32; 32]; SOBOL_DIMENSIONS];
    let mut k = 0;
    while k < 32 {
        table[0][k] = 1 << (31 - k);
        k += 1;
    }
    let mut d = 1;
    while d < SOBOL_DIMENSIONS {
        let (s, a, m) = JOE_KUO[d - 1];
        table[d] = direction_numbers(s, a, m);
        d += 1;
    }
    table
};

/// [`DIRECTIONS`] with every direction number bit-reversed: XORing them
/// gives the bit-reversed coordinate, which is what the Owen scramble
/// works on ([`owen_scramble_reversed`]).
const DIRECTIONS_REVERSED: [[u32; 32]; SOBOL_DIMENSIONS] = {
    let mut table = [[0u32; 32]; SOBOL_DIMENSIONS];
    let mut d = 0;
    while d < SOBOL_DIMENSIONS {
        let mut k = 0;
        while k < 32 {
            table[d][k] = DIRECTIONS[d][k].reverse_bits();
            k += 1;
        }
        d += 1;
    }
    table
};

/// Indices whose points are tabulated ([`LOW_POINTS_REVERSED`]): those
/// below 64, every index of a pixel's sequence up to 64 spp.
const TABULATED_INDICES: u32 = 64;

/// `sobol_reversed(i, d)` for every index `i` below [`TABULATED_INDICES`]
/// and every dimension `d`, built at compile time (8 KiB; the samples of
/// a pixel read its first rows). A coordinate is the XOR of the direction
/// numbers of its index's set bits, so any index's coordinate is the row
/// of its low 6 bits XOR the direction numbers of its higher bits.
const LOW_POINTS_REVERSED: [[u32; SOBOL_DIMENSIONS]; TABULATED_INDICES as usize] = {
    let mut table = [[0u32; SOBOL_DIMENSIONS]; TABULATED_INDICES as usize];
    let mut i = 1;
    while i < TABULATED_INDICES as usize {
        // Row i = row (i without its lowest set bit) XOR that bit's
        // direction numbers.
        let k = i.trailing_zeros() as usize;
        let mut d = 0;
        while d < SOBOL_DIMENSIONS {
            table[i][d] = table[i & (i - 1)][d] ^ DIRECTIONS_REVERSED[d][k];
            d += 1;
        }
        i += 1;
    }
    table
};

/// `sobol_u32(index, dimension).reverse_bits()`, from the reversed
/// direction numbers: the tabulated row of the low bits of `index`
/// ([`LOW_POINTS_REVERSED`]), then one XOR per higher set bit.
#[inline]
fn sobol_reversed(index: u32, dimension: usize) -> u32 {
    let dimension = dimension % SOBOL_DIMENSIONS;
    let v = &DIRECTIONS_REVERSED[dimension];
    let mut x = LOW_POINTS_REVERSED[(index % TABULATED_INDICES) as usize][dimension];
    let mut i = index & !(TABULATED_INDICES - 1);
    while i != 0 {
        x ^= v[(i.trailing_zeros() % 32) as usize];
        i &= i - 1;
    }
    x
}

/// Coordinate `dimension` (below [`SOBOL_DIMENSIONS`]) of Sobol' point
/// `index`, unscrambled, as a 32-bit fraction (natural, not Gray-code,
/// order: the first `2^m` points are the same set either way).
#[inline]
pub fn sobol_u32(index: u32, dimension: usize) -> u32 {
    if dimension == 0 {
        return index.reverse_bits();
    }
    let v = &DIRECTIONS[dimension];
    let mut x = 0;
    let mut i = index;
    let mut k = 0;
    while i != 0 {
        if i & 1 == 1 {
            x ^= v[k];
        }
        i >>= 1;
        k += 1;
    }
    x
}

/// How the sampler's dimensions map onto Sobol' dimensions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SobolLayout {
    /// Every draw is Sobol' dimensions (0, 1) with its own index shuffle.
    PaddedPairs,
    /// Dimension `d` is Sobol' dimension `d mod 32`, shuffled per block of 32.
    Global,
}

/// Which samples of a pixel form one scrambled point set.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SobolScope {
    /// Every pass of N samples is its own scrambled N-point set (keys per
    /// pixel and pass): passes are independent replicates, so the spread of
    /// K pass means estimates the variance without bias, but beyond one
    /// pass the error falls only as `K^-1/2`.
    Passes,
    /// All samples of a pixel are one scrambled Sobol' sequence (keys per
    /// pixel): pass k of N samples is points `kN … kN + N − 1`. With N a
    /// power of two every pass, and the first `2^m` samples whatever the
    /// pass size, are scrambled (t, m, s)-nets — the Sobol' points are a
    /// (t, s)-sequence in base 2 (Niederreiter 1987), and padding blocks
    /// shuffle indices by [`shell_shuffle`], which maps every aligned block
    /// of `2^m` indices onto itself — so a render of `2^m` spp converges like one `2^m`-point
    /// set however it is split into passes. Pass means are then negatively
    /// correlated, and their spread overestimates the variance of the image.
    Sequence,
}

/// Domain-separation tags for the hash keys of one draw.
const TAG_SHUFFLE: u64 = 0x736f_626f_6c5f_7368;
const TAG_SCRAMBLE: u64 = 0x736f_626f_6c5f_7363;

/// `word_hash(TAG_SHUFFLE)`, computed once.
const TAG_SHUFFLE_HASH: u64 = word_hash(TAG_SHUFFLE);

/// Sampler dimensions whose words are tabulated (a path of depth 8
/// with one light sample uses 4 + 7·8 = 60).
const TABULATED_DIMENSIONS: usize = 128;

/// `word_hash(d)` for the first [`TABULATED_DIMENSIONS`] dimensions, built
/// at compile time: a dimension's shuffle key (padded pairs) then costs
/// one `mix64` instead of two, with the same value.
const DIMENSION_HASH: [u64; TABULATED_DIMENSIONS] = {
    let mut table = [0u64; TABULATED_DIMENSIONS];
    let mut d = 0;
    while d < TABULATED_DIMENSIONS {
        table[d] = word_hash(d as u64);
        d += 1;
    }
    table
};

/// [`scramble_word`] for the first [`TABULATED_DIMENSIONS`] dimensions.
const SCRAMBLE_WORD: [u64; TABULATED_DIMENSIONS] = {
    let mut table = [0u64; TABULATED_DIMENSIONS];
    let mut d = 0;
    while d < TABULATED_DIMENSIONS {
        table[d] = word_hash(d as u64 ^ TAG_SCRAMBLE);
        d += 1;
    }
    table
};

/// `word_hash(d)`, from the table when `d` is in it.
#[inline]
fn dimension_hash(d: u32) -> u64 {
    match DIMENSION_HASH.get(d as usize) {
        Some(&h) => h,
        None => word_hash(u64::from(d)),
    }
}

/// The hashed word of dimension `d`'s scramble key,
/// `word_hash(d ^ TAG_SCRAMBLE)` (from the table when `d` is in it): the
/// key is then `hash2_prehashed(pass_key, scramble_word(d))` =
/// `hash2(pass_key, d ^ TAG_SCRAMBLE)`, one `mix64` per value. The tag
/// keeps these words apart from the dimensions' shuffle words and the
/// padding blocks' `!block`.
#[inline]
fn scramble_word(d: u32) -> u64 {
    match SCRAMBLE_WORD.get(d as usize) {
        Some(&h) => h,
        None => scramble_word_untabulated(d),
    }
}

/// [`scramble_word`] beyond the table (paths deeper than ~18 bounces).
#[cold]
#[inline(never)]
fn scramble_word_untabulated(d: u32) -> u64 {
    word_hash(u64::from(d) ^ TAG_SCRAMBLE)
}

/// A random bijection of the sequence indices that maps every aligned block
/// of `2^m` indices onto itself as a nested (Owen) permutation: index `i`
/// keeps its highest set bit (its "shell" `[2^j, 2^{j+1})`; 0 and 1 form
/// the first) and the bits below it are nested-uniform scrambled, each
/// flipped by a hash of the more significant bits (Burley 2020, §4, whose
/// shuffle scrambles all 32 bits). The first `2^m` indices map onto
/// themselves, so padding dimensions draw the same Sobol' points as the
/// first block, re-paired at random within shells — and a shuffled index
/// is no larger than the index, so generating its point takes as few
/// steps as the unshuffled one (a full 32-bit scramble made the padding
/// blocks' Sobol' loop run ~16 steps per value).
#[inline]
fn shell_shuffle(i: u32, key: u64) -> u32 {
    let low = if i < 2 {
        1
    } else {
        (1u32 << (31 - i.leading_zeros())) - 1
    };
    (i & !low) | (owen_scramble_reversed(i.reverse_bits(), key) & low)
}

/// Owen-scrambled Sobol' points.
#[derive(Clone, Debug)]
pub struct SobolSampler {
    cursor: PassCursor,
    layout: SobolLayout,
    scope: SobolScope,
    /// The global layout's padding block (≥ 1) whose shuffled point index
    /// `padding_index` holds for the current sample; 0 = none yet. The 32
    /// dimensions of a block share that index, so it is computed once per
    /// block and sample instead of once per value.
    padding_block: u32,
    /// The shuffled index of `padding_block`.
    padding_index: u32,
}

impl SobolSampler {
    /// A Sobol' sampler for passes of `samples_per_pass` samples (best when
    /// a power of two), each pass its own point set ([`SobolScope::Passes`]).
    pub fn new(samples_per_pass: u32, seed: u64, layout: SobolLayout) -> SobolSampler {
        SobolSampler::with_scope(samples_per_pass, seed, layout, SobolScope::Passes)
    }

    /// A Sobol' sampler whose passes of `samples_per_pass` samples are
    /// consecutive pieces of one sequence per pixel ([`SobolScope::Sequence`]).
    pub fn sequence(samples_per_pass: u32, seed: u64, layout: SobolLayout) -> SobolSampler {
        SobolSampler::with_scope(samples_per_pass, seed, layout, SobolScope::Sequence)
    }

    /// A Sobol' sampler of the given layout and scope.
    fn with_scope(
        samples_per_pass: u32,
        seed: u64,
        layout: SobolLayout,
        scope: SobolScope,
    ) -> SobolSampler {
        let mut sampler = SobolSampler {
            cursor: PassCursor::new(samples_per_pass, seed),
            layout,
            scope,
            padding_block: 0,
            padding_index: 0,
        };
        // Sample 0 of pixel (0, 0), keyed: `start` relies on `pass_key`
        // always being the key of the cursor's pixel and pass.
        let word = sampler.locate(glam::UVec2::ZERO, 0);
        sampler.cursor.key_pass(word);
        sampler
    }

    /// The layout of dimensions.
    pub fn layout(&self) -> SobolLayout {
        self.layout
    }

    /// Moves the cursor to a sample of the scope's pass (or sequence),
    /// `pass_key` not yet updated; returns the word that keys it.
    #[inline]
    fn locate(&mut self, pixel: glam::UVec2, sample_index: u64) -> u64 {
        match self.scope {
            SobolScope::Passes => self.cursor.locate(pixel, sample_index),
            SobolScope::Sequence => self.cursor.locate_in_sequence(pixel, sample_index),
        }
    }

    /// The point index of the current sample for the draw keyed by `key`:
    /// a random permutation of the pass's N indices, or (sequence)
    /// [`shell_shuffle`] of the sequence index, which keeps every aligned
    /// block of `2^m` indices in place.
    #[inline]
    fn shuffled_index(&self, key: u64) -> u32 {
        let c = &self.cursor;
        let key = hash2_prehashed(key, TAG_SHUFFLE_HASH);
        match self.scope {
            SobolScope::Passes => permutation_element(c.index_in_pass, c.samples_per_pass, key),
            SobolScope::Sequence => shell_shuffle(c.index_in_pass, key),
        }
    }

    /// Sobol' coordinate `sobol_dim` of point `index`, scrambled by the key
    /// of sampler dimension `d`, still bit-reversed (the value is
    /// [`unit_f32`] of its reversal: [`unit_f32_reversed`],
    /// [`SobolSampler::pair`]).
    #[inline]
    fn scrambled_bits(&self, index: u32, sobol_dim: usize, d: u32) -> u32 {
        let key = hash2_prehashed(self.cursor.pass_key, scramble_word(d));
        owen_scramble_in_reversed_order(sobol_reversed(index, sobol_dim), key)
    }

    /// Sobol' coordinate `sobol_dim` of point `index`, scrambled by the key
    /// of sampler dimension `d`.
    #[inline]
    fn scrambled(&self, index: u32, sobol_dim: usize, d: u32) -> f32 {
        unit_f32_reversed(self.scrambled_bits(index, sobol_dim, d))
    }

    /// The 2D value of the bit-reversed scrambled coordinates `x`, `y`:
    /// one 64-bit reversal for both.
    #[inline]
    fn pair(x: u32, y: u32) -> Vec2 {
        let (x, y) = reverse_pair(x, y);
        Vec2::new(unit_f32(x), unit_f32(y))
    }

    /// The point index of padding block `block` (≥ 1) of the global layout:
    /// the sample's index under that block's random shuffle. Out of line
    /// (once per block and sample), so that the per-value path needs few
    /// registers.
    #[cold]
    #[inline(never)]
    fn padding_shuffle(&self, block: u32) -> u32 {
        self.shuffled_index(hash2(self.cursor.pass_key, !u64::from(block)))
    }

    /// The point index of dimension `d` under the global layout.
    #[inline]
    fn global_index(&self, d: u32) -> u32 {
        match d / SOBOL_DIMENSIONS as u32 {
            0 => self.cursor.index_in_pass,
            block => self.padding_shuffle(block),
        }
    }

    /// [`SobolSampler::global_index`], remembering the last padding block's
    /// index for the other dimensions of the block.
    #[inline]
    fn global_index_cached(&mut self, d: u32) -> u32 {
        match d / SOBOL_DIMENSIONS as u32 {
            0 => self.cursor.index_in_pass,
            block if block == self.padding_block => self.padding_index,
            block => {
                self.padding_index = self.padding_shuffle(block);
                self.padding_block = block;
                self.padding_index
            }
        }
    }

    /// Dimension `d` under the global layout, given its point index, still
    /// bit-reversed ([`SobolSampler::scrambled_bits`]).
    #[inline]
    fn global_bits(&self, index: u32, d: u32) -> u32 {
        self.scrambled_bits(index, d as usize % SOBOL_DIMENSIONS, d)
    }

    /// Dimension `d` under the padded-pairs layout (out of line: the
    /// `qmc` sampler uses the global layout).
    #[inline(never)]
    fn padded_1d(&self, d: u32) -> f32 {
        let index = self.shuffled_index(hash2_prehashed(self.cursor.pass_key, dimension_hash(d)));
        self.scrambled(index, 0, d)
    }

    /// Dimensions `d`, `d + 1` under the padded-pairs layout (out of line,
    /// as [`SobolSampler::padded_1d`]).
    #[inline(never)]
    fn padded_2d(&self, d: u32) -> Vec2 {
        let index = self.shuffled_index(hash2_prehashed(self.cursor.pass_key, dimension_hash(d)));
        SobolSampler::pair(
            self.scrambled_bits(index, 0, d),
            self.scrambled_bits(index, 1, d.wrapping_add(1)),
        )
    }
}

impl PointSetSampler for SobolSampler {
    cursor_accessors!();

    #[inline]
    fn value_1d(&self, d: u32) -> f32 {
        match self.layout {
            SobolLayout::PaddedPairs => self.padded_1d(d),
            SobolLayout::Global => unit_f32_reversed(self.global_bits(self.global_index(d), d)),
        }
    }

    #[inline]
    fn value_2d(&self, d: u32) -> Vec2 {
        match self.layout {
            SobolLayout::PaddedPairs => self.padded_2d(d),
            SobolLayout::Global => {
                let e = d.wrapping_add(1);
                SobolSampler::pair(
                    self.global_bits(self.global_index(d), d),
                    self.global_bits(self.global_index(e), e),
                )
            }
        }
    }

    /// Moves to a sample, hashing the pass key (four `mix64`) only when
    /// the pixel or the pass (sequence) changes: the samples of a pixel in
    /// one pass are drawn one after the other, and the key is a function
    /// of the pixel and the pass's first sample index alone
    /// ([`PassCursor::pass_origin`]).
    ///
    /// (A table of the 32 dimensions' scramble keys per pass key was
    /// tried and measured worse: passes are often one sample per pixel
    /// (`Settings::pass_spp`), and the larger sampler costs more in every
    /// per-lane copy of the batched driver than it saves.)
    #[inline]
    fn start(&mut self, pixel: glam::UVec2, sample_index: u64) {
        let keyed = (self.cursor.pixel, self.cursor.pass_origin());
        let word = self.locate(pixel, sample_index);
        if (pixel, self.cursor.pass_origin()) != keyed {
            self.cursor.key_pass(word);
        }
        self.padding_block = 0;
        self.cursor.pixel_2d = self.value_2d(0);
    }

    /// The first 32 dimensions of the global layout — most draws of a
    /// path — inline and call-free; padding blocks
    /// and the padded-pairs layout out of line ([`SobolSampler::draw_1d`]).
    #[inline]
    fn next_1d(&mut self) -> f32 {
        let d = self.cursor.dimension;
        self.cursor.dimension = d.wrapping_add(1);
        if self.layout == SobolLayout::Global && d < SOBOL_DIMENSIONS as u32 {
            unit_f32_reversed(self.scrambled_bits(self.cursor.index_in_pass, d as usize, d))
        } else {
            self.draw_1d(d)
        }
    }

    /// As [`SobolSampler::next_1d`], for the pair (d, d + 1).
    #[inline]
    fn next_2d(&mut self) -> Vec2 {
        let d = self.cursor.dimension;
        let e = d.wrapping_add(1);
        self.cursor.dimension = d.wrapping_add(2);
        if self.layout == SobolLayout::Global && e < SOBOL_DIMENSIONS as u32 {
            let index = self.cursor.index_in_pass;
            SobolSampler::pair(
                self.scrambled_bits(index, d as usize, d),
                self.scrambled_bits(index, e as usize, e),
            )
        } else {
            self.draw_2d(d)
        }
    }
}

impl SobolSampler {
    /// Dimension `d` drawn by `next_1d` beyond the inline case.
    #[inline(never)]
    fn draw_1d(&mut self, d: u32) -> f32 {
        match self.layout {
            SobolLayout::Global => {
                let index = self.global_index_cached(d);
                unit_f32_reversed(self.global_bits(index, d))
            }
            SobolLayout::PaddedPairs => self.padded_1d(d),
        }
    }

    /// Dimensions `d`, `d + 1` drawn by `next_2d` beyond the inline case.
    #[inline(never)]
    fn draw_2d(&mut self, d: u32) -> Vec2 {
        match self.layout {
            SobolLayout::Global => {
                let e = d.wrapping_add(1);
                let (i, j) = (self.global_index_cached(d), self.global_index_cached(e));
                SobolSampler::pair(self.global_bits(i, d), self.global_bits(j, e))
            }
            SobolLayout::PaddedPairs => self.padded_2d(d),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::FIRST_FREE_DIMENSION;
    use super::*;

    /// Whether the first `2^m` points of dimensions `dims` have exactly one
    /// point in every elementary box `Π [c_i 2^-k_i, (c_i + 1) 2^-k_i)` with
    /// `Σ k_i = m` and `k_i ≥ 0` (a (0, m, s)-net when every box is tested).
    fn is_zero_net(m: u32, dims: &[usize], ks: &[u32]) -> bool {
        let n = 1u32 << m;
        let mut seen = std::collections::HashSet::new();
        (0..n).all(|i| {
            let cell: Vec<u32> = dims
                .iter()
                .zip(ks)
                .map(|(&d, &k)| {
                    if k == 0 {
                        0
                    } else {
                        sobol_u32(i, d) >> (32 - k)
                    }
                })
                .collect();
            seen.insert(cell)
        })
    }

    #[test]
    fn prehashed_keys_equal_the_chained_hashes() {
        let key = 0x0123_4567_89ab_cdefu64;
        for d in [0u32, 1, 2, 63, 127, 128, 1000] {
            assert_eq!(
                hash2_prehashed(key, dimension_hash(d)),
                hash2(key, u64::from(d))
            );
        }
        for d in [0u32, 5, 127, 128, 4000] {
            assert_eq!(
                hash2_prehashed(key, scramble_word(d)),
                hash2(key, u64::from(d) ^ TAG_SCRAMBLE)
            );
        }
        assert_eq!(
            hash2_prehashed(key, TAG_SHUFFLE_HASH),
            hash2(key, TAG_SHUFFLE)
        );
    }

    #[test]
    fn reversed_points_are_the_bit_reversed_points() {
        for d in 0..SOBOL_DIMENSIONS {
            for i in (0..300u32).chain([u32::MAX, 0x8000_0001, 0x1234_5678]) {
                assert_eq!(sobol_reversed(i, d), sobol_u32(i, d).reverse_bits());
            }
        }
    }

    /// The indices the table and loop of `sobol_reversed` must get right:
    /// all below 4096, and around every power of two up to `u32::MAX`.
    fn test_indices() -> Vec<u32> {
        let mut indices: Vec<u32> = (0..4096).collect();
        for k in 0..32 {
            let p = 1u32 << k;
            indices.extend([p - 1, p, p + 1, p | (p - 1), p | 63, !p]);
        }
        let mut state = 0x5eed_u64;
        for _ in 0..2000 {
            state = super::super::hash::mix64(state);
            indices.extend([state as u32, (state >> 40) as u32]);
        }
        indices.push(u32::MAX);
        indices
    }

    #[test]
    fn tabulated_points_are_the_straightforward_points() {
        for (i, row) in LOW_POINTS_REVERSED.iter().enumerate() {
            for (d, &x) in row.iter().enumerate() {
                assert_eq!(
                    x,
                    sobol_u32(i as u32, d).reverse_bits(),
                    "index {i}, dim {d}"
                );
            }
        }
        for d in 0..SOBOL_DIMENSIONS {
            for i in test_indices() {
                assert_eq!(
                    sobol_reversed(i, d),
                    sobol_u32(i, d).reverse_bits(),
                    "index {i}, dimension {d}"
                );
            }
        }
    }

    /// Dimension `d` of sample `sample_index` of `pixel`, from the hash
    /// primitives alone (no tables, no cached keys, no shared reversals):
    /// what the sampler's draws must equal.
    fn reference_value(
        s: &SobolSampler,
        pixel: glam::UVec2,
        sample_index: u64,
        d: u32,
        pair_second: bool,
    ) -> f32 {
        let c = &s.cursor;
        let n = u64::from(c.samples_per_pass);
        let (index, word) = match s.scope {
            SobolScope::Passes => ((sample_index % n) as u32, sample_index / n),
            SobolScope::Sequence => (
                sample_index as u32,
                (sample_index >> 32) ^ super::super::SEQUENCE_TAG,
            ),
        };
        let pass_key = hash2(
            super::super::hash::pixel_key(c.seed, pixel.x, pixel.y),
            word,
        );
        let shuffle = |key: u64| {
            let key = hash2(key, TAG_SHUFFLE);
            match s.scope {
                SobolScope::Passes => permutation_element(index, c.samples_per_pass, key),
                SobolScope::Sequence => shell_shuffle(index, key),
            }
        };
        let (point, sobol_dim) = match s.layout {
            SobolLayout::Global => match d / SOBOL_DIMENSIONS as u32 {
                0 => (index, d as usize),
                block => (
                    shuffle(hash2(pass_key, !u64::from(block))),
                    d as usize % SOBOL_DIMENSIONS,
                ),
            },
            // The pair's index is keyed by its first dimension.
            SobolLayout::PaddedPairs => {
                let first = d - u32::from(pair_second);
                (
                    shuffle(hash2(pass_key, u64::from(first))),
                    usize::from(pair_second),
                )
            }
        };
        let key = hash2(pass_key, u64::from(d) ^ TAG_SCRAMBLE);
        let bits = sobol_u32(point, sobol_dim);
        // The scramble in natural bit order: reverse in, reverse out.
        unit_f32(owen_scramble_reversed(bits.reverse_bits(), key))
    }

    /// Every draw — film position, `next_1d`, `next_2d`, through padding
    /// blocks — equals the straightforward computation, for both scopes
    /// and layouts, pass sizes 1, 3, 4 and 64, and sample indices at the
    /// edges of the point table, of powers of two and of the 2^32-sample
    /// sequences, with the pixel changing, staying and coming back (the
    /// cached pass key must follow).
    #[test]
    fn draws_equal_the_straightforward_values() {
        let mut indices: Vec<u64> = (0..70).chain([127, 128, 255, 256, 1023, 4097]).collect();
        for k in 10..=33 {
            indices.extend([(1u64 << k) - 1, 1 << k, (1 << k) + 1]);
        }
        indices.extend([u64::from(u32::MAX), (5 << 32) + 63, u64::MAX - 1, u64::MAX]);
        let pixels = [(0, 0), (0, 0), (1, 0), (0, 1), (255, 3), (0, 0)].map(glam::UVec2::from);
        // A draw pattern: true = next_2d, false = next_1d (from dimension 2
        // to past the second padding block).
        let pattern = [false, true, false, true, false, true, true, false];
        for layout in [SobolLayout::Global, SobolLayout::PaddedPairs] {
            for n in [1, 3, 4, 64] {
                for mut s in [
                    SobolSampler::new(n, 11, layout),
                    SobolSampler::sequence(n, 11, layout),
                ] {
                    for &pixel in &pixels {
                        for &i in &indices {
                            s.start(pixel, i);
                            let p = s.cursor.pixel_2d;
                            let at = |d, second| reference_value(&s, pixel, i, d, second);
                            let film = glam::Vec2::new(at(0, false), at(1, true));
                            assert_eq!(p, film, "{layout:?} {n} {pixel} {i}");
                            let mut d = FIRST_FREE_DIMENSION;
                            for &two in pattern.iter().cycle().take(48) {
                                if two {
                                    let v = s.next_2d();
                                    let r = glam::Vec2::new(
                                        reference_value(&s, pixel, i, d, false),
                                        reference_value(&s, pixel, i, d + 1, true),
                                    );
                                    assert_eq!(v, r, "{layout:?} {n} {pixel} {i} 2D {d}");
                                    d += 2;
                                } else {
                                    let v = s.next_1d();
                                    let r = reference_value(&s, pixel, i, d, false);
                                    assert_eq!(v, r, "{layout:?} {n} {pixel} {i} 1D {d}");
                                    d += 1;
                                }
                            }
                            assert!(d > 2 * SOBOL_DIMENSIONS as u32 + 2, "{d}");
                        }
                    }
                }
            }
        }
    }

    /// The cached padding-block index gives the values of the uncached
    /// `value_1d`/`value_2d`, through blocks and back.
    #[test]
    fn padding_cache_keeps_the_values() {
        let mut s = SobolSampler::new(16, 3, SobolLayout::Global);
        for index in [0u64, 5, 21] {
            s.start(glam::UVec2::new(4, 9), index);
            for d in (2..140).step_by(3) {
                s.set_dimension(d);
                let v = s.next_2d();
                assert_eq!(v, s.value_2d(d), "dimension {d}");
                assert_eq!(s.next_1d(), s.value_1d(d + 2), "dimension {}", d + 2);
            }
        }
    }

    #[test]
    fn shell_shuffle_permutes_every_aligned_block_onto_itself() {
        for key in [1u64, 0x9e37_79b9_7f4a_7c15, u64::MAX] {
            let key = super::super::hash::mix64(key);
            let image: Vec<u32> = (0..1024).map(|i| shell_shuffle(i, key)).collect();
            // Each aligned block of 2^m indices (m = 0 … 10) maps onto itself.
            for m in 1..=10 {
                for block in image.chunks(1 << m) {
                    let first = block.iter().min().unwrap() & !((1 << m) - 1);
                    let mut sorted = block.to_vec();
                    sorted.sort_unstable();
                    let expected: Vec<u32> = (first..first + (1 << m)).collect();
                    assert_eq!(sorted, expected, "m = {m}");
                }
            }
            // Not the identity, and never larger than the shell.
            assert!(image.iter().enumerate().any(|(i, &j)| i as u32 != j));
            let top = (0..1024u32).map(|i| i.max(1).ilog2());
            assert!(image.iter().zip(top).all(|(&j, t)| j.max(1).ilog2() == t));
        }
    }

    #[test]
    fn joe_kuo_entries_are_valid() {
        // Each polynomial is primitive over GF(2) (x has order 2^s − 1 modulo
        // it) and each initial m_k is odd and below 2^k; distinct entries.
        for (d, &(s, a, m)) in JOE_KUO.iter().enumerate() {
            let poly = (1u64 << s) | (u64::from(a) << 1) | 1;
            let mut x = 1u64;
            let mut order = 0u64;
            loop {
                x <<= 1;
                if x >> s & 1 == 1 {
                    x ^= poly;
                }
                order += 1;
                if x == 1 {
                    break;
                }
            }
            assert_eq!(order, (1 << s) - 1, "dimension {}: not primitive", d + 1);
            for (k, &mk) in m.iter().take(s as usize).enumerate() {
                assert!(
                    mk % 2 == 1 && mk < 1 << (k + 1),
                    "dimension {}: m_{}",
                    d + 1,
                    k + 1
                );
            }
            for &(s2, a2, _) in &JOE_KUO[..d] {
                assert!(
                    (s2, a2) != (s, a),
                    "dimension {}: repeated polynomial",
                    d + 1
                );
            }
        }
    }

    #[test]
    fn every_dimension_is_a_one_dimensional_net() {
        for d in 0..SOBOL_DIMENSIONS {
            for m in 0..=12 {
                assert!(is_zero_net(m, &[d], &[m]), "dimension {d}, m = {m}");
            }
        }
    }

    #[test]
    fn dimensions_zero_and_one_form_zero_m_two_nets() {
        for m in 0..=12 {
            for kx in 0..=m {
                assert!(is_zero_net(m, &[0, 1], &[kx, m - kx]), "m = {m}, kx = {kx}");
            }
        }
    }

    #[test]
    fn negative_control_dimensions_two_and_three_are_not_zero_nets() {
        // Sobol' dimensions 2 and 3 have t > 0: some elementary box holds two
        // points, so the net check can fail (and padding pairs matters).
        let m = 8;
        assert!((0..=m).any(|kx| !is_zero_net(m, &[2, 3], &[kx, m - kx])));
    }

    #[test]
    fn first_points_match_the_published_sequence() {
        // The first eight 3D Sobol' points in Gray-code order (index
        // i ^ (i >> 1)), as SciPy's unscrambled `qmc.Sobol(d=3)` lists them.
        let expected = [
            [0.0, 0.0, 0.0],
            [0.5, 0.5, 0.5],
            [0.75, 0.25, 0.25],
            [0.25, 0.75, 0.75],
            [0.375, 0.375, 0.625],
            [0.875, 0.875, 0.125],
            [0.625, 0.125, 0.875],
            [0.125, 0.625, 0.375],
        ];
        for (i, point) in expected.iter().enumerate() {
            let gray = (i ^ (i >> 1)) as u32;
            for (d, &x) in point.iter().enumerate() {
                let got = f64::from(sobol_u32(gray, d)) / 4_294_967_296.0;
                assert_eq!(got, x, "point {i}, dimension {d}");
            }
        }
    }
}
