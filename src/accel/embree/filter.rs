//! The ray filter in front of Embree: rays that fail [`Ray::is_valid`] must
//! never reach it (Debian's build has no invalid-ray protection), and the
//! check must cost little next to an Embree query.

use crate::accel::AccelError;
use crate::geometry::Ray;

/// Rays checked once to all pass [`Ray::is_valid`], so the native loops can
/// hand them to Embree without a check inside the timed call.
#[derive(Clone, Copy, Debug)]
pub struct TraceableRays<'a>(&'a [Ray]);

impl<'a> TraceableRays<'a> {
    /// `rays` if every one is valid, else the index of the first invalid one.
    pub fn new(rays: &'a [Ray]) -> Result<Self, usize> {
        if all_traceable(rays) {
            return Ok(TraceableRays(rays));
        }
        Err(rays.iter().position(|r| !is_traceable(r)).unwrap_or(0))
    }

    /// The rays.
    pub fn rays(&self) -> &'a [Ray] {
        self.0
    }

    /// The rays in `range` (still all valid). Panics if `range` is out of
    /// bounds, as slicing does.
    pub fn slice(&self, range: std::ops::Range<usize>) -> TraceableRays<'a> {
        TraceableRays(&self.0[range])
    }

    /// Number of rays.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// Whether there are no rays.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
}

/// Calls `f(range, valid)` for each maximal run of rays that are all valid
/// or all invalid, in order: the batch filter that keeps invalid rays away
/// from Embree at one `is_valid` per ray.
pub(super) fn for_each_run(
    rays: &[Ray],
    mut f: impl FnMut(std::ops::Range<usize>, bool) -> Result<(), AccelError>,
) -> Result<(), AccelError> {
    if all_traceable(rays) {
        return f(0..rays.len(), true);
    }
    let mut start = 0;
    while start < rays.len() {
        let valid = is_traceable(&rays[start]);
        let end = rays[start + 1..]
            .iter()
            .position(|r| is_traceable(r) != valid)
            .map_or(rays.len(), |k| start + 1 + k);
        f(start..end, valid)?;
        start = end;
    }
    Ok(())
}

/// [`Ray::is_valid`] (computed on the bit patterns without branches; its
/// equality with the floating-point definition is tested in `ray.rs`).
#[inline(always)]
pub(super) fn is_traceable(ray: &Ray) -> bool {
    ray.is_valid()
}

/// [`is_traceable`] for a single ray that was usually written field by
/// field just before the call (a bounce or shadow ray).
///
/// `Ray::is_valid` vectorizes into two 16-byte loads of the ray. A load
/// that spans several smaller stores still in the store buffer cannot be
/// forwarded from them and waits until they reach the cache, which was a
/// third of the time of the single-ray calls in a profile of the path
/// tracer. So the eight fields are read one by one (volatile, so the
/// compiler cannot merge the reads back); the check then runs on registers.
#[inline(always)]
pub(super) fn is_traceable_fresh(ray: &Ray) -> bool {
    let field = |x: &f32| {
        // SAFETY: `x` is a field of a live `&Ray`: valid for reads and
        // aligned; a volatile read of a plain f32 has no other effect.
        unsafe { std::ptr::read_volatile(x) }
    };
    let copy = Ray {
        o: glam::Vec3::new(field(&ray.o.x), field(&ray.o.y), field(&ray.o.z)),
        tnear: field(&ray.tnear),
        d: glam::Vec3::new(field(&ray.d.x), field(&ray.d.y), field(&ray.d.z)),
        tfar: field(&ray.tfar),
    };
    copy.is_valid()
}

/// Whether every ray of `rays` passes [`is_traceable`]: a fold without early
/// exit or branches, which the compiler pipelines across rays (the common
/// case of a batch, checked before the slower run splitting).
#[inline]
fn all_traceable(rays: &[Ray]) -> bool {
    rays.iter().fold(true, |ok, ray| ok & is_traceable(ray))
}
