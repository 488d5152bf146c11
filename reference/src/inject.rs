//! The inject stage: direct light into the voxels, after the voxelize stage's coverage.
//!
//! 1. **Radiance**: every fragment computes its direct light (emission, scaled for its
//!    material's voxels, [`fragment_emission`], plus Blinn-Phong from each point light at the
//!    voxel centre as the same radiance in every direction, see [`voxel_reflectance`],
//!    optionally shadowed), and in every pass after the first the indirect light the nine
//!    diffuse cones gather from the voxel centre through the last pass's grid, times
//!    [`voxel_albedo`] (the fast path's fragments of a blended normal, most of a room's,
//!    through the levels blended for their cones as the pixels' are: `diffuse_blends.rs`).
//!    A frame with emitters starts with bounce 0, the emission alone, so that the first
//!    bounce gathers the emitters' light onto the surfaces as it has the point
//!    lights' (`Prepared::inject_passes`). It clamps the light to the voxel format's range
//!    (`0..=VOXEL_MAX`, just under 16.0 in `Q12`), premultiplies it by its opacity, and adds
//!    the result to its voxel's sums.
//! 2. **Resolve**: each channel is `(sum + count/2) / count`, rounding halves up, packed with
//!    the voxel's opacity (as `Q12`) into the level-0 `RGBA16` grid.
//!
//! The sums are `u32`: they hold at least 65537 fragments of full radiance per voxel.
//!
//! Sums are integer atomic adds, so the grid is the same for any order of fragments.
//! Twin: `gpu/shader/inject.wgsl`.

use std::sync::atomic::{AtomicU32, Ordering};

use rayon::prelude::*;

use conetrace_shared::emitter_scales::face_of;
use conetrace_shared::fixed::{add3, mul12, mul_shr, pack_rgba16, ONE, VOXEL_MAX};
use conetrace_shared::frame::FACES;
use conetrace_shared::snap::integer_normal;
use conetrace_shared::types::{flags, FrameParams, KernelMaterial, VoxelTriangle, DIFFUSE_CONES};
use conetrace_shared::Prepared;

use crate::caustics::caustic_light;
use crate::cone::{diffuse_cones, diffuse_directions, ConeSchedule};
use crate::diffuse_blends::DiffuseBlends;
use crate::fragments::{for_each_fragment, resolve_mean, voxel_of};
use crate::grid::{atomic_values, atomic_zeros, voxel_index, VoxelGrid};
use crate::light::{incoming, light_ray, reflected, voxel_albedo, voxel_reflectance};
use crate::sampler::{ConeTracing, TwinGrid};
use crate::shadow_rays::fragment_shadow_ray;
use crate::traced_grid::TracedGrid;
use crate::voxelize::Coverage;

/// The grid of the bounce before, which a later bounce's fragments gather from, with the
/// diffuse cones' step schedule on it.
pub struct LastBounce<'a, G: ConeTracing> {
    pub grid: &'a G,
    pub cone: ConeSchedule<'a>,
    /// The fast path's: the levels blended beforehand for the diffuse cones of the frame's
    /// blended normals, which the fragments of those normals read (the same integers).
    pub blends: Option<(&'a TracedGrid, DiffuseBlends)>,
}

/// Transmittance (`Q12`) from just off the voxel along its normal to the light, marching the
/// opacity grid one voxel at a time with nearest lookups: `Π (255 - alpha) / 255`.
///
/// Step `k` lies at `start + k·dir` (the steps are whole voxels, so this is exact); the steps
/// inside the volume form one run (a line meets a box once), so the march ends when it leaves.
pub fn injection_visibility(
    p: &FrameParams,
    opacity: &[u32],
    start: [i32; 3],
    dir: [i32; 3],
    distance: i32,
) -> i32 {
    let n = p.resolution as i32;
    let mut transmittance = ONE;
    let mut t = 0;
    let mut q = start;
    let mut entered = false;
    while t < distance - ONE && transmittance > 0 {
        let (x, y, z) = (q[0] >> 12, q[1] >> 12, q[2] >> 12);
        if x >= 0 && y >= 0 && z >= 0 && x < n && y < n && z < n {
            entered = true;
            let a = opacity[voxel_index(p.resolution, x as u32, y as u32, z as u32)] as i32;
            if a != 0 {
                transmittance = transmittance * (255 - a) / 255;
            }
        } else if entered {
            break;
        }
        q = add3(q, dir);
        t += ONE;
    }
    transmittance
}

