//! Counting the cost of an estimate in lookups, the unit the literature compares at.
//!
//! [`Counting`] wraps any [`Medium`] and counts, separately, coefficient lookups
//! ([`Medium::coefficients`], the cost unit), majorant queries ([`Medium::majorants`] calls) and
//! the majorant pieces those queries yield (for a majorant grid, one per DDA cell the walk
//! entered). Counts in lookups are independent of the machine and its noise, so they compare
//! estimators exactly where nanoseconds only compare them roughly.

use crate::Ray;
use crate::medium::{
    Coarseness, Coefficients, Coefficients4, LookupLine, MajorantSegment, Medium, OpticalDepth,
    Points4,
};
use glam::Vec3;
use std::fmt;
use std::ops::{Add, Sub};
use std::sync::atomic::{AtomicU64, Ordering};

/// A [`Medium`] wrapper that counts lookups, majorant queries and majorant pieces, and
/// otherwise forwards everything to the medium inside (including [`OpticalDepth`] when the
/// inner medium has it, whose closed forms are *not* counted: they are not lookups).
///
/// Counters are [`AtomicU64`]s updated with `Ordering::Relaxed`, so one wrapper may be shared
/// by threads and no count is lost. **Cost**: every lookup pays one atomic read-modify-write
/// (`lock xadd` on x86-64, some 5 to 10 ns uncontended, far more when several threads hammer
/// the same cache line). Pieces are counted in a plain integer inside the majorant iterator
/// and added once when it is dropped, so a query costs two atomic operations whatever its
/// length. Time estimators on the bare medium and count them on the wrapper (with the same
/// seed both runs make the same lookups); for parallel counting give each thread its own
/// wrapper around a shared reference, `Counting::new(&medium)` (`&M` is a [`Medium`] too).
///
/// Two modes, by the `BATCHED` parameter: [`Counting::new`] (`BATCHED = false`, the default)
/// turns the walk's vectorised lookup off, so the counts are exactly the lookups an estimator
/// uses (the unit the literature compares); [`Counting::batched`] keeps it on (the same
/// estimates and nearly the speed of the bare medium, one atomic add per four lookups),
/// counting the lookups evaluated, for a renderer that wants its cost in production.
///
/// Per-estimate counts: [`Counting::take`] returns the counts so far and resets them, or
/// difference two [`Counting::counts`] snapshots ([`LookupCounts`] subtracts).
///
/// ```
/// use glam::Vec3;
/// use volumetrics::counting::Counting;
/// use volumetrics::medium::Homogeneous;
/// use volumetrics::transmittance::{Analytic, RatioTracking, TransmittanceEstimator};
/// use volumetrics::{Aabb, Ray};
///
/// let medium = Counting::new(Homogeneous::bounded(0.5, 1.5, Aabb::UNIT).unwrap());
/// let ray = Ray::new(Vec3::new(0.5, 0.5, -1.0), Vec3::Z).unwrap();
/// let mut rng = rand_pcg::Pcg64Mcg::new(1);
/// let n = 10_000;
/// for _ in 0..n {
///     RatioTracking::without_roulette().transmittance(&medium, &ray, 3.0, &mut rng);
/// }
/// // With the tight majorant mu_bar = mu_t = 2 the first tentative collision has factor 0
/// // and ends the walk: one lookup with probability p = 1 - exp(-2), else none.
/// let per_estimate = medium.lookups() as f64 / n as f64;
/// let p = 1.0 - (-2.0f64).exp();
/// assert!((per_estimate - p).abs() < 4.0 * (p * (1.0 - p) / n as f64).sqrt());
/// assert_eq!(medium.counts().majorant_queries, n);
///
/// // The closed form is no lookup.
/// medium.reset();
/// let t = Analytic.transmittance(&medium, &ray, 3.0, &mut rng);
/// assert!((t - (-2.0f32).exp()).abs() < 1e-6);
/// assert_eq!(medium.take().lookups, 0);
/// ```
pub struct Counting<M, const BATCHED: bool = false> {
    inner: M,
    lookups: AtomicU64,
    majorant_queries: AtomicU64,
    segments: AtomicU64,
}

