// Twin of reference/src/voxelize.rs (`coverage_pass`), the voxelize stage: fragment counts
// and opacity sums per voxel with atomic adds (`emit_fragment`), then the resolved opacity
// grid (`resolve_voxel`). The entry points are fragments.wgsl's.

@group(0) @binding(0) var<storage, read> params: FrameParams;
@group(0) @binding(1) var<storage, read> voxel_triangles: array<VoxelTriangle>;
@group(0) @binding(2) var<storage, read> materials: array<KernelMaterial>;
@group(0) @binding(3) var<storage, read_write> counts: array<atomic<u32>>;
@group(0) @binding(4) var<storage, read_write> alpha_sums: array<atomic<u32>>;
@group(0) @binding(5) var<storage, read_write> opacity: array<u32>;
@group(0) @binding(6) var<storage, read> job_starts: array<u32>;

fn emit_fragment(tri: u32, v: vec3<i32>) {
    let i = voxel_of(v);
    atomicAdd(&counts[i], 1u);
    atomicAdd(&alpha_sums[i], materials[voxel_triangles[tri].material].opacity8);
}

// The resolve of one voxel (`resolve_pass` in fragments.wgsl calls it for every voxel).
fn resolve_voxel(i: u32) {
    opacity[i] = resolve_mean(atomicLoad(&alpha_sums[i]), atomicLoad(&counts[i]));
}
