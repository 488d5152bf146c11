//! The `Q8` base-2 logarithm that picks a cone sample's mip level: the integer part from the
//! bit length, eight fraction bits read from a table of 32 KiB, one entry per mantissa,
//! made at compile time by repeated squaring. Twin: `gpu/shader/log2.wgsl`, which reads the
//! same table from a storage buffer ([`log2_fraction_words`]).

use crate::fixed::bit_length;

/// The fraction bits of `log2(m / 2^15)` for each mantissa `m` in `[2^15, 2^16)`, at
/// `m - 2^15`, by eight rounds of squaring: each round squares the mantissa, and where the
/// square reaches 2.0 halves it and sets the next bit.
static LOG2_FRACTIONS: [u8; 1 << 15] = {
    let mut table = [0u8; 1 << 15];
    let mut k = 0;
    while k < table.len() {
        let mut m = (k as u32) + (1 << 15);
        let mut frac = 0u8;
        let mut i = 0;
        while i < 8 {
            m = (m * m) >> 15;
            if m >= (1 << 16) {
                m >>= 1;
                frac |= 1 << (7 - i);
            }
            i += 1;
        }
        table[k] = frac;
        k += 1;
    }
    table
};

/// Words of [`log2_fraction_words`].
pub const LOG2_FRACTION_WORDS: usize = LOG2_FRACTIONS.len() / 4;

/// `log2(x / 4096)` in `Q8` for a `Q12` value `x > 0`. Floors: the result is within 2/256
/// below the exact value, never above. `x <= 0` gives the minimum, -12·256.
#[inline(always)]
pub fn log2_q8(x: i32) -> i32 {
    if x <= 0 {
        return -12 * 256;
    }
    let ux = x as u32;
    let e = bit_length(ux) - 1;
    // Mantissa in [2^15, 2^16): 1.0 <= m / 2^15 < 2.
    let m = if e >= 15 {
        ux >> (e - 15)
    } else {
        ux << (15 - e)
    };
    (e as i32 - 12) * 256 + LOG2_FRACTIONS[(m - (1 << 15)) as usize] as i32
}

/// The table as the GPU reads it: four fractions a word, the first in the low byte.
pub fn log2_fraction_words() -> Vec<u32> {
    LOG2_FRACTIONS
        .chunks_exact(4)
        .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// [`log2_q8`] computed by its eight squarings at run time, as the table was made.
    fn by_squaring(x: i32) -> i32 {
        if x <= 0 {
            return -12 * 256;
        }
        let ux = x as u32;
        let e = bit_length(ux) - 1;
        let mut m = if e >= 15 {
            ux >> (e - 15)
        } else {
            ux << (15 - e)
        };
        let mut frac = 0i32;
        for i in 0..8u32 {
            m = (m * m) >> 15;
            if m >= (1 << 16) {
                m >>= 1;
                frac |= 1 << (7 - i);
            }
        }
        (e as i32 - 12) * 256 + frac
    }

    /// The table's logarithm is the squarings', for every mantissa at every exponent (the
    /// bits below a mantissa are set to a varying pattern: they are shifted out).
    #[test]
    fn the_log2_table_is_the_squarings() {
        for x in -3..=1 << 16 {
            assert_eq!(log2_q8(x), by_squaring(x), "{x}");
        }
        for e in 16..31u32 {
            for m in 1u32 << 15..1 << 16 {
                let low = (m.wrapping_mul(0x9e37_79b9) >> 3) & ((1 << (e - 15)) - 1);
                let x = ((m << (e - 15)) | low) as i32;
                assert_eq!(log2_q8(x), by_squaring(x), "{x}");
            }
        }
        assert_eq!(log2_q8(i32::MAX), by_squaring(i32::MAX));
    }

    #[test]
    fn log2_q8_floors_within_two_steps() {
        for x in (1..(1 << 22))
            .step_by(997)
            .chain([1, 2, 4095, 4096, 4097, i32::MAX])
        {
            let exact = (x as f64 / 4096.0).log2() * 256.0;
            let got = log2_q8(x) as f64;
            assert!(
                got <= exact + 1e-9 && got >= exact - 2.0,
                "log2_q8({x}) = {got}, exact {exact}"
            );
        }
    }

    /// The GPU's words hold the table's bytes in order.
    #[test]
    fn the_words_hold_the_table() {
        let words = log2_fraction_words();
        assert_eq!(words.len(), LOG2_FRACTION_WORDS);
        for (k, &f) in LOG2_FRACTIONS.iter().enumerate() {
            assert_eq!((words[k / 4] >> (8 * (k % 4))) & 255, f as u32, "{k}");
        }
    }
}
