//! The vertex kernels compiled with AVX2 enabled (x86-64; elsewhere, and
//! on CPUs without it, only the baseline instantiation runs).
//!
//! [`super::finish_light`], [`super::finish_scatter`] and
//! [`super::prepare_receiver`] are plain safe Rust over eight-lane arrays
//! ([`crate::lanes`]); built for the crate's SSE2 baseline each
//! eight-lane operation is two 128-bit instructions,
//! built inside a `#[target_feature(enable = "avx2")]` function it is one
//! 256-bit instruction. Both perform the same IEEE operations lane by
//! lane (no fused multiply-add is enabled), so they give the same bits on
//! every CPU; the unit test below compares them. Calling a
//! `#[target_feature]` function is `unsafe`: the caller must guarantee the
//! CPU has the features. The guarantee is the [`Avx2`] token, which only
//! [`Avx2::detect`] makes, after `is_x86_feature_detected!` confirmed it
//! at run time — the same pattern as `accel/bvh/simd.rs`, and like it
//! justified by a measurement (`docs/benchmarks.md`, "Lambert vertices
//! eight lanes at a time": 3.5% fewer instructions a sample than the
//! four-lane SSE2 kernels before it, and 1.017× their speed; the receiver
//! pass's instance: 7,441 → 7,255 instructions a sample against its
//! baseline one, 1.01× in 8 pairs).

#![allow(unsafe_code)]
#![deny(clippy::undocumented_unsafe_blocks)]

use super::{Chunk, LaneExtra, LightDone, ScatterDone};
use crate::integrator::estimate::MisWeights;
use crate::light::LightSet;

/// Proof that this CPU has AVX2. Only [`Avx2::detect`] makes one.
#[derive(Clone, Copy, Debug)]
pub(super) struct Avx2(());

impl Avx2 {
    /// The token, if the CPU has AVX2 (never off x86-64).
    #[inline]
    pub(super) fn detect() -> Option<Avx2> {
        #[cfg(target_arch = "x86_64")]
        if is_x86_feature_detected!("avx2") {
            return Some(Avx2(()));
        }
        None
    }

    /// [`super::finish_light`], built for AVX2.
    #[inline]
    pub(super) fn finish_light(
        self,
        c: &Chunk,
        extra: &[LaneExtra],
        mis: &MisWeights,
    ) -> LightDone {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `self` exists only if the CPU has AVX2 (`Avx2::detect`),
        // the one feature the function is compiled with; its arguments are
        // ordinary references.
        return unsafe { finish_light_avx2(c, extra, mis) };
        #[cfg(not(target_arch = "x86_64"))]
        super::finish_light(c, extra, mis)
    }

    /// [`super::finish_scatter`], built for AVX2.
    #[inline]
    pub(super) fn finish_scatter(self, c: &Chunk, extra: &[LaneExtra]) -> ScatterDone {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as in `finish_light`.
        return unsafe { finish_scatter_avx2(c, extra) };
        #[cfg(not(target_arch = "x86_64"))]
        super::finish_scatter(c, extra)
    }

    /// [`super::draw::draw_triangles`], built for AVX2.
    #[inline]
    pub(super) fn draw_triangles(
        self,
        chunks: &mut [Chunk],
        extra: &mut [LaneExtra],
        lights: &LightSet,
    ) {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as in `finish_light`.
        return unsafe { draw_triangles_avx2(chunks, extra, lights) };
        #[cfg(not(target_arch = "x86_64"))]
        super::draw::draw_triangles(chunks, extra, lights)
    }

