//! Monte Carlo ground truth: a path tracer of the very same [`Scene`], in floating point (it is
//! the yardstick, not a kernel of the bit-exact pipeline). Closest-hit and shadow rays go
//! through an `obvhs` CWBVH. Next-event estimation samples every point light (radiant
//! intensity `color × intensity`, inverse-square falloff) and one emissive triangle (by area ×
//! luminance), combined with BSDF sampling by multiple importance sampling (power heuristic).
//! Paths end by Russian roulette after three path vertices, at the bounce limit (which
//! counts only non-specular scattering: mirror reflection and smooth refraction ride free,
//! as in VCT, where they are cones and not bounces) or at the path-length limit. Materials are
//! read physically as documented in [`bsdf`].
//!
//! Rendering is progressive, one sample per pixel per pass; every sample draws from its own
//! random stream (seed, pixel, sample), and each pixel's samples are summed as integers
//! ([`PixelSums`]), so an image is identical for any thread count, and any split of the
//! samples into slices ([`TruthSettings::slices`]) merges back into the very same image.

pub mod bsdf;
pub mod sampling;

use glam::Vec3;
use rayon::prelude::*;

use conetrace_shared::optics::facing_normals;
use conetrace_shared::rays::{Hit, SceneRays};
use conetrace_shared::scene_triangles::{scene_triangles, SceneTriangle};
use conetrace_shared::{Scene, SceneError};

use bsdf::Bsdf;
use sampling::{power_heuristic, sample_triangle, AliasTable, Rng, Sampler};

/// The default path-length limit: room for a glass sphere's entry and exit and a mirror or two
/// on top of the bounces.
pub const DEFAULT_MAX_DEPTH: u32 = 16;

/// Options of a ground-truth render.
#[derive(Clone, Debug)]
pub struct TruthSettings {
    pub spp: u32,
    /// Indirect non-specular bounces after the first surface (mirror and smooth-dielectric
    /// events do not count): 1 is direct light plus one indirect bounce,
    /// the light transport voxel cone tracing approximates.
    pub bounces: u32,
    /// The most surfaces a path visits, specular ones included.
    pub max_depth: u32,
    /// Render only slice `slice` of `slices` of the samples: sample indices `i` with
    /// `i % slices == slice` (so `slices` runs, anywhere, cover each sample once).
    pub slices: u32,
    pub slice: u32,
    pub sampler: Sampler,
    pub seed: u64,
    /// Radiance of rays that leave the scene.
    pub background: Vec3,
}

impl Default for TruthSettings {
    fn default() -> Self {
        TruthSettings {
            spp: 64,
            bounces: 8,
            max_depth: DEFAULT_MAX_DEPTH,
            slices: 1,
            slice: 0,
            sampler: Sampler::Independent,
            seed: 1,
            background: Vec3::ZERO,
        }
    }
}

/// A linear HDR image.
#[derive(Clone, Debug, PartialEq)]
pub struct TruthImage {
    pub width: u32,
    pub height: u32,
    /// Row-major linear RGB radiance, the mean of `spp` samples.
    pub pixels: Vec<[f32; 3]>,
    /// Samples per pixel actually taken (fewer when stopped early).
    pub spp: u32,
    /// The standard error of each pixel's mean, per channel, from the spread of its samples
    /// (each pass's sample is independent); `None` below 2 samples, or for a file without one.
    pub std_error: Option<Vec<[f32; 3]>>,
}

/// Fraction bits of a sample's radiance in [`PixelSums`].
pub const SAMPLE_FRACTION_BITS: u32 = 24;
/// The largest radiance one sample may carry (a brighter one is clamped): `2^20`.
pub const MAX_SAMPLE: f32 = (1u32 << 20) as f32;

/// Running sums of one pixel's samples per channel, in integers so that they add up to the
/// same value in any order: each sample's radiance as fixed point with
/// [`SAMPLE_FRACTION_BITS`] (rounded; at most [`MAX_SAMPLE`]), and the squares of those, for
/// the standard error. (`u128`: 2^44 per sample, 2^88 per square, room for 2^40 samples.)
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PixelSums {
    pub sum: [u128; 3],
    pub squares: [u128; 3],
}

impl PixelSums {
    fn add(&mut self, l: Vec3) {
        for c in 0..3 {
            let scaled = l[c].clamp(0.0, MAX_SAMPLE) as f64 * (1u64 << SAMPLE_FRACTION_BITS) as f64;
            let q = scaled.round() as u128;
            self.sum[c] += q;
            self.squares[c] += q * q;
        }
    }

