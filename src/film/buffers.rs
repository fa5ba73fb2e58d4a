//! Tile and pass accumulators: what a tile's samples add up to, and how
//! tiles merge into a pass in a fixed order.

use glam::Vec2;

use super::filter::floor_i64;
use super::{Aovs, Filter, PixelRect};
use crate::color::Rgb;

#[derive(Clone, Copy, Debug, Default)]
pub(super) struct AovSum {
    pub(super) albedo: [f64; 3],
    pub(super) normal: [f64; 3],
    pub(super) depth: f64,
    pub(super) count: u32,
}

impl AovSum {
    pub(super) fn add(&mut self, a: &Aovs) {
        for c in 0..3 {
            self.albedo[c] += f64::from(a.albedo[c]);
            self.normal[c] += f64::from(a.normal[c]);
        }
        self.depth += f64::from(a.depth);
        self.count += 1;
    }

    pub(super) fn merge(&mut self, o: &AovSum) {
        for c in 0..3 {
            self.albedo[c] += o.albedo[c];
            self.normal[c] += o.normal[c];
        }
        self.depth += o.depth;
        self.count += o.count;
    }
}

/// Filtered sums of one pixel: `Σ f·L` per channel and `Σ f`.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct WeightedSum {
    pub(super) fl: [f64; 3],
    pub(super) f: f64,
    /// Accepted camera samples positioned inside this pixel's square.
    pub(super) count: u32,
}

fn is_valid_radiance(l: Rgb) -> bool {
    l.is_finite() && !l.has_negative()
}

/// The accumulators of one tile in one pass.
#[derive(Clone, Debug)]
pub struct TileBuffer {
    pub(super) filter: Filter,
    /// [`Filter::is_unit_box`], read once per sample.
    pub(super) unit_box: bool,
    /// Pixels of the window this tile's samples can reach.
    pub(super) reach: PixelRect,
    pub(super) sums: Vec<WeightedSum>,
    /// The window (to keep AOVs to pixels of the image).
    pub(super) window: PixelRect,
    pub(super) aovs: Option<Vec<(usize, AovSum)>>,
    pub(super) splats: Vec<(Vec2, Rgb)>,
    pub(super) rejected: u64,
}

impl TileBuffer {
    /// Adds camera sample `l` taken at film position `s` (raster
    /// coordinates of the full image). Returns false, and counts it, if
    /// `l` has a NaN, infinite or negative channel.
    ///
    /// The unit box's sample inside the tile's reach (every sample of a
    /// box-filtered render) is added here, inline; every other goes
    /// through [`TileBuffer::add_filtered`].
    #[inline]
    pub fn add_sample(&mut self, s: Vec2, l: Rgb) -> bool {
        if !is_valid_radiance(l) {
            self.rejected += 1;
            return false;
        }
        let (px, py) = (floor_i64(f64::from(s.x)), floor_i64(f64::from(s.y)));
        if self.unit_box && self.reach.contains(px, py) {
            // The only pixel, weight 1: the sums of the general path,
            // without evaluating the filter.
            let i =
                (py - self.reach.y0) as usize * self.reach.width() + (px - self.reach.x0) as usize;
            let p = &mut self.sums[i];
            p.count += 1;
            for c in 0..3 {
                p.fl[c] += f64::from(l[c]);
            }
            p.f += 1.0;
            return true;
        }
        self.add_filtered(s, l, px, py);
        true
    }

    /// [`TileBuffer::add_sample`] of a valid `l` in pixel `(px, py)` with
    /// the filter evaluated over its support. Out of line, so that the
    /// unit box's path stays small where it is inlined.
    #[inline(never)]
    fn add_filtered(&mut self, s: Vec2, l: Rgb, px: i64, py: i64) {
        if self.reach.contains(px, py) {
            let i =
                (py - self.reach.y0) as usize * self.reach.width() + (px - self.reach.x0) as usize;
            self.sums[i].count += 1;
        }
        let (xs, ys) = (self.filter.pixel_range(s.x), self.filter.pixel_range(s.y));
        for y in ys {
            if y < self.reach.y0 || y >= self.reach.y1 {
                continue;
            }
            let wy = self.filter.eval_1d(s.y - (y as f32 + 0.5));
            for x in xs.clone() {
                if x < self.reach.x0 || x >= self.reach.x1 {
                    continue;
                }
                let w = wy * self.filter.eval_1d(s.x - (x as f32 + 0.5));
                let i = (y - self.reach.y0) as usize * self.reach.width()
                    + (x - self.reach.x0) as usize;
                let p = &mut self.sums[i];
                for c in 0..3 {
                    p.fl[c] += w * f64::from(l[c]);
                }
                p.f += w;
            }
        }
    }