    /// [`super::prepare_receiver`], built for AVX2.
    #[inline]
    pub(super) fn prepare_receiver(self, c: &mut Chunk) {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as in `finish_light`.
        return unsafe { prepare_receiver_avx2(c) };
        #[cfg(not(target_arch = "x86_64"))]
        super::prepare_receiver(c)
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn finish_light_avx2(c: &Chunk, extra: &[LaneExtra], mis: &MisWeights) -> LightDone {
    super::finish_light(c, extra, mis)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn finish_scatter_avx2(c: &Chunk, extra: &[LaneExtra]) -> ScatterDone {
    super::finish_scatter(c, extra)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn draw_triangles_avx2(chunks: &mut [Chunk], extra: &mut [LaneExtra], lights: &LightSet) {
    super::draw::draw_triangles(chunks, extra, lights);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn prepare_receiver_avx2(c: &mut Chunk) {
    super::prepare_receiver(c);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lanes::{F8, LANES, M8, V8};
    use crate::render::Strategy;

    /// A deterministic stream of values: mostly in [−2, 2), some at the
    /// edges every kernel branch must treat as the scalar code does.
    struct Values(u64);

    impl Values {
        fn next(&mut self) -> f32 {
            self.0 = self
                .0
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            let r = (self.0 >> 40) as u32;
            const EDGES: [f32; 8] = [0.0, -0.0, 1e-40, 1e30, f32::INFINITY, f32::NAN, 0.5, 1.0];
            if r % 16 == 0 {
                EDGES[(r / 16) as usize % EDGES.len()]
            } else {
                (r & 0xffff) as f32 / 16384.0 - 2.0
            }
        }

        fn unit(&mut self) -> f32 {
            self.next().abs().fract()
        }

        fn f8(&mut self) -> F8 {
            F8(std::array::from_fn(|_| self.next()))
        }

        fn u8(&mut self) -> F8 {
            F8(std::array::from_fn(|_| self.unit()))
        }

        fn v8(&mut self) -> V8 {
            V8::new(self.f8(), self.f8(), self.f8())
        }

        fn m8(&mut self) -> M8 {
            let x = self.f8();
            M8::from_fn(|i| x.0[i] > 0.0)
        }
    }

    fn chunk(v: &mut Values) -> Chunk {
        Chunk {
            queued: M8::from_fn(|_| true),
            flat: v.m8(),
            scatters: v.m8(),
            ctx_n: v.v8(),
            d: v.v8(),
            one_sided: v.m8(),
            p: v.v8(),
            p_error: V8::new(v.f8().abs(), v.f8().abs(), v.f8().abs()),
            hit_ng: v.v8(),
            origin: v.v8(),
            origin_below: v.m8(),
            f: v.v8().abs(),
            s: v.v8(),
            t: v.v8(),
            n: v.v8(),
            ng: v.v8(),
            go: v.f8(),
            wo_z: v.f8(),
            su0: v.u8(),
            su1: v.u8(),
            lit: v.m8(),
            pending: M8::default(),
            pick: F8::default(),
            v0: v.v8(),
            v1: v.v8(),
            v2: v.v8(),
            light_n: v.v8(),
            u0: v.u8(),
            u1: v.u8(),
            inv_area: v.f8().abs(),
            two_sided: v.m8(),
            radiance: v.v8().abs(),
            pmf: v.u8(),
        }
    }

    /// A value's bits, every NaN as one: a NaN's sign and payload differ
    /// with the instructions chosen (and the film rejects any NaN).
    fn bits(x: f32) -> u32 {
        if x.is_nan() { u32::MAX } else { x.to_bits() }
    }

    /// Every output of both kernels as bits ([`bits`]): the masks, and the
    /// values in the lanes the masks keep (the others are never read).
    fn outputs(light: &LightDone, scatter: &ScatterDone) -> Vec<u32> {
        let mut out = vec![];
        for i in 0..LANES {
            out.extend([light.ok.0[i], scatter.ok.0[i]]);
            if light.ok.get(i) {
                for v in [light.contribution, light.o, light.d] {
                    out.extend(v.get(i).to_array().map(bits));
                }
            }
            if scatter.ok.get(i) {
                for v in [scatter.o, scatter.wi, scatter.weight] {
                    out.extend(v.get(i).to_array().map(bits));
                }
                out.push(bits(scatter.pdf.0[i]));
            }
        }
        out
    }

    #[test]
    fn avx2_and_baseline_kernels_give_the_same_bits() {
        // Off x86-64, or on a CPU without AVX2, only the baseline exists.
        let Some(avx2) = Avx2::detect() else {
            return;
        };
        let extra: Vec<LaneExtra> = (0..LANES as u32)
            .map(|lane| LaneExtra {
                lane,
                area: 0.25 + f64::from(lane),
            })
            .collect();
        let mut v = Values(7);
        let (mut lit, mut scattered, mut lanes) = (0, 0, 0);
        for strategy in [Strategy::Power, Strategy::Balance, Strategy::Light] {
            let mis = MisWeights {
                strategy,
                n_light: 1,
                n_bsdf: 1,
            };
            for _ in 0..2000 {
                let c = chunk(&mut v);
                let (light, scatter) = (
                    super::super::finish_light_baseline(&c, &extra, &mis),
                    super::super::finish_scatter_baseline(&c, &extra),
                );
                let base = outputs(&light, &scatter);
                let wide = outputs(
                    &avx2.finish_light(&c, &extra, &mis),
                    &avx2.finish_scatter(&c, &extra),
                );
                assert_eq!(base, wide, "{strategy:?}: {c:?}");
                lit += (0..LANES).filter(|&i| light.ok.get(i)).count();
                scattered += (0..LANES).filter(|&i| scatter.ok.get(i)).count();
                lanes += LANES;
                // Negative control: a lane drawn otherwise gives other
                // bits, so the comparison sees a one-lane difference.
                if scatter.ok.get(0) {
                    let mut moved = c;
                    moved.su0.0[0] = 1.0 - c.su0.0[0] * 0.5;
                    let other = outputs(&light, &avx2.finish_scatter(&moved, &extra));
                    assert_ne!(base, other, "{c:?}");
                }
            }
        }
        // Thousands of the compared lanes carry light or continue (random
        // geometry rejects most light samples: ~5% pass every side test).
        assert!(
            lit * 50 > lanes && scattered * 4 > lanes,
            "{lit} {scattered} of {lanes}"
        );
    }

    /// The receiver pass's outputs as bits ([`bits`]): the masks, and the
    /// values in the lanes that scatter (a path reads nothing else of a
    /// flat vertex).
    fn receiver_outputs(c: &Chunk) -> Vec<u32> {
        let mut out = vec![];
        for i in 0..LANES {
            out.extend([c.flat.0[i], c.scatters.0[i]]);
            if c.scatters.get(i) {
                out.push(c.origin_below.0[i]);
                for v in [c.origin, c.ctx_n, c.s, c.t, c.n, c.ng] {
                    out.extend(v.get(i).to_array().map(bits));
                }
                out.extend([bits(c.go.0[i]), bits(c.wo_z.0[i])]);
            }
        }
        out
    }

    #[test]
    fn avx2_and_baseline_receiver_passes_give_the_same_bits() {
        let Some(avx2) = Avx2::detect() else {
            return;
        };
        let mut v = Values(11);
        let mut scattering = 0;
        for _ in 0..4000 {
            let c = chunk(&mut v);
            let (mut base, mut wide) = (c, c);
            super::super::prepare_receiver_baseline(&mut base);
            avx2.prepare_receiver(&mut wide);
            let expected = receiver_outputs(&base);
            assert_eq!(expected, receiver_outputs(&wide), "{c:?}");
            scattering += (0..LANES).filter(|&i| base.scatters.get(i)).count();
            // Negative control: the reversed ray in lane 0 sees the other
            // side (ωo·ng, non-zero there, changes sign).
            if base.scatters.get(0) {
                let mut moved = c;
                moved.d.set(0, -c.d.get(0));
                avx2.prepare_receiver(&mut moved);
                assert_ne!(expected, receiver_outputs(&moved), "{c:?}");
            }
        }
        assert!(scattering * 8 > 4000 * LANES, "{scattering}");
    }
}
