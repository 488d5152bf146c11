// Twin of reference/src/cone.rs: cone tracing through the mip levels (one sample: sampler.wgsl).

fn in_volume(q: vec3<i32>) -> bool {
    let max_c = i32(params.resolution) << 12u;
    return all(q >= vec3<i32>(0)) && all(q < vec3<i32>(max_c));
}

// Twin of cone::into_volume: q clamped into the volume, axis by axis.
fn into_volume(q: vec3<i32>) -> vec3<i32> {
    return clamp(q, vec3<i32>(0), vec3<i32>((i32(params.resolution) << 12u) - 1));
}

// The step at distance t: its mip level (Q8) in x, the distance of the next step in y
// (shared/src/cones.rs).
fn step_at(aperture: i32, cone_step: i32, t: i32) -> vec2<i32> {
    let diameter = max(mul_shr(aperture, t, 12u), ONE);
    let next = t + max(mul_shr(diameter, cone_step, 12u), ONE / 2);
    return vec2<i32>(log2_q8(diameter), next);
}

// How far from q, inside the volume, a footprint may reach and read only zeros (Q12): from
// the empty-space distances' second half, where their last pass leaves them
// (empty_space.wgsl), (d − 1)·B + 1 voxels in a block at distance d (twin of
// EmptySpace::room, which says why).
fn empty_room(q: vec3<i32>) -> i32 {
    let s = empty_shifts();
    let b = vec3<u32>(q) >> vec3<u32>(12u + s.y);
    let d = i32(empty_space[(1u << (3u * s.x)) + (b.x | (b.y << s.x) | (b.z << (2u * s.x)))]);
    return max(((d - 1) << s.y) + 1, 0) * ONE;
}

// Twins of empty_space.rs's SKIP_MARGIN and sample_reach and of cone.rs's inside_by: the
// rounding a skip keeps clear of, how far a sample at level_q8 may read, how far q is from
// the volume's edge.
const SKIP_MARGIN: i32 = ONE / 16;

fn sample_reach(level_q8: i32) -> i32 {
    let lv = clamp(level_q8, 0, (i32(params.levels) - 1) * 256);
    let coarser = u32((lv >> 8u) + select(0, 1, (lv & 255) != 0));
    return (3 * ONE / 2) << coarser;
}

fn inside_by(q: vec3<i32>) -> i32 {
    let m = min(q, vec3<i32>((i32(params.resolution) << 12u) - 1) - q);
    return min(m.x, min(m.y, m.z));
}

// Step k at distance t (x: its level, Q8; y: the next t) of the cone whose step table's
// header is h (its steps follow it, then the step at the frame's cone_max_distance, where
// every radiance and diffuse cone ends; cone.rs's ConeSchedule::step). No cone runs past the
// table (`step_table` says why; the index is clamped only to stay in the buffer). A shadow
// cone computes the steps of its second half, those of a cone as wide as the remaining
// length: no other cone has a step_at, since a CPU adapter runs every side of a branch.
fn cone_step(h: vec2<i32>, k: u32, t: i32, ending: bool, shadow: bool, aperture: i32, max_distance: i32) -> vec2<i32> {
    var index = min(k, u32(h.y) - 1u);
    if (ending) {
        index = u32(h.y);
    }
    var step = cone_steps[u32(h.x) + index];
    if (shadow && 2 * t > max_distance) {
        let rest = max_distance - t;
        step = step_at(aperture, params.cone_step, rest);
        step.y = t + (step.y - rest);
    }
    return step;
}

// Twin of cone::exit_sample: where the samples' path of a cone whose axis leaves the volume
// between the step before (axis point `last_axis` inside, sample at `last_q`, `last_level`)
// and this one (`axis`, `q`, `level`) meets the step's share inside, that share (Q8, by the
// first axis the cone's axis leaves along) and the level there.
struct ExitSample {
    at: vec3<i32>,
    level: i32,
    inside: i32,
}