/// A snapshot of a [`Counting`] wrapper's counters.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct LookupCounts {
    /// Calls of [`Medium::coefficients`]: the cost unit.
    pub lookups: u64,
    /// Calls of [`Medium::majorants`].
    pub majorant_queries: u64,
    /// Majorant pieces the queries yielded and the walk consumed (DDA cell steps, for a
    /// majorant grid).
    pub segments: u64,
}

impl Add for LookupCounts {
    type Output = LookupCounts;

    #[inline]
    fn add(self, rhs: LookupCounts) -> LookupCounts {
        LookupCounts {
            lookups: self.lookups + rhs.lookups,
            majorant_queries: self.majorant_queries + rhs.majorant_queries,
            segments: self.segments + rhs.segments,
        }
    }
}

impl Sub for LookupCounts {
    type Output = LookupCounts;

    /// The counts made between two snapshots, `later - earlier` (saturating at `0`, which
    /// only a [`Counting::reset`] in between can cause).
    #[inline]
    fn sub(self, rhs: LookupCounts) -> LookupCounts {
        LookupCounts {
            lookups: self.lookups.saturating_sub(rhs.lookups),
            majorant_queries: self.majorant_queries.saturating_sub(rhs.majorant_queries),
            segments: self.segments.saturating_sub(rhs.segments),
        }
    }
}

impl<M> Counting<M> {
    /// Wrap `inner` with all counters at zero; the walk does not batch on it, so its
    /// lookups are exactly those an estimator uses.
    pub fn new(inner: M) -> Self {
        Self::wrap(inner)
    }
}

impl<M> Counting<M, true> {
    /// Wrap `inner` with all counters at zero, **keeping its vectorised lookup**
    /// ([`Medium::VECTORISED_LOOKUP`]): the counter for production renders. The walk then
    /// batches as on the bare medium (the same draws, the same estimates bit for bit, the
    /// same speed but for the counting), and pays one atomic add per four-lane lookup
    /// instead of one per lookup. What it counts is the lookups *evaluated*: a batch may
    /// evaluate up to seven lanes past the collision where a tracker stops, so the count is
    /// at or above the lookups the estimator used (the exact count is [`Counting::new`]'s).
    ///
    /// ```
    /// use glam::Vec3;
    /// use volumetrics::counting::Counting;
    /// use volumetrics::transmittance::{RatioTracking, TransmittanceEstimator};
    /// use volumetrics::{scenes, Ray};
    ///
    /// let cloud = scenes::smooth_cloud(32);
    /// let counted = Counting::batched(&cloud);
    /// let ray = Ray::new(Vec3::new(-0.5, 0.45, 0.5), Vec3::X).unwrap();
    /// let (mut a, mut b) = (rand_pcg::Pcg64Mcg::new(3), rand_pcg::Pcg64Mcg::new(3));
    /// for _ in 0..100 {
    ///     let bare = RatioTracking::default().transmittance(&cloud, &ray, 3.0, &mut a);
    ///     assert_eq!(RatioTracking::default().transmittance(&counted, &ray, 3.0, &mut b), bare);
    /// }
    /// assert!(counted.lookups() > 0);
    /// ```
    pub fn batched(inner: M) -> Self {
        Self::wrap(inner)
    }
}

impl<M, const BATCHED: bool> Counting<M, BATCHED> {
    /// A single-piece answer counted as a query of the iterator that yields the same piece.
    #[inline]
    fn count_single(
        &self,
        single: Option<Option<MajorantSegment>>,
    ) -> Option<Option<MajorantSegment>> {
        if let Some(piece) = single {
            self.majorant_queries.fetch_add(1, Ordering::Relaxed);
            if piece.is_some() {
                self.segments.fetch_add(1, Ordering::Relaxed);
            }
        }
        single
    }

