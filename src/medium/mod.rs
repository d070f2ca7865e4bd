//! Descriptions of participating media: what an estimator needs and nothing more.
//!
//! A [`Medium`] answers two questions: the collision coefficients at a point (one *lookup*,
//! the unit of cost the crate counts), and piecewise-constant bounds of `mu_t` along a ray
//! ([`MajorantSegment`]s). Media with a closed-form optical thickness also implement
//! [`OpticalDepth`], which the analytic estimator and sampler require.
//!
//! **The lookup frame.** The walks look up on a line, not at world points: each asks the
//! medium once per ray for the ray's line in the frame it looks up in
//! ([`Medium::lookup_line`], a [`LookupLine`]) and computes every lookup point on it
//! ([`Medium::lookup`]). For most media that frame is the world and the line is the ray's
//! own (the defaults, at no cost: the same points, computed once). A medium placed by a map
//! ([`Transformed`]) maps the ray instead, its origin in `f64`: a world point far from the
//! world origin is rounded to the world's `f32` spacing, which can be a sizeable part of a
//! small medium placed there, while the local line is as precise as local coordinates, and is
//! the line its majorant pieces were found on (pbrt-v4 maps a ray into a medium's frame
//! likewise). [`Medium::coefficients`] stays the lookup at a world point, for callers that
//! have one. A wrapper that forwards its lookups forwards the frame too (every wrapper of the
//! crate does); one that does not is looked up at world points, correct but as imprecise
//! there as the world is.

mod at_coarseness;
mod coefficients;
mod density_scale;
mod dyn_medium;
mod emissive;
mod fog;
mod forward;
mod grid;
mod homogeneous;
mod lanes;
mod lookup_line;
mod majorant_grid;
mod majorant_segment;
mod majorant_tree;
#[cfg(feature = "nanovdb")]
mod nanovdb;
mod procedural;
mod sparse_grid;
mod stochastic_majorant;
mod transformed;
mod vol;
mod voxel_blocks;
mod voxel_faces;

pub use at_coarseness::AtCoarseness;
pub use coefficients::Coefficients;
pub use density_scale::{DensityScale, DensityScaleError};
pub use dyn_medium::DynMedium;
pub use emissive::Emissive;
pub use fog::{ExponentialFog, ExponentialFogError};
pub(crate) use forward::{forward_lookup_frame, forward_lookups, forward_optical_depth};
pub use grid::{Grid, GridError, Interpolation};
pub use homogeneous::{Homogeneous, HomogeneousError};
pub use lanes::{Coefficients4, LANES, Points4};
pub use lookup_line::LookupLine;
pub use majorant_grid::{CellBound, GridMajorants, MajorantGrid, MajorantGridError};
pub use majorant_segment::MajorantSegment;
pub use majorant_tree::{Coarseness, CoarsenessError, MajorantTree};
#[cfg(feature = "nanovdb")]
pub use nanovdb::{
    NanoVdbError, NanoVdbFile, NanoVdbGrid, NanoVdbMap, NanoVdbOptions, NanoVdbVersion,
    NanoVdbWriter,
};
pub use procedural::{Procedural, ProceduralError};
pub use sparse_grid::{SparseGrid, SparseGridMemory};
pub use stochastic_majorant::{StochasticMajorant, StochasticMajorantError, StochasticMajorants};
pub use transformed::{Transformed, TransformedError, TransformedMajorants};
pub use vol::VolError;
pub(crate) use vol::read_vol_data;

use crate::Ray;
use glam::Vec3;

/// A participating medium, seen by the estimators.
///
/// The generic parameter-free methods keep static dispatch the fast path; scenes that mix
/// medium types use [`DynMedium`] (`&dyn DynMedium` implements `Medium`).
pub trait Medium {
    /// The iterator of majorant pieces along a ray.
    type Majorants<'a>: Iterator<Item = MajorantSegment>
    where
        Self: 'a;

    /// The coefficients `mu_a`, `mu_s` at `p`: one lookup.
    fn coefficients(&self, p: Vec3) -> Coefficients;

    /// Whether [`Medium::coefficients_x4`] computes four lookups for about the price of one
    /// (SIMD lanes): then the walk batches a piece's tentative collisions eight at a time,
    /// as two four-lane lookups. `false` by default, and for [`crate::counting::Counting`],
    /// so that counted lookups are exactly those an estimator uses (a batch may evaluate up
    /// to seven lanes past the collision where a tracker stops; their time shows in
    /// nanoseconds, not in lookups).
    const VECTORISED_LOOKUP: bool = false;

    /// The coefficients at the first `lanes` of four points (`1 <= lanes <= 4`): `lanes`
    /// lookups, each lane bit for bit [`Medium::coefficients`] at its point. The walk batches
    /// the tentative collisions of a piece and calls this per four; a medium whose
    /// lookup vectorises (the [`Grid`]) computes the four on SIMD lanes.
    ///
    /// Lanes at and beyond `lanes` are unused: an implementation may leave them zero or
    /// compute them from whatever points they hold (it must not fail on any value there),
    /// and a wrapper that counts lookups counts `lanes`. The default performs the `lanes`
    /// scalar lookups.
    #[inline]
    fn coefficients_x4(&self, points: &Points4, lanes: usize) -> Coefficients4 {
        lanes::scalar_x4(self, points, lanes)
    }

