//! Samplers: who decides each sample value.
//!
//! A [`Sampler`] hands an integrator the coordinates of one sample of one
//! pixel, dimension after dimension, as values in `[0, 1)` (never 1: at most
//! [`ONE_MINUS_EPSILON`]). Which values — independent, stratified, Latin
//! hypercube, or a scrambled low-discrepancy point set — is the sampler's
//! whole job; the warps in [`crate::sampling`] turn them into directions and
//! points.
//!
//! # Determinism
//!
//! Every value is a pure function of (seed, pixel, sample index, dimension,
//! and whether the dimension was drawn by [`Sampler::next_1d`] or as the first
//! of a [`Sampler::next_2d`] pair). Nothing depends on which thread asks or in
//! which order: a `Sampler` holds only the cursor of the sample it is on, and
//! is cloned per thread or per tile. Two renders with the same seed are
//! bit-identical for any thread count.
//!
//! # Passes, sequences and the independence guarantee
//!
//! A sampler is built for a fixed `samples_per_pass` N. The sample index `i`
//! is global per pixel; sample `i` is sample `j = i mod N` of pass
//! `k = ⌊i / N⌋`. Stratified, Latin hypercube, Halton and `qmc-passes`
//! samplers build one N-point set per (pixel, pass) — strata, permutations
//! and scrambles are drawn from a hash of (seed, pixel, pass) — so:
//!
//! - within a pass, the N samples of a pixel are *jointly* stratified (that is
//!   where the variance reduction comes from, and why N should be a perfect
//!   square for `stratified` and a power of two for Sobol');
//! - different passes of a pixel, and different pixels, are independent
//!   replicates: the same distribution, randomized by unrelated hash keys. The
//!   mean of one pass is an unbiased estimate, and K pass means are K
//!   independent, identically distributed estimates (as independent as the
//!   64-bit hash [`hash::mix64`] allows), so the film's per-pixel variance
//!   across passes is an unbiased estimate of the variance of a pass mean.
//!   The independent sampler meets the same guarantee trivially.
//!
//! Beyond one pass the error of such a pixel decreases as `K^-1/2`; the
//! higher-order convergence of stratified and QMC sampling is a function of N.
//!
//! `qmc` instead makes all samples of a pixel one Owen-scrambled Sobol'
//! sequence ([`SobolScope::Sequence`]): pass k is points `kN … kN + N − 1`,
//! every pass of a power-of-two N is a scrambled net, and so are the first
//! `2^m` samples however they are split into passes — a render converges
//! with its total spp, not with N (measured on the Cornell box at 64 spp in
//! 16 passes of 4: RMSE 0.0106 against 0.0179 with independent passes;
//! `docs/sampling.md`). Each pass mean is still unbiased, but pass means are
//! negatively correlated, so the film's variance across passes
//! overestimates the variance of the image: a conservative error bar.
//! [`SamplerKind::spans_passes`] tells the renderer a pass of such a sampler
//! is defined by its first index alone (time-budgeted passes of any size
//! continue the sequence).
//!
//! See `src/sampler/README.md` and `docs/sampling.md`.
//!
//! # Dimension allocation (the contract integrators follow)
//!
//! - Dimensions 0 and 1 are the film position inside the pixel:
//!   [`Sampler::pixel_2d`] returns them and does not move the cursor.
//! - [`Sampler::start_pixel_sample`] puts the cursor at
//!   [`FIRST_FREE_DIMENSION`] (2). [`Sampler::next_1d`] takes one dimension,
//!   [`Sampler::next_2d`] takes two, drawn *as a pair* (jointly stratified
//!   where the sampler can: 2D strata for `stratified`, a 2D net for
//!   Sobol'), so draw a 2D quantity (a lens position, a direction, a point
//!   on a light) with one `next_2d`, never with two `next_1d`.
//! - A dimension must mean the same thing in every sample of a pixel:
//!   stratification works across the N samples *per dimension*. An integrator
//!   uses a fixed layout — e.g. per bounce: light choice (1D), light point
//!   (2D), BSDF lobe (1D), BSDF direction (2D), Russian roulette (1D) — and
//!   draws a value even when a branch does not need it, or jumps to a fixed
//!   per-bounce base with [`Sampler::set_dimension`]. Breaking the contract
//!   is never biased, only less effective.
//! - No limit on the number of dimensions; QMC samplers pad beyond their
//!   base dimensions with independently scrambled, shuffled copies. For
//!   `qmc` the first 32 dimensions (film position and the first ~4 bounces
//!   of a path) are one jointly low-discrepancy point: keep the most
//!   important draws early.

