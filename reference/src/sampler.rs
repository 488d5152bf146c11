//! One sample of a cone: quadrilinear, done by hand (hardware filtering never matches
//! across devices): trilinear within a level, linear between two levels. Each lerp keeps the
//! voxels' `Q12` channels, flooring; a sample is premultiplied RGBA in `Q12`.
//!
//! In an anisotropic grid, each texel above level 0 is read as the blend of the three
//! directional values the cone faces (by the sign of each component of its direction),
//! weighted by the squared components ([`Facing`], [`blend_faces`]), and then interpolated; a
//! one-sided grid's level-0 texels are weighed by their sides ([`side_weight`]). A sample
//! whose footprint is empty (it interpolates to exactly zero) reads nothing.
//!
//! Two ways to read the grid implement [`ConeTracing`]: [`TwinGrid`] transcribes
//! `sampler.wgsl` (the footprint bits of `footprints.rs`, texel coordinates clamped into the
//! level and those outside it read as zero, step positions from `scale_unit`);
//! [`TracedGrid`](crate::traced_grid::TracedGrid), the fast path in `traced_grid.rs`, reads a
//! zero-bordered copy without checks, with a flag byte per footprint beside it. The tests
//! hold the two byte-equal.

use conetrace_shared::fixed::{add3, channel16, mul12, scale_unit, ONE};
use conetrace_shared::sides::face_weight;

use crate::empty_space::EmptySpace;
use crate::footprints::Footprints;
use crate::grid::{voxel_index, VoxelGrid};
use crate::mips::weighted;

/// Premultiplied RGBA in `Q12`.
pub type Rgba = [i32; 4];

/// `(a·(256 - f) + b·f) >> 8` lane by lane, written `(256·a + (b - a)·f) >> 8`: the same
/// integer, with one multiply (below 2^24 for 16-bit lanes).
#[inline(always)]
pub(crate) fn lerp8<const N: usize>(a: [i32; N], b: [i32; N], f: i32) -> [i32; N] {
    let mut out = [0; N];
    for k in 0..N {
        out[k] = ((a[k] << 8) + (b[k] - a[k]) * f) >> 8;
    }
    out
}

/// How a cone tracer reads the grid: the twin's way or the fast path's.
pub trait ConeTracing: Sync {
    /// Mip levels of the grid.
    fn levels(&self) -> usize;
    /// Trilinear sample of integer `level` at grid position `p` (`Q12`, level-0 voxel units)
    /// as a cone of `facing` sees it: premultiplied RGBA in `Q12`.
    fn sample_level(&self, level: u32, facing: &Facing, p: [i32; 3]) -> [i32; 4];
    /// The position `origin + dir·t` of a step (`dir` a unit vector).
    fn position(&self, origin: [i32; 3], dir: [i32; 3], t: i32) -> [i32; 3];
    /// How far from `q`, inside the volume, a footprint may reach and read only zeros
    /// (`EmptySpace::room`).
    fn empty_room(&self, q: [i32; 3]) -> i32;
    /// Level 0's value and packed side (`sides.rs`; 0 without one-sided voxels, and 0 may be
    /// given for an empty voxel) of voxel `v`; zeros outside the volume.
    fn voxel(&self, v: [i32; 3]) -> (u64, u32);
}

/// The grid as `sampler.wgsl` reads it: the footprint bits first, then the eight texels at
/// coordinates clamped into the level, zero where they were outside it.
pub struct TwinGrid<'a> {
    grid: &'a VoxelGrid,
    footprints: Footprints,
    empty: EmptySpace,
}

impl<'a> TwinGrid<'a> {
    pub fn new(grid: &'a VoxelGrid) -> Self {
        TwinGrid {
            grid,
            footprints: Footprints::new(grid),
            empty: EmptySpace::new(grid),
        }
    }
}

/// The four channels of an `RGBA16` value as a cone of `facing` reads them (twin of
/// `channels`, which loads only the opacity's half for a cone that keeps opacity alone).
#[inline(always)]
fn channels(v: u64, facing: &Facing) -> [i32; 4] {
    match facing.opacity_only {
        true => [0, 0, 0, channel16(v, 3) as i32],
        false => [0, 1, 2, 3].map(|c| channel16(v, c) as i32),
    }
}

