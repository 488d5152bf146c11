//! The cone tracer's fast path (see [`crate::cone`]): the grid copied inside a border of
//! transparent texels, so that every footprint is read without bounds checks, a flag per
//! footprint that says whether it is empty, and trilinear samples as wide lerps that
//! vectorize, each row of a footprint's texels loaded as one vector where its values are
//! stored as they are read (`pairs`). The tests in `sampler.rs` hold it byte-equal to the
//! twin, [`crate::sampler::TwinGrid`].
//! A [`Directed`] reader reads the levels above 0 as blended beforehand for one cone
//! direction ([`Blended`], one value per texel instead of three of six), which the diffuse
//! cones of the frame's blended normals use (`diffuse_blends.rs`).

use conetrace_shared::fixed::{add3, scale_wide, ONE};
use rayon::prelude::*;

use crate::empty_space::EmptySpace;
use crate::grid::{four_rows, voxel_index, VoxelGrid};
use crate::mips::weighted;
use crate::sampler::{lerp8, side_weight, ConeTracing, Facing};

/// The 16-bit channels of four `RGBA16` voxels, in order (channel `c` of a value is its
/// `c`-th little-endian 16-bit half: written so, the compiler widens them as one vector).
#[inline(always)]
fn unpack(v: [u64; 4]) -> [i32; 16] {
    let mut out = [0; 16];
    for k in 0..4 {
        let b = v[k].to_le_bytes();
        for c in 0..4 {
            out[4 * k + c] = u16::from_le_bytes([b[2 * c], b[2 * c + 1]]) as i32;
        }
    }
    out
}

/// The channels of the texels at `base + row` (left) and `base + row + 1` (right) of
/// `texels`, one value each, for each of the four `rows`: each pair read as the 8
/// consecutive 16-bit halves it is in memory (channel `c` of a value is its `c`-th
/// little-endian half), which the compiler loads and widens as one vector.
#[inline(always)]
fn pairs(texels: &[u64], base: usize, rows: [usize; 4]) -> ([i32; 16], [i32; 16]) {
    const _: () = assert!(
        cfg!(target_endian = "little"),
        "channels are read as halves"
    );
    let halves: &[u16] = bytemuck::cast_slice(texels);
    let (mut left, mut right) = ([0; 16], [0; 16]);
    for (k, row) in rows.into_iter().enumerate() {
        let pair = &halves[4 * (base + row)..][..8];
        for c in 0..4 {
            left[4 * k + c] = pair[c] as i32;
            right[4 * k + c] = pair[4 + c] as i32;
        }
    }
    (left, right)
}

/// [`blend_faces`] packed back into an `RGBA16` value (the occluding blend's face alone too),
/// the linear blend two channels per multiply: red and blue
/// in the 32-bit halves of one `u64`, green and alpha in another (a channel times a weight is
/// below 2^28, and so is the sum, so no carry crosses a half; the shift's stray fraction bits
/// fall in the masked-off gap).
#[inline(always)]
fn blend_packed(faces: &[u64], facing: &Facing) -> u64 {
    const LANES: u64 = 0x0000_ffff_0000_ffff;
    let (mut red_blue, mut green_alpha) = (0u64, 0u64);
    for a in 0..3 {
        let w = facing.weight[a] as u64;
        let v = faces[facing.face[a] as usize];
        red_blue += (v & LANES) * w;
        green_alpha += ((v >> 16) & LANES) * w;
    }
    let linear = ((red_blue >> 12) & LANES) | (((green_alpha >> 12) & LANES) << 16);
    match facing.occluding {
        true => occlude_packed(faces, facing, linear),
        false => linear,
    }
}

/// The occluding blend of `blend_faces` on packed values: `linear`, or a face alone at its
/// `full` fraction where more opaque. Kept out of line, so that the linear blend's loop
/// stays as small as it was (inlined, it cost the default 12% of the shade stage).
fn occlude_packed(faces: &[u64], facing: &Facing, linear: u64) -> u64 {
    let mut best = linear;
    for a in 0..3 {
        let s = facing.full[a] as u64;
        if s != 0 {
            let v = faces[facing.face[a] as usize];
            if ((v >> 48) * s) >> 12 > best >> 48 {
                best = 0;
                for c in 0..4 {
                    best |= ((((v >> (16 * c)) & 0xffff) * s) >> 12) << (16 * c);
                }
            }
        }
    }
    best
}

