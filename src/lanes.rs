//! Fixed-width lanes for structure-of-arrays kernels: [`F8`] (eight
//! `f32`), [`D8`] (eight `f64`), [`M8`] (eight lane masks) and [`V8`]
//! (eight 3-vectors, one [`F8`] per axis).
//!
//! Every operation is a loop over the eight lanes doing, lane by lane,
//! exactly the IEEE operation the scalar code does (`+ − × ÷ √`, compares,
//! `abs`, `copysign`, bit steps), so a kernel written with these types
//! gives each lane the bits the scalar code gives — Rust never contracts
//! a multiply and an add into a fused one. The loops have no branches and
//! a constant trip count, so LLVM turns each into SIMD instructions (two
//! SSE2 operations per `F8` on the crate's baseline x86-64): one
//! instruction stream serves eight samples. Selects replace branches
//! ([`F8::select`]); a kernel computes both sides and keeps one per lane.
//!
//! Nothing here is `unsafe` and nothing depends on the CPU: the results
//! are the same wherever the crate runs.

use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

use glam::Vec3;

/// Lanes per kernel step.
pub const LANES: usize = 8;

/// The bits of +∞ (as a sign-cleared integer, the smallest NaN's minus 1).
const INFINITY_BITS: i32 = 0x7f80_0000;

/// The bits of `f32::MIN_POSITIVE`, the smallest normal float.
const MIN_POSITIVE_BITS: i32 = 0x0080_0000;

/// Eight `f32` lanes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct F8(pub [f32; LANES]);

/// Eight `f64` lanes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct D8(pub [f64; LANES]);

/// Eight lane masks: all ones (true) or zero (false) per lane, as SIMD
/// compares produce them, so a select is three bit operations.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct M8(pub [u32; LANES]);

/// Eight 3-vectors, one [`F8`] per axis.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct V8 {
    /// x of every lane.
    pub x: F8,
    /// y of every lane.
    pub y: F8,
    /// z of every lane.
    pub z: F8,
}

/// `[f(0), …, f(7)]`.
#[inline(always)]
fn lanes<T: Copy + Default>(f: impl Fn(usize) -> T) -> [T; LANES] {
    let mut r = [T::default(); LANES];
    for (i, x) in r.iter_mut().enumerate() {
        *x = f(i);
    }
    r
}

impl F8 {
    /// Every lane `x`.
    #[inline(always)]
    pub fn splat(x: f32) -> F8 {
        F8([x; LANES])
    }

    /// `√x` per lane (IEEE, correctly rounded).
    #[inline(always)]
    pub fn sqrt(self) -> F8 {
        F8(lanes(|i| self.0[i].sqrt()))
    }

    /// `|x|` per lane.
    #[inline(always)]
    pub fn abs(self) -> F8 {
        F8(lanes(|i| self.0[i].abs()))
    }

    /// `self.copysign(sign)` per lane.
    #[inline(always)]
    pub fn copysign(self, sign: F8) -> F8 {
        F8(lanes(|i| self.0[i].copysign(sign.0[i])))
    }

    /// The lanes' bit patterns.
    #[inline(always)]
    pub fn to_bits(self) -> [u32; LANES] {
        lanes(|i| self.0[i].to_bits())
    }

    /// Lanes from bit patterns.
    #[inline(always)]
    pub fn from_bits(bits: [u32; LANES]) -> F8 {
        F8(lanes(|i| f32::from_bits(bits[i])))
    }

    /// `a` where `m` is set, `b` elsewhere (bit for bit).
    #[inline(always)]
    pub fn select(m: M8, a: F8, b: F8) -> F8 {
        let (a, b) = (a.to_bits(), b.to_bits());
        F8::from_bits(lanes(|i| (a[i] & m.0[i]) | (b[i] & !m.0[i])))
    }

    /// The lanes as `f64` (exact).
    #[inline(always)]
    pub fn to_f64(self) -> D8 {
        D8(lanes(|i| f64::from(self.0[i])))
    }

    /// `self < o` per lane.
    #[inline(always)]
    pub fn lt(self, o: F8) -> M8 {
        M8::from_fn(|i| self.0[i] < o.0[i])
    }

    /// `self > o` per lane.
    #[inline(always)]
    pub fn gt(self, o: F8) -> M8 {
        M8::from_fn(|i| self.0[i] > o.0[i])
    }

