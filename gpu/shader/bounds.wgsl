// Twin of shared/src/bounds.rs: the voxels and pixels a snapped triangle's bounding box spans.

fn projection_axes(w: u32) -> vec2<u32> {
    if (w == 0u) {
        return vec2<u32>(1u, 2u);
    } else if (w == 1u) {
        return vec2<u32>(2u, 0u);
    }
    return vec2<u32>(0u, 1u);
}

fn closed_range(min_c: i32, max_c: i32, bits: u32) -> vec2<i32> {
    return vec2<i32>(-((-min_c) >> bits) - 1, max_c >> bits);
}

struct VoxelBounds {
    lo: vec3<i32>,
    hi: vec3<i32>,
}

fn box_growth() -> i32 {
    return select(0, SNAP_DILATION, has_flag(FLAG_CONSERVATIVE));
}

fn voxel_bounds(tri: VoxelTriangle) -> VoxelBounds {
    let last = i32(params.resolution) - 1;
    let grow = box_growth();
    var b: VoxelBounds;
    for (var i = 0u; i < 3u; i++) {
        let min_c = min(min(tri.v[0][i], tri.v[1][i]), tri.v[2][i]);
        let max_c = max(max(tri.v[0][i], tri.v[1][i]), tri.v[2][i]);
        let r = closed_range(min_c - grow, max_c + grow, params.coord_bits);
        b.lo[i] = max(r.x, 0);
        b.hi[i] = min(r.y, last);
    }
    return b;
}

fn pixel_range(min_c: i32, max_c: i32, side: u32, span: vec2<i32>) -> vec2<i32> {
    let lo = (min_c - span.y + (1 << SUBPIXEL_BITS) - 1) >> SUBPIXEL_BITS;
    let hi = (max_c - span.x) >> SUBPIXEL_BITS;
    return vec2<i32>(max(lo, 0), min(hi, i32(side) - 1));
}

// shared/src/samples.rs' `sample_span`: where a pixel's sample points lie, from its corner.
fn sample_span() -> vec2<i32> {
    if (params.samples_per_pixel > 1u) {
        return vec2<i32>(0, (1 << SUBPIXEL_BITS) - 1);
    }
    let centre = 1 << (SUBPIXEL_BITS - 1u);
    return vec2<i32>(centre, centre);
}

// (x0, x1, y0, y1), inclusive.
fn pixel_bounds(t: RasterTriangle) -> vec4<i32> {
    let xs = vec3<i32>(t.xy[0].x, t.xy[1].x, t.xy[2].x);
    let ys = vec3<i32>(t.xy[0].y, t.xy[1].y, t.xy[2].y);
    let span = sample_span();
    let x = pixel_range(min(min(xs.x, xs.y), xs.z), max(max(xs.x, xs.y), xs.z), params.width, span);
    let y = pixel_range(min(min(ys.x, ys.y), ys.z), max(max(ys.x, ys.y), ys.z), params.height, span);
    return vec4<i32>(x.x, x.y, y.x, y.y);
}
