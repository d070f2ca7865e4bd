//! The majorant pieces of one ray, collected once, for estimators that look up at points
//! they place themselves (combs, i.i.d. samples) rather than at the tentative collisions of
//! the shared walk.
//!
//! Constant pieces (`minorant == majorant`) are summed in closed form, `tau_const =
//! Sum mu_t length`, and never looked up; vacuum pieces (majorant `0`) vanish. What is left,
//! the *varying* pieces, is kept with two running coordinates:
//!
//! ```text
//! s(t)    = length of varying pieces before t        (combs: equidistant in s)
//! d(t)    = Int mu_bar over varying pieces before t  (samples with pdf mu_bar / tau_bar_v)
//! ```
//!
//! This is not a second null-collision walk: nothing here draws free paths. It is a table
//! built from one pass over [`Medium::majorants`], like the sums the walk's visitors keep.
//!
//! The table is generic over the piece ([`Piece`]): grey pieces ([`MajorantSegment`]) and
//! chromatic ones ([`crate::colour::ChromaticSegment`]) share the collection, the re-basing,
//! the two coordinates and the search of a point by its majorant depth, all at the piece's
//! common rate `mu_bar = max_c mu_bar_c` (the grey piece's own majorant); only the closed
//! form of constant pieces (`tau_const`, one per channel) and the lookups differ.

use crate::Ray;
use crate::medium::{Coarseness, LookupLine, MajorantSegment, Medium};
use std::fmt::Debug;

/// A piece the table can hold: its scalar view at the common rate, and the closed-form
/// optical depth of a constant piece in the piece's own channels.
pub(crate) trait Piece: Copy + Debug {
    /// `tau_const` of constant pieces: one `f64` for grey pieces, one value per channel for
    /// chromatic ones.
    type Depth: Copy + Debug + Default;

    /// The piece at the common rate: the majorant `max_c mu_bar_c`, and a minorant equal to
    /// it exactly when every channel is constant (the walk's scalar piece).
    fn scalar(&self) -> MajorantSegment;

    /// `depth` plus the closed form of this constant (or vacuum) piece, `mu_c length` per
    /// channel, with `0 * inf = 0` (vacuum forever) and `mu * inf = inf` (`T = 0`).
    fn add_constant_depth(&self, depth: Self::Depth) -> Self::Depth;

    /// `exp(-depth)` per channel, and whether every channel of it is `0`.
    fn transmittance_of(depth: Self::Depth) -> (Self::Depth, bool);

    /// A placeholder piece for the table's unused inline slots.
    fn empty() -> Self;
}

impl Piece for MajorantSegment {
    type Depth = f64;

    #[inline(always)]
    fn scalar(&self) -> MajorantSegment {
        *self
    }

    #[inline]
    fn add_constant_depth(&self, depth: f64) -> f64 {
        // Exact, in f64: 0 * inf is 0 (vacuum forever), mu * inf is inf (T = 0).
        let mu = self.minorant.max(0.0) as f64;
        if mu > 0.0 {
            depth + mu * self.length() as f64
        } else {
            depth
        }
    }

    #[inline]
    fn transmittance_of(depth: f64) -> (f64, bool) {
        let t = (-depth).exp();
        (t, t == 0.0)
    }

    #[inline(always)]
    fn empty() -> Self {
        MajorantSegment {
            t_min: 0.0,
            t_max: 0.0,
            majorant: 0.0,
            minorant: 0.0,
        }
    }
}

/// Whether estimators must look up on `segment`: it is neither constant (`minorant ==
/// majorant`, closed form) nor vacuum (majorant `0`, or not a number).
#[inline]
pub(crate) fn is_varying(segment: &MajorantSegment) -> bool {
    !segment.is_constant() && segment.majorant > 0.0
}

/// One varying piece and where it starts in both coordinates.
#[derive(Clone, Copy, Debug)]
struct Entry<S> {
    segment: S,
    /// `s` at the piece's start.
    s_start: f64,
    /// `d` at the piece's start.
    d_start: f64,
}

/// The most points a comb places per ray (`2^20`): a bound on the cost of one estimate.
pub(crate) const MAX_COMB: u32 = 1 << 20;

