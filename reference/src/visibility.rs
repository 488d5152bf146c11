//! Visibility: an integer rasterizer that fills the G-buffer.
//!
//! One sample point per pixel (its centre `(x + 1/2, y + 1/2)`, or one of a supersampled
//! frame's points: `conetrace_shared::samples`) is tested against integer edge functions of the
//! snapped screen coordinates, with the top-left fill rule (a sample point exactly on an edge
//! belongs to the triangle when that edge is a top edge — horizontal, interior below — or a
//! left edge — interior to its right). Three passes make the depth test deterministic:
//!
//! 1. every covered pixel takes the minimum depth (atomic min);
//! 2. every covered pixel at exactly that depth takes the minimum triangle index, so ties go
//!    to the lower index;
//! 3. every pixel interpolates its winning triangle's attributes, perspective-correct.
//!
//! [`rasterize_twin`] transcribes `visibility.wgsl`; the fast path [`rasterize`] does passes 1
//! and 2 as one with a 64-bit atomic, and the tests hold the two byte-equal.
//!
//! A frame with transparent materials rasterizes a second layer too ([`Layer::Back`]): the
//! *farthest* surface of its transparent triangles at each pixel (maximum depth, ties to the
//! lower index), where a ray refracted into the object leaves it again.

use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};

use rayon::prelude::*;

use conetrace_shared::bounds::pixel_bounds;
use conetrace_shared::fixed::{bit_length, dot12, mul_shr, normalize3, sub3, ONE_Q15};
use conetrace_shared::types::{
    FrameParams, KernelMaterial, RasterTriangle, DEPTH_BITS, SUBPIXEL_BITS,
};

pub use conetrace_shared::frame::{GBuffer, NO_TRIANGLE};

/// `(b - a) × (p - a)`: positive when `p` is inside for a positively wound triangle.
fn edge(a: [i32; 2], b: [i32; 2], p: [i32; 2]) -> i32 {
    (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])
}

fn is_top_left(a: [i32; 2], b: [i32; 2]) -> bool {
    let dx = b[0] - a[0];
    let dy = b[1] - a[1];
    dy < 0 || (dy == 0 && dx > 0)
}

fn inside(e: i32, top_left: bool) -> bool {
    e > 0 || (e == 0 && top_left)
}

/// Barycentric weights in `Q15` of pixel `(x, y)` if the triangle covers its sample point
/// `point` (subpixel units from the pixel's corner). Edge values are shifted down until the
/// area fits 15 bits, then divided by it.
pub fn coverage(t: &RasterTriangle, x: i32, y: i32, point: [i32; 2]) -> Option<[i32; 3]> {
    let c = [
        (x << SUBPIXEL_BITS) + point[0],
        (y << SUBPIXEL_BITS) + point[1],
    ];
    let [v0, v1, v2] = t.xy;
    let e0 = edge(v1, v2, c);
    let e1 = edge(v2, v0, c);
    let e2 = edge(v0, v1, c);
    if !(inside(e0, is_top_left(v1, v2))
        && inside(e1, is_top_left(v2, v0))
        && inside(e2, is_top_left(v0, v1)))
    {
        return None;
    }
    let area = edge(v0, v1, v2);
    let shift = (bit_length(area as u32) as i32 - 15).max(0) as u32;
    let area_s = area >> shift;
    let b1 = ((e1 >> shift) << 15) / area_s;
    let b2 = ((e2 >> shift) << 15) / area_s;
    Some([ONE_Q15 - b1 - b2, b1, b2])
}

/// `a0 + w1·(a1 - a0) + w2·(a2 - a0)` for `Q15` weights.
fn interpolate(w: [i32; 3], a: [i32; 3]) -> i32 {
    a[0] + mul_shr(w[1], a[1] - a[0], 15) + mul_shr(w[2], a[2] - a[0], 15)
}

/// Depth at a covered pixel (`Q24`, affine in screen space).
pub fn pixel_depth(t: &RasterTriangle, b: [i32; 3]) -> u32 {
    interpolate(b, t.depth).clamp(0, (1 << DEPTH_BITS) - 1) as u32
}

/// Perspective-correct weights (`Q15`) from screen-space barycentrics.
pub fn perspective_weights(t: &RasterTriangle, b: [i32; 3]) -> [i32; 3] {
    let pc = [b[0] * t.inv_w[0], b[1] * t.inv_w[1], b[2] * t.inv_w[2]];
    let sum = ((pc[0] + pc[1] + pc[2]) >> 15).max(1);
    [pc[0] / sum, pc[1] / sum, pc[2] / sum]
}

/// A layer with the materials that say which triangles it keeps.
pub type LayerOf<'a> = (Layer, &'a [KernelMaterial]);

/// Which surface of each pixel a rasterization keeps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Layer {
    /// The nearest surface of every triangle: the G-buffer.
    Front,
    /// The farthest surface of the transparent triangles (material `transparency > 0`): the
    /// back layer, empty (depth 0, [`NO_TRIANGLE`]) where there is none.
    Back,
}

