//! Hashing, permutations and scrambles: the randomness of every sampler.
//!
//! Every sample value in ember is a pure function of (seed, pixel, sample
//! index, dimension). The functions here turn those integers into the random
//! choices a sampler needs — a 64-bit key, a random permutation element, a
//! nested uniform (Owen) scramble, a uniform `f32` — without any state, so the
//! values cannot depend on thread count or scheduling.
//!
//! Three constructions, and why each is what it is:
//!
//! - [`mix64`] is the SplitMix64 finalizer (Steele, Lea & Flood, "Fast
//!   splittable pseudorandom number generators", OOPSLA 2014, with D. Stafford's
//!   "Mix13" constants). It is a bijection of `u64` with full avalanche, so
//!   keys of neighbouring pixels (x, x + 1) are unrelated.
//! - [`permutation_element`] evaluates one element of a random permutation of
//!   `0..n` without building it, by cycle-walking a bijective hash of
//!   `ceil(log2 n)`-bit words (the idea of Kensler, "Correlated Multi-Jittered
//!   Sampling", Pixar TM 13-01, 2013), followed by a random rotation so that
//!   every element lands on every position with probability exactly `1/n`
//!   (up to the `n/2^64` bias of one 64-bit hash): samplers that assign strata
//!   through it are unbiased whatever the quality of the cycle-walked hash.
//! - [`owen_scramble`] is a nested uniform scramble of the 32 bits of a
//!   base-2 fraction (Owen 1995) computed by a hash, in the manner of Laine &
//!   Karras ("Stratified sampling for stochastic transparency", 2011) with
//!   Burley's hash ("Practical Hash-based Owen Scrambling", JCGT 9(4), 2020):
//!   in bit-reversed order, every step maps output bit `i` to input bit `i`
//!   XOR a function of the lower bits only, so the map is a nested
//!   (tree-structured) bijection and preserves every net property of the
//!   input points exactly. Eight integer operations and one bit reversal
//!   per value.

/// The golden-ratio increment of SplitMix64, used to decorrelate words.
const GOLDEN: u64 = 0x9e37_79b9_7f4a_7c15;

pub use crate::sampling::ONE_MINUS_EPSILON;

/// SplitMix64 finalizer: a bijective 64-bit hash with full avalanche.
#[inline]
pub const fn mix64(mut x: u64) -> u64 {
    x ^= x >> 30;
    x = x.wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x ^= x >> 27;
    x = x.wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^ (x >> 31)
}

/// Hash of a key and one more word. For fixed `word` it is a bijection of
/// `key` (and vice versa), so chains of `hash2` never merge two distinct
/// inputs that differ in a single word.
#[inline]
pub fn hash2(key: u64, word: u64) -> u64 {
    mix64(key ^ word_hash(word))
}

/// The half of [`hash2`] that depends on the word alone:
/// `hash2(key, word) = mix64(key ^ word_hash(word))`. A constant word's
/// hash can be computed once (at compile time for tags and small
/// dimension indices) and reused with [`hash2_prehashed`].
#[inline]
pub const fn word_hash(word: u64) -> u64 {
    mix64(word.wrapping_add(GOLDEN))
}

/// [`hash2`] with the word already hashed by [`word_hash`]: the same value,
/// one `mix64` instead of two.
#[inline]
pub fn hash2_prehashed(key: u64, hashed_word: u64) -> u64 {
    mix64(key ^ hashed_word)
}

/// Key of one pixel under one seed.
#[inline]
pub fn pixel_key(seed: u64, x: u32, y: u32) -> u64 {
    hash2(seed, (u64::from(x) << 32) | u64::from(y))
}