    /// `self ≥ o` per lane.
    #[inline(always)]
    pub fn ge(self, o: F8) -> M8 {
        M8::from_fn(|i| self.0[i] >= o.0[i])
    }

    /// `self == o` per lane (IEEE: false for NaN, true for ±0).
    #[inline(always)]
    pub fn eq(self, o: F8) -> M8 {
        M8::from_fn(|i| self.0[i] == o.0[i])
    }

    /// The lanes' bits as signed integers with the sign bit cleared
    /// (`|x|`'s bits), on which IEEE classes are integer ranges.
    ///
    /// The class tests below compare these integers rather than floats:
    /// LLVM turns float range tests such as `0 < x < ∞` into a per-lane
    /// class test on scalar registers, where integer compares stay SIMD.
    #[inline(always)]
    fn abs_bits(self) -> [i32; LANES] {
        let b = self.to_bits();
        lanes(|i| (b[i] & 0x7fff_ffff) as i32)
    }

    /// Whether each lane is NaN.
    #[inline(always)]
    pub fn is_nan(self) -> M8 {
        let a = self.abs_bits();
        M8::from_fn(|i| a[i] > INFINITY_BITS)
    }

    /// Whether each lane is finite.
    #[inline(always)]
    pub fn is_finite(self) -> M8 {
        let a = self.abs_bits();
        M8::from_fn(|i| a[i] < INFINITY_BITS)
    }

    /// Whether each lane is a normal float ([`f32::is_normal`]).
    #[inline(always)]
    pub fn is_normal(self) -> M8 {
        let a = self.abs_bits();
        M8::from_fn(|i| (a[i] >= MIN_POSITIVE_BITS) & (a[i] < INFINITY_BITS))
    }

    /// Whether each lane is in (0, ∞): positive, finite, not zero.
    #[inline(always)]
    pub fn is_positive_finite(self) -> M8 {
        let b = self.to_bits();
        M8::from_fn(|i| ((b[i] as i32) > 0) & ((b[i] as i32) < INFINITY_BITS))
    }

    /// Whether each lane is +∞ or NaN (what `next_float_up` keeps).
    #[inline(always)]
    fn is_pos_inf_or_nan(self) -> M8 {
        let (b, a) = (self.to_bits(), self.abs_bits());
        M8::from_fn(|i| (b[i] == INFINITY_BITS as u32) | (a[i] > INFINITY_BITS))
    }

    /// Whether each lane is −∞ or NaN (what `next_float_down` keeps).
    #[inline(always)]
    fn is_neg_inf_or_nan(self) -> M8 {
        let (b, a) = (self.to_bits(), self.abs_bits());
        M8::from_fn(|i| (b[i] == f32::NEG_INFINITY.to_bits()) | (a[i] > INFINITY_BITS))
    }

    /// The lanes' bits plus `step` (wrapping): one float step per lane
    /// for `step` = ±1 on a finite non-zero-crossing value.
    #[inline(always)]
    fn bits_plus(self, step: [u32; LANES]) -> F8 {
        let b = self.to_bits();
        F8::from_bits(lanes(|i| b[i].wrapping_add(step[i])))
    }

    /// [`crate::geometry::float::next_float_up`] per lane: itself for +∞
    /// and NaN; −0 steps from +0.
    #[inline(always)]
    pub fn next_up(self) -> F8 {
        let zero = F8::splat(0.0);
        let keep = self.is_pos_inf_or_nan();
        let z = F8::select(self.eq(zero), zero, self);
        let up = z.ge(zero);
        let step = lanes(|i| if up.0[i] != 0 { 1 } else { u32::MAX });
        F8::select(keep, self, z.bits_plus(step))
    }

    /// [`crate::geometry::float::next_float_down`] per lane: itself for
    /// −∞ and NaN; +0 steps from −0.
    #[inline(always)]
    pub fn next_down(self) -> F8 {
        let zero = F8::splat(0.0);
        let keep = self.is_neg_inf_or_nan();
        let z = F8::select(self.eq(zero), F8::splat(-0.0), self);
        let down = z.gt(zero);
        let step = lanes(|i| if down.0[i] != 0 { u32::MAX } else { 1 });
        F8::select(keep, self, z.bits_plus(step))
    }
}

impl D8 {
    /// Every lane `x`.
    #[inline(always)]
    pub fn splat(x: f64) -> D8 {
        D8([x; LANES])
    }

    /// The lanes rounded to `f32`.
    #[inline(always)]
    pub fn to_f32(self) -> F8 {
        F8(lanes(|i| self.0[i] as f32))
    }

