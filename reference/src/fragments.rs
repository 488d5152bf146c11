//! Fragments: which voxels each triangle covers, in integer arithmetic on the snapped voxel
//! coordinates of `shared/src/snap.rs`; the voxelize and inject stages both walk them. The work is split into columns of the triangle's dominant-axis
//! projection; each column tests a few candidate voxels along the dominant axis.
//!
//! * `conservative`: voxel `(x, y, z)` is marked when the snapped triangle touches its
//!   **closed** box grown by `g = SNAP_DILATION` units, `[x·S − g, (x+1)·S + g] × …`
//!   (`S = 2^coord_bits`), so a triangle that only touches a face, edge or corner marks the
//!   voxels on both sides, and every voxel that the *input* (unsnapped) triangle touches is
//!   marked despite the snapping (see `SNAP_DILATION`). The test is exact: the bounding
//!   boxes overlap, the triangle's plane meets the box (two critical corners), and in each of the three axis
//!   projections the projected box meets the projected triangle (edge functions at the corner
//!   farthest inside; Schwarz & Seidel 2010). Together these are the 13 separating axes.
//! * `surface`: a column is used when its centre lies in the projected triangle (closed
//!   edges), and it gets the single voxel `k` with `f(k·S) <= 0 < f((k+1)·S)`, where `f` is the
//!   plane function along the column, oriented to increase. That voxel contains a point of the
//!   triangle, so every surface voxel is also a conservative voxel, and its centre lies within
//!   `√3/2` voxel of the triangle. Triangles that snap to zero area mark nothing in this mode.

use conetrace_shared::bounds::projection_axes;
use conetrace_shared::bounds::{box_growth, closed_range, column_spread, voxel_bounds};
use conetrace_shared::fixed::{wide_add, wide_mul, wide_sign, Wide};
use conetrace_shared::frame::voxel_index;
use conetrace_shared::types::{flags, FrameParams, VoxelTriangle};

/// Per-triangle values derived once and used by every column.
#[derive(Clone, Copy, Debug)]
pub struct TriangleSetup {
    pub v: [[i32; 3]; 3],
    /// Exact integer normal `(v1 - v0) × (v2 - v0)`.
    pub n: [i32; 3],
    /// Dominant axis and its projection axes.
    pub w: usize,
    pub u: usize,
    pub t: usize,
    /// Inward 2D edge normals, `edge_n[projection][edge] = (along first axis, along second)`.
    pub edge_n: [[[i32; 2]; 3]; 3],
    /// Closed bounding box in voxel indices, clamped to the grid; empty when `lo > hi`.
    pub lo: [i32; 3],
    pub hi: [i32; 3],
    pub depth_slope: [i32; 2],
    /// Units by which each voxel's box grows before the overlap test (`box_growth`).
    pub grow: i32,
}

pub fn triangle_setup(tri: &VoxelTriangle, p: &FrameParams) -> TriangleSetup {
    let v = tri.v;
    let e1 = [v[1][0] - v[0][0], v[1][1] - v[0][1], v[1][2] - v[0][2]];
    let e2 = [v[2][0] - v[0][0], v[2][1] - v[0][1], v[2][2] - v[0][2]];
    let n = [
        e1[1] * e2[2] - e1[2] * e2[1],
        e1[2] * e2[0] - e1[0] * e2[2],
        e1[0] * e2[1] - e1[1] * e2[0],
    ];
    let mut edge_n = [[[0; 2]; 3]; 3];
    for (a, proj) in edge_n.iter_mut().enumerate() {
        let (pu, pv) = projection_axes(a as u32);
        let sign = if n[a] >= 0 { 1 } else { -1 };
        for (j, en) in proj.iter_mut().enumerate() {
            let q = v[(j + 1) % 3];
            let du = q[pu] - v[j][pu];
            let dv = q[pv] - v[j][pv];
            *en = [-dv * sign, du * sign];
        }
    }
    let (lo, hi) = voxel_bounds(tri, p);
    let w = tri.axis as usize;
    let (u, t) = projection_axes(tri.axis);
    TriangleSetup {
        v,
        n,
        w,
        u,
        t,
        edge_n,
        lo,
        hi,
        depth_slope: tri.depth_slope,
        grow: box_growth(p),
    }
}

/// `n · (c - v0)` exactly, for a point `c` in voxel coordinates.
fn plane_at(s: &TriangleSetup, c: [i32; 3]) -> Wide {
    let mut d = wide_mul(s.n[0], c[0] - s.v[0][0]);
    d = wide_add(d, wide_mul(s.n[1], c[1] - s.v[0][1]));
    wide_add(d, wide_mul(s.n[2], c[2] - s.v[0][2]))
}

