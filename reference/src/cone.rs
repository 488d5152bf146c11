//! Cone tracing through the mip levels, with sampling done by hand (hardware filtering never
//! matches across devices): trilinear within a level, linear between two levels.
//!
//! A cone of aperture `a` (diameter per unit distance, `2·tan(half-angle)`) at distance `t`
//! has diameter `d = max(1 voxel, a·t)` and samples level `log2(d)` (fractional, `Q8`), so one
//! texel of that level spans the cone. Samples are `Q12` premultiplied RGBA (the voxels'
//! `RGBA16` channels are `Q12` already; each lerp keeps `Q12`, flooring), accumulated front
//! to back: `acc += (1 - acc.a) · sample`. The next sample lies `max(1/2 voxel, step·d)` on.
//! Each sample's opacity is corrected for the step length (`cones::opacity_scale`), so that
//! the opacity a cone accumulates through a region does not depend on `cone_step`.
//! A cone stops when `acc.a >= OPAQUE`, beyond its maximum distance, or outside the volume;
//! its last sample then lies at its maximum distance or on the volume's edge (clamped there),
//! where its steps would have jumped past a wall (a shadow cone's end is short of its light
//! and takes none).
//!
//! In an anisotropic grid, each texel above level 0 is read as the blend of the three
//! directional values the cone faces (by the sign of each component of its direction),
//! weighted by the squared components ([`Facing`], [`blend_faces`]), and then interpolated.
//!
//! Both skip a sample whose footprint is empty (it interpolates to exactly zero), take each
//! aperture's steps from a table computed once per frame ([`ConeSchedule`]) and weigh a
//! one-sided grid's level-0 texels by their sides ([`side_weight`]). Two ways to read the
//! grid implement [`ConeTracing`]: [`TwinGrid`] transcribes `cone.wgsl` (the footprint bits
//! of `footprints.rs`, texel reads bounds-checked only on the border, `log2_q8` by its loop,
//! step positions from `scale_unit`); [`TracedGrid`](crate::traced_grid::TracedGrid), the
//! fast path in `traced_grid.rs`, reads a zero-bordered copy without checks, with a flag byte
//! per footprint beside it, and reads `log2_q8` from its table. The tests hold the two
//! byte-equal.

use conetrace_shared::cones::{step_at, step_table, step_with};
use conetrace_shared::fixed::{
    add3, channel16, cross12, dot12, log2_q8, mul12, mul_shr, mul_unit, normalize3, scale_unit, ONE,
};
use conetrace_shared::types::{FrameParams, DIFFUSE_CONES};

use crate::footprints::Footprints;
use crate::grid::{voxel_index, VoxelGrid};
use crate::mips::weighted;
use conetrace_shared::sides::face_weight;

pub use conetrace_shared::fixed::OPAQUE;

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
    /// `fixed::log2_q8` (a level), computed or read from its table.
    fn log2_q8(&self, x: i32) -> i32;
}

/// The grid as `cone.wgsl` reads it: the footprint bits first, then the eight texels from one
/// index where the footprint lies inside the level, each through a bounds check (zero
/// outside) where it touches the level's border.
pub struct TwinGrid<'a> {
    grid: &'a VoxelGrid,
    footprints: Footprints,
}

impl<'a> TwinGrid<'a> {
    pub fn new(grid: &'a VoxelGrid) -> Self {
        TwinGrid {
            grid,
            footprints: Footprints::new(grid),
        }
    }
}

/// The four channels of an `RGBA16` value.
#[inline(always)]
fn channels(v: u64) -> [i32; 4] {
    [0, 1, 2, 3].map(|c| channel16(v, c) as i32)
}

/// One texel of an anisotropic level as a cone of `facing` sees it, from `faces`, its six
/// values: `Σ weight·value >> 12` per channel (weights sum to 1.0 and channels are below 2^16,
/// so the sums stay below 2^28); a zero weight reads nothing.
#[inline(always)]
pub fn blend_faces(faces: &[u64], facing: &Facing) -> [i32; 4] {
    let mut sum = [0; 4];
    for a in 0..3 {
        let w = facing.weight[a];
        if w != 0 {
            let v = channels(faces[facing.face[a] as usize]);
            for c in 0..4 {
                sum[c] += w * v[c];
            }
        }
    }
    sum.map(|v| v >> 12)
}