    fn wrap(inner: M) -> Self {
        Self {
            inner,
            lookups: AtomicU64::new(0),
            majorant_queries: AtomicU64::new(0),
            segments: AtomicU64::new(0),
        }
    }

    /// The medium inside.
    #[inline]
    pub fn inner(&self) -> &M {
        &self.inner
    }

    /// Unwrap the medium.
    pub fn into_inner(self) -> M {
        self.inner
    }

    /// Lookups counted so far.
    #[inline]
    pub fn lookups(&self) -> u64 {
        self.lookups.load(Ordering::Relaxed)
    }

    /// Majorant queries counted so far.
    #[inline]
    pub fn majorant_queries(&self) -> u64 {
        self.majorant_queries.load(Ordering::Relaxed)
    }

    /// Majorant pieces counted so far.
    #[inline]
    pub fn segments(&self) -> u64 {
        self.segments.load(Ordering::Relaxed)
    }

    /// All counters at once (each read atomically; not one atomic snapshot of all three
    /// while other threads are counting).
    #[inline]
    pub fn counts(&self) -> LookupCounts {
        LookupCounts {
            lookups: self.lookups(),
            majorant_queries: self.majorant_queries(),
            segments: self.segments(),
        }
    }

    /// Set every counter to zero.
    pub fn reset(&self) {
        self.take();
    }

    /// The counts so far, resetting every counter to zero: call it after each estimate for
    /// per-estimate counts. Counts made by other threads meanwhile go to whichever call
    /// takes them; none is lost or taken twice.
    #[inline]
    pub fn take(&self) -> LookupCounts {
        LookupCounts {
            lookups: self.lookups.swap(0, Ordering::Relaxed),
            majorant_queries: self.majorant_queries.swap(0, Ordering::Relaxed),
            segments: self.segments.swap(0, Ordering::Relaxed),
        }
    }
}

impl<M: fmt::Debug, const BATCHED: bool> fmt::Debug for Counting<M, BATCHED> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Counting")
            .field("inner", &self.inner)
            .field("counts", &self.counts())
            .finish()
    }
}

/// The majorant iterator of a [`Counting`] medium: forwards the inner pieces and counts them,
/// adding the count to the wrapper's total when dropped.
pub struct CountedMajorants<'a, I> {
    inner: I,
    yielded: u64,
    total: &'a AtomicU64,
}

impl<I: Iterator<Item = MajorantSegment>> Iterator for CountedMajorants<'_, I> {
    type Item = MajorantSegment;

    #[inline]
    fn next(&mut self) -> Option<MajorantSegment> {
        let segment = self.inner.next()?;
        self.yielded += 1;
        Some(segment)
    }

    #[inline]
    fn size_hint(&self) -> (usize, Option<usize>) {
        self.inner.size_hint()
    }
}

impl<I> Drop for CountedMajorants<'_, I> {
    #[inline]
    fn drop(&mut self) {
        if self.yielded > 0 {
            self.total.fetch_add(self.yielded, Ordering::Relaxed);
        }
    }
}

impl<I> fmt::Debug for CountedMajorants<'_, I> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("CountedMajorants")
            .field("yielded", &self.yielded)
            .finish_non_exhaustive()
    }
}

impl<M: Medium, const BATCHED: bool> Medium for Counting<M, BATCHED> {
    type Majorants<'a>
        = CountedMajorants<'a, M::Majorants<'a>>
    where
        Self: 'a;

    /// The inner medium's for [`Counting::batched`], `false` for [`Counting::new`].
    const VECTORISED_LOOKUP: bool = BATCHED && M::VECTORISED_LOOKUP;

    /// The inner medium's.
    const LOOKS_UP_IN_WORLD: bool = M::LOOKS_UP_IN_WORLD;

