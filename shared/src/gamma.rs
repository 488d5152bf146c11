//! The final quantization: linear `Q12` through the gamma lookup table to display 8-bit, with
//! an optional ordered dither.

use crate::fixed::ONE;

/// Entries of the gamma lookup table: one per `Q12` value in `0..=1.0`.
pub const GAMMA_LUT_SIZE: usize = ONE as usize + 1;

/// Fraction bits of the table's display values.
pub const GAMMA_FRACTION_BITS: u32 = 4;

/// `round(16 · 255 · x^(1/gamma))` for `x = i / 4096`: the display value with 4 fraction bits,
/// for the dither to round.
pub fn gamma_lut(gamma: f32) -> Vec<u32> {
    let scale = (255 << GAMMA_FRACTION_BITS) as f64;
    (0..GAMMA_LUT_SIZE)
        .map(|i| (scale * (i as f64 / ONE as f64).powf(1.0 / gamma as f64)).round() as u32)
        .collect()
}

/// The 4×4 Bayer threshold (`0..16`) of pixel `(x, y)`: the bits of `x ^ y` and `y`
/// interleaved, low bits first, so that every 4×4 block holds each threshold once.
pub fn bayer4(x: u32, y: u32) -> u32 {
    let v = x ^ y;
    ((v & 1) << 3) | ((y & 1) << 2) | (v & 2) | ((y & 2) >> 1)
}

/// The display 8-bit value of table entry `value` at pixel `(x, y)`: rounded, or dithered by
/// adding the pixel's Bayer threshold before dropping the fraction bits.
pub fn quantize(value: u32, x: u32, y: u32, dither: bool) -> u32 {
    let threshold = if dither { bayer4(x, y) } else { 8 };
    ((value + threshold) >> GAMMA_FRACTION_BITS).min(255)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bayer4_is_the_standard_matrix() {
        let expected = [0, 8, 2, 10, 12, 4, 14, 6, 3, 11, 1, 9, 15, 7, 13, 5];
        for y in 0..4 {
            for x in 0..4 {
                assert_eq!(bayer4(x, y), expected[(4 * y + x) as usize], "({x}, {y})");
                assert_eq!(bayer4(x + 4, y + 8), bayer4(x, y));
            }
        }
    }

    /// Over a 4×4 block a dithered value averages to the exact one within 1/32, where
    /// rounding is off by up to 1/2; full scale stays 255.
    #[test]
    fn dither_averages_to_the_exact_value() {
        let lut = gamma_lut(2.2);
        for &i in &[1usize, 37, 500, 2049, 4095] {
            let exact = lut[i] as f64 / 16.0;
            let mean = (0..16)
                .map(|k| quantize(lut[i], k % 4, k / 4, true) as f64)
                .sum::<f64>()
                / 16.0;
            assert!(
                (mean - exact).abs() <= 1.0 / 32.0 + 1e-9,
                "{i}: {mean} vs {exact}"
            );
        }
        assert_eq!(quantize(lut[4096], 3, 3, true), 255);
        assert_eq!(quantize(lut[0], 3, 3, true), 0);
    }
}
