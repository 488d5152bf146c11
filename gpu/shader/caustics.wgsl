// Twin of reference/src/caustics.rs: the light through glass and off mirrors at one surface
// point, from the frame's caustic samples (shared/src/caustics.rs) less than a voxel away on
// surfaces facing within about 45° of its normal, weighed by 1 − d² and averaged. The stage
// declares `caustic_samples` (KernelCaustic, sorted by bin of 2³ voxels) and `caustic_bins`
// (each bin's first sample, then their count). FACING_COS is generated from the Rust constant.

fn caustic_light(pos: vec3<i32>, n: vec3<i32>) -> vec3<i32> {
    let bins = i32(params.resolution / 2u);
    // The bins of 2 voxels (`pos >> 13`) that the voxel around `pos` on each side overlaps.
    let lo = clamp((pos - vec3<i32>(ONE)) >> vec3<u32>(13u), vec3<i32>(0), vec3<i32>(bins - 1));
    let hi = clamp((pos + vec3<i32>(ONE)) >> vec3<u32>(13u), vec3<i32>(0), vec3<i32>(bins - 1));
    var weights = 0u;
    var sums = vec3<u32>(0u);
    for (var z = lo.z; z <= hi.z; z++) {
        for (var y = lo.y; y <= hi.y; y++) {
            for (var x = lo.x; x <= hi.x; x++) {
                let bin = u32(x + bins * (y + bins * z));
                for (var i = caustic_bins[bin]; i < caustic_bins[bin + 1u]; i++) {
                    let s = caustic_samples[i];
                    let d = s.position - pos;
                    if (dot12(n, s.normal) < FACING_COS || any(abs(d) >= vec3<i32>(ONE))) {
                        continue;
                    }
                    // d² in Q24 below 3·2^24; the weight in Q8 keeps the sums in a u32.
                    let d2 = d.x * d.x + d.y * d.y + d.z * d.z;
                    if (d2 >= ONE * ONE) {
                        continue;
                    }
                    let w = u32((ONE * ONE - d2) >> 16u);
                    weights += w;
                    sums += w * vec3<u32>(s.value);
                }
            }
        }
    }
    if (weights == 0u) {
        return vec3<i32>(0);
    }
    return vec3<i32>(sums / weights);
}