/// The voxel grid as the CPU cone tracer's fast path reads it. Each level is copied inside a border of
/// transparent texels (texel `(x, y, z)`, each coordinate in `-1..=side`, sits at
/// `(x + 1, y + 1, z + 1)` of a `(side + 2)³` array), so that every footprint of a position
/// inside the volume is read directly, without the bounds checks of the WGSL twin's `texel`.
/// Beside it, a flag per footprint says whether any of its 2×2×2 texels is non-zero: an
/// empty footprint interpolates to exactly zero, and half of all footprints are empty.
pub struct TracedGrid {
    levels: Vec<PaddedLevel>,
    /// Level 0's sides (`VoxelGrid::sides`) in the same padded layout, or empty.
    sides: Vec<u32>,
    empty: EmptySpace,
}

struct PaddedLevel {
    /// `side + 2`: the distance between rows of the padded copy, in voxels.
    stride: usize,
    /// Values per voxel.
    faces: usize,
    texels: Vec<u64>,
    /// Indexed like the footprint's first voxel.
    occupied: Vec<bool>,
}

impl TracedGrid {
    pub fn new(grid: &VoxelGrid) -> Self {
        let levels = grid
            .levels
            .iter()
            .enumerate()
            .map(|(l, level)| {
                let side = grid.side(l) as usize;
                let faces = grid.faces(l);
                let texels = padded(level, side, faces);
                // A voxel counts as empty when every one of its values is.
                let occupied = if faces == 1 {
                    footprint_flags(&texels, side + 2)
                } else {
                    let any: Vec<u64> = texels
                        .par_chunks_exact(faces)
                        .map(|v| v.iter().fold(0, |a, b| a | b))
                        .collect();
                    footprint_flags(&any, side + 2)
                };
                PaddedLevel {
                    stride: side + 2,
                    faces,
                    texels,
                    occupied,
                }
            })
            .collect();
        let sides = match grid.sides.is_empty() {
            true => Vec::new(),
            false => padded(&grid.sides, grid.resolution as usize, 1),
        };
        TracedGrid {
            levels,
            sides,
            empty: EmptySpace::new(grid),
        }
    }
}

/// A copy of a level of `side³` voxels of `faces` values inside a border of zeros one voxel
/// wide.
fn padded<T: Copy + Default + Send + Sync>(level: &[T], side: usize, faces: usize) -> Vec<T> {
    let stride = side + 2;
    let mut out = vec![T::default(); stride.pow(3) * faces];
    out.par_chunks_mut(stride * stride * faces)
        .skip(1)
        .take(side)
        .enumerate()
        .for_each(|(z, slab)| {
            let rows = slab.chunks_exact_mut(stride * faces).skip(1).take(side);
            for (y, row) in rows.enumerate() {
                let start = voxel_index(side as u32, 0, y as u32, z as u32) * faces;
                row[faces..(side + 1) * faces].copy_from_slice(&level[start..start + side * faces]);
            }
        });
    out
}

/// Whether each footprint of a `side³` array holds a non-zero texel: the OR of the four rows
/// of each (y, z), then of neighbours along x. Flags on the last row, column or slice (no
/// footprint starts there) are false.
fn footprint_flags(level: &[u64], side: usize) -> Vec<bool> {
    let mut flags = vec![false; level.len()];
    flags
        .par_chunks_mut(side * side)
        .take(side.saturating_sub(1))
        .enumerate()
        .for_each(|(z, slab)| {
            for (y, out) in slab.chunks_exact_mut(side).take(side - 1).enumerate() {
                let [r0, r1, r2, r3] = four_rows(level, side, y, z);
                let column = |x: usize| r0[x] | r1[x] | r2[x] | r3[x];
                for x in 0..side - 1 {
                    out[x] = (column(x) | column(x + 1)) != 0;
                }
            }
        });
    flags
}