/// Whether the projected triangle meets the projected closed square with lowest corner
/// `(bu, bv)` and side `size` in projection `a` (a point when `size` is 0).
fn projection_overlaps(s: &TriangleSetup, a: usize, bu: i32, bv: i32, size: i32) -> bool {
    let (pu, pv) = projection_axes(a as u32);
    for j in 0..3 {
        let en = s.edge_n[a][j];
        let cu = bu + if en[0] > 0 { size } else { 0 };
        let cv = bv + if en[1] > 0 { size } else { 0 };
        let e = en[0] * (cu - s.v[j][pu]) + en[1] * (cv - s.v[j][pv]);
        if e < 0 {
            return false;
        }
    }
    true
}

/// The exact closed triangle/box overlap test of the conservative mode, on the voxel's box
/// grown by `s.grow` on every side (the bounding boxes are known to overlap).
pub fn voxel_overlaps(s: &TriangleSetup, voxel: [i32; 3], bits: u32) -> bool {
    let size = (1 << bits) + 2 * s.grow;
    let b = [
        (voxel[0] << bits) - s.grow,
        (voxel[1] << bits) - s.grow,
        (voxel[2] << bits) - s.grow,
    ];
    let mut c_lo = b;
    let mut c_hi = b;
    for i in 0..3 {
        if s.n[i] > 0 {
            c_hi[i] += size;
        } else {
            c_lo[i] += size;
        }
    }
    if wide_sign(plane_at(s, c_lo)) > 0 || wide_sign(plane_at(s, c_hi)) < 0 {
        return false;
    }
    for a in 0..3 {
        let (pu, pv) = projection_axes(a as u32);
        if !projection_overlaps(s, a, b[pu], b[pv], size) {
            return false;
        }
    }
    true
}

/// Candidate voxel range `[k_lo, k_hi]` along the dominant axis for column `(iu, it)`: the
/// plane's depth range over the column's square (from the host's depth slopes, which bound it
/// because `|slope| <= 1`), widened by a margin for their rounding and by `3·grow` for the
/// grown box (`grow` along the column, at most `grow` per unit slope across it), within the
/// bounding box.
fn column_candidates(s: &TriangleSetup, iu: i32, it: i32, bits: u32) -> (i32, i32) {
    if s.n[s.w] == 0 {
        return (s.lo[s.w], s.hi[s.w]);
    }
    let half = 1 << (bits - 1);
    let cu = (iu << bits) + half;
    let ct = (it << bits) + half;
    let du = cu - s.v[0][s.u];
    let dt = ct - s.v[0][s.t];
    let depth = s.v[0][s.w] + ((s.depth_slope[0] * du + s.depth_slope[1] * dt) >> 15);
    let spread = column_spread(s.depth_slope, bits, s.grow);
    let (a, b) = closed_range(depth - spread, depth + spread, bits);
    (a.max(s.lo[s.w]), b.min(s.hi[s.w]))
}

/// Calls `emit(x, y, z)` for every voxel of column `(iu, it)` that the triangle marks.
pub fn voxelize_column(
    s: &TriangleSetup,
    p: &FrameParams,
    iu: i32,
    it: i32,
    mut emit: impl FnMut([i32; 3]),
) {
    let bits = p.coord_bits;
    let (k_lo, k_hi) = column_candidates(s, iu, it, bits);
    let conservative = p.has(flags::CONSERVATIVE);
    if !conservative {
        let half = 1 << (bits - 1);
        let (cu, ct) = ((iu << bits) + half, (it << bits) + half);
        if s.n[s.w] == 0 || !projection_overlaps(s, s.w, cu, ct, 0) {
            return;
        }
        let sign = if s.n[s.w] > 0 { 1 } else { -1 };
        let mut c = [0; 3];
        c[s.u] = cu;
        c[s.t] = ct;
        for k in k_lo..=k_hi {
            c[s.w] = k << bits;
            let below = wide_sign(plane_at(s, c)) * sign;
            c[s.w] = (k + 1) << bits;
            let above = wide_sign(plane_at(s, c)) * sign;
            if below <= 0 && above > 0 {
                let mut voxel = [0; 3];
                voxel[s.u] = iu;
                voxel[s.t] = it;
                voxel[s.w] = k;
                emit(voxel);
                return;
            }
        }
        return;
    }
    for k in k_lo..=k_hi {
        let mut voxel = [0; 3];
        voxel[s.u] = iu;
        voxel[s.t] = it;
        voxel[s.w] = k;
        if voxel_overlaps(s, voxel, bits) {
            emit(voxel);
        }
    }
}

/// Calls `emit` for every voxel the triangle marks (all its columns, serially). The rayon
/// passes split columns across threads instead; this is for tests and tools.
pub fn voxelize_triangle(tri: &VoxelTriangle, p: &FrameParams, mut emit: impl FnMut([i32; 3])) {
    let s = triangle_setup(tri, p);
    for iu in s.lo[s.u]..=s.hi[s.u] {
        for it in s.lo[s.t]..=s.hi[s.t] {
            voxelize_column(&s, p, iu, it, &mut emit);
        }
    }
}

