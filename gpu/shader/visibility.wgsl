// Twin of reference/src/visibility.rs, the visibility stage: the integer rasterizer, which
// keeps each pixel's minimum depth and, at that depth, the minimum triangle index, then the
// perspective-correct attributes of that triangle, at one sample point of every pixel: each
// sample of a supersampled frame runs it again with its own `pixel_sample`. How a pixel keeps
// its (depth, triangle) is `keep`: two raster passes of 32-bit atomics
// (visibility_pairs.wgsl), or one of a 64-bit atomic where the adapter has them
// (visibility_packed.wgsl); the module has one of the two.

@group(0) @binding(0) var<storage, read> params: FrameParams;
@group(0) @binding(1) var<storage, read> raster_triangles: array<RasterTriangle>;
@group(0) @binding(2) var<storage, read_write> depth: array<atomic<u32>>;
@group(0) @binding(3) var<storage, read_write> winner: array<atomic<u32>>;
@group(0) @binding(4) var<storage, read_write> pixels: array<GPixel>;
@group(0) @binding(5) var<storage, read> job_starts: array<u32>;
@group(0) @binding(6) var<uniform> pixel_sample: PixelSample;
@group(0) @binding(7) var<storage, read> materials: array<KernelMaterial>;
@group(0) @binding(8) var<storage, read_write> back_depth: array<atomic<u32>>;
@group(0) @binding(9) var<storage, read_write> back_winner: array<atomic<u32>>;
@group(0) @binding(10) var<storage, read_write> back_pixels: array<GPixel>;

fn edge(a: vec2<i32>, b: vec2<i32>, p: vec2<i32>) -> i32 {
    return (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x);
}

fn is_top_left(a: vec2<i32>, b: vec2<i32>) -> bool {
    let dx = b.x - a.x;
    let dy = b.y - a.y;
    return dy < 0 || (dy == 0 && dx > 0);
}

fn inside(e: i32, top_left: bool) -> bool {
    return e > 0 || (e == 0 && top_left);
}

// Rust's `Option<[i32; 3]>`: barycentrics when `covered`.
struct Coverage {
    covered: bool,
    b: vec3<i32>,
}

fn coverage(t: RasterTriangle, x: i32, y: i32, point: vec2<i32>) -> Coverage {
    let c = vec2<i32>((x << SUBPIXEL_BITS) + point.x, (y << SUBPIXEL_BITS) + point.y);
    let v0 = t.xy[0];
    let v1 = t.xy[1];
    let v2 = t.xy[2];
    let e0 = edge(v1, v2, c);
    let e1 = edge(v2, v0, c);
    let e2 = edge(v0, v1, c);
    if (!(inside(e0, is_top_left(v1, v2)) && inside(e1, is_top_left(v2, v0)) && inside(e2, is_top_left(v0, v1)))) {
        return Coverage(false, vec3<i32>(0));
    }
    let area = edge(v0, v1, v2);
    let shift = u32(max(i32(bit_length(bitcast<u32>(area))) - 15, 0));
    let area_s = area >> shift;
    let b1 = ((e1 >> shift) << 15u) / area_s;
    let b2 = ((e2 >> shift) << 15u) / area_s;
    return Coverage(true, vec3<i32>(ONE_Q15 - b1 - b2, b1, b2));
}

fn interpolate(w: vec3<i32>, a: vec3<i32>) -> i32 {
    return a.x + mul_shr(w.y, a.y - a.x, 15u) + mul_shr(w.z, a.z - a.x, 15u);
}

fn pixel_depth(t: RasterTriangle, b: vec3<i32>) -> u32 {
    return u32(clamp(interpolate(b, t.depth), 0, (1 << DEPTH_BITS) - 1));
}

fn perspective_weights(t: RasterTriangle, b: vec3<i32>) -> vec3<i32> {
    let pc = b * t.inv_w;
    let sum = max((pc.x + pc.y + pc.z) >> 15u, 1);
    return vec3<i32>(pc.x / sum, pc.y / sum, pc.z / sum);
}

// The back layer (`Layer::Back`): the farthest surface of the transparent triangles.
override BACK_LAYER: bool = false;

// One job: a span of RASTER_SPAN pixels of a row of a triangle's bounding box (the CPU's
// `for_each_covered` walks whole rows; the pixels and what each does are the same).
fn raster_job(job: u32) {
    if (job >= job_count()) {
        return;
    }
    let j = find_job(job);
    let tri = j.x;
    let t = raster_triangles[tri];
    if (BACK_LAYER && materials[t.material].transparency <= 0) {
        return;
    }
    let bounds = pixel_bounds(t);
    let spans = u32(bounds.y - bounds.x) / RASTER_SPAN + 1u;
    let y = bounds.z + i32(j.y / spans);
    let first = bounds.x + i32((j.y % spans) * RASTER_SPAN);
    let last = min(first + i32(RASTER_SPAN) - 1, bounds.y);
    for (var x = first; x <= last; x++) {
        let cov = coverage(t, x, y, pixel_sample.point);
        if (cov.covered) {
            keep(u32(y) * params.width + u32(x), pixel_depth(t, cov.b), tri);
        }
    }
}

// Whether job `px` of a per-pixel pass is a pixel.
fn is_pixel(px: u32) -> bool {
    return px < params.width * params.height;
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn raster_pass(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>,
               @builtin(local_invocation_index) local: u32) {
    raster_job(job_index(wg, groups, local));
}

fn resolve_pixel(tri: u32, px: u32) -> GPixel {
    if (tri == NO_TRIANGLE) {
        return GPixel(vec3<i32>(0), 0u, vec3<i32>(0), NO_TRIANGLE);
    }
    let t = raster_triangles[tri];
    let x = i32(px % params.width);
    let y = i32(px / params.width);
    var b = vec3<i32>(ONE_Q15, 0, 0);
    let cov = coverage(t, x, y, pixel_sample.point);
    if (cov.covered) {
        b = cov.b;
    }
    let w = perspective_weights(t, b);
    var position = vec3<i32>(0);
    var normal = vec3<i32>(0);
    for (var c = 0u; c < 3u; c++) {
        position[c] = interpolate(w, vec3<i32>(t.position[0][c], t.position[1][c], t.position[2][c]));
        normal[c] = interpolate(w, vec3<i32>(t.normal[0][c], t.normal[1][c], t.normal[2][c]));
    }
    normal = normalize3(normal);
    if (dot12(normal, normalize3(params.eye - position)) < 0) {
        normal = -normal;
    }
    return GPixel(position, t.material, normal, tri);
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn resolve_pixels(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>,
                  @builtin(local_invocation_index) local: u32) {
    let px = job_index(wg, groups, local);
    if (!is_pixel(px)) {
        return;
    }
    if (!BACK_LAYER) {
        pixels[px] = resolve_pixel(atomicLoad(&winner[px]), px);
        return;
    }
    // A back surface counts only behind the pixel's front one (the CPU's `refraction_exit`
    // asks the same of the depths).
    var tri = atomicLoad(&back_winner[px]);
    if (atomicLoad(&back_depth[px]) <= atomicLoad(&depth[px])) {
        tri = NO_TRIANGLE;
    }
    back_pixels[px] = resolve_pixel(tri, px);
}
