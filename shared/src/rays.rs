//! Ray queries against the scene's triangles: an `obvhs` CWBVH whose leaves index triangle
//! records laid out in leaf order, with each triangle's edges and normal computed once.
//!
//! `obvhs::Triangle::intersect` recomputes two edges and a cross product for every test and
//! reaches its triangle through `primitive_indices`; here a test is one load of a 64-byte
//! record and the same Möller–Trumbore arithmetic (operation for operation, so the same hits).
//! The intersection tests are most of a path's time (see BENCHMARKS.md, "Path tracer").

use std::time::Duration;

use glam::{Vec3, Vec3A};
use obvhs::cwbvh::builder::build_cwbvh_from_tris;
use obvhs::cwbvh::CwBvh;
use obvhs::ray::{Ray, RayHit};
use obvhs::triangle::Triangle;
use obvhs::BvhBuildParams;

use crate::scene_triangles::SceneTriangle;

/// A triangle ready for Möller–Trumbore: `e1 = v0 − v1`, `e2 = v2 − v0`, `n = e1 × e2`.
#[derive(Clone, Copy, Debug)]
struct LeafTriangle {
    v0: Vec3A,
    e1: Vec3A,
    e2: Vec3A,
    n: Vec3A,
}

impl LeafTriangle {
    fn new(t: &Triangle) -> LeafTriangle {
        let e1 = t.v0 - t.v1;
        let e2 = t.v2 - t.v0;
        LeafTriangle {
            v0: t.v0,
            e1,
            e2,
            n: e1.cross(e2),
        }
    }

    /// The hit distance in `ray.tmin..=ray.tmax` (or infinity: a miss; two-sided) and the
    /// barycentric weights of `v1` and `v2` at the hit.
    #[inline(always)]
    fn intersect(&self, ray: &Ray) -> (f32, f32, f32) {
        let c = self.v0 - ray.origin;
        let r = ray.direction.cross(c);
        let inv_det = 1.0 / self.n.dot(ray.direction);
        let u = r.dot(self.e2) * inv_det;
        let v = r.dot(self.e1) * inv_det;
        let w = 1.0 - u - v;
        // All three barycentrics non-negative: their sign bits are clear.
        let outside = (u.to_bits() | v.to_bits() | w.to_bits()) & 0x8000_0000 != 0;
        if inv_det != 0.0 && !outside {
            let t = self.n.dot(c) * inv_det;
            if t >= ray.tmin && t <= ray.tmax {
                return (t, u, v);
            }
        }
        (f32::INFINITY, 0.0, 0.0)
    }
}

/// The scene's triangles behind a BVH.
pub struct SceneRays {
    bvh: CwBvh,
    /// `leaves[i]` is the triangle of BVH primitive slot `i`.
    leaves: Vec<LeafTriangle>,
}

/// The nearest hit: its distance, the index of its triangle in the input order, and the
/// barycentric weights of the triangle's second and third vertices there.
pub struct Hit {
    pub t: f32,
    pub triangle: usize,
    pub barycentrics: (f32, f32),
}

impl SceneRays {
    /// The BVH over `triangles`; a hit names its triangle by its index there.
    pub fn new(triangles: &[SceneTriangle]) -> SceneRays {
        let triangles: Vec<Triangle> = triangles
            .iter()
            .map(|t| Triangle {
                v0: t.vertices[0].into(),
                v1: t.vertices[1].into(),
                v2: t.vertices[2].into(),
            })
            .collect();
        let bvh = build_cwbvh_from_tris(
            &triangles,
            BvhBuildParams::medium_build(),
            &mut Duration::default(),
        );
        let leaves = bvh
            .primitive_indices
            .iter()
            .map(|&i| LeafTriangle::new(&triangles[i as usize]))
            .collect();
        SceneRays { bvh, leaves }
    }

    /// The nearest triangle along the ray within `t_max`.
    pub fn intersect(&self, origin: Vec3, dir: Vec3, t_max: f32) -> Option<Hit> {
        let ray = Ray::new(origin.into(), dir.into(), 0.0, t_max);
        let mut hit = RayHit::none();
        let mut barycentrics = (0.0, 0.0);
        let found = self.bvh.ray_traverse(ray, &mut hit, |ray, slot| {
            let (t, u, v) = self.leaves[slot].intersect(ray);
            // The traversal keeps exactly the hits nearer than its current `tmax`.
            if t < ray.tmax {
                barycentrics = (u, v);
            }
            t
        });
        found.then(|| Hit {
            t: hit.t,
            triangle: self.bvh.primitive_indices[hit.primitive_id as usize] as usize,
            barycentrics,
        })
    }

    /// Whether anything lies between `origin` and `origin + dir·distance`.
    pub fn occluded(&self, origin: Vec3, dir: Vec3, distance: f32) -> bool {
        let ray = Ray::new(origin.into(), dir.into(), 0.0, distance);
        !self
            .bvh
            .ray_traverse_miss(ray, |ray, slot| self.leaves[slot].intersect(ray).0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The precomputed test finds what `obvhs`'s own does, to the bit, on random rays, and its
    /// barycentrics are those of the hit point.
    #[test]
    fn leaf_triangles_hit_what_obvhs_triangles_hit() {
        let mut state = 1u64;
        let mut next = move || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1);
            ((state >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
        };
        let mut hits = 0;
        for _ in 0..20_000 {
            let mut v = || Vec3A::new(next(), next(), next());
            let t = Triangle {
                v0: v(),
                v1: v(),
                v2: v(),
            };
            // Aimed near the centroid, so that about half the rays hit.
            let origin = v() * 3.0;
            let aim = (t.v0 + t.v1 + t.v2) / 3.0 + v() * 0.3;
            let ray = Ray::new(origin, (aim - origin).normalize_or(Vec3A::X), 0.0, 8.0);
            let (ours, u, v) = LeafTriangle::new(&t).intersect(&ray);
            assert_eq!(ours.to_bits(), t.intersect(&ray).to_bits());
            if ours.is_finite() {
                hits += 1;
                // The barycentrics rebuild the hit point.
                let p = t.v0 * (1.0 - u - v) + t.v1 * u + t.v2 * v;
                let along = ray.origin + ray.direction * ours;
                assert!((p - along).length() < 1e-4, "{p} vs {along}");
            }
        }
        assert!(hits > 5000, "{hits} hits");
    }
}
