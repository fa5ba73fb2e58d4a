//! Renders in-process for the analysis commands: a scene prepared once per
//! combination of settings (load, accelerator build, defaults), then
//! rendered as often as the experiment needs with per-render settings
//! (spp, seed, time limit) applied on top.

use std::path::Path;
use std::time::Duration;

use crate::Error;
use crate::accel::Accel;
use crate::film::FilmImage;
use crate::integrator;
use crate::render::{LoopOptions, ProgressMode, RenderStats, Settings, prepare_scene, render};
use crate::sampler::hash::mix64;
use crate::scene::{Scene, Warnings};

/// A scene ready to render: the accelerator is built once.
pub struct Prepared {
    scene: Scene,
    base: Settings,
    accel: Box<dyn Accel>,
    /// Accelerator build time.
    pub build_time: Duration,
}

/// One finished render.
#[derive(Clone, Debug)]
pub struct Rendered {
    /// The image and its per-pixel variance.
    pub image: FilmImage,
    /// What the render loop did.
    pub stats: RenderStats,
    /// The settings it ran with.
    pub settings: Settings,
}

impl Prepared {
    /// Loads `scene` with `overrides` (setting keys and values) and builds
    /// its accelerator; `notify` receives the scene's warnings.
    pub fn new(
        scene: &Path,
        overrides: &[(String, String)],
        notify: &mut dyn FnMut(&str),
    ) -> Result<Prepared, Error> {
        let mut warnings = Warnings::new();
        let result = prepare_scene(scene, overrides, &mut warnings);
        for w in warnings.messages() {
            notify(w);
        }
        let (scene, accel) = result?;
        Ok(Prepared {
            base: scene.settings.clone(),
            build_time: accel.stats().build_time,
            scene,
            accel,
        })
    }

    /// The settings every render starts from.
    pub fn settings(&self) -> &Settings {
        &self.base
    }

    /// The accelerator's name.
    pub fn backend(&self) -> String {
        self.accel.backend().to_string()
    }

    /// Renders with `extra` settings over the prepared ones, quietly.
    pub fn render(&mut self, extra: &[(&str, String)]) -> Result<Rendered, Error> {
        let mut settings = self.base.clone();
        for (k, v) in extra {
            settings
                .set(k, v)
                .map_err(|e| Error::Invalid(e.to_string()))?;
        }
        self.scene.settings = settings.clone();
        let integrator = integrator::build(&settings)?;
        let options = LoopOptions {
            progress: ProgressMode::Quiet,
            cancel: None,
        };
        let (film, stats) = render(
            &self.scene,
            self.accel.as_ref(),
            integrator.as_ref(),
            &options,
        )?;
        Ok(Rendered {
            image: film.image(),
            stats,
            settings,
        })
    }
}

/// The seed of repeat `repeat` at budget level `level` of an experiment
/// whose base seed is `base`: distinct for every (level, repeat), so
/// renders at different spp do not share samples, and the same across
/// combinations (common random numbers for paired comparisons).
pub fn run_seed(base: u64, level: usize, repeat: u32) -> u64 {
    mix64(base ^ mix64(((level as u64) << 32) | u64::from(repeat)).wrapping_add(1))
}

/// The seed of a reference rendered for an experiment with base seed
/// `base`: unrelated to every [`run_seed`], so the reference's noise is
/// independent of the renders it judges.
pub fn reference_seed(base: u64) -> u64 {
    mix64(base ^ 0x5245_4645_5245_4e43)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_are_distinct() {
        let mut seen = std::collections::HashSet::new();
        for level in 0..8 {
            for repeat in 0..8 {
                assert!(seen.insert(run_seed(3, level, repeat)));
            }
        }
        assert!(seen.insert(reference_seed(3)));
    }
}