    /// The lanes rounded toward zero to integers ([`f64::trunc`]).
    #[inline(always)]
    pub fn trunc(self) -> D8 {
        D8(lanes(|i| self.0[i].trunc()))
    }

    /// The lanes' bit patterns.
    #[inline(always)]
    pub fn to_bits(self) -> [u64; LANES] {
        lanes(|i| self.0[i].to_bits())
    }

    /// `a` where `m` is set, `b` elsewhere (bit for bit).
    #[inline(always)]
    pub fn select(m: M8, a: D8, b: D8) -> D8 {
        let (a, b) = (a.to_bits(), b.to_bits());
        // Each 32-bit mask sign-extended to 64 bits.
        let m: [u64; LANES] = lanes(|i| m.0[i] as i32 as i64 as u64);
        D8(lanes(|i| f64::from_bits((a[i] & m[i]) | (b[i] & !m[i]))))
    }

    /// `self < o` per lane.
    #[inline(always)]
    pub fn lt(self, o: D8) -> M8 {
        M8::from_fn(|i| self.0[i] < o.0[i])
    }

    /// `self > o` per lane.
    #[inline(always)]
    pub fn gt(self, o: D8) -> M8 {
        M8::from_fn(|i| self.0[i] > o.0[i])
    }
}

impl M8 {
    /// The mask of `f(i)` per lane.
    #[inline(always)]
    pub fn from_fn(f: impl Fn(usize) -> bool) -> M8 {
        M8(lanes(|i| if f(i) { u32::MAX } else { 0 }))
    }

    /// Whether lane `i` is set.
    #[inline(always)]
    pub fn get(self, i: usize) -> bool {
        self.0[i] != 0
    }

    /// Sets lane `i` to `on`.
    #[inline(always)]
    pub fn set(&mut self, i: usize, on: bool) {
        self.0[i] = if on { u32::MAX } else { 0 };
    }

    /// Whether any lane is set.
    #[inline(always)]
    pub fn any(self) -> bool {
        self.0.iter().fold(0, |a, &m| a | m) != 0
    }

    /// `self ≠ o` per lane (exclusive or).
    #[inline(always)]
    pub fn ne(self, o: M8) -> M8 {
        M8(lanes(|i| self.0[i] ^ o.0[i]))
    }
}

impl V8 {
    /// From the three axes.
    #[inline(always)]
    pub fn new(x: F8, y: F8, z: F8) -> V8 {
        V8 { x, y, z }
    }

    /// Lane `i` as a [`Vec3`].
    #[inline(always)]
    pub fn get(&self, i: usize) -> Vec3 {
        Vec3::new(self.x.0[i], self.y.0[i], self.z.0[i])
    }

    /// Sets lane `i` to `v`.
    #[inline(always)]
    pub fn set(&mut self, i: usize, v: Vec3) {
        self.x.0[i] = v.x;
        self.y.0[i] = v.y;
        self.z.0[i] = v.z;
    }

    /// `(x·x' + y·y') + z·z'` per lane, glam's [`Vec3::dot`] order.
    #[inline(always)]
    pub fn dot(self, o: V8) -> F8 {
        self.x * o.x + self.y * o.y + self.z * o.z
    }

    /// Every axis times `s`.
    #[inline(always)]
    pub fn scale(self, s: F8) -> V8 {
        V8::new(self.x * s, self.y * s, self.z * s)
    }

    /// `|v|` per axis.
    #[inline(always)]
    pub fn abs(self) -> V8 {
        V8::new(self.x.abs(), self.y.abs(), self.z.abs())
    }

    /// `a` where `m` is set, `b` elsewhere.
    #[inline(always)]
    pub fn select(m: M8, a: V8, b: V8) -> V8 {
        V8::new(
            F8::select(m, a.x, b.x),
            F8::select(m, a.y, b.y),
            F8::select(m, a.z, b.z),
        )
    }
}

macro_rules! lane_ops {
    ($t:ident, $op:ident, $f:ident, $sym:tt) => {
        impl $op for $t {
            type Output = $t;
            #[inline(always)]
            fn $f(self, o: $t) -> $t {
                $t(lanes(|i| self.0[i] $sym o.0[i]))
            }
        }
    };
}