/// One texel of an anisotropic level as a cone of `facing` sees it, from `faces`, its six
/// values: `Σ weight·value >> 12` per channel (weights sum to 1.0 and channels are below 2^16,
/// so the sums stay below 2^28). With the occluding blend ([`Facing::full`]), a face alone
/// where that is more opaque. Each of the three faces is read once, as the twin loads it.
#[inline(always)]
pub fn blend_faces(faces: &[u64], facing: &Facing) -> [i32; 4] {
    let v = facing.face.map(|f| channels(faces[f as usize], facing));
    let mut sum = [0; 4];
    for a in 0..3 {
        for c in 0..4 {
            sum[c] += facing.weight[a] * v[a][c];
        }
    }
    let mut best = sum.map(|v| v >> 12);
    // The occluding blend: a face alone, at its `full` fraction, where more opaque (the
    // first of equals in axis order). Each product is below 2^28.
    for a in 0..3 {
        let s = facing.full[a];
        if s != 0 && mul12(v[a][3], s) > best[3] {
            best = v[a].map(|c| mul12(c, s));
        }
    }
    best
}

/// A voxel's value as a cone of `facing` sees it, from its `values` (one, or six faces).
#[inline(always)]
pub fn voxel_value(values: &[u64], facing: &Facing) -> [i32; 4] {
    if values.len() == 1 {
        channels(values[0], facing)
    } else {
        blend_faces(values, facing)
    }
}

/// The weight (`Q12`) of a level-0 voxel whose packed normal is `sides` to a cone of
/// `facing`: its face weights (`sides::face_weight`) blended as the cone blends faces (the
/// weights sum to 1.0, each product is below 2^25).
#[inline(always)]
pub fn side_weight(sides: u32, facing: &Facing) -> i32 {
    let mut sum = 0;
    for a in 0..3 {
        sum += facing.weight[a] * face_weight(sides, facing.face[a] as usize);
    }
    sum >> 12
}

impl TwinGrid<'_> {
    /// Twin of `voxel_texel`: voxel `voxel` of `level` (its index within the level).
    fn voxel_texel(&self, level: u32, facing: &Facing, voxel: usize) -> [i32; 4] {
        let faces = self.grid.faces(level as usize);
        let values = &self.grid.levels[level as usize][voxel * faces..(voxel + 1) * faces];
        // A level-0 voxel of a one-sided grid, as far as it faces the cone.
        if level == 0 && !self.grid.sides.is_empty() {
            let weight = side_weight(self.grid.sides[voxel], facing);
            return channels(weighted(values[0], weight), facing);
        }
        voxel_value(values, facing)
    }
}

impl ConeTracing for TwinGrid<'_> {
    fn levels(&self) -> usize {
        self.grid.levels.len()
    }

    /// Twin of `sample_level`: four lerps along x, one per (y, z) row, then y, then z.
    fn sample_level(&self, level: u32, facing: &Facing, p: [i32; 3]) -> [i32; 4] {
        let q = p.map(|c| (c >> level) - ONE / 2);
        let i = q.map(|c| c >> 12);
        let side = self.grid.side(level as usize) as i32;
        if !self.footprints.occupied(level, side, i) {
            return [0; 4];
        }
        let f = q.map(|c| (c & (ONE - 1)) >> 4);
        // The footprint's two texels along each axis, clamped into the level, and whether
        // each lies in it (one outside reads as zero), for every footprint alike.
        let lo = i.map(|c| c.clamp(0, side - 1));
        let hi = i.map(|c| (c + 1).clamp(0, side - 1));
        let lo_in = [0, 1, 2].map(|a| lo[a] == i[a]);
        let hi_in = [0, 1, 2].map(|a| hi[a] == i[a] + 1);
        let yz: [[i32; 4]; 4] = std::array::from_fn(|k| {
            let (dy, dz) = (k & 1 != 0, k > 1);
            let pick = |a: usize, far: bool| if far { hi[a] } else { lo[a] };
            let inside = |a: usize, far: bool| if far { hi_in[a] } else { lo_in[a] };
            let row = side * (pick(1, dy) + side * pick(2, dz));
            let row_in = inside(1, dy) && inside(2, dz);
            let a = self.voxel_texel(level, facing, (row + lo[0]) as usize);
            let b = self.voxel_texel(level, facing, (row + hi[0]) as usize);
            let keep = |v: [i32; 4], inside: bool| if inside { v } else { [0; 4] };
            lerp8(
                keep(a, row_in && lo_in[0]),
                keep(b, row_in && hi_in[0]),
                f[0],
            )
        });
        let z0 = lerp8(yz[0], yz[1], f[1]);
        let z1 = lerp8(yz[2], yz[3], f[1]);
        lerp8(z0, z1, f[2])
    }

    fn position(&self, origin: [i32; 3], dir: [i32; 3], t: i32) -> [i32; 3] {
        add3(origin, scale_unit(dir, t))
    }

    fn empty_room(&self, q: [i32; 3]) -> i32 {
        self.empty.room(q)
    }

    fn voxel(&self, v: [i32; 3]) -> (u64, u32) {
        let side = self.grid.resolution as i32;
        if v.iter().any(|&c| c < 0 || c >= side) {
            return (0, 0);
        }
        let i = voxel_index(self.grid.resolution, v[0] as u32, v[1] as u32, v[2] as u32);
        (
            self.grid.levels[0][i],
            self.grid.sides.get(i).copied().unwrap_or(0),
        )
    }
}

