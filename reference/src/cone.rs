//! Cone tracing through the mip levels: each cone's steps, what it gathers, and the nine
//! diffuse cones of a surface point. How one sample reads the grid is `sampler.rs`.
//!
//! A cone of aperture `a` (diameter per unit distance, `2·tan(half-angle)`) at distance `t`
//! has diameter `d = max(1 voxel, a·t)` and samples level `log2(d)` (fractional, `Q8`), so one
//! texel of that level spans the cone. Samples are `Q12` premultiplied RGBA, accumulated front
//! to back: `acc += (1 - acc.a) · sample`. The next sample lies `max(1/2 voxel, step·d)` on;
//! each aperture's steps come from a table computed once per frame ([`ConeSchedule`]).
//! Each sample's opacity is corrected for the step length (`cones::opacity_scale`), so that
//! the opacity a cone accumulates through a region does not depend on `cone_step`.
//! A cone stops when `acc.a >= OPAQUE`, beyond its maximum distance, or outside the volume;
//! its last sample then lies at its maximum distance or on the volume's edge (clamped there),
//! where its steps would have jumped past a wall (a shadow cone's end is short of its light
//! and takes none). A shadow or radiance cone passes the steps whose samples would read no
//! farther than the empty space around them (`empty_space.rs`) without sampling them: they
//! would add nothing. Twin: `gpu/shader/cone.wgsl`.

use conetrace_shared::cones::{step_at, step_table};
use conetrace_shared::fixed::{
    add3, cross12, dot12, mul12, mul_shr, mul_unit, normalize3, scale_unit, sub3, ONE,
};
use conetrace_shared::log2::log2_q8;
use conetrace_shared::types::{flags, FrameParams, DIFFUSE_CONES};

use crate::empty_space::{sample_reach, SKIP_MARGIN};
use crate::sampler::{facing, lerp8, sample_grid, ConeTracing, Facing, Rgba};

pub use conetrace_shared::fixed::OPAQUE;

/// Whether a grid position lies inside the volume.
fn in_volume(p: &FrameParams, q: [i32; 3]) -> bool {
    let max = (p.resolution as i32) << 12;
    q.iter().all(|&c| c >= 0 && c < max)
}

/// `q` clamped into the volume, axis by axis.
#[inline(always)]
fn into_volume(p: &FrameParams, q: [i32; 3]) -> [i32; 3] {
    q.map(|c| c.clamp(0, ((p.resolution as i32) << 12) - 1))
}

/// The steps of one aperture, `(level, next t)` from `t = 0` (`step_table`, the table
/// `cone.wgsl` reads too); a cone's last step, at its maximum distance, is computed as it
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
            steps: step_table(p, aperture).steps,
            opacity_scale,
        }
    }

    /// The step (level, next t) of a cone at step number `k`, distance `t`: the table's (no
    /// cone runs past it: `step_table` says why); the last, at the cone's end, computed; and
    /// past half way a shadow cone's of `max_distance`, that of a cone as wide as the
    /// remaining length.
    #[inline(always)]
    fn step(&self, k: usize, t: i32, ending: bool, shadow: Option<i32>) -> (i32, i32) {
        if ending {
            return step_at(self.aperture, self.cone_step, t);
        }
        match shadow {
            Some(max_distance) if 2 * t > max_distance => {
                let rest = max_distance - t;
                let (level, after) = step_at(self.aperture, self.cone_step, rest);
                (level, t + (after - rest))
            }
            _ => self.steps[k],
        }
    }
}

/// The last sample of a cone whose axis leaves the volume between the step before (its
/// axis's point inside, its sample's position and level) and this one (`out`, the same):
/// where the samples' path meets the step's share inside, that share (`Q8`, by the first axis
/// the cone's axis leaves along) and the level there.
#[inline(always)]
fn exit_sample(
    p: &FrameParams,
    (last_axis, last_q, last_level): ([i32; 3], [i32; 3], i32),
    (axis, q, level): ([i32; 3], [i32; 3], i32),
) -> ([i32; 3], i32, i32) {
    let edge = into_volume(p, axis);
    let mut inside = 256;
    for a in 0..3 {
        // Both differences are below 2^21 (a step inside a volume of 512 voxels), so the
        // shifted one fits an i32.
        if edge[a] != axis[a] {
            inside = inside.min(((edge[a] - last_axis[a]) << 8) / (axis[a] - last_axis[a]));
        }
    }
    let at = into_volume(p, lerp8(last_q, q, inside));
    (
        at,
        last_level + (((level - last_level) * inside) >> 8),
        inside,
    )
}