lane_ops!(F8, Add, add, +);
lane_ops!(F8, Sub, sub, -);
lane_ops!(F8, Mul, mul, *);
lane_ops!(F8, Div, div, /);
lane_ops!(D8, Add, add, +);
lane_ops!(D8, Sub, sub, -);
lane_ops!(D8, Mul, mul, *);
lane_ops!(D8, Div, div, /);
lane_ops!(M8, BitAnd, bitand, &);
lane_ops!(M8, BitOr, bitor, |);

impl From<f32> for F8 {
    /// Every lane `x` (for code generic over `f32` and `F8`).
    #[inline(always)]
    fn from(x: f32) -> F8 {
        F8::splat(x)
    }
}

impl Neg for F8 {
    type Output = F8;
    #[inline(always)]
    fn neg(self) -> F8 {
        F8(lanes(|i| -self.0[i]))
    }
}

impl Not for M8 {
    type Output = M8;
    #[inline(always)]
    fn not(self) -> M8 {
        M8(lanes(|i| !self.0[i]))
    }
}

impl Add for V8 {
    type Output = V8;
    #[inline(always)]
    fn add(self, o: V8) -> V8 {
        V8::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }
}

impl Sub for V8 {
    type Output = V8;
    #[inline(always)]
    fn sub(self, o: V8) -> V8 {
        V8::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }
}

impl Neg for V8 {
    type Output = V8;
    #[inline(always)]
    fn neg(self) -> V8 {
        V8::new(-self.x, -self.y, -self.z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::float::{next_float_down, next_float_up};

    /// Values at the edges of every operation: zeros of both signs,
    /// subnormals, the largest finite, infinities, NaN.
    const EDGES: [f32; 16] = [
        0.0,
        -0.0,
        1.0,
        -1.0,
        f32::MIN_POSITIVE,
        -f32::MIN_POSITIVE,
        1e-45,
        -1e-45,
        f32::MAX,
        f32::MIN,
        f32::INFINITY,
        f32::NEG_INFINITY,
        f32::NAN,
        0.1,
        -3.5e7,
        1.0 - f32::EPSILON / 2.0,
    ];

    /// Every rotation of [`EDGES`] over the lanes: pairs of these put
    /// every pair of edge values side by side in some lane.
    fn chunks() -> impl Iterator<Item = F8> {
        (0..EDGES.len()).map(|k| F8(lanes(|i| EDGES[(i + k) % EDGES.len()])))
    }

    fn same(a: f32, b: f32) -> bool {
        a.to_bits() == b.to_bits()
    }

    #[test]
    fn float_steps_match_the_scalar_ones_bit_for_bit() {
        for x in chunks() {
            let (up, down) = (x.next_up(), x.next_down());
            for i in 0..LANES {
                assert!(same(up.0[i], next_float_up(x.0[i])), "up {:e}", x.0[i]);
                assert!(
                    same(down.0[i], next_float_down(x.0[i])),
                    "down {:e}",
                    x.0[i]
                );
            }
        }
    }

    #[test]
    fn class_tests_match_the_scalar_ones() {
        for x in chunks() {
            let (nan, finite, normal, pos) = (
                x.is_nan(),
                x.is_finite(),
                x.is_normal(),
                x.is_positive_finite(),
            );
            for i in 0..LANES {
                let v = x.0[i];
                assert_eq!(nan.get(i), v.is_nan(), "{v:e}");
                assert_eq!(finite.get(i), v.is_finite(), "{v:e}");
                assert_eq!(normal.get(i), v.is_normal(), "{v:e}");
                assert_eq!(pos.get(i), v > 0.0 && v < f32::INFINITY, "{v:e}");
            }
        }
        // A NaN with the sign bit set is NaN too (the tests read |x|).
        assert!(F8::splat(-f32::NAN).is_nan().get(0));
    }

    #[test]
    fn arithmetic_and_selects_are_the_scalar_operations() {
        for a in chunks() {
            for b in chunks() {
                let m = a.lt(b);
                let s = F8::select(m, a, b);
                let (sum, quot, root) = (a + b, a / b, a.sqrt());
                for i in 0..LANES {
                    let (x, y) = (a.0[i], b.0[i]);
                    assert_eq!(m.get(i), x < y);
                    assert!(same(s.0[i], if x < y { x } else { y }));
                    assert!(same(sum.0[i], x + y));
                    assert!(same(quot.0[i], x / y));
                    assert!(same(root.0[i], x.sqrt()));
                    assert!(same(a.copysign(b).0[i], x.copysign(y)));
                }
            }
        }
    }
}
