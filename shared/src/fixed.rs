//! Fixed-point formats and the integer primitives every kernel is built from. (One file of
//! about 500 lines, tests included: `fixed.wgsl` is its twin, and the two are read side by side.)
//!
//! Each function here is written in the subset of Rust that transcribes 1:1 to WGSL:
//! `i32`/`u32` only, wrapping arithmetic, shift amounts in `0..32`, no division by zero or by
//! a negative number, no 64-bit integers. Where a product needs more than 32 bits, it goes
//! through [`Wide`], a signed 64-bit value held in two 32-bit words; the WGSL twin lives in
//! `gpu/shader/fixed.wgsl` under the same names. The small ones the cone tracer calls at
//! every step are `#[inline]`: without it a crate that calls them cannot inline them.
//!
//! # Formats
//!
//! | name | meaning | 1.0 is | range used | rounding |
//! |---|---|---|---|---|
//! | `Q12` | real values in kernels: colours, radiance, directions, cosines, grid positions | `4096` | `i32`; colours `0..=16.0`, positions up to `±2^19` voxels | products floor (arithmetic shift) |
//! | `Q15` | barycentric and perspective weights | `32768` | `0..=1` | floor |
//! | `Q8` (log) | mip levels and base-2 logarithms | `256` | `0..=9` levels | floor, see [`crate::log2::log2_q8`] |
//! | `RGBA16` | voxels: four `Q12` channels of 16 bits, premultiplied colour (HDR: up to [`VOXEL_MAX`], just under 16.0) and alpha = opacity (`0..=4096`) | `4096` | `0..=65535` | see each resolve step |
//! | `RGBA8` | pixels and the opacity grid: 8 bits per channel | `255` | `0..=255` | see each resolve step |
//!
//! Voxelization and rasterization use their own snapped coordinate formats, documented in
//! `prepare.rs` beside the code that produces them (`VOXEL_COORD_BITS`, `SUBPIXEL_BITS`).

/// Fraction bits of the `Q12` format.
pub const Q12_BITS: u32 = 12;
/// 1.0 in `Q12`.
pub const ONE: i32 = 1 << Q12_BITS;
/// Fraction bits of the `Q15` weight format.
pub const Q15_BITS: u32 = 15;
/// 1.0 in `Q15`.
pub const ONE_Q15: i32 = 1 << Q15_BITS;

/// Accumulated opacity at which a cone counts as blocked: 0.99 in `Q12`.
pub const OPAQUE: i32 = ONE * 99 / 100;

/// A signed 64-bit integer as two 32-bit words (`hi` holds the sign), since WGSL has no `i64`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Wide {
    pub hi: i32,
    pub lo: u32,
}

/// Full 64-bit product of two `u32`s, from four 16×16-bit partial products.
pub fn umul_wide(a: u32, b: u32) -> Wide {
    let a0 = a & 0xffff;
    let a1 = a >> 16;
    let b0 = b & 0xffff;
    let b1 = b >> 16;
    let p00 = a0.wrapping_mul(b0);
    let p01 = a0.wrapping_mul(b1);
    let p10 = a1.wrapping_mul(b0);
    let p11 = a1.wrapping_mul(b1);
    let mid = (p00 >> 16)
        .wrapping_add(p01 & 0xffff)
        .wrapping_add(p10 & 0xffff);
    let lo = (p00 & 0xffff) | (mid << 16);
    let hi = p11
        .wrapping_add(p01 >> 16)
        .wrapping_add(p10 >> 16)
        .wrapping_add(mid >> 16);
    Wide { hi: hi as i32, lo }
}

/// Two's-complement negation of a wide value.
pub fn wide_neg(a: Wide) -> Wide {
    let lo = (!a.lo).wrapping_add(1);
    let carry = if lo == 0 { 1 } else { 0 };
    Wide {
        hi: (!a.hi).wrapping_add(carry),
        lo,
    }
}

/// Exact signed product `a * b` of two `i32`s.
pub fn wide_mul(a: i32, b: i32) -> Wide {
    let ua = if a < 0 {
        0u32.wrapping_sub(a as u32)
    } else {
        a as u32
    };
    let ub = if b < 0 {
        0u32.wrapping_sub(b as u32)
    } else {
        b as u32
    };
    let p = umul_wide(ua, ub);
    if (a < 0) != (b < 0) {
        wide_neg(p)
    } else {
        p
    }
}