/// Runs `emit(triangle, voxel)` for every fragment of every triangle, in parallel over
/// triangles and over the rows of each triangle's columns. `emit` must be order-independent
/// (integer atomic adds), which makes the result the same for any thread count.
pub fn for_each_fragment(
    triangles: &[VoxelTriangle],
    p: &FrameParams,
    emit: impl Fn(&VoxelTriangle, [i32; 3]) + Sync,
) {
    use rayon::prelude::*;
    triangles.par_iter().for_each(|tri| {
        let s = triangle_setup(tri, p);
        (s.lo[s.u]..=s.hi[s.u]).into_par_iter().for_each(|iu| {
            for it in s.lo[s.t]..=s.hi[s.t] {
                voxelize_column(&s, p, iu, it, |voxel| emit(tri, voxel));
            }
        });
    });
}

/// Index of the voxel a fragment lies in.
pub fn voxel_of(p: &FrameParams, v: [i32; 3]) -> usize {
    voxel_index(p.resolution, v[0] as u32, v[1] as u32, v[2] as u32)
}

/// `(sum + count/2) / count`, or 0 for an empty voxel: the mean of a voxel's fragments,
/// rounding halves up.
pub fn resolve_mean(sum: u32, count: u32) -> u32 {
    if count == 0 {
        0
    } else {
        (sum + count / 2) / count
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use conetrace_shared::prepare::prepare;
    use conetrace_shared::snap::voxel_triangle;
    use conetrace_shared::{builtin_scene, Settings, VoxelizeMode};
    use std::collections::BTreeSet;

    /// Frame parameters of the Cornell scene at `resolution` in `mode`.
    pub(crate) fn params(resolution: u32, mode: VoxelizeMode) -> FrameParams {
        let settings = Settings {
            resolution,
            voxelize: mode,
            ..Settings::default()
        };
        prepare(&builtin_scene("cornell").unwrap(), &settings)
            .unwrap()
            .params
    }

    fn voxels_of(v: [[i32; 3]; 3], p: &FrameParams) -> BTreeSet<[i32; 3]> {
        let mut out = BTreeSet::new();
        voxelize_triangle(&voxel_triangle(v, [0, 0, 4096], 0), p, |x| {
            out.insert(x);
        });
        out
    }

    #[test]
    fn triangle_inside_one_layer_marks_that_layer() {
        let p = params(16, VoxelizeMode::Conservative);
        let s = 1 << p.coord_bits;
        let z = 2 * s + s / 2;
        let tri = [[s, s, z], [6 * s, s, z], [s, 6 * s, z]];
        let conservative = voxels_of(tri, &p);
        assert!(conservative.iter().all(|v| v[2] == 2));
        // The closed convention: the legs lie on voxel faces x = 1 and y = 1, so voxels 0 and 1
        // both touch them.
        assert!(conservative.contains(&[0, 0, 2]) && conservative.contains(&[5, 0, 2]));
        let surface = voxels_of(tri, &params(16, VoxelizeMode::Surface));
        assert!(surface.is_subset(&conservative));
        assert!(surface.contains(&[1, 1, 2]) && !surface.contains(&[0, 0, 2]));
    }

    #[test]
    fn triangle_on_a_voxel_face_marks_both_sides_when_conservative() {
        let p = params(16, VoxelizeMode::Conservative);
        let s = 1 << p.coord_bits;
        let tri = [
            [s + 1, s + 1, 3 * s],
            [4 * s - 1, s + 1, 3 * s],
            [s + 1, 4 * s - 1, 3 * s],
        ];
        let layers: BTreeSet<i32> = voxels_of(tri, &p).iter().map(|v| v[2]).collect();
        assert_eq!(layers, BTreeSet::from([2, 3]));
        let surface: BTreeSet<i32> = voxels_of(tri, &params(16, VoxelizeMode::Surface))
            .iter()
            .map(|v| v[2])
            .collect();
        assert_eq!(surface, BTreeSet::from([3]));
    }

    #[test]
    fn triangles_partly_outside_stay_in_the_grid() {
        let p = params(16, VoxelizeMode::Conservative);
        let s = 1 << p.coord_bits;
        let tri = [
            [-7 * s, 2 * s, 3 * s],
            [20 * s, 5 * s, 4 * s],
            [3 * s, 22 * s, -5 * s],
        ];
        let voxels = voxels_of(tri, &p);
        assert!(!voxels.is_empty());
        assert!(voxels
            .iter()
            .all(|v| v.iter().all(|&c| (0..16).contains(&c))));
    }
}
