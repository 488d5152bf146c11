//! A point light's shadow at a pixel as a segment tested against the triangles
//! (`direct_shadows = "rays"`), twin of `gpu/shader/shadow_rays.wgsl`: the nodes of the
//! host's hierarchy ([`conetrace_shared::shadow_bvh`]) in depth-first order, each box the
//! segment meets opened, every triangle it crosses multiplying the light by its
//! transmittance. All in shadow units, where every product is exact (the module
//! documentation there bounds them); the WGSL holds the `i64` triple products as two `i32`
//! halves (`split_dot`), exact alike.

use conetrace_shared::bounds::projection_axes;
use conetrace_shared::fixed::{mul12, ONE};
use conetrace_shared::shadow_bvh::{ShadowBvh, SHADOW_OFFSET, SHADOW_SHIFT};
use conetrace_shared::types::{FrameParams, ShadowNode, ShadowTriangle, VoxelTriangle};

/// A grid position (`Q12`, clamped to `[-N, 2N]` voxels) in shadow units.
pub fn shadow_point(p: &FrameParams, q12: [i32; 3]) -> [i32; 3] {
    let n = p.resolution as i32;
    // Q12 to voxel coordinates is a shift by 12 - coord_bits, then SHADOW_SHIFT more.
    let shift = 12 - p.coord_bits + SHADOW_SHIFT;
    q12.map(|c| c.clamp(-n << 12, (2 * n) << 12) >> shift)
}

/// The share of a light at `light` (grid `Q12`) that reaches the surface at `pos` with unit
/// normal `n`: `ONE` unless triangles lie between, the product of their transmittances
/// (in depth-first order) where they do.
pub fn shadow_ray(
    bvh: &ShadowBvh,
    p: &FrameParams,
    pos: [i32; 3],
    n: [i32; 3],
    light: [i32; 3],
) -> i32 {
    shadow_ray_from(bvh, shadow_point(p, pos), n, shadow_point(p, light))
}

/// Where in its voxel a fragment's shadow rays start: eighths of a voxel from its centre along
/// the two axes across its triangle's dominant one, a rotated grid of four, so that a
/// shadow's edge at any angle passes between them at four places. One ray from the centre
/// made every voxel lit or dark, and the edge of a shadow a staircase of voxels, which a
/// mirror shows.
pub const FRAGMENT_SHADOW_POINTS: [[i32; 2]; 4] = [[1, 3], [3, -1], [-1, -3], [-3, 1]];

/// [`shadow_ray`] for a voxel fragment (shadowed injection): the mean of the rays from the
/// [`FRAGMENT_SHADOW_POINTS`] of its voxel (grid `Q12`), each moved along its triangle's
/// normal onto the triangle's plane, where the surface is, not up to a voxel in front of or
/// behind it.
pub fn fragment_shadow_ray(
    bvh: &ShadowBvh,
    p: &FrameParams,
    center: [i32; 3],
    tri: &VoxelTriangle,
    light: [i32; 3],
) -> i32 {
    let (u, t) = projection_axes(tri.axis);
    let v0 = tri.v[0].map(|x| x >> SHADOW_SHIFT);
    let n = tri.normal;
    let l = shadow_point(p, light);
    let mut sum = 0;
    for [a, b] in FRAGMENT_SHADOW_POINTS {
        let mut q = center;
        q[u] += a * (ONE / 8);
        q[t] += b * (ONE / 8);
        let c = shadow_point(p, q);
        // The point's height over the plane, shadow units: a difference below 2^13 times Q12.
        let height = ((c[0] - v0[0]) * n[0] + (c[1] - v0[1]) * n[1] + (c[2] - v0[2]) * n[2]) >> 12;
        let on_plane = [0, 1, 2].map(|k| c[k] - ((n[k] * height) >> 12));
        sum += shadow_ray_from(bvh, on_plane, n, l);
    }
    // The mean of four, rounding halves up.
    (sum + 2) >> 2
}

