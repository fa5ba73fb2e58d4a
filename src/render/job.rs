//! One `ember render`, as a library call: load the scene, apply the
//! command line's settings, build the accelerator, complete the defaults,
//! render, write the EXR and the PNG preview, summarize.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use super::{LoopOptions, ProgressMode, RenderStats, render};
use crate::Error;
use crate::accel::{self, Accel, AccelOptions, Backend};
use crate::film::FilmImage;
use crate::film::exr::write_exr;
use crate::film::png::write_png;
use crate::integrator;
use crate::scene::{Scene, Warnings, build_scene, framing, load_desc};

/// Where the PNG preview goes.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum PngOutput {
    /// Beside the EXR, same name with `.png`.
    #[default]
    Beside,
    /// This path.
    Path(PathBuf),
    /// No preview.
    None,
}

/// What to render and where to write it.
#[derive(Clone, Debug, Default)]
pub struct RenderJob {
    /// The scene file (`.toml`) or model (`.obj`).
    pub scene: PathBuf,
    /// `key = value` settings applied over the scene file's `[render]`.
    pub settings: Vec<(String, String)>,
    /// The EXR path (`None` = the scene's name with `.exr`, in the current
    /// directory).
    pub output: Option<PathBuf>,
    /// The PNG preview.
    pub png: PngOutput,
    /// Progress display.
    pub progress: ProgressMode,
    /// Stop flag (Ctrl-C).
    pub cancel: Option<Arc<AtomicBool>>,
}

/// What a finished job produced.
#[derive(Clone, Debug)]
pub struct RenderOutcome {
    /// The EXR written.
    pub exr: PathBuf,
    /// The PNG written, if any.
    pub png: Option<PathBuf>,
    /// Loop statistics.
    pub stats: RenderStats,
    /// The accelerator used.
    pub backend: Backend,
    /// Its build time.
    pub build_time: Duration,
    /// The image (with variance and AOVs).
    pub image: FilmImage,
}

fn per_second(n: u64, d: Duration) -> String {
    let r = n as f64 / d.as_secs_f64().max(1e-9);
    if r >= 1e6 {
        format!("{:.2} M", r / 1e6)
    } else {
        format!("{:.1} k", r / 1e3)
    }
}

/// "16 passes of 4", or for adaptive passes "12 passes: 1 + 10×16 + 8 + 2".
pub fn describe_passes(sizes: &[u32]) -> String {
    let Some(&first) = sizes.first() else {
        return "no passes".into();
    };
    if sizes.iter().all(|&n| n == first) {
        return format!("{} passes of {first}", sizes.len());
    }
    let mut runs: Vec<(u32, usize)> = Vec::new();
    for &n in sizes {
        match runs.last_mut() {
            Some((m, count)) if *m == n => *count += 1,
            _ => runs.push((n, 1)),
        }
    }
    let parts: Vec<String> = runs
        .iter()
        .map(|&(n, count)| match count {
            1 => n.to_string(),
            _ => format!("{count}×{n}"),
        })
        .collect();
    format!("{} passes: {}", sizes.len(), parts.join(" + "))
}

impl RenderOutcome {
    /// The closing summary: wall time, samples/s, rays/s by kind,
    /// accelerator and build time, rejected samples.
    pub fn summary(&self) -> String {
        let s = &self.stats;
        let mut text = format!(
            "wrote {}{}\n  {} x {} px, {} spp ({}), {:.3} s wall, {} threads, stopped: {:?}{}\n",
            self.exr.display(),
            self.png
                .as_ref()
                .map_or(String::new(), |p| format!(" and {}", p.display())),
            self.image.width,
            self.image.height,
            s.spp,
            describe_passes(&s.pass_sizes),
            s.wall.as_secs_f64(),
            s.threads,
            s.stop,
            s.estimated_error.map_or(String::new(), |e| format!(
                " (estimated relative error {e:.2e})"
            )),
        );
        text += &format!(
            "  {} samples/s; {} rays/s (camera {}, bounce {}, shadow {})\n",
            per_second(s.samples, s.wall),
            per_second(s.rays.total(), s.wall),
            per_second(s.rays.camera, s.wall),
            per_second(s.rays.bounce, s.wall),
            per_second(s.rays.shadow, s.wall),
        );
        text += &format!(
            "  accelerator {} (built in {:.1} ms); rejected samples {}",
            self.backend,
            self.build_time.as_secs_f64() * 1e3,
            s.rejected
        );
        if let Some(a) = &s.adaptive {
            text += &format!(
                "\n  adaptive: a pilot of {} spp, then {}–{} spp per pixel",
                a.pilot_spp, a.min_spp, a.max_spp
            );
        }
        if s.discarded_samples > 0 {
            text += &format!(
                "\n  a pass cut at the stop was discarded ({} samples traced, not in the image)",
                s.discarded_samples
            );
        }
        text
    }
}

