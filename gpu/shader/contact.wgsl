// Twin of reference/src/contact.rs: what faces a surface nearer than its cones start, level 0
// half a voxel, one and one and a half voxels out along its normal (the nearest voxel along
// its dominant axis, bilinear across the other two, each voxel counted where its own
// surfaces face back toward it), composited front to back (the diffuse cones' grid; the
// opacity is the same in either).

// Voxel `v` of level 0 as a surface of normal `n` sees it: its premultiplied RGBA where its
// own surfaces face back against `n` (cos below −1/2), else nothing.
fn facing_voxel(v: vec3<i32>, n: vec3<i32>) -> vec4<i32> {
    let side = i32(params.resolution);
    if (any(v < vec3<i32>(0)) || any(v >= vec3<i32>(side))) {
        return vec4<i32>(0);
    }
    let i = voxel_index(u32(side), u32(v.x), u32(v.y), u32(v.z));
    let ba = grid_ba[i];
    if ((ba >> 16u) == 0u) {
        return vec4<i32>(0);
    }
    let packed = normals[i];
    // Its mean normal against the surface's, Q9 × Q12.
    let facing = normal_axis(packed, 0u) * n.x + normal_axis(packed, 1u) * n.y + normal_axis(packed, 2u) * n.z;
    if (facing >= -(1 << 20u)) {
        return vec4<i32>(0);
    }
    let rg = grid_rg[i];
    return vec4<i32>(i32(rg & 0xffffu), i32(rg >> 16u), i32(ba & 0xffffu), i32(ba >> 16u));
}

// Level 0 at `q`: the nearest voxel along the dominant axis of `n`, bilinear across the other
// two (the CPU's `facing_texels`).
fn facing_texels(q: vec3<i32>, n: vec3<i32>) -> vec4<i32> {
    let a = abs(n);
    var axis = 2u;
    if (a.x >= a.y && a.x >= a.z) {
        axis = 0u;
    } else if (a.y >= a.z) {
        axis = 1u;
    }
    let u = (axis + 1u) % 3u;
    let w = (axis + 2u) % 3u;
    var base = (q - vec3<i32>(ONE / 2)) >> vec3<u32>(12u);
    base[axis] = q[axis] >> 12u;
    let fu = ((q[u] - ONE / 2) & (ONE - 1)) >> 4u;
    let fw = ((q[w] - ONE / 2) & (ONE - 1)) >> 4u;
    var du = vec3<i32>(0);
    du[u] = 1;
    var dw = vec3<i32>(0);
    dw[w] = 1;
    let near = lerp8(facing_voxel(base, n), facing_voxel(base + du, n), fu);
    let far = lerp8(facing_voxel(base + dw, n), facing_voxel(base + dw + du, n), fu);
    return lerp8(near, far, fw);
}

fn near_surface(pos: vec3<i32>, n: vec3<i32>) -> vec4<i32> {
    var near = vec4<i32>(0);
    var k = ONE / 2;
    while (k < params.cone_start && near.w < ONE) {
        let c = facing_texels(pos + vec3<i32>(mul12(n.x, k), mul12(n.y, k), mul12(n.z, k)), n);
        let keep = ONE - near.w;
        near += vec4<i32>(mul12(keep, c.x), mul12(keep, c.y), mul12(keep, c.z), mul12(keep, c.w));
        k += ONE / 2;
    }
    return near;
}
