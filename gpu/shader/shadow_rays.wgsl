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

fn wide_dot(a: vec3<i32>, b: vec3<i32>) -> Wide {
    return wide_add(wide_add(wide_mul(a.x, b.x), wide_mul(a.y, b.y)), wide_mul(a.z, b.z));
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
        wide_sign(wide_dot(d, c12)),
        wide_sign(wide_dot(d, cross_i32(a[2], a[0]))),
        wide_sign(wide_dot(d, cross_i32(a[0], a[1]))),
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
    let side_o = wide_dot(a[0], c12);
    let normal = cross_i32(a[1] - a[0], a[2] - a[0]);
    let side_l = wide_add(side_o, wide_neg(wide_dot(normal, d)));
    // |side_o| / |normal| is the start's distance from the plane; |normal|∞ stands for |normal|.
    let an = abs(normal);
    let reach = SHADOW_OFFSET * max(an.x, max(an.y, an.z));
    let near = wide_sign(wide_add(side_o, wide_from(-reach))) < 0
        && wide_sign(wide_add(side_o, wide_from(reach))) > 0;
    return !near && wide_sign(side_o) * wide_sign(side_l) < 0;
}

fn shadow_ray(pos: vec3<i32>, n: vec3<i32>, light: vec3<i32>) -> i32 {
    return shadow_ray_from(shadow_point(pos), n, shadow_point(light));
}

fn fragment_shadow_ray(center: vec3<i32>, tri: VoxelTriangle, light: vec3<i32>) -> i32 {
    let c = shadow_point(center);
    let v0 = tri.v[0] >> vec3<u32>(SHADOW_SHIFT);
    let n = tri.normal;
    // The centre's height over the plane, shadow units: a difference below 2^13 times Q12.
    let h = (c - v0) * n;
    let height = (h.x + h.y + h.z) >> 12u;
    let on_plane = c - ((n * height) >> vec3<u32>(12u));
    return shadow_ray_from(on_plane, n, shadow_point(light));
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
