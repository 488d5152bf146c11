// Twin of reference/src/fragments.rs: which voxels each triangle covers (its fragments), for
// the voxelize and inject stages. The conventions (closed boxes, the surface rule) are
// documented there. A stage provides `emit_fragment(triangle, voxel)`, `resolve_voxel(index)`
// and the `voxel_triangles` and `opacity` bindings; the two entry points below run them.

struct TriangleSetup {
    v: array<vec3<i32>, 3>,
    n: vec3<i32>,
    w: u32,
    u: u32,
    t: u32,
    edge_n: array<array<vec2<i32>, 3>, 3>,
    lo: vec3<i32>,
    hi: vec3<i32>,
    depth_slope: vec2<i32>,
    grow: i32,
}

// Twin of shared/src/snap.rs's integer_normal: (v1 - v0) × (v2 - v0), an i32 for voxel
// coordinates.
fn integer_normal(tri: VoxelTriangle) -> vec3<i32> {
    let e1 = tri.v[1] - tri.v[0];
    let e2 = tri.v[2] - tri.v[0];
    return vec3<i32>(
        e1.y * e2.z - e1.z * e2.y,
        e1.z * e2.x - e1.x * e2.z,
        e1.x * e2.y - e1.y * e2.x,
    );
}

fn triangle_setup(tri: VoxelTriangle) -> TriangleSetup {
    var s: TriangleSetup;
    s.v = tri.v;
    s.n = integer_normal(tri);
    for (var a = 0u; a < 3u; a++) {
        let p = projection_axes(a);
        let sign = select(-1, 1, s.n[a] >= 0);
        for (var j = 0u; j < 3u; j++) {
            let q = s.v[(j + 1u) % 3u];
            let du = q[p.x] - s.v[j][p.x];
            let dv = q[p.y] - s.v[j][p.y];
            s.edge_n[a][j] = vec2<i32>(-dv * sign, du * sign);
        }
    }
    let bounds = voxel_bounds(tri);
    s.lo = bounds.lo;
    s.hi = bounds.hi;
    s.w = tri.axis;
    let p = projection_axes(tri.axis);
    s.u = p.x;
    s.t = p.y;
    s.depth_slope = tri.depth_slope;
    s.grow = box_growth();
    return s;
}

fn plane_at(s: ptr<function, TriangleSetup>, c: vec3<i32>) -> Wide {
    var d = wide_mul((*s).n.x, c.x - (*s).v[0].x);
    d = wide_add(d, wide_mul((*s).n.y, c.y - (*s).v[0].y));
    return wide_add(d, wide_mul((*s).n.z, c.z - (*s).v[0].z));
}

fn projection_overlaps(s: ptr<function, TriangleSetup>, a: u32, bu: i32, bv: i32, size: i32) -> bool {
    let p = projection_axes(a);
    for (var j = 0u; j < 3u; j++) {
        let en = (*s).edge_n[a][j];
        let cu = bu + select(0, size, en.x > 0);
        let cv = bv + select(0, size, en.y > 0);
        let e = en.x * (cu - (*s).v[j][p.x]) + en.y * (cv - (*s).v[j][p.y]);
        if (e < 0) {
            return false;
        }
    }
    return true;
}

fn voxel_overlaps(s: ptr<function, TriangleSetup>, voxel: vec3<i32>, bits: u32) -> bool {
    let size = (1 << bits) + 2 * (*s).grow;
    let b = (voxel << vec3<u32>(bits)) - vec3<i32>((*s).grow);
    var c_lo = b;
    var c_hi = b;
    for (var i = 0u; i < 3u; i++) {
        if ((*s).n[i] > 0) {
            c_hi[i] += size;
        } else {
            c_lo[i] += size;
        }
    }
    if (wide_sign(plane_at(s, c_lo)) > 0 || wide_sign(plane_at(s, c_hi)) < 0) {
        return false;
    }
    for (var a = 0u; a < 3u; a++) {
        let p = projection_axes(a);
        if (!projection_overlaps(s, a, b[p.x], b[p.y], size)) {
            return false;
        }
    }
    return true;
}