/// Wrapping sum of two wide values.
pub fn wide_add(a: Wide, b: Wide) -> Wide {
    let lo = a.lo.wrapping_add(b.lo);
    let carry = if lo < a.lo { 1 } else { 0 };
    Wide {
        hi: a.hi.wrapping_add(b.hi).wrapping_add(carry),
        lo,
    }
}

/// A wide value from an `i32` (sign-extended).
pub fn wide_from(a: i32) -> Wide {
    Wide {
        hi: if a < 0 { -1 } else { 0 },
        lo: a as u32,
    }
}

/// -1, 0 or 1 by the sign of a wide value.
pub fn wide_sign(a: Wide) -> i32 {
    if a.hi < 0 {
        -1
    } else if a.hi == 0 && a.lo == 0 {
        0
    } else {
        1
    }
}

/// Low 32 bits of `a >> s` (arithmetic shift, so it rounds towards minus infinity), `s` in `0..32`.
pub fn wide_shr_low(a: Wide, s: u32) -> i32 {
    if s == 0 {
        a.lo as i32
    } else {
        ((a.lo >> s) | ((a.hi as u32) << (32 - s))) as i32
    }
}

/// `(a * b) >> s` with an exact 64-bit intermediate: the one fixed-point multiply that may not
/// overflow. The caller guarantees that the result fits an `i32`. (Rust has `i64`; the WGSL
/// twin computes `wide_shr_low(wide_mul(a, b), s)`, which a test shows to be the same.)
#[inline]
pub fn mul_shr(a: i32, b: i32, s: u32) -> i32 {
    ((a as i64 * b as i64) >> s) as i32
}

/// `Q12 × Q12 → Q12` for operands whose plain product fits an `i32` (|a·b| < 2^31):
/// colours, cosines and unit vectors. Floors.
#[inline]
pub fn mul12(a: i32, b: i32) -> i32 {
    a.wrapping_mul(b) >> Q12_BITS
}

/// Position of the highest set bit plus one (`0` for `0`): WGSL's `firstLeadingBit(x) + 1`.
pub fn bit_length(x: u32) -> u32 {
    32 - x.leading_zeros()
}

/// `floor(sqrt(x))`, exact, by the bit-by-bit method (16 iterations).
pub fn isqrt(x: u32) -> u32 {
    let mut rem = x;
    let mut root = 0u32;
    let mut bit = 1u32 << 30;
    for _ in 0..16 {
        let trial = root.wrapping_add(bit);
        if rem >= trial {
            rem = rem.wrapping_sub(trial);
            root = (root >> 1).wrapping_add(bit);
        } else {
            root >>= 1;
        }
        bit >>= 2;
    }
    root
}

/// Largest absolute component of a vector, as `u32` (so that `i32::MIN` is safe).
fn max_abs(v: [i32; 3]) -> u32 {
    let ax = v[0].unsigned_abs();
    let ay = v[1].unsigned_abs();
    let az = v[2].unsigned_abs();
    ax.max(ay).max(az)
}

/// Scales a vector by a power of two so that its largest component has bit length 14
/// (lies in `[2^13, 2^14)`); returns the scaled vector and the applied right shift
/// (negative: a left shift). Squares of the result then sum to less than 2^30.
fn rescale14(v: [i32; 3]) -> ([i32; 3], i32) {
    let shift = bit_length(max_abs(v)) as i32 - 14;
    if shift > 0 {
        let s = shift as u32;
        ([v[0] >> s, v[1] >> s, v[2] >> s], shift)
    } else {
        let s = (-shift) as u32;
        ([v[0] << s, v[1] << s, v[2] << s], shift)
    }
}

/// Unit vector in `Q12` along `v` (any scale). The zero vector gives zero.
/// Error: each component within 2/4096 of the exact `v/|v|`.
pub fn normalize3(v: [i32; 3]) -> [i32; 3] {
    if max_abs(v) == 0 {
        return [0, 0, 0];
    }
    let (s, _) = rescale14(v);
    let len2 = (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]) as u32;
    let len = isqrt(len2) as i32;
    [(s[0] << 12) / len, (s[1] << 12) / len, (s[2] << 12) / len]
}

