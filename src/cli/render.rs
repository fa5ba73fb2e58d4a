//! `ember render`: render a scene or a model to EXR (+ PNG preview).
//!
//! Every flag that is a render setting maps to the key of the same name
//! in [`crate::render::Settings::set`] (`--time-limit` → `time_limit`), so
//! the command line, the scene file's `[render]` table and `--set
//! key=value` accept the same values.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use clap::Args;

use crate::Error;
use crate::render::{PngOutput, ProgressMode, RenderJob, run_job};

/// Arguments of `ember render`.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// Scene file (.toml) or model (.obj); default: the bundled
    /// scenes/cornell.toml.
    pub scene: Option<PathBuf>,
    /// Output EXR (default: the scene's name with .exr).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Samples per pixel.
    #[arg(long)]
    pub spp: Option<String>,
    /// Render for this many seconds (passes shrink near the end to meet it).
    #[arg(long)]
    pub time_limit: Option<String>,
    /// Stop once the estimated relative error of the image mean is below
    /// this (with `--set target_percentile=Q`: of the Q-th percentile pixel).
    #[arg(long)]
    pub target_error: Option<String>,
    /// Worker threads (0 = one per core).
    #[arg(long)]
    pub threads: Option<String>,
    /// Random seed.
    #[arg(long)]
    pub seed: Option<String>,
    /// Ray traversal: auto, embree or bvh.
    #[arg(long)]
    pub accel: Option<String>,
    /// Render only x0,y0,x1,y1 (pixels, exclusive end).
    #[arg(long)]
    pub crop: Option<String>,
    /// Image size WxH.
    #[arg(long)]
    pub resolution: Option<String>,
    /// Integrator: path (default), direct, simple, albedo, normal, depth, ao.
    #[arg(long)]
    pub integrator: Option<String>,
    /// Sampler: independent, stratified, lhs, qmc, halton, qmc-passes.
    #[arg(long)]
    pub sampler: Option<String>,
    /// Adaptive sampling: a uniform pilot, then the rest of the spp where
    /// the neighbours are noisy (unbiased; `adaptive=on`, docs/scene-format.md).
    #[arg(long)]
    pub adaptive: bool,
    /// Write the PNG preview here (default: beside the EXR).
    #[arg(long, conflicts_with = "no_png")]
    pub png: Option<PathBuf>,
    /// Do not write a PNG preview.
    #[arg(long)]
    pub no_png: bool,
    /// Any setting as key=value (repeatable); see docs/scene-format.md.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Plain progress lines instead of a bar.
    #[arg(long)]
    pub plain: bool,
    /// No progress output.
    #[arg(long, short)]
    pub quiet: bool,
}

/// The bundled default scene: `scenes/cornell.toml` in the current
/// directory, else in the crate the binary was built from.
fn default_scene() -> Option<PathBuf> {
    let candidates = [
        PathBuf::from("scenes/cornell.toml"),
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell.toml"),
    ];
    candidates.into_iter().find(|p| p.is_file())
}

fn interrupt_flag() -> Arc<AtomicBool> {
    let flag = Arc::new(AtomicBool::new(false));
    let f = flag.clone();
    // A second Ctrl-C quits at once; failure to install (already installed
    // in this process) only loses the graceful stop.
    let _ = ctrlc::set_handler(move || {
        if f.swap(true, Ordering::SeqCst) {
            eprintln!("ember: interrupted");
            std::process::exit(130);
        }
        eprintln!("ember: stopping after this pass (Ctrl-C again to quit)");
    });
    flag
}

/// Runs `ember render`; returns the exit code.
pub fn execute(args: RenderArgs) -> Result<i32, Error> {
    let scene = match args.scene {
        Some(s) => s,
        None => {
            let s = default_scene().ok_or_else(|| {
                Error::Invalid("no scene given and scenes/cornell.toml not found".into())
            })?;
            eprintln!("ember: rendering the default scene {}", s.display());
            s
        }
    };
    let mut settings: Vec<(String, String)> = [
        ("spp", args.spp),
        ("time_limit", args.time_limit),
        ("target_error", args.target_error),
        ("threads", args.threads),
        ("seed", args.seed),
        ("accel", args.accel),
        ("crop", args.crop),
        ("resolution", args.resolution),
        ("integrator", args.integrator),
        ("sampler", args.sampler),
        ("adaptive", args.adaptive.then(|| "on".to_string())),
    ]
    .into_iter()
    .filter_map(|(k, v)| v.map(|v| (k.to_string(), v)))
    .collect();
    for pair in &args.set {
        let (k, v) = pair
            .split_once('=')
            .ok_or_else(|| Error::Invalid(format!("--set {pair}: expected key=value")))?;
        settings.push((k.trim().to_string(), v.to_string()));
    }
    let png = match (args.no_png, args.png) {
        (true, _) => PngOutput::None,
        (false, Some(p)) => PngOutput::Path(p),
        (false, None) => PngOutput::Beside,
    };
    let progress = if args.quiet {
        ProgressMode::Quiet
    } else if args.plain {
        ProgressMode::Lines
    } else {
        ProgressMode::Auto
    };
    let job = RenderJob {
        scene,
        settings,
        output: args.output,
        png,
        progress,
        cancel: Some(interrupt_flag()),
    };
    let outcome = run_job(&job, &mut |w| eprintln!("ember: {w}"))?;
    eprintln!("{}", outcome.summary());
    Ok(0)
}
