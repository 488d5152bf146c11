// Twin of reference/src/shade.rs: composition of the final image per pixel.

@group(0) @binding(0) var<storage, read> params: FrameParams;
@group(0) @binding(1) var<storage, read> materials: array<KernelMaterial>;
@group(0) @binding(2) var<storage, read> lights: array<KernelLight>;
@group(0) @binding(3) var<storage, read> grid_rg: array<u32>;
@group(0) @binding(4) var<storage, read> grid_ba: array<u32>;
@group(0) @binding(5) var<storage, read> pixels: array<GPixel>;
@group(0) @binding(6) var<storage, read> gamma_lut: array<u32>;
@group(0) @binding(7) var<storage, read> opacity_scale: array<u32>;
@group(0) @binding(8) var<storage, read_write> image: array<u32>;
@group(0) @binding(9) var<storage, read_write> sample_sums: array<i32>;
@group(0) @binding(10) var<uniform> pixel_sample: PixelSample;
@group(0) @binding(11) var<storage, read> cone_steps: array<vec2<i32>>;
@group(0) @binding(12) var<storage, read> back_pixels: array<GPixel>;
@group(0) @binding(13) var<storage, read> normals: array<u32>;
@group(0) @binding(14) var<storage, read> footprints: array<u32>;
@group(0) @binding(15) var<storage, read> log2_fractions: array<u32>;
@group(0) @binding(16) var<storage, read> empty_space: array<u32>;
// Written by `blend_levels`: every blended direction's levels above 0, one texel a word pair
// (sampler.wgsl's `blended_channels`).
@group(0) @binding(17) var<storage, read_write> blended: array<vec2<u32>>;
// The grid of one bounce more that the specular, refraction and shadow cones read
// (`Prepared::specular_extra_bounce`; the grid above, the diffuse cones', without one).
@group(0) @binding(18) var<storage, read> ahead_rg: array<u32>;
@group(0) @binding(19) var<storage, read> ahead_ba: array<u32>;
// The light through glass (caustics.wgsl), with FLAG_CAUSTICS.
@group(0) @binding(20) var<storage, read> caustic_samples: array<KernelCaustic>;
@group(0) @binding(21) var<storage, read> caustic_bins: array<u32>;
// The shadow rays' hierarchy (shadow_rays.wgsl), with FLAG_SHADOW_RAYS.
@group(0) @binding(22) var<storage, read> shadow_nodes: array<ShadowNode>;
@group(0) @binding(23) var<storage, read> shadow_triangles: array<ShadowTriangle>;

// Whether the frame traces specular or refraction cones (Prepared::has_mirror_cones): a
// frame that does not is shaded by a pipeline without their code, which a CPU adapter
// would otherwise run for every pixel under a lane mask (BENCHMARKS.md).
override MIRRORS: bool = true;

fn reflect_dir(v: vec3<i32>, n: vec3<i32>) -> vec3<i32> {
    let d = 2 * dot12(n, v);
    return normalize3(vec3<i32>(v.x - mul12(d, n.x), v.y - mul12(d, n.y), v.z - mul12(d, n.z)));
}

// Rust's `Option` of `snell`: the refracted direction when `refracts` (no total internal
// reflection).
struct Snell {
    refracts: bool,
    dir: vec3<i32>,
}

fn snell(v: vec3<i32>, n: vec3<i32>, eta: i32) -> Snell {
    let cos_i = -dot12(n, v);
    let sin2_t = mul12(mul12(eta, eta), ONE - mul12(cos_i, cos_i));
    let k = ONE - sin2_t;
    if (k < 0) {
        return Snell(false, vec3<i32>(0));
    }
    let cos_t = i32(isqrt(u32(k) << 12u));
    let a = mul12(eta, cos_i) - cos_t;
    return Snell(true, normalize3(vec3<i32>(mul12(eta, v.x) + mul12(a, n.x), mul12(eta, v.y) + mul12(a, n.y), mul12(eta, v.z) + mul12(a, n.z))));
}

fn refract_dir(v: vec3<i32>, n: vec3<i32>, eta: i32) -> vec3<i32> {
    let s = snell(v, n, eta);
    if (!s.refracts) {
        return reflect_dir(v, n);
    }
    return s.dir;
}

// The start and direction of a refraction cone (the CPU's `refraction_exit`): out through
// the sphere fitted to the front and back surfaces, else the back layer's surface as through
// a slab (resolve_back_pixels keeps only one behind the front surface).
struct Exit {
    origin: vec3<i32>,
    dir: vec3<i32>,
}

