// Twin of reference/src/shadow_rays.rs: a point light's shadow at a pixel (`shadow_ray`) and
// at a voxel fragment (`fragment_shadow_ray`) as a segment tested against the triangles
// (direct_shadows = "rays"), in shadow units (shared/src/shadow_bvh.rs bounds every product).
// The stage declares `shadow_nodes` (ShadowNode, depth-first) and `shadow_triangles`
// (ShadowTriangle, in leaf order).

fn shadow_point(q12: vec3<i32>) -> vec3<i32> {
    let n = i32(params.resolution);
    // Q12 to voxel coordinates is a shift by 12 - coord_bits, then SHADOW_SHIFT more.
    let shift = 12u - params.coord_bits + SHADOW_SHIFT;
    return clamp(q12, vec3<i32>(-n << 12u), vec3<i32>((2 * n) << 12u)) >> vec3<u32>(shift);
}

fn segment_meets_box(o: vec3<i32>, l: vec3<i32>, node: ShadowNode) -> bool {
    // Doubled: the box's centre and extent, the centres' offset, the segment's half length.
    let h = node.hi - node.lo;
    let t = node.lo + node.hi - o - l;
    let d = l - o;
    if (any(abs(t) > h + abs(d))) {
        return false;
    }
    let across = abs(t.yzx * d.zxy - t.zxy * d.yzx);
    return !any(across > h.yzx * abs(d.zxy) + h.zxy * abs(d.yzx));
}

// The triple products, exact below 2^42, as h·2^13 + l in two i32s (the CPU twin's i64): on a
// GPU cheaper than `Wide`'s emulated 64-bit products. a·c for |a| < 2^13 and |c| < 2^27, by
// c's high and low parts: each sum stays below 2^29.
fn split_dot(a: vec3<i32>, c: vec3<i32>) -> vec2<i32> {
    let hi = a * (c >> vec3<u32>(13u));
    let lo = a * (c & vec3<i32>(0x1fff));
    return vec2<i32>(hi.x + hi.y + hi.z, lo.x + lo.y + lo.z);
}

// The sign of h·2^13 + l: the low part's whole multiples of 2^13 carried into the high part,
// which leaves a remainder in 0..2^13.
fn split_sign(v: vec2<i32>) -> i32 {
    let h = v.x + (v.y >> 13u);
    if (h != 0) {
        return select(1, -1, h < 0);
    }
    return select(0, 1, (v.y & 0x1fff) != 0);
}

fn cross_i32(a: vec3<i32>, b: vec3<i32>) -> vec3<i32> {
    return a.yzx * b.zxy - a.zxy * b.yzx;
}

fn lex_less(p: vec3<i32>, q: vec3<i32>) -> bool {
    return p.x < q.x || (p.x == q.x && (p.y < q.y || (p.y == q.y && p.z < q.z)));
}

fn edge_keeps(p: vec3<i32>, q: vec3<i32>, positive: bool) -> bool {
    return lex_less(p, q) == positive;
}

fn segment_crosses(o: vec3<i32>, l: vec3<i32>, t: ShadowTriangle) -> bool {
    var v = array<vec3<i32>, 3>(t.a, t.b, t.c);
    var a = array<vec3<i32>, 3>(t.a - o, t.b - o, t.c - o);
    let d = l - o;
    let c12 = cross_i32(a[1], a[2]);
    // Edge k runs from vertex k + 1 to vertex k + 2.
    let edges = vec3<i32>(
        split_sign(split_dot(d, c12)),
        split_sign(split_dot(d, cross_i32(a[2], a[0]))),
        split_sign(split_dot(d, cross_i32(a[0], a[1]))),
    );
    let facing = edges.x + edges.y + edges.z;
    if (any(edges * facing < vec3<i32>(0)) || facing == 0) {
        return false;
    }
    for (var k = 0u; k < 3u; k++) {
        if (edges[k] == 0 && !edge_keeps(v[(k + 1u) % 3u], v[(k + 2u) % 3u], facing > 0)) {
            return false;
        }
    }
    // Six times the signed volumes of (o, triangle) and (l, triangle).
    let side_o = split_dot(a[0], c12);
    let normal = cross_i32(a[1] - a[0], a[2] - a[0]);
    let side_l = side_o - split_dot(d, normal);
    // |side_o| / |normal| is the start's distance from the plane; |normal|∞ stands for |normal|.
    let an = abs(normal);
    let reach = vec2<i32>(0, SHADOW_OFFSET * max(an.x, max(an.y, an.z)));
    let near = split_sign(side_o - reach) < 0 && split_sign(side_o + reach) > 0;
    return !near && split_sign(side_o) * split_sign(side_l) < 0;
}

fn shadow_ray(pos: vec3<i32>, n: vec3<i32>, light: vec3<i32>) -> i32 {
    return shadow_ray_from(shadow_point(pos), n, shadow_point(light));
}

// Twin of FRAGMENT_SHADOW_POINTS: eighths of a voxel across the triangle's dominant axis.
const FRAGMENT_SHADOW_POINTS = array<vec2<i32>, 4>(vec2<i32>(1, 3), vec2<i32>(3, -1), vec2<i32>(-1, -3), vec2<i32>(-3, 1));

fn fragment_shadow_ray(center: vec3<i32>, tri: VoxelTriangle, light: vec3<i32>) -> i32 {
    let axes = projection_axes(tri.axis);
    let v0 = tri.v[0] >> vec3<u32>(SHADOW_SHIFT);
    let n = tri.normal;
    let l = shadow_point(light);
    var sum = 0;
    for (var k = 0u; k < 4u; k++) {
        var q = center;
        q[axes.x] += FRAGMENT_SHADOW_POINTS[k].x * (ONE / 8);
        q[axes.y] += FRAGMENT_SHADOW_POINTS[k].y * (ONE / 8);
        let c = shadow_point(q);
        // The point's height over the plane, shadow units: a difference below 2^13 times Q12.
        let h = (c - v0) * n;
        let height = (h.x + h.y + h.z) >> 12u;
        let on_plane = c - ((n * height) >> vec3<u32>(12u));
        sum += shadow_ray_from(on_plane, n, l);
    }
    // The mean of four, rounding halves up.
    return (sum + 2) >> 2u;
}

fn shadow_ray_from(start: vec3<i32>, n: vec3<i32>, l: vec3<i32>) -> i32 {
    // The start off the surface: SHADOW_OFFSET units times the normal, floored.
    let o = start + ((n * SHADOW_OFFSET) >> vec3<u32>(12u));
    var visibility = ONE;
    // The root's skip is the node count (0 in the one zeroed node of a frame without any).
    let end = shadow_nodes[0].skip;
    var i = 0u;
    while (i < end) {
        let node = shadow_nodes[i];
        if (!segment_meets_box(o, l, node)) {
            i = node.skip;
            continue;
        }
        if (node.leaf == 0u) {
            i += 1u;
            continue;
        }
        let first = node.leaf >> 3u;
        for (var k = first; k < first + (node.leaf & 7u); k++) {
            let t = shadow_triangles[k];
            if (segment_crosses(o, l, t)) {
                visibility = mul12(visibility, t.transmittance);
                if (visibility == 0) {
                    return 0;
                }
            }
        }
        i = node.skip;
    }
    return visibility;
}
