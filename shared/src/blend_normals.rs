//! Which surfaces' diffuse cones read levels blended beforehand for their directions. A flat
//! wall's pixels share one normal, so their nine diffuse cones share nine directions, and each
//! texel of an anisotropic level above 0 can be blended once per direction and frame instead
//! of once per sample that reads it (CPU: `reference/src/diffuse_blends.rs`; GPU: the
//! `blend_levels` pass of `gpu/shader/shade.wgsl`). The choice is made here, on the host,
//! from the triangles, so that both backends blend the same normals and the GPU knows its
//! buffer's size before the G-buffer exists. Blends change the speed, never the bytes: a
//! pixel whose normal is not chosen blends its faces as it samples, to the same integers.

use std::collections::HashMap;

use crate::fixed::{dot12, normalize3, sub3};
use crate::types::{
    flags, FrameParams, KernelMaterial, RasterTriangle, DIFFUSE_CONES, SUBPIXEL_BITS,
};

/// At most this many blended normals: the GPU's parameter block holds their list.
pub const MAX_BLEND_NORMALS: usize = 16;

/// At most this many bytes of blended levels (8 bytes a texel): at 64³ a normal's nine
/// directions take 2.7 MB, at 128³ 21.6 MB (six normals: the frame 6% faster on the CPU and
/// 15% on llvmpipe than with three, for 70 MB more), at 256³ 173 MB (none). On the GPU they
/// have a buffer of their own, a texel's two words side by side (one 8-byte load), within a
/// 128 MiB binding (129 MB, 124 MiB, at 128³).
pub const BLEND_BUDGET: u64 = 128 << 20;

/// A normal's pixels must number at least its levels' texels over this, for blending them
/// nine times to cost less than the blends its cones' samples would do (about 120 texel
/// blends per cone, counted on the default scene).
const TEXELS_PER_PIXEL: u64 = 64;

/// The texels of an anisotropic grid's levels above 0: one direction's blended copy.
pub fn blended_texels(p: &FrameParams) -> u64 {
    (1..p.levels)
        .map(|l| ((p.resolution >> l) as u64).pow(3))
        .sum()
}

/// How many normals a frame of `p` may blend: as many as [`BLEND_BUDGET`] holds, at most
/// [`MAX_BLEND_NORMALS`], none for an isotropic grid or a frame that traces no diffuse cones.
/// The GPU makes room for this many, so that a frame's buffers do not change with the
/// scene's normals (an animation's, which turn from frame to frame).
pub fn blend_capacity(p: &FrameParams) -> usize {
    let cones = p.has(flags::INDIRECT_DIFFUSE) || p.has(flags::AMBIENT_OCCLUSION);
    if !p.has(flags::ANISOTROPIC) || !cones || p.levels < 2 {
        return 0;
    }
    let bytes = blended_texels(p) * 8 * DIFFUSE_CONES as u64;
    ((BLEND_BUDGET / bytes) as usize).min(MAX_BLEND_NORMALS)
}