/// Loads `path` and builds its scene with `overrides` applied over the
/// file's settings (the same keys as [`super::Settings::set`]).
pub fn load_scene(
    path: &Path,
    overrides: &[(String, String)],
    warnings: &mut Warnings,
) -> Result<Scene, Error> {
    let desc = load_desc(path)?;
    let mut settings = desc.settings.clone();
    for (k, v) in overrides {
        settings
            .set(k, v)
            .map_err(|e| Error::Invalid(e.to_string()))?;
    }
    Ok(build_scene(desc, settings, warnings)?)
}

/// Loads the scene, builds its accelerator and completes its defaults
/// (automatic camera, default lights).
pub fn prepare_scene(
    path: &Path,
    overrides: &[(String, String)],
    warnings: &mut Warnings,
) -> Result<(Scene, Box<dyn Accel>), Error> {
    let mut scene = load_scene(path, overrides, warnings)?;
    let options = AccelOptions {
        backend: scene.settings.accel,
        threads: (scene.settings.threads > 0).then_some(scene.settings.threads),
        ..AccelOptions::default()
    };
    let accel = accel::build(scene.geometry.clone(), &options)?;
    framing::complete_defaults(&mut scene, accel.as_ref(), warnings);
    Ok((scene, accel))
}

/// Runs `job`; `notify` receives each warning as soon as it is known.
pub fn run_job(job: &RenderJob, notify: &mut dyn FnMut(&str)) -> Result<RenderOutcome, Error> {
    let mut warnings = Warnings::new();
    let result = prepare_scene(&job.scene, &job.settings, &mut warnings);
    for w in warnings.messages() {
        notify(w);
    }
    let (scene, accel) = result?;
    let settings = &scene.settings;
    let pass_spp = settings.pass_spp();
    let fixed_passes = settings.time_limit.is_none();
    if let Some(t) = settings
        .target_spp()
        .filter(|t| fixed_passes && t % pass_spp != 0)
    {
        notify(&format!(
            "spp {t} is not a multiple of the pass size {pass_spp}: rendering {} spp",
            t.div_ceil(pass_spp) * pass_spp
        ));
    }
    if !accel::embree_available() && settings.accel == accel::BackendChoice::Auto {
        notify("this ember was built without Embree: using the built-in BVH");
    }
    let integrator = integrator::build(settings)?;
    let options = LoopOptions {
        progress: job.progress,
        cancel: job.cancel.clone(),
    };
    let (film, stats) = render(&scene, accel.as_ref(), integrator.as_ref(), &options)?;
    let image = film.image();
    let exr = job
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("{}.exr", scene.desc.name)));
    let attributes: Vec<(String, String)> = [
        ("version", env!("CARGO_PKG_VERSION").to_string()),
        ("scene", scene.desc.file.display().to_string()),
        ("seed", settings.seed.to_string()),
        ("spp", film.samples_per_pixel().to_string()),
        ("passes", film.passes().to_string()),
        ("pass_spp", describe_passes(&stats.pass_sizes)),
        ("stop", format!("{:?}", stats.stop)),
        ("integrator", integrator.name().to_string()),
        ("sampler", settings.sampler.to_string()),
        ("accelerator", accel.backend().to_string()),
        (
            "filter",
            format!("{} {}", film.filter().kind(), film.filter().radius()),
        ),
        ("estimator", film.estimator().to_string()),
        (
            "max_depth",
            settings.value_text("max_depth").unwrap_or_default(),
        ),
        ("render_time_s", format!("{:.6}", stats.wall.as_secs_f64())),
        ("rejected_samples", film.rejected().to_string()),
        ("discarded_samples", stats.discarded_samples.to_string()),
        (
            "adaptive",
            stats.adaptive.map_or("off".into(), |a| {
                format!(
                    "pilot {} spp, {}-{} spp per pixel",
                    a.pilot_spp, a.min_spp, a.max_spp
                )
            }),
        ),
        (
            "resolution",
            format!("{}x{}", settings.resolution.0, settings.resolution.1),
        ),
        ("window", format!("{:?}", film.window())),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect();
    write_exr(&exr, &image, &attributes, settings.aovs.samples)?;
    let png = match &job.png {
        PngOutput::Beside => Some(exr.with_extension("png")),
        PngOutput::Path(p) => Some(p.clone()),
        PngOutput::None => None,
    };
    if let Some(p) = &png {
        write_png(p, &image.rgb, image.width, image.height, settings.exposure)?;
    }
    Ok(RenderOutcome {
        exr,
        png,
        stats,
        backend: accel.backend(),
        build_time: accel.stats().build_time,
        image,
    })
}
