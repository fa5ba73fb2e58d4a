//! Pass schedules: how many samples per pixel each pass takes, with which
//! sampler, and when a time budget says stop.
//!
//! Without a time limit every pass has the same size N and all passes
//! share one sampler, sample `pass · N + j` of each pixel (bit-identical
//! images for a given seed, as before).
//!
//! With a time limit L the render must end close to L, so passes adapt
//! ([`TimeBudget`]):
//!
//! 1. the first pass takes 1 spp and measures the cost of a sample per
//!    pixel;
//! 2. the steady size is `pass_spp` if it was set, otherwise the largest
//!    power of 4 whose pass is predicted to take at most L/16 (so at least
//!    16 passes estimate the variance; a power of 4 is a square for
//!    `stratified` and a power of two for `qmc`);
//! 3. each next pass takes the steady size, or near the deadline the
//!    largest power of two predicted to end before L; when not even 1 spp
//!    is predicted to fit but time is left, a 1-spp pass starts anyway:
//!    the render loop cuts whatever pass is still running at L (it starts
//!    no more tiles) and discards it. The render therefore ends within
//!    one tile's time of L — before, it stopped up to one 1-spp pass
//!    early (−9% of a 0.5 s limit on the Cornell box, `docs/benchmarks.md`)
//!    — and the 1-spp pass still counts when the prediction was
//!    pessimistic.
//!
//! Only whole passes count, and every pass is unbiased on its own, so
//! the image stays unbiased; the film weights passes by their size (see
//! [`crate::film`]). Passes of different sizes cannot share one sampler's
//! `pass · N + j` numbering, so in this mode pass k gets a sampler of its
//! own size seeded by a hash of (seed, k), and its samples are numbered
//! `0 … nₖ − 1`: different passes are independent replicates, as the
//! sampler guarantees for different seeds.

use std::sync::Arc;

use crate::Error;
use crate::render::Settings;
use crate::render::adaptive::PassPixels;
use crate::sampler::hash::mix64;
use crate::sampler::{Sampler, SamplerKind};

/// Safety factor on predicted pass times: a pass is started only if its
/// predicted time × (1 + this) fits in what is left.
const PREDICTION_MARGIN: f64 = 0.03;

/// Minimum number of passes the automatic steady size aims for.
const MIN_BUDGET_PASSES: f64 = 16.0;

/// One pass to render.
#[derive(Clone, Debug)]
pub struct PlannedPass {
    /// Samples per pixel in this pass.
    pub spp: u32,
    /// The sampler, built for passes of `spp`.
    pub sampler: Sampler,
    /// Sample index of the pass's first sample (the sampler's numbering).
    pub first_index: u64,
    /// Adaptive passes: each pixel's own samples (then `spp` is only the
    /// schedule's nominal size), set by the render loop.
    pub pixels: Option<Arc<PassPixels>>,
}

/// The cost model and decisions of a time-limited render (pure: times are
/// passed in, so it is tested with synthetic costs).
#[derive(Clone, Debug)]
pub struct TimeBudget {
    limit: f64,
    fixed_pass: Option<u32>,
    steady: Option<u32>,
    /// Seconds per spp of the last pass (tracing only).
    cost_per_spp: Option<f64>,
    /// Largest per-pass overhead seen (merging, bookkeeping), seconds.
    overhead: f64,
}

impl TimeBudget {
    /// A budget of `limit` seconds; `fixed_pass` is an explicit `pass_spp`
    /// (the steady size then).
    pub fn new(limit: f64, fixed_pass: Option<u32>) -> TimeBudget {
        TimeBudget {
            limit,
            fixed_pass,
            steady: None,
            cost_per_spp: None,
            overhead: 0.0,
        }
    }

    /// The steady pass size, once the first pass has been measured.
    pub fn steady(&self) -> Option<u32> {
        self.steady
    }

    /// Predicted wall time of a pass of `spp`, seconds.
    pub fn predict(&self, spp: u32) -> Option<f64> {
        self.cost_per_spp
            .map(|c| c * f64::from(spp) + self.overhead)
    }

    /// Records a finished pass of `spp` that spent `trace` seconds in the
    /// tiles and `overhead` seconds merging.
    pub fn record(&mut self, spp: u32, trace: f64, overhead: f64) {
        let cost = trace / f64::from(spp.max(1));
        self.cost_per_spp = Some(cost);
        self.overhead = self.overhead.max(overhead);
        if self.steady.is_none() {
            self.steady = Some(self.fixed_pass.unwrap_or_else(|| {
                let budget = self.limit / MIN_BUDGET_PASSES;
                let mut n = 1u32;
                while n < 1 << 20 && cost * f64::from(n * 4) + self.overhead <= budget {
                    n *= 4;
                }
                n
            }));
        }
    }

