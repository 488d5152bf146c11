//! Light through glass and off mirrors, traced on the host as photons: what leaves every lit
//! surface (its emission and its point lights' direct light, scattered once) and reaches a
//! diffuse surface through transparent objects (refracting in and out of them) or off perfect
//! mirrors. Cones cannot bend, so without this a frame either lets light through glass
//! unfocused (the glass's voxels at a tenth of their opacity) or not at all, and a mirror's
//! voxels shine the light that reaches it as if diffuse. With `caustics = true` the glass's
//! voxels are opaque to every cone, as the truth's shadow rays see glass, a mirror's voxels
//! shine only its diffuse share, and this carries the rest: the bright spot under the `glass`
//! sphere, which is the lit ceiling focused by the sphere, and the room that the `glossy`
//! scene's mirror sphere throws onto the floor. (A path tracer's point lights cannot be
//! reached through glass or off a mirror, so the truth has no caustic of the light itself,
//! and neither has this.)
//!
//! Floating point, once per frame, shared by both backends: the kernels read only the result,
//! a list of [`KernelCaustic`] samples (one per voxel and face of the receiving surfaces, the
//! density estimate of the photons around it) sorted into bins of 2³ voxels, and interpolate
//! them at a pixel or voxel (`reference/src/caustics.rs`, `gpu/shader/caustics.wgsl`).
//!
//! Deterministic: source points and directions are low-discrepancy sequences (no random
//! numbers), photons are traced in parallel into a list in a fixed order, and everything after
//! runs in that order.

use std::collections::HashMap;

use glam::Vec3;
use rayon::prelude::*;

use crate::fixed::to_q12;
use crate::optics::{facing_normals, reflect, refract};
use crate::rays::{Hit, SceneRays};
use crate::scene::{Material, Scene, Volume};
use crate::scene_triangles::{scene_triangles, SceneTriangle};
use crate::snap::grid_q12;
use crate::types::KernelCaustic;

/// Photons a frame traces per voxel² of the grid's cross-section, `16·N²` in all: about as many
/// photons per receiving voxel at every resolution.
const PHOTONS_PER_FACE: usize = 16;
/// Source points per voxel² of surface area.
const SOURCES_PER_VOXEL_AREA: f32 = 1.0;
/// The most photons a frame traces (at 512³, `16·N²` would be 4M), and source points it
/// lights.
const MAX_PHOTONS: usize = 1 << 21;
/// Refractions and internal reflections a photon may take inside glass before it is dropped.
const MAX_CHAIN: usize = 8;
/// Radius of the host's density estimate, in voxels.
const ESTIMATE_RADIUS: f32 = 2.0;
/// A photon counts in a sample's estimate only on a surface facing within about 45° of it.
const SAME_FACE_COS: f32 = 0.7;
/// `cos` 45.6° in `Q12`: the kernels interpolate a sample at a point only on a surface facing
/// about the point's way.
pub const FACING_COS: i32 = 2867;
/// The brightest caustic, radiance per unit albedo: `Q12` 4.0, which keeps the kernels'
/// weighted sums within a `u32`.
pub const MAX_CAUSTIC: i32 = 4 << 12;

/// The frame's caustic samples, sorted by bin (2³ voxels: `voxel >> 1` on each axis).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Caustics {
    pub samples: Vec<KernelCaustic>,
    /// The first sample of each bin, `x + bins·(y + bins·z)`, then the sample count:
    /// `bins³ + 1` entries for `bins = resolution / 2` (empty in a frame without caustics).
    pub bin_starts: Vec<u32>,
}

/// Whether a material is a perfect mirror, whose reflections the caustics carry: opaque,
/// specular, with no roughness (the path tracer's delta lobe).
pub fn is_mirror(m: &Material) -> bool {
    m.transparency == 0.0
        && m.specular_diffusion == 0.0
        && m.specular_reflectivity > 0.0
        && m.specular_color.iter().any(|&c| c > 0.0)
}