/// An optical depth past which `exp(-x)` is exactly `0` in f64 (`exp(-745.2)` already
/// rounds to `0`): `750`. A comb whose sum reaches it (times the weight the estimator gives
/// it) cannot change the estimate, so the ray marchers stop it there
/// ([`Pieces::march_until`]): on thick media a march costs about `750 / (mu_t h)` lookups
/// instead of its `2^20`-point comb, for the same estimate bit for bit.
pub(crate) const SATURATED: f64 = 750.0;

/// Pieces kept inline before spilling to the heap: analytic media yield one or a few, a ray
/// through a grid with a 16^3 majorant grid about 15 to 25 (1 KiB on the stack; no
/// allocation per estimate there).
const INLINE: usize = 32;

/// The varying pieces of a ray plus the closed-form optical depth of its constant pieces
/// (grey pieces by default; chromatic ones for the chromatic power series).
#[derive(Clone, Debug)]
pub(crate) struct Pieces<S: Piece = MajorantSegment> {
    inline: [Entry<S>; INLINE],
    heap: Vec<Entry<S>>,
    len: usize,
    constant_optical_depth: S::Depth,
    varying_length: f64,
    varying_majorant_depth: f64,
    /// A varying piece of infinite length: a broken medium contract, answered with `T = 0`
    /// rather than a comb of infinite spacing.
    unbounded: bool,
    /// The ray the pieces are on: the estimator's, or the same line re-based next to a far
    /// medium, as the walk does ([`crate::track`]).
    ray: Ray,
    /// Where the first piece starts, when it is far enough to re-base ([`Pieces::collect`]).
    far_entry: Option<f32>,
}

impl<S: Piece> Pieces<S> {
    /// Collect the pieces `pieces_of(ray, t_max)` yields over `[0, t_max]` of `ray`. Where
    /// the first piece lies too far along the ray for its f32 points to be precise (the
    /// walk's test, [`crate::track`]: more than `FAR` times its length away, or beyond
    /// `PRECISE_STEPS` mean free paths' worth of ulps), the pieces are collected again on the
    /// ray re-based just before it, and every lookup is made on that ray.
    pub(crate) fn collect_from<I: Iterator<Item = S>>(
        ray: &Ray,
        t_max: f32,
        pieces_of: impl Fn(&Ray, f32) -> I,
    ) -> Self {
        let pieces = Self::collect_on(ray, t_max, &pieces_of, true);
        let Some(t_entry) = pieces.far_entry else {
            return pieces;
        };
        let (t_local, t_max_local) = crate::track::rebase_at(t_entry, t_max);
        Self::collect_on(&ray.rebased(t_local), t_max_local, &pieces_of, false)
    }

    /// The pieces on `ray` itself; with `check_far`, an empty table with `far_entry` set if
    /// the first piece is far enough to re-base.
    fn collect_on<I: Iterator<Item = S>>(
        ray: &Ray,
        t_max: f32,
        pieces_of: &impl Fn(&Ray, f32) -> I,
        check_far: bool,
    ) -> Self {
        let mut pieces = Pieces {
            inline: [Entry {
                segment: S::empty(),
                s_start: 0.0,
                d_start: 0.0,
            }; INLINE],
            heap: Vec::new(),
            len: 0,
            constant_optical_depth: S::Depth::default(),
            varying_length: 0.0,
            varying_majorant_depth: 0.0,
            unbounded: false,
            ray: *ray,
            far_entry: None,
        };
        if !crate::ray::valid_t_max(t_max) {
            return pieces; // an empty segment: no pieces, T = 1
        }
        let mut first = check_far;
        for piece in pieces_of(ray, t_max) {
            let segment = piece.scalar();
            if first {
                first = false;
                let t = segment.t_min;
                if crate::track::is_far(&segment, true) && t < f32::INFINITY {
                    pieces.far_entry = Some(t);
                    return pieces;
                }
            }
            let length = segment.length();
            if !is_varying(&segment) {
                pieces.constant_optical_depth =
                    piece.add_constant_depth(pieces.constant_optical_depth);
            } else if length.is_nan() || length <= 0.0 {
                // An empty varying piece contributes nothing and costs nothing.
            } else if !length.is_finite() {
                debug_assert!(false, "varying majorant piece of infinite length");
                pieces.unbounded = true;
            } else {
                pieces.push(Entry {
                    segment: piece,
                    s_start: pieces.varying_length,
                    d_start: pieces.varying_majorant_depth,
                });
                pieces.varying_length += length as f64;
                pieces.varying_majorant_depth += segment.majorant as f64 * length as f64;
            }
        }
        pieces
    }

