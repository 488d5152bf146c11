// Twin of reference/src/mips.rs: one parent level from its child, on the RGBA16 voxels (red and
// green in grid_rg, blue and alpha in grid_ba). Isotropic: `(sum of 8 + 4) >> 3` per channel.
// Anisotropic: six directional values per parent, each the mean of four columns composited
// front to back.

@group(0) @binding(0) var<storage, read> params: FrameParams;
@group(0) @binding(1) var<storage, read_write> grid_rg: array<u32>;
@group(0) @binding(2) var<storage, read_write> grid_ba: array<u32>;
@group(0) @binding(3) var<uniform> job: JobIndex;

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
        let sub = face % child_faces;
        let a = channels(child + voxel_index(child_side, l.x, l.y, l.z) * child_faces + sub);
        let b = channels(child + voxel_index(child_side, u.x, u.y, u.z) * child_faces + sub);
        if (face % 2u == 0u) {
            sum += composite(a, b);
        } else {
            sum += composite(b, a);
        }
    }
    return (sum + vec4<u32>(2u)) >> vec4<u32>(2u);
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn build_mip(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>,
             @builtin(local_invocation_index) local: u32) {
    let i = job_index(wg, groups, local);
    let child_side = params.resolution >> job.index;
    let side = child_side / 2u;
    if (i >= side * side * side) {
        return;
    }
    let x = i % side;
    let y = (i / side) % side;
    let z = i / (side * side);
    let child = params.level_offsets[job.index];
    let parent = params.level_offsets[job.index + 1u];
    if (has_flag(FLAG_ANISOTROPIC)) {
        var child_faces = FACES;
        if (job.index == 0u) {
            child_faces = 1u;
        }
        for (var face = 0u; face < FACES; face++) {
            let v = face_of_parent(child, child_side, child_faces, 2u * vec3<u32>(x, y, z), face);
            store(parent + i * FACES + face, v);
        }
    } else {
        store(parent + i, isotropic_voxel(child, child_side, x, y, z));
    }
}
