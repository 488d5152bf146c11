// Twin of reference/src/inject.rs (`radiance_pass`), the inject stage: the direct light of
// every voxel fragment (and in a later bounce the indirect light its diffuse cones gather from
// the grid of the bounce before), summed with atomic adds per channel (`emit_fragment`), then
// averaged into the RGBA16 grid, two words per voxel (`resolve_voxel`). The fragments come
// from the voxelize stage's list, one invocation each (`radiance_pass`); the resolve is
// fragments.wgsl's `resolve_pass`. The host runs the stage once per pass
// (`Prepared::inject_passes`), each with its index in `bounce`: with FLAG_EMITTER_PASS, pass 0
// is the emitters' light alone and pass i bounce i, else pass i is bounce i + 1.

@group(0) @binding(0) var<storage, read> params: FrameParams;
@group(0) @binding(1) var<storage, read> voxel_triangles: array<VoxelTriangle>;
@group(0) @binding(2) var<storage, read> materials: array<KernelMaterial>;
@group(0) @binding(3) var<storage, read> lights: array<KernelLight>;
@group(0) @binding(4) var<storage, read> counts: array<u32>;
@group(0) @binding(5) var<storage, read> opacity: array<u32>;
@group(0) @binding(6) var<storage, read_write> sum_r: array<atomic<u32>>;
@group(0) @binding(7) var<storage, read_write> sum_g: array<atomic<u32>>;
@group(0) @binding(8) var<storage, read_write> sum_b: array<atomic<u32>>;
@group(0) @binding(9) var<storage, read_write> grid_rg: array<u32>;
@group(0) @binding(10) var<storage, read_write> grid_ba: array<u32>;
@group(0) @binding(11) var<storage, read> job_starts: array<u32>;
@group(0) @binding(12) var<storage, read> opacity_scale: array<u32>;
@group(0) @binding(13) var<uniform> bounce: JobIndex;
@group(0) @binding(14) var<storage, read> cone_steps: array<vec2<i32>>;
@group(0) @binding(15) var<storage, read> fragments: array<vec2<u32>>;
@group(0) @binding(16) var<storage, read> fragment_count: array<u32>;
@group(0) @binding(17) var<storage, read> normals: array<u32>;
@group(0) @binding(18) var<storage, read> footprints: array<u32>;
@group(0) @binding(19) var<storage, read> log2_fractions: array<u32>;
@group(0) @binding(20) var<storage, read> empty_space: array<u32>;
// The blended levels (shade.wgsl's), which the shared sampler names; no cone of a bounce
// reads them.
@group(0) @binding(21) var<storage, read> blended: array<vec2<u32>>;
// Shade's grid of the specular cones' extra bounce, which the shared sampler names too; a
// bounce's cones are diffuse and read the grid above.
@group(0) @binding(22) var<storage, read> ahead_rg: array<u32>;
@group(0) @binding(23) var<storage, read> ahead_ba: array<u32>;
// The light through glass (caustics.wgsl), with FLAG_CAUSTICS.
@group(0) @binding(24) var<storage, read> caustic_samples: array<KernelCaustic>;
@group(0) @binding(25) var<storage, read> caustic_bins: array<u32>;
// How brightly each emissive material's voxels shine, six Q12 scales per material, one per
// face (shared/src/emitter_scales.rs); one zero where the frame has none.
@group(0) @binding(26) var<storage, read> emitter_scales: array<u32>;
// The shadow rays' hierarchy (shadow_rays.wgsl), with FLAG_SHADOW_RAYS.
@group(0) @binding(27) var<storage, read> shadow_nodes: array<ShadowNode>;
@group(0) @binding(28) var<storage, read> shadow_triangles: array<ShadowTriangle>;

fn injection_visibility(start: vec3<i32>, dir: vec3<i32>, distance: i32) -> i32 {
    let n = i32(params.resolution);
    var transmittance = ONE;
    var t = 0;
    var q = start;
    var entered = false;
    while (t < distance - ONE && transmittance > 0) {
        let x = q.x >> 12u;
        let y = q.y >> 12u;
        let z = q.z >> 12u;
        if (x >= 0 && y >= 0 && z >= 0 && x < n && y < n && z < n) {
            entered = true;
            let a = i32(opacity[voxel_index(params.resolution, u32(x), u32(y), u32(z))]);
            if (a != 0) {
                transmittance = transmittance * (255 - a) / 255;
            }
        } else if (entered) {
            break;
        }
        q += dir;
        t += ONE;
    }
    return transmittance;
}

