//! `ember converge`: every combination of the varied settings × every
//! budget (spp or time limit) × every repeat, each render measured against
//! one reference.
//!
//! Renders are independent: each (budget level, repeat) has its own seed
//! ([`run_seed`]), the same for every combination, so two strategies are
//! compared on common random numbers while different spp levels share no
//! samples. Each combination's scene and accelerator are prepared once.

use std::collections::BTreeMap;
use std::path::PathBuf;

use super::grid::{Combination, Vary, combinations};
use super::image_error::{ErrorMetrics, ReferenceImage, measure};
use super::reference::{ReferenceSource, cached_or_rendered, load_reference};
use super::report::{Fit, Row, Summary, fits, summarize};
use super::runner::{Prepared, run_seed};
use crate::Error;
use crate::film::exr::write_exr;
use crate::stats::metrics::efficiency;

/// Default spp of a rendered reference.
pub const DEFAULT_REFERENCE_SPP: u32 = 4096;

/// What to measure against.
#[derive(Clone, Debug, PartialEq)]
pub enum ReferenceChoice {
    /// An EXR file (variance and mask optional).
    File {
        /// The image.
        path: PathBuf,
        /// Its per-pixel variance, if in a separate file.
        variance: Option<PathBuf>,
    },
    /// Render one at this spp (cached in the report directory).
    Render {
        /// Samples per pixel.
        spp: u32,
    },
}

/// A render budget: a total spp, or a time limit in seconds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Budget {
    /// Samples per pixel.
    Spp(u32),
    /// Seconds (`time_limit`).
    Time(f64),
}

impl Budget {
    /// `spp 16` or `time 2s`.
    pub fn label(&self) -> String {
        match self {
            Budget::Spp(n) => format!("spp {n}"),
            Budget::Time(t) => format!("time {t}s"),
        }
    }
}

/// Everything `ember converge` was asked.
#[derive(Clone, Debug)]
pub struct ConvergeOptions {
    /// The scene file.
    pub scene: PathBuf,
    /// Settings applied to every render (`--set`, `--threads`, `--seed`).
    pub settings: Vec<(String, String)>,
    /// The reference.
    pub reference: ReferenceChoice,
    /// Pixels that count (an EXR; first channel > ½).
    pub mask: Option<PathBuf>,
    /// The budgets, in order.
    pub budgets: Vec<Budget>,
    /// The varied settings.
    pub varies: Vec<Vary>,
    /// Firefly clamp to measure (adds `clamp = 0, X` to the grid).
    pub clamp: Option<f32>,
    /// Renders per (combination, budget).
    pub repeat: u32,
    /// The report directory.
    pub output: PathBuf,
    /// Write every render's EXR under `<output>/renders/`.
    pub keep_images: bool,
}

/// What a run produced.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ConvergeReport {
    /// The ember version.
    pub version: String,
    /// The scene file.
    pub scene: PathBuf,
    /// The base settings.
    pub settings: BTreeMap<String, String>,
    /// Where the reference came from.
    pub reference: ReferenceSource,
    /// Mean variance of the reference's pixel values, if known.
    pub reference_variance: Option<f64>,
    /// The varied keys, in order.
    pub varied: Vec<String>,
    /// One row per render.
    pub rows: Vec<Row>,
    /// Means over repeats per (combination, budget).
    pub summary: Vec<Summary>,
    /// Power-law fits of RMSE per combination.
    pub fits: Vec<Fit>,
}

/// The varies of `options`, with `--clamp X` as `clamp = 0, X`.
fn grid_of(options: &ConvergeOptions) -> Result<Vec<Combination>, Error> {
    let mut varies = options.varies.clone();
    if let Some(x) = options.clamp {
        if varies.iter().any(|v| v.key == "clamp") {
            return Err(Error::Invalid(
                "--clamp and --vary clamp=… both given: use one".into(),
            ));
        }
        varies.push(Vary::parse(&format!("clamp=0,{x}"))?);
    }
    combinations(&varies)
}

fn reference_of(
    options: &ConvergeOptions,
    notify: &mut dyn FnMut(&str),
) -> Result<(ReferenceImage, ReferenceSource), Error> {
    let (mut image, source) = match &options.reference {
        ReferenceChoice::File { path, variance } => (
            load_reference(path, variance.as_deref(), None)?,
            ReferenceSource::File { path: path.clone() },
        ),
        ReferenceChoice::Render { spp } => {
            let mut settings = options.settings.clone();
            settings.retain(|(k, _)| k != "clamp");
            cached_or_rendered(&options.output, &options.scene, &settings, *spp, notify)?
        }
    };
    if let Some(m) = &options.mask {
        let masked = load_reference(m, None, None)?;
        if (masked.width, masked.height) != (image.width, image.height) {
            return Err(Error::Invalid(format!(
                "{}: the mask is {}x{}, the reference {}x{}",
                m.display(),
                masked.width,
                masked.height,
                image.width,
                image.height
            )));
        }
        image.mask = Some(masked.rgb.iter().map(|p| p.r > 0.5).collect());
    }
    Ok((image, source))
}