    /// Both pixels' samples together.
    pub fn merge(&mut self, other: &PixelSums) {
        for c in 0..3 {
            self.sum[c] += other.sum[c];
            self.squares[c] += other.squares[c];
        }
    }

    /// The mean of `n >= 1` samples.
    pub fn mean(&self, n: u32) -> [f32; 3] {
        let scale = (1u64 << SAMPLE_FRACTION_BITS) as f64 * n as f64;
        self.sum.map(|s| (s as f64 / scale) as f32)
    }

    /// The standard error of the mean of `n >= 2` samples: `sqrt(s² / n)`, `s²` the unbiased
    /// sample variance.
    pub fn std_error(&self, n: u32) -> [f32; 3] {
        let n = n as f64;
        let unit = (1u64 << SAMPLE_FRACTION_BITS) as f64;
        std::array::from_fn(|c| {
            let s1 = self.sum[c] as f64 / unit;
            let s2 = self.squares[c] as f64 / (unit * unit);
            let variance = ((s2 - s1 * s1 / n) / (n - 1.0)).max(0.0);
            (variance / n).sqrt() as f32
        })
    }
}

impl TruthImage {
    /// The image of `n` samples per pixel summed in `sums` (row-major, `width × height`).
    pub fn from_sums(width: u32, height: u32, sums: &[PixelSums], n: u32) -> TruthImage {
        TruthImage {
            width,
            height,
            pixels: sums.iter().map(|s| s.mean(n)).collect(),
            spp: n,
            std_error: (n >= 2).then(|| sums.iter().map(|s| s.std_error(n)).collect()),
        }
    }
}

/// The scene, ready for ray queries.
pub struct PathTracer {
    rays: SceneRays,
    triangles: Vec<SceneTriangle>,
    /// Per triangle, the probability that next-event estimation picks it (0: not emissive).
    picks: Vec<f32>,
    bsdfs: Vec<Bsdf>,
    emission: Vec<Vec3>,
    /// Emissive triangles and a table that picks one by area × luminance.
    emitters: Vec<u32>,
    emitter_table: AliasTable,
    lights: Vec<(Vec3, Vec3)>,
    /// Offset of secondary rays along the normal, against self-intersection.
    epsilon: f32,
    camera: CameraRays,
}

struct CameraRays {
    eye: Vec3,
    forward: Vec3,
    right: Vec3,
    up: Vec3,
    width: u32,
    height: u32,
}

fn luminance(c: Vec3) -> f32 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

impl PathTracer {
    pub fn new(scene: &Scene) -> Result<PathTracer, SceneError> {
        scene.validate()?;
        let triangles = scene_triangles(scene);
        if triangles.is_empty() {
            return Err(SceneError::Invalid(format!(
                "scene `{}` has no triangles to trace",
                scene.name
            )));
        }
        let emission: Vec<Vec3> = scene
            .materials
            .iter()
            .map(|m| Vec3::from(m.emissive_color) * m.emissivity)
            .collect();
        let mut emitters = Vec::new();
        let mut weights = Vec::new();
        for (i, t) in triangles.iter().enumerate() {
            let le = emission[t.material];
            if luminance(le) > 0.0 {
                emitters.push(i as u32);
                weights.push(t.area * luminance(le));
            }
        }
        let total: f32 = weights.iter().sum();
        let mut picks = vec![0.0; triangles.len()];
        for (&tri, w) in emitters.iter().zip(&weights) {
            picks[tri as usize] = w / total;
        }
        let (lo, hi) = scene.bounds().unwrap_or((Vec3::ZERO, Vec3::ONE));
        let c = &scene.camera;
        let eye = Vec3::from(c.eye);
        let forward = (Vec3::from(c.target) - eye).normalize();
        let right = forward.cross(Vec3::from(c.up)).normalize();
        let up = right.cross(forward);
        let tan_y = (0.5 * c.fov_deg.to_radians()).tan();
        let tan_x = tan_y * c.width as f32 / c.height as f32;
        Ok(PathTracer {
            rays: SceneRays::new(&triangles),
            triangles,
            picks,
            bsdfs: scene.materials.iter().map(Bsdf::new).collect(),
            emission,
            emitter_table: AliasTable::new(&weights),
            emitters,
            lights: scene
                .lights
                .iter()
                .map(|l| (Vec3::from(l.position), Vec3::from(l.color) * l.intensity))
                .collect(),
            epsilon: (hi - lo).max_element().max(1e-3) * 1e-4,
            camera: CameraRays {
                eye,
                forward,
                right: right * tan_x,
                up: up * tan_y,
                width: c.width,
                height: c.height,
            },
        })
    }

