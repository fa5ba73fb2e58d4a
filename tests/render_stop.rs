//! Rendering stops by spp, by the time limit, or by the cancel flag
//! (Ctrl-C), and the film then holds whole passes only: a pass cut by the
//! limit or the flag is discarded, the first pass is never cut.
//! (No timing threshold is asserted: only which condition stopped it.)

mod render_support;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use ember::geometry::Ray;
use ember::integrator::{Integrator, LiSample, TraceContext};
use ember::render::{LoopOptions, ProgressMode, StopReason, prepare_scene, render};
use ember::scene::Warnings;
use render_support::crate_path;

fn run(extra: &[(&str, &str)], cancel: Option<Arc<AtomicBool>>) -> (u32, u32, u64, StopReason) {
    let path = crate_path("scenes/cornell.toml");
    let mut overrides: Vec<(String, String)> = vec![("resolution".into(), "16x16".into())];
    overrides.extend(extra.iter().map(|(k, v)| (k.to_string(), v.to_string())));
    let (scene, accel) = prepare_scene(&path, &overrides, &mut Warnings::new()).unwrap();
    let integrator = ember::integrator::build(&scene.settings).unwrap();
    let options = LoopOptions {
        progress: ProgressMode::Quiet,
        cancel,
    };
    let (film, stats) = render(&scene, accel.as_ref(), integrator.as_ref(), &options).unwrap();
    (
        film.passes(),
        stats.pass_spp,
        film.samples_per_pixel(),
        stats.stop,
    )
}

#[test]
fn spp_stops_after_the_last_pass() {
    let (passes, pass_spp, spp, stop) = run(&[("spp", "12"), ("pass_spp", "4")], None);
    assert_eq!(
        (passes, pass_spp, spp, stop),
        (3, 4, 12, StopReason::SamplesReached)
    );
    // Not a multiple: rounded up to whole passes.
    let (passes, _, spp, _) = run(&[("spp", "10"), ("pass_spp", "4")], None);
    assert_eq!((passes, spp), (3, 12));
}

#[test]
fn the_time_limit_stops_an_open_ended_render() {
    let (passes, pass_spp, spp, stop) = run(
        &[
            ("time_limit", "0.2"),
            ("spp", "100000000"),
            ("pass_spp", "1"),
        ],
        None,
    );
    assert_eq!(stop, StopReason::TimeLimit);
    assert!(passes >= 1);
    assert_eq!(spp, u64::from(passes) * u64::from(pass_spp));
}

/// An integrator that raises the cancel flag at its `at`-th sample (as
/// Ctrl-C would in the middle of a pass) and otherwise defers to `inner`.
struct CancelAt {
    inner: Box<dyn Integrator>,
    calls: AtomicU64,
    at: u64,
    flag: Arc<AtomicBool>,
}

impl Integrator for CancelAt {
    fn name(&self) -> &'static str {
        "cancel-at"
    }

    fn li(&self, ray: &Ray, cx: &mut TraceContext<'_>) -> LiSample {
        if self.calls.fetch_add(1, Ordering::SeqCst) + 1 == self.at {
            self.flag.store(true, Ordering::SeqCst);
        }
        self.inner.li(ray, cx)
    }
}

#[test]
fn a_pass_cut_by_the_flag_is_discarded_but_the_first_pass_is_kept() {
    // 64x64 = 16 tiles of 16x16; 1 spp per pass. The flag goes up in the
    // first tile of the second pass: that tile finishes, the tiles not yet
    // started are skipped, and the pass is dropped.
    let path = crate_path("scenes/cornell.toml");
    let overrides: Vec<(String, String)> =
        [("resolution", "64x64"), ("spp", "8"), ("pass_spp", "1")]
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
    let (scene, accel) = prepare_scene(&path, &overrides, &mut Warnings::new()).unwrap();
    for (at, passes_kept) in [(64 * 64 + 1, 1u32), (1, 1)] {
        let flag = Arc::new(AtomicBool::new(false));
        let integrator = CancelAt {
            inner: ember::integrator::build(&scene.settings).unwrap(),
            calls: AtomicU64::new(0),
            at,
            flag: flag.clone(),
        };
        let options = LoopOptions {
            progress: ProgressMode::Quiet,
            cancel: Some(flag),
        };
        let (film, stats) = render(&scene, accel.as_ref(), &integrator, &options).unwrap();
        assert_eq!(stats.stop, StopReason::Interrupted, "flag at sample {at}");
        assert_eq!(film.passes(), passes_kept, "flag at sample {at}");
        assert_eq!(film.samples_per_pixel(), 1);
        assert_eq!(stats.samples, 64 * 64);
        let traced = integrator.calls.load(Ordering::SeqCst);
        if at == 1 {
            // Raised in the first pass, which is never cut.
            assert_eq!((traced, stats.discarded_samples), (64 * 64, 0));
        } else {
            // At least the tile in flight was traced and then discarded,
            // and not every tile of the pass ran.
            assert_eq!(stats.discarded_samples, traced - 64 * 64);
            assert!(stats.discarded_samples >= 16 * 16, "{stats:?}");
            assert!(stats.discarded_samples < 64 * 64, "{stats:?}");
        }
    }
}

#[test]
fn the_cancel_flag_stops_after_the_current_pass() {
    let flag = Arc::new(AtomicBool::new(true));
    let (passes, _, _, stop) = run(&[("spp", "1000"), ("pass_spp", "1")], Some(flag));
    assert_eq!((passes, stop), (1, StopReason::Interrupted));
}
