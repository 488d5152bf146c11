//! Mip levels: each voxel of level `l + 1` is the 2×2×2 box filter of level `l`, per
//! channel (premultiplied colour and alpha alike): `(sum of 8 + 4) >> 3`, rounding halves up.
//!
//! [`build_mips_twin`] transcribes `mips.wgsl`: one parent voxel per invocation, channel by
//! channel. [`build_mips`], the fast path, sums two channels at once in the 32-bit halves of a
//! `u64` (red and blue, green and alpha) and walks rows two voxels at a time: a sum of eight
//! 16-bit values is below 2^19, so no carry crosses into the other half, and a test holds the
//! two byte-equal.

use rayon::prelude::*;

use conetrace_shared::fixed::{channel16, pack_rgba16};

use crate::grid::{four_rows, voxel_index};

/// Twin of `mip_voxel` in `mips.wgsl`: one parent voxel from its eight children, channel by
/// channel.
pub fn mip_voxel_twin(children: [u64; 8]) -> u64 {
    let mut sum = [0u32; 4];
    for v in children {
        for c in 0..4 {
            sum[c] += channel16(v, c as u32);
        }
    }
    pack_rgba16(sum.map(|s| (s + 4) >> 3))
}

/// Twin of `build_mip`, level after level: every parent voxel reads its eight children.
pub fn build_mips_twin(level0: Vec<u64>, resolution: u32) -> Vec<Vec<u64>> {
    let mut levels = vec![level0];
    let mut side = resolution;
    while side > 1 {
        let child = levels.last().unwrap();
        let half = side / 2;
        let parent = (0..half.pow(3))
            .into_par_iter()
            .map(|i| {
                let (x, y, z) = (i % half, (i / half) % half, i / (half * half));
                let children: [u64; 8] = std::array::from_fn(|k| {
                    let (dx, dy, dz) = ((k & 1) as u32, ((k >> 1) & 1) as u32, (k >> 2) as u32);
                    child[voxel_index(side, 2 * x + dx, 2 * y + dy, 2 * z + dz)]
                });
                mip_voxel_twin(children)
            })
            .collect();
        levels.push(parent);
        side = half;
    }
    levels
}

/// The fast path's parent voxel from its eight children (any order), two channels per add.
#[inline(always)]
pub fn mip_voxel(children: [u64; 8]) -> u64 {
    const LANES: u64 = 0x0000_ffff_0000_ffff;
    let mut red_blue = 0u64;
    let mut green_alpha = 0u64;
    for v in children {
        red_blue += v & LANES;
        green_alpha += (v >> 16) & LANES;
    }
    let round = 0x0000_0004_0000_0004;
    (((red_blue + round) >> 3) & LANES) | ((((green_alpha + round) >> 3) & LANES) << 16)
}

/// The fast path: all levels from level 0 (`N³`) down to `1³`. Each parent row is made from
/// the four child rows below it, walked two voxels at a time.
pub fn build_mips(level0: Vec<u64>, resolution: u32) -> Vec<Vec<u64>> {
    let mut levels = vec![level0];
    let mut side = resolution as usize;
    while side > 1 {
        let child = levels.last().unwrap();
        let half = side / 2;
        let mut parent = vec![0u64; half * half * half];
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The fast path equals the twin on random levels, including empty and saturated voxels.
    #[test]
    fn the_fast_path_is_the_twin() {
        let mut x = 0x9e37_79b9u32;
        for side in [2u32, 4, 16] {
            let level0: Vec<u64> = (0..side.pow(3))
                .map(|i| {
                    let lo = crate::grid::noise(&mut x) as u64;
                    let hi = crate::grid::noise(&mut x) as u64;
                    match i % 5 {
                        0 => 0,
                        1 => u64::MAX,
                        _ => lo | (hi << 32),
                    }
                })
                .collect();
            assert_eq!(
                build_mips(level0.clone(), side),
                build_mips_twin(level0, side),
                "{side}³"
            );
        }
    }
}
