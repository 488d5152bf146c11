//! The voxelize stage: every fragment of every triangle (see [`crate::fragments`]) adds 1 to
//! its voxel's count and its material's opacity to the voxel's alpha sum; resolving gives the
//! opacity grid, `(sum + count/2) / count`. Sums are integer atomic adds, so the result is the
//! same for any order of fragments. Twin: `gpu/shader/voxelize.wgsl`.

use std::sync::atomic::Ordering;

use rayon::prelude::*;

use conetrace_shared::Prepared;

use crate::fragments::{for_each_fragment, resolve_mean, voxel_of};
use crate::grid::{atomic_values, atomic_zeros};

/// Per-voxel fragment counts and resolved opacity from the coverage pass.
pub struct Coverage {
    pub count: Vec<u32>,
    /// Resolved alpha, `0..=255`.
    pub opacity: Vec<u32>,
}

/// Fragment counts and resolved opacity per voxel.
pub fn coverage_pass(prep: &Prepared) -> Coverage {
    let p = &prep.params;
    let voxels = (p.resolution as usize).pow(3);
    let count = atomic_zeros(voxels);
    let alpha = atomic_zeros(voxels);
    for_each_fragment(&prep.voxel_triangles, p, |tri, v| {
        let i = voxel_of(p, v);
        count[i].fetch_add(1, Ordering::Relaxed);
        alpha[i].fetch_add(
            prep.materials[tri.material as usize].opacity8,
            Ordering::Relaxed,
        );
    });
    let count = atomic_values(count);
    let mut opacity = atomic_values(alpha);
    opacity
        .par_iter_mut()
        .zip(&count)
        .for_each(|(a, &c)| *a = resolve_mean(*a, c));
    Coverage { count, opacity }
}