impl Layer {
    /// Whether the layer rasterizes triangle `t`.
    pub fn keeps(self, t: &RasterTriangle, materials: &[KernelMaterial]) -> bool {
        self == Layer::Front || materials[t.material as usize].transparency > 0
    }
}

/// Runs `f(triangle index, pixel index, barycentrics)` for every pixel whose sample `point`
/// is covered by a triangle of `layer`.
fn for_each_covered(
    triangles: &[RasterTriangle],
    p: &FrameParams,
    point: [i32; 2],
    layer: LayerOf<'_>,
    f: impl Fn(u32, usize, [i32; 3]) + Sync,
) {
    triangles.par_iter().enumerate().for_each(|(i, t)| {
        if !layer.0.keeps(t, layer.1) {
            return;
        }
        let (x0, x1, y0, y1) = pixel_bounds(t, p);
        (y0..=y1).into_par_iter().for_each(|y| {
            for x in x0..=x1 {
                if let Some(b) = coverage(t, x, y, point) {
                    f(i as u32, (y as u32 * p.width + x as u32) as usize, b);
                }
            }
        });
    });
}

/// Twin of the three passes of `visibility.wgsl`: the minimum depth per pixel (the maximum
/// in the back layer), then the minimum triangle index among the triangles at exactly that
/// depth, then the attributes; at sample `point` of every pixel.
pub fn rasterize_twin(
    triangles: &[RasterTriangle],
    p: &FrameParams,
    point: [i32; 2],
    layer: LayerOf<'_>,
) -> GBuffer {
    let pixels = (p.width * p.height) as usize;
    let back = layer.0 == Layer::Back;
    let depth = atomic_filled(pixels, if back { 0 } else { u32::MAX });
    for_each_covered(triangles, p, point, layer, |i, px, b| {
        let z = pixel_depth(&triangles[i as usize], b);
        if back {
            depth[px].fetch_max(z, Ordering::Relaxed);
        } else {
            depth[px].fetch_min(z, Ordering::Relaxed);
        }
    });
    let winner = atomic_filled(pixels, NO_TRIANGLE);
    for_each_covered(triangles, p, point, layer, |i, px, b| {
        if pixel_depth(&triangles[i as usize], b) == depth[px].load(Ordering::Relaxed) {
            winner[px].fetch_min(i, Ordering::Relaxed);
        }
    });
    let depth: Vec<u32> = depth.into_iter().map(AtomicU32::into_inner).collect();
    let triangle: Vec<u32> = winner.into_iter().map(AtomicU32::into_inner).collect();
    gbuffer(triangles, p, point, depth, triangle)
}

fn atomic_filled(len: usize, value: u32) -> Vec<AtomicU32> {
    (0..len).map(|_| AtomicU32::new(value)).collect()
}

/// Pass 3 over every pixel: the G-buffer of the winners.
fn gbuffer(
    triangles: &[RasterTriangle],
    p: &FrameParams,
    point: [i32; 2],
    depth: Vec<u32>,
    triangle: Vec<u32>,
) -> GBuffer {
    let pixels = depth.len();
    let (position, (normal, material)) = (0..pixels)
        .into_par_iter()
        .map(|px| {
            let (position, normal, material) = resolve_pixel(triangles, p, point, triangle[px], px);
            (position, (normal, material))
        })
        .unzip();
    GBuffer {
        width: p.width,
        height: p.height,
        depth,
        triangle,
        position,
        normal,
        material,
    }
}

/// The fast path of all three passes. The CPU has 64-bit atomics, so it makes passes 1 and 2 one: each
/// covered pixel takes the minimum of `depth << 32 | triangle`, which is the minimum depth and
/// then the lowest triangle index at that depth, the pair the WGSL twin finds in two passes
/// (WGSL has no 64-bit atomics). An uncovered pixel keeps `u64::MAX`: depth `u32::MAX` and
/// `NO_TRIANGLE`, as there. The back layer takes the maximum of `depth << 32 | !triangle`
/// (the maximum depth, then the lowest index), and an uncovered pixel keeps 0.
pub fn rasterize(
    triangles: &[RasterTriangle],
    p: &FrameParams,
    point: [i32; 2],
    layer: LayerOf<'_>,
) -> GBuffer {
    const _: () = assert!(NO_TRIANGLE == u32::MAX, "an uncovered pixel's low word");
    let pixels = (p.width * p.height) as usize;
    let back = layer.0 == Layer::Back;
    let empty = if back { 0 } else { u64::MAX };
    let kept: Vec<AtomicU64> = (0..pixels)
        .into_par_iter()
        .map(|_| AtomicU64::new(empty))
        .collect();
    for_each_covered(triangles, p, point, layer, |i, px, b| {
        let depth = (pixel_depth(&triangles[i as usize], b) as u64) << 32;
        if back {
            kept[px].fetch_max(depth | !i as u64, Ordering::Relaxed);
        } else {
            kept[px].fetch_min(depth | i as u64, Ordering::Relaxed);
        }
    });
    let (depth, triangle): (Vec<u32>, Vec<u32>) = kept
        .into_par_iter()
        .map(|n| {
            let n = n.into_inner();
            match (back, n) {
                (true, 0) => (0, NO_TRIANGLE),
                (true, _) => ((n >> 32) as u32, !(n as u32)),
                (false, _) => ((n >> 32) as u32, n as u32),
            }
        })
        .unzip();
    gbuffer(triangles, p, point, depth, triangle)
}