    /// One lookup: counted, then forwarded.
    #[inline]
    fn coefficients(&self, p: Vec3) -> Coefficients {
        self.lookups.fetch_add(1, Ordering::Relaxed);
        self.inner.coefficients(p)
    }

    /// `lanes` lookups: counted (one atomic add), then forwarded. (The walk does not batch on
    /// a [`Counting::new`] medium, whose `VECTORISED_LOOKUP` is `false`: its counts are the
    /// lookups an estimator uses; on a [`Counting::batched`] one it does.)
    #[inline]
    fn coefficients_x4(&self, points: &Points4, lanes: usize) -> Coefficients4 {
        self.lookups.fetch_add(lanes as u64, Ordering::Relaxed);
        self.inner.coefficients_x4(points, lanes)
    }

    /// Forwarded, not counted (emission is not an extinction lookup).
    #[inline]
    fn emission(&self, p: Vec3) -> f32 {
        self.inner.emission(p)
    }

    /// One majorant query: counted, and its pieces counted as they are consumed.
    #[inline]
    fn majorants(&self, ray: &Ray, t_min: f32, t_max: f32) -> Self::Majorants<'_> {
        self.majorant_queries.fetch_add(1, Ordering::Relaxed);
        CountedMajorants {
            inner: self.inner.majorants(ray, t_min, t_max),
            yielded: 0,
            total: &self.segments,
        }
    }

    /// One majorant query: counted, with its one piece, as [`Medium::majorants`] is (the
    /// walk then takes the same path, and makes the same draws, as on the bare medium).
    #[inline]
    fn single_majorant(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
    ) -> Option<Option<MajorantSegment>> {
        self.count_single(self.inner.single_majorant(ray, t_min, t_max))
    }

    /// One majorant query at `coarseness`: counted as [`Counting::single_majorant`] is.
    #[inline]
    fn single_majorant_with(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        coarseness: Coarseness,
    ) -> Option<Option<MajorantSegment>> {
        let single = self
            .inner
            .single_majorant_with(ray, t_min, t_max, coarseness);
        self.count_single(single)
    }

    /// Forwarded.
    #[inline(always)]
    fn has_point_majorants(&self) -> bool {
        self.inner.has_point_majorants()
    }

    /// Forwarded, not counted (a cell's bound, not a lookup of the medium).
    #[inline(always)]
    fn point_majorant(&self, p: Vec3) -> f32 {
        self.inner.point_majorant(p)
    }

    /// Forwarded, not counted.
    #[inline(always)]
    fn point_majorants_x4(&self, points: &Points4) -> glam::Vec4 {
        self.inner.point_majorants_x4(points)
    }

    /// Forwarded (the inner medium's lookup frame).
    #[inline(always)]
    fn lookup_line(&self, line: LookupLine) -> LookupLine {
        self.inner.lookup_line(line)
    }

    /// One lookup in the lookup frame: counted, then forwarded.
    #[inline]
    fn lookup(&self, q: Vec3) -> Coefficients {
        self.lookups.fetch_add(1, Ordering::Relaxed);
        self.inner.lookup(q)
    }

    /// `lanes` lookups in the lookup frame: counted, then forwarded.
    #[inline]
    fn lookup_x4(&self, q: &Points4, lanes: usize) -> Coefficients4 {
        self.lookups.fetch_add(lanes as u64, Ordering::Relaxed);
        self.inner.lookup_x4(q, lanes)
    }

    /// Forwarded, not counted.
    #[inline(always)]
    fn lookup_point_majorant(&self, q: Vec3) -> f32 {
        self.inner.lookup_point_majorant(q)
    }

    /// Forwarded, not counted.
    #[inline(always)]
    fn lookup_point_majorants_x4(&self, q: &Points4) -> glam::Vec4 {
        self.inner.lookup_point_majorants_x4(q)
    }

    /// One majorant query at `coarseness`: counted as [`Medium::majorants`] is.
    #[inline]
    fn majorants_with(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        coarseness: Coarseness,
    ) -> Self::Majorants<'_> {
        self.majorant_queries.fetch_add(1, Ordering::Relaxed);
        CountedMajorants {
            inner: self.inner.majorants_with(ray, t_min, t_max, coarseness),
            yielded: 0,
            total: &self.segments,
        }
    }
}