/// What a surface does to a photon that meets it.
#[derive(Clone, Copy, PartialEq)]
enum Interface {
    /// It lands: a surface that is neither glass nor a mirror.
    Lands,
    /// Glass: it refracts or reflects (`transparency`, tint, index).
    Glass,
    /// A mirror: it reflects, times `ks`.
    Mirror,
    /// Glass in a frame without refraction: the photon ends without landing.
    Absorbs,
}

/// What a photon needs of a material, as the path tracer reads it (`truth::bsdf`).
struct Optics {
    interface: Interface,
    /// Radiance per unit irradiance of the surface's direct light, `(kd + ks)·(1 − t)/π`
    /// (the glossy lobe's energy spread as if diffuse, as a voxel's is; `kd/π` for a mirror,
    /// whose reflection the photons carry).
    albedo_over_pi: Vec3,
    emission: Vec3,
    transparency: f32,
    tint: Vec3,
    ior: f32,
    ks: Vec3,
}

fn luminance(c: Vec3) -> f32 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

/// The fractional part of `x`.
fn fract(x: f64) -> f32 {
    (x - x.floor()) as f32
}

/// Point `k` of the R2 low-discrepancy sequence in the unit square, shifted by `offset`.
fn r2(k: usize, offset: f64) -> (f32, f32) {
    const A1: f64 = 0.754_877_666_246_692_7;
    const A2: f64 = 0.569_840_290_998_053_2;
    let k = k as f64 + offset;
    (fract(0.5 + k * A1), fract(0.5 + k * A2))
}

/// The number in `0..1` that decides whether photon `k` is reflected at its `bounce`-th
/// glass surface: a third and further dimension of its low-discrepancy sequence.
fn fresnel_choice(k: usize, bounce: usize) -> f32 {
    const A3: f64 = 0.438_289_174_018_335;
    fract(0.5 + (k as f64 + 0.5) * A3 + bounce as f64 * 0.381_966_011_250_105)
}

/// A photon where it lands: world position, the receiving surface's normal facing where it
/// came from, and its power (watts, the truth's units).
struct Landing {
    position: Vec3,
    normal: Vec3,
    power: Vec3,
}

/// The frame's caustics, through glass where `refraction` and off every mirror; no samples
/// where there is neither or nothing lights a surface.
pub fn trace_caustics(scene: &Scene, volume: &Volume, refraction: bool) -> Caustics {
    let optics: Vec<Optics> = scene
        .materials
        .iter()
        .map(|m| {
            let t = m.transparency;
            let kd = Vec3::from(m.diffuse_color) * m.diffuse_reflectivity;
            let ks = Vec3::from(m.specular_color) * m.specular_reflectivity;
            let interface = match (t > 0.0, refraction, is_mirror(m)) {
                (true, true, _) => Interface::Glass,
                (true, false, _) => Interface::Absorbs,
                (false, _, true) => Interface::Mirror,
                (false, _, false) => Interface::Lands,
            };
            let scattered = if interface == Interface::Mirror {
                kd
            } else {
                kd + ks
            };
            Optics {
                interface,
                albedo_over_pi: scattered * (1.0 - t) * std::f32::consts::FRAC_1_PI,
                emission: Vec3::from(m.emissive_color) * m.emissivity,
                transparency: t,
                tint: Vec3::from(m.specular_color),
                ior: m.refractive_index,
                ks,
            }
        })
        .collect();
    let surfaces = scene_triangles(scene);
    let delta: Vec<&SceneTriangle> = surfaces
        .iter()
        .filter(|s| {
            let i = optics[s.material].interface;
            i == Interface::Glass || i == Interface::Mirror
        })
        .collect();
    if delta.is_empty() {
        return estimate(&[], volume);
    }
    // The sphere around every glass and mirror triangle, which photons are aimed at.
    let (lo, hi) = delta.iter().flat_map(|s| s.vertices).fold(
        (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
        |(lo, hi), v| (lo.min(v), hi.max(v)),
    );
    let center = 0.5 * (lo + hi);
    let radius = delta
        .iter()
        .flat_map(|s| s.vertices)
        .map(|v| v.distance(center))
        .fold(0.0, f32::max);
    let tracer = Tracer {
        rays: SceneRays::new(&surfaces),
        surfaces: &surfaces,
        optics: &optics,
        lights: scene
            .lights
            .iter()
            .map(|l| (Vec3::from(l.position), Vec3::from(l.color) * l.intensity))
            .collect(),
        epsilon: volume.size * 1e-5,
        center,
        radius,
    };
    let voxel = volume.voxel_size();
    let photons = (PHOTONS_PER_FACE * (volume.resolution as usize).pow(2)).min(MAX_PHOTONS);
    let sources = tracer.sources(voxel, photons);
    let landings = tracer.emit(&sources, photons);
    estimate(&landings, volume)
}

/// A point of a lit surface, with the radiance it sends towards the glass and mirrors.
struct Source {
    position: Vec3,
    normal: Vec3,
    /// Radiance leaving it (the same in every direction).
    radiance: Vec3,
    /// Its share of the surface, m².
    area: f32,
    /// The cap of directions towards the sphere around the glass and mirrors: its axis and
    /// `cos` of its half-angle.
    axis: Vec3,
    cos_cap: f32,
    /// The cap's solid angle, `2π·(1 − cos_cap)`.
    solid_angle: f32,
    /// `radiance · area · solid angle · cos` towards the sphere's centre, in luminance: what
    /// the photons are shared out by.
    weight: f32,
}

struct Tracer<'a> {
    rays: SceneRays,
    surfaces: &'a [SceneTriangle],
    optics: &'a [Optics],
    /// Position and `color × intensity` of every point light.
    lights: Vec<(Vec3, Vec3)>,
    epsilon: f32,
    center: Vec3,
    radius: f32,
}

