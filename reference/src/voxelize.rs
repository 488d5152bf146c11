//! The voxelize stage: every fragment of every triangle (see [`crate::fragments`]) adds 1 to
//! its voxel's count, its material's opacity to the voxel's alpha sum and its triangle's
//! normal to the voxel's normal sums; resolving gives the opacity grid, `(sum + count/2) /
//! count`, and each voxel's mean normal (`shared/src/sides.rs`). Sums are integer atomic adds,
//! so the result is the same for any order of fragments. Twin: `gpu/shader/voxelize.wgsl`.

use std::sync::atomic::Ordering;

use rayon::prelude::*;

use conetrace_shared::sides::pack_normal;
use conetrace_shared::Prepared;

use crate::fragments::{for_each_fragment, resolve_mean, voxel_of};
use crate::grid::{atomic_from, atomic_values, atomic_zeros};

/// Per-voxel fragment counts, resolved opacity and mean normal from the coverage pass.
pub struct Coverage {
    pub count: Vec<u32>,
    /// Resolved alpha, `0..=255`.
    pub opacity: Vec<u32>,
    /// The fragments' mean normal, packed (`sides::pack_normal`).
    pub normals: Vec<u32>,
}

/// The unresolved sums of the triangles that do not move (`prep.static_voxel_triangles`),
/// kept from one frame of an animation to the next: adding the moving triangles' fragments to
/// them gives the same sums, so the same grid, as voxelizing every triangle (integer adds).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StaticCoverage {
    pub count: Vec<u32>,
    pub alpha: Vec<u32>,
    /// The normals' sums per axis, two's complement.
    pub normal: [Vec<u32>; 3],
}

impl StaticCoverage {
    pub fn new(prep: &Prepared) -> StaticCoverage {
        sums(prep, 0..prep.static_voxel_triangles, None)
    }
}

/// Fragment counts and resolved opacity per voxel.
pub fn coverage_pass(prep: &Prepared) -> Coverage {
    resolve(sums(prep, 0..prep.voxel_triangles.len(), None))
}

/// The same as [`coverage_pass`], voxelizing only the moving triangles on top of the still
/// ones' sums.
pub fn coverage_pass_from(prep: &Prepared, still: &StaticCoverage) -> Coverage {
    let moving = prep.static_voxel_triangles..prep.voxel_triangles.len();
    resolve(sums(prep, moving, Some(still)))
}

/// The fragment counts, alpha sums and normal sums of voxel triangles `which`, on top of
/// `start`'s.
fn sums(
    prep: &Prepared,
    which: std::ops::Range<usize>,
    start: Option<&StaticCoverage>,
) -> StaticCoverage {
    let p = &prep.params;
    let voxels = (p.resolution as usize).pow(3);
    let (count, alpha, normal) = match start {
        Some(s) => (
            atomic_from(&s.count),
            atomic_from(&s.alpha),
            s.normal.each_ref().map(|n| atomic_from(n)),
        ),
        None => (
            atomic_zeros(voxels),
            atomic_zeros(voxels),
            [0; 3].map(|_| atomic_zeros(voxels)),
        ),
    };
    for_each_fragment(&prep.voxel_triangles[which], p, |tri, v| {
        let i = voxel_of(p, v);
        count[i].fetch_add(1, Ordering::Relaxed);
        alpha[i].fetch_add(
            prep.materials[tri.material as usize].coverage8,
            Ordering::Relaxed,
        );
        // Signed components as two's complement: the wrapping u32 sum is the i32 sum.
        for a in 0..3 {
            normal[a][i].fetch_add(tri.normal[a] as u32, Ordering::Relaxed);
        }
    });
    StaticCoverage {
        count: atomic_values(count),
        alpha: atomic_values(alpha),
        normal: normal.map(atomic_values),
    }
}

fn resolve(sums: StaticCoverage) -> Coverage {
    let StaticCoverage {
        count,
        alpha: mut opacity,
        normal,
    } = sums;
    opacity
        .par_iter_mut()
        .zip(&count)
        .for_each(|(a, &c)| *a = resolve_mean(*a, c));
    let normals = (0..count.len())
        .into_par_iter()
        .map(|i| pack_normal([normal[0][i], normal[1][i], normal[2][i]], count[i]))
        .collect();
    Coverage {
        count,
        opacity,
        normals,
    }
}
