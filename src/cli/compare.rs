//! `ember compare`: render a scene with two sets of settings and judge
//! whether the images agree up to noise ([`crate::analysis::compare`]).
//!
//! Exit codes: 0 they agree, 3 they disagree beyond the statistical bound
//! (so CI can run it), 1 an error (as every ember command).

use std::path::PathBuf;

use clap::Args;

use super::converge::settings_of;
use crate::Error;
use crate::analysis::compare::z_image;
use crate::analysis::{CompareOptions, Rule, compare, parse_pairs};
use crate::film::FilmImage;
use crate::film::exr::write_exr;

/// Exit code when the two renders disagree.
pub const DISAGREE_EXIT_CODE: i32 = 3;

/// Arguments of `ember compare`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// Scene file (.toml) or model (.obj).
    pub scene: PathBuf,
    /// Settings of render A, "key=v,key=v" (repeatable).
    #[arg(long, required = true)]
    pub a: Vec<String>,
    /// Settings of render B, "key=v,key=v" (repeatable).
    #[arg(long, required = true)]
    pub b: Vec<String>,
    /// Samples per pixel of both (at least two passes are needed).
    #[arg(long)]
    pub spp: Option<String>,
    /// Worker threads (0 = one per core).
    #[arg(long)]
    pub threads: Option<String>,
    /// Seed of A (B's is the next one unless --same-seed).
    #[arg(long)]
    pub seed: Option<String>,
    /// Give B the same seed as A.
    #[arg(long)]
    pub same_seed: bool,
    /// Any setting as key=value for both (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Largest |Z| per channel that agrees.
    #[arg(long, default_value_t = 4.0)]
    pub z_limit: f64,
    /// Write a.exr, b.exr, z.exr (per-pixel z) and compare.json here.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
}

fn pairs(list: &[String]) -> Result<Vec<(String, String)>, Error> {
    let mut out = Vec::new();
    for text in list {
        out.extend(parse_pairs(text)?);
    }
    Ok(out)
}

fn write_outputs(dir: &PathBuf, a: &FilmImage, b: &FilmImage, json: String) -> Result<(), Error> {
    std::fs::create_dir_all(dir).map_err(|source| Error::Io {
        path: dir.clone(),
        source,
    })?;
    write_exr(&dir.join("a.exr"), a, &[], false)?;
    write_exr(&dir.join("b.exr"), b, &[], false)?;
    if let Some(z) = z_image(a, b) {
        let image = FilmImage {
            rgb: z,
            variance: None,
            albedo: None,
            normal: None,
            depth: None,
            ..a.clone()
        };
        write_exr(&dir.join("z.exr"), &image, &[], false)?;
    }
    let path = dir.join("compare.json");
    std::fs::write(&path, json).map_err(|source| Error::Io { path, source })
}

/// Runs `ember compare`; returns the exit code.
pub fn execute(args: CompareArgs) -> Result<i32, Error> {
    if !(args.z_limit.is_finite() && args.z_limit > 0.0) {
        return Err(Error::Invalid(
            "--z-limit: expected a positive number".into(),
        ));
    }
    let settings = settings_of(
        &[
            ("spp", args.spp),
            ("threads", args.threads),
            ("seed", args.seed),
        ],
        &args.set,
    )?;
    let options = CompareOptions {
        scene: args.scene,
        settings,
        a: pairs(&args.a)?,
        b: pairs(&args.b)?,
        same_seed: args.same_seed,
        rule: Rule {
            z_limit: args.z_limit,
            ..Rule::default()
        },
    };
    let (comparison, a, b) = compare(&options, &mut |m| eprintln!("ember: {m}"))?;
    print!("{}", comparison.text());
    if let Some(dir) = &args.output {
        let json = serde_json::to_string_pretty(&comparison)
            .map_err(|e| Error::Invalid(format!("compare.json: {e}")))?;
        write_outputs(dir, &a.image, &b.image, json)?;
    }
    Ok(if comparison.agree {
        0
    } else {
        DISAGREE_EXIT_CODE
    })
}
