//! The scene's materials read physically, for the path tracer:
//!
//! | VCT field | physical meaning here |
//! |---|---|
//! | `diffuse_color × diffuse_reflectivity` | Lambertian albedo `kd` (BRDF `kd/π`) |
//! | `specular_color × specular_reflectivity` | glossy albedo `ks` of a normalized Phong lobe around the mirror direction, BRDF `ks·(e+2)/(2π)·cos^e α` |
//! | `specular_diffusion s` | the lobe's exponent `e = 2/s² − 2` (the same mapping as the VCT's Blinn-Phong; `s = 0` is a perfect mirror) |
//! | `transparency t` | the fraction of a smooth dielectric: `kd` and `ks` are scaled by `1 − t`, and with weight `t` light is reflected or refracted by the exact Fresnel equations |
//! | `refractive_index` | the dielectric's index (total internal reflection reflects) |
//! | `specular_color` | tints refracted light (as the VCT's refraction cone) |
//! | `emissivity × emissive_color` | emitted radiance `Le`, the same from both sides (the triangle is an area light) |
//!
//! Radiance is not rescaled by `η²` across refractions; entering and leaving cancel.

use glam::Vec3;

use conetrace_shared::material::specular_exponent;
use conetrace_shared::optics::{reflect, refract};
use conetrace_shared::Material;

use crate::truth::sampling::{cos_power_pdf, sample_cos_power, Rng};

const INV_PI: f32 = std::f32::consts::FRAC_1_PI;

fn luminance(c: Vec3) -> f32 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

#[derive(Clone, Debug)]
pub struct Bsdf {
    kd: Vec3,
    ks: Vec3,
    /// Phong exponent, or `None` for a perfect mirror.
    exponent: Option<f32>,
    transparency: f32,
    tint: Vec3,
    ior: f32,
    /// Probabilities of sampling the diffuse, glossy and dielectric lobes.
    p: [f32; 3],
}

/// A sampled direction with `weight = f·cos/pdf`.
pub struct BsdfSample {
    pub wi: Vec3,
    pub weight: Vec3,
    /// Density of the non-delta lobes for MIS; 0 for a delta lobe.
    pub pdf: f32,
    pub delta: bool,
}

impl Bsdf {
    pub fn new(m: &Material) -> Bsdf {
        let t = m.transparency;
        let kd = Vec3::from(m.diffuse_color) * m.diffuse_reflectivity * (1.0 - t);
        let ks = Vec3::from(m.specular_color) * m.specular_reflectivity * (1.0 - t);
        let w = [luminance(kd), luminance(ks), t];
        // No lobe without albedo: a black one would cost a `powf` per evaluation for nothing.
        let exponent = (m.specular_diffusion > 0.0 && w[1] > 0.0)
            .then(|| specular_exponent(m.specular_diffusion) as f32);
        let total: f32 = w.iter().sum();
        let p = if total > 0.0 {
            w.map(|x| x / total)
        } else {
            [0.0; 3]
        };
        Bsdf {
            kd,
            ks,
            exponent,
            transparency: t,
            tint: Vec3::from(m.specular_color),
            ior: m.refractive_index,
            p,
        }
    }

    /// Whether light can scatter at all.
    pub fn scatters(&self) -> bool {
        self.p.iter().any(|&p| p > 0.0)
    }

    /// Whether next-event estimation can find a non-delta lobe.
    pub fn has_smooth_lobes(&self) -> bool {
        self.p[0] > 0.0 || (self.p[1] > 0.0 && self.exponent.is_some())
    }

    /// The non-delta BRDF `f(wo, wi)` and its sampling density, with `n` on `wo`'s side.
    pub fn eval(&self, n: Vec3, wo: Vec3, wi: Vec3) -> (Vec3, f32) {
        let cos_i = n.dot(wi);
        if cos_i <= 0.0 {
            return (Vec3::ZERO, 0.0);
        }
        let mut f = self.kd * INV_PI;
        let mut pdf = self.p[0] * cos_i * INV_PI;
        if let Some(e) = self.exponent {
            let cos_a = reflect(wo, n).dot(wi).max(0.0);
            f += self.ks * ((e + 2.0) / std::f32::consts::TAU * cos_a.powf(e));
            pdf += self.p[1] * cos_power_pdf(cos_a, e);
        }
        (f, pdf)
    }

    /// Samples an incident direction. `entering`: the ray arrived from outside the surface
    /// (against its winding normal), which decides the dielectric's relative index.
    pub fn sample(&self, n: Vec3, wo: Vec3, entering: bool, rng: &mut Rng) -> Option<BsdfSample> {
        let u = rng.next_f32();
        let (u1, u2) = (rng.next_f32(), rng.next_f32());
        if u < self.p[0] + self.p[1] {
            let wi = if u < self.p[0] {
                sample_cos_power(n, 1.0, u1, u2)
            } else if let Some(e) = self.exponent {
                sample_cos_power(reflect(wo, n), e, u1, u2)
            } else {
                // The perfect mirror.
                let wi = reflect(wo, n);
                return Some(BsdfSample {
                    wi,
                    weight: self.ks / self.p[1],
                    pdf: 0.0,
                    delta: true,
                });
            };
            let (f, pdf) = self.eval(n, wo, wi);
            if pdf <= 0.0 {
                return None;
            }
            return Some(BsdfSample {
                wi,
                weight: f * n.dot(wi) / pdf,
                pdf,
                delta: false,
            });
        }
        if self.p[2] <= 0.0 {
            return None;
        }
        // The smooth dielectric.
        let eta = if entering { 1.0 / self.ior } else { self.ior };
        let scale = self.transparency / self.p[2];
        let reflected = BsdfSample {
            wi: reflect(wo, n),
            weight: Vec3::splat(scale),
            pdf: 0.0,
            delta: true,
        };
        match refract(wo, n, eta) {
            Some((fresnel, _)) if u1 < fresnel => Some(reflected),
            Some((_, wi)) => Some(BsdfSample {
                wi,
                weight: self.tint * scale,
                pdf: 0.0,
                delta: true,
            }),
            // Total internal reflection.
            None => Some(reflected),
        }
    }
}