impl Tracer<'_> {
    /// Points spread over every surface that is not transparent, with the light leaving them:
    /// emission, plus each point light's direct light where a shadow ray reaches it.
    fn sources(&self, voxel: f32, photons: usize) -> Vec<Source> {
        let total_area: f32 = self
            .surfaces
            .iter()
            .filter(|s| self.optics[s.material].transparency == 0.0)
            .map(|s| s.area)
            .sum();
        let per_area = (SOURCES_PER_VOXEL_AREA / (voxel * voxel)).min(photons as f32 / total_area);
        let points: Vec<(usize, usize, usize)> = self
            .surfaces
            .iter()
            .enumerate()
            .filter(|(_, s)| self.optics[s.material].transparency == 0.0)
            .flat_map(|(i, s)| {
                let n = (s.area * per_area).ceil().max(1.0) as usize;
                (0..n).map(move |k| (i, k, n))
            })
            .collect();
        points
            .par_iter()
            .filter_map(|&(i, k, n)| self.source(&self.surfaces[i], k, n))
            .collect()
    }

    fn source(&self, s: &SceneTriangle, k: usize, n: usize) -> Option<Source> {
        let o = &self.optics[s.material];
        let (u, v) = r2(k, 0.0);
        let r = u.sqrt();
        let (b1, b2) = (r * (1.0 - v), r * v);
        let b0 = 1.0 - b1 - b2;
        let [a, b, c] = s.vertices;
        let position = a * b0 + b * b1 + c * b2;
        let normal = s.facing_normal();
        let mut radiance = o.emission;
        let origin = position + normal * self.epsilon;
        for &(light, intensity) in &self.lights {
            let to = light - position;
            let d2 = to.length_squared();
            let l = to / d2.sqrt();
            let cos = normal.dot(l);
            if cos > 0.0 && !self.rays.occluded(origin, l, d2.sqrt()) {
                radiance += o.albedo_over_pi * intensity * (cos / d2);
            }
        }
        let to_center = self.center - position;
        let distance = to_center.length();
        let axis = to_center / distance;
        let sin = (self.radius / distance).min(1.0);
        let cos_cap = if distance <= self.radius {
            -1.0
        } else {
            (1.0 - sin * sin).sqrt()
        };
        let solid_angle = std::f32::consts::TAU * (1.0 - cos_cap);
        let area = s.area / n as f32;
        let weight = luminance(radiance) * area * solid_angle * normal.dot(axis).max(0.05);
        (weight > 0.0 && radiance.is_finite()).then_some(Source {
            position,
            normal,
            radiance,
            area,
            axis,
            cos_cap,
            solid_angle,
            weight,
        })
    }

    /// `photons` photons shared out over the sources by weight (systematically: the `k`-th
    /// goes to the source whose running total passes `k + 1/2` shares), each carrying the
    /// source's light into its direction; the landings in source order.
    fn emit(&self, sources: &[Source], photons: usize) -> Vec<Landing> {
        let total: f64 = sources.iter().map(|s| s.weight as f64).sum();
        if total <= 0.0 {
            return vec![];
        }
        let mut running = 0.0f64;
        let mut first = 0usize;
        let mut shares = Vec::with_capacity(sources.len());
        for s in sources {
            running += s.weight as f64;
            let last = ((running / total * photons as f64) + 0.5).floor() as usize;
            shares.push((first, last.min(photons)));
            first = last.min(photons);
        }
        sources
            .par_iter()
            .zip(shares)
            .flat_map_iter(|(s, (first, last))| {
                let count = last - first;
                (0..count).filter_map(move |j| self.photon(s, j, count, first))
            })
            .collect()
    }

    /// Photon `j` of a source's `count`: a direction in the cap, through the glass and off the
    /// mirrors it meets, to where it lands; `None` where it meets neither first, or never
    /// leaves them.
    fn photon(&self, s: &Source, j: usize, count: usize, offset: usize) -> Option<Landing> {
        let (u, v) = r2(j, offset as f64 * 0.618_033_988_749_895);
        // Uniform over the cap: cos θ from 1 down to cos_cap, φ round the axis.
        let cos = 1.0 - u * (1.0 - s.cos_cap);
        let sin = (1.0 - cos * cos).max(0.0).sqrt();
        let phi = std::f32::consts::TAU * v;
        let (t1, t2) = s.axis.any_orthonormal_pair();
        let dir = (s.axis * cos + (t1 * phi.cos() + t2 * phi.sin()) * sin).normalize();
        let cos_n = s.normal.dot(dir);
        if cos_n <= 0.0 {
            return None;
        }
        let mut power = s.radiance * (s.area * cos_n * s.solid_angle / count as f32);
        let mut origin = s.position + s.normal * self.epsilon;
        let mut dir = dir;
        let mut through = false;
        for bounce in 0..=MAX_CHAIN {
            let hit: Hit = self.rays.intersect(origin, dir, f32::INFINITY)?;
            let surface = &self.surfaces[hit.triangle];
            let o = &self.optics[surface.material];
            let p = origin + dir * hit.t;
            let (ng, ns, front) =
                facing_normals(surface.normal, surface.normals, hit.barycentrics, dir);
            match o.interface {
                Interface::Lands => {
                    return through.then_some(Landing {
                        position: p,
                        normal: ng,
                        power,
                    })
                }
                Interface::Absorbs => return None,
                Interface::Glass | Interface::Mirror => {}
            }
            // A mirror reflects; the dielectric, as the path tracer's, refracts with the shading
            // normal or reflects (total internal reflection, or with the Fresnel probability:
            // the next number of the photon's own sequence).
            let wo = -dir;
            through = true;
            let next = if o.interface == Interface::Mirror {
                power *= o.ks;
                reflect(wo, ns)
            } else {
                power *= o.transparency;
                let eta = if front { 1.0 / o.ior } else { o.ior };
                match refract(wo, ns, eta) {
                    Some((fresnel, _)) if fresnel_choice(j + offset, bounce) < fresnel => {
                        reflect(wo, ns)
                    }
                    Some((_, wi)) => {
                        power *= o.tint;
                        wi
                    }
                    // Total internal reflection.
                    None => reflect(wo, ns),
                }
            };
            let side = if next.dot(ng) >= 0.0 { ng } else { -ng };
            origin = p + side * self.epsilon;
            dir = next;
        }
        None
    }
}

