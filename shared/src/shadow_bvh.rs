//! The triangles a point light's shadow ray is tested against, in a bounding volume hierarchy
//! built on the host ([`shadow_bvh`]); the test itself is `reference/src/shadow_rays.rs` and
//! its twin `gpu/shader/shadow_rays.wgsl`.
//!
//! Shadow cones see an occluder as the voxels it covers, so the shadow of a sphere steps once
//! per voxel of its outline; the truth's point lights cast hard shadows of the triangles. A
//! segment tested against the triangles themselves, in integers, gives that shadow exactly at
//! every resolution, on both backends alike.
//!
//! # Shadow units
//!
//! Voxel coordinates ([`crate::types`]) shifted right by [`SHADOW_SHIFT`]: the grid spans
//! `2^11` units at every resolution (an eighth of a voxel at 256³, a thirty-second at 64³).
//! A triangle's vertices (voxel coordinates in `[-2^12, 3·2^12]`) lie in `[-2^10, 3·2^10]` and
//! a segment's ends (grid positions clamped to `[-N, 2N]`) in `[-2^11, 2^12]`, so a difference
//! of two points is below `2^13` in magnitude, a cross product of two differences below
//! `2^26`, and a triple product below `2^40` (`i64`; in WGSL two `i32` halves of 13 bits'
//! offset, `split_dot`); the box test's
//! products stay below `2^27` (`i32`).
//!
//! # Why a builder of its own
//!
//! The hierarchy is split at the median by triangle count along the box's longest axis, in
//! integers, with ties broken by triangle index: the same scene gives the same nodes on any
//! machine, and the node count depends on the triangle count alone, so an animation keeps its
//! GPU buffers. (A glass shadow multiplies its triangles' transmittances in traversal order,
//! so the order is part of the image.)

use crate::fixed::ONE;
use crate::types::{KernelMaterial, ShadowNode, ShadowTriangle, VoxelTriangle};

/// Voxel coordinates to shadow units: an arithmetic shift right by this.
pub const SHADOW_SHIFT: u32 = 2;

/// How far off its surface, along the normal, a shadow ray starts, in shadow units (past the
/// unit the pixel's position and the triangles' vertices each lose to the shift, so that a
/// pixel on a plane of triangles is never behind one of them), and how near a triangle's
/// plane may pass the start without shadowing it (a pixel in a corner, a unit behind the
/// other wall's plane).
pub const SHADOW_OFFSET: i32 = 4;

/// Triangles per leaf at most (a leaf's count takes three bits of [`ShadowNode::leaf`]).
pub const LEAF_TRIANGLES: usize = 4;

/// The shadow rays' triangles, in leaf order, and the nodes over them.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ShadowBvh {
    pub nodes: Vec<ShadowNode>,
    pub triangles: Vec<ShadowTriangle>,
}

/// How many nodes [`shadow_bvh`] makes for `triangles` triangles.
pub fn node_count(triangles: usize) -> usize {
    if triangles <= LEAF_TRIANGLES {
        return usize::from(triangles > 0);
    }
    let left = triangles / 2;
    1 + node_count(left) + node_count(triangles - left)
}

/// The share of a light that passes a triangle of material `m`: what its voxels do not cover
/// (`coverage8`, 255 for glass in a frame with caustics), in `Q12`, rounded.
pub fn transmittance(m: &KernelMaterial) -> i32 {
    ((255 - m.coverage8.min(255)) * ONE as u32 + 127) as i32 / 255
}

/// The hierarchy over every voxel triangle.
pub fn shadow_bvh(voxel_triangles: &[VoxelTriangle], materials: &[KernelMaterial]) -> ShadowBvh {
    let units = |v: [i32; 3]| v.map(|c| c >> SHADOW_SHIFT);
    let triangles: Vec<ShadowTriangle> = voxel_triangles
        .iter()
        .map(|t| ShadowTriangle {
            a: units(t.v[0]),
            transmittance: transmittance(&materials[t.material as usize]),
            b: units(t.v[1]),
            c: units(t.v[2]),
        })
        .collect();
    let mut order: Vec<u32> = (0..triangles.len() as u32).collect();
    let mut bvh = ShadowBvh {
        nodes: Vec::with_capacity(node_count(triangles.len())),
        triangles: Vec::with_capacity(triangles.len()),
    };
    if !order.is_empty() {
        build(&triangles, &mut order, &mut bvh);
    }
    bvh
}

