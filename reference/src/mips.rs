//! Mip levels: each voxel of level `l + 1` is the 2×2×2 box filter of level `l`, per
//! channel (premultiplied colour and alpha alike): `(sum of 8 + 4) >> 3`, rounding halves up.
//!
//! The CPU sums two channels at once in the 16-bit halves of a `u32` (red and blue, green and
//! alpha): a sum of eight 8-bit values is at most 2040, so no carry crosses into the other
//! half, and the result is the WGSL twin's channel-by-channel value bit for bit.

use rayon::prelude::*;

use crate::grid::four_rows;

/// One parent voxel from its eight children (any order).
#[inline(always)]
pub fn mip_voxel(children: [u32; 8]) -> u32 {
    const LANES: u32 = 0x00ff_00ff;
    let mut red_blue = 0u32;
    let mut green_alpha = 0u32;
    for v in children {
        red_blue += v & LANES;
        green_alpha += (v >> 8) & LANES;
    }
    let round = 0x0004_0004;
    (((red_blue + round) >> 3) & LANES) | ((((green_alpha + round) >> 3) & LANES) << 8)
}

/// All levels from level 0 (`N³`) down to `1³`. Each parent row is made from the four child
/// rows below it, walked two voxels at a time.
pub fn build_mips(level0: Vec<u32>, resolution: u32) -> Vec<Vec<u32>> {
    let mut levels = vec![level0];
    let mut side = resolution as usize;
    while side > 1 {
        let child = levels.last().unwrap();
        let half = side / 2;
        let mut parent = vec![0u32; half * half * half];
        parent
            .par_chunks_mut(half * half)
            .enumerate()
            .for_each(|(z, slab)| {
                for (y, out) in slab.chunks_exact_mut(half).enumerate() {
                    let [r0, r1, r2, r3] =
                        four_rows(child, side, 2 * y, 2 * z).map(|r| r.chunks_exact(2));
                    let pairs = r0.zip(r1).zip(r2.zip(r3));
                    for (v, ((a, b), (c, d))) in out.iter_mut().zip(pairs) {
                        *v = mip_voxel([a[0], a[1], b[0], b[1], c[0], c[1], d[0], d[1]]);
                    }
                }
            });
        levels.push(parent);
        side = half;
    }
    levels
}