/// A voxel's value as a cone of `facing` sees it, from its `values` (one, or six faces).
#[inline(always)]
pub fn voxel_value(values: &[u64], facing: &Facing) -> [i32; 4] {
    if values.len() == 1 {
        channels(values[0])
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
            return channels(weighted(values[0], weight));
        }
        voxel_value(values, facing)
    }

    /// Twin of `texel`: texel `(x, y, z)` of `level`, zero outside it.
    fn texel(&self, level: u32, facing: &Facing, x: i32, y: i32, z: i32) -> [i32; 4] {
        let side = self.grid.side(level as usize) as i32;
        if x < 0 || y < 0 || z < 0 || x >= side || y >= side || z >= side {
            return [0; 4];
        }
        let voxel = voxel_index(side as u32, x as u32, y as u32, z as u32);
        self.voxel_texel(level, facing, voxel)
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
        // A footprint inside the level: its texels at fixed offsets from one index.
        let inside = i.iter().all(|&c| c >= 0 && c < side - 1);
        let base = match inside {
            true => voxel_index(side as u32, i[0] as u32, i[1] as u32, i[2] as u32),
            false => 0,
        };
        let yz: [[i32; 4]; 4] = std::array::from_fn(|k| {
            let (dy, dz) = ((k & 1) as i32, (k >> 1) as i32);
            let (a, b) = if inside {
                let voxel = base + ((dy + side * dz) * side) as usize;
                let a = self.voxel_texel(level, facing, voxel);
                (a, self.voxel_texel(level, facing, voxel + 1))
            } else {
                let a = self.texel(level, facing, i[0], i[1] + dy, i[2] + dz);
                (a, self.texel(level, facing, i[0] + 1, i[1] + dy, i[2] + dz))
            };
            lerp8(a, b, f[0])
        });
        let z0 = lerp8(yz[0], yz[1], f[1]);
        let z1 = lerp8(yz[2], yz[3], f[1]);
        lerp8(z0, z1, f[2])
    }

    fn position(&self, origin: [i32; 3], dir: [i32; 3], t: i32) -> [i32; 3] {
        add3(origin, scale_unit(dir, t))
    }

    fn log2_q8(&self, x: i32) -> i32 {
        log2_q8(x)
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
}

/// The [`Facing`] of a cone along the unit vector `dir`.
pub fn facing(dir: [i32; 3]) -> Facing {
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
    Facing { face, weight }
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

/// Whether a grid position lies inside the volume.
fn in_volume(p: &FrameParams, q: [i32; 3]) -> bool {
    let max = (p.resolution as i32) << 12;
    q.iter().all(|&c| c >= 0 && c < max)
}

/// The steps of one aperture, `(level, next t)` from `t = 0` (`step_table`, the table
/// `cone.wgsl` reads too); beyond the table (a zero direction) each step is computed as it
/// comes. Beside them, the frame's opacity correction for the step length
/// (`Prepared::opacity_scale`).
pub struct ConeSchedule<'a> {
    aperture: i32,
    cone_step: i32,
    steps: Vec<(i32, i32)>,
    opacity_scale: &'a [u32],
}

impl<'a> ConeSchedule<'a> {
    pub fn new(p: &FrameParams, aperture: i32, opacity_scale: &'a [u32]) -> Self {
        ConeSchedule {
            aperture,
            cone_step: p.cone_step,
            steps: step_table(p, aperture),
            opacity_scale,
        }
    }

    /// Step number `k`, at distance `t`.
    #[inline(always)]
    fn step(&self, k: usize, t: i32) -> (i32, i32) {
        match self.steps.get(k) {
            Some(&step) => step,
            None => step_at(self.aperture, self.cone_step, t),
        }
    }

    /// The step of a cone of this aperture at distance `t`, its level by `log2`.
    #[inline(always)]
    fn step_by(&self, log2: impl Fn(i32) -> i32, t: i32) -> (i32, i32) {
        step_with(log2, self.aperture, self.cone_step, t)
    }
}

/// What a cone gathers and how it runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ConeKind {
    /// Radiance and opacity along a straight cone (specular and refraction cones).
    Radiance,
    /// Radiance and opacity, each sample lifted off the surface with unit normal `n` (`Q12`)
    /// that the cone leaves: by as much as the cone's diameter there exceeds the sample's
    /// height above that surface, so that the trilinear footprint (one texel, about one
    /// diameter, either side) does not reach back into the surface's own voxels. Without it a
    /// wide cone occludes itself a little at every step, and more so the more steps a finer
    /// grid takes to cover the same distance.
    Diffuse { n: [i32; 3] },
    /// Opacity only, as a double cone: past half way it narrows again, so that it ends in the
    /// point light as a point and the surfaces around the light do not shadow it.
    Shadow,
}

