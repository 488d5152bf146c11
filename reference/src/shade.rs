//! Composition of the final image from the G-buffer and the voxel grid, per pixel:
//!
//! `colour = indirect diffuse + indirect specular + emission + ambient·AO`, then mixed with the
//! refraction cone by the transparency, then plus the direct light of every point light
//! (Blinn-Phong, shadowed by a ray against the triangles, or soft-shadowed by one shadow cone
//! each with `direct_shadows = "cones"`); then gamma through the lookup table.
//! (The order follows the report's shader.) Each term has its toggle in `Settings`.
//!
//! A frame of several samples per pixel shades each sample's G-buffer in turn into a sum per
//! pixel ([`Shader::add_sample`]) and encodes their mean ([`resolve_samples`]).
//! The cones are traced through either reader of [`crate::cone`]: [`Shader::twin`] the WGSL
//! twin's, [`Shader::fast`] the fast path's; the per-pixel code is the same.

use rayon::prelude::*;

use conetrace_shared::curved_exit::curved_exit;
use conetrace_shared::fixed::{
    add3, dot12, isqrt, length3, lerp12, mul12, mul_shr, normalize3, pack_rgba8, scale_unit, sub3,
    ONE,
};
use conetrace_shared::gamma::quantize;
use conetrace_shared::samples::{resolve, SAMPLE_MAX};
use conetrace_shared::types::{flags, FrameParams, KernelMaterial, DIFFUSE_CONES};
use conetrace_shared::Prepared;

use crate::caustics::caustic_light;
use crate::cone::{diffuse_cones, diffuse_directions, trace_cone, ConeKind, ConeSchedule};
use crate::contact::near_surface;
use crate::diffuse_blends::DiffuseBlends;
use crate::grid::VoxelGrid;
use crate::light::{incoming, light_ray, reflectance, reflected};
use crate::sampler::{ConeTracing, TwinGrid};
use crate::shadow_rays::shadow_ray;
use crate::traced_grid::{Directed, TracedGrid};
use crate::visibility::{GBuffer, NO_TRIANGLE};

/// `v` mirrored about the unit normal `n`: `v - 2(n·v)n`.
pub fn reflect_dir(v: [i32; 3], n: [i32; 3]) -> [i32; 3] {
    let d = 2 * dot12(n, v);
    normalize3([
        v[0] - mul12(d, n[0]),
        v[1] - mul12(d, n[1]),
        v[2] - mul12(d, n[2]),
    ])
}

/// Snell's law for the incident unit vector `v`, unit normal `n` facing against `v`, and
/// `eta = n1/n2` (`Q12`): the refracted direction, or `None` on total internal reflection.
pub fn snell(v: [i32; 3], n: [i32; 3], eta: i32) -> Option<[i32; 3]> {
    let cos_i = -dot12(n, v);
    let sin2_t = mul12(mul12(eta, eta), ONE - mul12(cos_i, cos_i));
    let k = ONE - sin2_t;
    if k < 0 {
        return None;
    }
    let cos_t = isqrt((k as u32) << 12) as i32;
    let a = mul12(eta, cos_i) - cos_t;
    Some(normalize3(
        [0, 1, 2].map(|c| mul12(eta, v[c]) + mul12(a, n[c])),
    ))
}

/// [`snell`]'s direction; total internal reflection returns the mirror direction.
pub fn refract_dir(v: [i32; 3], n: [i32; 3], eta: i32) -> [i32; 3] {
    snell(v, n, eta).unwrap_or_else(|| reflect_dir(v, n))
}

/// The step schedules of the frame's cone apertures: diffuse, shadow, and each material's
/// specular (and refraction) cone.
pub struct Cones<'a> {
    diffuse: ConeSchedule<'a>,
    shadow: ConeSchedule<'a>,
    specular: Vec<ConeSchedule<'a>>,
}

impl<'a> Cones<'a> {
    pub fn new(prep: &'a Prepared) -> Self {
        let p = &prep.params;
        let scale = &prep.opacity_scale;
        Cones {
            diffuse: ConeSchedule::new(p, p.diffuse_aperture, scale),
            shadow: ConeSchedule::new(p, p.shadow_aperture, scale),
            specular: prep
                .materials
                .iter()
                .map(|m| ConeSchedule::new(p, m.specular_aperture, scale))
                .collect(),
        }
    }
}

