// Twin of shared/src/fixed.rs: the integer primitives every kernel is built from.
// Same names, same operations in the same order. Formats are documented there.

struct Wide {
    hi: i32,
    lo: u32,
}

fn umul_wide(a: u32, b: u32) -> Wide {
    let a0 = a & 0xffffu;
    let a1 = a >> 16u;
    let b0 = b & 0xffffu;
    let b1 = b >> 16u;
    let p00 = a0 * b0;
    let p01 = a0 * b1;
    let p10 = a1 * b0;
    let p11 = a1 * b1;
    let mid = (p00 >> 16u) + (p01 & 0xffffu) + (p10 & 0xffffu);
    let lo = (p00 & 0xffffu) | (mid << 16u);
    let hi = p11 + (p01 >> 16u) + (p10 >> 16u) + (mid >> 16u);
    return Wide(bitcast<i32>(hi), lo);
}

fn wide_neg(a: Wide) -> Wide {
    let lo = (~a.lo) + 1u;
    let carry = select(0, 1, lo == 0u);
    return Wide((~a.hi) + carry, lo);
}

fn wide_mul(a: i32, b: i32) -> Wide {
    var ua = bitcast<u32>(a);
    if (a < 0) { ua = 0u - bitcast<u32>(a); }
    var ub = bitcast<u32>(b);
    if (b < 0) { ub = 0u - bitcast<u32>(b); }
    let p = umul_wide(ua, ub);
    if ((a < 0) != (b < 0)) {
        return wide_neg(p);
    }
    return p;
}

fn wide_add(a: Wide, b: Wide) -> Wide {
    let lo = a.lo + b.lo;
    let carry = select(0, 1, lo < a.lo);
    return Wide(a.hi + b.hi + carry, lo);
}

fn wide_from(a: i32) -> Wide {
    return Wide(select(0, -1, a < 0), bitcast<u32>(a));
}

fn wide_sign(a: Wide) -> i32 {
    if (a.hi < 0) {
        return -1;
    } else if (a.hi == 0 && a.lo == 0u) {
        return 0;
    }
    return 1;
}

fn wide_shr_low(a: Wide, s: u32) -> i32 {
    if (s == 0u) {
        return bitcast<i32>(a.lo);
    }
    return bitcast<i32>((a.lo >> s) | (bitcast<u32>(a.hi) << (32u - s)));
}

fn mul_shr(a: i32, b: i32, s: u32) -> i32 {
    return wide_shr_low(wide_mul(a, b), s);
}

fn mul12(a: i32, b: i32) -> i32 {
    return (a * b) >> Q12_BITS;
}

fn bit_length(x: u32) -> u32 {
    if (x == 0u) {
        return 0u;
    }
    return firstLeadingBit(x) + 1u;
}

fn isqrt(x: u32) -> u32 {
    var rem = x;
    var root = 0u;
    var bit = 1u << 30u;
    for (var i = 0; i < 16; i++) {
        let trial = root + bit;
        if (rem >= trial) {
            rem = rem - trial;
            root = (root >> 1u) + bit;
        } else {
            root = root >> 1u;
        }
        bit = bit >> 2u;
    }
    return root;
}

fn max_abs(v: vec3<i32>) -> u32 {
    let a = bitcast<vec3<u32>>(abs(v));
    return max(max(a.x, a.y), a.z);
}

struct Rescaled {
    v: vec3<i32>,
    shift: i32,
}

fn rescale14(v: vec3<i32>) -> Rescaled {
    let shift = i32(bit_length(max_abs(v))) - 14;
    if (shift > 0) {
        return Rescaled(v >> vec3<u32>(u32(shift)), shift);
    }
    return Rescaled(v << vec3<u32>(u32(-shift)), shift);
}

fn normalize3(v: vec3<i32>) -> vec3<i32> {
    if (max_abs(v) == 0u) {
        return vec3<i32>(0);
    }
    let s = rescale14(v).v;
    let len2 = u32(s.x * s.x + s.y * s.y + s.z * s.z);
    let len = i32(isqrt(len2));
    return vec3<i32>((s.x << 12u) / len, (s.y << 12u) / len, (s.z << 12u) / len);
}

fn length3(v: vec3<i32>) -> i32 {
    if (max_abs(v) == 0u) {
        return 0;
    }
    let r = rescale14(v);
    let s = r.v;
    let len2 = u32(s.x * s.x + s.y * s.y + s.z * s.z);
    let len = i32(isqrt(len2));
    if (r.shift > 0) {
        return len << u32(r.shift);
    }
    return len >> u32(-r.shift);
}

fn dot12(a: vec3<i32>, b: vec3<i32>) -> i32 {
    return (a.x * b.x + a.y * b.y + a.z * b.z) >> Q12_BITS;
}

fn pow12(x: i32, e: u32) -> i32 {
    var result = ONE;
    var base = x;
    var rest = e;
    for (var i = 0; i < 12; i++) {
        if ((rest & 1u) != 0u) {
            result = mul12(result, base);
        }
        base = mul12(base, base);
        rest = rest >> 1u;
    }
    return result;
}

fn lerp12(a: i32, b: i32, t: i32) -> i32 {
    return a + mul12(b - a, t);
}

fn scale_wide(v: vec3<i32>, s: i32) -> vec3<i32> {
    return vec3<i32>(mul_shr(v.x, s, Q12_BITS), mul_shr(v.y, s, Q12_BITS), mul_shr(v.z, s, Q12_BITS));
}

// v·t for components of v in -1.0..=1.0 (Q12): scale_wide's value from 32-bit products.
fn scale_unit(v: vec3<i32>, t: i32) -> vec3<i32> {
    let whole = t >> Q12_BITS;
    let frac = t & (ONE - 1);
    return v * whole + ((v * frac) >> vec3<u32>(Q12_BITS));
}

// c·t for one c in -1.0..=1.0 and any Q12 t: mul12 where c·t would overflow (scale_unit's split).
fn mul_unit(c: i32, t: i32) -> i32 {
    return c * (t >> Q12_BITS) + ((c * (t & (ONE - 1))) >> Q12_BITS);
}

fn div12(a: i32, b: i32) -> i32 {
    return ((a / b) << Q12_BITS) + (((a % b) << Q12_BITS) / b);
}

fn cross12(a: vec3<i32>, b: vec3<i32>) -> vec3<i32> {
    return vec3<i32>(
        (a.y * b.z - a.z * b.y) >> Q12_BITS,
        (a.z * b.x - a.x * b.z) >> Q12_BITS,
        (a.x * b.y - a.y * b.x) >> Q12_BITS,
    );
}

fn pack_rgba8(r: u32, g: u32, b: u32, a: u32) -> u32 {
    return r | (g << 8u) | (b << 16u) | (a << 24u);
}

fn channel8(p: u32, c: u32) -> u32 {
    return (p >> (8u * c)) & 0xffu;
}

// An RGBA16 voxel is two words: red | green << 16 in grid_rg, blue | alpha << 16 in grid_ba.

fn pack16(lo: u32, hi: u32) -> u32 {
    return lo | (hi << 16u);
}

fn half16(word: u32, half: u32) -> u32 {
    return (word >> (16u * half)) & 0xffffu;
}