/// Implements `PointSetSampler::cursor` and `cursor_mut` for a sampler
/// whose `PassCursor` is the field `cursor`.
macro_rules! cursor_accessors {
    () => {
        fn cursor(&self) -> &PassCursor {
            &self.cursor
        }

        fn cursor_mut(&mut self) -> &mut PassCursor {
            &mut self.cursor
        }
    };
}

mod halton;
pub mod hash;
mod independent;
mod latin_hypercube;
mod sobol;
mod stratified;

use std::fmt;
use std::str::FromStr;

use glam::{UVec2, Vec2};

pub use halton::HaltonSampler;
pub use hash::ONE_MINUS_EPSILON;
pub use independent::IndependentSampler;
pub use latin_hypercube::LatinHypercubeSampler;
pub use sobol::{SOBOL_DIMENSIONS, SobolLayout, SobolSampler, SobolScope, sobol_u32};
pub use stratified::StratifiedSampler;

use crate::Error;

/// The first dimension after the film position (dimensions 0 and 1).
pub const FIRST_FREE_DIMENSION: u32 = 2;

/// Which sampler to build: the values of the `--sampler` command-line flag.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SamplerKind {
    /// `independent`: PCG32 values, no stratification.
    Independent,
    /// `stratified`: jittered strata per dimension (1D) and per pair (2D).
    Stratified,
    /// `lhs`: Latin hypercube, N strata in every dimension.
    LatinHypercube,
    /// `qmc`: the chosen quasi-Monte Carlo sampler, Owen-scrambled 32D
    /// Sobol' (Joe–Kuo), padded beyond 32 dimensions (chosen by measurement,
    /// see `docs/sampling.md`).
    Qmc,
    /// `halton`: Halton with random digit permutations, the QMC alternative
    /// `qmc` was measured against.
    Halton,
    /// `qmc-passes`: the Sobol' points of `qmc`, but every pass its own
    /// scrambled N-point set, so passes are independent replicates (an
    /// unbiased per-pixel variance estimate) and beyond one pass the error
    /// falls only as `K^-1/2`.
    QmcPasses,
}

impl SamplerKind {
    /// The four kinds the command line documents, in the order of
    /// `--vary sampler=independent,stratified,lhs,qmc`.
    pub const ALL: [SamplerKind; 4] = [
        SamplerKind::Independent,
        SamplerKind::Stratified,
        SamplerKind::LatinHypercube,
        SamplerKind::Qmc,
    ];

    /// The command-line name (what [`FromStr`] accepts).
    pub fn name(self) -> &'static str {
        match self {
            SamplerKind::Independent => "independent",
            SamplerKind::Stratified => "stratified",
            SamplerKind::LatinHypercube => "lhs",
            SamplerKind::Qmc => "qmc",
            SamplerKind::Halton => "halton",
            SamplerKind::QmcPasses => "qmc-passes",
        }
    }

    /// Whether the samples of all passes of a pixel form one point set
    /// (a scrambled sequence): then a pass is defined by its first global
    /// sample index alone, and pass means are not independent (see the
    /// module documentation).
    pub fn spans_passes(self) -> bool {
        self == SamplerKind::Qmc
    }
}

impl fmt::Display for SamplerKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for SamplerKind {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self, Error> {
        [
            SamplerKind::Independent,
            SamplerKind::Stratified,
            SamplerKind::LatinHypercube,
            SamplerKind::Qmc,
            SamplerKind::Halton,
            SamplerKind::QmcPasses,
        ]
        .into_iter()
        .find(|k| k.name() == s)
        .ok_or_else(|| {
            Error::Invalid(format!(
                "unknown sampler \"{s}\": expected one of independent, stratified, lhs, qmc, halton, qmc-passes"
            ))
        })
    }
}

/// A sampler: the per-pixel, per-sample, per-dimension values of a render.
///
/// A closed set with `match` dispatch (the per-sample hot path; pbrt-v4's
/// `TaggedPointer` sampler). Cheap to clone: clone one per thread or tile.
#[derive(Clone, Debug)]
pub enum Sampler {
    /// Independent uniform values.
    Independent(IndependentSampler),
    /// Jittered stratification.
    Stratified(StratifiedSampler),
    /// Latin hypercube sampling.
    LatinHypercube(LatinHypercubeSampler),
    /// Owen-scrambled Sobol' points.
    Sobol(SobolSampler),
    /// Halton points with random digit permutations.
    Halton(HaltonSampler),
}