/// How far `q`, inside the volume, is from its edge (`Q12`, the nearest axis).
#[inline(always)]
fn inside_by(p: &FrameParams, q: [i32; 3]) -> i32 {
    let max = ((p.resolution as i32) << 12) - 1;
    q.iter().map(|&c| c.min(max - c)).min().unwrap_or(0)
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
///
/// Inlined into each caller, which passes one `kind`: compiled for that kind alone, the loop
/// loses the others' branches and keeps its values in registers (the CPU frame's diffuse
/// cones 17% faster than through one copy for every kind).
#[inline(always)]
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
    // A shadow cone's end, where its steps narrow again (`ConeSchedule::step`).
    let shadow_end = shadow.then_some(max_distance);
    // Diffuse cones grow too fast to pass any empty space (their samples read three texels of
    // a level as wide as their height above the surface), and are lifted off it.
    let skips = !matches!(kind, ConeKind::Diffuse { .. });
    let levels = grid.levels();
    let mut acc = [0; 4];
    let mut t = 0;
    let mut k = 0;
    let facing = Facing {
        opacity_only: shadow,
        ..facing(dir, p.has(flags::OCCLUDING_FACES))
    };
    // The last step, at the cone's end: see below.
    let mut ending = false;
    // The axis's point, the sample's position and the level of the step before, which a
    // leaving sample starts from.
    let (mut last_axis, mut last_q, mut last_level) = (origin, origin, 0);
    while (t < max_distance || ending) && acc[3] < OPAQUE {
        let axis = grid.position(origin, dir, t);
        let mut q = axis;
        let mut coarsest = i32::MAX;
        if let ConeKind::Diffuse { n } = kind {
            // How far the diameter here exceeds the sample's height above the surface.
            let diameter = mul_shr(cone.aperture, t, 12).max(ONE);
            let height = p.cone_start + mul_unit(dot12(n, dir), t);
            let lift = (diameter - height).max(0);
            // Lifted as far as the volume allows: a lift out of it, where the cone would
            // end, turned surfaces facing the volume's open side (a box's front face) black,
            // and no lift there jumped the sample back by the whole lift.
            q = into_volume(p, add3(axis, scale_unit(n, lift)));
            // The height it is lifted to: less than the lift where the volume stops it (a
            // cap by the whole lift let the front of a box facing the open side read coarse
            // texels along the volume's edge, twice the truth's light); by `mul_unit`, since
            // the lift may pass 128 voxels, where a plain `Q12` product overflows.
            let d = sub3(q, axis);
            let above = height + (0..3).map(|c| mul_unit(n[c], d[c])).sum::<i32>();
            // No texel wider than the cap's fraction of the sample's height.
            if p.diffuse_level_cap < ONE {
                coarsest = log2_q8(mul_unit(p.diffuse_level_cap, above).max(ONE));
            }
        }
        // A cone whose axis steps out of the volume takes its last sample where it leaves, beside
        // the walls of a room that fills the volume (the steps, half a diameter long, had
        // jumped past them: a floor's cone toward a side wall ended 60-70% opaque), weighed
        // by the share of the step that lies inside. A whole sample on the volume's edge
        // moved by a whole step where a surface's cones passed the edge one step sooner: a
        // dark band down the default scene's short box, whose front faces the open side.
        let leaving = !in_volume(p, axis);
        let (mut level, mut next) = cone.step(k, t, ending, shadow_end);
        let mut inside = 256;
        if leaving {
            if t == 0 {
                break;
            }
            (q, level, inside) = exit_sample(p, (last_axis, last_q, last_level), (axis, q, level));
        }
        // Empty space (`empty_space.rs`): a narrow cone's sample that reads nothing adds
        // nothing, nor do those of the steps after it that stay as far inside the room
        // around `q` and inside the volume: pass them without sampling, up to the last.
        let mut empty = false;
        // The step this one ends at: past the empty ones it passes.
        let mut here = t;
        if skips && !leaving && !ending {
            let room = grid.empty_room(q) - SKIP_MARGIN;
            empty = sample_reach(levels, level) <= room;
            if empty {
                let inside = inside_by(p, q) - SKIP_MARGIN;
                let from = t;
                while next < max_distance {
                    let after = cone.step(k + 1, next, false, shadow_end);
                    if next - from > inside || next - from + sample_reach(levels, after.0) > room {
                        break;
                    }
                    k += 1;
                    here = next;
                    (level, next) = after;
                }
            }
        }
        last_axis = if empty {
            grid.position(origin, dir, here)
        } else {
            axis
        };
        last_q = if empty { last_axis } else { q };
        last_level = level;
        if !empty {
            let sample = sample_grid(grid, level.min(coarsest), &facing, q);
            // Opacity is per `OPACITY_LENGTH` of travel; this step covers `cone_step` of a
            // texel.
            let scale = cone.opacity_scale[sample[3].clamp(0, ONE) as usize] as i32;
            // A leaving sample's share of its step, `Q8`.
            let s = sample.map(|v| (mul12(v, scale) * inside) >> 8);
            let free = ONE - acc[3];
            if !shadow {
                for c in 0..3 {
                    acc[c] += mul12(free, s[c]);
                }
            }
            acc[3] += mul12(free, s[3]);
        }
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

/// The directions (unit, `Q12`) of the 9 diffuse cones around the unit normal `n`: the
/// frame's `diffuse_dirs` in `n`'s tangent frame.
pub fn diffuse_directions(p: &FrameParams, n: [i32; 3]) -> [[i32; 3]; DIFFUSE_CONES] {
    let (t, b) = tangent_frame(n);
    p.diffuse_dirs.map(|d| {
        normalize3([0, 1, 2].map(|c| mul12(t[c], d[0]) + mul12(b[c], d[1]) + mul12(n[c], d[2])))
    })
}

/// Indirect diffuse radiance (`Q12` RGB, before albedo) and occlusion (`Q12`) from the 9
/// cosine-weighted diffuse cones around the unit normal `n`: a pixel's, or in a later bounce
/// a voxel fragment's. Cone `k` leaves along `dirs[k]` (`diffuse_directions(p, n)`, which
/// callers may have computed once for many points of one normal) and reads `grids[k]`: one
/// grid for all, or (the fast path) each cone's with the texels of its direction blended
/// beforehand ([`crate::diffuse_blends::DiffuseBlends`]).
pub fn diffuse_cones<G: ConeTracing>(
    (grids, dirs): ([&G; DIFFUSE_CONES], &[[i32; 3]; DIFFUSE_CONES]),
    p: &FrameParams,
    cone: &ConeSchedule<'_>,
    origin: [i32; 3],
    n: [i32; 3],
) -> ([i32; 3], i32) {
    let mut radiance = [0; 3];
    let mut occlusion = 0;
    for (k, &dir) in dirs.iter().enumerate() {
        let w = p.diffuse_weights[k];
        // A slot past `diffuse_cone_count` weighs 0: its cone would add exactly nothing.
        if w == 0 {
            continue;
        }
        let diffuse = ConeKind::Diffuse { n };
        let r = trace_cone(grids[k], p, origin, dir, cone, p.cone_max_distance, diffuse);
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
    use crate::grid::VoxelGrid;
    use crate::sampler::TwinGrid;
    use crate::traced_grid::TracedGrid;

    /// With fewer diffuse cones than slots (`diffuse_cone_count`), the light and occlusion are
    /// the weighted sums of the counted cones alone, in their samples alone (the slots past
    /// them are not traced), and differ from those of all nine.
    #[test]
    fn a_smaller_cone_count_traces_only_its_cones() {
        use conetrace_shared::cones::{diffuse_cones as cone_set, opacity_scale};
        let side = 32u32;
        let grid = crate::grid::sparse_grid(side, 0x5eed_c0de, 7, 30, true);
        let traced = TracedGrid::new(&grid);
        let counted = || Counted {
            inner: &traced,
            skips: true,
            samples: 0.into(),
        };
        let base = crate::fragments::tests::params(side, conetrace_shared::VoxelizeMode::Surface);
        let scale = opacity_scale(0.5);
        let cone = ConeSchedule::new(&base, base.diffuse_aperture, &scale);
        let (origin, n) = ([9 << 12, 3 << 12, 15 << 12], [0, ONE, 0]);
        let with = |count: usize| {
            let (diffuse_dirs, diffuse_weights) = cone_set(60.0, count);
            let p = FrameParams {
                diffuse_dirs,
                diffuse_weights,
                ..base.clone()
            };
            let dirs = diffuse_directions(&p, n);
            let grid = counted();
            let got = diffuse_cones(([&grid; DIFFUSE_CONES], &dirs), &p, &cone, origin, n);
            (p, dirs, got, grid.samples.into_inner())
        };
        let (p, dirs, seven, samples) = with(7);
        let (mut want, one_by_one) = (([0; 3], 0), counted());
        for (k, &dir) in dirs.iter().enumerate().take(7) {
            let kind = ConeKind::Diffuse { n };
            let r = trace_cone(
                &one_by_one,
                &p,
                origin,
                dir,
                &cone,
                p.cone_max_distance,
                kind,
            );
            let w = p.diffuse_weights[k];
            for c in 0..3 {
                want.0[c] += mul12(w, r[c]);
            }
            want.1 += mul12(w, r[3]);
        }
        assert_eq!((seven, samples), (want, one_by_one.samples.into_inner()));
        let (_, _, nine, nine_samples) = with(9);
        assert!(
            seven != nine && samples < nine_samples,
            "{samples} vs {nine_samples}"
        );
    }

    /// An isotropic grid of `side³` voxels, every one of opacity `alpha` (`Q12`) and no light.
    fn fog(side: u32, alpha: u32) -> VoxelGrid {
        let fog = conetrace_shared::fixed::pack_rgba16([0, 0, 0, alpha]);
        VoxelGrid {
            resolution: side,
            anisotropic: false,
            levels: crate::mips::build_mips(vec![fog; side.pow(3) as usize], side, false),
            sides: Vec::new(),
        }
    }

    /// Through a uniform fog the opacity a cone accumulates over a distance is the same for
    /// every `cone_step` (within rounding), and the one `OPACITY_LENGTH` defines.
    #[test]
    fn accumulated_opacity_does_not_depend_on_the_step() {
        use conetrace_shared::cones::{opacity_scale, OPACITY_LENGTH};
        let side = 32u32;
        let grid = fog(side, 410);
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

    /// A cone that leaves the volume gathers what its path inside holds, continuously in
    /// where it starts: through a faint uniform fog toward the volume's open edge, the
    /// opacity it accumulates follows `1 - (1 - a)^(length / OPACITY_LENGTH)` as its origin
    /// slides, without the jump of a whole sample where the step that leaves moves on (a
    /// whole last sample on the edge had added one wherever a step fell just inside it).
    #[test]
    fn a_leaving_cone_gathers_its_path_inside_continuously() {
        use conetrace_shared::cones::{opacity_scale, OPACITY_LENGTH};
        let side = 32u32;
        let grid = fog(side, 41);
        let p = crate::fragments::tests::params(side, conetrace_shared::VoxelizeMode::Surface);
        let scale = opacity_scale(0.5);
        let (traced, twin) = (TracedGrid::new(&grid), TwinGrid::new(&grid));
        // Aperture 0: half-voxel steps at level 0 all the way.
        let cone = ConeSchedule::new(&p, 0, &scale);
        let alpha = 41.0 / ONE as f64;
        // A cone along +x from x (grid Q12) through the middle of the volume.
        fn along_x<G: ConeTracing>(
            grid: &G,
            p: &FrameParams,
            cone: &ConeSchedule<'_>,
            x: i32,
        ) -> Rgba {
            let origin = [x, 16 << 12, 16 << 12];
            trace_cone(
                grid,
                p,
                origin,
                [ONE, 0, 0],
                cone,
                64 << 12,
                ConeKind::Radiance,
            )
        }
        let opacity = |x: i32| {
            let (fast, plain) = (along_x(&traced, &p, &cone, x), along_x(&twin, &p, &cone, x));
            assert_eq!(fast, plain, "the fast path is the twin");
            fast[3]
        };
        // Origins from 20 to 21 voxels, a 32nd of a voxel apart: the path inside is 12 to 11
        // voxels long, and the last step inside moves on twice.
        let got: Vec<i32> = (0..=32)
            .map(|i| opacity((20 << 12) + i * (ONE / 32)))
            .collect();
        for (i, &a) in got.iter().enumerate() {
            let length = 12.0 - i as f64 / 32.0;
            let expected = 1.0 - (1.0 - alpha).powf(length / OPACITY_LENGTH);
            let a = a as f64 / ONE as f64;
            assert!(
                (a - expected).abs() < 0.01,
                "origin {i}/32 past 20: {a} vs {expected}"
            );
        }
        // A 32nd of a voxel less path changes the opacity by 1-3 in 4096: never by a sample.
        let steps: Vec<i32> = got.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
        assert!(steps.iter().all(|&d| d <= 8), "jumps: {steps:?}");
    }

    /// A diffuse cone from a surface that faces the volume's open side gathers continuously
    /// in where it starts: its samples are lifted off the surface as far as the volume
    /// allows. Lifted only where the lift stayed inside, a sample jumped back by the whole
    /// lift where it would have left (bands across `emissive`'s ceiling near the open side).
    #[test]
    fn a_diffuse_cone_by_the_volumes_edge_gathers_continuously() {
        use conetrace_shared::cones::opacity_scale;
        use conetrace_shared::fixed::pack_rgba16;
        let side = 32u32;
        // A faint fog whose light grows toward the volume's +z edge.
        let level0 = (0..side.pow(3))
            .map(|i| pack_rgba16([0, 0, 8 * (i / (side * side)), 41]))
            .collect();
        let grid = VoxelGrid {
            resolution: side,
            anisotropic: false,
            levels: crate::mips::build_mips(level0, side, false),
            sides: Vec::new(),
        };
        let p = crate::fragments::tests::params(side, conetrace_shared::VoxelizeMode::Surface);
        let scale = opacity_scale(0.5);
        let cone = ConeSchedule::new(&p, p.diffuse_aperture, &scale);
        let traced = TracedGrid::new(&grid);
        // The surface faces +z, the cone leaves it 60° off its normal.
        let (n, dir) = ([0, 0, ONE], [3547, 0, 2048]);
        let light = |z: i32| {
            let origin = [8 << 12, 16 << 12, z];
            let acc = trace_cone(
                &traced,
                &p,
                origin,
                dir,
                &cone,
                64 << 12,
                ConeKind::Diffuse { n },
            );
            acc[2]
        };
        // Origins from 24 to 28 voxels deep, a 16th of a voxel apart.
        let got: Vec<i32> = (0..=64)
            .map(|i| light((24 << 12) + i * (ONE / 16)))
            .collect();
        let steps: Vec<i32> = got.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
        let largest = *steps.iter().max().unwrap();
        assert!(got[0] > 0, "{got:?}");
        assert!(largest * 20 <= got[0], "jumps: {steps:?} in {got:?}");
    }

    /// A grid read through `inner`, counting its samples; with `skips` false it reports no
    /// room anywhere, so that no cone passes empty space.
    struct Counted<'a> {
        inner: &'a TracedGrid,
        skips: bool,
        samples: std::sync::atomic::AtomicUsize,
    }

    impl ConeTracing for Counted<'_> {
        fn levels(&self) -> usize {
            self.inner.levels()
        }
        fn sample_level(&self, level: u32, facing: &Facing, p: [i32; 3]) -> [i32; 4] {
            self.samples
                .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            self.inner.sample_level(level, facing, p)
        }
        fn position(&self, origin: [i32; 3], dir: [i32; 3], t: i32) -> [i32; 3] {
            self.inner.position(origin, dir, t)
        }
        fn empty_room(&self, q: [i32; 3]) -> i32 {
            match self.skips {
                true => self.inner.empty_room(q),
                false => 0,
            }
        }
        fn voxel(&self, v: [i32; 3]) -> (u64, u32) {
            self.inner.voxel(v)
        }
    }

    /// Shadow and radiance cones across an empty room to a wall gather the same with the
    /// skips through empty space as without, in a fraction of the samples; a diffuse cone
    /// never skips.
    #[test]
    fn cones_pass_empty_space_without_sampling_it() {
        use conetrace_shared::cones::opacity_scale;
        use conetrace_shared::fixed::pack_rgba16;
        let side = 64u32;
        let wall = pack_rgba16([ONE as u32 / 2, 0, 0, ONE as u32 / 2]);
        let grid = grid_with(side, wall, |i| i % side == 50 || i % side == 2);
        let traced = TracedGrid::new(&grid);
        let p = crate::fragments::tests::params(side, conetrace_shared::VoxelizeMode::Surface);
        let scale = opacity_scale(0.5);
        let dir = normalize3([ONE, ONE / 8, -ONE / 16]);
        let origin = [4 << 12, 30 << 12, 32 << 12];
        let cases = [
            (p.shadow_aperture, 52 << 12, ConeKind::Shadow),
            (p.diffuse_aperture / 8, 60 << 12, ConeKind::Radiance),
            (p.diffuse_aperture, 60 << 12, ConeKind::Diffuse { n: dir }),
        ];
        for (aperture, max_distance, kind) in cases {
            let cone = ConeSchedule::new(&p, aperture, &scale);
            let [skipping, stepping] = [true, false].map(|skips| {
                let grid = Counted {
                    inner: &traced,
                    skips,
                    samples: 0.into(),
                };
                let acc = trace_cone(&grid, &p, origin, dir, &cone, max_distance, kind);
                (acc, grid.samples.into_inner())
            });
            assert_eq!(skipping.0, stepping.0, "{kind:?}");
            assert!(
                stepping.0[3] > ONE / 4,
                "{kind:?} reads the wall: {:?}",
                stepping.0
            );
            match kind {
                // Measured: 6 samples of 115 (shadow), 18 of 78 (radiance).
                ConeKind::Diffuse { .. } => assert_eq!(skipping.1, stepping.1),
                _ => assert!(
                    skipping.1 * 3 < stepping.1,
                    "{kind:?}: {} samples, {} without the skips",
                    skipping.1,
                    stepping.1
                ),
            }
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

    /// A wall near the volume's edge (a room that fills the volume) is read by a cone whose
    /// steps, half a diameter long, jump past it: the last sample lies where the cone leaves,
    /// weighed by the share of its step inside (here a small one: the step before lies on the
    /// wall). Likewise a wall at a cone's maximum distance, read whole.
    #[test]
    fn a_cone_reads_the_wall_at_its_end() {
        use conetrace_shared::cones::opacity_scale;
        use conetrace_shared::fixed::pack_rgba16;
        let side = 64u32;
        let wall = pack_rgba16([ONE as u32; 4]);
        let up = normalize3([-ONE, ONE, 0]);
        // Measured: 0.783 and 0.91 (without the last samples 0.77 and 0.63; with a whole
        // last sample on the volume's edge, moved a step where the cone leaves one step
        // sooner, 0.82 at the first).
        let cases = [
            (2, [30, 4], up, 128, 0.78),
            (40, [10, 32], [ONE, 0, 0], 30, 0.9),
        ];
        for (wall_x, [x, y], dir, max_distance, least) in cases {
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
            assert!(opacity > least, "the wall at x = {wall_x}: {opacity}");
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