/// The walk of [`shadow_ray`] from `start` to `l`, both in shadow units.
fn shadow_ray_from(bvh: &ShadowBvh, start: [i32; 3], n: [i32; 3], l: [i32; 3]) -> i32 {
    // The start off the surface: SHADOW_OFFSET units times the normal, floored.
    let o = [0, 1, 2].map(|i| start[i] + ((n[i] * SHADOW_OFFSET) >> 12));
    let mut visibility = ONE;
    // The root's skip is the node count (the GPU's buffer may hold more, or a zeroed one).
    let end = bvh.nodes.first().map_or(0, |root| root.skip as usize);
    let mut i = 0;
    while i < end {
        let node = &bvh.nodes[i];
        if !segment_meets_box(o, l, node) {
            i = node.skip as usize;
            continue;
        }
        if node.leaf == 0 {
            i += 1;
            continue;
        }
        let first = (node.leaf >> 3) as usize;
        for t in &bvh.triangles[first..first + (node.leaf & 7) as usize] {
            if segment_crosses(o, l, t) {
                visibility = mul12(visibility, t.transmittance);
                if visibility == 0 {
                    return 0;
                }
            }
        }
        i = node.skip as usize;
    }
    visibility
}

/// Whether the segment `o`–`l` may meet the node's box: false only where an axis separates
/// them (the box's three, then the three across the segment), so never for a box it meets.
pub fn segment_meets_box(o: [i32; 3], l: [i32; 3], node: &ShadowNode) -> bool {
    // Doubled: the box's centre and extent, the centres' offset, the segment's half length.
    let h = [0, 1, 2].map(|k| node.hi[k] - node.lo[k]);
    let t = [0, 1, 2].map(|k| node.lo[k] + node.hi[k] - o[k] - l[k]);
    let d = [0, 1, 2].map(|k| l[k] - o[k]);
    for k in 0..3 {
        if t[k].abs() > h[k] + d[k].abs() {
            return false;
        }
    }
    for k in 0..3 {
        let (a, b) = ((k + 1) % 3, (k + 2) % 3);
        if (t[a] * d[b] - t[b] * d[a]).abs() > h[a] * d[b].abs() + h[b] * d[a].abs() {
            return false;
        }
    }
    true
}

/// Whether the segment `o`–`l` crosses the triangle: its line through the triangle (three
/// triple products of one sign) and its ends strictly on either side of the triangle's plane
/// (a segment in the plane, or ending on it, crosses nothing), its start not within
/// [`SHADOW_OFFSET`] of that plane. The last keeps a pixel in a corner lit: rounded to shadow
/// units it can lie a unit behind the other wall's plane, where a segment to a light in the
/// room would cross that wall at its edge. (A thin single sheet standing on a floor leaves a
/// strip of that width at its foot unshadowed; a closed object has another face in the way.) A line through an edge crosses
/// one of the two triangles that share it, not both ([`edge_keeps`]).
pub fn segment_crosses(o: [i32; 3], l: [i32; 3], t: &ShadowTriangle) -> bool {
    let v = [t.a, t.b, t.c];
    let a = v.map(|v| [0, 1, 2].map(|k| (v[k] - o[k]) as i64));
    let d = [0, 1, 2].map(|k| (l[k] - o[k]) as i64);
    let c12 = cross(a[1], a[2]);
    // Edge k runs from vertex k + 1 to vertex k + 2.
    let edges = [
        dot(d, c12).signum(),
        dot(d, cross(a[2], a[0])).signum(),
        dot(d, cross(a[0], a[1])).signum(),
    ];
    let facing = edges[0] + edges[1] + edges[2];
    if edges.iter().any(|&s| s * facing < 0) || facing == 0 {
        return false;
    }
    for k in 0..3 {
        if edges[k] == 0 && !edge_keeps(v[(k + 1) % 3], v[(k + 2) % 3], facing > 0) {
            return false;
        }
    }
    // Six times the signed volumes of (o, triangle) and (l, triangle).
    let side_o = dot(a[0], c12);
    let normal = cross(
        [0, 1, 2].map(|k| a[1][k] - a[0][k]),
        [0, 1, 2].map(|k| a[2][k] - a[0][k]),
    );
    let side_l = side_o - dot(normal, d);
    // |side_o| / |normal| is the start's distance from the plane; |normal|∞ stands for |normal|.
    let largest = normal.map(i64::abs).into_iter().max().unwrap_or(0);
    let near = side_o.abs() < SHADOW_OFFSET as i64 * largest;
    !near && side_o.signum() * side_l.signum() < 0
}

