//! Which trilinear footprints of each level hold anything: one bit per footprint, set when
//! any of its 2×2×2 texels has a non-zero value. An empty footprint interpolates to exactly
//! zero, so a cone sample there reads nothing and adds nothing; about half of all samples land
//! in one. Twin of `gpu/shader/footprints.wgsl`, which the cone tracer on the GPU reads beside
//! the grid (the CPU's fast path keeps the same flags as bytes beside its padded copy, in
//! `traced_grid.rs`; a test holds the two equal).
//!
//! Layout: level `l` of side `s` has `(s + 1)³` footprints, the one whose first texel is
//! `(x, y, z)` (each in `-1..s`: a position inside the volume is at most half a texel from a
//! border) at bit `(x + 1) + (s + 1)·((y + 1) + (s + 1)·(z + 1))`, counted from word
//! `frame::footprint_offsets(..)[l]`; bit `k` of a word is `1 << k`.

use conetrace_shared::frame::footprint_offsets;
use rayon::prelude::*;

use crate::grid::{voxel_index, VoxelGrid};

/// The footprint bits of every level of a grid, and where each level's start.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Footprints {
    pub words: Vec<u32>,
    /// Each level's first word, then the total (`frame::footprint_offsets`).
    pub offsets: Vec<u32>,
}

impl Footprints {
    /// The footprint bits of `grid`, one word at a time, as the GPU makes them.
    pub fn new(grid: &VoxelGrid) -> Footprints {
        let offsets = footprint_offsets(grid.resolution, grid.levels.len() as u32);
        let total = *offsets.last().expect("a grid has a level");
        let words = (0..total)
            .into_par_iter()
            .map(|w| footprint_word(grid, &offsets, w))
            .collect();
        Footprints { words, offsets }
    }

    /// Whether the footprint of `level` whose first texel is `first` holds anything.
    #[inline(always)]
    pub fn occupied(&self, level: u32, side: i32, first: [i32; 3]) -> bool {
        let f = footprint_index(side, first);
        let word = self.words[(self.offsets[level as usize] + f / 32) as usize];
        (word >> (f % 32)) & 1 != 0
    }
}

/// Bit of the footprint whose first texel is `first` within its level of side `side`.
#[inline(always)]
fn footprint_index(side: i32, first: [i32; 3]) -> u32 {
    let n = side as u32 + 1;
    let [x, y, z] = first.map(|c| (c + 1) as u32);
    x + n * (y + n * z)
}

/// Whether texel `(x, y, z)` of `level` has a non-zero value in any direction (zero outside).
fn texel_occupied(grid: &VoxelGrid, level: usize, x: i32, y: i32, z: i32) -> bool {
    let side = grid.side(level) as i32;
    if x < 0 || y < 0 || z < 0 || x >= side || y >= side || z >= side {
        return false;
    }
    let faces = grid.faces(level);
    let first = voxel_index(side as u32, x as u32, y as u32, z as u32) * faces;
    grid.levels[level][first..first + faces]
        .iter()
        .any(|&v| v != 0)
}

/// Whether the column of four texels at `x` of the 2×2 rows from `(y, z)` has anything.
fn column_occupied(grid: &VoxelGrid, level: usize, x: i32, y: i32, z: i32) -> bool {
    (0..4).any(|k| texel_occupied(grid, level, x, y + (k & 1), z + (k >> 1)))
}

/// Word `w` of the footprint bits: 32 footprints of one level in order. Along a row each
/// footprint shares a column of texels with the one before, which is read once.
fn footprint_word(grid: &VoxelGrid, offsets: &[u32], w: u32) -> u32 {
    let mut level = 0;
    while level + 2 < offsets.len() && w >= offsets[level + 1] {
        level += 1;
    }
    let n = grid.side(level) + 1;
    let count = n.pow(3);
    let mut bits = 0;
    let mut right = false;
    for k in 0..32 {
        let f = (w - offsets[level]) * 32 + k;
        if f >= count {
            break;
        }
        // The footprint's first texel.
        let x = (f % n) as i32 - 1;
        let y = ((f / n) % n) as i32 - 1;
        let z = (f / (n * n)) as i32 - 1;
        let left = if k == 0 || x == -1 {
            column_occupied(grid, level, x, y, z)
        } else {
            right
        };
        right = column_occupied(grid, level, x + 1, y, z);
        if left || right {
            bits |= 1 << k;
        }
    }
    bits
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every bit is the OR of its footprint's eight texels, read the slow way, on a sparse
    /// random grid of both kinds, and there are empty and occupied footprints to tell apart.
    #[test]
    fn a_bit_says_whether_any_of_eight_texels_is_non_zero() {
        let side = 16u32;
        for anisotropic in [false, true] {
            let grid = crate::grid::sparse_grid(side, 0x5eed_1234, 13, 20, anisotropic);
            let footprints = Footprints::new(&grid);
            let (mut empty, mut full) = (0, 0);
            for level in 0..grid.levels.len() {
                let s = grid.side(level) as i32;
                for z in -1..s {
                    for y in -1..s {
                        for x in -1..s {
                            let any = (0..8).any(|k| {
                                let (dx, dy, dz) = (k & 1, (k >> 1) & 1, k >> 2);
                                texel_occupied(&grid, level, x + dx, y + dy, z + dz)
                            });
                            let bit = footprints.occupied(level as u32, s, [x, y, z]);
                            assert_eq!(bit, any, "level {level} at ({x}, {y}, {z})");
                            if any {
                                full += 1;
                            } else {
                                empty += 1;
                            }
                        }
                    }
                }
            }
            assert!(empty > 100 && full > 100, "{empty} empty, {full} occupied");
        }
    }
}
