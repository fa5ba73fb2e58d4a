//! Where `converge` gets its reference: an EXR the user names, or a
//! high-spp render of the scene itself, cached in the report directory.
//!
//! A reference file's RGB is its `R`, `G`, `B` channels; its variance is,
//! in order of preference, the file `--reference-variance` names, the
//! file's own `variance.*` layer (ember's EXR), or a sibling
//! `<name>_var.exr` (the Mitsuba references' `reference_var.exr`). A mask
//! EXR keeps the pixels whose first channel is above ½ (the references'
//! `analytic_mask.exr`).
//!
//! A rendered reference uses the experiment's base settings (the scene
//! file and `--set`, none of the `--vary` values) with `clamp` off, at
//! `--reference-spp`, and a seed unrelated to every render it judges. It
//! is written to `<report>/reference.exr` with a key (a hash of the scene
//! file's bytes, those settings and the ember version) in its header, and
//! reused while the key matches.

use std::path::{Path, PathBuf};

use super::image_error::ReferenceImage;
use super::runner::{Prepared, reference_seed};
use crate::Error;
use crate::color::Rgb;
use crate::film::FilmImage;
use crate::film::exr::{read_exr, write_exr};
use crate::sampler::hash::{hash2, mix64};

/// File name of the cached reference in the report directory.
pub const CACHED_REFERENCE: &str = "reference.exr";

/// EXR attribute (without the `ember/` prefix) holding the cache key.
const KEY_ATTRIBUTE: &str = "reference_key";

/// Where the reference came from.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ReferenceSource {
    /// A file the user gave.
    File {
        /// Its path.
        path: PathBuf,
    },
    /// A render cached by an earlier run.
    Cached {
        /// Its path.
        path: PathBuf,
        /// Its spp.
        spp: u32,
    },
    /// Rendered by this run.
    Rendered {
        /// Where it was written.
        path: PathBuf,
        /// Its spp.
        spp: u32,
        /// Render time in seconds.
        seconds: f64,
    },
}

/// Loads a reference EXR (see the module documentation for the variance
/// and mask rules).
pub fn load_reference(
    path: &Path,
    variance: Option<&Path>,
    mask: Option<&Path>,
) -> Result<ReferenceImage, Error> {
    let exr = read_exr(path)?;
    let rgb = exr
        .rgb("")
        .ok_or_else(|| Error::Invalid(format!("{}: no R, G, B channels", path.display())))?;
    let sibling = path.with_file_name(format!(
        "{}_var.exr",
        path.file_stem().unwrap_or_default().to_string_lossy()
    ));
    let variance = match variance {
        Some(v) => Some(read_rgb_of_size(v, exr.width, exr.height)?),
        None => match exr.rgb("variance.") {
            Some(v) => Some(v),
            None if sibling.is_file() => Some(read_rgb_of_size(&sibling, exr.width, exr.height)?),
            None => None,
        },
    };
    let mask = match mask {
        Some(m) => {
            let image = read_exr(m)?;
            check_size(m, image.width, image.height, exr.width, exr.height)?;
            let first = ["R", "Y", "A"]
                .iter()
                .find_map(|c| image.channels.get(*c))
                .or_else(|| image.channels.values().next())
                .ok_or_else(|| Error::Invalid(format!("{}: no channels", m.display())))?;
            Some(first.iter().map(|&v| v > 0.5).collect())
        }
        None => None,
    };
    Ok(ReferenceImage {
        width: exr.width,
        height: exr.height,
        rgb,
        variance,
        mask,
    })
}

fn check_size(path: &Path, w: usize, h: usize, want_w: usize, want_h: usize) -> Result<(), Error> {
    if (w, h) != (want_w, want_h) {
        return Err(Error::Invalid(format!(
            "{}: {w}x{h}, but the reference is {want_w}x{want_h}",
            path.display()
        )));
    }
    Ok(())
}

fn read_rgb_of_size(path: &Path, w: usize, h: usize) -> Result<Vec<Rgb>, Error> {
    let exr = read_exr(path)?;
    check_size(path, exr.width, exr.height, w, h)?;
    exr.rgb("")
        .ok_or_else(|| Error::Invalid(format!("{}: no R, G, B channels", path.display())))
}

/// The cache key of a reference of `scene` with `overrides` at `spp`.
pub fn reference_key(
    scene: &Path,
    overrides: &[(String, String)],
    spp: u32,
) -> Result<String, Error> {
    let bytes = std::fs::read(scene).map_err(|source| Error::Io {
        path: scene.to_path_buf(),
        source,
    })?;
    let mut h = mix64(u64::from(spp));
    let mut feed = |data: &[u8]| {
        for chunk in data.chunks(8) {
            let mut word = [0u8; 8];
            word[..chunk.len()].copy_from_slice(chunk);
            h = hash2(h, u64::from_le_bytes(word));
        }
        h = hash2(h, data.len() as u64);
    };
    feed(&bytes);
    for (k, v) in overrides {
        feed(k.as_bytes());
        feed(v.as_bytes());
    }
    feed(env!("CARGO_PKG_VERSION").as_bytes());
    Ok(format!("{h:016x}"))
}

fn as_reference(image: FilmImage) -> ReferenceImage {
    ReferenceImage {
        width: image.width,
        height: image.height,
        rgb: image.rgb,
        variance: image.variance,
        mask: None,
    }
}

/// The cached reference in `dir` if its key matches, else a new render of
/// `scene` with `overrides` at `spp` (written to `dir`). `notify` hears
/// which, and how long the render took.
pub fn cached_or_rendered(
    dir: &Path,
    scene: &Path,
    overrides: &[(String, String)],
    spp: u32,
    notify: &mut dyn FnMut(&str),
) -> Result<(ReferenceImage, ReferenceSource), Error> {
    let key = reference_key(scene, overrides, spp)?;
    let path = dir.join(CACHED_REFERENCE);
    if path.is_file() {
        let exr = read_exr(&path)?;
        if exr.attributes.get(&format!("ember/{KEY_ATTRIBUTE}")) == Some(&key) {
            notify(&format!(
                "using the cached reference {} ({spp} spp, key {key})",
                path.display()
            ));
            let reference = load_reference(&path, None, None)?;
            return Ok((reference, ReferenceSource::Cached { path, spp }));
        }
    }
    notify(&format!(
        "no reference given: rendering one at {spp} spp (clamp off) into {}",
        path.display()
    ));
    let mut prepared = Prepared::new(scene, overrides, notify)?;
    let seed = reference_seed(prepared.settings().seed);
    let rendered = prepared.render(&[
        ("spp", spp.to_string()),
        ("seed", seed.to_string()),
        ("clamp", "0".into()),
    ])?;
    let seconds = rendered.stats.wall.as_secs_f64();
    let attributes = vec![
        (KEY_ATTRIBUTE.to_string(), key),
        ("scene".into(), scene.display().to_string()),
        ("spp".into(), rendered.stats.spp.to_string()),
        ("seed".into(), seed.to_string()),
        ("render_time_s".into(), format!("{seconds:.6}")),
        ("settings".into(), rendered.settings.to_string()),
    ];
    write_exr(&path, &rendered.image, &attributes, false)?;
    notify(&format!("reference rendered in {seconds:.1} s"));
    Ok((
        as_reference(rendered.image),
        ReferenceSource::Rendered { path, spp, seconds },
    ))
}