fn refraction_exit(m: KernelMaterial, view: vec3<i32>, pos: vec3<i32>, n: vec3<i32>, offset: vec3<i32>, inside: vec3<i32>, px: u32) -> Exit {
    let b = back_pixels[px];
    if (b.triangle == NO_TRIANGLE) {
        return Exit(pos - offset, inside);
    }
    var exit = curved_exit(pos, n, b.position, b.normal, inside);
    if (!exit.found) {
        exit = CurvedExit(true, pos + scale_unit(inside, length3(b.position - pos)), b.normal);
    }
    let nb = exit.normal;
    let s = snell(inside, nb, m.eta_exit);
    var out = s.dir;
    if (!s.refracts) {
        let d = 2 * dot12(view, inside);
        out = normalize3(vec3<i32>(mul12(d, inside.x) - view.x, mul12(d, inside.y) - view.y, mul12(d, inside.z) - view.z));
    }
    let start = vec3<i32>(mul12(nb.x, params.cone_start), mul12(nb.y, params.cone_start), mul12(nb.z, params.cone_start));
    return Exit(exit.point - start, out);
}

// 1 + the index of `n` among the blended normals, or 0.
fn blended_normal(n: vec3<i32>) -> u32 {
    for (var i = 0u; i < params.blend_count; i++) {
        if (all(params.blend_normals[i] == n)) {
            return i + 1u;
        }
    }
    return 0u;
}

fn any_positive(c: vec3<i32>) -> bool {
    return c.x > 0 || c.y > 0 || c.z > 0;
}

fn shade_pixel(px: u32) -> vec3<i32> {
    let g = pixels[px];
    if (g.triangle == NO_TRIANGLE) {
        return params.background;
    }
    let m = materials[g.material];
    let pos = g.position;
    let n = g.normal;
    let view = normalize3(pos - params.eye);
    let to_eye = -view;
    let offset = vec3<i32>(mul12(n.x, params.cone_start), mul12(n.y, params.cone_start), mul12(n.z, params.cone_start));
    let origin = pos + offset;
    let opaque = ONE - m.transparency;
    var color = vec3<i32>(0);
    // What faces the surface nearer than the cones start (the same opacity in either grid).
    var near = vec4<i32>(0);
    if (has_flag(FLAG_CONTACT)) {
        near = near_surface(pos, n);
    }

    let wants_ao = has_flag(FLAG_AMBIENT_OCCLUSION) && params.ambient > 0;
    let diffuse_surface = any_positive(m.diffuse) && opaque > 0;
    if (diffuse_surface && (has_flag(FLAG_INDIRECT_DIFFUSE) || wants_ao)) {
        // Each way a call of its own, `blended` a literal (sampler.wgsl's Facing says why).
        let blended = blended_normal(n);
        var cones: vec4<i32>;
        if (blended != 0u) {
            cones = diffuse_cones(origin, n, true, blended - 1u);
        } else {
            cones = diffuse_cones(origin, n, false, 0u);
        }
        // The cones' light is seen behind what faces the surface nearer than they start.
        let behind = ONE - near.w;
        cones = near + vec4<i32>(mul12(behind, cones.x), mul12(behind, cones.y), mul12(behind, cones.z), mul12(behind, cones.w));
        if (has_flag(FLAG_INDIRECT_DIFFUSE)) {
            var through_glass = vec3<i32>(0);
            if (has_flag(FLAG_CAUSTICS)) {
                through_glass = caustic_light(pos, n);
            }
            for (var c = 0u; c < 3u; c++) {
                color[c] += mul12(mul12(m.diffuse[c], cones[c] + through_glass[c]), params.indirect_diffuse_strength);
            }
        }
        var ao = ONE;
        if (has_flag(FLAG_AMBIENT_OCCLUSION)) {
            ao = ONE - cones.w;
        }
        for (var c = 0u; c < 3u; c++) {
            color[c] += mul12(mul12(m.diffuse[c], params.ambient), ao);
        }
    } else if (diffuse_surface) {
        for (var c = 0u; c < 3u; c++) {
            color[c] += mul12(m.diffuse[c], params.ambient);
        }
    }
    if (MIRRORS && has_flag(FLAG_INDIRECT_SPECULAR) && any_positive(m.specular) && opaque > 0) {
        let r = trace_cone(origin, reflect_dir(view, n), m.specular_aperture, SPECULAR_STEPS + g.material, params.cone_max_distance, CONE_RADIANCE, n, false, 0u);
        for (var c = 0u; c < 3u; c++) {
            color[c] += mul12(mul12(m.specular[c], r[c]), params.indirect_specular_strength);
        }
    }
    color += m.emission;
    if (MIRRORS && has_flag(FLAG_REFRACTION) && m.transparency > 0) {
        let exit = refraction_exit(m, view, pos, n, offset, refract_dir(view, n, m.eta), px);
        let r = trace_cone(exit.origin, exit.dir, m.specular_aperture, SPECULAR_STEPS + g.material, params.cone_max_distance, CONE_RADIANCE, n, false, 0u);
        for (var c = 0u; c < 3u; c++) {
            color[c] = lerp12(color[c], mul12(m.refraction_tint[c], r[c]), m.transparency);
        }
    }
    if (has_flag(FLAG_DIRECT)) {
        for (var i = 0u; i < params.light_count; i++) {
            let light = lights[i];
            let ray = light_ray(light, pos);
            let lit = reflected(incoming(light, ray), reflectance(m, n, ray.dir, to_eye, opaque));
            if (!any_positive(lit)) {
                continue;
            }
            var visibility = ONE;
            if (has_flag(FLAG_SHADOWS) && has_flag(FLAG_SHADOW_RAYS)) {
                visibility = shadow_ray(pos, n, light.position);
            } else if (has_flag(FLAG_SHADOWS)) {
                let reach = ray.distance - params.cone_start - ONE;
                let cone = trace_cone(origin, ray.dir, params.shadow_aperture, SHADOW_STEPS, reach, CONE_SHADOW, n, false, 0u);
                visibility = mul12(ONE - near.w, ONE - cone.w);
            }
            for (var c = 0u; c < 3u; c++) {
                color[c] += mul_shr(lit[c], visibility, 12u);
            }
        }
    }
    return color;
}

