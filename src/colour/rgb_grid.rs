//! Three density grids, one per colour channel: Mitsuba's three-channel `.vol` data.

use super::{
    ChromaticCoefficients, ChromaticError, ChromaticMedium, ChromaticScale, ChromaticSegment, Rgb,
};
use crate::medium::{
    Coarseness, DensityScale, Grid, GridMajorants, MajorantSegment, Medium, Points4, VolError,
    read_vol_data,
};
use crate::{Aabb, Ray};
use glam::Vec3;
use std::io::Read;

/// A grid with one density field per colour channel, `d_c(x)`, times per-channel
/// cross-sections: `mu_a_c = sigma_a_c d_c`, `mu_s_c = sigma_s_c d_c` (the `.vol` format's
/// `channels = 3`, read by [`RgbGrid::read_vol`]).
///
/// Lookups interpolate each channel's grid (trilinear, the [`Grid`] conventions; three
/// four-lane SSE2 lookups per batch). The pieces come from one *envelope* grid of the voxel-wise
/// maximum `E_v = max_c d_c(v)`: its majorant grid bounds the interpolation of any field whose
/// voxels lie below `E`'s (the cell bound is the largest voxel of the cell's footprint,
/// widened for the interpolation's rounding), so `majorant_c = mu_t_at_c(M_E)` bounds every
/// channel, as computed in f32; the per-channel minorant is `0` (the envelope's minorant does
/// not bound the channels from below), so residual ratio tracking has no control here.
///
/// ```
/// use glam::Vec3;
/// use volumetrics::colour::{ChromaticMedium, ChromaticScale, Rgb, RgbGrid};
/// use volumetrics::Aabb;
///
/// // Two voxels along x; red dense on the left, blue on the right.
/// let voxels = vec![3.0, 1.0, 0.0, 0.0, 1.0, 3.0]; // channel fastest, then x
/// let scale = ChromaticScale::new(Rgb::ZERO, Rgb::ONE).unwrap();
/// let grid = RgbGrid::new([2, 1, 1], &voxels, Aabb::UNIT, scale).unwrap();
/// let c = grid.coefficients(Vec3::new(0.25, 0.5, 0.5));
/// assert_eq!(c.mu_t(), Rgb::new(3.0, 1.0, 0.0));
/// ```
#[derive(Clone, Debug)]
pub struct RgbGrid {
    channels: [Grid; 3],
    envelope: Grid,
    scale: ChromaticScale<Rgb>,
}

impl RgbGrid {
    /// A grid of `resolution` voxels with three densities each (`voxels[3 v + c]`, channel
    /// fastest, then x, y, z: the `.vol` layout) filling `bounds`, scaled per channel by
    /// `scale`, with `min(16, n)` majorant cells per axis.
    pub fn new(
        resolution: [usize; 3],
        voxels: &[f32],
        bounds: Aabb,
        scale: ChromaticScale<Rgb>,
    ) -> Result<Self, ChromaticError> {
        let unit = DensityScale::new(0.0, 1.0).expect("unit scale");
        let count = voxels.len() / 3;
        if voxels.len() % 3 != 0 {
            return Err(ChromaticError::InvalidData);
        }
        let channel = |c: usize| -> Result<Grid, ChromaticError> {
            let v: Vec<f32> = (0..count).map(|i| voxels[3 * i + c]).collect();
            Grid::new(resolution, v, bounds, unit).map_err(|_| ChromaticError::InvalidData)
        };
        let channels = [channel(0)?, channel(1)?, channel(2)?];
        let envelope: Vec<f32> = (0..count)
            .map(|i| voxels[3 * i].max(voxels[3 * i + 1]).max(voxels[3 * i + 2]))
            .collect();
        let densest = envelope.iter().fold(0.0f32, |m, &d| m.max(d));
        let envelope = Grid::new(resolution, envelope, bounds, unit)
            .map_err(|_| ChromaticError::InvalidData)?;
        // The largest majorant a cell can hold, through the scale (as the grey grid checks).
        let widened = f32::from_bits(densest.to_bits() + 3);
        if !scale.mu_t_at(widened).is_finite() {
            return Err(ChromaticError::Overflow);
        }
        Ok(Self {
            channels,
            envelope,
            scale,
        })
    }