    /// The size of the next pass when `elapsed` seconds have passed and at
    /// most `remaining_spp` samples per pixel are still wanted: the
    /// largest size predicted to fit, or 1 (to be cut at the limit if it
    /// does not end in time) when none does; `None` = stop (the limit is
    /// reached).
    pub fn next_pass(&self, elapsed: f64, remaining_spp: Option<u64>) -> Option<u32> {
        let cap = |n: u32| match remaining_spp {
            Some(r) => n.min(r.min(u64::from(u32::MAX)) as u32),
            None => n,
        };
        let Some(steady) = self.steady else {
            // The first pass always runs: it measures the cost.
            return Some(cap(1));
        };
        let left = self.limit - elapsed;
        let fits = |n: u32| {
            self.predict(n)
                .is_some_and(|t| t * (1.0 + PREDICTION_MARGIN) <= left)
        };
        let steady = cap(steady);
        if fits(steady) {
            return Some(steady);
        }
        if left <= 0.0 {
            return None;
        }
        let mut n = 1u32 << (31 - steady.max(1).leading_zeros());
        while n > 1 {
            if n < steady && fits(n) {
                return Some(n);
            }
            n /= 2;
        }
        Some(1)
    }
}

/// The passes of one render.
#[derive(Clone, Debug)]
pub struct Schedule {
    kind: SamplerKind,
    seed: u64,
    target_spp: Option<u64>,
    done_spp: u64,
    passes: u64,
    mode: Mode,
}

#[derive(Clone, Debug)]
enum Mode {
    Fixed { sampler: Sampler, pass_spp: u32 },
    Budget(TimeBudget),
}

impl Schedule {
    /// The schedule `settings` ask for: budgeted with a time limit, fixed
    /// passes of [`Settings::pass_spp`] otherwise.
    pub fn new(settings: &Settings) -> Result<Schedule, Error> {
        let pass_spp = settings.pass_spp();
        // Fixed passes round the target up to whole passes; budgeted
        // passes are capped at what is left, so they meet it exactly.
        let target_spp = settings.target_spp().map(|t| match settings.time_limit {
            Some(_) => u64::from(t),
            None => u64::from(t.div_ceil(pass_spp)) * u64::from(pass_spp),
        });
        let mode = match settings.time_limit {
            Some(limit) => Mode::Budget(TimeBudget::new(limit, settings.pass_spp)),
            None => Mode::Fixed {
                sampler: Sampler::new(settings.sampler, pass_spp, settings.seed)?,
                pass_spp,
            },
        };
        Ok(Schedule {
            kind: settings.sampler,
            seed: settings.seed,
            target_spp,
            done_spp: 0,
            passes: 0,
            mode,
        })
    }

    /// Total spp the render stops at, if bounded (whole passes).
    pub fn target_spp(&self) -> Option<u64> {
        self.target_spp
    }

    /// The steady pass size (the fixed size, or the budget's steady size
    /// once known, else 1).
    pub fn pass_spp(&self) -> u32 {
        match &self.mode {
            Mode::Fixed { pass_spp, .. } => *pass_spp,
            Mode::Budget(b) => b.steady().unwrap_or(1),
        }
    }

    /// Whether every pass has the same size.
    pub fn is_fixed(&self) -> bool {
        matches!(self.mode, Mode::Fixed { .. })
    }

    /// The next pass at `elapsed` seconds, or `None` when the spp target
    /// is reached or (budgeted) the time limit.
    pub fn next(&self, elapsed: f64) -> Result<Option<PlannedPass>, Error> {
        let remaining = self.target_spp.map(|t| t.saturating_sub(self.done_spp));
        if remaining == Some(0) {
            return Ok(None);
        }
        Ok(match &self.mode {
            Mode::Fixed { sampler, pass_spp } => Some(PlannedPass {
                spp: *pass_spp,
                sampler: sampler.clone(),
                first_index: self.passes * u64::from(*pass_spp),
                pixels: None,
            }),
            Mode::Budget(budget) => match budget.next_pass(elapsed, remaining) {
                Some(spp) => {
                    // A sequence sampler continues its sequence whatever
                    // the pass size; the others build each pass's point set
                    // for its own size, so each pass gets its own seed.
                    let (seed, first_index) = if self.kind.spans_passes() {
                        (self.seed, self.done_spp)
                    } else {
                        (mix64(self.seed ^ mix64(self.passes)), 0)
                    };
                    Some(PlannedPass {
                        spp,
                        sampler: Sampler::new(self.kind, spp, seed)?,
                        first_index,
                        pixels: None,
                    })
                }
                None => None,
            },
        })
    }

    /// Records a finished pass of `spp` (`trace` seconds in the tiles,
    /// `overhead` seconds merging).
    pub fn record(&mut self, spp: u32, trace: f64, overhead: f64) {
        self.done_spp += u64::from(spp);
        self.passes += 1;
        if let Mode::Budget(b) = &mut self.mode {
            b.record(spp, trace, overhead);
        }
    }

