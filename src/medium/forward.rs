//! What a wrapper that changes only the majorants of a medium forwards unchanged: the lookups
//! (`coefficients`, `coefficients_x4`, `VECTORISED_LOOKUP`), the emission, and the closed-form
//! optical depth. One definition for `canonical::ScaledMajorant` and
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

pub(crate) use {forward_lookups, forward_optical_depth};
