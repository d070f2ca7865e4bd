use crate::Ray;
use crate::medium::{MajorantSegment, Medium, forward_lookups, forward_optical_depth};
use std::fmt;

/// A medium whose majorants are `k` times those of `inner`: `k = 1` tight (passed through
/// unchanged), `k = 10` or `1000` loose, `k = 0.5` UNDERESTIMATED (half the true maximum of
/// each piece, so lookups exceed it: the known failure of delta tracking, reported by the
/// `debug-checks` feature). Coefficients and optical depth are `inner`'s.
///
/// Minorants: a piece keeps its minorant when it stays strictly below the scaled majorant,
/// else gets `0`; so a scaled piece never promises a constant `mu_t` (`minorant ==
/// majorant`) that it does not have, and the minorant stays a true lower bound. Infinite
/// pieces (constant by contract) pass through unscaled: the contract allows only constant
/// pieces to be infinite, and a non-constant infinite piece with an underestimated majorant
/// would let ratio tracking walk forever with factors of modulus `1`.
///
/// ```
/// use glam::Vec3;
/// use volumetrics::canonical::{Constant, ScaledMajorant, Slab};
/// use volumetrics::{Medium, Ray};
///
/// let slab = Slab::new(Constant::new(2.0, 1.0).unwrap(), 1.0).unwrap();
/// let ray = Ray::new(Vec3::new(-1.0, 0.5, 0.5), Vec3::X).unwrap();
/// let loose = ScaledMajorant::new(slab.clone(), 10.0).unwrap();
/// let piece = loose.majorants(&ray, 0.0, 5.0).next().unwrap();
/// assert_eq!((piece.minorant, piece.majorant), (2.0, 20.0));
/// let under = ScaledMajorant::new(slab, 0.5).unwrap();
/// let piece = under.majorants(&ray, 0.0, 5.0).next().unwrap();
/// assert_eq!((piece.minorant, piece.majorant), (0.0, 1.0));
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct ScaledMajorant<M> {
    inner: M,
    factor: f32,
}

/// Why a [`ScaledMajorant`] could not be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ScaledMajorantError {
    /// The factor is not finite and positive.
    InvalidFactor,
}

impl fmt::Display for ScaledMajorantError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("majorant scale factor must be finite and > 0")
    }
}

impl std::error::Error for ScaledMajorantError {}

impl<M> ScaledMajorant<M> {
    /// `inner` with every finite majorant multiplied by `factor > 0`.
    pub fn new(inner: M, factor: f32) -> Result<Self, ScaledMajorantError> {
        if !(factor.is_finite() && factor > 0.0) {
            return Err(ScaledMajorantError::InvalidFactor);
        }
        Ok(Self { inner, factor })
    }

    /// The wrapped medium.
    pub fn inner(&self) -> &M {
        &self.inner
    }

    /// The scale factor `k`.
    pub fn factor(&self) -> f32 {
        self.factor
    }
}

/// The majorant pieces of a [`ScaledMajorant`].
#[derive(Clone, Debug)]
pub struct ScaledMajorants<I> {
    inner: I,
    factor: f32,
}

impl<I: Iterator<Item = MajorantSegment>> Iterator for ScaledMajorants<I> {
    type Item = MajorantSegment;

    #[inline]
    fn next(&mut self) -> Option<MajorantSegment> {
        let piece = self.inner.next()?;
        if self.factor == 1.0 || piece.t_max.is_infinite() {
            return Some(piece);
        }
        // Held at f32::MAX (still a bound: the inner majorant is finite) so that a large
        // factor cannot make a piece's rate infinite.
        let majorant = (piece.majorant * self.factor).min(f32::MAX);
        Some(MajorantSegment {
            majorant,
            minorant: if piece.minorant < majorant {
                piece.minorant
            } else {
                0.0
            },
            ..piece
        })
    }
}

impl<M: Medium> Medium for ScaledMajorant<M> {
    type Majorants<'a>
        = ScaledMajorants<M::Majorants<'a>>
    where
        M: 'a;

    forward_lookups!(inner);

    fn majorants(&self, ray: &Ray, t_min: f32, t_max: f32) -> Self::Majorants<'_> {
        ScaledMajorants {
            inner: self.inner.majorants(ray, t_min, t_max),
            factor: self.factor,
        }
    }

    fn majorants_with(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        coarseness: crate::medium::Coarseness,
    ) -> Self::Majorants<'_> {
        ScaledMajorants {
            inner: self.inner.majorants_with(ray, t_min, t_max, coarseness),
            factor: self.factor,
        }
    }
}

forward_optical_depth!(ScaledMajorant, inner);
