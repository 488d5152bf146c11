// Twin of reference/src/mips.rs: one parent level from its child, `(sum of 8 + 4) >> 3` per
// channel of the RGBA16 voxels (red and green in grid_rg, blue and alpha in grid_ba).

struct MipJob {
    child_level: u32,
}

@group(0) @binding(0) var<storage, read> params: FrameParams;
@group(0) @binding(1) var<storage, read_write> grid_rg: array<u32>;
@group(0) @binding(2) var<storage, read_write> grid_ba: array<u32>;
@group(0) @binding(3) var<uniform> job: MipJob;

// The parent's two words, red | green << 16 in x and blue | alpha << 16 in y.
fn mip_voxel(child: u32, child_side: u32, x: u32, y: u32, z: u32) -> vec2<u32> {
    var sum = vec4<u32>(0u);
    for (var dz = 0u; dz < 2u; dz++) {
        for (var dy = 0u; dy < 2u; dy++) {
            for (var dx = 0u; dx < 2u; dx++) {
                let i = child + voxel_index(child_side, 2u * x + dx, 2u * y + dy, 2u * z + dz);
                let rg = grid_rg[i];
                let ba = grid_ba[i];
                sum += vec4<u32>(half16(rg, 0u), half16(rg, 1u), half16(ba, 0u), half16(ba, 1u));
            }
        }
    }
    let m = (sum + vec4<u32>(4u)) >> vec4<u32>(3u);
    return vec2<u32>(pack16(m.x, m.y), pack16(m.z, m.w));
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn build_mip(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>,
             @builtin(local_invocation_index) local: u32) {
    let i = job_index(wg, groups, local);
    let child_side = params.resolution >> job.child_level;
    let side = child_side / 2u;
    if (i >= side * side * side) {
        return;
    }
    let x = i % side;
    let y = (i / side) % side;
    let z = i / (side * side);
    let child = params.level_offsets[job.child_level];
    let parent = mip_voxel(child, child_side, x, y, z);
    let at = params.level_offsets[job.child_level + 1u] + i;
    grid_rg[at] = parent.x;
    grid_ba[at] = parent.y;
}
