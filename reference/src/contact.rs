//! What lies against a surface, nearer than its cones start (`cone_start`, two voxels): the
//! level-0 voxels half a voxel, one and one and a half voxels out along its normal whose own
//! surfaces face back toward it, composited front to back (nearest voxels: trilinear ones,
//! tried, mix the floor's and the sphere's voxels at the contact into a speckled ring of
//! light). A cone starts past them: under a
//! sphere that rests on a floor, a floor point's shadow and diffuse cones started inside the
//! hollow sphere, whose far shell faces away from them (one-sided voxels), and the floor
//! there was lit in a bright ring where the truth has the contact shadow. The shadow cones'
//! transmittance is scaled by what this lets through, and the diffuse cones' light is seen
//! behind it. The surface's own voxels face along its normal and never count, nor do walls
//! that meet it edge on.
//! Twin: `gpu/shader/contact.wgsl`.

use conetrace_shared::fixed::{add3, channel16, mul12, ONE};
use conetrace_shared::sides::normal_axis;
use conetrace_shared::types::FrameParams;

use crate::sampler::ConeTracing;

/// Premultiplied RGBA (`Q12`) of what faces the surface at `pos` (grid `Q12`, unit normal `n`)
/// within `cone_start` of it, composited front to back; zero where nothing does.
pub fn near_surface<G: ConeTracing>(
    grid: &G,
    p: &FrameParams,
    pos: [i32; 3],
    n: [i32; 3],
) -> [i32; 4] {
    let mut near = [0; 4];
    let mut last = [-1; 3];
    let mut k = ONE / 2;
    while k < p.cone_start && near[3] < ONE {
        let v = add3(pos, n.map(|c| mul12(c, k))).map(|c| c >> 12);
        // Each voxel once, though two points fall in it.
        if v != last {
            last = v;
            let (value, side) = grid.voxel(v);
            // Its mean normal against the surface's, Q9 × Q12: facing back below cos −1/2.
            let facing: i32 = (0..3).map(|a| normal_axis(side, a) * n[a]).sum();
            if value >> 48 != 0 && facing < -(1 << 20) {
                let keep = ONE - near[3];
                for c in 0..4 {
                    near[c] += mul12(keep, channel16(value, c as u32) as i32);
                }
            }
        }
        k += ONE / 2;
    }
    near
}
