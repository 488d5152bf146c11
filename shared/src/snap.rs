//! Snapping to the integer grid: scene positions to `Q12` grid positions and to voxel
//! coordinates, the voxel triangles of a scene triangle (clipped to the coordinate range), and
//! the dilation that keeps `conservative` coverage true of the unsnapped input.

use glam::{DVec3, Vec3};

use crate::bounds::projection_axes;
use crate::clip::{clip_polygon, fan};
use crate::fixed::{to_q12, ONE_Q15};
use crate::scene::Volume;
use crate::types::VoxelTriangle;

/// Voxel coordinate fraction bits for a resolution (see the module documentation).
pub fn voxel_coord_bits(resolution: u32) -> u32 {
    13 - resolution.trailing_zeros()
}

/// Grid position in `Q12`, clamped to `[-N, 2N]` voxels.
pub fn grid_q12(volume: &Volume, p: Vec3) -> [i32; 3] {
    let n = volume.resolution as f64;
    let g = volume
        .to_grid(p)
        .clamp(DVec3::splat(-n), DVec3::splat(2.0 * n));
    g.to_array().map(to_q12)
}

/// How far, in voxel-coordinate units, `conservative` grows every voxel's box before testing
/// it against a snapped triangle. Snapping rounds each coordinate to the nearest unit, so every
/// point of the input triangle lies within 1/2 unit per axis of the snapped triangle (a convex
/// combination of the vertices' errors); a whole unit also covers the `f64` error of
/// `Volume::to_grid`. A voxel that the input triangle touches therefore always passes, and a
/// marked voxel is at most 1.5 units (3/32 voxel at 512³) from the input triangle.
pub const SNAP_DILATION: i32 = 1;

/// Voxel coordinates of a grid point (`coord_bits` fraction bits).
fn snap_voxel(g: DVec3, coord_bits: u32) -> [i32; 3] {
    let scale = (1u32 << coord_bits) as f64;
    g.to_array().map(|c| (c * scale).round() as i32)
}

/// Integer normal `(v1 - v0) × (v2 - v0)` of snapped voxel coordinates (exact in `i64`; the
/// kernels compute the same in `i32`, which the coordinate range guarantees is enough).
pub fn integer_normal(v: &[[i32; 3]; 3]) -> [i64; 3] {
    let e1 = [0, 1, 2].map(|i| (v[1][i] - v[0][i]) as i64);
    let e2 = [0, 1, 2].map(|i| (v[2][i] - v[0][i]) as i64);
    [
        e1[1] * e2[2] - e1[2] * e2[1],
        e1[2] * e2[0] - e1[0] * e2[2],
        e1[0] * e2[1] - e1[1] * e2[0],
    ]
}

/// Builds the voxel triangle(s) of one scene triangle; returns whether it had to be clipped.
pub fn push_voxel_triangles(
    out: &mut Vec<VoxelTriangle>,
    volume: &Volume,
    p: [Vec3; 3],
    normal: Vec3,
    material: u32,
) -> bool {
    let n = volume.resolution as f64;
    let (lo, hi) = (-0.5 * n, 1.5 * n);
    let mut poly: Vec<DVec3> = p.iter().map(|&q| volume.to_grid(q)).collect();
    let inside = poly
        .iter()
        .all(|g| g.min_element() >= lo && g.max_element() <= hi);
    if !inside {
        for axis in 0..3 {
            let lerp = |a: &DVec3, b: &DVec3, t: f64| *a + (*b - *a) * t;
            poly = clip_polygon(&poly, |g| g[axis] - lo, lerp);
            poly = clip_polygon(&poly, |g| hi - g[axis], lerp);
        }
    }
    let coord_bits = voxel_coord_bits(volume.resolution);
    let normal = to_q12_unit(normal);
    for [a, b, c] in fan(&poly) {
        let v = [poly[a], poly[b], poly[c]].map(|g| snap_voxel(g, coord_bits));
        out.push(voxel_triangle(v, normal, material));
    }
    !inside
}

/// Dominant axis and depth slopes of snapped vertices.
pub fn voxel_triangle(v: [[i32; 3]; 3], normal: [i32; 3], material: u32) -> VoxelTriangle {
    let nn = integer_normal(&v);
    let abs = nn.map(i64::abs);
    let axis = if abs[0] >= abs[1] && abs[0] >= abs[2] {
        0
    } else if abs[1] >= abs[2] {
        1
    } else {
        2
    };
    let (u, w) = (projection_axes(axis), axis as usize);
    let slope = |c: usize| {
        if nn[w] == 0 {
            0
        } else {
            (-(nn[c] as f64) / nn[w] as f64 * ONE_Q15 as f64).round() as i32
        }
    };
    VoxelTriangle {
        v,
        normal,
        axis,
        depth_slope: [slope(u.0), slope(u.1)],
        material,
    }
}

/// A unit vector in `Q12` (`+y` for a zero vector).
pub fn to_q12_unit(v: Vec3) -> [i32; 3] {
    v.normalize_or(Vec3::Y).as_dvec3().to_array().map(to_q12)
}