/// Appends the subtree over `order` in depth-first order.
fn build(all: &[ShadowTriangle], order: &mut [u32], out: &mut ShadowBvh) {
    let me = out.nodes.len();
    let (lo, hi) = bounds(all, order);
    out.nodes.push(ShadowNode {
        lo,
        skip: 0,
        hi,
        leaf: 0,
    });
    if order.len() <= LEAF_TRIANGLES {
        order.sort_unstable();
        let first = out.triangles.len() as u32;
        out.triangles.extend(order.iter().map(|&i| all[i as usize]));
        out.nodes[me].leaf = first << 3 | order.len() as u32;
    } else {
        // The longest axis of the box, the first of equal ones.
        let extent = [0, 1, 2].map(|i| hi[i] - lo[i]);
        let axis = (0..3).fold(0, |best, i| if extent[i] > extent[best] { i } else { best });
        // Three times the centroid, which orders the same, and the index for ties.
        let key = |i: &u32| {
            let t = &all[*i as usize];
            (t.a[axis] + t.b[axis] + t.c[axis], *i)
        };
        let mid = order.len() / 2;
        order.select_nth_unstable_by_key(mid, key);
        let (left, right) = order.split_at_mut(mid);
        build(all, left, out);
        build(all, right, out);
    }
    out.nodes[me].skip = out.nodes.len() as u32;
}

/// The inclusive box of some triangles.
fn bounds(all: &[ShadowTriangle], order: &[u32]) -> ([i32; 3], [i32; 3]) {
    let mut lo = [i32::MAX; 3];
    let mut hi = [i32::MIN; 3];
    for &i in order {
        let t = &all[i as usize];
        for v in [t.a, t.b, t.c] {
            for k in 0..3 {
                lo[k] = lo[k].min(v[k]);
                hi[k] = hi[k].max(v[k]);
            }
        }
    }
    (lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn triangle(x: i32, material: u32) -> VoxelTriangle {
        crate::snap::voxel_triangle([[x, 0, 0], [x + 8, 0, 0], [x, 8, 4]], [0, 0, ONE], material)
    }

    fn material(coverage8: u32) -> KernelMaterial {
        KernelMaterial {
            diffuse: [0; 3],
            specular: [0; 3],
            specular_norm: ONE,
            emission: [0; 3],
            refraction_tint: [0; 3],
            transparency: 0,
            opacity8: coverage8,
            coverage8,
            voxel_albedo: [0; 3],
            eta: ONE,
            eta_exit: ONE,
            specular_exponent: 1,
            specular_aperture: 0,
        }
    }

    /// Every triangle sits in exactly one leaf, each node's box holds its subtree's, and the
    /// skips walk the depth-first order.
    #[test]
    fn every_triangle_is_in_one_leaf_inside_every_box_above_it() {
        let tris: Vec<_> = (0..37).map(|i| triangle((i * 37 % 23) * 16, 0)).collect();
        let bvh = shadow_bvh(&tris, &[material(255)]);
        assert_eq!(bvh.nodes.len(), node_count(37));
        assert_eq!(bvh.triangles.len(), 37);
        let mut seen = vec![0; 37];
        for (i, node) in bvh.nodes.iter().enumerate() {
            assert!(node.skip as usize > i && node.skip as usize <= bvh.nodes.len());
            for inner in &bvh.nodes[i + 1..node.skip as usize] {
                for k in 0..3 {
                    assert!(node.lo[k] <= inner.lo[k] && inner.hi[k] <= node.hi[k]);
                }
            }
            if node.leaf != 0 {
                let (first, count) = ((node.leaf >> 3) as usize, (node.leaf & 7) as usize);
                assert!((1..=LEAF_TRIANGLES).contains(&count));
                assert_eq!(node.skip as usize, i + 1, "a leaf has no children");
                for t in &bvh.triangles[first..first + count] {
                    for v in [t.a, t.b, t.c] {
                        for k in 0..3 {
                            assert!(node.lo[k] <= v[k] && v[k] <= node.hi[k]);
                        }
                    }
                }
                for slot in first..first + count {
                    seen[slot] += 1;
                }
            }
        }
        assert!(seen.iter().all(|&s| s == 1), "{seen:?}");
        let mut leaves: Vec<_> = bvh.triangles.iter().map(|t| [t.a, t.b, t.c]).collect();
        let mut input: Vec<_> = tris
            .iter()
            .map(|t| t.v.map(|v| v.map(|c| c >> 2)))
            .collect();
        leaves.sort();
        input.sort();
        assert_eq!(leaves, input, "the leaves hold the input's triangles");
    }

    /// The GPU makes room for one node per triangle.
    #[test]
    fn a_hierarchy_has_at_most_one_node_per_triangle() {
        for t in 1..5000 {
            assert!(node_count(t) <= t, "{t} triangles: {} nodes", node_count(t));
        }
        assert_eq!(node_count(0), 0);
    }

    #[test]
    fn glass_lets_through_what_its_voxels_do_not_cover() {
        assert_eq!(transmittance(&material(255)), 0);
        assert_eq!(transmittance(&material(0)), ONE);
        assert_eq!(transmittance(&material(51)), 3277);
        let bvh = shadow_bvh(&[triangle(0, 0)], &[material(51)]);
        assert_eq!(bvh.triangles[0].transmittance, 3277);
        assert_eq!(bvh.triangles[0].b, [2, 0, 0], "vertices in shadow units");
    }
}
