//! The light picks of the flat Lambert vertices
//! ([`super::VertexLanes::draw_triangles`]), eight lanes at a time.
//!
//! `route` picks a vertex's light (`LightSet::sample`) and then the
//! light's triangle (`AreaLight::lane_draw`: an alias pick, whose f64
//! division and clamp form a dependent chain), and
//! [`super::Chunk::set_light`] copies the result into the vertex's lane,
//! field by field. Here the lanes of a chunk that wait for their picks
//! ([`super::VertexLanes::queue_flat`] left their draws there) get them
//! together: the light picks of the eight lanes
//! ([`crate::light::LightSelector::pick_lanes`]), then the triangle picks
//! of those that chose the same light as the first of them
//! ([`crate::light::AreaLight::lane_draws`]), each step for the eight
//! lanes in a few SIMD instructions with the scalar code's IEEE
//! operations (so the same index, probability and remapped value, bit for
//! bit). Their light's values are written as whole lanes, and its
//! triangles' vertices too, one select per field and triangle chosen in
//! the chunk (a quad light: at most two). Lanes that chose another light
//! (scenes with several) are drawn one at a time, as `route` draws them.

use glam::{Vec2, Vec3};

use super::{Chunk, LaneExtra};
use crate::lanes::{F8, LANES, M8, V8};
use crate::light::{AreaLaneDraw, AreaLight, Light, LightSet};

/// How many of a chunk's triangles are written with selects of whole
/// lanes (one per field each) before the rest is written lane by lane:
/// two covers a quad light, the usual case.
const SELECTED_TRIANGLES: usize = 2;

/// The picks of every chunk's pending lanes (`extra` has one entry per
/// slot of `chunks`, the last chunk's possibly fewer than [`LANES`]).
/// Inlined into its two instantiations (the baseline's and
/// [`super::Avx2`]'s).
#[inline(always)]
pub(super) fn draw_triangles(chunks: &mut [Chunk], extra: &mut [LaneExtra], lights: &LightSet) {
    for (c, extra) in chunks.iter_mut().zip(extra.chunks_mut(LANES)) {
        let pending = c.pending;
        if pending.any() {
            c.pending = M8::default();
            draw_chunk(c, extra, pending, lights);
        }
    }
}

/// The picks of the `pending` lanes of `c` (their draws in `pick`, `u0`
/// and `u1`): each gets the light sample [`Chunk::set_light`] would give
/// it from `route`'s picks, or none (`lit` stays clear) where `route`
/// gives nothing. The other lanes keep their values.
#[inline(always)]
fn draw_chunk(c: &mut Chunk, extra: &mut [LaneExtra], pending: M8, lights: &LightSet) {
    let Some(picks) = lights.selector().pick_lanes(c.pick) else {
        return;
    };
    let chosen = picks.index[first_lane(pending)];
    let same = pending & M8::from_fn(|i| picks.index[i] == chosen);
    let area = area_light(lights, chosen);
    match area.lane_draws(c.u0) {
        AreaLaneDraw::Ready(d) => {
            let l = d.radiance;
            c.lit = c.lit | same;
            c.u0 = F8::select(same, d.u0, c.u0);
            c.pmf = F8::select(same, picks.pmf, c.pmf);
            c.inv_area = F8::select(same, F8::splat(d.inv_area), c.inv_area);
            c.two_sided = (same & M8::from_fn(|_| d.two_sided)) | (!same & c.two_sided);
            c.radiance = V8::select(same, splat(Vec3::new(l.r, l.g, l.b)), c.radiance);
            // The triangles: the lanes of the first few chosen with one
            // select per field and triangle, the rest lane by lane.
            let mut left = same;
            for _ in 0..SELECTED_TRIANGLES {
                if !left.any() {
                    break;
                }
                let k = d.triangle[first_lane(left)];
                let on = left & M8::from_fn(|i| d.triangle[i] == k);
                let (v, n) = area.triangle(k as usize);
                c.v0 = V8::select(on, splat(v[0]), c.v0);
                c.v1 = V8::select(on, splat(v[1]), c.v1);
                c.v2 = V8::select(on, splat(v[2]), c.v2);
                c.light_n = V8::select(on, splat(n), c.light_n);
                left = left & !on;
            }
            let mut lanes = lane_bits(left);
            while lanes != 0 {
                let i = lanes.trailing_zeros() as usize;
                lanes &= lanes - 1;
                let (v, n) = area.triangle(d.triangle[i] as usize);
                c.v0.set(i, v[0]);
                c.v1.set(i, v[1]);
                c.v2.set(i, v[2]);
                c.light_n.set(i, n);
            }
            for (i, e) in extra.iter_mut().enumerate() {
                if same.get(i) {
                    e.area = d.area;
                }
            }
        }
        AreaLaneDraw::Nothing => {}
        AreaLaneDraw::Scalar => {
            unreachable!("flat vertices are enabled only with area lights sampled by area")
        }
    }
    let others = pending & !same;
    if !others.any() {
        return;
    }
    let mut lanes = lane_bits(others);
    while lanes != 0 {
        let i = lanes.trailing_zeros() as usize;
        lanes &= lanes - 1;
        let u = Vec2::new(c.u0.0[i], c.u1.0[i]);
        match area_light(lights, picks.index[i]).lane_draw(u) {
            AreaLaneDraw::Ready(draw) => {
                c.set_light(i, picks.pmf.0[i], &draw);
                if let Some(e) = extra.get_mut(i) {
                    e.area = draw.area;
                }
            }
            AreaLaneDraw::Nothing => {}
            AreaLaneDraw::Scalar => {
                unreachable!("flat vertices are enabled only with area lights sampled by area")
            }
        }
    }
}