/// Traces one cone of `kind` from `origin` along the unit vector `dir` (both `Q12`) for at
/// most `max_distance` voxels (`Q12`).
pub fn trace_cone<G: ConeTracing>(
    grid: &G,
    p: &FrameParams,
    origin: [i32; 3],
    dir: [i32; 3],
    cone: &ConeSchedule<'_>,
    max_distance: i32,
    kind: ConeKind,
) -> Rgba {
    let shadow = kind == ConeKind::Shadow;
    let mut acc = [0; 4];
    let mut t = 0;
    let mut k = 0;
    let facing = facing(dir);
    // The last step, at the cone's end: see below.
    let mut ending = false;
    while (t < max_distance || ending) && acc[3] < OPAQUE {
        let mut q = grid.position(origin, dir, t);
        let mut coarsest = i32::MAX;
        if let ConeKind::Diffuse { n } = kind {
            // How far the diameter here exceeds the sample's height above the surface.
            let diameter = mul_shr(cone.aperture, t, 12).max(ONE);
            let height = p.cone_start + mul_unit(dot12(n, dir), t);
            let lift = (diameter - height).max(0);
            // Never out of the volume, where the cone would end: surfaces facing the volume's
            // open side (a box's front face) came out black.
            let lifted = add3(q, scale_unit(n, lift));
            let above = if in_volume(p, lifted) {
                q = lifted;
                height + lift
            } else {
                height
            };
            // No texel wider than the cap's fraction of the sample's height.
            if p.diffuse_level_cap < ONE {
                coarsest = grid.log2_q8(mul_unit(p.diffuse_level_cap, above).max(ONE));
            }
        }
        // A cone that steps out of the volume takes its last sample on the volume's edge,
        // beside the walls of a room that fills the volume; the steps, half a diameter
        // long, had jumped past them (a floor's cone toward a side wall ended 60-70% opaque).
        let leaving = !in_volume(p, q);
        if leaving {
            if t == 0 {
                break;
            }
            q = q.map(|c| c.clamp(0, ((p.resolution as i32) << 12) - 1));
        }
        let (level, next) = if ending {
            cone.step_by(|x| grid.log2_q8(x), t)
        } else if shadow && 2 * t > max_distance {
            // The step of a cone as wide as this one's remaining length.
            let rest = max_distance - t;
            let (level, after) = cone.step_by(|x| grid.log2_q8(x), rest);
            (level, t + (after - rest))
        } else {
            cone.step(k, t)
        };
        let sample = sample_grid(grid, level.min(coarsest), &facing, q);
        // Opacity is per `OPACITY_LENGTH` of travel; this step covers `cone_step` of a texel.
        let scale = cone.opacity_scale[sample[3].clamp(0, ONE) as usize] as i32;
        let s = sample.map(|v| mul12(v, scale));
        let free = ONE - acc[3];
        if !shadow {
            for c in 0..3 {
                acc[c] += mul12(free, s[c]);
            }
        }
        acc[3] += mul12(free, s[3]);
        if leaving || ending {
            break;
        }
        t = next;
        k += 1;
        // Likewise a radiance or diffuse cone whose steps overshoot its maximum distance
        // samples once more at that distance (a shadow cone ends short of its light).
        if t >= max_distance && !shadow {
            t = max_distance;
            ending = true;
        }
    }
    acc
}

/// A tangent frame `(t, b)` around the unit normal `n`, from a fixed helper axis.
pub fn tangent_frame(n: [i32; 3]) -> ([i32; 3], [i32; 3]) {
    let helper = if n[0].abs() < ONE * 9 / 10 {
        [ONE, 0, 0]
    } else {
        [0, ONE, 0]
    };
    let t = normalize3(cross12(helper, n));
    let b = cross12(n, t);
    (t, b)
}

