// Twin of reference/src/contact.rs: what faces a surface nearer than its cones start, the
// level-0 voxels half a voxel, one and one and a half voxels out along its normal whose own
// surfaces face back toward it, composited front to back (the diffuse cones' grid; the
// opacity is the same in either).

fn normal_axis(packed: u32, axis: u32) -> i32 {
    // The field's sign bit moved to bit 31, then shifted back arithmetically.
    return bitcast<i32>(packed << (22u - 10u * axis)) >> 22u;
}

fn near_surface(pos: vec3<i32>, n: vec3<i32>) -> vec4<i32> {
    let side = i32(params.resolution);
    var near = vec4<i32>(0);
    var last = vec3<i32>(-1);
    var k = ONE / 2;
    while (k < params.cone_start && near.w < ONE) {
        let v = (pos + vec3<i32>(mul12(n.x, k), mul12(n.y, k), mul12(n.z, k))) >> vec3<u32>(12u);
        // Each voxel once, though two points fall in it.
        if (any(v != last)) {
            last = v;
            if (all(v >= vec3<i32>(0)) && all(v < vec3<i32>(side))) {
                let i = voxel_index(u32(side), u32(v.x), u32(v.y), u32(v.z));
                let rg = grid_rg[i];
                let ba = grid_ba[i];
                let packed = normals[i];
                // Its mean normal against the surface's, Q9 × Q12: facing back below cos −1/2.
                let facing = normal_axis(packed, 0u) * n.x + normal_axis(packed, 1u) * n.y + normal_axis(packed, 2u) * n.z;
                if ((ba >> 16u) != 0u && facing < -(1 << 20u)) {
                    let keep = ONE - near.w;
                    let c = vec4<i32>(i32(rg & 0xffffu), i32(rg >> 16u), i32(ba & 0xffffu), i32(ba >> 16u));
                    near += vec4<i32>(mul12(keep, c.x), mul12(keep, c.y), mul12(keep, c.z), mul12(keep, c.w));
                }
            }
        }
        k += ONE / 2;
    }
    return near;
}
