// Twin of reference/src/voxelize.rs (`coverage_pass`), the voxelize stage: fragment counts,
// opacity sums and normal sums per voxel with atomic adds (`emit_fragment`), then the
// resolved opacity grid and each voxel's packed mean normal (`resolve_voxel`). The entry
// points are fragments.wgsl's, and `fragment_dispatch`. Beside the sums, every fragment is
// appended to a list that the inject stage walks, one invocation per fragment, instead of
// voxelizing again (the CPU voxelizes again: the sums do not depend on the order of their
// adds).

@group(0) @binding(0) var<storage, read> params: FrameParams;
@group(0) @binding(1) var<storage, read> voxel_triangles: array<VoxelTriangle>;
@group(0) @binding(2) var<storage, read> materials: array<KernelMaterial>;
@group(0) @binding(3) var<storage, read_write> counts: array<atomic<u32>>;
@group(0) @binding(4) var<storage, read_write> alpha_sums: array<atomic<u32>>;
@group(0) @binding(5) var<storage, read_write> opacity: array<u32>;
@group(0) @binding(6) var<storage, read> job_starts: array<u32>;
// (voxel index, triangle) of each fragment, in no particular order; the host makes room for
// every fragment (shared/src/bounds.rs `fragment_bound`) and checks the count.
@group(0) @binding(7) var<storage, read_write> fragments: array<vec2<u32>>;
// [0]: the fragments appended; [1..4]: the inject stage's indirect dispatch, one invocation
// per fragment (`fragment_dispatch`).
@group(0) @binding(8) var<storage, read_write> fragment_count: array<atomic<u32>>;
// The fragments' normals summed per axis, two's complement (shared/src/sides.rs).
@group(0) @binding(9) var<storage, read_write> normal_x: array<atomic<u32>>;
@group(0) @binding(10) var<storage, read_write> normal_y: array<atomic<u32>>;
@group(0) @binding(11) var<storage, read_write> normal_z: array<atomic<u32>>;
@group(0) @binding(12) var<storage, read_write> normals: array<u32>;

// Workgroups per dimension that every adapter allows (WebGPU's minimum limit).
const MAX_GROUPS_PER_DIMENSION: u32 = 65535u;

fn emit_fragment(tri: u32, v: vec3<i32>) {
    let i = voxel_of(v);
    atomicAdd(&counts[i], 1u);
    atomicAdd(&alpha_sums[i], materials[voxel_triangles[tri].material].coverage8);
    let n = bitcast<vec3<u32>>(voxel_triangles[tri].normal);
    atomicAdd(&normal_x[i], n.x);
    atomicAdd(&normal_y[i], n.y);
    atomicAdd(&normal_z[i], n.z);
    let slot = atomicAdd(&fragment_count[0], 1u);
    if (slot < arrayLength(&fragments)) {
        fragments[slot] = vec2<u32>(i, tri);
    }
}

// One invocation: the workgroups (x, y, 1) of the inject stage's pass over the fragments.
@compute @workgroup_size(1)
fn fragment_dispatch() {
    let count = min(atomicLoad(&fragment_count[0]), arrayLength(&fragments));
    let groups = (count + WORKGROUP_SIZE - 1u) / WORKGROUP_SIZE;
    let x = min(groups, MAX_GROUPS_PER_DIMENSION);
    var y = 1u;
    if (x > 0u) {
        y = (groups + x - 1u) / x;
    }
    atomicStore(&fragment_count[1], x);
    atomicStore(&fragment_count[2], y);
    atomicStore(&fragment_count[3], 1u);
}

// The resolve of one voxel (`resolve_pass` in fragments.wgsl calls it for every voxel).
fn resolve_voxel(i: u32) {
    let count = atomicLoad(&counts[i]);
    opacity[i] = resolve_mean(atomicLoad(&alpha_sums[i]), count);
    let sum = vec3<u32>(atomicLoad(&normal_x[i]), atomicLoad(&normal_y[i]), atomicLoad(&normal_z[i]));
    normals[i] = pack_normal(sum, count);
}