/// Indirect diffuse radiance (`Q12` RGB, before albedo) and occlusion (`Q12`) from the 9
/// cosine-weighted diffuse cones around the unit normal `n`: a pixel's, or in a later bounce
/// a voxel fragment's.
pub fn diffuse_cones<G: ConeTracing>(
    grid: &G,
    p: &FrameParams,
    cone: &ConeSchedule<'_>,
    origin: [i32; 3],
    n: [i32; 3],
) -> ([i32; 3], i32) {
    let (t, b) = tangent_frame(n);
    let mut radiance = [0; 3];
    let mut occlusion = 0;
    for k in 0..DIFFUSE_CONES {
        let d = p.diffuse_dirs[k];
        let dir = normalize3(
            [0, 1, 2].map(|c| mul12(t[c], d[0]) + mul12(b[c], d[1]) + mul12(n[c], d[2])),
        );
        let diffuse = ConeKind::Diffuse { n };
        let r = trace_cone(grid, p, origin, dir, cone, p.cone_max_distance, diffuse);
        let w = p.diffuse_weights[k];
        for c in 0..3 {
            radiance[c] += mul12(w, r[c]);
        }
        occlusion += mul12(w, r[3]);
    }
    (radiance, occlusion)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::traced_grid::TracedGrid;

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
                let f = facing(dir);
                assert_eq!(
                    twin.sample_level(level, &f, p),
                    fast.sample_level(level, &f, p),
                    "level {level} {f:?} at {p:?}"
                );
                let lq8 = (x >> 3) as i32 % (5 * 256);
                assert_eq!(
                    sample_grid(&twin, lq8, &f, p),
                    sample_grid(&fast, lq8, &f, p)
                );
            }
        }
    }

    /// Facing weights sum to exactly 1.0 and pick the face the cone travels along.
    #[test]
    fn facing_weights_sum_to_one() {
        let f = facing([0, -ONE, 0]);
        assert_eq!(f.face, [0, 3, 4]);
        assert_eq!(f.weight, [0, ONE, 0]);
        let mut x = 0x0bad_cafeu32;
        for _ in 0..1000 {
            crate::grid::noise(&mut x);
            let dir = normalize3([x, x >> 11, x >> 21].map(|c| (c % 2048) as i32 - 1024));
            let f = facing(dir);
            assert_eq!(f.weight.iter().sum::<i32>(), ONE, "{dir:?}");
            assert!(f.weight.iter().all(|&w| w >= 0));
        }
    }

    /// Through a uniform fog the opacity a cone accumulates over a distance is the same for
    /// every `cone_step` (within rounding), and the one `OPACITY_LENGTH` defines.
    #[test]
    fn accumulated_opacity_does_not_depend_on_the_step() {
        use conetrace_shared::cones::{opacity_scale, OPACITY_LENGTH};
        use conetrace_shared::fixed::pack_rgba16;
        let side = 32u32;
        let fog = pack_rgba16([0, 0, 0, 410]);
        let grid = VoxelGrid {
            resolution: side,
            anisotropic: false,
            levels: crate::mips::build_mips(vec![fog; side.pow(3) as usize], side, false),
            sides: Vec::new(),
        };
        let alpha = 410.0 / ONE as f64;
        let distance = 8.0;
        let expected = 1.0 - (1.0 - alpha).powf(distance / OPACITY_LENGTH);
        for cone_step in [0.5f32, 1.0, 2.0] {
            let p = FrameParams {
                cone_step: (cone_step * ONE as f32) as i32,
                ..crate::fragments::tests::params(side, conetrace_shared::VoxelizeMode::Surface)
            };
            let scale = opacity_scale(cone_step);
            let fast = TracedGrid::new(&grid);
            let cone = ConeSchedule::new(&p, 0, &scale);
            let origin = [4 << 12, 16 << 12, 16 << 12];
            let acc = trace_cone(
                &fast,
                &p,
                origin,
                [ONE, 0, 0],
                &cone,
                8 << 12,
                ConeKind::Shadow,
            );
            let got = acc[3] as f64 / ONE as f64;
            assert!(
                (got - expected).abs() < 0.01,
                "cone_step {cone_step}: {got} vs {expected}"
            );
        }
    }

    /// An anisotropic grid of `side³` voxels, `wall` where `at(index)` says and empty elsewhere.
    fn grid_with(side: u32, wall: u64, at: impl Fn(u32) -> bool) -> VoxelGrid {
        let level0 = (0..side.pow(3))
            .map(|i| if at(i) { wall } else { 0 })
            .collect();
        VoxelGrid {
            resolution: side,
            anisotropic: true,
            levels: crate::mips::build_mips(level0, side, true),
            sides: Vec::new(),
        }
    }

    /// Past 128 voxels from its surface a diffuse cone's height above it, `t·cos`, no longer
    /// fits a plain `Q12` product: it wrapped, the lift and the level cap went wild, and at
    /// 256³ and finer the cones that had come that far read the wrong level (0) and stepped
    /// over the walls ahead. One crossing a 256³ grid along its normal reads a wall 200
    /// voxels away whole.
    #[test]
    fn a_diffuse_cone_knows_its_height_past_128_voxels() {
        use conetrace_shared::cones::opacity_scale;
        use conetrace_shared::fixed::pack_rgba16;
        let side = 256u32;
        let wall = pack_rgba16([ONE as u32; 4]);
        let grid = grid_with(side, wall, |i| i / (side * side) == 200);
        let p = FrameParams {
            cone_max_distance: (side as i32) << 12,
            ..crate::fragments::tests::params(side, conetrace_shared::VoxelizeMode::Surface)
        };
        let scale = opacity_scale(0.5);
        let cone = ConeSchedule::new(&p, p.diffuse_aperture, &scale);
        let n = [0, 0, ONE];
        let origin = [128 << 12, 128 << 12, (3 << 12) + p.cone_start];
        let diffuse = ConeKind::Diffuse { n };
        let acc = trace_cone(
            &TwinGrid::new(&grid),
            &p,
            origin,
            n,
            &cone,
            p.cone_max_distance,
            diffuse,
        );
        let opacity = acc[3] as f64 / ONE as f64;
        assert!(opacity > 0.9, "the wall 197 voxels ahead: {opacity}");
    }

    /// A wall near the volume's edge (a room that fills the volume) is read whole by a cone
    /// whose steps, half a diameter long, jump past it: the last sample lies on the edge.
    /// Likewise a wall at a cone's maximum distance.
    #[test]
    fn a_cone_reads_the_wall_at_its_end() {
        use conetrace_shared::cones::opacity_scale;
        use conetrace_shared::fixed::pack_rgba16;
        let side = 64u32;
        let wall = pack_rgba16([ONE as u32; 4]);
        let up = normalize3([-ONE, ONE, 0]);
        // Measured: 0.82 and 0.91 (before the last samples 0.77 and 0.63).
        let cases = [(2, [30, 4], up, 128), (40, [10, 32], [ONE, 0, 0], 30)];
        for (wall_x, [x, y], dir, max_distance) in cases {
            let grid = grid_with(side, wall, |i| i % side == wall_x);
            let p = crate::fragments::tests::params(side, conetrace_shared::VoxelizeMode::Surface);
            let scale = opacity_scale(0.5);
            let cone = ConeSchedule::new(&p, p.diffuse_aperture, &scale);
            let origin = [x << 12, y << 12, 32 << 12];
            let acc = trace_cone(
                &TracedGrid::new(&grid),
                &p,
                origin,
                dir,
                &cone,
                max_distance << 12,
                ConeKind::Radiance,
            );
            let opacity = acc[3] as f64 / ONE as f64;
            assert!(opacity > 0.8, "the wall at x = {wall_x}: {opacity}");
        }
    }

    /// A diffuse cone leaving an opaque wall along its normal, through empty space, should see
    /// nothing: uncapped (1.0) its samples read so much of the wall it leaves that it ends
    /// mostly opaque; capped at 2/3 (the default) the lower level of each sample no longer
    /// reaches the wall.
    #[test]
    fn the_level_cap_keeps_a_diffuse_cone_off_its_own_wall() {
        use conetrace_shared::cones::opacity_scale;
        use conetrace_shared::fixed::pack_rgba16;
        let side = 64u32;
        let wall = pack_rgba16([0, 0, 0, ONE as u32]);
        let grid = grid_with(side, wall, |i| i / (side * side) == 2);
        let base = crate::fragments::tests::params(side, conetrace_shared::VoxelizeMode::Surface);
        let fast = TracedGrid::new(&grid);
        let scale = opacity_scale(0.5);
        let mut opacity = [0.0; 2];
        for (out, cap) in opacity.iter_mut().zip([1.0, 2.0 / 3.0]) {
            let mut p = base.clone();
            p.diffuse_level_cap = (cap * ONE as f64).round() as i32;
            let cone = ConeSchedule::new(&p, p.diffuse_aperture, &scale);
            let n = [0, 0, ONE];
            // The wall's far face is z = 3 voxels; the cone leaves from cone_start above it.
            let origin = [32 << 12, 32 << 12, (3 << 12) + p.cone_start];
            let diffuse = ConeKind::Diffuse { n };
            let acc = trace_cone(&fast, &p, origin, n, &cone, 48 << 12, diffuse);
            *out = acc[3] as f64 / ONE as f64;
        }
        let [footprint, capped] = opacity;
        // Measured: 0.92 and 0.36 (the rest is the quadrilinear blend's coarser level; 0.85
        // and 0.27 before the cone's last sample at its end, 48 voxels out).
        assert!(
            footprint > 0.6,
            "the wall shows through uncapped: {footprint}"
        );
        assert!(capped < 0.45, "capped at 2/3: {capped}");
    }
}
