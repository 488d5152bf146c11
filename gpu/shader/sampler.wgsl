// Twin of reference/src/sampler.rs: one quadrilinear sample of a cone, by hand.

struct Facing {
    face: vec3<u32>,
    weight: vec3<i32>,
    // With the occluding face blend, how much of its opacity a face read alone keeps.
    full: vec3<i32>,
    // A shadow cone's: opacity alone (the colour channels read as zero).
    opacity_only: bool,
    // A diffuse cone of a blended normal's: it reads the levels above 0 as blended for its
    // direction (shade.wgsl's `blend_levels`), the `blend`th copy. `blended` comes from a
    // literal at every call (cone.wgsl's `diffuse_cones`), so that the code of each way is
    // compiled apart: a CPU adapter runs both sides of a branch its lanes take apart.
    blended: bool,
    blend: u32,
    // A specular, refraction or shadow cone's: it reads `ahead_rg` / `ahead_ba`, the grid of
    // the specular cones' extra bounce (the host binds the grid itself there without one; the
    // inject stage, whose cones are all diffuse, binds a stand-in it never reads).
    ahead: bool,
}

// Texel word `i` as the cone reads it: a cone that keeps opacity alone loads only the half
// that holds it.
fn channels(i: u32, facing: Facing) -> vec4<i32> {
    var ba: u32;
    if (facing.ahead) {
        ba = ahead_ba[i];
    } else {
        ba = grid_ba[i];
    }
    if (facing.opacity_only) {
        return vec4<i32>(0, 0, 0, i32(half16(ba, 1u)));
    }
    var rg: u32;
    if (facing.ahead) {
        rg = ahead_rg[i];
    } else {
        rg = grid_rg[i];
    }
    return vec4<i32>(i32(half16(rg, 0u)), i32(half16(rg, 1u)), i32(half16(ba, 0u)), i32(half16(ba, 1u)));
}

// Texel `i` of the blended levels (shade.wgsl's `blend_levels`): both halves in one load,
// where the grid's are two.
fn blended_channels(i: u32) -> vec4<i32> {
    let w = blended[i];
    return vec4<i32>(i32(half16(w.x, 0u)), i32(half16(w.x, 1u)), i32(half16(w.y, 0u)), i32(half16(w.y, 1u)));
}

// The faces the cone travels along, weighted: the texel's six values start at `first`.
// Each of the three is loaded once, for the blend and for the occluding blend's test.
fn blend_faces(first: u32, facing: Facing) -> vec4<i32> {
    let v = array<vec4<i32>, 3>(channels(first + facing.face.x, facing), channels(first + facing.face.y, facing),
                                channels(first + facing.face.z, facing));
    let sum = facing.weight.x * v[0] + facing.weight.y * v[1] + facing.weight.z * v[2];
    var best = sum >> vec4<u32>(12u);
    // The occluding blend: a face alone, at its `full` fraction, where more opaque.
    for (var a = 0u; a < 3u; a++) {
        let s = facing.full[a];
        if (s != 0 && mul12(v[a].w, s) > best.w) {
            best = vec4<i32>(mul12(v[a].x, s), mul12(v[a].y, s), mul12(v[a].z, s), mul12(v[a].w, s));
        }
    }
    return best;
}

// Twin of cone::side_weight: a level-0 voxel's face weights (sides.wgsl) blended as the cone
// blends faces.
fn side_weight(packed: u32, facing: Facing) -> i32 {
    let sum = facing.weight.x * face_weight(packed, facing.face.x)
        + facing.weight.y * face_weight(packed, facing.face.y)
        + facing.weight.z * face_weight(packed, facing.face.z);
    return sum >> 12u;
}

// Voxel `voxel` of `level` (its index within the level) as a cone of `facing` sees it.
// `coarse` (a literal, see Facing.blended): the level is known to be above 0.
fn voxel_texel(level: u32, level_offset: u32, faces: u32, facing: Facing, voxel: u32, coarse: bool) -> vec4<i32> {
    if (facing.blended && (coarse || level > 0u)) {
        return blended_channels(level_offset + voxel);
    }
    let i = level_offset + voxel * faces;
    if (faces > 1u) {
        return blend_faces(i, facing);
    }
    let c = channels(i, facing);
    // A level-0 voxel of a one-sided grid, as far as it faces the cone.
    if (!coarse && level == 0u && has_flag(FLAG_ONE_SIDED)) {
        let w = side_weight(normals[voxel], facing);
        return vec4<i32>(mul12(c.x, w), mul12(c.y, w), mul12(c.z, w), mul12(c.w, w));
    }
    return c;
}

// (a·(256 - f) + b·f) >> 8, with one multiply.
fn lerp8(a: vec4<i32>, b: vec4<i32>, f: i32) -> vec4<i32> {
    return ((a << vec4<u32>(8u)) + (b - a) * f) >> vec4<u32>(8u);
}