/// `v` in every lane.
#[inline(always)]
fn splat(v: Vec3) -> V8 {
    V8::new(F8::splat(v.x), F8::splat(v.y), F8::splat(v.z))
}

/// The lanes set in `m`, bit i for lane i.
#[inline(always)]
fn lane_bits(m: M8) -> u32 {
    (0..LANES).fold(0, |b, i| b | (m.0[i] & 1) << i)
}

/// The first lane set in `m` (0 if none).
#[inline(always)]
fn first_lane(m: M8) -> usize {
    m.0.iter().position(|&m| m != 0).unwrap_or(0)
}

/// Light `index`, an area light: flat vertices are enabled only where
/// every light is one (`FlatSurfaces::fill`).
#[inline(always)]
fn area_light(lights: &LightSet, index: u32) -> &AreaLight {
    match lights.lights().get(index as usize) {
        Some(Light::Area(area)) => area,
        _ => unreachable!("flat vertices are enabled only with area lights sampled by area"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::TriangleMesh;
    use crate::color::Rgb;
    use crate::geometry::Aabb;
    use crate::light::{AreaLightParams, AreaSampling, LightSelection};
    use crate::sampling::ONE_MINUS_EPSILON;

    /// A deterministic stream of values.
    struct Values(u64);

    impl Values {
        fn bits(&mut self) -> u32 {
            self.0 = self
                .0
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (self.0 >> 32) as u32
        }

        /// In [0, 1), one time in eight an edge (0, −0, 1 − ε/2, or a
        /// third, a half: bin bounds of small tables).
        fn unit(&mut self) -> f32 {
            let r = self.bits();
            const EDGES: [f32; 5] = [0.0, -0.0, ONE_MINUS_EPSILON, 1.0 / 3.0, 0.5];
            if r % 8 == 0 {
                EDGES[(r / 8) as usize % EDGES.len()]
            } else {
                (r >> 8) as f32 * (f32::EPSILON / 2.0)
            }
        }

        fn any(&mut self) -> f32 {
            (self.bits() >> 8) as f32 / 65536.0 - 128.0
        }

        fn mask(&mut self) -> M8 {
            let bits: [u32; LANES] = std::array::from_fn(|_| self.bits());
            M8::from_fn(|i| bits[i] % 2 == 0)
        }

        fn lanes(&mut self, f: impl Fn(&mut Self) -> f32) -> F8 {
            F8(std::array::from_fn(|_| f(self)))
        }

        fn v8(&mut self) -> V8 {
            V8::new(
                self.lanes(Self::any),
                self.lanes(Self::any),
                self.lanes(Self::any),
            )
        }
    }

    /// An area light on shape `geom_id` of `n` triangles of uneven areas.
    fn light(v: &mut Values, geom_id: u32, n: u32, radiance: Rgb) -> Light {
        let positions = (0..3 * n)
            .map(|_| Vec3::new(v.any(), v.any(), v.any()))
            .collect();
        let triangles = (0..n).map(|k| [3 * k, 3 * k + 1, 3 * k + 2]).collect();
        let params = AreaLightParams {
            radiance,
            two_sided: geom_id % 2 == 1,
            sampling: AreaSampling::Area,
        };
        let mesh = TriangleMesh {
            positions,
            triangles,
        };
        Light::Area(AreaLight::from_mesh(&mesh, geom_id, params).unwrap())
    }

    /// Light sets with one quad light, and with several lights (one
    /// black) under both selections; and none.
    fn light_sets(v: &mut Values) -> Vec<LightSet> {
        let bounds = Aabb::new(Vec3::splat(-200.0), Vec3::splat(200.0));
        let quad = vec![light(v, 0, 2, Rgb::new(17.0, 12.0, 4.0))];
        let several = || {
            let mut v = Values(99);
            vec![
                light(&mut v, 0, 2, Rgb::new(17.0, 12.0, 4.0)),
                light(&mut v, 1, 12, Rgb::new(0.5, 1.5, 3.0)),
                light(&mut v, 2, 3, Rgb::BLACK),
                light(&mut v, 3, 1, Rgb::new(2.0, 0.0, 0.5)),
            ]
        };
        vec![
            LightSet::new(quad, LightSelection::Power, &bounds).unwrap(),
            LightSet::new(several(), LightSelection::Power, &bounds).unwrap(),
            LightSet::new(several(), LightSelection::Uniform, &bounds).unwrap(),
            LightSet::new(vec![], LightSelection::Power, &bounds).unwrap(),
        ]
    }

    /// A chunk of stale values with its lit lanes (vertices queued with
    /// their light sample), and `pending` lanes among the others with
    /// their draws; and its slots' extras.
    fn chunk(v: &mut Values, slots: usize) -> (Chunk, Vec<LaneExtra>) {
        let mut c = Chunk {
            lit: v.mask(),
            v0: v.v8(),
            v1: v.v8(),
            v2: v.v8(),
            light_n: v.v8(),
            u0: v.lanes(Values::unit),
            u1: v.lanes(Values::unit),
            inv_area: v.lanes(Values::any),
            two_sided: v.mask(),
            radiance: v.v8(),
            pmf: v.lanes(Values::unit),
            pick: v.lanes(Values::unit),
            ..Chunk::default()
        };
        let pending = v.mask();
        c.pending = M8::from_fn(|i| i < slots && pending.get(i) && !c.lit.get(i));
        let extra = (0..slots as u32)
            .map(|lane| LaneExtra {
                lane,
                area: f64::from(v.any()),
            })
            .collect();
        (c, extra)
    }

    /// What `route` and [`Chunk::set_light`] give the pending lanes of
    /// `c`, one lane at a time; `point_lane` names the lane whose point's
    /// draw each lane's triangle pick reads (its own, except in the
    /// negative control).
    fn scalar_picks(
        c: &Chunk,
        extra: &[LaneExtra],
        lights: &LightSet,
        point_lane: impl Fn(usize) -> usize,
    ) -> (Chunk, Vec<LaneExtra>) {
        let (mut c, mut extra) = (*c, extra.to_vec());
        let drawn = c;
        for (i, e) in extra.iter_mut().enumerate() {
            if !c.pending.get(i) {
                continue;
            }
            let Some((chosen, Light::Area(area))) = lights.sample(drawn.pick.0[i]) else {
                continue;
            };
            let j = point_lane(i);
            let u = Vec2::new(drawn.u0.0[j], drawn.u1.0[i]);
            if let AreaLaneDraw::Ready(draw) = area.lane_draw(u) {
                c.set_light(i, chosen.pmf, &draw);
                e.area = draw.area;
            }
        }
        c.pending = M8::default();
        (c, extra)
    }

    /// Every field of a chunk and its extras, as text (distinct floats
    /// print differently).
    fn state(c: &Chunk, extra: &[LaneExtra]) -> String {
        format!("{c:?} {extra:?}")
    }

    /// Runs `draw` (an instantiation of [`draw_triangles`]) on random
    /// chunks of every light set, and counts the chunks where it gives
    /// what [`scalar_picks`] with `point_lane` gives, and all chunks.
    fn matches(
        draw: impl Fn(&mut [Chunk], &mut [LaneExtra], &LightSet),
        point_lane: impl Fn(usize) -> usize + Copy,
    ) -> (usize, usize) {
        let mut v = Values(5);
        let (mut same, mut all) = (0, 0);
        for lights in light_sets(&mut v) {
            for round in 0..400 {
                let slots = if round % 5 == 0 {
                    1 + round % LANES
                } else {
                    LANES
                };
                let (c, extra) = chunk(&mut v, slots);
                let (want_c, want_extra) = scalar_picks(&c, &extra, &lights, point_lane);
                let (mut got_c, mut got_extra) = ([c], extra);
                draw(&mut got_c, &mut got_extra, &lights);
                same += usize::from(state(&got_c[0], &got_extra) == state(&want_c, &want_extra));
                all += 1;
            }
        }
        (same, all)
    }

    /// Both instantiations give every lane what the scalar picks give,
    /// bit for bit: one light or several (so lanes of different lights
    /// in a chunk), both selections, a black light, lights of 1 to 12
    /// triangles, partial chunks, no light at all.
    #[test]
    fn lane_picks_are_the_scalar_picks_bit_for_bit() {
        let (same, all) = matches(super::super::draw_triangles_baseline, |i| i);
        assert_eq!(same, all, "baseline");
        if let Some(avx2) = super::super::Avx2::detect() {
            let (same, all) = matches(|c, e, l| avx2.draw_triangles(c, e, l), |i| i);
            assert_eq!(same, all, "AVX2");
        }
    }

    /// The comparison above tells picks apart: against scalar picks that
    /// read the next lane's point draw, most chunks differ.
    #[test]
    fn lane_picks_comparison_negative_control() {
        let (same, all) = matches(super::super::draw_triangles_baseline, |i| (i + 1) % LANES);
        assert!(same < all / 2, "{same} of {all} chunks agree");
    }
}