    /// Emitted radiance `Le` at `p` (the source term is `mu_a Le`); none by default.
    #[inline]
    fn emission(&self, p: Vec3) -> f32 {
        let _ = p;
        0.0
    }

    /// Bounds of `mu_t` along `ray` over `[t_min, t_max]`, as ordered pieces that together
    /// cover every part of the segment where `mu_t` can be non-zero (gaps are vacuum).
    fn majorants(&self, ray: &Ray, t_min: f32, t_max: f32) -> Self::Majorants<'_>;

    /// `Some(pieces)` when the medium knows that [`Medium::majorants`] yields at most one
    /// piece along this ray (`pieces` is that piece, or `None` for none): the walk then skips
    /// the iterator (a grid under one global majorant). It must agree with `majorants`
    /// exactly; `None`, the default, is always correct, and is what a wrapper that changes
    /// the majorants must return (one that counts them counts the answer as one query and
    /// its piece, as [`crate::counting::Counting`] does).
    #[inline]
    fn single_majorant(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
    ) -> Option<Option<MajorantSegment>> {
        let _ = (ray, t_min, t_max);
        None
    }

    /// [`Medium::majorants`] at a [`Coarseness`]: pieces that may be coarser than the finest
    /// the medium has, each adding at most `coarseness` expected tentative collisions over
    /// them (a majorant grid merges cells by its [`MajorantTree`]). The default ignores the
    /// coarseness and yields [`Medium::majorants`], which is always correct.
    #[inline]
    fn majorants_with(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        coarseness: Coarseness,
    ) -> Self::Majorants<'_> {
        let _ = coarseness;
        self.majorants(ray, t_min, t_max)
    }

    /// [`Medium::single_majorant`] at a [`Coarseness`], agreeing exactly with
    /// [`Medium::majorants_with`]; the default is [`Medium::single_majorant`].
    #[inline]
    fn single_majorant_with(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        coarseness: Coarseness,
    ) -> Option<Option<MajorantSegment>> {
        let _ = coarseness;
        self.single_majorant(ray, t_min, t_max)
    }

    /// Whether [`Medium::point_majorant`] bounds `mu_t` more tightly than the coarsest piece
    /// anywhere (a majorant grid of several cells): then delta tracking walks the one coarsest
    /// piece and thins its tentative collisions by the point majorant before looking up
    /// ([`crate::transmittance::DeltaTracking`]). `false`, the default, is always correct.
    #[inline(always)]
    fn has_point_majorants(&self) -> bool {
        false
    }

    /// A bound on `mu_t` at `p`: the majorant of the finest piece the medium keeps there (a
    /// majorant grid's cell), at least `mu_t(p)` wherever [`Medium::coefficients`] is looked
    /// up. `f32::INFINITY`, the default, is always correct.
    #[inline]
    fn point_majorant(&self, p: Vec3) -> f32 {
        let _ = p;
        f32::INFINITY
    }

    /// [`Medium::point_majorant`] at four points, lane `k` at `points.point(k)`.
    #[inline]
    fn point_majorants_x4(&self, points: &Points4) -> glam::Vec4 {
        glam::Vec4::from_array(std::array::from_fn(|k| {
            self.point_majorant(points.point(k))
        }))
    }

    /// Whether the lookup frame is the world: [`Medium::lookup_line`] is the identity and
    /// [`Medium::lookup`] is [`Medium::coefficients`] (the defaults). `true` by default;
    /// a medium that overrides the lookup frame sets it `false`, and a wrapper forwards its
    /// inner medium's. A visitor that makes its own lookups (the chromatic walk's) then
    /// looks up at the world points it already has, without computing the line's.
    const LOOKS_UP_IN_WORLD: bool = true;

    /// The line of `line` (a ray's, [`LookupLine::of`]) in this medium's *lookup frame*:
    /// the frame of the points [`Medium::lookup`] takes, with the same parameter `t`. The
    /// walk maps the ray once and computes every lookup point on the mapped line; the
    /// majorant pieces of a ray bound `mu_t` at `lookup(lookup_line(LookupLine::of(ray)).at(t))`
    /// over each piece.
    ///
    /// The default is the line itself: the lookup frame is the world, and the lookups are
    /// [`Medium::coefficients`]. A medium placed by a map ([`Transformed`]) maps the line to
    /// its local frame, where points far out in the world keep the precision that world
    /// `f32` points there have lost; a wrapper that forwards its lookups forwards these
    /// methods too.
    #[inline(always)]
    fn lookup_line(&self, line: LookupLine) -> LookupLine {
        line
    }

    /// The coefficients at `q`, a point of the lookup frame ([`Medium::lookup_line`]): one
    /// lookup, [`Medium::coefficients`] by default.
    #[inline(always)]
    fn lookup(&self, q: Vec3) -> Coefficients {
        self.coefficients(q)
    }

    /// [`Medium::lookup`] at the first `lanes` of four lookup-frame points, as
    /// [`Medium::coefficients_x4`] (each lane bit for bit the scalar lookup), which it is by
    /// default.
    #[inline(always)]
    fn lookup_x4(&self, q: &Points4, lanes: usize) -> Coefficients4 {
        self.coefficients_x4(q, lanes)
    }

    /// [`Medium::point_majorant`] at a lookup-frame point (at least `lookup(q).mu_t()`);
    /// [`Medium::point_majorant`] by default.
    #[inline(always)]
    fn lookup_point_majorant(&self, q: Vec3) -> f32 {
        self.point_majorant(q)
    }

    /// [`Medium::lookup_point_majorant`] at four lookup-frame points;
    /// [`Medium::point_majorants_x4`] by default.
    #[inline(always)]
    fn lookup_point_majorants_x4(&self, q: &Points4) -> glam::Vec4 {
        self.point_majorants_x4(q)
    }
}