    fn push(&mut self, entry: Entry<S>) {
        if self.len < INLINE {
            self.inline[self.len] = entry;
        } else {
            if self.heap.is_empty() {
                self.heap.extend_from_slice(&self.inline);
            }
            self.heap.push(entry);
        }
        self.len += 1;
    }

    fn entries(&self) -> &[Entry<S>] {
        if self.len <= INLINE {
            &self.inline[..self.len]
        } else {
            &self.heap
        }
    }

    /// `exp(-tau_const)` per channel, the transmittance of the constant pieces, exactly.
    pub(crate) fn constant_transmittance_of_pieces(&self) -> S::Depth {
        S::transmittance_of(self.constant_optical_depth).0
    }

    /// The estimate when nothing needs looking up: no varying pieces (`T` of the constant
    /// ones), an opaque constant piece in every channel (`0`), or a broken infinite varying
    /// piece (`0`).
    pub(crate) fn closed_form_of_pieces(&self) -> Option<S::Depth> {
        let (constant, opaque) = S::transmittance_of(self.constant_optical_depth);
        if self.unbounded || opaque {
            Some(S::Depth::default())
        } else if self.len == 0 {
            Some(constant)
        } else {
            None
        }
    }

    /// The table for an estimator that looks up about `tau_bar` times (the power series),
    /// with the constant pieces' transmittance: `Err(T)` where no lookup is needed or allowed
    /// (the closed form where every piece is constant; opaque, `0`, beyond the walk's
    /// budget, as [`crate::track`] answers).
    pub(crate) fn for_series(self) -> Result<(Self, S::Depth), S::Depth> {
        if let Some(t) = self.closed_form_of_pieces() {
            return Err(t);
        }
        if self.beyond_budget() {
            return Err(S::Depth::default());
        }
        let constant = self.constant_transmittance_of_pieces();
        Ok((self, constant))
    }

    /// Whether the varying pieces' majorant optical depth exceeds the walk's budget,
    /// [`crate::track::MAX_MAJORANT_DEPTH`] (`2^20`): the power-series estimators, which
    /// look up about that many times, then answer as the walk does, opaque (`0`).
    pub(crate) fn beyond_budget(&self) -> bool {
        let depth = self.varying_majorant_depth;
        depth.is_nan() || depth > crate::track::MAX_MAJORANT_DEPTH as f64
    }

    /// Total length of the varying pieces.
    pub(crate) fn varying_length(&self) -> f64 {
        self.varying_length
    }

    /// `tau_bar_v = Int mu_bar` over the varying pieces.
    pub(crate) fn varying_majorant_depth(&self) -> f64 {
        self.varying_majorant_depth
    }

    /// The ray the pieces are on (the estimator's, or re-based next to a far medium).
    pub(crate) fn ray(&self) -> &Ray {
        &self.ray
    }

    /// The point whose majorant depth over the varying pieces is `d` (in `[0, tau_bar_v]`;
    /// in this coordinate the tentative collisions of a null-collision walk are a Poisson
    /// process of rate `1`): its piece, its distance `t` (clamped into the piece against
    /// rounding) and the piece's common majorant `mu_bar`.
    #[inline]
    pub(crate) fn at_depth(&self, d: f64) -> (&S, f32, f64) {
        debug_assert!(self.len > 0);
        debug_assert!((0.0..=self.varying_majorant_depth).contains(&d));
        let entries = self.entries();
        // The last piece starting at or before d (the first starts at 0).
        let i = entries.partition_point(|e| e.d_start <= d).max(1) - 1;
        let e = &entries[i];
        let segment = e.segment.scalar();
        let majorant = segment.majorant as f64;
        let t = segment.t_min as f64 + (d - e.d_start) / majorant;
        (&e.segment, clamp_into(t, &segment), majorant)
    }
}

/// `t` (f64) as an f32 distance inside `segment` (rounding may leave it just outside).
#[inline(always)]
fn clamp_into(t: f64, segment: &MajorantSegment) -> f32 {
    (t as f32).clamp(segment.t_min, segment.t_max)
}