// Twin of inject::fragment_emission: the emission times the scale of the fragment's material
// and of the face its triangle's winding shows along its dominant axis.
fn fragment_emission(tri: VoxelTriangle) -> vec3<i32> {
    let m = materials[tri.material];
    if (all(m.emission == vec3<i32>(0)) || arrayLength(&emitter_scales) < FACES) {
        return m.emission;
    }
    let w = tri.axis;
    let face = 2u * w + select(0u, 1u, integer_normal(tri)[w] <= 0);
    let scale = i32(emitter_scales[FACES * tri.material + face]);
    // A Q12 scale, rounded: 1.0 leaves the emission as it is.
    return (clamp(m.emission, vec3<i32>(0), vec3<i32>(VOXEL_MAX)) * scale + ONE / 2) >> vec3<u32>(12u);
}

fn fragment_radiance(tri: VoxelTriangle, voxel: vec3<i32>) -> vec3<u32> {
    let m = materials[tri.material];
    let center = (voxel << vec3<u32>(12u)) + vec3<i32>(ONE / 2);
    let n = tri.normal;
    let bounce_number = bounce.index + 1u - select(0u, 1u, has_flag(FLAG_EMITTER_PASS));
    var radiance = fragment_emission(tri);
    // Bounce 0 is the emission alone.
    let light_count = select(0u, params.light_count, bounce_number > 0u);
    for (var i = 0u; i < light_count; i++) {
        let light = lights[i];
        let ray = light_ray(light, center);
        let lit = reflected(incoming(light, ray), voxel_reflectance(m, n, ray.dir));
        if (all(lit == vec3<i32>(0))) {
            continue;
        }
        var vis = ONE;
        if (has_flag(FLAG_SHADOWED_INJECTION) && has_flag(FLAG_SHADOW_RAYS)) {
            vis = fragment_shadow_ray(center, tri, light.position);
        } else if (has_flag(FLAG_SHADOWED_INJECTION)) {
            vis = injection_visibility(center + n, ray.dir, ray.distance);
        }
        for (var c = 0u; c < 3u; c++) {
            radiance[c] += mul_shr(lit[c], vis, 12u);
        }
    }
    let albedo = voxel_albedo(m);
    if (bounce.index > 0u && any(albedo != vec3<i32>(0)) && m.transparency < ONE) {
        let origin = center + vec3<i32>(mul12(n.x, params.cone_start), mul12(n.y, params.cone_start), mul12(n.z, params.cone_start));
        let indirect = diffuse_cones(origin, n, false, 0u);
        // The light through glass is of the bounce the cones gather, so only here; its
        // samples hold emission and the point lights' direct light, one bounce more than the
        // emitters' pass that bounce 1 gathers.
        var through_glass = vec3<i32>(0);
        if (has_flag(FLAG_CAUSTICS) && bounce_number > 1u) {
            through_glass = caustic_light(center, n);
        }
        for (var c = 0u; c < 3u; c++) {
            radiance[c] += mul12(mul12(albedo[c], indirect[c] + through_glass[c]), params.indirect_diffuse_strength);
        }
    }
    var out = vec3<u32>(0u);
    for (var c = 0u; c < 3u; c++) {
        out[c] = (u32(clamp(radiance[c], 0, VOXEL_MAX)) * m.opacity8 + 127u) / 255u;
    }
    return out;
}

fn emit_fragment(tri: u32, v: vec3<i32>) {
    let rgb = fragment_radiance(voxel_triangles[tri], v);
    let i = voxel_of(v);
    if (rgb.x != 0u) {
        atomicAdd(&sum_r[i], rgb.x);
    }
    if (rgb.y != 0u) {
        atomicAdd(&sum_g[i], rgb.y);
    }
    if (rgb.z != 0u) {
        atomicAdd(&sum_b[i], rgb.z);
    }
}

// One invocation per fragment of the list (dispatched indirectly, by `fragment_count`).
@compute @workgroup_size(WORKGROUP_SIZE)
fn radiance_pass(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>,
                 @builtin(local_invocation_index) local: u32) {
    let j = job_index(wg, groups, local);
    if (j >= min(fragment_count[0], arrayLength(&fragments))) {
        return;
    }
    let fragment = fragments[j];
    let side = params.resolution;
    let v = vec3<u32>(fragment.x % side, (fragment.x / side) % side, fragment.x / (side * side));
    emit_fragment(fragment.y, vec3<i32>(v));
}

fn alpha_q12(opacity8: u32) -> u32 {
    return (opacity8 * u32(ONE) + 127u) / 255u;
}

// The resolve of one voxel (`resolve_pass` in fragments.wgsl calls it for every voxel). It
// takes the sums and leaves zeros, so that the next bounce adds into cleared sums.
fn resolve_voxel(i: u32) {
    let count = counts[i];
    let r = resolve_mean(atomicExchange(&sum_r[i], 0u), count);
    let g = resolve_mean(atomicExchange(&sum_g[i], 0u), count);
    let b = resolve_mean(atomicExchange(&sum_b[i], 0u), count);
    grid_rg[i] = pack16(r, g);
    grid_ba[i] = pack16(b, alpha_q12(opacity[i]));
}