/// The top 24 bits of `bits` as a fraction in `[0, 1 − 2^-24]`: exactly
/// representable in `f32`, never 1.
#[inline]
pub fn unit_f32(bits: u32) -> f32 {
    (bits >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// Every byte bit-reversed, built at compile time.
const REVERSED_BYTES: [u8; 256] = {
    let mut table = [0u8; 256];
    let mut b = 0;
    while b < 256 {
        table[b] = (b as u8).reverse_bits();
        b += 1;
    }
    table
};

/// `unit_f32(bits.reverse_bits())`: the value of a fraction generated
/// bit-reversed. Only the low 24 bits of `bits` reach the value, so its
/// three low bytes are reversed by table lookups (three independent loads
/// instead of `reverse_bits`' dependent chain of a byte swap and three
/// mask-and-shift rounds, 18 instructions on x86-64 with the final shift).
#[inline]
pub fn unit_f32_reversed(bits: u32) -> f32 {
    let byte = |k: u32| u32::from(REVERSED_BYTES[((bits >> (8 * k)) & 0xff) as usize]);
    unit_f32((byte(0) << 24) | (byte(1) << 16) | (byte(2) << 8))
}

/// `(cell + jitter) / cells` in `f32`, clamped below 1: the position of a
/// jittered sample in one of `cells` equal strata. The sum is formed in
/// `f64`; the clamp catches the one rounding that could reach 1.0.
#[inline]
pub fn stratum_f32(cell: u32, jitter_bits: u32, cells: u32) -> f32 {
    let jitter = f64::from(jitter_bits) * (1.0 / 4_294_967_296.0);
    let x = (f64::from(cell) + jitter) / f64::from(cells);
    (x as f32).min(ONE_MINUS_EPSILON)
}

/// Element `i` of a random permutation of `0..n` chosen by `seed`.
///
/// For a fixed `seed`, `i ↦ permutation_element(i, n, seed)` is a bijection
/// of `0..n`; for a random `seed`, each `i` is sent to each position with
/// probability `1/n`. Costs a few hash rounds (cycle-walking takes fewer than
/// two rounds on average since `2^⌈log2 n⌉ < 2n`).
///
/// `i` must be below `n`; `n = 0` or `1` returns 0.
#[inline]
pub fn permutation_element(i: u32, n: u32, seed: u64) -> u32 {
    debug_assert!(i < n || n == 0, "permutation_element: {i} ≥ {n}");
    if n <= 1 {
        return 0;
    }
    let bits = 32 - (n - 1).leading_zeros();
    let mask = if bits == 32 {
        u32::MAX
    } else {
        (1u32 << bits) - 1
    };
    let key = mix64(seed);
    // Cycle-walk a bijection of `bits`-bit words until it lands in 0..n.
    let mut x = i;
    loop {
        x = permute_bits(x, key, mask, bits);
        if x < n {
            break;
        }
    }
    // Random rotation: makes every position equally likely for every `i`.
    let rotation = ((u128::from(hash2(key, n.into())) * u128::from(n)) >> 64) as u32;
    let y = u64::from(x) + u64::from(rotation);
    (if y >= u64::from(n) {
        y - u64::from(n)
    } else {
        y
    }) as u32
}

/// A bijection of the `bits`-bit words selected by `key`: each step (xor with
/// a constant, multiplication by an odd number, `x ^= x >> s`, addition) is a
/// bijection modulo `2^bits`.
#[inline]
fn permute_bits(mut x: u32, key: u64, mask: u32, bits: u32) -> u32 {
    let (k0, k1) = (key as u32, (key >> 32) as u32);
    let shift = bits.div_ceil(2);
    x = (x ^ k0) & mask;
    x = x.wrapping_mul(0xa3c5_9ac3) & mask;
    x ^= x >> shift;
    x = x.wrapping_add(k1) & mask;
    x = x.wrapping_mul(k0 | 1) & mask;
    x ^= x >> shift;
    x = (x ^ (k1 >> 7)) & mask;
    x = x.wrapping_mul(0x2c1b_3c6d | 1) & mask;
    x ^= x >> shift;
    x = x.wrapping_mul(k1 | 1) & mask;
    x ^= x >> shift.div_ceil(2);
    x
}

/// Nested uniform (Owen) scramble of the 32-bit fraction `v`, chosen by
/// `seed`.
///
/// Bit `i` of the result (counting from the most significant) is bit `i` of
/// `v` flipped by a pseudo-random function of `seed` and bits `0..i` of `v`:
/// a random binary tree of flips, Owen's scramble in base 2. Points that share
/// their first `k` bits still share them afterwards, so (t, m, s)-nets stay
/// nets; each scrambled point is uniform on `[0, 1)` for a random seed.
/// `seed` may be any integer (it is hashed here); see
/// [`owen_scramble_reversed`] for the scramble itself.
#[inline]
pub fn owen_scramble(v: u32, seed: u64) -> u32 {
    owen_scramble_reversed(v.reverse_bits(), mix64(seed))
}

/// [`owen_scramble`] of the fraction whose bit-reversal is `reversed`,
/// with an already well-mixed 64-bit `key` (a [`mix64`] output): the form
/// the Sobol' sampler calls, which generates its points bit-reversed and
/// so needs one bit reversal per value instead of two.
///
/// In bit-reversed order the tree's root is bit 0, and a nested scramble is
/// a map where output bit `i` is input bit `i` XOR a function of bits `< i`
/// (Laine & Karras 2011): additions (carries move up), multiplications by
/// an even constant XORed in, and multiplications by an odd number all have
/// that form. The chain is Burley's improved Laine–Karras hash ("Practical
/// Hash-based Owen Scrambling", JCGT 9(4), 2020, §3), keyed by the low
/// half of `key`; a final random digital shift by the high half makes every
/// output bit flip with probability exactly 1/2, so each scrambled point is
/// exactly uniform whatever the hash's quality (the hash only has to
/// decorrelate the nodes of the tree: `owen_scramble_flips_sibling_subtrees_independently`).
#[inline]
pub fn owen_scramble_reversed(reversed: u32, key: u64) -> u32 {
    owen_scramble_in_reversed_order(reversed, key).reverse_bits()
}

/// [`owen_scramble_reversed`] without its final bit reversal: the
/// scrambled fraction, still bit-reversed. The two coordinates of a 2D
/// draw are then reversed together by [`reverse_pair`], one 64-bit
/// reversal (x86-64 has no bit-reversal instruction: a byte swap and
/// three mask-and-shift rounds, whatever the width).
#[inline]
pub fn owen_scramble_in_reversed_order(reversed: u32, key: u64) -> u32 {
    let (seed, shift) = (key as u32, (key >> 32) as u32);
    let mut x = reversed;
    x ^= x.wrapping_mul(0x3d20_adea);
    x = x.wrapping_add(seed);
    x = x.wrapping_mul((seed >> 16) | 1);
    x ^= x.wrapping_mul(0x0552_6c56);
    x ^= x.wrapping_mul(0x53a2_2864);
    x ^ shift
}

/// `(a.reverse_bits(), b.reverse_bits())` by one 64-bit reversal of the
/// word `a:b` (the reversal of a concatenation is the concatenation of the
/// reversals, in swapped order).
#[inline]
pub fn reverse_pair(a: u32, b: u32) -> (u32, u32) {
    let r = ((u64::from(a) << 32) | u64::from(b)).reverse_bits();
    (r as u32, (r >> 32) as u32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn permutation_is_a_bijection_for_every_small_n() {
        for n in 1..=300u32 {
            for seed in 0..8u64 {
                let mut seen = vec![false; n as usize];
                for i in 0..n {
                    let p = permutation_element(i, n, seed * 7919 + u64::from(n));
                    assert!(p < n);
                    assert!(!seen[p as usize], "n = {n}, seed = {seed}: {p} twice");
                    seen[p as usize] = true;
                }
            }
        }
    }

    #[test]
    fn permutation_positions_are_uniform_over_seeds() {
        // Pearson chi-square of the position of element 0 and element n − 1
        // over 30 000 seeds, n = 3 and n = 10 (the small n where a weak hash
        // shows), against a conservative threshold (p ≈ 1e-6).
        for n in [3u32, 10] {
            for i in [0, n - 1] {
                let trials = 30_000u64;
                let mut counts = vec![0u64; n as usize];
                for seed in 0..trials {
                    counts[permutation_element(i, n, seed) as usize] += 1;
                }
                let expected = trials as f64 / f64::from(n);
                let chi2: f64 = counts
                    .iter()
                    .map(|&c| (c as f64 - expected).powi(2) / expected)
                    .sum();
                // Critical chi-square for 9 degrees of freedom at 1e-6: 42.
                assert!(chi2 < 42.0, "n = {n}, i = {i}: chi2 = {chi2}, {counts:?}");
            }
        }
    }

    #[test]
    fn owen_scramble_is_nested() {
        // Two inputs agreeing in their top k bits agree in the top k output
        // bits, and differ in output bit k iff they differ in input bit k.
        let mut state = 0x1234_5678_9abc_def0u64;
        for _ in 0..20_000 {
            state = mix64(state);
            let (a, b) = (state as u32, (state >> 32) as u32);
            let seed = mix64(state ^ 1);
            let (sa, sb) = (owen_scramble(a, seed), owen_scramble(b, seed));
            let k = (a ^ b).leading_zeros();
            if k == 32 {
                assert_eq!(sa, sb);
                continue;
            }
            assert_eq!((sa ^ sb).leading_zeros(), k, "{a:08x} {b:08x}");
        }
    }

    #[test]
    fn owen_scramble_flips_each_level_half_the_time() {
        // For a fixed input, bit i of the output is flipped for about half
        // of the seeds, at every level (a scramble that leaves a level alone
        // would fail here).
        let trials = 20_000u64;
        for v in [0u32, 0x8000_0000, 0x1234_5678] {
            let mut flips = [0u64; 32];
            for seed in 0..trials {
                let d = owen_scramble(v, seed) ^ v;
                for (bit, f) in flips.iter_mut().enumerate() {
                    *f += u64::from((d >> bit) & 1);
                }
            }
            for (bit, &f) in flips.iter().enumerate() {
                let p = f as f64 / trials as f64;
                assert!((p - 0.5).abs() < 0.02, "v = {v:08x}, bit {bit}: {p}");
            }
        }
    }

    #[test]
    fn owen_scramble_flips_sibling_subtrees_independently() {
        // Inputs that first differ at level k sit in sibling subtrees: their
        // flips at every deeper level must agree for half of the seeds (a
        // weak hash correlates siblings; this test rejected the first design
        // of this function at 0.06 from 1/2).
        let trials = 40_000u64;
        for k in 0..8u32 {
            for base in [0u32, 0x5555_5555, 0xffff_ffff] {
                let (v, w) = (base, base ^ (1u32 << (31 - k)));
                let mut agree = [0u64; 32];
                for seed in 0..trials {
                    let same = !((owen_scramble(v, seed) ^ v) ^ (owen_scramble(w, seed) ^ w));
                    for (bit, a) in agree.iter_mut().enumerate() {
                        *a += u64::from((same >> bit) & 1);
                    }
                }
                for level in k + 1..24 {
                    let p = agree[(31 - level) as usize] as f64 / trials as f64;
                    assert!((p - 0.5).abs() < 0.015, "k = {k}, level {level}: {p}");
                }
            }
        }
    }

    #[test]
    fn pairs_reverse_as_two_words() {
        let mut state = 0x0bad_cafe_u64;
        let words = [0u32, 1, 0x8000_0000, 0x7fff_ffff, u32::MAX, 0x1234_5678];
        let pairs = words
            .iter()
            .flat_map(|&a| words.iter().map(move |&b| (a, b)));
        let random = (0..20_000).map(|_| {
            state = mix64(state);
            (state as u32, (state >> 32) as u32)
        });
        for (a, b) in pairs.chain(random.collect::<Vec<_>>()) {
            assert_eq!(reverse_pair(a, b), (a.reverse_bits(), b.reverse_bits()));
            let key = mix64(u64::from(a) << 32 | u64::from(b));
            assert_eq!(
                owen_scramble_in_reversed_order(a, key).reverse_bits(),
                owen_scramble_reversed(a, key)
            );
        }
    }

    #[test]
    fn reversed_values_are_the_values_of_the_reversals() {
        // Every low 24 bits (all that reaches the value), under several
        // high bytes.
        for high in [0u32, 0x01, 0x80, 0xa5, 0xff] {
            for low in 0..1u32 << 24 {
                let bits = (high << 24) | low;
                assert_eq!(
                    unit_f32_reversed(bits).to_bits(),
                    unit_f32(bits.reverse_bits()).to_bits(),
                    "{bits:08x}"
                );
            }
        }
    }

    #[test]
    fn unit_values_stay_below_one() {
        assert_eq!(unit_f32(u32::MAX), ONE_MINUS_EPSILON);
        assert_eq!(unit_f32(0), 0.0);
        assert!(stratum_f32(15, u32::MAX, 16) < 1.0);
        assert_eq!(ONE_MINUS_EPSILON.to_bits(), 0x3f7f_ffff);
    }
}