/// Rows `a` and `b` (four lanes each) of `lanes`, side by side.
#[inline(always)]
fn two_rows(lanes: &[i32; 16], a: usize, b: usize) -> [i32; 8] {
    std::array::from_fn(|k| lanes[4 * if k < 4 { a } else { b } + k % 4])
}

impl ConeTracing for TracedGrid {
    fn levels(&self) -> usize {
        self.levels.len()
    }

    #[inline(always)]
    fn sample_level(&self, level: u32, facing: &Facing, p: [i32; 3]) -> [i32; 4] {
        sample_padded(self, level, facing, p, None)
    }

    /// One `i64` product per component: the same integers as the twin's `scale_unit`.
    #[inline(always)]
    fn position(&self, origin: [i32; 3], dir: [i32; 3], t: i32) -> [i32; 3] {
        add3(origin, scale_wide(dir, t))
    }

    #[inline(always)]
    fn empty_room(&self, q: [i32; 3]) -> i32 {
        self.empty.room(q)
    }

    fn voxel(&self, v: [i32; 3]) -> (u64, u32) {
        let level = &self.levels[0];
        let side = level.stride as i32 - 2;
        if v.iter().any(|&c| c < 0 || c >= side) {
            return (0, 0);
        }
        let [x, y, z] = v.map(|c| c as usize + 1);
        let i = x + level.stride * (y + level.stride * z);
        let value = level.texels[i];
        // An empty voxel's side is never read: a load saved where most are empty.
        match value >> 48 {
            0 => (value, 0),
            _ => (value, self.sides.get(i).copied().unwrap_or(0)),
        }
    }
}

/// The anisotropic levels of a grid as one cone direction reads them: each texel of every
/// level above 0 the `blend_packed` of its six faces for the direction's [`Facing`], in
/// the padded layout of [`TracedGrid`] (level 0, whose texels keep one value, is not copied).
pub struct Blended {
    facing: Facing,
    /// Indexed by level; level 0's is empty.
    levels: Vec<Vec<u64>>,
}

impl TracedGrid {
    /// Whether the levels above 0 hold six faces per texel, which [`Blended`] pays off for.
    pub fn anisotropic(&self) -> bool {
        self.levels.iter().any(|l| l.faces > 1)
    }

    /// The levels above 0 blended for cones of `facing` (sequential: callers blend several
    /// directions in parallel).
    pub fn blend(&self, facing: &Facing) -> Blended {
        let levels = self
            .levels
            .iter()
            .enumerate()
            .map(|(l, level)| match l {
                0 => Vec::new(),
                _ => level
                    .texels
                    .chunks_exact(level.faces)
                    .map(|faces| blend_packed(faces, facing))
                    .collect(),
            })
            .collect();
        Blended {
            facing: *facing,
            levels,
        }
    }
}

/// The fast path's reader for the cones of one direction: the levels above 0 from its
/// [`Blended`] where it has one (the [`Facing`] each sample is given must be the one they were
/// blended for), else as [`TracedGrid`] reads them.
#[derive(Clone, Copy)]
pub struct Directed<'a> {
    traced: &'a TracedGrid,
    blended: Option<&'a Blended>,
}

impl<'a> Directed<'a> {
    /// Reads the grid as [`TracedGrid`] does, for cones of any direction.
    pub fn plain(traced: &'a TracedGrid) -> Self {
        Directed {
            traced,
            blended: None,
        }
    }

    /// Reads the levels above 0 from `blended`, for cones of its direction only.
    pub fn blended(traced: &'a TracedGrid, blended: &'a Blended) -> Self {
        Directed {
            traced,
            blended: Some(blended),
        }
    }
}