fn exit_sample(last_axis: vec3<i32>, last_q: vec3<i32>, last_level: i32, axis: vec3<i32>, q: vec3<i32>, level: i32) -> ExitSample {
    let edge = into_volume(axis);
    var inside = 256;
    for (var a = 0u; a < 3u; a++) {
        // Both differences are below 2^21, so the shifted one fits an i32.
        if (edge[a] != axis[a]) {
            inside = min(inside, ((edge[a] - last_axis[a]) << 8u) / (axis[a] - last_axis[a]));
        }
    }
    // lerp8's integer: (256a + (b - a)f) >> 8 is a + ((b - a)f >> 8).
    let at = into_volume(last_q + (((q - last_q) * inside) >> vec3<u32>(8u)));
    return ExitSample(at, last_level + (((level - last_level) * inside) >> 8u), inside);
}

// The kinds of cone (ConeKind in cone.rs); `n` is only read by a diffuse cone.
const CONE_RADIANCE: u32 = 0u;
const CONE_DIFFUSE: u32 = 1u;
const CONE_SHADOW: u32 = 2u;

// `blended`, `blend`: a diffuse cone's Facing.blended and Facing.blend (sampler.wgsl), false
// and 0 for any other.
fn trace_cone(origin: vec3<i32>, dir: vec3<i32>, aperture: i32, table: u32, max_distance: i32, kind: u32, n: vec3<i32>, blended: bool, blend: u32) -> vec4<i32> {
    let shadow = kind == CONE_SHADOW;
    var acc = vec4<i32>(0);
    var t = 0;
    var k = 0u;
    // The step table's (offset, length) (shared/src/cones.rs `step_table`, made once per
    // frame on the host).
    let h = cone_steps[table];
    var cone_facing = facing(dir);
    cone_facing.opacity_only = shadow;
    cone_facing.blended = blended;
    cone_facing.blend = blend;
    cone_facing.ahead = kind != CONE_DIFFUSE;
    // The last step, at the cone's end (cone.rs says why).
    var ending = false;
    // The axis's point, the sample's position and the level of the step before, which a
    // leaving sample starts from.
    var last_axis = origin;
    var last_q = origin;
    var last_level = 0;
    while ((t < max_distance || ending) && acc.w < OPAQUE) {
        let axis = origin + scale_unit(dir, t);
        var q = axis;
        var coarsest = 0x7fffffff;
        if (kind == CONE_DIFFUSE) {
            let diameter = max(mul_shr(aperture, t, 12u), ONE);
            let height = params.cone_start + mul_unit(dot12(n, dir), t);
            let lift = max(diameter - height, 0);
            // Lifted as far as the volume allows (cone.rs says why).
            q = into_volume(axis + scale_unit(n, lift));
            // The height it is lifted to: less than the lift where the volume stops it.
            // mul_unit: the lift may pass 128 voxels, where a plain Q12 product overflows.
            let d = q - axis;
            let above = height + mul_unit(n.x, d.x) + mul_unit(n.y, d.y) + mul_unit(n.z, d.z);
            // No texel wider than the cap's fraction of the sample's height.
            if (params.diffuse_level_cap < ONE) {
                coarsest = log2_q8(max(mul_unit(params.diffuse_level_cap, above), ONE));
            }
        }
        // The axis out of the volume: a last sample where the cone leaves it, weighed by the
        // share of the step inside (cone.rs says why).
        let leaving = !in_volume(axis);
        var step = cone_step(h, k, t, ending, shadow, aperture, max_distance);
        var inside = 256;
        if (leaving) {
            if (t == 0) {
                break;
            }
            let exit = exit_sample(last_axis, last_q, last_level, axis, q, step.x);
            q = exit.at;
            step.x = exit.level;
            inside = exit.inside;
        }
        // Empty space: a narrow cone's sample that reads nothing adds nothing, nor do those
        // of the steps after it that stay as far inside the room around q and inside the
        // volume: pass them without sampling, up to the last (cone.rs).
        var empty = false;
        // The step this one ends at: past the empty ones it passes.
        var here = t;
        if (kind != CONE_DIFFUSE && !leaving && !ending) {
            let room = empty_room(q) - SKIP_MARGIN;
            empty = sample_reach(step.x) <= room;
            if (empty) {
                let inside = inside_by(q) - SKIP_MARGIN;
                let from_t = t;
                while (step.y < max_distance) {
                    let after = cone_step(h, k + 1u, step.y, false, shadow, aperture, max_distance);
                    if (step.y - from_t > inside || step.y - from_t + sample_reach(after.x) > room) {
                        break;
                    }
                    k++;
                    here = step.y;
                    step = after;
                }
            }
        }
        last_axis = axis;
        last_q = q;
        if (empty) {
            last_axis = origin + scale_unit(dir, here);
            last_q = last_axis;
        }
        last_level = step.x;
        if (!empty) {
            let sample = sample_grid(min(step.x, coarsest), cone_facing, q);
            // Opacity is per OPACITY_LENGTH of travel; this step covers `cone_step` of a texel.
            let scale = i32(opacity_scale[clamp(sample.w, 0, ONE)]);
            var s = vec4<i32>(0);
            // A leaving sample's share of its step, Q8.
            for (var c = 0u; c < 4u; c++) {
                s[c] = (mul12(sample[c], scale) * inside) >> 8u;
            }
            let free = ONE - acc.w;
            if (!shadow) {
                for (var c = 0u; c < 3u; c++) {
                    acc[c] += mul12(free, s[c]);
                }
            }
            acc.w += mul12(free, s.w);
        }
        if (leaving || ending) {
            break;
        }
        t = step.y;
        k++;
        // A radiance or diffuse cone past its maximum distance: a last sample there.
        if (t >= max_distance && !shadow) {
            t = max_distance;
            ending = true;
        }
    }
    return acc;
}

