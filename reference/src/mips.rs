//! Mip levels, isotropic or anisotropic.
//!
//! **Isotropic**: each voxel of level `l + 1` is the 2×2×2 box filter of level `l`, per
//! channel (premultiplied colour and alpha alike): `(sum of 8 + 4) >> 3`, rounding halves up.
//! A wall one voxel thick then fades to alpha `2^-l` at level `l`, so wide cones see through
//! it, and more so the finer the grid.
//!
//! **Anisotropic** (Crassin et al. 2011): six values per voxel, one per direction a cone may
//! travel along an axis. For direction `+x`, each of the four 2-voxel columns along x is
//! composited front to back (`front + (1 - front.alpha)·back`, the lower-x child in front),
//! and the parent is the mean of the four columns, `(sum + 2) >> 2`; children on level 0 give
//! the same value in every direction, children above it their own direction's. A wall facing
//! the cone stays opaque at every level. The twin and the fast path share this one function
//! ([`faces_of_parent`]): it has no faster form.
//!
//! [`build_mips_twin`] transcribes `mips.wgsl`: one parent voxel per invocation, channel by
//! channel. [`build_mips`], the fast path, sums two channels at once in the 32-bit halves of a
//! `u64` (red and blue, green and alpha) and walks rows two voxels at a time: a sum of eight
//! 16-bit values is below 2^19, so no carry crosses into the other half, and a test holds the
//! two byte-equal.

use rayon::prelude::*;

use conetrace_shared::fixed::{channel16, mul12, pack_rgba16, ONE, VOXEL_MAX};
use conetrace_shared::frame::{faces, FACES};
use conetrace_shared::sides::face_weight;

use crate::grid::{four_rows, voxel_index};

/// `front + (1 - front.alpha)·back`, per channel, colour clamped to the format.
pub fn composite(front: u64, back: u64) -> [u32; 4] {
    let free = ONE - channel16(front, 3) as i32;
    std::array::from_fn(|c| {
        let v = channel16(front, c as u32) as i32 + mul12(free, channel16(back, c as u32) as i32);
        v.clamp(0, VOXEL_MAX) as u32
    })
}

/// The six directional values of a parent voxel, from `child(dx, dy, dz, face)`: the child at
/// that offset as seen along `face` (`+x, −x, +y, −y, +z, −z`).
pub fn faces_of_parent(child: impl Fn(u32, u32, u32, usize) -> u64) -> [u64; FACES] {
    std::array::from_fn(|face| {
        let axis = face / 2;
        let mut sum = [0u32; 4];
        for column in 0..4u32 {
            // The column's offsets on the other two axes, then the two ends along `axis`.
            let (u, v) = (column & 1, column >> 1);
            let at = |along: u32| {
                let mut o = [0; 3];
                o[axis] = along;
                o[(axis + 1) % 3] = u;
                o[(axis + 2) % 3] = v;
                child(o[0], o[1], o[2], face)
            };
            // Travelling along +axis meets the lower child first.
            let (front, back) = if face % 2 == 0 {
                (at(0), at(1))
            } else {
                (at(1), at(0))
            };
            let c = composite(front, back);
            for k in 0..4 {
                sum[k] += c[k];
            }
        }
        pack_rgba16(sum.map(|s| (s + 2) >> 2))
    })
}

/// A voxel's value with every channel (premultiplied colour and alpha) scaled by `weight`
/// (`Q12`, `0..=1.0`), flooring.
pub fn weighted(v: u64, weight: i32) -> u64 {
    pack_rgba16([0, 1, 2, 3].map(|c| mul12(channel16(v, c) as i32, weight) as u32))
}

/// One anisotropic parent level from `child` (a level `side³` holding `child_faces` values per
/// voxel); with `sides` (level 0's packed normals), each child weighed by its side along the
/// face (`sides::face_weight`).
fn anisotropic_level(
    child: &[u64],
    side: usize,
    child_faces: usize,
    sides: Option<&[u32]>,
) -> Vec<u64> {
    let half = side / 2;
    let mut parent = vec![0u64; half.pow(3) * FACES];
    parent
        .par_chunks_mut(FACES)
        .enumerate()
        .for_each(|(i, out)| {
            let (x, y, z) = (i % half, (i / half) % half, i / (half * half));
            let faces = faces_of_parent(|dx, dy, dz, face| {
                let at = voxel_index(
                    side as u32,
                    (2 * x) as u32 + dx,
                    (2 * y) as u32 + dy,
                    (2 * z) as u32 + dz,
                );
                let v = child[at * child_faces + face % child_faces];
                match sides {
                    Some(sides) => weighted(v, face_weight(sides[at], face)),
                    None => v,
                }
            });
            out.copy_from_slice(&faces);
        });
    parent
}

