//! What lies against a surface, nearer than its cones start (`cone_start`, two voxels): level 0
//! half a voxel, one and one and a half voxels out along its normal, each voxel counted where
//! its own surfaces face back toward the surface, composited front to back. A cone starts past
//! them: under a sphere that rests on a floor, a floor point's shadow and diffuse cones started
//! inside the hollow sphere, whose far shell faces away from them (one-sided voxels), and the
//! floor there was lit in a bright ring where the truth has the contact shadow. The shadow
//! cones' transmittance is scaled by what this lets through, and the diffuse cones' light is
//! seen behind it. The surface's own voxels face along its normal and never count, nor do
//! walls that meet it edge on. Each point reads the nearest voxel along the normal's dominant
//! axis and interpolates across the other two, so that the patch's edge is smooth on the
//! surface: nearest voxels on every axis left a staircase, trilinear ones mixed the floor's
//! voxels with the sphere's at the contact into a speckled ring of light.
//! Twin: `gpu/shader/contact.wgsl`.

use conetrace_shared::fixed::{add3, channel16, mul12, ONE};
use conetrace_shared::sides::normal_axis;
use conetrace_shared::types::FrameParams;

use crate::sampler::{lerp8, ConeTracing};

/// Voxel `v` of level 0 as a surface of normal `n` sees it: its premultiplied RGBA where its
/// own surfaces face back against `n` (cos below −1/2), else nothing.
fn facing_voxel<G: ConeTracing>(grid: &G, v: [i32; 3], n: [i32; 3]) -> [i32; 4] {
    let (value, side) = grid.voxel(v);
    // Its mean normal against the surface's, Q9 × Q12.
    let facing: i32 = (0..3).map(|a| normal_axis(side, a) * n[a]).sum();
    match value >> 48 != 0 && facing < -(1 << 20) {
        true => [0, 1, 2, 3].map(|c| channel16(value, c) as i32),
        false => [0; 4],
    }
}

/// Level 0 at `q` (grid `Q12`): the nearest voxel along the dominant axis of `n`, bilinear
/// across the other two, so that the patch's edge is smooth on the surface while the voxels
/// of the surface itself, below `q` along its normal, never mix in.
fn facing_texels<G: ConeTracing>(grid: &G, q: [i32; 3], n: [i32; 3]) -> [i32; 4] {
    let a = n.map(|c| c.abs());
    let axis = if a[0] >= a[1] && a[0] >= a[2] {
        0
    } else if a[1] >= a[2] {
        1
    } else {
        2
    };
    let (u, w) = ((axis + 1) % 3, (axis + 2) % 3);
    // Texel centres across the surface; the voxel holding `q` along the axis.
    let mut base = q.map(|c| (c - ONE / 2) >> 12);
    base[axis] = q[axis] >> 12;
    let fu = ((q[u] - ONE / 2) & (ONE - 1)) >> 4;
    let fw = ((q[w] - ONE / 2) & (ONE - 1)) >> 4;
    let at = |du: i32, dw: i32| {
        let mut v = base;
        v[u] += du;
        v[w] += dw;
        facing_voxel(grid, v, n)
    };
    let near = lerp8(at(0, 0), at(1, 0), fu);
    let far = lerp8(at(0, 1), at(1, 1), fu);
    lerp8(near, far, fw)
}

/// Premultiplied RGBA (`Q12`) of what faces the surface at `pos` (grid `Q12`, unit normal `n`)
/// within `cone_start` of it, composited front to back; zero where nothing does.
pub fn near_surface<G: ConeTracing>(
    grid: &G,
    p: &FrameParams,
    pos: [i32; 3],
    n: [i32; 3],
) -> [i32; 4] {
    let mut near = [0; 4];
    let mut k = ONE / 2;
    while k < p.cone_start && near[3] < ONE {
        let c = facing_texels(grid, add3(pos, n.map(|c| mul12(c, k))), n);
        let keep = ONE - near[3];
        for ch in 0..4 {
            near[ch] += mul12(keep, c[ch]);
        }
        k += ONE / 2;
    }
    near
}
