// Twin of reference/src/empty_space.rs: each block of level 0's Chebyshev distance, in blocks,
// to the nearest occupied block, at most EMPTY_REACH, so that a narrow cone passes empty space
// without sampling it (cone.wgsl's empty_room). Blocks x + n·(y + n·z) of n³ (types.wgsl's
// empty_block), twice: mark_empty writes the first n³ words, each spread_empty pass reads one
// half and writes the other (x: first to second, y: back, z: to the second, where the cones
// read them).

@group(0) @binding(6) var<storage, read_write> empty_space: array<u32>;

// Which axis a spread_empty pipeline works along (0, 1, 2).
override AXIS: u32 = 0u;

// Item i of a cube 2^shift on a side, x fastest: its coordinates.
fn cube_coords(i: u32, shift: u32) -> vec3<u32> {
    let mask = (1u << shift) - 1u;
    return vec3<u32>(i & mask, (i >> shift) & mask, i >> (2u * shift));
}

// Block b's distance before the passes: 0 when any value of any of its voxels is non-zero,
// else EMPTY_REACH.
@compute @workgroup_size(WORKGROUP_SIZE)
fn mark_empty(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>,
              @builtin(local_invocation_index) local: u32) {
    let b = job_index(wg, groups, local);
    let s = empty_shifts();
    if (b >= 1u << (3u * s.x)) {
        return;
    }
    let corner = cube_coords(b, s.x) << vec3<u32>(s.y);
    let faces = level_faces(0u);
    var value = 0u;
    for (var k = 0u; k < 1u << (3u * s.y); k++) {
        let d = corner + cube_coords(k, s.y);
        let v = voxel_index(params.resolution, d.x, d.y, d.z);
        for (var f = 0u; f < faces; f++) {
            value |= grid_rg[v * faces + f] | grid_ba[v * faces + f];
        }
    }
    var distance = EMPTY_REACH;
    if (value != 0u) {
        distance = 0u;
    }
    empty_space[b] = distance;
}

// Block b's distance after the pass along AXIS: the least max(|o|, before) over the blocks
// b + o along it (within reach: every distance is at most EMPTY_REACH).
@compute @workgroup_size(WORKGROUP_SIZE)
fn spread_empty(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>,
                @builtin(local_invocation_index) local: u32) {
    let b = job_index(wg, groups, local);
    let shift = empty_shifts().x;
    let n = 1u << shift;
    let count = 1u << (3u * shift);
    if (b >= count) {
        return;
    }
    // The half this pass reads (the other it writes).
    let read_half = (AXIS % 2u) * count;
    var at = vec3<i32>(cube_coords(b, shift));
    let centre = at[AXIS];
    var best = empty_space[read_half + b];
    // No block o or more away can bring it below o.
    for (var o = 1; o < i32(best); o++) {
        for (var side = 0; side < 2; side++) {
            let c = centre + select(o, -o, side == 0);
            if (c >= 0 && c < i32(n)) {
                at[AXIS] = c;
                let v = voxel_index(n, u32(at.x), u32(at.y), u32(at.z));
                best = min(best, max(empty_space[read_half + v], u32(o)));
            }
        }
    }
    empty_space[count - read_half + b] = best;
}