    /// A three-channel `.vol` file (Mitsuba's format, `channels = 3`), placed in the file's
    /// box as [`Grid::read_vol`] does.
    pub fn read_vol<R: Read>(reader: R, scale: ChromaticScale<Rgb>) -> Result<Self, VolError> {
        let (resolution, bounds, voxels) = read_vol_data(reader, 3)?;
        Self::new(resolution, &voxels, bounds, scale).map_err(|e| match e {
            ChromaticError::Overflow => VolError::InvalidGrid(crate::medium::GridError::Overflow),
            _ => VolError::InvalidGrid(crate::medium::GridError::InvalidDensity { index: 0 }),
        })
    }

    /// The density grid of channel `c` (unit scale: its `mu_t` is the density).
    pub fn channel(&self, c: usize) -> Option<&Grid> {
        self.channels.get(c)
    }

    /// The per-channel cross-sections.
    pub fn scale(&self) -> ChromaticScale<Rgb> {
        self.scale
    }

    #[inline(always)]
    fn segment(&self, s: MajorantSegment) -> ChromaticSegment<Rgb> {
        ChromaticSegment {
            t_min: s.t_min,
            t_max: s.t_max,
            majorant: self.scale.mu_t_at(s.majorant),
            minorant: Rgb::ZERO,
        }
    }
}

/// The pieces of an [`RgbGrid`]: the envelope's, per channel.
pub struct RgbGridMajorants<'a> {
    inner: GridMajorants<'a>,
    grid: &'a RgbGrid,
}

impl Iterator for RgbGridMajorants<'_> {
    type Item = ChromaticSegment<Rgb>;

    #[inline(always)]
    fn next(&mut self) -> Option<ChromaticSegment<Rgb>> {
        self.inner.next().map(|s| self.grid.segment(s))
    }
}

impl ChromaticMedium<Rgb> for RgbGrid {
    type Majorants<'a> = RgbGridMajorants<'a>;

    type Lanes<'a> = [ChromaticCoefficients<Rgb>; 4];

    const VECTORISED_LOOKUP: bool = true;

    #[inline(always)]
    fn coefficients(&self, p: Vec3) -> ChromaticCoefficients<Rgb> {
        let d = Rgb::new(
            self.channels[0].density(p),
            self.channels[1].density(p),
            self.channels[2].density(p),
        );
        ChromaticCoefficients::new(self.scale.sigma_a() * d, self.scale.sigma_s() * d)
    }

    #[inline(always)]
    fn coefficients_x4(&self, points: &Points4, lanes: usize) -> [ChromaticCoefficients<Rgb>; 4] {
        let d = self
            .channels
            .each_ref()
            .map(|g| g.coefficients_x4(points, lanes).mu_t().to_array());
        std::array::from_fn(|k| {
            let d = Rgb::new(d[0][k], d[1][k], d[2][k]);
            ChromaticCoefficients::new(self.scale.sigma_a() * d, self.scale.sigma_s() * d)
        })
    }

    super::medium::finest_majorants!(ChromaticSegment<Rgb>);

    /// The envelope's pieces at `coarseness` (its majorant grid's pyramid, when it has one).
    #[inline(always)]
    fn majorants_with(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        coarseness: Coarseness,
    ) -> Self::Majorants<'_> {
        RgbGridMajorants {
            inner: self.envelope.majorants_with(ray, t_min, t_max, coarseness),
            grid: self,
        }
    }

    #[inline(always)]
    fn single_majorant_with(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        coarseness: Coarseness,
    ) -> Option<Option<ChromaticSegment<Rgb>>> {
        self.envelope
            .single_majorant_with(ray, t_min, t_max, coarseness)
            .map(|s| s.map(|s| self.segment(s)))
    }
}
