//! The gamma lookup table of the final image: linear `Q12` to display 8-bit.

use crate::fixed::ONE;

/// Entries of the gamma lookup table: one per `Q12` value in `0..=1.0`.
pub const GAMMA_LUT_SIZE: usize = ONE as usize + 1;

/// `round(255 · x^(1/gamma))` for `x = i / 4096`.
pub fn gamma_lut(gamma: f32) -> Vec<u32> {
    (0..GAMMA_LUT_SIZE)
        .map(|i| (255.0 * (i as f64 / ONE as f64).powf(1.0 / gamma as f64)).round() as u32)
        .collect()
}