/// The mip levels above `level0` (`N³`) down to `1³`, each parent level from the one below by
/// `isotropic` or as six directions; `sides` (level 0's packed normals) only with the latter.
fn build_levels(
    level0: Vec<u64>,
    resolution: u32,
    anisotropic: bool,
    sides: Option<&[u32]>,
    isotropic: fn(&[u64], usize) -> Vec<u64>,
) -> Vec<Vec<u64>> {
    let mut levels = vec![level0];
    let mut side = resolution as usize;
    while side > 1 {
        let child = levels.last().unwrap();
        let parent = if anisotropic {
            let level0_sides = sides.filter(|_| levels.len() == 1);
            anisotropic_level(child, side, faces(true, levels.len() - 1), level0_sides)
        } else {
            isotropic(child, side)
        };
        levels.push(parent);
        side /= 2;
    }
    levels
}

/// Twin of `mip_voxel` in `mips.wgsl`: one parent voxel from its eight children, channel by
/// channel.
pub fn mip_voxel_twin(children: [u64; 8]) -> u64 {
    let mut sum = [0u32; 4];
    for v in children {
        for c in 0..4 {
            sum[c] += channel16(v, c as u32);
        }
    }
    pack_rgba16(sum.map(|s| (s + 4) >> 3))
}

/// Twin of `build_mip`, level after level: every parent voxel reads its eight children.
pub fn build_mips_twin(
    level0: Vec<u64>,
    resolution: u32,
    anisotropic: bool,
    sides: Option<&[u32]>,
) -> Vec<Vec<u64>> {
    build_levels(level0, resolution, anisotropic, sides, |child, side| {
        let half = side as u32 / 2;
        (0..half.pow(3))
            .into_par_iter()
            .map(|i| {
                let (x, y, z) = (i % half, (i / half) % half, i / (half * half));
                let children: [u64; 8] = std::array::from_fn(|k| {
                    let (dx, dy, dz) = ((k & 1) as u32, ((k >> 1) & 1) as u32, (k >> 2) as u32);
                    child[voxel_index(side as u32, 2 * x + dx, 2 * y + dy, 2 * z + dz)]
                });
                mip_voxel_twin(children)
            })
            .collect()
    })
}

/// The fast path's parent voxel from its eight children (any order), two channels per add.
#[inline(always)]
pub fn mip_voxel(children: [u64; 8]) -> u64 {
    const LANES: u64 = 0x0000_ffff_0000_ffff;
    let mut red_blue = 0u64;
    let mut green_alpha = 0u64;
    for v in children {
        red_blue += v & LANES;
        green_alpha += (v >> 16) & LANES;
    }
    let round = 0x0000_0004_0000_0004;
    (((red_blue + round) >> 3) & LANES) | ((((green_alpha + round) >> 3) & LANES) << 16)
}

/// The fast path: all levels from level 0 (`N³`) down to `1³`, without sides.
pub fn build_mips(level0: Vec<u64>, resolution: u32, anisotropic: bool) -> Vec<Vec<u64>> {
    build_mips_with(level0, resolution, anisotropic, None)
}