/// Calls the same method on whichever sampler `self` holds.
macro_rules! dispatch {
    ($self:expr, $s:ident => $call:expr) => {
        match $self {
            Sampler::Independent($s) => $call,
            Sampler::Stratified($s) => $call,
            Sampler::LatinHypercube($s) => $call,
            Sampler::Sobol($s) => $call,
            Sampler::Halton($s) => $call,
        }
    };
}

impl Sampler {
    /// Builds a sampler of `kind` for passes of `samples_per_pass` samples,
    /// randomized by `seed`. Fails on `samples_per_pass = 0`.
    pub fn new(kind: SamplerKind, samples_per_pass: u32, seed: u64) -> Result<Sampler, Error> {
        if samples_per_pass == 0 {
            return Err(Error::Invalid(
                "samples per pass must be at least 1".to_string(),
            ));
        }
        let n = samples_per_pass;
        Ok(match kind {
            SamplerKind::Independent => Sampler::Independent(IndependentSampler::new(n, seed)),
            SamplerKind::Stratified => Sampler::Stratified(StratifiedSampler::new(n, seed)),
            SamplerKind::LatinHypercube => {
                Sampler::LatinHypercube(LatinHypercubeSampler::new(n, seed))
            }
            SamplerKind::Qmc => {
                Sampler::Sobol(SobolSampler::sequence(n, seed, SobolLayout::Global))
            }
            SamplerKind::Halton => Sampler::Halton(HaltonSampler::new(n, seed)),
            SamplerKind::QmcPasses => {
                Sampler::Sobol(SobolSampler::new(n, seed, SobolLayout::Global))
            }
        })
    }

    /// The number of samples per pixel in one pass (N).
    pub fn samples_per_pass(&self) -> u32 {
        dispatch!(self, s => s.cursor().samples_per_pass)
    }

    /// The seed the sampler was built with.
    pub fn seed(&self) -> u64 {
        dispatch!(self, s => s.cursor().seed)
    }

    /// Moves to sample `sample_index` (global: pass `index / N`, sample
    /// `index mod N` within it) of `pixel`, with the cursor at
    /// [`FIRST_FREE_DIMENSION`].
    #[inline]
    pub fn start_pixel_sample(&mut self, pixel: UVec2, sample_index: u64) {
        dispatch!(self, s => s.start(pixel, sample_index))
    }

    /// The film position within the pixel, in `[0, 1)²` (dimensions 0 and 1);
    /// does not move the cursor.
    #[inline]
    pub fn pixel_2d(&self) -> Vec2 {
        dispatch!(self, s => s.cursor().pixel_2d)
    }

    /// The value of the next dimension, in `[0, 1)`.
    ///
    /// The independent sampler's draw (one PCG step) is inlined into the
    /// caller; the point-set samplers' longer hash chains sit behind one
    /// call ([`Sampler::next_1d_point_set`]), so the dispatch stays small
    /// enough to inline at every draw of an integrator.
    #[inline]
    pub fn next_1d(&mut self) -> f32 {
        match self {
            Sampler::Independent(s) => s.next_1d(),
            _ => self.next_1d_point_set(),
        }
    }

    /// The values of the next two dimensions, in `[0, 1)²`, stratified as a
    /// pair (dispatched as [`Sampler::next_1d`]).
    #[inline]
    pub fn next_2d(&mut self) -> Vec2 {
        match self {
            Sampler::Independent(s) => s.next_2d(),
            _ => self.next_2d_point_set(),
        }
    }

    /// `next_1d` of the samplers other than the independent one: a jump
    /// to that sampler's own out-of-line draw, so each draw's code is
    /// register-allocated alone (the QMC draw needs no stack frame).
    #[inline]
    fn next_1d_point_set(&mut self) -> f32 {
        match self {
            Sampler::Independent(s) => s.next_1d(),
            Sampler::Stratified(s) => point_set_next_1d(s),
            Sampler::LatinHypercube(s) => point_set_next_1d(s),
            Sampler::Sobol(s) => point_set_next_1d(s),
            Sampler::Halton(s) => point_set_next_1d(s),
        }
    }