/// The normals whose diffuse cones read blended levels, most pixels first: those of flat
/// triangles (three equal vertex normals: the G-buffer's normal there is theirs, turned to
/// the camera) of diffuse opaque materials, counted by screen area, that enough pixels share
/// to pay for their blends, at most [`blend_capacity`].
pub fn blend_normals(
    p: &FrameParams,
    triangles: &[RasterTriangle],
    materials: &[KernelMaterial],
) -> Vec<[i32; 3]> {
    let capacity = blend_capacity(p);
    if capacity == 0 {
        return Vec::new();
    }
    let mut area: HashMap<[i32; 3], i64> = HashMap::new();
    for t in triangles {
        let m = &materials[t.material as usize];
        let flat = t.normal[1] == t.normal[0] && t.normal[2] == t.normal[0];
        if !flat || m.diffuse.iter().all(|&c| c <= 0) || m.transparency >= crate::fixed::ONE {
            continue;
        }
        // The G-buffer's normal: the vertices' normalized, turned toward the eye (at the
        // centroid here, at the pixel there: they differ only edge on).
        let mut n = normalize3(t.normal[0]);
        let centroid =
            [0, 1, 2].map(|c| (t.position.iter().map(|v| v[c] as i64).sum::<i64>() / 3) as i32);
        if dot12(n, normalize3(sub3(p.eye, centroid))) < 0 {
            n = n.map(|c| -c);
        }
        let [a, b, c] = t.xy.map(|v| v.map(|x| x as i64));
        let twice = ((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1])).abs();
        *area.entry(n).or_default() += twice;
    }
    let texels = blended_texels(p);
    let least = (texels / TEXELS_PER_PIXEL).max(1) as i64;
    // Pixels: twice the area in subpixel units, halved and scaled down.
    let mut by_pixels: Vec<([i32; 3], i64)> = area
        .into_iter()
        .map(|(n, twice)| (n, twice >> (2 * SUBPIXEL_BITS + 1)))
        .filter(|&(_, pixels)| pixels >= least)
        .collect();
    // Ties broken by the normal, so that the choice does not depend on the map's order.
    by_pixels.sort_unstable_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    by_pixels
        .into_iter()
        .take(capacity)
        .map(|(n, _)| n)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixed::ONE;
    use crate::settings::Settings;

    fn prepared(resolution: u32, f: fn(&mut Settings)) -> crate::Prepared {
        let scene = crate::builtin_scene("cornell").expect("built in");
        let mut settings = Settings {
            resolution,
            ..Settings::default()
        };
        f(&mut settings);
        crate::prepare::prepare(&scene, &settings).expect("prepares")
    }

    /// A screen-space triangle of `pixels`·2 pixels (a right triangle of legs `2·side`).
    fn triangle(side: i32, normal: [i32; 3], material: u32) -> RasterTriangle {
        let s = side << SUBPIXEL_BITS;
        RasterTriangle {
            xy: [[0, 0], [2 * s, 0], [0, 2 * s]],
            depth: [0; 3],
            inv_w: [1; 3],
            position: [[0; 3]; 3],
            normal: [normal; 3],
            material,
        }
    }

    /// The floor, big enough, is chosen and turned to the eye; a small triangle, a curved
    /// one and a mirror's are not; the largest comes first.
    #[test]
    fn the_large_flat_diffuse_normals_are_chosen() {
        let prep = prepared(64, |_| {});
        let p = prep.params;
        let least = (blended_texels(&p) / TEXELS_PER_PIXEL) as f64;
        let side = |pixels: f64| (pixels / 2.0).sqrt().ceil() as i32;
        let diffuse = prep.materials[0];
        assert!(diffuse.diffuse[0] > 0 && diffuse.transparency == 0);
        let mirror = KernelMaterial {
            diffuse: [0; 3],
            ..diffuse
        };
        let down = [0, -ONE, 0];
        let mut curved = triangle(side(least * 4.0), [ONE, 0, 0], 0);
        curved.normal[2] = [0, 0, ONE];
        let triangles = [
            triangle(side(least * 2.0), [0, 0, ONE], 0),
            triangle(side(least * 3.0), down, 0),
            triangle(side(least * 0.5), [ONE, 0, 0], 0),
            triangle(side(least * 4.0), [0, ONE, 0], 1),
            curved,
        ];
        let chosen = blend_normals(&p, &triangles, &[diffuse, mirror]);
        // The camera looks at the origin from +z: a normal facing away is turned around.
        let eye_side = |n: [i32; 3]| match dot12(n, normalize3(sub3(p.eye, [0; 3]))) < 0 {
            true => n.map(|c| -c),
            false => n,
        };
        assert_eq!(chosen, vec![eye_side(down), eye_side([0, 0, ONE])]);
    }

    /// The default scene at 64³ blends its walls' and boxes' normals; isotropic voxels and a
    /// frame without diffuse cones blend none; at 256³ the budget holds none.
    #[test]
    fn the_default_scene_blends_within_the_budget() {
        let prepare = |resolution, f: fn(&mut Settings)| {
            let prep = prepared(resolution, f);
            assert_eq!(
                prep.blend_normals,
                blend_normals(&prep.params, &prep.raster_triangles, &prep.materials)
            );
            prep.blend_normals.len()
        };
        let at_64 = prepare(64, |_| {});
        assert!((6..=MAX_BLEND_NORMALS).contains(&at_64), "{at_64} normals");
        assert_eq!(prepare(64, |s| s.anisotropic = false), 0);
        assert_eq!(
            prepare(64, |s| {
                s.indirect_diffuse = false;
                s.ambient_occlusion = false;
            }),
            0
        );
        assert_eq!(prepare(256, |_| {}), 0);
    }
}
