//! Helpers shared by the converge and compare tests: crate paths, the
//! Mitsuba references, scratch directories, and an independent RMSE.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use ember::color::Rgb;
use ember::film::exr::read_exr;

/// A path inside the crate.
pub fn crate_path(relative: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(relative)
}

/// The Mitsuba 3 references copied into `tests/data/references` (see its
/// README), so these tests run on a fresh clone.
pub fn references() -> PathBuf {
    crate_path("tests/data/references")
}

/// An empty scratch directory named `name` under Cargo's test tmpdir.
pub fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// RGB of an EXR.
pub fn rgb(path: &Path) -> Vec<Rgb> {
    read_exr(path)
        .unwrap_or_else(|e| panic!("{e}"))
        .rgb("")
        .expect("R, G, B")
}

/// RMSE over the pixels where `mask` (first channel) > ½, computed here
/// from the files, independently of `ember::analysis`.
pub fn masked_rmse(render: &Path, reference: &Path, mask: &Path) -> f64 {
    let (t, r, m) = (rgb(render), rgb(reference), rgb(mask));
    assert_eq!(t.len(), r.len());
    let (mut sum, mut n) = (0.0f64, 0usize);
    for i in 0..t.len() {
        if m[i].r > 0.5 {
            for c in 0..3 {
                let d = f64::from(t[i][c]) - f64::from(r[i][c]);
                sum += d * d;
                n += 1;
            }
        }
    }
    (sum / n as f64).sqrt()
}
