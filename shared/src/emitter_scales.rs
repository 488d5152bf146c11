//! How brightly an emitter's voxels shine: per emissive material and face, the area its
//! triangles cover in that axis projection over the area its voxels cover there. The light an
//! emissive voxel fragment sends is its emission times the scale of its material and of the
//! face its triangle's winding shows along its dominant axis (`reference/src/inject.rs`, twin
//! `inject.wgsl`).
//!
//! Conservative voxels mark every voxel a triangle touches, so an emitter that shone with its
//! whole emission in each of them grew by up to a voxel on every side: a flat panel sent 1.15
//! of its light at 32³, a glowing ball 2.6 voxels in radius 1.6 times (README, "Where the bias
//! comes from"). For each face (`+x, −x, +y, −y, +z, −z`), the triangles of a material whose
//! winding shows that face count, in its axis projection, the 4×4 points at the odd eighths of
//! every column square that they cover (a point on an edge only where the edge is a top or
//! left one, so triangles sharing it count it once; at most 16 per column, which a column of
//! overlapping triangles would exceed): the emitter's true projected area. And they mark each
//! column whose square, grown as the voxelizer grows a voxel's box, their projection touches:
//! the columns where some voxel of theirs lies, the area its voxels cover. The scale is the
//! first over the second (`Q12`, at most 1.0): a ball's voxels shine by the ratio of its disc
//! to their wider one, a panel's by its area over its columns'. Integers from the snapped
//! vertices, the ratio in `f64`, computed once on the host for both backends; none in a frame
//! without emitters or with surface voxels (each marks one voxel per column it covers the
//! centre of, which already gives every triangle its area).

use crate::bounds::projection_axes;
use crate::fixed::ONE;
use crate::frame::FACES;
use crate::snap::{integer_normal, SNAP_DILATION};
use crate::types::{flags, FrameParams, KernelMaterial, VoxelTriangle};

/// Sixteen points per column square: 16 is the whole column.
const WHOLE: u32 = 16;

/// A column some triangle's projection touches (the bit above any count of points).
const TOUCHED: u32 = 1 << 31;

/// The face (`+x, −x, +y, −y, +z, −z`) a triangle's winding faces along axis `a`, from its
/// integer normal's component there (`snap::integer_normal`).
pub fn face_of(normal_a: i64, a: usize) -> usize {
    2 * a + usize::from(normal_a <= 0)
}

/// The scales (`Q12`), `FACES` per material in material order, or nothing for a frame that
/// needs none.
pub fn emitter_scales(
    triangles: &[VoxelTriangle],
    materials: &[KernelMaterial],
    p: &FrameParams,
) -> Vec<u32> {
    // Each emissive material's triangles with their integer normals, in one pass.
    let mut emitters = vec![Vec::new(); materials.len()];
    for t in triangles {
        if materials[t.material as usize].emits() {
            emitters[t.material as usize].push((t, integer_normal(&t.v)));
        }
    }
    if !p.has(flags::CONSERVATIVE) || emitters.iter().all(Vec::is_empty) {
        return Vec::new();
    }
    let n = p.resolution as usize;
    let mut scales = vec![ONE as u32; FACES * materials.len()];
    let mut columns = vec![0u32; n * n];
    for (m, mine) in emitters.iter().enumerate().filter(|(_, e)| !e.is_empty()) {
        for face in 0..FACES {
            columns.fill(0);
            for (t, normal) in mine {
                project(t, normal, face, p, &mut columns);
            }
            let covered: u64 = columns.iter().map(|&c| (c & !TOUCHED) as u64).sum();
            let touched = columns.iter().filter(|&&c| c & TOUCHED != 0).count() as u64;
            if touched > 0 {
                let scale = covered as f64 / (WHOLE as u64 * touched) as f64;
                scales[FACES * m + face] = (scale.min(1.0) * ONE as f64).round() as u32;
            }
        }
    }
    scales
}