impl Pieces {
    /// Collect the grey pieces of `ray` over `[0, t_max]` at `coarseness`
    /// ([`Medium::majorants_with`]), re-based next to a far medium ([`Pieces::collect_from`]).
    pub(crate) fn collect<M: Medium + ?Sized>(
        medium: &M,
        ray: &Ray,
        t_max: f32,
        coarseness: Coarseness,
    ) -> Self {
        Self::collect_from(ray, t_max, |ray, t_max| {
            medium.majorants_with(ray, 0.0, t_max, coarseness)
        })
    }

    /// `exp(-tau_const)`, the transmittance of the constant pieces, exactly.
    pub(crate) fn constant_transmittance(&self) -> f64 {
        self.constant_transmittance_of_pieces()
    }

    /// The estimate when nothing needs looking up ([`Pieces::closed_form_of_pieces`]).
    pub(crate) fn closed_form(&self) -> Option<f32> {
        self.closed_form_of_pieces().map(|t| t as f32)
    }

    /// The grey pieces of `ray` over `[0, t_max]` for an estimator that looks up about
    /// `tau_bar` times (the power series), with the constant pieces' transmittance
    /// ([`Pieces::for_series`]).
    pub(crate) fn collect_for_series<M: Medium + ?Sized>(
        medium: &M,
        ray: &Ray,
        t_max: f32,
        coarseness: Coarseness,
    ) -> Result<(Self, f64), f32> {
        Self::collect(medium, ray, t_max, coarseness)
            .for_series()
            .map_err(|t| t as f32)
    }

    /// `Int mu_c` over the varying pieces for a per-piece control `mu_c`.
    pub(crate) fn varying_depth_of(&self, mu_c: impl Fn(&MajorantSegment) -> f32) -> f64 {
        self.entries()
            .iter()
            .map(|e| mu_c(&e.segment).max(0.0) as f64 * e.segment.length() as f64)
            .sum()
    }

    /// One lookup of `mu_t` at distance `t` on `segment`'s piece, on `line`: the medium's
    /// lookup line ([`Medium::lookup_line`]) of the pieces' own, possibly re-based, ray.
    #[inline]
    fn mu_t<M: Medium + ?Sized>(
        medium: &M,
        line: &LookupLine,
        t: f32,
        segment: &MajorantSegment,
    ) -> f64 {
        let mu_t = medium.lookup(line.at(t)).mu_t();
        crate::checks::check_majorant(mu_t, segment);
        mu_t as f64
    }

    /// A comb of `steps` points equidistant in `s` with spacing `h = L / steps`, at
    /// `s_j = (j + offset) h` for `j = 0 .. steps` (`offset` in `[0, 1)`): returns
    /// `h Sum_j mu_t(x(s_j))`, which is an unbiased estimate of `Int mu_t` over the varying
    /// pieces when `offset` is uniform, and the midpoint rule when `offset = 0.5`. Exactly
    /// `steps` lookups.
    pub(crate) fn march<M: Medium + ?Sized>(&self, medium: &M, steps: u32, offset: f64) -> f64 {
        self.march_until(medium, steps, offset, f64::INFINITY)
    }

    /// [`Pieces::march`], stopped once its partial sum reaches `cap`: then infinity (the
    /// whole comb's sum, computed as [`Pieces::march`] does, is at least `cap`: every term
    /// is `>= 0` and f64 addition and scaling are monotone), else the same number as
    /// [`Pieces::march`]. At most `steps` lookups; for a comb whose sum is `X >= cap`, about
    /// `steps cap / X`. With `cap` at [`SATURATED`] (or a multiple the estimator's weights
    /// need), `exp(-X)` is exactly `0` whichever the sum: see the marchers.
    pub(crate) fn march_until<M: Medium + ?Sized>(
        &self,
        medium: &M,
        steps: u32,
        offset: f64,
        cap: f64,
    ) -> f64 {
        if self.len == 0 || steps == 0 {
            return 0.0;
        }
        let line = medium.lookup_line(LookupLine::of(&self.ray));
        let h = self.varying_length / steps as f64;
        // `sum >= cap / h` implies `sum h >= cap` to within an ulp or two, far inside the
        // margin of `SATURATED` over exp's underflow (745.2).
        let limit = cap / h;
        let mut j = 0u32;
        let mut sum = 0.0;
        let last = self.len - 1;
        for (i, e) in self.entries().iter().enumerate() {
            let s_end = e.s_start + e.segment.length() as f64;
            while j < steps {
                let s = (j as f64 + offset) * h;
                // Rounding may leave the last points just past the end: they belong to the
                // last piece, so every comb makes exactly `steps` lookups.
                if s >= s_end && i != last {
                    break;
                }
                let t = e.segment.t_min as f64 + (s - e.s_start);
                sum += Self::mu_t(medium, &line, clamp_into(t, &e.segment), &e.segment);
                if sum >= limit {
                    return f64::INFINITY;
                }
                j += 1;
            }
        }
        sum * h
    }

