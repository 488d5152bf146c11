// Twin of reference/src/mips.rs: each parent voxel from its eight children, on the RGBA16
// voxels (red and green in grid_rg, blue and alpha in grid_ba). Isotropic: `(sum of 8 + 4) >> 3`
// per channel. Anisotropic: six directional values per parent, each the mean of four columns
// composited front to back. One dispatch builds MIP_LEVELS_PER_PASS levels (`build_mip`).

@group(0) @binding(0) var<storage, read> params: FrameParams;
@group(0) @binding(1) var<storage, read_write> grid_rg: array<u32>;
@group(0) @binding(2) var<storage, read_write> grid_ba: array<u32>;
@group(0) @binding(3) var<uniform> job: JobIndex;
// Level 0's packed mean normals (voxelize.wgsl), read with FLAG_ONE_SIDED.
@group(0) @binding(4) var<storage, read> normals: array<u32>;

// Levels one dispatch of `build_mip` builds, 1..=3 (the host picks: gpu/src/render.rs).
override MIP_LEVELS_PER_PASS: u32 = 3u;

fn channels(i: u32) -> vec4<u32> {
    let rg = grid_rg[i];
    let ba = grid_ba[i];
    return vec4<u32>(half16(rg, 0u), half16(rg, 1u), half16(ba, 0u), half16(ba, 1u));
}

fn store(i: u32, v: vec4<u32>) {
    grid_rg[i] = pack16(v.x, v.y);
    grid_ba[i] = pack16(v.z, v.w);
}

fn isotropic_voxel(child: u32, child_side: u32, x: u32, y: u32, z: u32) -> vec4<u32> {
    var sum = vec4<u32>(0u);
    for (var dz = 0u; dz < 2u; dz++) {
        for (var dy = 0u; dy < 2u; dy++) {
            for (var dx = 0u; dx < 2u; dx++) {
                sum += channels(child + voxel_index(child_side, 2u * x + dx, 2u * y + dy, 2u * z + dz));
            }
        }
    }
    return (sum + vec4<u32>(4u)) >> vec4<u32>(3u);
}

fn composite(front: vec4<u32>, back: vec4<u32>) -> vec4<u32> {
    let free = ONE - i32(front.w);
    var out = vec4<u32>(0u);
    for (var c = 0u; c < 4u; c++) {
        out[c] = u32(clamp(i32(front[c]) + mul12(free, i32(back[c])), 0, VOXEL_MAX));
    }
    return out;
}

// Child `index` of a parent's `face` (at `child + index` of the grid): a level-0 child weighed
// by its side when one-sided (reference/src/mips.rs `anisotropic_level`).
fn child_value(child: u32, child_faces: u32, index: u32, face: u32) -> vec4<u32> {
    let v = channels(child + index * child_faces + face % child_faces);
    if (child_faces != 1u || !has_flag(FLAG_ONE_SIDED)) {
        return v;
    }
    let w = face_weight(normals[index], face);
    return vec4<u32>(u32(mul12(i32(v.x), w)), u32(mul12(i32(v.y), w)), u32(mul12(i32(v.z), w)), u32(mul12(i32(v.w), w)));
}

// Directional value `face` (+x, -x, +y, -y, +z, -z) of a parent voxel.
fn face_of_parent(child: u32, child_side: u32, child_faces: u32, base: vec3<u32>, face: u32) -> vec4<u32> {
    let axis = face / 2u;
    var sum = vec4<u32>(0u);
    for (var column = 0u; column < 4u; column++) {
        var lower = vec3<u32>(0u);
        lower[(axis + 1u) % 3u] = column & 1u;
        lower[(axis + 2u) % 3u] = column >> 1u;
        var upper = lower;
        upper[axis] = 1u;
        let l = base + lower;
        let u = base + upper;
        let a = child_value(child, child_faces, voxel_index(child_side, l.x, l.y, l.z), face);
        let b = child_value(child, child_faces, voxel_index(child_side, u.x, u.y, u.z), face);
        if (face % 2u == 0u) {
            sum += composite(a, b);
        } else {
            sum += composite(b, a);
        }
    }
    return (sum + vec4<u32>(2u)) >> vec4<u32>(2u);
}

// Voxel `v` of level `child_level + 1`, from its children.
fn build_voxel(child_level: u32, v: vec3<u32>) {
    let child_side = params.resolution >> child_level;
    let side = child_side / 2u;
    let i = voxel_index(side, v.x, v.y, v.z);
    let child = params.level_offsets[child_level];
    let parent = params.level_offsets[child_level + 1u];
    if (has_flag(FLAG_ANISOTROPIC)) {
        var child_faces = FACES;
        if (child_level == 0u) {
            child_faces = 1u;
        }
        for (var face = 0u; face < FACES; face++) {
            let value = face_of_parent(child, child_side, child_faces, 2u * v, face);
            store(parent + i * FACES + face, value);
        }
    } else {
        store(parent + i, isotropic_voxel(child, child_side, v.x, v.y, v.z));
    }
}

// Levels job.index + 1 .. job.index + MIP_LEVELS_PER_PASS: each workgroup (4×4×4 = 64
// invocations) builds a 4×4×4 block of the first, then the 2×2×2 block of the second and the
// one voxel of the third that its own voxels are the children of, a storage barrier between,
// so that one dispatch can do the work of three.
@compute @workgroup_size(WORKGROUP_SIZE)
fn build_mip(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>,
             @builtin(local_invocation_index) local: u32) {
    let block = wg.y * groups.x + wg.x;
    let first_side = params.resolution >> (job.index + 1u);
    let blocks = max(first_side / 4u, 1u);
    let b = vec3<u32>(block % blocks, (block / blocks) % blocks, block / (blocks * blocks));
    let inside = block < blocks * blocks * blocks;
    let l = vec3<u32>(local % 4u, (local / 4u) % 4u, local / 16u);
    for (var k = 0u; k < MIP_LEVELS_PER_PASS; k++) {
        if (k > 0u) {
            storageBarrier();
        }
        let child_level = job.index + k;
        let span = 4u >> k;
        let v = b * span + l;
        let side = first_side >> k;
        if (inside && child_level + 1u < params.levels && all(l < vec3<u32>(span)) && all(v < vec3<u32>(side))) {
            build_voxel(child_level, v);
        }
    }
}