/// Adds triangle `t`'s projection along `face`'s axis to `columns` (`[v][u]` for the
/// projection axes `(u, v)`), where its winding (`normal`, its integer normal) shows that
/// face: the points it covers, at most `WHOLE` per column, and `TOUCHED` where it touches
/// the grown column square.
fn project(
    t: &VoxelTriangle,
    normal: &[i64; 3],
    face: usize,
    p: &FrameParams,
    columns: &mut [u32],
) {
    let a = face / 2;
    if normal[a] == 0 || face_of(normal[a], a) != face {
        return;
    }
    let n = p.resolution as i32;
    let bits = p.coord_bits;
    let (pu, pv) = projection_axes(a as u32);
    // Inward edge normals of the projection, as the voxelizer's.
    let sign = if normal[a] > 0 { 1 } else { -1 };
    let edges: [[i64; 4]; 3] = std::array::from_fn(|j| {
        let (from, to) = (t.v[j], t.v[(j + 1) % 3]);
        [
            -(to[pv] - from[pv]) as i64 * sign,
            (to[pu] - from[pu]) as i64 * sign,
            from[pu] as i64,
            from[pv] as i64,
        ]
    });
    let edge = |[eu, ev, ou, ov]: [i64; 4], x: i64, y: i64| eu * (x - ou) + ev * (y - ov);
    let covers = |x: i64, y: i64| {
        edges.iter().all(|&e| {
            let d = edge(e, x, y);
            d > 0 || (d == 0 && (e[0] > 0 || (e[0] == 0 && e[1] > 0)))
        })
    };
    // The square `[lo, hi]²` meets the triangle where, for every edge, its corner farthest
    // inside is not outside (the boxes overlap by the loop's range).
    let touches = |lo: [i64; 2], hi: [i64; 2]| {
        edges.iter().all(|&e| {
            let x = if e[0] >= 0 { hi[0] } else { lo[0] };
            let y = if e[1] >= 0 { hi[1] } else { lo[1] };
            edge(e, x, y) >= 0
        })
    };
    let g = SNAP_DILATION;
    let range = |axis: usize| {
        let lo = (t.v.iter().map(|q| q[axis]).min().unwrap_or(0) - g) >> bits;
        let hi = (t.v.iter().map(|q| q[axis]).max().unwrap_or(0) + g) >> bits;
        lo.max(0)..=hi.min(n - 1)
    };
    let s = 1i64 << bits;
    let eighth = s / 8;
    for cv in range(pv) {
        for cu in range(pu) {
            let (x0, y0) = (cu as i64 * s, cv as i64 * s);
            let column = &mut columns[(cv * n + cu) as usize];
            if touches(
                [x0 - g as i64, y0 - g as i64],
                [x0 + s + g as i64, y0 + s + g as i64],
            ) {
                *column |= TOUCHED;
            }
            let mut points = 0;
            for i in 0..4 {
                for j in 0..4 {
                    points +=
                        u32::from(covers(x0 + (2 * i + 1) * eighth, y0 + (2 * j + 1) * eighth));
                }
            }
            let count = ((*column & !TOUCHED) + points).min(WHOLE);
            *column = (*column & TOUCHED) | count;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::snap::voxel_triangle;
    use crate::{builtin_scene, prepare, Settings};

    /// A glowing quad over the columns `[1, 5]²` covers 16 of them, and its conservative
    /// voxels, whose boxes grow past its edges on the column boundaries, 36: it shines by
    /// 16/36 on the side its winding faces, and by the whole on the others (no triangle of it
    /// faces them). Without an emitter, no scales.
    #[test]
    fn a_quad_shines_by_its_area_over_its_columns() {
        let settings = Settings {
            resolution: 16,
            ..Settings::default()
        };
        let prep = prepare(&builtin_scene("cornell").unwrap(), &settings).unwrap();
        let p = &prep.params;
        let glow = prep
            .materials
            .iter()
            .position(KernelMaterial::emits)
            .unwrap();
        let s = 1 << p.coord_bits;
        let z = 2 * s + s / 2;
        // The quad [1, 5]² voxels at depth 2.5, wound to face +z, split along its diagonal.
        let (a, b, c, d) = ([s, s, z], [5 * s, s, z], [5 * s, 5 * s, z], [s, 5 * s, z]);
        let quad = [[a, b, c], [a, c, d]].map(|t| voxel_triangle(t, [0, 0, 4096], glow as u32));
        let scales = emitter_scales(&quad, &prep.materials, p);
        assert_eq!(scales.len(), FACES * prep.materials.len());
        let plus_z = face_of(1, 2);
        for face in 0..FACES {
            let want = match face == plus_z {
                true => (16.0 / 36.0 * ONE as f64).round() as u32,
                false => ONE as u32,
            };
            assert_eq!(scales[FACES * glow + face], want, "face {face}");
        }
        // Every other material keeps its emission as it is.
        assert!(scales
            .iter()
            .enumerate()
            .all(|(i, &v)| i / FACES == glow || v == ONE as u32));
        let dark = quad.map(|t| VoxelTriangle { material: 0, ..t });
        assert!(emitter_scales(&dark, &prep.materials, p).is_empty());
    }
}