// Whether the footprint of `level` whose first texel is `first` holds anything
// (footprints.wgsl's bits; `first` is in -1..side for a position inside the volume).
fn footprint_occupied(level: u32, side: i32, first: vec3<i32>) -> bool {
    let n = u32(side) + 1u;
    let f = u32(first.x + 1) + n * (u32(first.y + 1) + n * u32(first.z + 1));
    return ((footprints[params.footprint_offsets[level] + f / 32u] >> (f % 32u)) & 1u) != 0u;
}

// `coarse`: as in voxel_texel.
fn sample_level(level: u32, facing: Facing, p: vec3<i32>, coarse: bool) -> vec4<i32> {
    let side = i32(params.resolution >> level);
    var offset = params.level_offsets[level];
    var faces = level_faces(level);
    // A cone with blended levels reads one value a texel, above level 0 from its copy in
    // `blended`: the copies in order, in each the levels above 0 in order (those before this
    // one hold FACES words a texel in the grid).
    if (facing.blended) {
        if (coarse || level > 0u) {
            let levels_before = (offset - params.level_offsets[1]) / FACES;
            offset = facing.blend * params.blend_stride + levels_before;
        }
        faces = 1u;
    }
    let q = (p >> vec3<u32>(level)) - vec3<i32>(ONE / 2);
    let i = q >> vec3<u32>(12u);
    if (!footprint_occupied(level, side, i)) {
        return vec4<i32>(0);
    }
    let f = (q & vec3<i32>(ONE - 1)) >> vec3<u32>(4u);
    // The footprint's two texels along each axis, clamped into the level, and whether each
    // lies in it (one outside reads as zero): one way for every footprint, border or not,
    // since a CPU adapter runs both sides of a branch its lanes take apart.
    let last = vec3<i32>(side - 1);
    let lo = clamp(i, vec3<i32>(0), last);
    let hi = clamp(i + vec3<i32>(1), vec3<i32>(0), last);
    let lo_in = lo == i;
    let hi_in = hi == i + vec3<i32>(1);
    var yz: array<vec4<i32>, 4>;
    for (var k = 0u; k < 4u; k++) {
        let dy = (k & 1u) != 0u;
        let dz = k > 1u;
        let row = u32(side) * (u32(select(lo.y, hi.y, dy)) + u32(side) * u32(select(lo.z, hi.z, dz)));
        let row_in = select(lo_in.y, hi_in.y, dy) && select(lo_in.z, hi_in.z, dz);
        let a = voxel_texel(level, offset, faces, facing, row + u32(lo.x), coarse);
        let b = voxel_texel(level, offset, faces, facing, row + u32(hi.x), coarse);
        yz[k] = lerp8(select(vec4<i32>(0), a, row_in && lo_in.x), select(vec4<i32>(0), b, row_in && hi_in.x), f.x);
    }
    let z0 = lerp8(yz[0], yz[1], f.y);
    let z1 = lerp8(yz[2], yz[3], f.y);
    return lerp8(z0, z1, f.z);
}

fn facing(dir: vec3<i32>) -> Facing {
    var face = vec3<u32>(0u, 2u, 4u);
    for (var a = 0u; a < 3u; a++) {
        if (dir[a] < 0) {
            face[a] += 1u;
        }
    }
    var weight = vec3<i32>(mul12(dir.x, dir.x), mul12(dir.y, dir.y), mul12(dir.z, dir.z));
    var largest = 2u;
    if (weight.x >= weight.y && weight.x >= weight.z) {
        largest = 0u;
    } else if (weight.y >= weight.z) {
        largest = 1u;
    }
    let others = weight.x + weight.y + weight.z - weight[largest];
    weight[largest] = ONE - others;
    var full = vec3<i32>(0);
    if (has_flag(FLAG_OCCLUDING_FACES)) {
        full = min(weight << vec3<u32>(2u), vec3<i32>(ONE));
    }
    return Facing(face, weight, full, false, false, 0u, false);
}

fn sample_grid(level_q8: i32, facing: Facing, p: vec3<i32>) -> vec4<i32> {
    let last = i32(params.levels) - 1;
    let lv = clamp(level_q8, 0, last * 256);
    let l0 = lv >> 8u;
    let f = lv & 255;
    // A blended cone's sample above level 0 is read as such (`coarse`), each way compiled
    // apart; below it, the lanes of a CPU adapter mostly agree (the steps' levels are the
    // same for every diffuse cone but where the level cap holds one back).
    var s0: vec4<i32>;
    if (facing.blended && l0 > 0) {
        s0 = sample_level(u32(l0), facing, p, true);
    } else {
        s0 = sample_level(u32(l0), facing, p, false);
    }
    var s = s0;
    if (f != 0) {
        // Never level 0: its code for level-0 texels compiles away.
        let s1 = sample_level(u32(l0 + 1), facing, p, true);
        s = s0 + (((s1 - s0) * f) >> vec4<u32>(8u));
    }
    return s;
}