/// Euclidean length of `v`, in the same units as `v`. Relative error below 2^-12.
pub fn length3(v: [i32; 3]) -> i32 {
    if max_abs(v) == 0 {
        return 0;
    }
    let (s, shift) = rescale14(v);
    let len2 = (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]) as u32;
    let len = isqrt(len2) as i32;
    if shift > 0 {
        len << (shift as u32)
    } else {
        len >> ((-shift) as u32)
    }
}

/// Dot product of two `Q12` vectors. The three products must sum below `2^31`: a unit vector
/// with one of components up to 8.0 gives at most `3·2^27` (every caller passes a unit vector;
/// two vectors of 8.0 would overflow).
#[inline]
pub fn dot12(a: [i32; 3], b: [i32; 3]) -> i32 {
    (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) >> Q12_BITS
}

/// `x^e` for a `Q12` value `x` in `0..=1.0` and an integer exponent `e` in `0..=4095`, by binary
/// exponentiation (12 rounds). Each `mul12` floors, so the result is a little low: within
/// `e·2^-12` of the exact power.
pub fn pow12(x: i32, e: u32) -> i32 {
    let mut result = ONE;
    let mut base = x;
    let mut rest = e;
    for _ in 0..12 {
        if (rest & 1) != 0 {
            result = mul12(result, base);
        }
        base = mul12(base, base);
        rest >>= 1;
    }
    result
}

/// Linear interpolation `a + (b - a)·t` with `t` in `Q12` (`0..=4096`), for values whose
/// difference times 4096 fits an `i32`.
pub fn lerp12(a: i32, b: i32, t: i32) -> i32 {
    a + mul12(b - a, t)
}

/// Componentwise `a·s` for a vector of any scale and a `Q12` scalar, with an exact intermediate.
#[inline]
pub fn scale_wide(v: [i32; 3], s: i32) -> [i32; 3] {
    [
        mul_shr(v[0], s, Q12_BITS),
        mul_shr(v[1], s, Q12_BITS),
        mul_shr(v[2], s, Q12_BITS),
    ]
}

/// `v·t` for a vector with components in `-1.0..=1.0` (`Q12`, a unit vector) and any `Q12`
/// scalar `t`: the same integers as [`scale_wide`] (its low 32 bits, wrapping alike), from
/// two 32-bit products per component, since `t = 4096·(t >> 12) + (t & 4095)` splits
/// `floor(v·t / 4096)` into `v·(t >> 12) + floor(v·(t & 4095) / 4096)`, and the second
/// product is below 2^24. (The cone tracers' step positions: WGSL computes them so, having no
/// 64-bit products; the CPU's `scale_wide` is one `i64` product and gives the same integers.)
#[inline]
pub fn scale_unit(v: [i32; 3], t: i32) -> [i32; 3] {
    v.map(|c| mul_unit(c, t))
}

/// `c·t` for one `c` in `-1.0..=1.0` (a cosine, a fraction) and any `Q12` scalar `t` (a
/// distance in voxels): [`mul12`] where `c·t` would overflow an `i32` (past `t` = 2^19, 128
/// voxels, at `c` = 1.0), by the split of [`scale_unit`].
#[inline]
pub fn mul_unit(c: i32, t: i32) -> i32 {
    let (whole, frac) = (t >> Q12_BITS, t & (ONE - 1));
    c.wrapping_mul(whole).wrapping_add((c * frac) >> Q12_BITS)
}

/// `a / b` in `Q12` (`floor(a·4096 / b)`) for `a >= 0` and `0 < b < 2^19` whose quotient
/// `a / b` is below 2^19: the whole part and the remainder's fraction divided apart, so that no
/// product passes 2^31 (WGSL has no 64-bit division). Both languages' `/` and `%` truncate.
#[inline]
pub fn div12(a: i32, b: i32) -> i32 {
    ((a / b) << Q12_BITS) + (((a % b) << Q12_BITS) / b)
}

