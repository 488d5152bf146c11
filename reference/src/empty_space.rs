//! How far the empty space around each block of level 0 reaches, so that a narrow cone can
//! pass through it without sampling: a shadow cone's samples are 97% empty, and each still
//! cost a step. Twin of `gpu/shader/empty_space.wgsl`.
//!
//! Level 0 is cut into blocks of `B³` voxels (`frame::empty_shifts`: one voxel up to 64³, so
//! that there are at most 64³ blocks); a block is occupied when any value of any of its
//! voxels is non-zero. Each block holds its Chebyshev distance, in blocks, to the nearest
//! occupied block, at most `EMPTY_REACH` (0: occupied itself). Every mip texel is a filter of
//! level-0 voxels in its own cell only, zero where they all are, so no texel of any level has
//! anything within `(d − 1)·B` voxels of a point in a block at distance `d` (the blocks
//! between are empty whole).
//!
//! The distance is separable (a Chebyshev ball is a cube): the nearest occupied block along x,
//! then, along y, the least `max(|dy|, that)`, then the same along z; each pass reads no
//! farther either way than the distance it has found so far. Blocks `x + n·(y + n·z)` of
//! `n³ = empty_blocks(N)`.

use conetrace_shared::fixed::ONE;
use conetrace_shared::frame::{empty_blocks, empty_shifts, EMPTY_REACH};
use rayon::prelude::*;

use crate::grid::{voxel_index, VoxelGrid};

/// The empty-space distance of every block of a grid's level 0.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct EmptySpace {
    /// Blocks per side.
    pub side: u32,
    /// `log2` of the voxels per side of a block.
    pub block_shift: u32,
    /// One distance per block, `0..=EMPTY_REACH`.
    pub blocks: Vec<u32>,
}

impl EmptySpace {
    pub fn new(grid: &VoxelGrid) -> EmptySpace {
        let (side_shift, block_shift) = empty_shifts(grid.resolution);
        let count = empty_blocks(grid.resolution);
        let occupancy: Vec<u32> = (0..count)
            .into_par_iter()
            .map(|b| block_distance(grid, (side_shift, block_shift), b))
            .collect();
        let mut blocks = occupancy;
        for axis in 0..3 {
            let from = blocks;
            blocks = (0..count)
                .into_par_iter()
                .map(|b| spread(&from, side_shift, axis, b))
                .collect();
        }
        EmptySpace {
            side: 1 << side_shift,
            block_shift,
            blocks,
        }
    }

    /// How far (`Q12` voxels) from `q`, a position inside the volume, a trilinear footprint
    /// may reach along each axis and read nothing but zeros: `(d − 1)·B + 1` voxels in a block
    /// at distance `d`. The blocks between are `(d − 1)·B` voxels; the footprint's texels end
    /// on voxel boundaries strictly inside its reach, which gains the last voxel.
    #[inline(always)]
    pub fn room(&self, q: [i32; 3]) -> i32 {
        let [x, y, z] = q.map(|c| (c >> (12 + self.block_shift)) as u32);
        let d = self.blocks[voxel_index(self.side, x, y, z)] as i32;
        (((d - 1) << self.block_shift) + 1).max(0) * ONE
    }
}

/// How far a sample at `level_q8` may read from its position (`Q12` voxels, each axis): the
/// two texels of its coarser level `l` (`l + 1` with a fraction), `1.5·2^l` either way.
#[inline(always)]
pub fn sample_reach(levels: usize, level_q8: i32) -> i32 {
    let lv = level_q8.clamp(0, (levels as i32 - 1) * 256);
    let coarser = (lv >> 8) + (lv & 255 != 0) as i32;
    (3 * ONE / 2) << coarser
}

/// What a skip keeps clear of besides the reach (`Q12`, 1/16 voxel): the rounding of step
/// positions (a unit vector's component may exceed 1.0 by a part in 4096) and of texel
/// coordinates (`p >> level`, under 2^level units).
pub const SKIP_MARGIN: i32 = ONE / 16;

/// Item `i` of a cube `2^shift` on a side, x fastest: its coordinates.
fn cube_coords(i: u32, shift: u32) -> [u32; 3] {
    let mask = (1 << shift) - 1;
    [i & mask, (i >> shift) & mask, i >> (2 * shift)]
}

/// Block `b`'s distance before the passes: 0 when occupied, else `EMPTY_REACH`.
fn block_distance(grid: &VoxelGrid, (side_shift, block_shift): (u32, u32), b: u32) -> u32 {
    let corner = cube_coords(b, side_shift).map(|c| c << block_shift);
    let faces = grid.faces(0);
    let level = &grid.levels[0];
    for k in 0..1 << (3 * block_shift) {
        let [dx, dy, dz] = cube_coords(k, block_shift);
        let v = voxel_index(
            grid.resolution,
            corner[0] + dx,
            corner[1] + dy,
            corner[2] + dz,
        );
        if level[v * faces..(v + 1) * faces]
            .iter()
            .any(|&value| value != 0)
        {
            return 0;
        }
    }
    EMPTY_REACH
}

