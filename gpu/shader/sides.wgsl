// Twin of shared/src/sides.rs: a voxel's packed mean normal (three 10-bit Q9 fields) and the
// weight it gives each face a cone travels along.

// The mean of the summed normals, Q9, three 10-bit fields.
fn pack_normal(sum: vec3<u32>, count: u32) -> u32 {
    if (count == 0u) {
        return 0u;
    }
    var packed = 0u;
    for (var a = 0u; a < 3u; a++) {
        let mean = bitcast<i32>(sum[a]) / i32(count);
        let q9 = clamp(mean >> 3u, -511, 511);
        packed |= (bitcast<u32>(q9) & 0x3ffu) << (10u * a);
    }
    return packed;
}

// Component `axis` of a packed normal, Q9.
fn normal_axis(packed: u32, axis: u32) -> i32 {
    // The field's sign bit moved to bit 31, then shifted back arithmetically.
    return bitcast<i32>(packed << (22u - 10u * axis)) >> 22u;
}

// 1 (Q12) while the voxel's surfaces face back along `face` or
// are edge on, down to 0 at a cosine of -1/8.
fn face_weight(packed: u32, face: u32) -> i32 {
    let n = normal_axis(packed, face / 2u);
    var cos = n;
    if (face % 2u == 0u) {
        cos = -n;
    }
    // Q9 to Q12 is << 3, and the ramp's slope of 8 is << 3 more.
    return clamp(ONE + (cos << 6u), 0, ONE);
}

