// Twin of reference/src/voxelize.rs, the voxelize stage: fragment counts and opacity sums per
// voxel with atomic adds (`coverage_pass`), then the resolved opacity grid.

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

@compute @workgroup_size(WORKGROUP_SIZE)
fn coverage_pass(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>,
                 @builtin(local_invocation_index) local: u32) {
    voxelize_job(job_index(wg, groups, local));
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn resolve_opacity(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>,
                   @builtin(local_invocation_index) local: u32) {
    let i = job_index(wg, groups, local);
    if (i >= arrayLength(&opacity)) {
        return;
    }
    opacity[i] = resolve_mean(atomicLoad(&alpha_sums[i]), atomicLoad(&counts[i]));
}