fn bayer4(x: u32, y: u32) -> u32 {
    let v = x ^ y;
    return ((v & 1u) << 3u) | ((y & 1u) << 2u) | (v & 2u) | ((y & 2u) >> 1u);
}

fn quantize(value: u32, x: u32, y: u32) -> u32 {
    var threshold = 8u;
    if (has_flag(FLAG_DITHER)) {
        threshold = bayer4(x, y);
    }
    return min((value + threshold) >> GAMMA_FRACTION_BITS, 255u);
}

fn encode_pixel(color: vec3<i32>, px: u32) -> u32 {
    let c = clamp(color, vec3<i32>(0), vec3<i32>(ONE));
    let x = px % params.width;
    let y = px / params.width;
    return pack_rgba8(quantize(gamma_lut[c.x], x, y), quantize(gamma_lut[c.y], x, y),
                      quantize(gamma_lut[c.z], x, y), 255u);
}

// Twin of reference/src/diffuse_blends.rs: the levels above 0 blended for each diffuse cone
// direction of each blended normal (direction `dir` is cone `dir % DIFFUSE_CONES` of normal
// `dir / DIFFUSE_CONES`), as `blend_faces` blends a texel when a cone samples it. A
// workgroup blends a run of BLEND_RUN · WORKGROUP_SIZE texels of one direction, each
// invocation every WORKGROUP_SIZE-th of them, so that it finds its direction once for
// BLEND_RUN texels. Once a frame: the sample points after the first read the first's.
@compute @workgroup_size(WORKGROUP_SIZE)
fn blend_levels(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>,
                @builtin(local_invocation_index) local: u32) {
    let run = job_index(wg, groups, 0u) / WORKGROUP_SIZE;
    let texels = BLEND_RUN * WORKGROUP_SIZE;
    let runs = (params.blend_stride + texels - 1u) / texels;
    let dir = run / runs;
    // No cone reads the levels of a direction that weighs 0 (cone.wgsl's diffuse_cones).
    if (pixel_sample.index > 0u || dir >= params.blend_count * DIFFUSE_CONES || params.diffuse_weights[dir % DIFFUSE_CONES] == 0) {
        return;
    }
    let n = params.blend_normals[dir / DIFFUSE_CONES];
    let f = facing(diffuse_direction(tangent_frame(n), n, dir % DIFFUSE_CONES));
    for (var k = 0u; k < BLEND_RUN; k++) {
        let t = (run % runs) * texels + k * WORKGROUP_SIZE + local;
        if (t < params.blend_stride) {
            let v = blend_faces(params.level_offsets[1] + t * FACES, f);
            blended[dir * params.blend_stride + t] = vec2<u32>(pack16(u32(v.x), u32(v.y)), pack16(u32(v.z), u32(v.w)));
        }
    }
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn shade_pass(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>,
              @builtin(local_invocation_index) local: u32) {
    let px = job_index(wg, groups, local);
    if (px >= params.width * params.height) {
        return;
    }
    // The samples' sum so far (shared/src/samples.rs); the last sample resolves and encodes it.
    var sum = clamp(shade_pixel(px), vec3<i32>(0), vec3<i32>(SAMPLE_MAX));
    if (pixel_sample.index > 0u) {
        sum += vec3<i32>(sample_sums[3u * px], sample_sums[3u * px + 1u], sample_sums[3u * px + 2u]);
    }
    if (pixel_sample.index + 1u < params.samples_per_pixel) {
        for (var c = 0u; c < 3u; c++) {
            sample_sums[3u * px + c] = sum[c];
        }
        return;
    }
    let n = i32(params.samples_per_pixel);
    image[px] = encode_pixel((sum + vec3<i32>(n / 2)) / n, px);
}