fn file_label(text: &str) -> String {
    text.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '.' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Runs the experiment; `notify` hears progress and warnings (stderr).
pub fn run_converge(
    options: &ConvergeOptions,
    notify: &mut dyn FnMut(&str),
) -> Result<ConvergeReport, Error> {
    if options.budgets.is_empty() {
        return Err(Error::Invalid(
            "no budgets: give --spp or --time-limits".into(),
        ));
    }
    if options.repeat == 0 {
        return Err(Error::Invalid("--repeat must be at least 1".into()));
    }
    let grid = grid_of(options)?;
    std::fs::create_dir_all(&options.output).map_err(|source| Error::Io {
        path: options.output.clone(),
        source,
    })?;
    let renders_dir = options.output.join("renders");
    if options.keep_images {
        std::fs::create_dir_all(&renders_dir).map_err(|source| Error::Io {
            path: renders_dir.clone(),
            source,
        })?;
    }
    let (reference, source) = reference_of(options, notify)?;
    let mut rows = Vec::new();
    for combination in &grid {
        let mut overrides = options.settings.clone();
        overrides.extend(combination.pairs.iter().cloned());
        let mut prepared = Prepared::new(&options.scene, &overrides, notify)?;
        let base_seed = prepared.settings().seed;
        let reference =
            reference.for_window(prepared.settings().resolution, prepared.settings().crop);
        notify(&format!(
            "{}: accelerator {} built in {:.1} ms",
            combination.label(),
            prepared.backend(),
            prepared.build_time.as_secs_f64() * 1e3
        ));
        for (level, budget) in options.budgets.iter().enumerate() {
            for repeat in 0..options.repeat {
                let seed = run_seed(base_seed, level, repeat);
                let mut extra = vec![("seed", seed.to_string())];
                match budget {
                    Budget::Spp(n) => extra.push(("spp", n.to_string())),
                    Budget::Time(t) => {
                        extra.push(("time_limit", t.to_string()));
                        // Open-ended: the time limit alone stops it.
                        extra.push(("spp", u32::MAX.to_string()));
                    }
                }
                let rendered = prepared.render(&extra)?;
                let metrics = measure(&rendered.image, &reference)?;
                if options.keep_images {
                    let name = format!(
                        "{}_{}_r{repeat}.exr",
                        file_label(&combination.label()),
                        file_label(&budget.label())
                    );
                    let attributes = vec![
                        ("combination".to_string(), combination.label()),
                        ("seed".to_string(), seed.to_string()),
                        ("spp".to_string(), rendered.stats.spp.to_string()),
                    ];
                    write_exr(&renders_dir.join(name), &rendered.image, &attributes, false)?;
                }
                let row = row_of(
                    combination,
                    budget,
                    repeat,
                    seed,
                    &prepared,
                    &rendered,
                    metrics,
                );
                notify(&format!(
                    "{} {} #{repeat}: {} spp in {:.3} s, RMSE {:.4e}",
                    combination.label(),
                    budget.label(),
                    row.spp,
                    row.wall_s,
                    row.rmse
                ));
                rows.push(row);
            }
        }
    }
    let summary = summarize(&rows);
    let fits = fits(&summary);
    Ok(ConvergeReport {
        version: env!("CARGO_PKG_VERSION").to_string(),
        scene: options.scene.clone(),
        settings: options.settings.iter().cloned().collect(),
        reference: source,
        reference_variance: reference.variance.as_ref().map(|v| {
            v.iter()
                .map(|p| (p.r + p.g + p.b) as f64 / 3.0)
                .sum::<f64>()
                / v.len() as f64
        }),
        varied: grid
            .first()
            .map(|c| c.pairs.iter().map(|(k, _)| k.clone()).collect())
            .unwrap_or_default(),
        rows,
        summary,
        fits,
    })
}

fn row_of(
    combination: &Combination,
    budget: &Budget,
    repeat: u32,
    seed: u64,
    prepared: &Prepared,
    rendered: &super::runner::Rendered,
    m: ErrorMetrics,
) -> Row {
    let s = &rendered.stats;
    let wall = s.wall.as_secs_f64();
    let (spp_budget, time_limit) = match budget {
        Budget::Spp(n) => (Some(*n), None),
        Budget::Time(t) => (None, Some(*t)),
    };
    Row {
        combination: combination.label(),
        values: combination.pairs.iter().cloned().collect(),
        budget: budget.label(),
        spp_budget,
        time_limit_s: time_limit,
        repeat,
        seed,
        spp: s.spp,
        passes: s.passes,
        wall_s: wall,
        build_s: prepared.build_time.as_secs_f64(),
        samples: s.samples,
        rays: s.rays.total(),
        camera_rays: s.rays.camera,
        bounce_rays: s.rays.bounce,
        shadow_rays: s.rays.shadow,
        samples_per_s: s.samples as f64 / wall.max(1e-9),
        rays_per_s: s.rays.total() as f64 / wall.max(1e-9),
        mse: m.mse,
        rmse: m.rmse,
        rel_mse: m.rel_mse,
        mean_variance: m.mean_variance,
        reference_variance: m.reference_variance,
        predicted_mse: m.predicted_mse,
        predicted_over_measured: m.predicted_over_measured,
        excess_mse: m.excess_mse,
        z_max: m.z.map(|z| z.iter().fold(0.0f64, |a, &b| a.max(b.abs()))),
        efficiency: efficiency(m.mse, wall),
        time_limit_deviation: time_limit.map(|t| wall / t - 1.0),
        stop: format!("{:?}", s.stop),
        rejected: s.rejected,
    }
}