/// The fast path with `sides` (level 0's packed normals, for an anisotropic grid). Each
/// isotropic parent row is made from the four child rows below it, walked two voxels at a time.
pub fn build_mips_with(
    level0: Vec<u64>,
    resolution: u32,
    anisotropic: bool,
    sides: Option<&[u32]>,
) -> Vec<Vec<u64>> {
    build_levels(level0, resolution, anisotropic, sides, |child, side| {
        let half = side / 2;
        let mut parent = vec![0u64; half * half * half];
        parent
            .par_chunks_mut(half * half)
            .enumerate()
            .for_each(|(z, slab)| {
                for (y, out) in slab.chunks_exact_mut(half).enumerate() {
                    let [r0, r1, r2, r3] =
                        four_rows(child, side, 2 * y, 2 * z).map(|r| r.chunks_exact(2));
                    let pairs = r0.zip(r1).zip(r2.zip(r3));
                    for (v, ((a, b), (c, d))) in out.iter_mut().zip(pairs) {
                        *v = mip_voxel([a[0], a[1], b[0], b[1], c[0], c[1], d[0], d[1]]);
                    }
                }
            });
        parent
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The fast path equals the twin on random levels, including empty and saturated voxels.
    #[test]
    fn the_fast_path_is_the_twin() {
        let mut x = 0x9e37_79b9u32;
        for side in [2u32, 4, 16] {
            let level0: Vec<u64> = (0..side.pow(3))
                .map(|i| {
                    // Valid voxels: any colour, alpha at most 1.0.
                    let lo = crate::grid::noise(&mut x) as u64;
                    let hi = (crate::grid::noise(&mut x) % 0xffff) as u64;
                    let alpha = (crate::grid::noise(&mut x) % 4097) as u64;
                    match i % 5 {
                        0 => 0,
                        1 => 0xffff | (0xffff << 16) | (0xffff << 32) | (4096 << 48),
                        _ => lo | (hi << 32) | (alpha << 48),
                    }
                })
                .collect();
            for anisotropic in [false, true] {
                let sides: Vec<u32> = (0..side.pow(3))
                    .map(|i| i.wrapping_mul(0x2545_f491))
                    .collect();
                for sides in [None, Some(&sides[..])] {
                    assert_eq!(
                        build_mips_with(level0.clone(), side, anisotropic, sides),
                        build_mips_twin(level0.clone(), side, anisotropic, sides),
                        "{side}³"
                    );
                }
            }
        }
    }

    /// With sides, a floor's voxels (normal +y) are empty to a cone going up, away from them,
    /// and whole to one coming down onto them or passing along them.
    #[test]
    fn a_one_sided_floor_is_empty_from_behind() {
        use conetrace_shared::sides::pack_normal;
        let side = 8u32;
        let floor = pack_rgba16([1000, 1000, 1000, ONE as u32]);
        let level0: Vec<u64> = (0..side.pow(3))
            .map(|i| if (i / side) % side == 2 { floor } else { 0 })
            .collect();
        let up = pack_normal([0, ONE as u32, 0], 1);
        let sides: Vec<u32> = level0
            .iter()
            .map(|&v| if v != 0 { up } else { 0 })
            .collect();
        let levels = build_mips_with(level0, side, true, Some(&sides));
        let parent = &levels[1][voxel_index(4, 0, 1, 0) * FACES..][..FACES];
        assert_eq!(parent[2], 0, "+y: leaving the floor");
        assert_eq!(channel16(parent[3], 3), ONE as u32, "-y: onto the floor");
        assert_eq!(channel16(parent[3], 0), 1000, "-y: its light");
        assert_eq!(channel16(parent[0], 3), ONE as u32 / 2, "+x: along it");
    }

    /// A wall of opaque voxels one voxel thick, facing x, stays opaque along ±x at every
    /// anisotropic level, where the isotropic mips fade it to `2^-l`; along y it is seen
    /// edge-on and covers half of its level-1 parent.
    #[test]
    fn an_anisotropic_wall_stays_opaque_face_on() {
        let side = 16u32;
        let wall = pack_rgba16([1000, 2000, 3000, ONE as u32]);
        let level0: Vec<u64> = (0..side.pow(3))
            .map(|i| if i % side == 5 { wall } else { 0 })
            .collect();
        let aniso = build_mips(level0.clone(), side, true);
        let iso = build_mips(level0, side, false);
        for l in 1..aniso.len() {
            let alpha = |v: u64| channel16(v, 3);
            // Level l's voxel holding the wall (x = 5 >> l), first row.
            let x = 5 >> l;
            let faces = &aniso[l][x * FACES..(x + 1) * FACES];
            assert_eq!(alpha(faces[0]), ONE as u32, "level {l} +x");
            assert_eq!(alpha(faces[1]), ONE as u32, "level {l} -x");
            assert_eq!(channel16(faces[0], 2), 3000, "level {l} colour");
            if l == 1 {
                assert_eq!(alpha(faces[2]), ONE as u32 / 2, "level 1 +y");
            }
            assert_eq!(alpha(iso[l][x]), (ONE as u32) >> l, "level {l} isotropic");
        }
    }
}