impl<M: OpticalDepth, const BATCHED: bool> OpticalDepth for Counting<M, BATCHED> {
    /// Forwarded, not counted.
    #[inline]
    fn optical_depth(&self, ray: &Ray, t0: f32, t1: f32) -> f32 {
        self.inner.optical_depth(ray, t0, t1)
    }

    /// Forwarded, not counted.
    #[inline]
    fn invert_optical_depth(&self, ray: &Ray, t0: f32, tau: f32) -> Option<f32> {
        self.inner.invert_optical_depth(ray, t0, tau)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Aabb;
    use crate::transmittance::{DeltaTracking, RatioTracking, TransmittanceEstimator};

    fn probe() -> (Counting<crate::medium::Homogeneous>, Ray) {
        let medium =
            Counting::new(crate::medium::Homogeneous::bounded(0.25, 0.75, Aabb::UNIT).unwrap());
        let ray = Ray::new(Vec3::new(0.5, 0.5, -1.0), Vec3::Z).unwrap();
        (medium, ray)
    }

    #[test]
    fn counts_every_lookup_and_forwards_values() {
        let (medium, ray) = probe();
        let p = Vec3::splat(0.5);
        assert_eq!(medium.coefficients(p), medium.inner().coefficients(p));
        assert_eq!(medium.coefficients(Vec3::splat(2.0)), Coefficients::ZERO);
        assert_eq!(medium.lookups(), 2);
        let pieces: Vec<_> = medium.majorants(&ray, 0.0, 3.0).collect();
        assert_eq!(
            pieces,
            medium.inner().majorants(&ray, 0.0, 3.0).collect::<Vec<_>>()
        );
        assert_eq!(
            medium.take(),
            LookupCounts {
                lookups: 2,
                majorant_queries: 1,
                segments: 1
            }
        );
        assert_eq!(medium.counts(), LookupCounts::default());
    }

    #[test]
    fn counted_run_equals_bare_run() {
        // Same seed, same estimates: the wrapper changes the cost report, never the result.
        let (medium, ray) = probe();
        for seed in 0..200 {
            let mut a = rand_pcg::Pcg64Mcg::new(seed);
            let mut b = rand_pcg::Pcg64Mcg::new(seed);
            let bare = RatioTracking::default().transmittance(medium.inner(), &ray, 3.0, &mut a);
            let counted = RatioTracking::default().transmittance(&medium, &ray, 3.0, &mut b);
            assert_eq!(bare.to_bits(), counted.to_bits());
        }
        assert!(medium.lookups() > 0);
    }

    #[test]
    fn per_estimate_counts_from_snapshots_and_take_agree() {
        let (medium, ray) = probe();
        let mut rng = rand_pcg::Pcg64Mcg::new(9);
        let mut total = LookupCounts::default();
        for _ in 0..100 {
            let before = medium.counts();
            DeltaTracking.transmittance(&medium, &ray, 3.0, &mut rng);
            total = total + (medium.counts() - before);
        }
        assert_eq!(total, medium.take());
        assert_eq!(total.majorant_queries, 100);
    }

    #[test]
    fn threads_lose_no_count() {
        let (medium, _) = probe();
        let per_thread = 10_000u64;
        std::thread::scope(|s| {
            for _ in 0..4 {
                s.spawn(|| {
                    for _ in 0..per_thread {
                        medium.coefficients(Vec3::splat(0.5));
                    }
                });
            }
        });
        assert_eq!(medium.lookups(), 4 * per_thread);
    }
}
