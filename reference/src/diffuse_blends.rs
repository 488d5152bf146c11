//! The fast path's diffuse cones for the frame's blended normals (chosen on the host from
//! the triangles: `shared/src/blend_normals.rs`), with the anisotropic levels blended
//! beforehand for each cone's direction ([`Blended`]): one value per texel instead of three
//! of six. The same integers either way (`blend_packed` of the same faces and weights); the
//! pixels of a normal not chosen trace their cones through [`TracedGrid`] itself (through a
//! [`Directed`] without blends they were 4–6% slower at 128³). Twin: the `blend_levels` pass
//! of `gpu/shader/shade.wgsl`, which blends the same normals in its own layout.

use std::collections::HashMap;

use rayon::prelude::*;

use conetrace_shared::types::{flags, FrameParams, DIFFUSE_CONES};

use crate::cone::diffuse_directions;
use crate::sampler::facing;
use crate::traced_grid::{Blended, Directed, TracedGrid};

/// One normal's blended levels, one per cone slot (`None` for a slot that weighs 0, whose
/// cone is not traced: `cone::diffuse_cones`), and its cones' directions.
type BlendSet = ([Option<Blended>; DIFFUSE_CONES], [[i32; 3]; DIFFUSE_CONES]);

/// The blended levels of the diffuse cones of each chosen normal, and the cones' directions.
pub struct DiffuseBlends {
    /// Index into `sets` by normal.
    normals: HashMap<[i32; 3], usize>,
    sets: Vec<BlendSet>,
}

impl DiffuseBlends {
    /// Blends the levels of `traced` for the diffuse cones of `normals` (the frame's
    /// `Prepared::blend_normals`); none for an isotropic grid.
    pub fn new(p: &FrameParams, traced: &TracedGrid, normals: &[[i32; 3]]) -> Self {
        let chosen = match traced.anisotropic() {
            true => normals,
            false => &[],
        };
        let occluding = p.has(flags::OCCLUDING_FACES);
        let sets = chosen
            .par_iter()
            .map(|&n| {
                let dirs = diffuse_directions(p, n);
                let blend = |k: usize| {
                    let traced_cone = p.diffuse_weights[k] != 0;
                    traced_cone.then(|| traced.blend(&facing(dirs[k], occluding)))
                };
                (std::array::from_fn(blend), dirs)
            })
            .collect();
        let normals = chosen.iter().enumerate().map(|(i, &n)| (n, i)).collect();
        DiffuseBlends { normals, sets }
    }

    /// The readers of the diffuse cones of a surface of normal `n` and their directions, if
    /// it has blends.
    pub fn directed<'a>(
        &'a self,
        traced: &'a TracedGrid,
        n: [i32; 3],
    ) -> Option<([Directed<'a>; DIFFUSE_CONES], &'a [[i32; 3]; DIFFUSE_CONES])> {
        let (set, dirs) = &self.sets[*self.normals.get(&n)?];
        let reader = |b: &'a Option<Blended>| match b {
            Some(b) => Directed::blended(traced, b),
            None => Directed::plain(traced),
        };
        Some((set.each_ref().map(reader), dirs))
    }

    /// How many normals have blended levels.
    #[cfg(test)]
    fn len(&self) -> usize {
        self.sets.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cone::{diffuse_cones, diffuse_directions, ConeSchedule};
    use conetrace_shared::cones::opacity_scale;
    use conetrace_shared::fixed::{normalize3, ONE};

    /// The floor's normal gets blended levels, another does not, and the diffuse cones read
    /// the same through either.
    #[test]
    fn a_blended_normal_reads_the_same() {
        let side = 32u32;
        let grid = crate::grid::sparse_grid(side, 0xfeed_5eed, 7, 30, true);
        let traced = TracedGrid::new(&grid);
        let p = crate::fragments::tests::params(side, conetrace_shared::VoxelizeMode::Surface);
        let floor = [0, ONE, 0];
        let other = normalize3([ONE, 3999, 0]);
        let blends = DiffuseBlends::new(&p, &traced, &[floor]);
        assert_eq!(blends.len(), 1);
        let scale = opacity_scale(0.5);
        let cone = ConeSchedule::new(&p, p.diffuse_aperture, &scale);
        let plain = Directed::plain(&traced);
        let mut x = 0x7777_1234u32;
        let mut lit = 0;
        assert!(blends.directed(&traced, other).is_none());
        for n in [floor, other] {
            let dirs = diffuse_directions(&p, n);
            let (directed, blended_dirs) = blends
                .directed(&traced, n)
                .unwrap_or(([plain; DIFFUSE_CONES], &dirs));
            assert_eq!(blended_dirs, &dirs);
            for _ in 0..50 {
                crate::grid::noise(&mut x);
                let origin = [x % 32, (x >> 5) % 32, (x >> 10) % 32].map(|c| (c as i32) << 12);
                let got = diffuse_cones((directed.each_ref(), &dirs), &p, &cone, origin, n);
                let want = diffuse_cones(([&plain; DIFFUSE_CONES], &dirs), &p, &cone, origin, n);
                assert_eq!(got, want, "normal {n:?} at {origin:?}");
                lit += (want.1 > 0 && want.0 != [0; 3]) as usize;
            }
        }
        assert!(lit > 50, "only {lit} of 100 points see anything");
        let isotropic = TracedGrid::new(&crate::grid::sparse_grid(side, 1, 7, 18, false));
        assert_eq!(DiffuseBlends::new(&p, &isotropic, &[floor]).len(), 0);
    }
}