    /// Geometric normal (winding), shading normal and whether the ray came from the front, at
    /// the hit's barycentrics.
    fn surface(&self, hit: &Hit, dir: Vec3) -> (Vec3, Vec3, bool) {
        let t = &self.triangles[hit.triangle];
        facing_normals(t.normal, t.normals, hit.barycentrics, dir)
    }

    /// Solid-angle density with which next-event estimation picks direction `dir` to the point
    /// at distance `t` on triangle `tri`; 0 for a triangle that does not emit.
    fn emitter_pdf(&self, tri: usize, dir: Vec3, t: f32) -> f32 {
        let (tr, pick) = (&self.triangles[tri], self.picks[tri]);
        if pick == 0.0 {
            return 0.0;
        }
        let cos_l = tr.normal.dot(dir).abs();
        if cos_l <= 0.0 {
            return 0.0;
        }
        pick / tr.area * t * t / cos_l
    }

    /// Whether the segment from `origin` to `target`, shortened by `fraction`, is clear.
    fn visible(&self, origin: Vec3, target: Vec3, fraction: f32) -> bool {
        let to = target - origin;
        let distance = to.length();
        !self
            .rays
            .occluded(origin, to / distance, distance * fraction)
    }

    /// Light reaching `p` from every point light and one sampled emissive triangle, reflected
    /// towards `wo`.
    fn direct(&self, p: Vec3, n: Vec3, wo: Vec3, bsdf: &Bsdf, rng: &mut Rng) -> Vec3 {
        let mut out = Vec3::ZERO;
        let origin = p + n * self.epsilon;
        // Directions and distances from the surface point itself; only shadow rays start off it.
        for &(lp, intensity) in &self.lights {
            let to = lp - p;
            let d2 = to.length_squared();
            let wi = to / d2.sqrt();
            let (f, _) = bsdf.eval(n, wo, wi);
            if f != Vec3::ZERO && self.visible(origin, lp, 1.0) {
                out += f * intensity * (n.dot(wi) / d2);
            }
        }
        if !self.emitters.is_empty() {
            let tri = self.emitters[self.emitter_table.sample(rng.next_f32())] as usize;
            let q = sample_triangle(self.triangles[tri].vertices, rng.next_f32(), rng.next_f32());
            let to = q - p;
            let dist = to.length();
            let wi = to / dist;
            let light_pdf = self.emitter_pdf(tri, wi, dist);
            let (f, bsdf_pdf) = bsdf.eval(n, wo, wi);
            // Short of the emitter, so that it does not shadow itself.
            if light_pdf > 0.0 && f != Vec3::ZERO && self.visible(origin, q, 1.0 - 1e-4) {
                let le = self.emission[self.triangles[tri].material];
                out += f * le * (n.dot(wi) / light_pdf * power_heuristic(light_pdf, bsdf_pdf));
            }
        }
        out
    }

    /// Radiance arriving at `origin` from direction `-dir`, by one path.
    pub fn radiance(
        &self,
        origin: Vec3,
        dir: Vec3,
        settings: &TruthSettings,
        rng: &mut Rng,
    ) -> Vec3 {
        let mut radiance = Vec3::ZERO;
        let mut throughput = Vec3::ONE;
        let (mut origin, mut dir) = (origin, dir);
        let mut last_pdf = 0.0;
        let mut last_delta = true;
        // Non-specular scattering events so far: light that has scattered `scattered + 1`
        // times non-specularly counts as `scattered` bounces.
        let mut scattered = 0;
        for depth in 0..settings.max_depth {
            let Some(hit) = self.rays.intersect(origin, dir, f32::INFINITY) else {
                radiance += throughput * settings.background;
                break;
            };
            let p = origin + dir * hit.t;
            let (ng, ns, front) = self.surface(&hit, dir);
            let m = self.triangles[hit.triangle].material;
            let le = self.emission[m];
            if le != Vec3::ZERO {
                let weight = if depth == 0 || last_delta {
                    1.0
                } else {
                    power_heuristic(last_pdf, self.emitter_pdf(hit.triangle, dir, hit.t))
                };
                radiance += throughput * le * weight;
            }
            let bsdf = &self.bsdfs[m];
            let wo = -dir;
            // Direct light scattered here is one more non-specular event.
            let may_scatter = scattered <= settings.bounces;
            if bsdf.has_smooth_lobes() && may_scatter {
                radiance += throughput * self.direct(p, ns, wo, bsdf, rng);
            }
            let Some(s) = bsdf.sample(ns, wo, front, rng) else {
                break;
            };
            if !s.delta {
                // Past the limit a non-specular direction adds nothing (and its emission hit
                // would have no next-event estimate to be weighed against).
                if !may_scatter {
                    break;
                }
                scattered += 1;
            }
            throughput *= s.weight;
            if depth >= 3 {
                let q = throughput.max_element().clamp(0.05, 0.95);
                if rng.next_f32() >= q {
                    break;
                }
                throughput /= q;
            }
            // Offset to the side the new ray leaves from.
            let side = if s.wi.dot(ng) >= 0.0 { ng } else { -ng };
            origin = p + side * self.epsilon;
            dir = s.wi;
            last_pdf = s.pdf;
            last_delta = s.delta;
        }
        radiance
    }