/// Whether a line through the edge `p`–`q` of a triangle it otherwise crosses, the triangle
/// turned `positive` to it, crosses this one. The triangle across the edge holds it the other
/// way round, or is turned the other way: either flips the answer, so exactly one keeps it.
pub fn edge_keeps(p: [i32; 3], q: [i32; 3], positive: bool) -> bool {
    (p < q) == positive
}

fn cross(a: [i64; 3], b: [i64; 3]) -> [i64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn dot(a: [i64; 3], b: [i64; 3]) -> i64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(z: i32, transmittance: i32) -> [ShadowTriangle; 2] {
        let t = |a, b, c| ShadowTriangle {
            a,
            transmittance,
            b,
            c,
        };
        [
            t([0, 0, z], [100, 0, z], [100, 100, z]),
            t([0, 0, z], [100, 100, z], [0, 100, z]),
        ]
    }

    fn bvh(triangles: &[ShadowTriangle]) -> ShadowBvh {
        let (mut lo, mut hi) = ([i32::MAX; 3], [i32::MIN; 3]);
        for t in triangles {
            for v in [t.a, t.b, t.c] {
                for k in 0..3 {
                    lo[k] = lo[k].min(v[k]);
                    hi[k] = hi[k].max(v[k]);
                }
            }
        }
        ShadowBvh {
            nodes: vec![ShadowNode {
                lo,
                skip: 1,
                hi,
                leaf: (triangles.len() as u32) & 7,
            }],
            triangles: triangles.to_vec(),
        }
    }

    #[test]
    fn a_segment_through_a_square_is_blocked_and_one_beside_it_is_not() {
        let [a, b] = square(50, 0);
        for (o, l, hit) in [
            ([30, 60, 0], [60, 30, 100], true),
            // Through the shared diagonal: the closed triangles leave no crack.
            ([50, 50, 0], [50, 50, 100], true),
            ([150, 50, 0], [150, 50, 100], false),
            // Ends short of the plane, or on it.
            ([30, 60, 0], [30, 60, 49], false),
            ([30, 60, 0], [30, 60, 50], false),
            // In the plane.
            ([-10, 50, 50], [110, 50, 50], false),
        ] {
            let any = segment_crosses(o, l, &a) || segment_crosses(o, l, &b);
            assert_eq!(any, hit, "{o:?} -> {l:?}");
            assert_eq!(any, segment_crosses(l, o, &a) || segment_crosses(l, o, &b));
        }
    }

    #[test]
    fn a_box_the_segment_crosses_is_opened_and_one_it_passes_is_not() {
        let node = |lo, hi| ShadowNode {
            lo,
            skip: 1,
            hi,
            leaf: 0,
        };
        let cube = node([10, 10, 10], [20, 20, 20]);
        assert!(segment_meets_box([0, 0, 0], [30, 30, 30], &cube));
        assert!(segment_meets_box([15, 15, 15], [15, 15, 15], &cube));
        assert!(!segment_meets_box([0, 0, 0], [5, 5, 5], &cube));
        // Past the cube's edge diagonally, where only an axis across the segment separates.
        assert!(!segment_meets_box(
            [0, 25, 15],
            [25, 0, 15],
            &node([0, 0, 0], [10, 10, 30])
        ));
        assert!(segment_meets_box(
            [0, 18, 15],
            [18, 0, 15],
            &node([0, 0, 0], [10, 10, 30])
        ));
    }

    /// A conservative voxel's centre can lie behind its own surface: its fragment's ray leaves
    /// from the surface instead, which its own triangle then does not shadow.
    #[test]
    fn a_fragment_behind_its_surface_sees_the_light_from_the_surface() {
        let p = crate::fragments::tests::params(64, conetrace_shared::VoxelizeMode::Conservative);
        // 64³: a voxel is 128 voxel units, 32 shadow units; the floor at z = 10 voxels.
        let floor = conetrace_shared::snap::voxel_triangle(
            [[0, 0, 1280], [400, 0, 1280], [400, 400, 1280]],
            [0, 0, ONE],
            0,
        );
        let bvh = bvh(&square(320, 0));
        let q12 = |v: [f64; 3]| v.map(|c| (c * ONE as f64) as i32);
        let center = q12([1.5, 1.5, 9.5]);
        let light = q12([2.0, 2.0, 20.0]);
        assert_eq!(shadow_ray(&bvh, &p, center, [0, 0, ONE], light), 0);
        assert_eq!(fragment_shadow_ray(&bvh, &p, center, &floor, light), ONE);
        // Under the floor, the light above it is shadowed from the surface as well.
        let below = q12([2.0, 2.0, 2.0]);
        let down = conetrace_shared::snap::voxel_triangle(floor.v, [0, 0, -ONE], 0);
        assert_eq!(fragment_shadow_ray(&bvh, &p, below, &down, light), 0);
    }

    /// A voxel that a shadow's edge crosses is lit in part: of its four shadow points, one
    /// lies in the shadow of a square's edge; the voxels either side are wholly lit and dark.
    #[test]
    fn a_fragment_at_a_shadows_edge_is_partly_lit() {
        let p = crate::fragments::tests::params(64, conetrace_shared::VoxelizeMode::Conservative);
        // 64³: a voxel is 128 voxel units, 32 shadow units; the floor at z = 10 voxels, the
        // square at 15 voxels (480 shadow units) over x < 3.125 voxels.
        let floor = conetrace_shared::snap::voxel_triangle(
            [[0, 0, 1280], [1280, 0, 1280], [1280, 1280, 1280]],
            [0, 0, ONE],
            0,
        );
        let bvh = bvh(&square(480, 0));
        let q12 = |v: [f64; 3]| v.map(|c| (c * ONE as f64) as i32);
        // The light over x = 3 voxels: the shadow's edge on the floor at x = 3.139, past the
        // voxel's point at 3.125 and short of those at 3.375, 3.625 and 3.875.
        let light = q12([3.0, 1.5, 60.0]);
        let at = |x: f64| fragment_shadow_ray(&bvh, &p, q12([x, 1.5, 9.5]), &floor, light);
        assert_eq!(at(3.5), 3 * ONE / 4, "three of four lit");
        assert_eq!(at(2.5), 0, "in the shadow");
        assert_eq!(at(4.5), ONE, "beside it");
    }

    #[test]
    fn glass_passes_its_transmittance_per_crossing() {
        let glass = ONE / 2;
        let mut tris = square(30, glass).to_vec();
        tris.extend(square(60, glass));
        let p = crate::fragments::tests::params(64, conetrace_shared::VoxelizeMode::Conservative);
        let scale = 1 << (12 - p.coord_bits + SHADOW_SHIFT);
        let below = [40 * scale, 40 * scale, 0];
        let above = [40 * scale, 40 * scale, 90 * scale];
        let up = [0, 0, ONE];
        assert_eq!(shadow_ray(&bvh(&tris[..4]), &p, below, up, above), ONE / 4);
        assert_eq!(shadow_ray(&bvh(&tris[..2]), &p, below, up, above), ONE / 2);
        let beside = [140 * scale, 40 * scale, 90 * scale];
        assert_eq!(
            shadow_ray(
                &bvh(&tris[..4]),
                &p,
                [140 * scale, 40 * scale, 0],
                up,
                beside
            ),
            ONE
        );
    }
}
