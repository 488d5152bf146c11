//! Cone tables: the diffuse cones' directions in the local frame of a surface and their
//! weights, the steps of a cone of each aperture, and the opacity correction for the step
//! length.

use crate::fixed::{mul_shr, to_q12, ONE};
use crate::log2::log2_q8;
use crate::types::{FrameParams, KernelMaterial, DIFFUSE_CONES};

/// The diffuse cones, `count` of the [`DIFFUSE_CONES`] slots: one along the normal and the
/// other `count − 1` at `tilt` from it, evenly apart in azimuth. Weights are proportional to
/// the cosine of each cone's angle to the normal, normalized; the slots past `count` weigh 0,
/// which the kernels skip (a cone of weight 0 adds exactly nothing).
pub fn diffuse_cones(
    tilt_deg: f32,
    count: usize,
) -> ([[i32; 3]; DIFFUSE_CONES], [i32; DIFFUSE_CONES]) {
    let tilt = (tilt_deg as f64).to_radians();
    let ring = count.clamp(1, DIFFUSE_CONES) - 1;
    let mut dirs = [[0, 0, ONE]; DIFFUSE_CONES];
    let total = 1.0 + ring as f64 * tilt.cos();
    let mut weights = [0; DIFFUSE_CONES];
    for (k, dir) in dirs.iter_mut().enumerate().skip(1).take(ring) {
        let phi = (k - 1) as f64 * std::f64::consts::TAU / ring as f64;
        *dir = [
            to_q12(tilt.sin() * phi.cos()),
            to_q12(tilt.sin() * phi.sin()),
            to_q12(tilt.cos()),
        ];
        weights[k] = to_q12(tilt.cos() / total);
    }
    // The central cone takes the rounding remainder, so the weights sum to exactly 1.0.
    weights[0] = ONE - weights[1..].iter().sum::<i32>();
    (dirs, weights)
}

/// The step at distance `t` (`Q12` voxels) of a cone of aperture `aperture`: the mip level
/// it samples (`Q8`) and the distance of the next step.
#[inline(always)]
pub fn step_at(aperture: i32, cone_step: i32, t: i32) -> (i32, i32) {
    let diameter = mul_shr(aperture, t, 12).max(ONE);
    let next = t + mul_shr(diameter, cone_step, 12).max(ONE / 2);
    (log2_q8(diameter), next)
}

/// The steps of a cone of `aperture`, `(level, next t)` from `t = 0`, as far as any cone can
/// go, then the step at the frame's `cone_max_distance`, where a radiance or diffuse cone
/// takes its last sample. A kernel reads step `k` from here instead of computing a `log2` and
/// two wide multiplies per step; only a shadow cone's second half computes its own.
///
/// Why no cone runs past the table: a step is taken only from a position inside the volume
/// (a cone that leaves it ends there), so from `t` below its diagonal, `√3·N` (the direction
/// is a unit vector within 2^-11, and a diffuse cone's lift only moves it farther); the table
/// runs to the first step at `t >= 2N`. A cone with a zero direction never leaves, but stops
/// at `cone_max_distance`, at most `2N` (`Settings::validate`).
pub fn step_table(p: &FrameParams, aperture: i32) -> StepTable {
    let limit = (2 * p.resolution as i32) << 12;
    let mut steps = Vec::new();
    let mut t = 0;
    loop {
        let step = step_at(aperture, p.cone_step, t);
        steps.push(step);
        if t >= limit {
            break;
        }
        t = step.1;
    }
    StepTable {
        steps,
        end: step_at(aperture, p.cone_step, p.cone_max_distance),
    }
}

/// A cone's steps ([`step_table`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StepTable {
    /// Step `k`, `(level, next t)`.
    pub steps: Vec<(i32, i32)>,
    /// The step at `cone_max_distance`.
    pub end: (i32, i32),
}