    /// The null-collision factor `1 - mu_t(x) / mu_bar(x)` at the point whose majorant depth
    /// is `d = u tau_bar_v` (`u` in `[0, 1)`): `x` has pdf `mu_bar / tau_bar_v` over the
    /// varying pieces. One lookup.
    pub(crate) fn null_factor<M: Medium + ?Sized>(&self, medium: &M, u: f32) -> f64 {
        self.null_factor_at(medium, u as f64 * self.varying_majorant_depth)
    }

    /// The null-collision factor `1 - mu_t(x) / mu_bar(x)` at the point whose majorant depth
    /// over the varying pieces is `d` (in `[0, tau_bar_v]`, [`Pieces::at_depth`]). One
    /// lookup.
    pub(crate) fn null_factor_at<M: Medium + ?Sized>(&self, medium: &M, d: f64) -> f64 {
        let (segment, t, majorant) = self.at_depth(d);
        let line = medium.lookup_line(LookupLine::of(&self.ray));
        1.0 - Self::mu_t(medium, &line, t, segment) / majorant
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Aabb;
    use crate::counting::Counting;
    use crate::medium::{DensityScale, Procedural};
    use crate::random::uniform;
    use glam::Vec3;

    /// `exp(-x)` is exactly `0` in f64 from [`SATURATED`] on, as the marchers assume.
    #[test]
    fn exp_underflows_to_zero_at_saturation() {
        assert_eq!((-SATURATED).exp(), 0.0);
        assert_eq!((-0.5 * (SATURATED + 0.0)).exp() * 0.0, 0.0);
        assert!((-745.0f64).exp() > 0.0); // the margin is real but small
    }

    /// A stopped march is the full march's number when that stays below the cap, and
    /// infinity only when the full march reaches the cap; it looks up no more, and on a
    /// thick comb far less.
    #[test]
    fn a_stopped_march_is_the_march_or_saturated() {
        let mut rng = rand_pcg::Pcg64Mcg::new(17);
        let ray = Ray::new(Vec3::new(-1.0, 0.3, 0.6), Vec3::new(1.0, 0.1, -0.05)).unwrap();
        let (mut saturated, mut exact) = (0, 0);
        for _ in 0..400 {
            let peak = (uniform(&mut rng) * 12.0).exp2() * 10.0;
            // A bump of random height and width: combs that miss it sum little, combs that
            // hit it a lot.
            let width = 1e-3 + 0.2 * uniform(&mut rng);
            let density = move |p: Vec3| {
                let x = (p.x - 0.5) / width;
                (-x * x).exp() * peak
            };
            let scale = DensityScale::new(0.5, 0.5).unwrap();
            let medium = Counting::new(Procedural::new(density, Aabb::UNIT, peak, scale).unwrap());
            let pieces = Pieces::collect(&medium, &ray, 5.0, Coarseness::COARSEST);
            let steps = 1 + (uniform(&mut rng) * 4000.0) as u32;
            let offset = uniform(&mut rng) as f64;
            let cap = SATURATED * (1 + (uniform(&mut rng) * 3.0) as u32) as f64;
            medium.reset();
            let full = pieces.march(&medium, steps, offset);
            assert_eq!(medium.take().lookups, steps as u64);
            let stopped = pieces.march_until(&medium, steps, offset, cap);
            let lookups = medium.take().lookups;
            assert!(lookups <= steps as u64);
            if stopped.is_infinite() {
                assert!(full >= cap * (1.0 - 1e-12), "{full} < {cap}");
                saturated += 1;
            } else {
                assert_eq!(stopped.to_bits(), full.to_bits());
                assert!(full < cap);
                assert_eq!(lookups, steps as u64);
                exact += 1;
            }
        }
        assert!(
            saturated > 50 && exact > 50,
            "{saturated} saturated, {exact} exact"
        );
    }
}
