//! Bounding boxes of snapped triangles: the voxels a voxel triangle's columns span, and the
//! pixels a raster triangle's rows span. Voxelization and rasterization start from them, and
//! the GPU counts each triangle's jobs (one per row) with them. Twin: `bounds.wgsl`.

use crate::samples::sample_span;
use crate::snap::SNAP_DILATION;
use crate::types::{flags, FrameParams, RasterTriangle, VoxelTriangle, SUBPIXEL_BITS};

/// The projection axes `(u, v)` of dominant axis `w`, in cyclic order.
pub fn projection_axes(w: u32) -> (usize, usize) {
    match w {
        0 => (1, 2),
        1 => (2, 0),
        _ => (0, 1),
    }
}

/// How much voxelization grows each voxel's box: [`SNAP_DILATION`] in `conservative` mode,
/// nothing in `surface` mode.
pub fn box_growth(p: &FrameParams) -> i32 {
    if p.has(flags::CONSERVATIVE) {
        SNAP_DILATION
    } else {
        0
    }
}

/// First and last voxel index whose closed interval `[i·S, (i+1)·S]` meets `[min, max]`
/// (`S = 2^bits`).
pub fn closed_range(min: i32, max: i32, bits: u32) -> (i32, i32) {
    (-((-min) >> bits) - 1, max >> bits)
}

/// Closed bounding box `(lo, hi)` of a triangle in voxel indices, grown by [`box_growth`] and
/// clamped to the grid; empty along an axis when `lo > hi` there.
pub fn voxel_bounds(tri: &VoxelTriangle, p: &FrameParams) -> ([i32; 3], [i32; 3]) {
    let v = tri.v;
    let last = p.resolution as i32 - 1;
    let grow = box_growth(p);
    let mut lo = [0; 3];
    let mut hi = [0; 3];
    for i in 0..3 {
        let min = v[0][i].min(v[1][i]).min(v[2][i]);
        let max = v[0][i].max(v[1][i]).max(v[2][i]);
        let (a, b) = closed_range(min - grow, max + grow, p.coord_bits);
        lo[i] = a.max(0);
        hi[i] = b.min(last);
    }
    (lo, hi)
}

/// Half the depth range a triangle's plane spans over one voxel column (`fragments.rs`'
/// `column_candidates`), widened for rounding and the grown box, from its `Q15` depth slopes.
pub fn column_spread(depth_slope: [i32; 2], bits: u32, grow: i32) -> i32 {
    // Half the column's width times the summed slopes (Q15, so >> 15, halved: >> 16), plus 4
    // units for rounding: each Q15 slope is off by at most 2^-16 over distances below 2^14
    // (under 1/2 unit for both), and the two shifts floor (1 unit each).
    (((depth_slope[0].abs() + depth_slope[1].abs()) << bits) >> 16) + 4 + 3 * grow
}

/// At most how many fragments voxelization marks for a triangle: one per column of its
/// bounding box's dominant-axis projection in `surface` mode; in `conservative` mode, per
/// column at most the candidates of `column_candidates` (all of the box's depth when the
/// triangle has no extent across its dominant axis). The GPU sizes its fragment list with it.
pub fn fragment_bound(tri: &VoxelTriangle, p: &FrameParams) -> u64 {
    let (lo, hi) = voxel_bounds(tri, p);
    if (0..3).any(|i| hi[i] < lo[i]) {
        return 0;
    }
    let w = tri.axis as usize;
    let (u, t) = projection_axes(tri.axis);
    let columns = (hi[u] - lo[u] + 1) as u64 * (hi[t] - lo[t] + 1) as u64;
    if !p.has(flags::CONSERVATIVE) {
        return columns;
    }
    let depth = (hi[w] - lo[w] + 1) as u64;
    // The normal's dominant component, as `triangle_setup` computes it.
    let v = tri.v;
    let e = |k: usize, i: usize| v[k][i] - v[0][i];
    let normal_w = e(1, u) * e(2, t) - e(1, t) * e(2, u);
    if normal_w == 0 {
        return columns * depth;
    }
    // The candidates `closed_range` gives for a range of twice the spread.
    let spread = column_spread(tri.depth_slope, p.coord_bits, box_growth(p));
    let candidates = ((2 * spread) >> p.coord_bits) as u64 + 2;
    columns * depth.min(candidates)
}

/// Pixel range `[lo, hi]` of the pixels with a sample point in `[min, max]` (subpixel units),
/// within `0..side`; the sample points of a pixel lie `span` (see [`sample_span`]) from its corner.
pub fn pixel_range(min: i32, max: i32, side: u32, span: (i32, i32)) -> (i32, i32) {
    let lo = (min - span.1 + (1 << SUBPIXEL_BITS) - 1) >> SUBPIXEL_BITS;
    let hi = (max - span.0) >> SUBPIXEL_BITS;
    (lo.max(0), hi.min(side as i32 - 1))
}

/// Pixel bounding box `(x0, x1, y0, y1)` of a triangle, inclusive.
pub fn pixel_bounds(t: &RasterTriangle, p: &FrameParams) -> (i32, i32, i32, i32) {
    let xs = [t.xy[0][0], t.xy[1][0], t.xy[2][0]];
    let ys = [t.xy[0][1], t.xy[1][1], t.xy[2][1]];
    let span = sample_span(p.samples_per_pixel);
    let (x0, x1) = pixel_range(
        xs[0].min(xs[1]).min(xs[2]),
        xs[0].max(xs[1]).max(xs[2]),
        p.width,
        span,
    );
    let (y0, y1) = pixel_range(
        ys[0].min(ys[1]).min(ys[2]),
        ys[0].max(ys[1]).max(ys[2]),
        p.height,
        span,
    );
    (x0, x1, y0, y1)
}