/// A medium whose optical thickness has a closed form along any ray, with its inverse.
pub trait OpticalDepth: Medium {
    /// `tau(t0, t1) = Int_t0^t1 mu_t(x(s)) ds` for `0 <= t0 <= t1 <= inf`.
    fn optical_depth(&self, ray: &Ray, t0: f32, t1: f32) -> f32;

    /// The distance `t >= t0` with `tau(t0, t) = tau`, or `None` if the ray never accumulates
    /// that much optical thickness.
    fn invert_optical_depth(&self, ray: &Ray, t0: f32, tau: f32) -> Option<f32>;
}

impl<M: Medium + ?Sized> Medium for &M {
    type Majorants<'a>
        = M::Majorants<'a>
    where
        Self: 'a;

    const VECTORISED_LOOKUP: bool = M::VECTORISED_LOOKUP;

    const LOOKS_UP_IN_WORLD: bool = M::LOOKS_UP_IN_WORLD;

    /// Always inlined (and the four-lane lookup), as the media's own are: a walk over
    /// `&Grid` paid a call per lookup that one over `Grid` does not (callgrind, `coarseness
    /// --count`: delta tracking under a global majorant 1551 -> 1491 instructions per
    /// estimate).
    #[inline(always)]
    fn coefficients(&self, p: Vec3) -> Coefficients {
        (**self).coefficients(p)
    }

    #[inline(always)]
    fn coefficients_x4(&self, points: &Points4, lanes: usize) -> Coefficients4 {
        (**self).coefficients_x4(points, lanes)
    }

    #[inline]
    fn emission(&self, p: Vec3) -> f32 {
        (**self).emission(p)
    }

    #[inline]
    fn majorants(&self, ray: &Ray, t_min: f32, t_max: f32) -> Self::Majorants<'_> {
        (**self).majorants(ray, t_min, t_max)
    }

    #[inline]
    fn single_majorant(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
    ) -> Option<Option<MajorantSegment>> {
        (**self).single_majorant(ray, t_min, t_max)
    }

    /// Always inlined, as the media's own are: the walk over several pieces then builds
    /// the pieces' iterator in place rather than copying it out of a call.
    #[inline(always)]
    fn majorants_with(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        coarseness: Coarseness,
    ) -> Self::Majorants<'_> {
        (**self).majorants_with(ray, t_min, t_max, coarseness)
    }

    #[inline]
    fn single_majorant_with(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        coarseness: Coarseness,
    ) -> Option<Option<MajorantSegment>> {
        (**self).single_majorant_with(ray, t_min, t_max, coarseness)
    }

    #[inline(always)]
    fn has_point_majorants(&self) -> bool {
        (**self).has_point_majorants()
    }

    #[inline(always)]
    fn point_majorant(&self, p: Vec3) -> f32 {
        (**self).point_majorant(p)
    }

    #[inline(always)]
    fn point_majorants_x4(&self, points: &Points4) -> glam::Vec4 {
        (**self).point_majorants_x4(points)
    }

    #[inline(always)]
    fn lookup_line(&self, line: LookupLine) -> LookupLine {
        (**self).lookup_line(line)
    }

    #[inline(always)]
    fn lookup(&self, q: Vec3) -> Coefficients {
        (**self).lookup(q)
    }

    #[inline(always)]
    fn lookup_x4(&self, q: &Points4, lanes: usize) -> Coefficients4 {
        (**self).lookup_x4(q, lanes)
    }

    #[inline(always)]
    fn lookup_point_majorant(&self, q: Vec3) -> f32 {
        (**self).lookup_point_majorant(q)
    }

    #[inline(always)]
    fn lookup_point_majorants_x4(&self, q: &Points4) -> glam::Vec4 {
        (**self).lookup_point_majorants_x4(q)
    }
}

impl<M: OpticalDepth + ?Sized> OpticalDepth for &M {
    #[inline]
    fn optical_depth(&self, ray: &Ray, t0: f32, t1: f32) -> f32 {
        (**self).optical_depth(ray, t0, t1)
    }

    #[inline]
    fn invert_optical_depth(&self, ray: &Ray, t0: f32, tau: f32) -> Option<f32> {
        (**self).invert_optical_depth(ray, t0, tau)
    }
}