/// Pass 3 for one pixel: position, camera-facing normal and material of its winner at
/// sample `point`.
pub fn resolve_pixel(
    triangles: &[RasterTriangle],
    p: &FrameParams,
    point: [i32; 2],
    winner: u32,
    px: usize,
) -> ([i32; 3], [i32; 3], u32) {
    if winner == NO_TRIANGLE {
        return ([0; 3], [0; 3], 0);
    }
    let t = &triangles[winner as usize];
    let (x, y) = ((px as u32 % p.width) as i32, (px as u32 / p.width) as i32);
    // The winner covers this pixel by construction of pass 2.
    let b = coverage(t, x, y, point).unwrap_or([ONE_Q15, 0, 0]);
    let w = perspective_weights(t, b);
    let mut position = [0; 3];
    let mut normal = [0; 3];
    for c in 0..3 {
        position[c] = interpolate(w, [t.position[0][c], t.position[1][c], t.position[2][c]]);
        normal[c] = interpolate(w, [t.normal[0][c], t.normal[1][c], t.normal[2][c]]);
    }
    let mut normal = normalize3(normal);
    if dot12(normal, normalize3(sub3(p.eye, position))) < 0 {
        normal = [-normal[0], -normal[1], -normal[2]];
    }
    (position, normal, t.material)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fragments::tests::params;
    use conetrace_shared::samples::PIXEL_CENTRE as CENTRE;
    use conetrace_shared::VoxelizeMode;

    const FRONT: LayerOf<'static> = (Layer::Front, &[]);

    /// A triangle over the top-left half of the image at constant depth `depth` (`Q24`).
    fn flat(p: &FrameParams, depth: i32) -> RasterTriangle {
        let (w, h) = (
            (p.width as i32) << SUBPIXEL_BITS,
            (p.height as i32) << SUBPIXEL_BITS,
        );
        RasterTriangle {
            xy: [[0, 0], [w, 0], [0, h]],
            depth: [depth; 3],
            inv_w: [ONE_Q15; 3],
            position: [[0; 3]; 3],
            normal: [[0, 0, 4096]; 3],
            material: 0,
        }
    }

    #[test]
    fn the_nearest_triangle_wins_and_depth_ties_go_to_the_lower_index() {
        let p = params(16, VoxelizeMode::Surface);
        let px = (3 * p.width + 5) as usize;
        let winner = |tris: &[RasterTriangle]| {
            let g = rasterize(tris, &p, CENTRE, FRONT);
            (g.triangle[px], g.depth[px])
        };
        let (near, far) = (flat(&p, 1000), flat(&p, 2000));
        let nearest = winner(&[near]).1;
        assert!(nearest < winner(&[far]).1);
        assert_eq!(winner(&[far, near]), (1, nearest));
        assert_eq!(winner(&[near, far]), (0, nearest));
        assert_eq!(winner(&[far, near, near]), (1, nearest));
        let g = rasterize(&[], &p, CENTRE, FRONT);
        assert_eq!((g.triangle[px], g.depth[px]), (NO_TRIANGLE, u32::MAX));
        for tris in [vec![far, near, near], vec![near, far], vec![]] {
            assert_eq!(
                rasterize(&tris, &p, CENTRE, FRONT),
                rasterize_twin(&tris, &p, CENTRE, FRONT)
            );
        }
    }

    /// The back layer keeps the farthest transparent surface (ties to the lower index) and
    /// skips opaque triangles; the fast path and the twin agree.
    #[test]
    fn the_back_layer_keeps_the_farthest_transparent_surface() {
        let p = params(16, VoxelizeMode::Surface);
        let px = (3 * p.width + 5) as usize;
        let cornell = conetrace_shared::builtin_scene("cornell").unwrap();
        let white = conetrace_shared::prepare(&cornell, &Default::default())
            .unwrap()
            .materials[0];
        let materials = |transparency| KernelMaterial {
            transparency,
            ..white
        };
        let mats = [materials(0), materials(ONE_Q15 / 8)];
        let glass = |depth| RasterTriangle {
            material: 1,
            ..flat(&p, depth)
        };
        let back = (Layer::Back, &mats[..]);
        let layer = |tris: &[RasterTriangle]| {
            let g = rasterize(tris, &p, CENTRE, back);
            assert_eq!(g, rasterize_twin(tris, &p, CENTRE, back));
            (g.triangle[px], g.depth[px])
        };
        let (near, far) = (glass(1000), glass(2000));
        assert_eq!(layer(&[near, far]).0, 1);
        assert_eq!(layer(&[far, near, far]).0, 0);
        assert_eq!(
            layer(&[flat(&p, 3000), near]).0,
            1,
            "an opaque triangle is no back face"
        );
        assert_eq!(layer(&[flat(&p, 3000)]), (NO_TRIANGLE, 0));
    }
}