fn any_positive(c: [i32; 3]) -> bool {
    c[0] > 0 || c[1] > 0 || c[2] > 0
}

/// Where a cone refracted into a transparent pixel's object leaves it, refracted again with
/// `eta_exit` and starting `cone_start` beyond it: where it meets the sphere that fits the
/// front surface and the back layer's behind it (`curved_exit`); else, as through a slab, as
/// far along the ray as the back surface lies behind the pixel, through that surface's normal
/// (it faces the camera, so against the ray inside); or, where the pixel has no back surface
/// behind its front one, straight on from inside the front surface.
fn refraction_exit(
    p: &FrameParams,
    m: &KernelMaterial,
    view: [i32; 3],
    inside: [i32; 3],
    (g, px): (&GBuffer, usize),
    back: Option<&GBuffer>,
) -> ([i32; 3], [i32; 3]) {
    let pos = g.position[px];
    match back {
        Some(b) if b.triangle[px] != NO_TRIANGLE && b.depth[px] > g.depth[px] => {
            let (exit, nb) = curved_exit(pos, g.normal[px], b.position[px], b.normal[px], inside)
                .unwrap_or_else(|| {
                    let thickness = length3(sub3(b.position[px], pos));
                    (add3(pos, scale_unit(inside, thickness)), b.normal[px])
                });
            let out = snell(inside, nb, m.eta_exit).unwrap_or_else(|| {
                let d = 2 * dot12(view, inside);
                normalize3([0, 1, 2].map(|c| mul12(d, inside[c]) - view[c]))
            });
            let start = nb.map(|c| mul12(c, p.cone_start));
            (sub3(exit, start), out)
        }
        _ => (
            sub3(pos, g.normal[px].map(|c| mul12(c, p.cone_start))),
            inside,
        ),
    }
}

