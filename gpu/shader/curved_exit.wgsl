// Twin of shared/src/curved_exit.rs (which says why): where a ray refracted into a curved
// transparent object leaves it, through the sphere that touches the front surface at the
// front point and passes through the back point, where that sphere's normal at the back point
// agrees with the back layer's.

// Rust's `Option` of `curved_exit`: the exit point and the normal there facing into the
// object, when `found`.
struct CurvedExit {
    found: bool,
    point: vec3<i32>,
    normal: vec3<i32>,
}

fn curved_exit(front: vec3<i32>, front_normal: vec3<i32>, back: vec3<i32>, back_normal: vec3<i32>, inside: vec3<i32>) -> CurvedExit {
    let none = CurvedExit(false, vec3<i32>(0), vec3<i32>(0));
    // The front normal's line into the object, `front + u·a`.
    let a = -front_normal;
    let chord = back - front;
    let cos_phi = dot12(normalize3(chord), a);
    if (cos_phi < MIN_COS) {
        return none;
    }
    // The radius `|D| / (2·cos φ)`, in voxels below `MAX_RADIUS`.
    let span = length3(chord);
    let twice = 2 * cos_phi;
    if (span / twice >= MAX_RADIUS) {
        return none;
    }
    let radius = div12(span, twice);
    let centre = front + scale_unit(a, radius);
    if (dot12(normalize3(centre - back), back_normal) < MIN_AGREEMENT) {
        return none;
    }
    // The ray's chord through that sphere from `front` along `inside`: `2r·cos θt`.
    let through = 2 * mul_unit(dot12(inside, a), radius);
    if (through <= 0) {
        return none;
    }
    let exit = front + scale_unit(inside, through);
    return CurvedExit(true, exit, normalize3(centre - exit));
}