/// `a + b`, componentwise.
#[inline]
pub fn add3(a: [i32; 3], b: [i32; 3]) -> [i32; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// `a - b`, componentwise.
#[inline]
pub fn sub3(a: [i32; 3], b: [i32; 3]) -> [i32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// Cross product of two `Q12` unit vectors, in `Q12`.
#[inline]
pub fn cross12(a: [i32; 3], b: [i32; 3]) -> [i32; 3] {
    [
        (a[1] * b[2] - a[2] * b[1]) >> Q12_BITS,
        (a[2] * b[0] - a[0] * b[2]) >> Q12_BITS,
        (a[0] * b[1] - a[1] * b[0]) >> Q12_BITS,
    ]
}

/// Packs four 8-bit channels (each already in `0..=255`) into one `u32`, red in the low byte.
pub fn pack_rgba8(r: u32, g: u32, b: u32, a: u32) -> u32 {
    r | (g << 8) | (b << 16) | (a << 24)
}

/// Channel `c` (0 = red … 3 = alpha) of a packed RGBA8 value.
pub fn channel8(p: u32, c: u32) -> u32 {
    (p >> (8 * c)) & 0xff
}

/// Largest channel of an `RGBA16` voxel, `Q12`: radiance saturates just under 16.0.
pub const VOXEL_MAX: i32 = 0xffff;

/// Packs four 16-bit channels (each already in `0..=0xffff`) into one voxel. The low word
/// holds red and green (the GPU's `grid_rg`), the high word blue and alpha (`grid_ba`): two
/// 32-bit buffers, each within a storage binding at 256³, where one of 64-bit voxels is not.
pub fn pack_rgba16(c: [u32; 4]) -> u64 {
    pack16(c[0], c[1]) as u64 | ((pack16(c[2], c[3]) as u64) << 32)
}

/// Two 16-bit halves in one word, `lo` in the low half.
pub fn pack16(lo: u32, hi: u32) -> u32 {
    lo | (hi << 16)
}

/// Channel `c` (0 = red … 3 = alpha) of an `RGBA16` voxel.
#[inline]
pub fn channel16(v: u64, c: u32) -> u32 {
    ((v >> (16 * c)) & 0xffff) as u32
}

/// Converts a real value to `Q12`, rounding to nearest. Host side only.
pub fn to_q12(x: f64) -> i32 {
    (x * ONE as f64)
        .round()
        .clamp(i32::MIN as f64, i32::MAX as f64) as i32
}

/// Converts a `Q12` value back to a real number. Host side (tests, reports) only.
pub fn from_q12(x: i32) -> f64 {
    x as f64 / ONE as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic stream of test values spanning every magnitude of an `i32`.
    fn samples() -> Vec<i32> {
        let mut v = vec![
            0,
            1,
            -1,
            2,
            -2,
            i32::MAX,
            i32::MIN,
            i32::MIN + 1,
            4096,
            -4096,
        ];
        let mut x: u32 = 0x9e37_79b9;
        for i in 0..2000 {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            v.push((x >> (i % 31)) as i32 * if i % 2 == 0 { 1 } else { -1 });
        }
        v
    }

    fn wide_to_i64(w: Wide) -> i64 {
        ((w.hi as i64) << 32) | w.lo as i64
    }

    #[test]
    fn wide_mul_is_exact() {
        let s = samples();
        for &a in &s {
            for &b in s.iter().step_by(37) {
                assert_eq!(
                    wide_to_i64(wide_mul(a, b)),
                    a as i64 * b as i64,
                    "{a} * {b}"
                );
            }
        }
    }

    #[test]
    fn wide_add_neg_sign_and_shift_are_exact() {
        let s = samples();
        for (i, &a) in s.iter().enumerate() {
            let b = s[(i * 7 + 3) % s.len()];
            let x = wide_mul(a, b);
            let y = wide_from(b);
            let exact = a as i64 * b as i64;
            assert_eq!(wide_to_i64(wide_add(x, y)), exact.wrapping_add(b as i64));
            assert_eq!(wide_to_i64(wide_neg(x)), exact.wrapping_neg());
            assert_eq!(wide_sign(x), exact.signum() as i32);
            for shift in [0u32, 1, 12, 15, 31] {
                assert_eq!(wide_shr_low(x, shift), (exact >> shift) as i32);
            }
        }
    }

    #[test]
    fn isqrt_is_floor_sqrt() {
        for &a in &samples() {
            let x = a as u32;
            let r = isqrt(x) as u64;
            assert!(
                r * r <= x as u64 && (r + 1) * (r + 1) > x as u64,
                "isqrt({x}) = {r}"
            );
        }
        assert_eq!(isqrt(u32::MAX), 65535);
    }

    #[test]
    fn normalize_and_length_within_stated_bounds() {
        let s = samples();
        for i in 0..s.len() - 2 {
            // Keep components within the range the kernels use (positions up to 2^23).
            let v = [s[i] >> 8, s[i + 1] >> 9, s[i + 2] >> 10];
            if v == [0, 0, 0] {
                continue;
            }
            let exact =
                ((v[0] as f64).powi(2) + (v[1] as f64).powi(2) + (v[2] as f64).powi(2)).sqrt();
            let n = normalize3(v);
            for c in 0..3 {
                let e = v[c] as f64 / exact * 4096.0;
                assert!((n[c] as f64 - e).abs() <= 2.0, "normalize3({v:?}) = {n:?}");
            }
            let l = length3(v) as f64;
            assert!(
                (l - exact).abs() <= exact / 4096.0 + 1.0,
                "length3({v:?}) = {l}, exact {exact}"
            );
        }
    }

    #[test]
    fn pow12_within_bound() {
        for x in (0..=4096).step_by(61) {
            for e in [0u32, 1, 2, 3, 7, 16, 65, 200, 1024, 4095] {
                let exact = (x as f64 / 4096.0).powi(e as i32) * 4096.0;
                let got = pow12(x, e) as f64;
                assert!(
                    got <= exact + 1e-6 && got >= exact - e as f64 - 1.0,
                    "pow12({x}, {e}) = {got}, exact {exact}"
                );
            }
        }
    }

    #[test]
    fn mul_shr_is_the_wide_product_shifted() {
        let s = samples();
        for (i, &a) in s.iter().enumerate() {
            for &b in s.iter().skip(i % 41).step_by(41) {
                for shift in [0u32, 1, 4, 8, 12, 20, 31] {
                    assert_eq!(
                        mul_shr(a, b, shift),
                        wide_shr_low(wide_mul(a, b), shift),
                        "({a} * {b}) >> {shift}"
                    );
                }
            }
        }
    }

    #[test]
    fn scale_unit_is_scale_wide_for_unit_components() {
        let s = samples();
        for (i, &t) in s.iter().enumerate() {
            let v = [
                s[(i * 3 + 1) % s.len()],
                s[(i * 5 + 2) % s.len()],
                s[(i * 7 + 3) % s.len()],
            ]
            .map(|c| c.rem_euclid(2 * ONE + 1) - ONE);
            for v in [v, [ONE, -ONE, 0], [-ONE, ONE, 1]] {
                assert_eq!(scale_unit(v, t), scale_wide(v, t), "{v:?} * {t}");
            }
        }
    }

    /// `div12` is the exact floored `Q12` quotient wherever its bounds hold.
    #[test]
    fn div12_is_the_floored_quotient() {
        let s = samples();
        for &a in s.iter().filter(|&&a| a >= 0) {
            for &b in s.iter().step_by(13) {
                let b = (b.unsigned_abs() >> 13) as i32;
                if b == 0 || a / b >= 1 << 19 {
                    continue;
                }
                assert_eq!(
                    div12(a, b) as i64,
                    ((a as i64) << 12) / b as i64,
                    "{a} / {b}"
                );
            }
        }
    }

    #[test]
    fn mul_shr_floors() {
        assert_eq!(mul_shr(-1, 1, 12), -1);
        assert_eq!(mul_shr(1 << 20, 1 << 20, 12), 1 << 28);
        assert_eq!(mul_shr(-(1 << 22), 3 << 12, 12), -(3 << 22));
    }

    #[test]
    fn rgba8_round_trips() {
        let p = pack_rgba8(1, 2, 3, 255);
        assert_eq!([0, 1, 2, 3].map(|c| channel8(p, c)), [1, 2, 3, 255]);
        let v = pack_rgba16([1, 0xffff, 3, 4096]);
        assert_eq!([0, 1, 2, 3].map(|c| channel16(v, c)), [1, 0xffff, 3, 4096]);
    }
}