/// Linear `Q12` radiance of one pixel; `back` is the back layer, in a frame with transparent
/// materials. Its diffuse cones read `diffuse` (one reader per cone) along `dirs` (computed
/// here where `None`), the others `grid`.
pub fn shade_pixel<G: ConeTracing>(
    prep: &Prepared,
    cones: &Cones<'_>,
    (grid, diffuse, dirs): (&G, [&G; DIFFUSE_CONES], Option<&[[i32; 3]; DIFFUSE_CONES]>),
    g: &GBuffer,
    back: Option<&GBuffer>,
    px: usize,
) -> [i32; 3] {
    let p = &prep.params;
    if g.triangle[px] == NO_TRIANGLE {
        return p.background;
    }
    let material = g.material[px] as usize;
    let m: &KernelMaterial = &prep.materials[material];
    let specular_cone = &cones.specular[material];
    let pos = g.position[px];
    let n = g.normal[px];
    let view = normalize3(sub3(pos, p.eye));
    let to_eye = [-view[0], -view[1], -view[2]];
    let offset = [
        mul12(n[0], p.cone_start),
        mul12(n[1], p.cone_start),
        mul12(n[2], p.cone_start),
    ];
    let origin = add3(pos, offset);
    let opaque = ONE - m.transparency;
    let mut color = [0; 3];
    // What faces the surface nearer than the cones start (the same opacity in either grid).
    let near = if p.has(flags::CONTACT) {
        near_surface(diffuse[0], p, pos, n)
    } else {
        [0; 4]
    };

    let wants_ao = p.has(flags::AMBIENT_OCCLUSION) && p.ambient > 0;
    let diffuse_surface = any_positive(m.diffuse) && opaque > 0;
    if diffuse_surface && (p.has(flags::INDIRECT_DIFFUSE) || wants_ao) {
        let dirs = dirs.copied().unwrap_or_else(|| diffuse_directions(p, n));
        let (radiance, occlusion) = diffuse_cones((diffuse, &dirs), p, &cones.diffuse, origin, n);
        // The cones' light is seen behind what faces the surface nearer than they start.
        let behind = ONE - near[3];
        let radiance = [0, 1, 2].map(|c| near[c] + mul12(behind, radiance[c]));
        let occlusion = near[3] + mul12(behind, occlusion);
        if p.has(flags::INDIRECT_DIFFUSE) {
            let through_glass = if p.has(flags::CAUSTICS) {
                caustic_light(&prep.caustics, p.resolution, pos, n)
            } else {
                [0; 3]
            };
            for c in 0..3 {
                color[c] += mul12(
                    mul12(m.diffuse[c], radiance[c] + through_glass[c]),
                    p.indirect_diffuse_strength,
                );
            }
        }
        let ao = if p.has(flags::AMBIENT_OCCLUSION) {
            ONE - occlusion
        } else {
            ONE
        };
        for c in 0..3 {
            color[c] += mul12(mul12(m.diffuse[c], p.ambient), ao);
        }
    } else if diffuse_surface {
        for c in 0..3 {
            color[c] += mul12(m.diffuse[c], p.ambient);
        }
    }
    if p.has(flags::INDIRECT_SPECULAR) && any_positive(m.specular) && opaque > 0 {
        let r = trace_cone(
            grid,
            p,
            origin,
            reflect_dir(view, n),
            specular_cone,
            p.cone_max_distance,
            ConeKind::Radiance,
        );
        for c in 0..3 {
            color[c] += mul12(mul12(m.specular[c], r[c]), p.indirect_specular_strength);
        }
    }
    for c in 0..3 {
        color[c] += m.emission[c];
    }
    if p.has(flags::REFRACTION) && m.transparency > 0 {
        let into = refract_dir(view, n, m.eta);
        let (origin, dir) = refraction_exit(p, m, view, into, (g, px), back);
        let r = trace_cone(
            grid,
            p,
            origin,
            dir,
            specular_cone,
            p.cone_max_distance,
            ConeKind::Radiance,
        );
        for c in 0..3 {
            color[c] = lerp12(color[c], mul12(m.refraction_tint[c], r[c]), m.transparency);
        }
    }
    if p.has(flags::DIRECT) {
        for light in &prep.lights {
            let ray = light_ray(light, pos);
            let toward_eye = reflectance(m, n, ray.dir, to_eye, opaque, p);
            let lit = reflected(incoming(light, &ray, p), toward_eye);
            if !any_positive(lit) {
                continue;
            }
            let visibility = if p.has(flags::SHADOWS) && p.has(flags::SHADOW_RAYS) {
                shadow_ray(&prep.shadow_bvh, p, pos, n, light.position)
            } else if p.has(flags::SHADOWS) {
                let reach = ray.distance - p.cone_start - ONE;
                let cone = trace_cone(
                    grid,
                    p,
                    origin,
                    ray.dir,
                    &cones.shadow,
                    reach,
                    ConeKind::Shadow,
                );
                mul12(ONE - near[3], ONE - cone[3])
            } else {
                ONE
            };
            for c in 0..3 {
                color[c] += mul_shr(lit[c], visibility, 12);
            }
        }
    }
    color
}

/// The display RGBA8 image of a frame of one sample per pixel from its G-buffer (and back
/// layer), by the fast path.
pub fn shade_image(
    prep: &Prepared,
    grid: &VoxelGrid,
    g: &GBuffer,
    back: Option<&GBuffer>,
) -> Vec<u32> {
    let mut sums = vec![[0; 3]; g.depth.len()];
    Shader::fast(prep, grid).add_sample(g, back, &mut sums);
    resolve_samples(prep, &sums)
}

/// The grid as one of the cone tracer's readers sees it.
/// Each beside the grid of one bounce more that the specular, refraction and shadow cones
/// read, where the frame has one (`Shader::with_ahead`): a reader of the same kind.
enum Reader<'a> {
    Fast(TracedGrid, Option<TracedGrid>),
    Twin(TwinGrid<'a>, Option<TwinGrid<'a>>),
}

/// What shading a frame reads, made once per frame and used for each of its sample points:
/// the grid through a cone reader (the fast path's zero-bordered copy is a copy of every
/// level), the grid of one bounce more that the specular, refraction and shadow cones read
/// where the frame has one, and the cones' step schedules.
pub struct Shader<'a> {
    prep: &'a Prepared,
    reader: Reader<'a>,
    cones: Cones<'a>,
}