// A tangent frame (t, b) around the unit normal n, from a fixed helper axis.
struct Frame {
    t: vec3<i32>,
    b: vec3<i32>,
}

fn tangent_frame(n: vec3<i32>) -> Frame {
    var helper = vec3<i32>(0, ONE, 0);
    if (abs(n.x) < ONE * 9 / 10) {
        helper = vec3<i32>(ONE, 0, 0);
    }
    let t = normalize3(cross12(helper, n));
    let b = cross12(n, t);
    return Frame(t, b);
}

// Diffuse cone `k`'s direction about the unit normal n of tangent frame f.
fn diffuse_direction(f: Frame, n: vec3<i32>, k: u32) -> vec3<i32> {
    let d = params.diffuse_dirs[k];
    var dir = vec3<i32>(0);
    for (var c = 0u; c < 3u; c++) {
        dir[c] = mul12(f.t[c], d.x) + mul12(f.b[c], d.y) + mul12(n[c], d.z);
    }
    return normalize3(dir);
}

// Radiance in xyz, occlusion in w. `blended` (always a literal, see Facing.blended): n is
// blended normal `normal`, whose cones read blended levels (shade.wgsl's `blend_levels`).
fn diffuse_cones(origin: vec3<i32>, n: vec3<i32>, blended: bool, normal: u32) -> vec4<i32> {
    let f = tangent_frame(n);
    var radiance = vec3<i32>(0);
    var occlusion = 0;
    for (var k = 0u; k < DIFFUSE_CONES; k++) {
        let w = params.diffuse_weights[k];
        // A slot past the setting's cone count weighs 0: its cone would add exactly nothing.
        if (w == 0) {
            continue;
        }
        let dir = diffuse_direction(f, n, k);
        let blend = normal * DIFFUSE_CONES + k;
        let r = trace_cone(origin, dir, params.diffuse_aperture, DIFFUSE_STEPS, params.cone_max_distance, CONE_DIFFUSE, n, blended, blend);
        for (var c = 0u; c < 3u; c++) {
            radiance[c] += mul12(w, r[c]);
        }
        occlusion += mul12(w, r.w);
    }
    return vec4<i32>(radiance, occlusion);
}