/// The step tables a frame's kernels read, by index: the diffuse cones', the shadow cones',
/// then each material's specular (and refraction) cone's.
pub const DIFFUSE_STEPS: u32 = 0;
pub const SHADOW_STEPS: u32 = 1;
pub const SPECULAR_STEPS: u32 = 2;

/// The apertures of the step tables, in that order.
pub fn step_table_apertures(p: &FrameParams, materials: &[KernelMaterial]) -> Vec<i32> {
    let specular = materials.iter().map(|m| m.specular_aperture);
    [p.diffuse_aperture, p.shadow_aperture]
        .into_iter()
        .chain(specular)
        .collect()
}

/// Entries of the opacity correction table: one per `Q12` alpha in `0..=1.0`.
pub const OPACITY_SCALE_SIZE: usize = ONE as usize + 1;

/// The length of path, in texels (cone diameters), that a texel's alpha is the opacity of.
/// Half a texel: trilinear reconstruction spreads a wall one texel thick over two, and at this
/// length such a wall still stops about 98% of the light that crosses it (the `leak` scene's
/// test); at a whole texel, about 87%.
pub const OPACITY_LENGTH: f64 = 0.5;

/// The opacity correction of a cone sample for the step length, `Q12`, indexed by the sample's
/// `Q12` alpha `a`. A step of `cone_step` diameters covers `k = cone_step / OPACITY_LENGTH`
/// lengths, so it sees `a' = 1 - (1 - a)^k`, and the premultiplied colour scales alike: the
/// table holds `a'/a` (`k` at `a = 0`, its limit). Then a region's accumulated opacity is
/// `1 - (1 - a)^(length / OPACITY_LENGTH)` for any `cone_step` (at the default 0.5 the
/// correction is 1). Where a step is held to half a voxel (`cone_step` below 0.5, near the
/// surface) it is longer than `cone_step` diameters and the correction falls short.
pub fn opacity_scale(cone_step: f32) -> Vec<u32> {
    let k = cone_step as f64 / OPACITY_LENGTH;
    (0..OPACITY_SCALE_SIZE)
        .map(|i| {
            let a = i as f64 / ONE as f64;
            let scale = if i == 0 {
                k
            } else {
                (1.0 - (1.0 - a).powf(k)) / a
            };
            to_q12(scale) as u32
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The table reaches past `2N` by one step and ends with the step at the maximum distance.
    #[test]
    fn a_step_table_reaches_past_twice_the_grid() {
        let scene = crate::builtin_scene("cornell").expect("built in");
        let prep = crate::prepare::prepare(&scene, &crate::Settings::default()).expect("prepares");
        let p = &prep.params;
        for aperture in step_table_apertures(p, &prep.materials) {
            let table = step_table(p, aperture);
            let n = table.steps.len();
            let limit = (2 * p.resolution as i32) << 12;
            assert!(table.steps[n - 2].1 >= limit && table.steps[n - 3].1 < limit);
            assert_eq!(
                table.end,
                step_at(aperture, p.cone_step, p.cone_max_distance)
            );
        }
    }

    #[test]
    fn diffuse_cone_weights_sum_to_one() {
        for count in 1..=DIFFUSE_CONES {
            let (dirs, weights) = diffuse_cones(45.0, count);
            assert_eq!(weights.iter().sum::<i32>(), ONE);
            assert_eq!(dirs[0], [0, 0, ONE]);
            for d in &dirs[1..] {
                let len = ((d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) as f64).sqrt();
                assert!((len - ONE as f64).abs() < 2.0);
            }
            // The slots past `count` weigh nothing; the ring's cones all the same.
            assert!(
                weights[count..].iter().all(|&w| w == 0),
                "{count}: {weights:?}"
            );
            assert!(weights[1..count]
                .windows(2)
                .all(|w| w[0] == w[1] && w[0] > 0));
        }
        // A ring of six: opposite cones point opposite ways around the normal.
        let (dirs, _) = diffuse_cones(60.0, 7);
        assert_eq!((dirs[1][0], dirs[4][0]), (-dirs[4][0], -dirs[1][0]));
    }
}
