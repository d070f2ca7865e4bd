//! Run-time checks of the media's promises, compiled in with the `debug-checks` feature.
//!
//! With the feature on, every lookup made by the tracking walk is compared with the majorant
//! of its piece; a lookup above it (a majorant that does not bound, the known cause of bias
//! in delta tracking) is counted in a process-wide counter, read with
//! [`majorant_violations`]. Without the feature the check compiles to nothing.

use crate::medium::MajorantSegment;

#[cfg(feature = "debug-checks")]
static VIOLATIONS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// Count a lookup whose `mu_t` exceeds its piece's majorant (feature `debug-checks`).
#[inline(always)]
pub(crate) fn check_majorant(mu_t: f32, segment: &MajorantSegment) {
    #[cfg(feature = "debug-checks")]
    if mu_t > segment.majorant {
        VIOLATIONS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    }
    #[cfg(not(feature = "debug-checks"))]
    let _ = (mu_t, segment);
}

/// Counts a lookup above the point majorant it was tested against (with the `debug-checks`
/// feature; nothing otherwise), among [`majorant_violations`].
#[inline(always)]
pub(crate) fn check_point_majorant(mu_t: f32, bound: f32) {
    #[cfg(feature = "debug-checks")]
    if mu_t > bound {
        VIOLATIONS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    }
    #[cfg(not(feature = "debug-checks"))]
    let _ = (mu_t, bound);
}

/// How many lookups so far exceeded their piece's majorant (always `0` without the
/// `debug-checks` feature).
pub fn majorant_violations() -> u64 {
    #[cfg(feature = "debug-checks")]
    {
        VIOLATIONS.load(std::sync::atomic::Ordering::Relaxed)
    }
    #[cfg(not(feature = "debug-checks"))]
    {
        0
    }
}

/// Reset the counter of [`majorant_violations`] to zero.
pub fn reset_majorant_violations() {
    #[cfg(feature = "debug-checks")]
    VIOLATIONS.store(0, std::sync::atomic::Ordering::Relaxed);
}