    /// Whether the spp target is reached.
    pub fn spp_reached(&self) -> bool {
        self.target_spp.is_some_and(|t| self.done_spp >= t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Runs a budget against a synthetic clock: a pass of n spp costs
    /// `a + b·n` seconds, and a pass that would end after the limit is cut
    /// there (as the render loop does) and not recorded. Returns (end
    /// time, kept pass sizes, whether the last pass was cut).
    fn simulate(limit: f64, fixed: Option<u32>, a: f64, b: f64) -> (f64, Vec<u32>, bool) {
        let mut budget = TimeBudget::new(limit, fixed);
        let mut t = 0.0;
        let mut sizes = Vec::new();
        while let Some(n) = budget.next_pass(t, None) {
            let trace = b * f64::from(n);
            if t + a + trace > limit {
                return (limit, sizes, true);
            }
            t += a + trace;
            budget.record(n, trace, a);
            sizes.push(n);
            assert!(sizes.len() < 100_000);
        }
        (t, sizes, false)
    }

    #[test]
    fn a_budget_ends_at_the_limit_with_passes_shrinking_before_it() {
        for (limit, a, b) in [(10.0, 1e-3, 0.05), (1.0, 1e-4, 0.003), (60.0, 2e-3, 0.4)] {
            let (end, sizes, cut) = simulate(limit, None, a, b);
            assert!(end <= limit, "{end} > {limit}: {sizes:?}");
            // Either the last pass was cut at the limit, or the passes
            // filled it to within less than a 1-spp pass.
            let one_pass = a + b;
            assert!(cut || end > limit - one_pass, "{end} ≪ {limit}: {sizes:?}");
            assert_eq!(sizes[0], 1);
            assert!(sizes.len() >= 16, "{sizes:?}");
            // Steady passes are a power of 4; the tail shrinks.
            assert!(sizes[1].is_power_of_two() && sizes[1].trailing_zeros() % 2 == 0);
            assert!(sizes.windows(2).skip(1).all(|w| w[1] <= w[0]));
        }
    }

    #[test]
    fn a_pass_that_cannot_fit_still_starts_while_time_is_left() {
        let mut budget = TimeBudget::new(1.0, None);
        budget.record(1, 0.2, 0.0);
        // 0.1 s left, a 1-spp pass predicted at 0.2 s: it starts (to be
        // cut at the limit); at the limit nothing starts.
        assert_eq!(budget.next_pass(0.9, None), Some(1));
        assert_eq!(budget.next_pass(1.0, None), None);
        assert_eq!(budget.next_pass(1.5, None), None);
    }

    #[test]
    fn an_explicit_pass_size_is_the_steady_size() {
        let (end, sizes, _) = simulate(5.0, Some(8), 0.0, 0.01);
        assert_eq!(sizes[1], 8);
        assert!(sizes.iter().skip(1).all(|&n| n <= 8));
        assert!((5.0 - 0.0103..=5.0).contains(&end));
    }

    #[test]
    fn the_spp_target_caps_a_budgeted_pass() {
        let mut budget = TimeBudget::new(100.0, Some(64));
        budget.record(1, 0.001, 0.0);
        assert_eq!(budget.next_pass(0.001, Some(10)), Some(10));
    }

    #[test]
    fn a_fixed_schedule_numbers_samples_across_passes() {
        let mut s = Settings::default();
        s.set("spp", "12").unwrap();
        s.set("pass_spp", "4").unwrap();
        let mut schedule = Schedule::new(&s).unwrap();
        let mut firsts = Vec::new();
        while let Some(p) = schedule.next(0.0).unwrap() {
            firsts.push(p.first_index);
            schedule.record(p.spp, 0.0, 0.0);
        }
        assert_eq!(firsts, [0, 4, 8]);
        assert!(schedule.spp_reached());
    }

    /// The (first index, seed, spp) of the passes of a 0.5-s budget of
    /// `sampler`, each pass costing 10 ms per spp.
    fn budgeted_passes(sampler: &str) -> Vec<(u64, u64, u32)> {
        let mut s = Settings::default();
        s.set("sampler", sampler).unwrap();
        s.set("time_limit", "0.5").unwrap();
        let mut schedule = Schedule::new(&s).unwrap();
        let mut passes = Vec::new();
        let mut elapsed = 0.0;
        while let Some(p) = schedule.next(elapsed).unwrap() {
            passes.push((p.first_index, p.sampler.seed(), p.spp));
            elapsed += 0.01 * f64::from(p.spp);
            schedule.record(p.spp, 0.01 * f64::from(p.spp), 0.0);
        }
        passes
    }

    #[test]
    fn budgeted_passes_continue_a_sequence_sampler_and_reseed_the_others() {
        // qmc: one seed, each pass starting where the last ended.
        let qmc = budgeted_passes("qmc");
        assert!(qmc.len() >= 3, "{qmc:?}");
        let mut done = 0;
        for &(first, seed, spp) in &qmc {
            assert_eq!((first, seed), (done, qmc[0].1), "{qmc:?}");
            done += u64::from(spp);
        }
        // Per-pass point sets: a fresh seed per pass, indices from 0.
        let stratified = budgeted_passes("stratified");
        assert!(stratified.iter().all(|&(first, _, _)| first == 0));
        assert!(stratified.windows(2).all(|w| w[1].1 != w[0].1));
    }
}