    /// `next_2d` of the samplers other than the independent one (as
    /// [`Sampler::next_1d_point_set`]).
    #[inline]
    fn next_2d_point_set(&mut self) -> Vec2 {
        match self {
            Sampler::Independent(s) => s.next_2d(),
            Sampler::Stratified(s) => point_set_next_2d(s),
            Sampler::LatinHypercube(s) => point_set_next_2d(s),
            Sampler::Sobol(s) => point_set_next_2d(s),
            Sampler::Halton(s) => point_set_next_2d(s),
        }
    }

    /// The dimension the next `next_1d`/`next_2d` will draw.
    pub fn dimension(&self) -> u32 {
        dispatch!(self, s => s.cursor().dimension)
    }

    /// Moves the cursor to `dimension` (for fixed per-bounce layouts). Going
    /// back is allowed and returns the same values again.
    pub fn set_dimension(&mut self, dimension: u32) {
        dispatch!(self, s => s.set_dimension(dimension))
    }

    /// The next `D` dimensions as one point: `next_2d` pairs, then one
    /// `next_1d` when `D` is odd.
    #[inline]
    pub fn next_point<const D: usize>(&mut self) -> [f32; D] {
        let mut p = [0.0; D];
        let mut d = 0;
        while d + 1 < D {
            let u = self.next_2d();
            p[d] = u.x;
            p[d + 1] = u.y;
            d += 2;
        }
        if d < D {
            p[d] = self.next_1d();
        }
        p
    }
}

/// [`PointSetSampler::next_1d`] of one sampler, out of line.
#[inline(never)]
fn point_set_next_1d<S: PointSetSampler>(s: &mut S) -> f32 {
    s.next_1d()
}

/// [`PointSetSampler::next_2d`] of one sampler, out of line.
#[inline(never)]
fn point_set_next_2d<S: PointSetSampler>(s: &mut S) -> Vec2 {
    s.next_2d()
}

/// Tags the key of a pixel's sequence ([`PassCursor::locate_in_sequence`]) so
/// it never equals a pass key (`hash2(pixel key, pass)`).
const SEQUENCE_TAG: u64 = 0x7365_7175_656e_6365;

/// `word_hash(SEQUENCE_TAG)`, computed once.
const SEQUENCE_TAG_HASH: u64 = hash::word_hash(SEQUENCE_TAG);

/// Where a sampler is: pixel, sample, pass and dimension, plus the keys and
/// values every sampler computes once per sample.
#[derive(Clone, Debug)]
pub(crate) struct PassCursor {
    /// Samples per pixel per pass (N ≥ 1).
    pub samples_per_pass: u32,
    /// The render's seed.
    pub seed: u64,
    /// Current pixel.
    pub pixel: UVec2,
    /// Global sample index within the pixel.
    pub sample_index: u64,
    /// Hash of (seed, pixel, pass): the key of this pass's point set (of
    /// the pixel's sequence, after [`PassCursor::locate_in_sequence`]).
    pub pass_key: u64,
    /// Index of the sample within its pass, `sample_index mod N` (within
    /// the pixel's sequence, `sample_index mod 2^32`, after
    /// [`PassCursor::locate_in_sequence`]).
    pub index_in_pass: u32,
    /// Next dimension to draw.
    pub dimension: u32,
    /// Dimensions 0 and 1 of the current sample.
    pub pixel_2d: Vec2,
}

impl PassCursor {
    pub fn new(samples_per_pass: u32, seed: u64) -> PassCursor {
        PassCursor {
            samples_per_pass: samples_per_pass.max(1),
            seed,
            pixel: UVec2::ZERO,
            sample_index: 0,
            pass_key: 0,
            index_in_pass: 0,
            dimension: FIRST_FREE_DIMENSION,
            pixel_2d: Vec2::ZERO,
        }
    }

    /// Moves to a sample; the caller fills `pixel_2d`.
    #[inline]
    pub fn start(&mut self, pixel: UVec2, sample_index: u64) {
        let word = self.locate(pixel, sample_index);
        self.key_pass(word);
    }

    /// Moves to a sample of pass `sample_index / N` without hashing its
    /// key: `index_in_pass` is set, and the returned word is what
    /// [`PassCursor::key_pass`] turns into `pass_key` (the pass number).
    #[inline]
    pub fn locate(&mut self, pixel: UVec2, sample_index: u64) -> u64 {
        self.start_position(pixel, sample_index);
        let n = u64::from(self.samples_per_pass);
        self.index_in_pass = (sample_index % n) as u32;
        sample_index / n
    }