    /// Records the AOVs of a camera sample at film position `s` (averaged
    /// over the samples inside each pixel, unfiltered).
    pub fn add_aovs(&mut self, s: Vec2, aovs: &Aovs) {
        let (x, y) = (floor_i64(f64::from(s.x)), floor_i64(f64::from(s.y)));
        let (Some(list), true) = (&mut self.aovs, self.window.contains(x, y)) else {
            return;
        };
        let i = (y - self.window.y0) as usize * self.window.width() + (x - self.window.x0) as usize;
        match list.last_mut() {
            Some((j, sum)) if *j == i => sum.add(aovs),
            _ => {
                let mut sum = AovSum::default();
                sum.add(aovs);
                list.push((i, sum));
            }
        }
    }

    /// Deposits contribution `c` at film position `s` (raster coordinates
    /// of the full image), for splatting integrators. Returns false, and
    /// counts it, if `c` is not a valid radiance.
    pub fn splat(&mut self, s: Vec2, c: Rgb) -> bool {
        if !is_valid_radiance(c) || !s.is_finite() {
            self.rejected += 1;
            return false;
        }
        self.splats.push((s, c));
        true
    }

    /// Samples and splats rejected so far in this tile.
    pub fn rejected(&self) -> u64 {
        self.rejected
    }
}

/// The merged accumulators of one pass over the whole window.
#[derive(Clone, Debug)]
pub struct PassBuffer {
    pub(super) window: PixelRect,
    pub(super) filter: Filter,
    pub(super) sums: Vec<WeightedSum>,
    /// Filtered splat sums per pixel of the window; empty until the first
    /// splat (integrators that do not splat never allocate or read it).
    pub(super) splats: Vec<[f64; 3]>,
    pub(super) aovs: Option<Vec<AovSum>>,
    pub(super) rejected: u64,
}

impl PassBuffer {
    /// Empties the buffer for the next pass, keeping its memory: a fresh
    /// full-image buffer per pass cost ~8% of a 1-spp-per-pass render in
    /// page faults and kernel page clearing (perf, Cornell box, 256²).
    pub fn clear(&mut self) {
        self.sums.fill(WeightedSum::default());
        self.splats.clear();
        if let Some(aovs) = &mut self.aovs {
            aovs.fill(AovSum::default());
        }
        self.rejected = 0;
    }

    /// Adds a tile's sums and then its splats, in that order. Call in a
    /// fixed tile order for thread-independent results.
    pub fn merge_tile(&mut self, tile: TileBuffer) {
        let (w, r) = (self.window.width(), tile.reach);
        let rw = r.width();
        if rw > 0 {
            // Row by row: the tile's row and the pass's are slices of one
            // length, so the pixel loop has no index to check.
            for (row, src) in tile.sums.chunks_exact(rw).enumerate() {
                let y = r.y0 + row as i64;
                let start = (y - self.window.y0) as usize * w + (r.x0 - self.window.x0) as usize;
                for (p, t) in self.sums[start..start + rw].iter_mut().zip(src) {
                    for c in 0..3 {
                        p.fl[c] += t.fl[c];
                    }
                    p.f += t.f;
                    p.count += t.count;
                }
            }
        }
        for (s, c) in tile.splats {
            self.splat(s, c);
        }
        if let (Some(dst), Some(src)) = (&mut self.aovs, tile.aovs) {
            for (i, sum) in src {
                dst[i].merge(&sum);
            }
        }
        self.rejected += tile.rejected;
    }

    fn splat(&mut self, s: Vec2, c: Rgb) {
        let w = self.window.width();
        if self.splats.is_empty() {
            self.splats.resize(self.window.area(), [0.0; 3]);
        }
        for y in self.filter.pixel_range(s.y) {
            if y < self.window.y0 || y >= self.window.y1 {
                continue;
            }
            let wy = self.filter.eval_1d(s.y - (y as f32 + 0.5));
            for x in self.filter.pixel_range(s.x) {
                if x < self.window.x0 || x >= self.window.x1 {
                    continue;
                }
                let f = wy * self.filter.eval_1d(s.x - (x as f32 + 0.5));
                let p = &mut self.splats
                    [(y - self.window.y0) as usize * w + (x - self.window.x0) as usize];
                for k in 0..3 {
                    p[k] += f * f64::from(c[k]);
                }
            }
        }
    }
}
