//! Mip levels: each voxel of level `l + 1` is the 2×2×2 box filter of level `l`, per
//! channel (premultiplied colour and alpha alike): `(sum of 8 + 4) >> 3`, rounding halves up.

use rayon::prelude::*;

use conetrace_shared::fixed::{channel8, pack_rgba8};

use crate::grid::voxel_index;

/// The parent voxel `(x, y, z)` of a child level of `child_side³` voxels.
pub fn mip_voxel(child: &[u32], child_side: u32, x: u32, y: u32, z: u32) -> u32 {
    let mut sum = [0u32; 4];
    for dz in 0..2 {
        for dy in 0..2 {
            for dx in 0..2 {
                let v = child[voxel_index(child_side, 2 * x + dx, 2 * y + dy, 2 * z + dz)];
                for (c, s) in sum.iter_mut().enumerate() {
                    *s += channel8(v, c as u32);
                }
            }
        }
    }
    let [r, g, b, a] = sum.map(|s| (s + 4) >> 3);
    pack_rgba8(r, g, b, a)
}

/// All levels from level 0 (`N³`) down to `1³`.
pub fn build_mips(level0: Vec<u32>, resolution: u32) -> Vec<Vec<u32>> {
    let mut levels = vec![level0];
    let mut side = resolution;
    while side > 1 {
        let child = levels.last().unwrap();
        let parent_side = side / 2;
        let plane = (parent_side * parent_side) as usize;
        let mut parent = vec![0u32; plane * parent_side as usize];
        parent
            .par_chunks_mut(plane)
            .enumerate()
            .for_each(|(z, slab)| {
                for y in 0..parent_side {
                    for x in 0..parent_side {
                        slab[(x + parent_side * y) as usize] =
                            mip_voxel(child, side, x, y, z as u32);
                    }
                }
            });
        levels.push(parent);
        side = parent_side;
    }
    levels
}
