//! `ember converge`: error against a reference for every combination of
//! varied settings × budget × repeat; CSV, JSON, a table and plots.
//! The library side is [`crate::analysis::converge`]; the columns are
//! documented in `docs/convergence.md`.

use std::path::PathBuf;

use clap::Args;

use crate::Error;
use crate::analysis::converge::DEFAULT_REFERENCE_SPP;
use crate::analysis::plot::{report_plots, write_plot};
use crate::analysis::report::{to_csv, to_json, to_table};
use crate::analysis::{Budget, ConvergeOptions, ReferenceChoice, Vary, run_converge};

/// Arguments of `ember converge`.
#[derive(Debug, Args)]
pub struct ConvergeArgs {
    /// Scene file (.toml) or model (.obj).
    pub scene: PathBuf,
    /// Reference EXR (default: render one at --reference-spp, cached in
    /// the report directory).
    #[arg(long, conflicts_with = "reference_spp")]
    pub reference: Option<PathBuf>,
    /// Per-pixel variance of the reference (default: its variance.* layer
    /// or a sibling <name>_var.exr).
    #[arg(long, requires = "reference")]
    pub reference_variance: Option<PathBuf>,
    /// Samples per pixel of a rendered reference.
    #[arg(long)]
    pub reference_spp: Option<u32>,
    /// Count only pixels whose mask (EXR, first channel) is above 0.5.
    #[arg(long)]
    pub mask: Option<PathBuf>,
    /// Spp budgets, comma-separated (default 1,4,16,64,256 unless
    /// --time-limits is given).
    #[arg(long, value_delimiter = ',')]
    pub spp: Vec<u32>,
    /// Time budgets in seconds, comma-separated (each render uses
    /// time_limit; measures how closely it is honoured).
    #[arg(long, value_delimiter = ',')]
    pub time_limits: Vec<f64>,
    /// A setting and its values, key=v1,v2,… (repeatable; `|` separates
    /// values that contain commas).
    #[arg(long = "vary", value_name = "KEY=V1,V2")]
    pub vary: Vec<String>,
    /// Renders per combination and budget, with different seeds.
    #[arg(long, default_value_t = 1)]
    pub repeat: u32,
    /// Also render every combination with each sample clamped at X, to
    /// measure the bias clamping brings.
    #[arg(long)]
    pub clamp: Option<f32>,
    /// Worker threads (0 = one per core).
    #[arg(long)]
    pub threads: Option<String>,
    /// Base seed.
    #[arg(long)]
    pub seed: Option<String>,
    /// Any setting as key=value for every render (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// The report directory.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Write each render's EXR under <output>/renders/.
    #[arg(long)]
    pub keep_images: bool,
    /// No per-render progress lines on stderr.
    #[arg(long, short)]
    pub quiet: bool,
}

/// `key=value` pairs of the `--set`-style flags.
pub(super) fn settings_of(
    flags: &[(&str, Option<String>)],
    set: &[String],
) -> Result<Vec<(String, String)>, Error> {
    let mut settings: Vec<(String, String)> = flags
        .iter()
        .filter_map(|(k, v)| v.as_ref().map(|v| (k.to_string(), v.clone())))
        .collect();
    for pair in set {
        let (k, v) = pair
            .split_once('=')
            .ok_or_else(|| Error::Invalid(format!("--set {pair}: expected key=value")))?;
        settings.push((k.trim().to_string(), v.trim().to_string()));
    }
    Ok(settings)
}

/// Runs `ember converge`; returns the exit code.
pub fn execute(args: ConvergeArgs) -> Result<i32, Error> {
    let settings = settings_of(&[("threads", args.threads), ("seed", args.seed)], &args.set)?;
    let reference = match args.reference {
        Some(path) => ReferenceChoice::File {
            path,
            variance: args.reference_variance,
        },
        None => ReferenceChoice::Render {
            spp: args.reference_spp.unwrap_or(DEFAULT_REFERENCE_SPP),
        },
    };
    let mut budgets: Vec<Budget> = args.spp.iter().map(|&n| Budget::Spp(n)).collect();
    for &t in &args.time_limits {
        if !(t.is_finite() && t > 0.0) {
            return Err(Error::Invalid(format!(
                "--time-limits {t}: expected positive seconds"
            )));
        }
        budgets.push(Budget::Time(t));
    }
    if budgets.is_empty() {
        budgets = [1, 4, 16, 64, 256].map(Budget::Spp).to_vec();
    }
    if budgets.contains(&Budget::Spp(0)) {
        return Err(Error::Invalid("--spp 0: expected at least 1".into()));
    }
    let varies = args
        .vary
        .iter()
        .map(|v| Vary::parse(v))
        .collect::<Result<Vec<_>, _>>()?;
    let options = ConvergeOptions {
        scene: args.scene,
        settings,
        reference,
        mask: args.mask,
        budgets,
        varies,
        clamp: args.clamp,
        repeat: args.repeat,
        output: args.output,
        keep_images: args.keep_images,
    };
    let quiet = args.quiet;
    let report = run_converge(&options, &mut |m| {
        if !quiet || !m.contains(" #") {
            eprintln!("ember: {m}");
        }
    })?;
    let dir = &options.output;
    let write = |name: &str, text: String| {
        let path = dir.join(name);
        std::fs::write(&path, text).map_err(|source| Error::Io { path, source })
    };
    write("converge.csv", to_csv(&report))?;
    write("converge.json", to_json(&report))?;
    let mut written = vec![dir.join("converge.csv"), dir.join("converge.json")];
    for (stem, plot) in report_plots(&report) {
        written.extend(write_plot(dir, &stem, &plot)?);
    }
    print!("{}", to_table(&report));
    let names: Vec<String> = written.iter().map(|p| p.display().to_string()).collect();
    eprintln!("ember: wrote {}", names.join(", "));
    Ok(0)
}