/// Block `b`'s distance after the pass along `axis`: the least `max(|o|, from[b + o])` over
/// the blocks `b + o` along it (within reach: every distance is at most `EMPTY_REACH`).
fn spread(from: &[u32], side_shift: u32, axis: usize, b: u32) -> u32 {
    let side = 1 << side_shift;
    let mut at = cube_coords(b, side_shift).map(|c| c as i32);
    let centre = at[axis];
    let mut best = from[b as usize];
    // No block `o` or more away can bring it below `o`.
    let mut o = 1;
    while o < best as i32 {
        for c in [centre - o, centre + o] {
            if c >= 0 && c < side {
                at[axis] = c;
                let [x, y, z] = at.map(|c| c as u32);
                best = best.min(from[voxel_index(side as u32, x, y, z)].max(o as u32));
            }
        }
        o += 1;
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every block's distance is the Chebyshev distance to the nearest occupied block, found
    /// the slow way, capped at the reach; and each texel of every level within the room
    /// around a point is zero, on sparse random grids of both kinds.
    #[test]
    fn a_block_knows_how_far_the_nearest_occupied_one_is() {
        for (side, one_in, anisotropic) in
            [(32, 1500, false), (32, 1500, true), (128, 40_000, true)]
        {
            let grid = crate::grid::sparse_grid(side, 0x0e57_a11e, one_in, 25, anisotropic);
            let space = EmptySpace::new(&grid);
            let n = space.side as i32;
            let occupied: Vec<[i32; 3]> = (0..n.pow(3))
                .filter(|&b| {
                    let shifts = empty_shifts(side);
                    block_distance(&grid, shifts, b as u32) == 0
                })
                .map(|b| [b % n, (b / n) % n, b / (n * n)])
                .collect();
            assert!(!occupied.is_empty() && occupied.len() < (n.pow(3) / 4) as usize);
            let mut far = 0;
            for b in 0..n.pow(3) {
                let at = [b % n, (b / n) % n, b / (n * n)];
                let nearest = occupied
                    .iter()
                    .map(|o| (0..3).map(|c| (o[c] - at[c]).abs()).max().unwrap())
                    .min()
                    .unwrap()
                    .min(EMPTY_REACH as i32);
                assert_eq!(space.blocks[b as usize] as i32, nearest, "block {at:?}");
                far += (nearest >= 3) as u32;
            }
            assert!(far > 0, "no block far from everything");
        }
    }

    /// Every trilinear footprint that reaches no farther from a point than its room is empty,
    /// at every level, wherever it lies as far from the point as the rest of the room allows
    /// (the corners of that cube): what a cone that passes the point's samples and those of
    /// its next steps without reading them relies on.
    #[test]
    fn no_footprint_within_the_room_holds_anything() {
        // One voxel a block, and two (past 64³).
        for (side, one_in) in [(32u32, 1500), (128, 40_000)] {
            let grid = crate::grid::sparse_grid(side, 0x5eed_0007, one_in, 25, true);
            let space = EmptySpace::new(&grid);
            let footprints = crate::footprints::Footprints::new(&grid);
            let mut x = 0x2468_ace1u32;
            let (mut roomy, mut wide) = (0, 0);
            let n = (side as i32) << 12;
            for _ in 0..20_000 {
                crate::grid::noise(&mut x);
                let q = [x % n as u32, (x >> 7) % n as u32, (x >> 14) % n as u32].map(|c| c as i32);
                let room = space.room(q);
                roomy += (room > 0) as u32;
                for level in 0..grid.levels.len() as u32 {
                    let reach = sample_reach(grid.levels.len(), (level as i32) << 8);
                    if reach + SKIP_MARGIN > room {
                        break;
                    }
                    wide += (level > 0) as u32;
                    let free = room - SKIP_MARGIN - reach;
                    for corner in 0..8 {
                        let at: [i32; 3] =
                            std::array::from_fn(|c| q[c] + [free, -free][(corner >> c) & 1]);
                        if at.iter().any(|&c| c < 0 || c >= n) {
                            continue;
                        }
                        let first = at.map(|c| ((c >> level) - ONE / 2) >> 12);
                        let s = grid.side(level as usize) as i32;
                        assert!(
                            !footprints.occupied(level, s, first),
                            "level {level} at {at:?}, {free} from {q:?} (room {room})"
                        );
                    }
                }
            }
            assert!(wide > 100, "{wide} footprints above level 0 within a room");
            assert!(roomy > 100, "{roomy} points with room");
        }
    }
}