    /// The camera ray through `(x + jx, y + jy)` in pixel units.
    pub fn camera_ray(&self, x: f32, y: f32) -> (Vec3, Vec3) {
        let c = &self.camera;
        let ndc_x = 2.0 * x / c.width as f32 - 1.0;
        let ndc_y = 1.0 - 2.0 * y / c.height as f32;
        (
            c.eye,
            (c.forward + c.right * ndc_x + c.up * ndc_y).normalize(),
        )
    }

    /// One sample (`index`) of every pixel, added to `sums`.
    pub fn render_pass(&self, settings: &TruthSettings, index: u32, sums: &mut [PixelSums]) {
        let width = self.camera.width as usize;
        sums.par_chunks_mut(width).enumerate().for_each(|(y, row)| {
            for (x, sum) in row.iter_mut().enumerate() {
                let px = (y * width + x) as u64;
                let mut rng = Rng::with_sampler(settings.sampler, settings.seed, px, index as u64);
                let (o, d) = self.camera_ray(x as f32 + rng.next_f32(), y as f32 + rng.next_f32());
                let l = self.radiance(o, d, settings, &mut rng);
                // A path that found NaN or infinity (a degenerate sample) contributes nothing.
                sum.add(if l.is_finite() { l } else { Vec3::ZERO });
            }
        });
    }

    /// Renders the passes of the settings' slice of `settings.spp` samples, or stops early
    /// when `stop()` says so between passes (never before the first, so every image has
    /// samples); `progress(passes done)` is called after each. Returns the sums and the passes
    /// done.
    pub fn render_sums(
        &self,
        settings: &TruthSettings,
        stop: &dyn Fn() -> bool,
        progress: &dyn Fn(u32),
    ) -> (Vec<PixelSums>, u32) {
        let (w, h) = (self.camera.width, self.camera.height);
        let mut sums = vec![PixelSums::default(); (w * h) as usize];
        let mut done = 0;
        let indices = (settings.slice..settings.spp).step_by(settings.slices.max(1) as usize);
        for index in indices {
            if done > 0 && stop() {
                break;
            }
            self.render_pass(settings, index, &mut sums);
            done += 1;
            progress(done);
        }
        (sums, done)
    }

    /// [`Self::render_sums`] as an image.
    pub fn render(
        &self,
        settings: &TruthSettings,
        stop: &dyn Fn() -> bool,
        progress: &dyn Fn(u32),
    ) -> TruthImage {
        let (sums, done) = self.render_sums(settings, stop, progress);
        TruthImage::from_sums(self.camera.width, self.camera.height, &sums, done)
    }
}

/// Path tracer for a scene, rendered in one go.
pub fn render_truth(scene: &Scene, settings: &TruthSettings) -> Result<TruthImage, SceneError> {
    Ok(PathTracer::new(scene)?.render(settings, &|| false, &|_| {}))
}

/// Linear radiance to display 8-bit the way the VCT does it: clamped to `0..=1`, then gamma.
pub fn display_rgba8(image: &TruthImage, gamma: f32) -> Vec<u32> {
    image
        .pixels
        .iter()
        .map(|p| {
            let [r, g, b] = p.map(|c| (255.0 * c.clamp(0.0, 1.0).powf(1.0 / gamma)).round() as u32);
            r | (g << 8) | (b << 16) | (255 << 24)
        })
        .collect()
}
