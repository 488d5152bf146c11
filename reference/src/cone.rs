//! Cone tracing through the mip levels, with sampling done by hand (hardware filtering never
//! matches across devices): trilinear within a level, linear between two levels.
//!
//! A cone of aperture `a` (diameter per unit distance, `2·tan(half-angle)`) at distance `t`
//! has diameter `d = max(1 voxel, a·t)` and samples level `log2(d)` (fractional, `Q8`), so one
//! texel of that level spans the cone. Samples are `Q12` premultiplied RGBA, accumulated front
//! to back: `acc += (1 - acc.a) · sample`. The next sample lies `max(1/2 voxel, step·d)` on.
//! A cone stops when `acc.a >= OPAQUE`, beyond its maximum distance, or outside the volume.

use conetrace_shared::fixed::{add3, log2_q8, mul12, mul_shr, scale_wide, ONE};
use conetrace_shared::prepare::FrameParams;

use crate::grid::{voxel_index, VoxelGrid};

pub use conetrace_shared::fixed::OPAQUE;

/// Premultiplied RGBA in `Q12`.
pub type Rgba = [i32; 4];

/// The four 8-bit channels of a packed RGBA8 value.
#[inline(always)]
fn unpack(v: u32) -> [i32; 4] {
    [
        (v & 0xff) as i32,
        ((v >> 8) & 0xff) as i32,
        ((v >> 16) & 0xff) as i32,
        (v >> 24) as i32,
    ]
}

/// Texel `(x, y, z)` of a level, packed; outside the level, transparent black. (The WGSL
/// twin unpacks it here; the CPU unpacks after the empty-footprint test below.)
#[inline(always)]
fn texel(level: &[u32], side: i32, x: i32, y: i32, z: i32) -> u32 {
    if x < 0 || y < 0 || z < 0 || x >= side || y >= side || z >= side {
        return 0;
    }
    level[voxel_index(side as u32, x as u32, y as u32, z as u32)]
}

/// `a·(256 - f) + b·f` per channel from `FIRST` on (the others stay 0), then `>> shift`.
#[inline(always)]
fn lerp8<const FIRST: usize>(a: [i32; 4], b: [i32; 4], f: i32, shift: u32) -> [i32; 4] {
    let g = 256 - f;
    let mut out = [0; 4];
    for c in FIRST..4 {
        out[c] = (a[c] * g + b[c] * f) >> shift;
    }
    out
}

/// Trilinear sample of integer `level` at grid position `p` (`Q12`, level-0 voxel units).
/// Weights are 8-bit; the result is the channel value times 256, in `0..=255·256`. Channels
/// below `FIRST` are left 0 (`FIRST = 3`: alpha only, for shadow cones; the WGSL twin always
/// samples all four, with the same alpha).
pub fn sample_level<const FIRST: usize>(grid: &VoxelGrid, level: u32, p: [i32; 3]) -> [i32; 4] {
    let side = grid.side(level as usize) as i32;
    let data = &grid.levels[level as usize];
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
    // The eight texels, two per (y, z) row. Inside the level they are read directly (the same
    // values `texel` returns; the WGSL twin checks each texel).
    let mut packed = [0u32; 8];
    let interior = i.iter().all(|&c| c >= 0 && c + 1 < side);
    for k in 0..4 {
        let (dy, dz) = ((k & 1) as i32, (k >> 1) as i32);
        if interior {
            let at = voxel_index(
                side as u32,
                i[0] as u32,
                (i[1] + dy) as u32,
                (i[2] + dz) as u32,
            );
            packed[2 * k] = data[at];
            packed[2 * k + 1] = data[at + 1];
        } else {
            packed[2 * k] = texel(data, side, i[0], i[1] + dy, i[2] + dz);
            packed[2 * k + 1] = texel(data, side, i[0] + 1, i[1] + dy, i[2] + dz);
        }
    }
    // An empty footprint interpolates to exactly zero: skip the arithmetic (empty space is
    // about half of all samples).
    if packed.iter().fold(0, |a, &v| a | v) == 0 {
        return [0; 4];
    }
    let mut yz = [[0; 4]; 4];
    for (k, row) in yz.iter_mut().enumerate() {
        *row = lerp8::<FIRST>(unpack(packed[2 * k]), unpack(packed[2 * k + 1]), f[0], 0);
    }
    let z0 = lerp8::<FIRST>(yz[0], yz[1], f[1], 8);
    let z1 = lerp8::<FIRST>(yz[2], yz[3], f[1], 8);
    lerp8::<FIRST>(z0, z1, f[2], 8)
}

/// Quadrilinear sample at fractional level `level_q8` (`Q8`), in `Q12` (255 → 4096), of the
/// channels from `FIRST` on.
pub fn sample_grid<const FIRST: usize>(grid: &VoxelGrid, level_q8: i32, p: [i32; 3]) -> Rgba {
    let last = grid.levels.len() as i32 - 1;
    let lv = level_q8.clamp(0, last * 256);
    let l0 = lv >> 8;
    let f = lv & 255;
    let s0 = sample_level::<FIRST>(grid, l0 as u32, p);
    let mut s = s0;
    if f != 0 {
        let s1 = sample_level::<FIRST>(grid, (l0 + 1) as u32, p);
        for c in 0..4 {
            s[c] = s0[c] + (((s1[c] - s0[c]) * f) >> 8);
        }
    }
    for v in s.iter_mut() {
        *v = (*v + (*v >> 8) + 8) >> 4;
    }
    s
}

/// Whether a grid position lies inside the volume.
fn in_volume(p: &FrameParams, q: [i32; 3]) -> bool {
    let max = (p.resolution as i32) << 12;
    q.iter().all(|&c| c >= 0 && c < max)
}

/// Traces one cone from `origin` along the unit vector `dir` (both `Q12`) for at most
/// `max_distance` voxels (`Q12`). With `occlusion_only`, colour is not sampled (shadow cones).
pub fn trace_cone(
    grid: &VoxelGrid,
    p: &FrameParams,
    origin: [i32; 3],
    dir: [i32; 3],
    aperture: i32,
    max_distance: i32,
    occlusion_only: bool,
) -> Rgba {
    let mut acc = [0; 4];
    let mut t = 0;
    while t < max_distance && acc[3] < OPAQUE {
        let q = add3(origin, scale_wide(dir, t));
        if !in_volume(p, q) {
            break;
        }
        let diameter = mul_shr(aperture, t, 12).max(ONE);
        let level = log2_q8(diameter);
        let s = if occlusion_only {
            sample_grid::<3>(grid, level, q)
        } else {
            sample_grid::<0>(grid, level, q)
        };
        let free = ONE - acc[3];
        if !occlusion_only {
            for c in 0..3 {
                acc[c] += mul12(free, s[c]);
            }
        }
        acc[3] += mul12(free, s[3]);
        t += mul_shr(diameter, p.cone_step, 12).max(ONE / 2);
    }
    acc
}
