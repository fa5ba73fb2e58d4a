//! Measuring the speed/accuracy trade: the library behind `ember converge`
//! and `ember compare`.
//!
//! - [`grid`]: `--vary key=v1,v2,…` and their Cartesian product, `key=v`
//!   lists;
//! - [`runner`]: a scene prepared once (accelerator built), rendered many
//!   times in-process with per-render settings and seeds;
//! - [`reference`]: the reference image (a file, or a cached high-spp
//!   render) with its variance and an optional mask;
//! - [`image_error`]: RMSE, relative MSE, predicted MSE from the variance
//!   estimates, excess (bias²) and Z against the reference;
//! - [`converge`] and [`report`]: the experiment, its rows, means over
//!   repeats, power-law fits, CSV/JSON/text;
//! - [`plot`]: log–log plots as SVG and PNG with an embedded font;
//! - [`compare`]: two renders judged by per-pixel z-scores and the global
//!   bias statistic, with a documented pass/fail rule.
//!
//! The formulas and the meaning of every column are in
//! `docs/convergence.md`.

pub mod compare;
pub mod converge;
pub mod grid;
pub mod image_error;
pub mod plot;
pub mod reference;
pub mod report;
pub mod runner;
pub mod student_t;

pub use compare::{CompareOptions, Comparison, Rule, compare};
pub use converge::{Budget, ConvergeOptions, ConvergeReport, ReferenceChoice, run_converge};
pub use grid::{Combination, Vary, combinations, parse_pairs};
