// How a pixel keeps its nearest (depth, triangle) with one 64-bit atomic (visibility.wgsl's
// `keep`), in one raster pass: `(depth << 32) | triangle` under atomicMin is the minimum
// depth and, at it, the minimum triangle, the two passes' result (visibility_pairs.wgsl).
// The back layer keeps the maximum depth and, at it, the minimum triangle: atomicMax of
// `(depth << 32) | ~triangle`. Then `unpack_pixels` writes the two 32-bit words the rest of
// the frame reads (`depth`, `winner`, and the back layer's). Needs the adapter's
// SHADER_INT64 and SHADER_INT64_ATOMIC_ALL_OPS.

@group(0) @binding(11) var<storage, read_write> nearest: array<atomic<u64>>;
@group(0) @binding(12) var<storage, read_write> farthest: array<atomic<u64>>;

fn packed(z: u32, low: u32) -> u64 {
    return (u64(z) << 32u) | u64(low);
}

fn keep(px: u32, z: u32, tri: u32) {
    if (BACK_LAYER) {
        atomicMax(&farthest[px], packed(z, ~tri));
    } else {
        atomicMin(&nearest[px], packed(z, tri));
    }
}

// Every pixel starts uncovered, the back layer empty, as in visibility_pairs.wgsl.
@compute @workgroup_size(WORKGROUP_SIZE)
fn clear_pixels(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>,
                @builtin(local_invocation_index) local: u32) {
    let px = job_index(wg, groups, local);
    if (!is_pixel(px)) {
        return;
    }
    if (BACK_LAYER) {
        atomicStore(&farthest[px], packed(0u, ~NO_TRIANGLE));
    } else {
        atomicStore(&nearest[px], packed(0xffffffffu, NO_TRIANGLE));
    }
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn unpack_pixels(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>,
                 @builtin(local_invocation_index) local: u32) {
    let px = job_index(wg, groups, local);
    if (!is_pixel(px)) {
        return;
    }
    if (BACK_LAYER) {
        let v = atomicLoad(&farthest[px]);
        atomicStore(&back_depth[px], u32(v >> 32u));
        atomicStore(&back_winner[px], ~u32(v));
    } else {
        let v = atomicLoad(&nearest[px]);
        atomicStore(&depth[px], u32(v >> 32u));
        atomicStore(&winner[px], u32(v));
    }
}
