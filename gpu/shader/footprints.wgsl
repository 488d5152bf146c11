// Twin of reference/src/footprints.rs: one bit per trilinear footprint of every level, set
// when any of its 2×2×2 texels has a non-zero value, so that a cone sample in an empty one
// (exactly zero) reads nothing. Level l of side s has (s + 1)³ footprints; the one whose
// first texel is (x, y, z), each in -1..s, is bit (x + 1) + (s + 1)·((y + 1) + (s + 1)·(z + 1))
// from word params.footprint_offsets[l].

@group(0) @binding(5) var<storage, read_write> footprints: array<u32>;

// Whether texel (x, y, z) of `level` has a non-zero value in any direction (zero outside).
fn texel_occupied(level: u32, side: i32, x: i32, y: i32, z: i32) -> bool {
    if (x < 0 || y < 0 || z < 0 || x >= side || y >= side || z >= side) {
        return false;
    }
    let faces = level_faces(level);
    let first = params.level_offsets[level] + voxel_index(u32(side), u32(x), u32(y), u32(z)) * faces;
    var value = 0u;
    for (var k = 0u; k < faces; k++) {
        value |= grid_rg[first + k] | grid_ba[first + k];
    }
    return value != 0u;
}

// Whether the column of four texels at x of the 2×2 rows from (y, z) has anything.
fn column_occupied(level: u32, side: i32, x: i32, y: i32, z: i32) -> bool {
    var found = false;
    for (var k = 0; k < 4; k++) {
        found = found || texel_occupied(level, side, x, y + (k & 1), z + (k >> 1u));
    }
    return found;
}

// One word of footprint bits per invocation: 32 footprints of one level in order. Along a
// row each footprint shares a column of texels with the one before, which is read once.
@compute @workgroup_size(WORKGROUP_SIZE)
fn mark_footprints(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>,
                   @builtin(local_invocation_index) local: u32) {
    let w = job_index(wg, groups, local);
    if (w >= params.footprint_offsets[params.levels]) {
        return;
    }
    var level = 0u;
    while (level + 1u < params.levels && w >= params.footprint_offsets[level + 1u]) {
        level++;
    }
    let side = i32(params.resolution >> level);
    let n = u32(side) + 1u;
    let count = n * n * n;
    var bits = 0u;
    var right = false;
    for (var k = 0u; k < 32u; k++) {
        let f = (w - params.footprint_offsets[level]) * 32u + k;
        if (f >= count) {
            break;
        }
        // The footprint's first texel.
        let x = i32(f % n) - 1;
        let y = i32((f / n) % n) - 1;
        let z = i32(f / (n * n)) - 1;
        var left = right;
        if (k == 0u || x == -1) {
            left = column_occupied(level, side, x, y, z);
        }
        right = column_occupied(level, side, x + 1, y, z);
        if (left || right) {
            bits |= 1u << k;
        }
    }
    footprints[w] = bits;
}
