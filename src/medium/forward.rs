//! What a wrapper that changes only the majorants of a medium forwards unchanged: the lookups
//! (`coefficients`, `coefficients_x4`, `VECTORISED_LOOKUP`), the emission, and the closed-form
//! optical depth, and the lookup frame; and what a grid forwards to its majorant grid. One definition for `canonical::ScaledMajorant` and
//! [`super::StochasticMajorant`] (and the closed form for [`super::AtCoarseness`], whose
//! lookups are always inlined).

/// Inside `impl Medium for Wrapper<M>`: `VECTORISED_LOOKUP`, `coefficients`,
/// `coefficients_x4` and `emission` of the medium in field `$inner`.
macro_rules! forward_lookups {
    ($inner:ident) => {
        const VECTORISED_LOOKUP: bool = M::VECTORISED_LOOKUP;

        #[inline]
        fn coefficients(&self, p: glam::Vec3) -> $crate::medium::Coefficients {
            self.$inner.coefficients(p)
        }

        #[inline]
        fn coefficients_x4(
            &self,
            points: &$crate::medium::Points4,
            lanes: usize,
        ) -> $crate::medium::Coefficients4 {
            self.$inner.coefficients_x4(points, lanes)
        }

        #[inline]
        fn emission(&self, p: glam::Vec3) -> f32 {
            self.$inner.emission(p)
        }

        $crate::medium::forward_lookup_frame!($inner);
    };
}

/// Inside `impl Medium for Wrapper<M>` whose lookups are those of the medium in field
/// `$inner`: its lookup frame ([`Medium::lookup_line`](super::Medium::lookup_line)) and the
/// lookups in it, forwarded (so that a wrapped [`Transformed`](super::Transformed) keeps
/// looking up on its local line).
macro_rules! forward_lookup_frame {
    ($inner:ident) => {
        const LOOKS_UP_IN_WORLD: bool = M::LOOKS_UP_IN_WORLD;

        #[inline(always)]
        fn lookup_line(&self, line: $crate::medium::LookupLine) -> $crate::medium::LookupLine {
            self.$inner.lookup_line(line)
        }

        #[inline(always)]
        fn lookup(&self, q: glam::Vec3) -> $crate::medium::Coefficients {
            self.$inner.lookup(q)
        }

        #[inline(always)]
        fn lookup_x4(
            &self,
            q: &$crate::medium::Points4,
            lanes: usize,
        ) -> $crate::medium::Coefficients4 {
            self.$inner.lookup_x4(q, lanes)
        }
    };
}

/// `impl<M: OpticalDepth> OpticalDepth for $wrapper<M>`, forwarding to the field `$inner`.
macro_rules! forward_optical_depth {
    ($wrapper:ident, $inner:ident) => {
        impl<M: $crate::medium::OpticalDepth> $crate::medium::OpticalDepth for $wrapper<M> {
            fn optical_depth(&self, ray: &$crate::Ray, t0: f32, t1: f32) -> f32 {
                self.$inner.optical_depth(ray, t0, t1)
            }

            fn invert_optical_depth(&self, ray: &$crate::Ray, t0: f32, tau: f32) -> Option<f32> {
                self.$inner.invert_optical_depth(ray, t0, tau)
            }
        }
    };
}

/// Inside `impl Medium` for a grid whose pieces are those of the
/// [`MajorantGrid`](super::MajorantGrid) in field `$grid` ([`super::Grid`],
/// [`super::SparseGrid`]): `majorants`, `single_majorant` and their `_with` forms (the
/// pyramid's pieces at a coarseness), each the majorant grid's own query, and its point
/// majorants.
macro_rules! majorants_of_grid {
    ($grid:ident) => {
        #[inline(always)]
        fn majorants(&self, ray: &$crate::Ray, t_min: f32, t_max: f32) -> Self::Majorants<'_> {
            self.$grid.along(ray, t_min, t_max)
        }

        /// The one piece of a one-cell majorant grid (a global majorant).
        #[inline(always)]
        fn single_majorant(
            &self,
            ray: &$crate::Ray,
            t_min: f32,
            t_max: f32,
        ) -> Option<Option<$crate::medium::MajorantSegment>> {
            self.$grid.single(ray, t_min, t_max)
        }

        /// The majorant grid's pieces at `coarseness`, by its pyramid
        /// ([`MajorantGrid::along_with`](crate::medium::MajorantGrid::along_with)).
        #[inline(always)]
        fn majorants_with(
            &self,
            ray: &$crate::Ray,
            t_min: f32,
            t_max: f32,
            coarseness: $crate::medium::Coarseness,
        ) -> Self::Majorants<'_> {
            self.$grid.along_with(ray, t_min, t_max, coarseness)
        }

        /// One piece where the majorant grid has one cell or its pyramid's root suffices.
        #[inline(always)]
        fn single_majorant_with(
            &self,
            ray: &$crate::Ray,
            t_min: f32,
            t_max: f32,
            coarseness: $crate::medium::Coarseness,
        ) -> Option<Option<$crate::medium::MajorantSegment>> {
            self.$grid.single_with(ray, t_min, t_max, coarseness)
        }

        /// Where the majorant grid has several cells and its pyramid.
        #[inline(always)]
        fn has_point_majorants(&self) -> bool {
            self.$grid.has_point_majorants()
        }

        /// The bound of the majorant grid's cell holding `p`.
        #[inline(always)]
        fn point_majorant(&self, p: glam::Vec3) -> f32 {
            self.$grid.point_majorant(p)
        }

        /// The bounds of the cells holding four points, on SIMD lanes.
        #[inline(always)]
        fn point_majorants_x4(&self, points: &$crate::medium::Points4) -> glam::Vec4 {
            self.$grid.point_majorants_x4(points)
        }
    };
}

pub(crate) use {forward_lookup_frame, forward_lookups, forward_optical_depth, majorants_of_grid};