/// The directional values a cone reads and their weights.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Facing {
    /// Per axis, the face the cone travels along: `2·axis`, plus 1 when that component of
    /// its direction is negative.
    pub face: [u32; 3],
    /// Per axis, the squared component (`Q12`); the largest takes the rounding, so that the
    /// three sum to exactly 1.0.
    pub weight: [i32; 3],
    /// Per axis, with `face_blend = "occluding"`, how much of its opacity the face keeps when
    /// read alone: `min(1, 4·weight)`, all of it from a quarter of the way along; zero with the
    /// linear blend (`settings::FaceBlend`).
    pub full: [i32; 3],
    /// Whether `full` is non-zero anywhere: the occluding blend.
    pub occluding: bool,
    /// A shadow cone's: it keeps opacity alone, and the twin's samples' colour channels read
    /// as zero, as the GPU's, which then load half of each texel (the fast path reads them
    /// all: no load is saved on the CPU, where a texel is one word).
    pub opacity_only: bool,
}

/// The [`Facing`] of a cone along the unit vector `dir`, for the occluding face blend or the
/// linear one.
pub fn facing(dir: [i32; 3], occluding: bool) -> Facing {
    let face = [0, 1, 2].map(|a| 2 * a as u32 + (dir[a] < 0) as u32);
    let mut weight = dir.map(|c| mul12(c, c));
    let largest = if weight[0] >= weight[1] && weight[0] >= weight[2] {
        0
    } else if weight[1] >= weight[2] {
        1
    } else {
        2
    };
    let others = weight[0] + weight[1] + weight[2] - weight[largest];
    weight[largest] = ONE - others;
    let full = match occluding {
        true => weight.map(|w| (w << 2).min(ONE)),
        false => [0; 3],
    };
    Facing {
        face,
        weight,
        full,
        occluding,
        opacity_only: false,
    }
}