/// Light leaving one fragment in `bounce`, premultiplied by its opacity, `Q12` in
/// `0..=VOXEL_MAX`: emission, from bounce 1 on the point lights' direct light, and after the
/// first pass the indirect light gathered from `last`.
pub fn fragment_radiance<G: ConeTracing>(
    prep: &Prepared,
    opacity: &[u32],
    tri: &VoxelTriangle,
    voxel: [i32; 3],
    last: Option<&LastBounce<'_, G>>,
    bounce: u32,
) -> [u32; 3] {
    let p = &prep.params;
    let m: &KernelMaterial = &prep.materials[tri.material as usize];
    let center = [
        (voxel[0] << 12) + ONE / 2,
        (voxel[1] << 12) + ONE / 2,
        (voxel[2] << 12) + ONE / 2,
    ];
    let n = tri.normal;
    let mut radiance = fragment_emission(prep, tri);
    let lights = if bounce > 0 { &prep.lights[..] } else { &[] };
    for light in lights {
        let ray = light_ray(light, center);
        let lit = reflected(
            incoming(light, &ray, p),
            voxel_reflectance(m, n, ray.dir, p),
        );
        if lit == [0, 0, 0] {
            continue;
        }
        let vis = if p.has(flags::SHADOWED_INJECTION) && p.has(flags::SHADOW_RAYS) {
            fragment_shadow_ray(&prep.shadow_bvh, p, center, tri, light.position)
        } else if p.has(flags::SHADOWED_INJECTION) {
            injection_visibility(p, opacity, add3(center, n), ray.dir, ray.distance)
        } else {
            ONE
        };
        for c in 0..3 {
            radiance[c] += mul_shr(lit[c], vis, 12);
        }
    }
    let albedo = voxel_albedo(m, p);
    if let Some(last) = last.filter(|_| albedo != [0; 3] && m.transparency < ONE) {
        // The cones leave from `cone_start` off the voxel centre along the normal, as a pixel's.
        let origin = add3(center, n.map(|c| mul12(c, p.cone_start)));
        let blended = last.blends.as_ref().and_then(|(t, b)| b.directed(t, n));
        let (indirect, _) = match blended {
            Some((diffuse, dirs)) => {
                diffuse_cones((diffuse.each_ref(), dirs), p, &last.cone, origin, n)
            }
            None => {
                let cones = ([last.grid; DIFFUSE_CONES], &diffuse_directions(p, n));
                diffuse_cones(cones, p, &last.cone, origin, n)
            }
        };
        // The light through glass is of the bounce the cones gather, so only here; its
        // samples hold emission and the point lights' direct light, one bounce more than the
        // emitters' pass that bounce 1 gathers.
        let through_glass = if p.has(flags::CAUSTICS) && bounce > 1 {
            caustic_light(&prep.caustics, p.resolution, center, n)
        } else {
            [0; 3]
        };
        for c in 0..3 {
            radiance[c] += mul12(
                mul12(albedo[c], indirect[c] + through_glass[c]),
                p.indirect_diffuse_strength,
            );
        }
    }
    // Premultiplied by the 8-bit opacity, rounding to nearest: at most 0xffff·255, a u32.
    radiance.map(|r| (r.clamp(0, VOXEL_MAX) as u32 * m.opacity8 + 127) / 255)
}

/// The emission of an emissive fragment: its material's, times the scale of its material and
/// of the face its triangle's winding shows along its dominant axis
/// (`shared/src/emitter_scales.rs`); the whole where the frame has no scales (no emitters, or
/// surface voxels).
pub fn fragment_emission(prep: &Prepared, tri: &VoxelTriangle) -> [i32; 3] {
    let m = &prep.materials[tri.material as usize];
    if !m.emits() || prep.emitter_scales.is_empty() {
        return m.emission;
    }
    let w = tri.axis as usize;
    let face = face_of(integer_normal(&tri.v)[w], w);
    let scale = prep.emitter_scales[FACES * tri.material as usize + face] as i32;
    // A `Q12` scale, rounded (below 2^28): 1.0 leaves the emission as it is.
    m.emission
        .map(|e| (e.clamp(0, VOXEL_MAX) * scale + ONE / 2) >> 12)
}

/// An 8-bit opacity as the voxel's `Q12` alpha, rounding to nearest (255 is exactly 1.0).
pub fn alpha_q12(opacity8: u32) -> u32 {
    (opacity8 * ONE as u32 + 127) / 255
}

/// Radiance and the resolve: the level-0 voxel grid of `bounce` (see [`fragment_radiance`]),
/// gathering from `last`, the grid of the pass before (`None` in the first pass); by the
/// fast path.
pub fn radiance_pass(
    prep: &Prepared,
    coverage: &Coverage,
    last: Option<&VoxelGrid>,
    bounce: u32,
) -> Vec<u64> {
    let traced = last.map(TracedGrid::new);
    let last = traced.as_ref().map(|traced| {
        let blends = DiffuseBlends::new(&prep.params, traced, &prep.blend_normals);
        (traced, Some((traced, blends)))
    });
    radiance_by(prep, coverage, last, bounce)
}

/// The same grid with the cones traced as `cone.wgsl` traces them.
pub fn radiance_pass_twin(
    prep: &Prepared,
    coverage: &Coverage,
    last: Option<&VoxelGrid>,
    bounce: u32,
) -> Vec<u64> {
    let twin = last.map(TwinGrid::new);
    radiance_by(prep, coverage, twin.as_ref().map(|t| (t, None)), bounce)
}

fn radiance_by<'a, G: ConeTracing>(
    prep: &'a Prepared,
    coverage: &Coverage,
    last: Option<(&'a G, Option<(&'a TracedGrid, DiffuseBlends)>)>,
    bounce: u32,
) -> Vec<u64> {
    let p = &prep.params;
    let last = last.map(|(grid, blends)| LastBounce {
        grid,
        cone: ConeSchedule::new(p, p.diffuse_aperture, &prep.opacity_scale),
        blends,
    });
    let voxels = (p.resolution as usize).pow(3);
    let sums: [Vec<AtomicU32>; 3] = [
        atomic_zeros(voxels),
        atomic_zeros(voxels),
        atomic_zeros(voxels),
    ];
    for_each_fragment(&prep.voxel_triangles, p, |tri, v| {
        let rgb = fragment_radiance(prep, &coverage.opacity, tri, v, last.as_ref(), bounce);
        let i = voxel_of(p, v);
        for c in 0..3 {
            if rgb[c] != 0 {
                sums[c][i].fetch_add(rgb[c], Ordering::Relaxed);
            }
        }
    });
    let sums = sums.map(atomic_values);
    (0..voxels)
        .into_par_iter()
        .map(|i| {
            let count = coverage.count[i];
            let [r, g, b] = [0, 1, 2].map(|c| resolve_mean(sums[c][i], count));
            pack_rgba16([r, g, b, alpha_q12(coverage.opacity[i])])
        })
        .collect()
}
