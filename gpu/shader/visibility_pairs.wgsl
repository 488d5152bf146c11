// How a pixel keeps its nearest (depth, triangle) with 32-bit atomics (visibility.wgsl's
// `keep`): a first raster pass takes the minimum depth (the back layer: the maximum), a
// second, `WINNER_PASS`, the minimum triangle index among the samples at that depth.

override WINNER_PASS: bool = false;

fn keep(px: u32, z: u32, tri: u32) {
    if (BACK_LAYER) {
        if (!WINNER_PASS) {
            atomicMax(&back_depth[px], z);
        } else if (z == atomicLoad(&back_depth[px])) {
            atomicMin(&back_winner[px], tri);
        }
    } else if (!WINNER_PASS) {
        atomicMin(&depth[px], z);
    } else if (z == atomicLoad(&depth[px])) {
        atomicMin(&winner[px], tri);
    }
}

// Every pixel starts uncovered: the farthest depth and no triangle (the CPU's initial
// values in `rasterize_twin`); the back layer empty: the nearest depth and no triangle.
@compute @workgroup_size(WORKGROUP_SIZE)
fn clear_pixels(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>,
                @builtin(local_invocation_index) local: u32) {
    let px = job_index(wg, groups, local);
    if (!is_pixel(px)) {
        return;
    }
    if (BACK_LAYER) {
        atomicStore(&back_depth[px], 0u);
        atomicStore(&back_winner[px], NO_TRIANGLE);
    } else {
        atomicStore(&depth[px], 0xffffffffu);
        atomicStore(&winner[px], NO_TRIANGLE);
    }
}
