//! The standard exponential by inversion, `-ln(1 - u)`, correctly rounded (Tang 1990's table
//! method, own coefficients).

use rand::Rng;

/// A standard exponential variate `-ln(1 - u)`, `u` uniform in `[0, 1)` (the [`uniform`](super::uniform) of
/// the same `u32`): finite and `>= 0`, and correctly rounded to f32 for every one of the
/// `2^24` values of `u`. Divide by a rate `mu` for a free path with pdf `mu exp(-mu s)`.
#[inline]
pub fn standard_exponential<R: Rng + ?Sized>(rng: &mut R) -> f32 {
    exponential_from_bits(rng.next_u32())
}

/// Bits of the f32 `0.70703125`, just below `sqrt(1/2)`: the reduced argument `z` of
/// [`exponential_from_bits`] lies in `[0.70703125, 1.4140625)`.
const OFFSET: u32 = 0x3f35_0000;
/// `log2` of the number of table intervals the reduced range is cut into.
const TABLE_BITS: u32 = 8;
/// Where the interval index sits in the bits of `z`.
const INDEX_SHIFT: u32 = 23 - TABLE_BITS;

/// Per interval `i` of `z`: `c_i`, close to `1 / z` on the interval and exactly representable
/// in f32 (so that `z c_i - 1` is exact in f64), and `ln(c_i)` to f64 precision.
static TABLE: [(f64, f64); 1 << TABLE_BITS] = table();

/// `ln(y)` for `y` in `[0.5, 2]` at compile time: `2 atanh(s)`, `s = (y - 1) / (y + 1)`,
/// `|s| <= 1/3`, summed until the terms no longer change the sum.
pub(super) const fn ln_const(y: f64) -> f64 {
    let s = (y - 1.0) / (y + 1.0);
    let s2 = s * s;
    let mut power = s;
    let mut sum = 0.0;
    let mut n = 1.0;
    while n < 200.0 {
        let next = sum + power / n;
        if next == sum {
            break;
        }
        sum = next;
        power *= s2;
        n += 2.0;
    }
    2.0 * sum
}

const fn table() -> [(f64, f64); 1 << TABLE_BITS] {
    let mut table = [(0.0, 0.0); 1 << TABLE_BITS];
    let one = (0x3f80_0000 - OFFSET) >> INDEX_SHIFT;
    let mut i = 0;
    while i < table.len() {
        let lo = f32::from_bits(OFFSET + ((i as u32) << INDEX_SHIFT)) as f64;
        let hi = f32::from_bits(OFFSET + ((i as u32 + 1) << INDEX_SHIFT)) as f64;
        // The two intervals that meet at z = 1 use c = 1, ln c = 0, so that near u = 0 the
        // variate -ln(z) = -ln(1 + r) keeps its full relative precision.
        let c = if i as u32 + 1 == one || i as u32 == one {
            1.0
        } else {
            (2.0 / (lo + hi)) as f32 as f64
        };
        table[i] = (c, ln_const(c));
        i += 1;
    }
    table
}

/// `-ln(1 - u)` for `u = (bits >> 8) 2^-24`, without a call into `libm` (Tang 1990's table
/// method, own coefficients).
///
/// With `j = 2^24 (1 - u)`, an integer in `[1, 2^24]`, write `j = 2^k z` with `z` in
/// `[0.707, 1.414)`, take the table entry `c` of `z`'s interval and `r = z c - 1` (exact,
/// `|r| < 2^-8`). Then
///
/// ```text
/// -ln(j 2^-24) = ((24 - k) ln 2 + ln c) - ln(1 + r),
/// ln(1 + r) = r - r^2/2 + r^3/3 - r^4/4 + r^5/5 - r^6/6 + R,   |R| < |r|^7 / 7,
/// ```
///
/// a truncation below `1e-17` relative, evaluated in f64 with a short dependency chain (no
/// division; Estrin's scheme). The integer `24 - k` keeps the terms from cancelling and the
/// table's `c = 1` next to `z = 1` keeps tiny variates exact to the last bit: the result is
/// correctly rounded to f32 for every input, which an exhaustive test checks against f64 `ln`.
#[inline]
pub(crate) fn exponential_from_bits(bits: u32) -> f32 {
    const LN_2: f64 = std::f64::consts::LN_2;
    let j = (1u32 << 24) - (bits >> 8);
    let x = (j as f32).to_bits(); // exact: j <= 2^24
    let offset = x.wrapping_sub(OFFSET);
    let k = offset >> 23; // j >= 1, so k is in 0..=24
    let i = ((offset >> INDEX_SHIFT) as usize) & ((1 << TABLE_BITS) - 1);
    let z = f64::from(f32::from_bits(x - (k << 23)));
    let (c, ln_c) = TABLE[i];
    let r = z * c - 1.0;
    let r2 = r * r;
    let ln_1p = r + r2
        * ((-1.0 / 2.0 + r * (1.0 / 3.0))
            + r2 * ((-1.0 / 4.0 + r * (1.0 / 5.0)) + r2 * (-1.0 / 6.0)));
    ((24 - k) as f64 * LN_2 + ln_c - ln_1p) as f32
}

#[cfg(test)]
mod tests {
    use super::exponential_from_bits;

    /// Every one of the 2^24 inputs against f64 `ln` rounded to f32.
    #[test]
    fn exponential_is_correctly_rounded_for_every_input() {
        let mut wrong = 0u32;
        let mut first = None;
        for top in 0u32..1 << 24 {
            let bits = top << 8;
            // `+ 0.0` turns the reference's -0 at u = 0 into the +0 we return.
            let reference = (-(f64::from((1u32 << 24) - top) / 16_777_216.0).ln()) as f32 + 0.0;
            let fast = exponential_from_bits(bits);
            if fast.to_bits() != reference.to_bits() {
                wrong += 1;
                first.get_or_insert((top, fast, reference));
            }
        }
        assert_eq!(wrong, 0, "first mismatch {first:?}");
        assert_eq!(exponential_from_bits(0), 0.0);
        assert_eq!(
            exponential_from_bits(u32::MAX),
            (24.0 * std::f64::consts::LN_2) as f32
        );
    }
}