/// Quadrilinear sample at fractional level `level_q8` (`Q8`), in `Q12`.
#[inline(always)]
pub fn sample_grid<G: ConeTracing>(grid: &G, level_q8: i32, facing: &Facing, p: [i32; 3]) -> Rgba {
    let last = grid.levels() as i32 - 1;
    let lv = level_q8.clamp(0, last * 256);
    let l0 = lv >> 8;
    let f = lv & 255;
    let s0 = grid.sample_level(l0 as u32, facing, p);
    let mut s = s0;
    if f != 0 {
        let s1 = grid.sample_level((l0 + 1) as u32, facing, p);
        for c in 0..4 {
            s[c] = s0[c] + (((s1[c] - s0[c]) * f) >> 8);
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::traced_grid::TracedGrid;
    use conetrace_shared::fixed::normalize3;

    /// The fast path's sampler equals the twin's at positions all over and around a random
    /// sparse grid, at every level, including the border texels the padding stands for.
    #[test]
    fn the_fast_sampler_is_the_twin() {
        let side = 16u32;
        let mut x = 0x1234_5678u32;
        let level0: Vec<u64> = (0..side.pow(3))
            .map(|_| {
                let lo = crate::grid::noise(&mut x) as u64;
                if x.is_multiple_of(3) {
                    lo | ((crate::grid::noise(&mut x) as u64) << 32)
                } else {
                    0
                }
            })
            .collect();
        let random_sides: Vec<u32> = (0..side.pow(3))
            .map(|i| i.wrapping_mul(0x9e37_79b9))
            .collect();
        for (anisotropic, sides) in [(false, vec![]), (true, vec![]), (true, random_sides)] {
            let grid = VoxelGrid {
                resolution: side,
                anisotropic,
                levels: crate::mips::build_mips(level0.clone(), side, anisotropic),
                sides,
            };
            let (twin, fast) = (TwinGrid::new(&grid), TracedGrid::new(&grid));
            let n = (side as i32) << 12;
            for _ in 0..20_000 {
                crate::grid::noise(&mut x);
                let p = [x % n as u32, (x >> 7) % n as u32, (x >> 14) % n as u32].map(|c| c as i32);
                let level = x % 5;
                let dir = normalize3([x >> 5, x >> 9, x >> 13].map(|c| (c % 8192) as i32 - 4096));
                let f = Facing {
                    opacity_only: x.is_multiple_of(3),
                    ..facing(dir, x.is_multiple_of(2))
                };
                // A cone that keeps opacity alone: the twin reads no colour, the fast path
                // reads it and nobody uses it.
                let seen = |s: [i32; 4]| match f.opacity_only {
                    true => [0, 0, 0, s[3]],
                    false => s,
                };
                assert_eq!(
                    twin.sample_level(level, &f, p),
                    seen(fast.sample_level(level, &f, p)),
                    "level {level} {f:?} at {p:?}"
                );
                let lq8 = (x >> 3) as i32 % (5 * 256);
                assert_eq!(
                    sample_grid(&twin, lq8, &f, p),
                    seen(sample_grid(&fast, lq8, &f, p))
                );
            }
        }
    }

    /// A texel holding a wall one voxel thick across x: opaque to a cone travelling along x,
    /// an eighth opaque edge on (along y and z). A cone at 45° between x and y reads it half
    /// opaque with the linear blend, whole with the occluding one; a texel whose faces agree
    /// reads the same either way.
    #[test]
    fn the_occluding_blend_reads_a_thin_wall_whole() {
        use conetrace_shared::fixed::pack_rgba16;
        let face_on = pack_rgba16([ONE as u32, 0, 0, ONE as u32]);
        let edge_on = pack_rgba16([ONE as u32 / 8, 0, 0, ONE as u32 / 8]);
        let wall = [face_on, face_on, edge_on, edge_on, edge_on, edge_on];
        let dir = normalize3([-ONE, ONE, 0]);
        let linear = blend_faces(&wall, &facing(dir, false));
        let occluding = blend_faces(&wall, &facing(dir, true));
        assert!((linear[3] - 9 * ONE / 16).abs() < 8, "linear: {linear:?}");
        assert_eq!(occluding, [ONE, 0, 0, ONE]);
        let fog = [pack_rgba16([100, 200, 300, 400]); 6];
        assert_eq!(
            blend_faces(&fog, &facing(dir, true)),
            blend_faces(&fog, &facing(dir, false))
        );
    }

    /// Facing weights sum to exactly 1.0 and pick the face the cone travels along.
    #[test]
    fn facing_weights_sum_to_one() {
        let f = facing([0, -ONE, 0], false);
        assert_eq!(f.face, [0, 3, 4]);
        assert_eq!(f.weight, [0, ONE, 0]);
        let mut x = 0x0bad_cafeu32;
        for _ in 0..1000 {
            crate::grid::noise(&mut x);
            let dir = normalize3([x, x >> 11, x >> 21].map(|c| (c % 2048) as i32 - 1024));
            let f = facing(dir, false);
            assert_eq!(f.weight.iter().sum::<i32>(), ONE, "{dir:?}");
            assert!(f.weight.iter().all(|&w| w >= 0));
        }
    }
}