fn column_candidates(s: ptr<function, TriangleSetup>, iu: i32, it: i32, bits: u32) -> vec2<i32> {
    if ((*s).n[(*s).w] == 0) {
        return vec2<i32>((*s).lo[(*s).w], (*s).hi[(*s).w]);
    }
    let half = 1 << (bits - 1u);
    let cu = (iu << bits) + half;
    let ct = (it << bits) + half;
    let du = cu - (*s).v[0][(*s).u];
    let dt = ct - (*s).v[0][(*s).t];
    let depth = (*s).v[0][(*s).w] + (((*s).depth_slope.x * du + (*s).depth_slope.y * dt) >> 15u);
    // Half the column width times the slopes, plus a rounding margin (see fragments.rs).
    let spread = (((abs((*s).depth_slope.x) + abs((*s).depth_slope.y)) << bits) >> 16u) + 4 + 3 * (*s).grow;
    let r = closed_range(depth - spread, depth + spread, bits);
    return vec2<i32>(max(r.x, (*s).lo[(*s).w]), min(r.y, (*s).hi[(*s).w]));
}

fn voxelize_column(s: ptr<function, TriangleSetup>, tri: u32, iu: i32, it: i32) {
    let bits = params.coord_bits;
    let k_range = column_candidates(s, iu, it, bits);
    let conservative = has_flag(FLAG_CONSERVATIVE);
    if (!conservative) {
        let half = 1 << (bits - 1u);
        let cu = (iu << bits) + half;
        let ct = (it << bits) + half;
        if ((*s).n[(*s).w] == 0 || !projection_overlaps(s, (*s).w, cu, ct, 0)) {
            return;
        }
        let sign = select(-1, 1, (*s).n[(*s).w] > 0);
        var c = vec3<i32>(0);
        c[(*s).u] = cu;
        c[(*s).t] = ct;
        for (var k = k_range.x; k <= k_range.y; k++) {
            c[(*s).w] = k << bits;
            let below = wide_sign(plane_at(s, c)) * sign;
            c[(*s).w] = (k + 1) << bits;
            let above = wide_sign(plane_at(s, c)) * sign;
            if (below <= 0 && above > 0) {
                var voxel = vec3<i32>(0);
                voxel[(*s).u] = iu;
                voxel[(*s).t] = it;
                voxel[(*s).w] = k;
                emit_fragment(tri, voxel);
                return;
            }
        }
        return;
    }
    for (var k = k_range.x; k <= k_range.y; k++) {
        var voxel = vec3<i32>(0);
        voxel[(*s).u] = iu;
        voxel[(*s).t] = it;
        voxel[(*s).w] = k;
        if (voxel_overlaps(s, voxel, bits)) {
            emit_fragment(tri, voxel);
        }
    }
}

// One job of the CPU's `for_each_fragment`: one row `iu` of a triangle's columns.
fn voxelize_job(job: u32) {
    if (job >= job_count()) {
        return;
    }
    let j = find_job(job);
    var s = triangle_setup(voxel_triangles[j.x]);
    let iu = s.lo[s.u] + i32(j.y);
    for (var it = s.lo[s.t]; it <= s.hi[s.t]; it++) {
        voxelize_column(&s, j.x, iu, it);
    }
}

// Twin of fragments::voxel_of.
fn voxel_of(v: vec3<i32>) -> u32 {
    return voxel_index(params.resolution, u32(v.x), u32(v.y), u32(v.z));
}

// Twin of fragments::resolve_mean: `(sum + count/2) / count`, or 0 for an empty voxel.
fn resolve_mean(sum: u32, count: u32) -> u32 {
    if (count == 0u) {
        return 0u;
    }
    return (sum + count / 2u) / count;
}

// One invocation per row of a triangle's bounding box: `emit_fragment` for its fragments.
@compute @workgroup_size(WORKGROUP_SIZE)
fn fragment_pass(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>,
                 @builtin(local_invocation_index) local: u32) {
    voxelize_job(job_index(wg, groups, local));
}

// One invocation per voxel: `resolve_voxel`.
@compute @workgroup_size(WORKGROUP_SIZE)
fn resolve_pass(@builtin(workgroup_id) wg: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>,
                @builtin(local_invocation_index) local: u32) {
    let i = job_index(wg, groups, local);
    if (i >= arrayLength(&opacity)) {
        return;
    }
    resolve_voxel(i);
}
