// Twin of shared/src/types.rs (the kernel inputs; gpu/src/layout.rs lays them out and a test
// checks it against naga's layout of this file) and of shared/src/frame.rs (`GPixel`,
// `voxel_index`).

struct FrameParams {
    resolution: u32,
    levels: u32,
    coord_bits: u32,
    width: u32,
    height: u32,
    flags: u32,
    attenuation_k: i32,
    ambient: i32,
    indirect_diffuse_strength: i32,
    indirect_specular_strength: i32,
    cone_start: i32,
    cone_step: i32,
    cone_max_distance: i32,
    diffuse_aperture: i32,
    shadow_aperture: i32,
    light_count: u32,
    eye: vec3<i32>,
    forward: vec3<i32>,
    right: vec3<i32>,
    up: vec3<i32>,
    background: vec3<i32>,
    diffuse_dirs: array<vec3<i32>, DIFFUSE_CONES>,
    diffuse_weights: array<i32, DIFFUSE_CONES>,
    // Word offset of each mip level in the grid buffer.
    level_offsets: array<u32, MAX_LEVELS>,
    samples_per_pixel: u32,
    diffuse_level_cap: i32,
    // Word offset of each level's footprint bits (footprints.wgsl), then their total.
    footprint_offsets: array<u32, MAX_LEVELS + 1u>,
    // The normals whose diffuse cones read blended levels (shared/src/blend_normals.rs) and
    // the texels of one direction's blended levels (all those above level 0), in `blended`.
    blend_count: u32,
    blend_stride: u32,
    blend_normals: array<vec3<i32>, MAX_BLEND_NORMALS>,
}

// Which copy of a pass runs, a uniform: the child level of a mips pass (`job`), the bounce of
// an inject pass (`bounce`).
struct JobIndex {
    index: u32,
}

// One sample of the frame's pixels (shared/src/samples.rs), a uniform of the visibility and
// shade passes: its point in the pixel (subpixel units from the pixel's corner) and its index.
struct PixelSample {
    point: vec2<i32>,
    index: u32,
}

struct VoxelTriangle {
    v: array<vec3<i32>, 3>,
    normal: vec3<i32>,
    axis: u32,
    depth_slope: vec2<i32>,
    material: u32,
}

struct RasterTriangle {
    xy: array<vec2<i32>, 3>,
    material: u32,
    depth: vec3<i32>,
    inv_w: vec3<i32>,
    position: array<vec3<i32>, 3>,
    normal: array<vec3<i32>, 3>,
}

struct KernelMaterial {
    diffuse: vec3<i32>,
    specular: vec3<i32>,
    specular_norm: i32,
    emission: vec3<i32>,
    refraction_tint: vec3<i32>,
    transparency: i32,
    opacity8: u32,
    eta: i32,
    specular_exponent: u32,
    specular_aperture: i32,
    eta_exit: i32,
    coverage8: u32,
    voxel_albedo: vec3<i32>,
}

struct KernelLight {
    position: vec3<i32>,
    color: vec3<i32>,
}

// One sample of the light through glass (shared/src/caustics.rs).
// shared/src/types.rs's ShadowTriangle: vertices in shadow units (shared/src/shadow_bvh.rs).
struct ShadowTriangle {
    a: vec3<i32>,
    transmittance: i32,
    b: vec3<i32>,
    c: vec3<i32>,
}

// shared/src/types.rs's ShadowNode: a node of the shadow rays' hierarchy, depth-first.
struct ShadowNode {
    lo: vec3<i32>,
    skip: u32,
    hi: vec3<i32>,
    leaf: u32,
}

struct KernelCaustic {
    position: vec3<i32>,
    normal: vec3<i32>,
    value: vec3<i32>,
}

// One G-buffer entry; `triangle` is NO_TRIANGLE where nothing covers the pixel.
struct GPixel {
    position: vec3<i32>,
    material: u32,
    normal: vec3<i32>,
    triangle: u32,
}

fn has_flag(flag: u32) -> bool {
    return (params.flags & flag) != 0u;
}

// Values per voxel of a level: FACES for an anisotropic mip level, else 1.
fn level_faces(level: u32) -> u32 {
    if (has_flag(FLAG_ANISOTROPIC) && level > 0u) {
        return FACES;
    }
    return 1u;
}

// The empty-space distances' blocks (twin of frame::empty_shifts): log2 of the blocks per
// side in x, of the voxels per side of a block in y. Shifts, so that no lane divides.
fn empty_shifts() -> vec2<u32> {
    let all = firstTrailingBit(params.resolution);
    let side = min(all, EMPTY_BLOCKS_SHIFT);
    return vec2<u32>(side, all - side);
}

// Index of voxel (x, y, z) in a grid of side³ (twin of frame::voxel_index).
fn voxel_index(side: u32, x: u32, y: u32, z: u32) -> u32 {
    return x + side * (y + side * z);
}

// The linear job index of an invocation in a 2D grid of 1D workgroups.
fn job_index(wg: vec3<u32>, groups: vec3<u32>, local: u32) -> u32 {
    return (wg.y * groups.x + wg.x) * WORKGROUP_SIZE + local;
}
