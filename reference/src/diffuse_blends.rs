//! The fast path's diffuse cones for the frame's common normals, with the anisotropic levels
//! blended beforehand for each cone's direction. A flat wall's pixels share one normal, so
//! their nine diffuse cones share nine directions, and each texel of every level above 0 can
//! be blended once per direction ([`Blended`]) instead of once per sample that reads it:
//! in the default scene nine normals cover 99.5% of the pixels. The same integers either
//! way (`blend_packed` of the same faces and weights); the pixels of a normal not chosen
//! trace their cones through [`TracedGrid`] itself (through a [`Directed`] without blends
//! they were 4–6% slower at 128³). CPU only: the GPU blends as it samples.

use std::collections::HashMap;

use rayon::prelude::*;

use conetrace_shared::types::{flags, FrameParams, DIFFUSE_CONES};

use crate::cone::diffuse_directions;
use crate::sampler::facing;
use crate::traced_grid::{Blended, Directed, TracedGrid};
use crate::visibility::{GBuffer, NO_TRIANGLE};

/// At most this many bytes of blended levels per sample point: at 64³ one direction's are
/// 0.4 MB, so the nine normals of the default scene take 30 MB (the frame 13–16% faster); at
/// 128³ 2.7 MB, two normals (3–4% faster); at 256³ 19 MB, none.
pub const BLEND_BUDGET: usize = 64 << 20;

/// A normal's pixels must number at least its levels' texels over this, for blending them
/// nine times to cost less than the blends its cones' samples would do (about 120 texel
/// blends per cone, counted on the default scene).
const TEXELS_PER_PIXEL: usize = 64;

/// The blended levels of the diffuse cones of each chosen normal.
pub struct DiffuseBlends {
    /// Index into `sets` by normal.
    normals: HashMap<[i32; 3], usize>,
    sets: Vec<[Blended; DIFFUSE_CONES]>,
}

impl DiffuseBlends {
    /// Blends the levels of `traced` for the diffuse cones of the normals of `g` that enough
    /// pixels share, most common first, within [`BLEND_BUDGET`]; none for an isotropic grid.
    pub fn new(p: &FrameParams, traced: &TracedGrid, g: &GBuffer) -> Self {
        let chosen = match traced.anisotropic() {
            true => common_normals(traced, g),
            false => Vec::new(),
        };
        let occluding = p.has(flags::OCCLUDING_FACES);
        let sets = chosen
            .par_iter()
            .map(|&n| diffuse_directions(p, n).map(|d| traced.blend(&facing(d, occluding))))
            .collect();
        let normals = chosen
            .into_iter()
            .enumerate()
            .map(|(i, n)| (n, i))
            .collect();
        DiffuseBlends { normals, sets }
    }

    /// The readers of the 9 diffuse cones of a surface of normal `n`, if it has blends.
    pub fn directed<'a>(
        &'a self,
        traced: &'a TracedGrid,
        n: [i32; 3],
    ) -> Option<[Directed<'a>; DIFFUSE_CONES]> {
        let set = &self.sets[*self.normals.get(&n)?];
        Some(set.each_ref().map(|b| Directed::blended(traced, b)))
    }

    /// How many normals have blended levels.
    #[cfg(test)]
    fn len(&self) -> usize {
        self.sets.len()
    }
}

/// The normals of `g`'s pixels that pay for their blends, most common first, as many as
/// the budget holds.
fn common_normals(traced: &TracedGrid, g: &GBuffer) -> Vec<[i32; 3]> {
    let mut counts: HashMap<[i32; 3], usize> = HashMap::new();
    for (px, n) in g.normal.iter().enumerate() {
        if g.triangle[px] != NO_TRIANGLE {
            *counts.entry(*n).or_default() += 1;
        }
    }
    let mut by_count: Vec<([i32; 3], usize)> = counts.into_iter().collect();
    // Ties broken by the normal, so that the choice does not depend on the map's order.
    by_count.sort_unstable_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    let bytes = traced.blended_bytes() * DIFFUSE_CONES;
    let least = traced.blended_bytes() / size_of::<u64>() / TEXELS_PER_PIXEL;
    by_count
        .into_iter()
        .take_while(|&(_, count)| count >= least.max(1))
        .take(BLEND_BUDGET / bytes.max(1))
        .map(|(n, _)| n)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cone::{diffuse_cones, ConeSchedule};
    use conetrace_shared::cones::opacity_scale;
    use conetrace_shared::fixed::{normalize3, ONE};

    /// A G-buffer of `pixels` pixels: all but the last few on a floor facing up, the rest on
    /// surfaces of their own normal, one empty.
    fn gbuffer(pixels: usize) -> GBuffer {
        let normal: Vec<[i32; 3]> = (0..pixels)
            .map(|px| match pixels - px {
                1..=3 => normalize3([ONE, px as i32, 0]),
                _ => [0, ONE, 0],
            })
            .collect();
        let mut triangle = vec![0; pixels];
        triangle[0] = NO_TRIANGLE;
        GBuffer {
            width: pixels as u32,
            height: 1,
            depth: vec![0; pixels],
            triangle,
            position: vec![[0; 3]; pixels],
            normal,
            material: vec![0; pixels],
        }
    }

    /// The floor's normal, which enough pixels share, gets blended levels; the rare normals
    /// do not; and the diffuse cones read the same through either.
    #[test]
    fn the_common_normal_is_blended_and_reads_the_same() {
        let side = 32u32;
        let grid = crate::grid::sparse_grid(side, 0xfeed_5eed, 7, 30, true);
        let traced = TracedGrid::new(&grid);
        let p = crate::fragments::tests::params(side, conetrace_shared::VoxelizeMode::Surface);
        let g = gbuffer(4000);
        let blends = DiffuseBlends::new(&p, &traced, &g);
        assert_eq!(blends.len(), 1);
        let scale = opacity_scale(0.5);
        let cone = ConeSchedule::new(&p, p.diffuse_aperture, &scale);
        let plain = Directed::plain(&traced);
        let mut x = 0x7777_1234u32;
        let mut lit = 0;
        assert!(blends.directed(&traced, g.normal[3999]).is_none());
        for n in [[0, ONE, 0], g.normal[3999]] {
            let directed = blends
                .directed(&traced, n)
                .unwrap_or([plain; DIFFUSE_CONES]);
            for _ in 0..50 {
                crate::grid::noise(&mut x);
                let origin = [x % 32, (x >> 5) % 32, (x >> 10) % 32].map(|c| (c as i32) << 12);
                let got = diffuse_cones(directed.each_ref(), &p, &cone, origin, n);
                let want = diffuse_cones([&plain; DIFFUSE_CONES], &p, &cone, origin, n);
                assert_eq!(got, want, "normal {n:?} at {origin:?}");
                lit += (want.1 > 0 && want.0 != [0; 3]) as usize;
            }
        }
        assert!(lit > 50, "only {lit} of 100 points see anything");
        let isotropic = TracedGrid::new(&crate::grid::sparse_grid(side, 1, 7, 18, false));
        assert_eq!(DiffuseBlends::new(&p, &isotropic, &g).len(), 0);
    }
}