impl Shader<'_> {
    /// Shading by the fast path.
    pub fn fast<'a>(prep: &'a Prepared, grid: &'a VoxelGrid) -> Shader<'a> {
        Shader {
            prep,
            reader: Reader::Fast(TracedGrid::new(grid), None),
            cones: Cones::new(prep),
        }
    }

    /// Shading with the cones traced as `cone.wgsl` traces them.
    pub fn twin<'a>(prep: &'a Prepared, grid: &'a VoxelGrid) -> Shader<'a> {
        Shader {
            prep,
            reader: Reader::Twin(TwinGrid::new(grid), None),
            cones: Cones::new(prep),
        }
    }

    /// Adds every pixel's linear `Q12` colour at one sample point (whose G-buffer `g` and
    /// back layer `back` are), clamped to `0..=SAMPLE_MAX`, to its sum in `sums`, pixel by
    /// pixel in parallel. The fast path first blends the grid for the diffuse cones of the
    /// frame's blended normals.
    pub fn add_sample(&self, g: &GBuffer, back: Option<&GBuffer>, sums: &mut [[i32; 3]]) {
        let (prep, cones) = (self.prep, &self.cones);
        let add = |sum: &mut [i32; 3], color: [i32; 3]| {
            for c in 0..3 {
                sum[c] += color[c].clamp(0, SAMPLE_MAX);
            }
        };
        match &self.reader {
            Reader::Fast(traced, ahead) => {
                let blends = DiffuseBlends::new(&prep.params, traced, &prep.blend_normals);
                let ahead = ahead.as_ref().unwrap_or(traced);
                let plain = Directed::plain(ahead);
                sums.par_iter_mut().enumerate().for_each(|(px, sum)| {
                    // A pixel without blends reads the grid itself, as fast as before them.
                    let color = match blends.directed(traced, g.normal[px]) {
                        Some((diffuse, dirs)) => {
                            let readers = (&plain, diffuse.each_ref(), Some(dirs));
                            shade_pixel(prep, cones, readers, g, back, px)
                        }
                        None => {
                            let readers = (ahead, [traced; DIFFUSE_CONES], None);
                            shade_pixel(prep, cones, readers, g, back, px)
                        }
                    };
                    add(sum, color);
                });
            }
            Reader::Twin(twin, ahead) => {
                let ahead = ahead.as_ref().unwrap_or(twin);
                sums.par_iter_mut().enumerate().for_each(|(px, sum)| {
                    let readers = (ahead, [twin; DIFFUSE_CONES], None);
                    add(sum, shade_pixel(prep, cones, readers, g, back, px));
                });
            }
        }
    }
}

impl<'a> Shader<'a> {
    /// The same shading, its specular, refraction and shadow cones reading `grid`, of one
    /// bounce more (`Prepared::specular_extra_bounce`), through a reader of the same kind.
    pub fn with_ahead(self, grid: &'a VoxelGrid) -> Self {
        let reader = match self.reader {
            Reader::Fast(traced, _) => Reader::Fast(traced, Some(TracedGrid::new(grid))),
            Reader::Twin(twin, _) => Reader::Twin(twin, Some(TwinGrid::new(grid))),
        };
        Shader { reader, ..self }
    }
}

/// The display RGBA8 image from the sums of every pixel's `samples_per_pixel` samples: their
/// rounded mean, encoded.
pub fn resolve_samples(prep: &Prepared, sums: &[[i32; 3]]) -> Vec<u32> {
    let n = prep.params.samples_per_pixel;
    sums.par_iter()
        .enumerate()
        .map(|(px, sum)| encode_pixel(prep, sum.map(|s| resolve(s, n)), px))
        .collect()
}

/// Display RGBA8 of pixel `px`'s linear `Q12` colour: clamped to `0..=1.0`, the gamma table,
/// then rounded or dithered to 8 bits.
pub fn encode_pixel(prep: &Prepared, color: [i32; 3], px: usize) -> u32 {
    let p = &prep.params;
    let (x, y) = (px as u32 % p.width, px as u32 / p.width);
    let [r, g, b] = color.map(|c| {
        let value = prep.gamma_lut[c.clamp(0, ONE) as usize];
        quantize(value, x, y, p.has(flags::DITHER))
    });
    pack_rgba8(r, g, b, 255)
}