impl ConeTracing for Directed<'_> {
    fn levels(&self) -> usize {
        self.traced.levels.len()
    }

    #[inline(always)]
    fn sample_level(&self, level: u32, facing: &Facing, p: [i32; 3]) -> [i32; 4] {
        let blended = self.blended.and_then(|b| {
            debug_assert_eq!(
                &b.facing, facing,
                "a blended grid read by a cone of another direction"
            );
            Some(b.levels[level as usize].as_slice()).filter(|l| !l.is_empty())
        });
        sample_padded(self.traced, level, facing, p, blended)
    }

    #[inline(always)]
    fn position(&self, origin: [i32; 3], dir: [i32; 3], t: i32) -> [i32; 3] {
        self.traced.position(origin, dir, t)
    }

    #[inline(always)]
    fn empty_room(&self, q: [i32; 3]) -> i32 {
        self.traced.empty_room(q)
    }

    fn voxel(&self, v: [i32; 3]) -> (u64, u32) {
        self.traced.voxel(v)
    }
}

/// The fast path's trilinear sample: the twin's four lerps along x, two along y and one
/// along z as one 16-lane, one 8-lane and one 4-lane lerp, which vectorize, from the padded
/// copy (or `blended`, this level of a [`Blended`]), and nothing at all for an empty footprint.
#[inline(always)]
fn sample_padded(
    traced: &TracedGrid,
    level: u32,
    facing: &Facing,
    p: [i32; 3],
    blended: Option<&[u64]>,
) -> [i32; 4] {
    let padded = &traced.levels[level as usize];
    // Texel coordinates of this level, relative to texel centres.
    let q = [
        (p[0] >> level) - ONE / 2,
        (p[1] >> level) - ONE / 2,
        (p[2] >> level) - ONE / 2,
    ];
    let i = [q[0] >> 12, q[1] >> 12, q[2] >> 12];
    let f = [
        (q[0] & (ONE - 1)) >> 4,
        (q[1] & (ONE - 1)) >> 4,
        (q[2] & (ONE - 1)) >> 4,
    ];
    // The eight texels: the left and the right one of each (y, z) row, rows in the order
    // (0, 0), (1, 0), (0, 1), (1, 1), from the padded copy (for a position inside the volume,
    // `i` is in `-1..side`).
    let s = padded.stride;
    let base = (i[0] + 1) as usize + s * ((i[1] + 1) as usize + s * (i[2] + 1) as usize);
    if !padded.occupied[base] {
        return [0; 4];
    }
    let n = padded.faces;
    let rows = [0, s, s * s, s * s + s];
    let (left, right) = match (blended, level) {
        (Some(blended), _) => pairs(blended, base, rows),
        (None, 0) if !traced.sides.is_empty() => {
            // Level 0 of a one-sided grid: each texel as far as it faces the cone.
            let sides = &traced.sides[base..];
            let texels = &padded.texels[base..];
            let at = |r: usize| weighted(texels[r], side_weight(sides[r], facing));
            (unpack(rows.map(at)), unpack(rows.map(|r| at(r + 1))))
        }
        (None, _) if n == 1 => pairs(&padded.texels, base, rows),
        (None, _) => {
            let footprint = &padded.texels[base * n..(base + s * s + s + 2) * n];
            let at = |r: usize| blend_packed(&footprint[r * n..(r + 1) * n], facing);
            (unpack(rows.map(at)), unpack(rows.map(|r| at(r + 1))))
        }
    };
    let rows: [i32; 16] = lerp8(left, right, f[0]);
    let planes = lerp8(two_rows(&rows, 0, 2), two_rows(&rows, 1, 3), f[1]);
    let [a0, a1, a2, a3, b0, b1, b2, b3] = planes;
    lerp8([a0, a1, a2, a3], [b0, b1, b2, b3], f[2])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::footprints::Footprints;

    #[test]
    fn the_padded_copy_has_every_texel_inside_a_zero_border() {
        let side = 4usize;
        let level: Vec<u64> = (1..=side.pow(3) as u64).collect();
        let copy = padded(&level, side, 1);
        let stride = side + 2;
        for z in 0..stride {
            for y in 0..stride {
                for x in 0..stride {
                    let got = copy[voxel_index(stride as u32, x as u32, y as u32, z as u32)];
                    let inside = (1..=side).contains(&x)
                        && (1..=side).contains(&y)
                        && (1..=side).contains(&z);
                    let want = if inside {
                        level[voxel_index(side as u32, x as u32 - 1, y as u32 - 1, z as u32 - 1)]
                    } else {
                        0
                    };
                    assert_eq!(got, want, "({x}, {y}, {z})");
                }
            }
        }
    }

    /// The fast path's flag bytes are the footprint bits the twin and the GPU read.
    #[test]
    fn the_flags_are_the_footprint_bits() {
        let side = 16u32;
        for anisotropic in [false, true] {
            let grid = crate::grid::sparse_grid(side, 0x0dd_ba11, 7, 24, anisotropic);
            let (traced, bits) = (TracedGrid::new(&grid), Footprints::new(&grid));
            for (l, padded) in traced.levels.iter().enumerate() {
                let s = grid.side(l) as i32;
                for z in -1..s {
                    for y in -1..s {
                        for x in -1..s {
                            let stride = padded.stride;
                            let base = (x + 1) as usize
                                + stride * ((y + 1) as usize + stride * (z + 1) as usize);
                            assert_eq!(
                                padded.occupied[base],
                                bits.occupied(l as u32, s, [x, y, z]),
                                "level {l} at ({x}, {y}, {z})"
                            );
                        }
                    }
                }
            }
        }
    }

    /// A grid blended for one direction samples as the grid itself does for cones of that
    /// direction, at every level, with either face blend and with level 0's sides or not.
    #[test]
    fn a_blended_grid_samples_as_the_grid() {
        use crate::sampler::facing;
        use conetrace_shared::fixed::normalize3;
        let side = 16u32;
        let mut grid = crate::grid::sparse_grid(side, 0x5eed_1e55, 5, 20, true);
        let mut x = 0x0123_4567u32;
        for sides in [false, true] {
            if sides {
                grid.sides = (0..side.pow(3))
                    .map(|i| i.wrapping_mul(0x9e37_79b9))
                    .collect();
            }
            let traced = TracedGrid::new(&grid);
            for occluding in [false, true] {
                for _ in 0..8 {
                    crate::grid::noise(&mut x);
                    let dir =
                        normalize3([x >> 3, x >> 11, x >> 19].map(|c| (c % 8192) as i32 - 4096));
                    let f = facing(dir, occluding);
                    let blended = traced.blend(&f);
                    let directed = Directed::blended(&traced, &blended);
                    let n = (side as i32) << 12;
                    for _ in 0..2000 {
                        crate::grid::noise(&mut x);
                        let p = [x % n as u32, (x >> 5) % n as u32, (x >> 10) % n as u32]
                            .map(|c| c as i32);
                        let level = x % grid.levels.len() as u32;
                        assert_eq!(
                            directed.sample_level(level, &f, p),
                            traced.sample_level(level, &f, p),
                            "level {level} {f:?} at {p:?}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn footprint_flags_are_the_or_of_the_eight_texels() {
        let side = 6usize;
        let mut x = 0x2545_f491u32;
        // Sparse texels: most footprints empty, some not.
        let level: Vec<u64> = (0..side.pow(3))
            .map(|_| {
                crate::grid::noise(&mut x);
                if x.is_multiple_of(11) {
                    (x >> 8) as u64
                } else {
                    0
                }
            })
            .collect();
        let flags = footprint_flags(&level, side);
        let at = |x, y, z| level[voxel_index(side as u32, x as u32, y as u32, z as u32)];
        let (mut empty, mut full) = (0, 0);
        for z in 0..side {
            for y in 0..side {
                for x in 0..side {
                    let interior = x + 1 < side && y + 1 < side && z + 1 < side;
                    let any = interior
                        && (0..8).any(|k| at(x + (k & 1), y + ((k >> 1) & 1), z + (k >> 2)) != 0);
                    let i = voxel_index(side as u32, x as u32, y as u32, z as u32);
                    assert_eq!(flags[i], any, "footprint at ({x}, {y}, {z})");
                    if interior {
                        if any {
                            full += 1;
                        } else {
                            empty += 1;
                        }
                    }
                }
            }
        }
        assert!(
            empty > 0 && full > 0,
            "{empty} empty and {full} occupied footprints"
        );
        assert!(footprint_flags(&[7], 1) == vec![false]);
    }
}