    /// As [`PassCursor::locate`], for a sampler whose passes are
    /// consecutive pieces of one point sequence per pixel: the index is
    /// the global sample index and the word names the pixel's sequence
    /// (one per 2^32 samples, so a longer render continues with a fresh
    /// sequence instead of repeating one).
    #[inline]
    pub fn locate_in_sequence(&mut self, pixel: UVec2, sample_index: u64) -> u64 {
        self.start_position(pixel, sample_index);
        self.index_in_pass = sample_index as u32;
        (sample_index >> 32) ^ SEQUENCE_TAG
    }

    /// The global index of the first sample of the current pass (of the
    /// current 2^32-sample sequence, after
    /// [`PassCursor::locate_in_sequence`]): with the pixel, all that
    /// `pass_key` depends on.
    #[inline]
    pub fn pass_origin(&self) -> u64 {
        self.sample_index - u64::from(self.index_in_pass)
    }

    /// Sets `pass_key` to the key of the current pixel's pass (or
    /// sequence) `word`, a word from [`PassCursor::locate`] or
    /// [`PassCursor::locate_in_sequence`]: a function of (seed, pixel,
    /// word) alone, so a sampler may skip this call while those stay the
    /// same.
    ///
    /// The word of the first 2^32 samples of a sequence, by far the
    /// most common, has its hash tabulated (one `mix64` fewer).
    #[inline]
    pub fn key_pass(&mut self, word: u64) {
        let pixel = self.pixel;
        let hashed = if word == SEQUENCE_TAG {
            SEQUENCE_TAG_HASH
        } else {
            hash::word_hash(word)
        };
        // = hash2(pixel key, word)
        let pixel_key = hash::pixel_key(self.seed, pixel.x, pixel.y);
        self.pass_key = hash::hash2_prehashed(pixel_key, hashed);
    }

    /// Moves to a sample without deriving its pass (`pass_key` and
    /// `index_in_pass` are left as they were): all the independent sampler
    /// needs.
    #[inline]
    pub fn start_position(&mut self, pixel: UVec2, sample_index: u64) {
        self.pixel = pixel;
        self.sample_index = sample_index;
        self.dimension = FIRST_FREE_DIMENSION;
    }
}

/// The behaviour shared by the samplers whose values are pure functions of
/// the pass key, the index in the pass and the dimension.
pub(crate) trait PointSetSampler {
    fn cursor(&self) -> &PassCursor;
    fn cursor_mut(&mut self) -> &mut PassCursor;
    /// The 1D value of dimension `d` of the current sample.
    fn value_1d(&self, d: u32) -> f32;
    /// The 2D value of dimensions `d`, `d + 1` of the current sample.
    fn value_2d(&self, d: u32) -> Vec2;

    #[inline]
    fn start(&mut self, pixel: UVec2, sample_index: u64) {
        self.cursor_mut().start(pixel, sample_index);
        let p = self.value_2d(0);
        self.cursor_mut().pixel_2d = p;
    }

    #[inline]
    fn next_1d(&mut self) -> f32 {
        let d = self.cursor().dimension;
        self.cursor_mut().dimension = d.wrapping_add(1);
        self.value_1d(d)
    }

    #[inline]
    fn next_2d(&mut self) -> Vec2 {
        let d = self.cursor().dimension;
        self.cursor_mut().dimension = d.wrapping_add(2);
        self.value_2d(d)
    }

    fn set_dimension(&mut self, dimension: u32) {
        self.cursor_mut().dimension = dimension;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_parse_from_their_names() {
        for kind in SamplerKind::ALL.into_iter().chain([SamplerKind::Halton]) {
            assert_eq!(kind.name().parse::<SamplerKind>().unwrap(), kind);
        }
        let err = "sobol2".parse::<SamplerKind>().unwrap_err().to_string();
        assert!(err.contains("sobol2") && err.contains("qmc"), "{err}");
        assert!("".parse::<SamplerKind>().is_err());
    }

    #[test]
    fn zero_samples_per_pass_is_an_error() {
        for kind in SamplerKind::ALL {
            assert!(Sampler::new(kind, 0, 1).is_err());
        }
    }
}
