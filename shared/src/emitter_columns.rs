//! How much of each column of the voxel grid the scene's emitters cover, per direction: the
//! light an emissive voxel fragment sends (`reference/src/inject.rs`, twin `inject.wgsl`).
//!
//! Conservative voxels mark every voxel a triangle touches, so an emitter shining with its
//! whole emission in each of them grew by up to a voxel on every side: a flat panel sent 1.15
//! of its light at 32³ (README, "Where the bias comes from"). Here each emissive triangle
//! counts, in each of the three axis projections it is not edge on to, the 4×4 points at the
//! odd eighths of every column square that it covers (a point on an edge only where the edge
//! is a top or left one, so triangles sharing it count it once), and adds the count to that
//! column's sum for the side its winding faces: six `N²` grids of sixteenths, `u32`, in
//! `[face][v][u]` order for the projection axes `(u, v)` of the face's axis. A fragment of an
//! emissive triangle then shines by its column's sum along its own dominant axis and side,
//! at most whole: the columns an emitter only grazes shine by what of them it covers.
//! Integers from the snapped vertices, computed once on the host for both backends.

use crate::bounds::projection_axes;
use crate::snap::integer_normal;
use crate::types::{flags, FrameParams, KernelMaterial, VoxelTriangle};

/// Sixteen points per column square: a share of 16 is the whole column.
pub const WHOLE: u32 = 16;

/// The face (`+x, −x, +y, −y, +z, −z`) a triangle's winding faces along axis `a`, from its
/// integer normal's component there (`snap::integer_normal`).
pub fn face_of(normal_a: i64, a: usize) -> usize {
    2 * a + usize::from(normal_a <= 0)
}

/// Index of column `(u, v)` of face `face` in a grid of `n` voxels a side.
pub fn column_index(n: u32, face: usize, u: i32, v: i32) -> usize {
    (face * n as usize + v as usize) * n as usize + u as usize
}

/// The six grids of column sums, or nothing for a frame that needs none: no emissive
/// material, or surface voxels (each marks one voxel per column it covers the centre of,
/// which already gives every triangle its area).
pub fn emitter_columns(
    triangles: &[VoxelTriangle],
    materials: &[KernelMaterial],
    p: &FrameParams,
) -> Vec<u32> {
    let emits = |t: &VoxelTriangle| materials[t.material as usize].emission != [0; 3];
    if !p.has(flags::CONSERVATIVE) || !triangles.iter().any(emits) {
        return Vec::new();
    }
    let n = p.resolution;
    let bits = p.coord_bits;
    let mut sums = vec![0u32; 6 * (n * n) as usize];
    for t in triangles.iter().filter(|t| emits(t)) {
        let normal = integer_normal(&t.v);
        for a in 0..3 {
            if normal[a] == 0 {
                continue;
            }
            let (pu, pv) = projection_axes(a as u32);
            // Inward edge normals of the projection, as the voxelizer's.
            let sign = if normal[a] > 0 { 1 } else { -1 };
            let edges: [[i32; 4]; 3] = std::array::from_fn(|j| {
                let (from, to) = (t.v[j], t.v[(j + 1) % 3]);
                [
                    -(to[pv] - from[pv]) * sign,
                    (to[pu] - from[pu]) * sign,
                    from[pu],
                    from[pv],
                ]
            });
            let covers = |x: i32, y: i32| {
                edges.iter().all(|&[eu, ev, ou, ov]| {
                    let e = eu * (x - ou) + ev * (y - ov);
                    e > 0 || (e == 0 && (eu > 0 || (eu == 0 && ev > 0)))
                })
            };
            let range = |axis: usize| {
                let lo = t.v.iter().map(|q| q[axis]).min().unwrap_or(0) >> bits;
                let hi = t.v.iter().map(|q| q[axis]).max().unwrap_or(0) >> bits;
                lo.max(0)..=hi.min(n as i32 - 1)
            };
            let eighth = 1 << (bits - 3);
            let face = face_of(normal[a], a);
            for cv in range(pv) {
                for cu in range(pu) {
                    let mut share = 0;
                    for i in 0..4 {
                        for j in 0..4 {
                            let x = (cu << bits) + (2 * i + 1) * eighth;
                            let y = (cv << bits) + (2 * j + 1) * eighth;
                            share += u32::from(covers(x, y));
                        }
                    }
                    sums[column_index(n, face, cu, cv)] += share;
                }
            }
        }
    }
    sums
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::snap::voxel_triangle;
    use crate::{builtin_scene, prepare, Settings};

    /// A glowing quad's two triangles cover each of its columns once between them, diagonal
    /// included, on the side their winding faces; the columns around it they do not cover.
    #[test]
    fn a_quad_covers_its_columns_once() {
        let settings = Settings {
            resolution: 16,
            ..Settings::default()
        };
        let prep = prepare(&builtin_scene("cornell").unwrap(), &settings).unwrap();
        let p = &prep.params;
        let glow = prep
            .materials
            .iter()
            .position(|m| m.emission != [0; 3])
            .unwrap() as u32;
        let s = 1 << p.coord_bits;
        let z = 2 * s + s / 2;
        // The quad [1, 5]² voxels at depth 2.5, wound to face +z, split along its diagonal.
        let (a, b, c, d) = ([s, s, z], [5 * s, s, z], [5 * s, 5 * s, z], [s, 5 * s, z]);
        let quad = [[a, b, c], [a, c, d]].map(|t| voxel_triangle(t, [0, 0, 4096], glow));
        let sums = emitter_columns(&quad, &prep.materials, p);
        let (plus_z, minus_z) = (face_of(1, 2), face_of(-1, 2));
        for v in 0..7 {
            for u in 0..7 {
                let inside = (1..5).contains(&u) && (1..5).contains(&v);
                let want = if inside { WHOLE } else { 0 };
                assert_eq!(
                    sums[column_index(16, plus_z, u, v)],
                    want,
                    "column ({u}, {v})"
                );
                assert_eq!(sums[column_index(16, minus_z, u, v)], 0);
            }
        }
        // Edge on to x and y: no column of theirs.
        assert!((0..4).all(|face| (0..256).all(|i| sums[face * 256 + i] == 0)));
        // No emitter, no sums.
        let dark = quad.map(|t| VoxelTriangle { material: 0, ..t });
        assert!(emitter_columns(&dark, &prep.materials, p).is_empty());
    }
}
