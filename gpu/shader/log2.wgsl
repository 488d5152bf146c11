// Twin of shared/src/log2.rs: the Q8 log2 of a Q12 value, its fraction bits read from the
// table by mantissa, four a word (`log2_fractions`, which the host writes once per frame
// shape; the stage that includes this file declares it).
fn log2_q8(x: i32) -> i32 {
    if (x <= 0) {
        return -12 * 256;
    }
    let ux = bitcast<u32>(x);
    let e = bit_length(ux) - 1u;
    var m: u32;
    if (e >= 15u) {
        m = ux >> (e - 15u);
    } else {
        m = ux << (15u - e);
    }
    let k = m - (1u << 15u);
    let frac = (log2_fractions[k >> 2u] >> (8u * (k & 3u))) & 255u;
    return (i32(e) - 12) * 256 + i32(frac);
}