/// The photons' density estimate at one sample per voxel and face (the dominant axis and
/// sign of the receiving surface's normal) where photons landed: at the photons' mean
/// position, the kernel `2/(π r²)·(1 − d²/r²)` over the photons within `ESTIMATE_RADIUS`
/// voxels on surfaces facing the same way; as radiance per unit albedo (`E/π`).
fn estimate(landings: &[Landing], volume: &Volume) -> Caustics {
    let resolution = volume.resolution;
    let voxel = volume.voxel_size();
    let to_voxel = |p: Vec3| -> [i32; 3] {
        let g = (p - volume.min_corner()) / voxel;
        [g.x, g.y, g.z].map(|c| c.floor() as i32)
    };
    let face = |n: Vec3| -> usize {
        let a = n.abs();
        let axis = if a.x >= a.y && a.x >= a.z {
            0
        } else if a.y >= a.z {
            1
        } else {
            2
        };
        2 * axis + (n[axis] < 0.0) as usize
    };
    let inside = |v: [i32; 3]| v.iter().all(|&c| c >= 0 && c < resolution as i32);
    // Photons by cell of 2³ voxels (what an estimate looks through) and by voxel and face
    // (what it is made for), each list in landing order, so that every sum is in one order.
    let cell_of = |v: [i32; 3]| v.map(|c| c >> 1);
    let mut by_cell: HashMap<[i32; 3], Vec<usize>> = HashMap::new();
    let mut groups: HashMap<([i32; 3], usize), Vec<usize>> = HashMap::new();
    for (i, l) in landings.iter().enumerate() {
        if !l.power.is_finite() {
            continue;
        }
        let v = to_voxel(l.position);
        by_cell.entry(cell_of(v)).or_default().push(i);
        if inside(v) {
            groups.entry((v, face(l.normal))).or_default().push(i);
        }
    }
    let mut keys: Vec<([i32; 3], usize)> = groups.keys().copied().collect();
    // Bin order, then voxel and face within a bin: the same list on every run.
    let bins = (resolution / 2).max(1) as i32;
    let bin_of = |v: [i32; 3]| (v[0] >> 1) + bins * ((v[1] >> 1) + bins * (v[2] >> 1));
    keys.sort_by_key(|&(v, f)| (bin_of(v), v[2], v[1], v[0], f));
    let r = ESTIMATE_RADIUS * voxel;
    let norm = 2.0 / (std::f32::consts::PI * r * r) * std::f32::consts::FRAC_1_PI;
    let samples: Vec<(i32, KernelCaustic)> = keys
        .par_iter()
        .filter_map(|key| {
            let members = &groups[key];
            let count = members.len() as f32;
            let mean = members.iter().map(|&i| landings[i].position).sum::<Vec3>() / count;
            let normal = members
                .iter()
                .map(|&i| landings[i].normal)
                .sum::<Vec3>()
                .normalize_or_zero();
            if normal == Vec3::ZERO {
                return None;
            }
            let v = key.0;
            // The cells that the estimate's sphere around the mean overlaps.
            let lo = cell_of(to_voxel(mean - Vec3::splat(r)));
            let hi = cell_of(to_voxel(mean + Vec3::splat(r)));
            let mut e = Vec3::ZERO;
            for z in lo[2]..=hi[2] {
                for y in lo[1]..=hi[1] {
                    for x in lo[0]..=hi[0] {
                        let Some(list) = by_cell.get(&[x, y, z]) else {
                            continue;
                        };
                        for &i in list {
                            let l = &landings[i];
                            let d2 = l.position.distance_squared(mean);
                            if d2 < r * r && l.normal.dot(normal) > SAME_FACE_COS {
                                e += l.power * (1.0 - d2 / (r * r));
                            }
                        }
                    }
                }
            }
            let value = (e * norm)
                .to_array()
                .map(|c| to_q12(c as f64).clamp(0, MAX_CAUSTIC));
            (value != [0; 3]).then(|| {
                (
                    bin_of(v),
                    KernelCaustic {
                        position: grid_q12(volume, mean),
                        normal: normal.to_array().map(|c| to_q12(c as f64)),
                        value,
                    },
                )
            })
        })
        .collect();
    let mut bin_starts = vec![0u32; (bins as usize).pow(3) + 1];
    for (bin, _) in &samples {
        bin_starts[*bin as usize + 1] += 1;
    }
    for i in 1..bin_starts.len() {
        bin_starts[i] += bin_starts[i - 1];
    }
    Caustics {
        samples: samples.into_iter().map(|(_, s)| s).collect(),
        bin_starts,
    }
}
