//! Materials as the kernels read them: `Q12` colours, the voxel alpha, the Blinn-Phong exponent
//! and the cone aperture of the specular and refraction cones.

use crate::fixed::{add3, to_q12};
use crate::scene::Material;
use crate::settings::{LightFalloff, Settings};
use crate::types::KernelMaterial;

/// Blinn-Phong exponent for a specular diffusion `s`: the inverse of the Beckmann-roughness
/// mapping `s = sqrt(2 / (e + 2))`, so `e = 2/s² - 2`, clamped to `1..=1024`.
pub fn specular_exponent(specular_diffusion: f32) -> u32 {
    let s = (specular_diffusion as f64).max(1e-3);
    (2.0 / (s * s) - 2.0).round().clamp(1.0, 1024.0) as u32
}

/// Cone diameter per unit distance for a half-angle in degrees.
pub fn aperture(half_angle_deg: f32) -> i32 {
    to_q12(2.0 * (half_angle_deg as f64).to_radians().tan())
}

pub fn q12_color(c: [f32; 3], scale: f32) -> [i32; 3] {
    c.map(|v| to_q12((v * scale) as f64))
}

pub fn kernel_material(m: &Material, settings: &Settings) -> KernelMaterial {
    let s = m.specular_diffusion;
    let half_angle = settings.specular_cone_min_half_angle_deg
        + s * (settings.specular_cone_max_half_angle_deg
            - settings.specular_cone_min_half_angle_deg);
    KernelMaterial {
        diffuse: q12_color(m.diffuse_color, m.diffuse_reflectivity),
        specular: q12_color(m.specular_color, m.specular_reflectivity),
        specular_norm: match settings.light_falloff {
            LightFalloff::InverseSquare => to_q12((specular_exponent(s) as f64 + 8.0) / 8.0),
            LightFalloff::Report => to_q12(1.0),
        },
        emission: q12_color(m.emissive_color, m.emissivity),
        refraction_tint: q12_color(m.specular_color, 1.0),
        transparency: to_q12(m.transparency as f64),
        opacity8: (255.0 * (1.0 - m.transparency as f64)).round() as u32,
        coverage8: (255.0 * (1.0 - m.transparency as f64)).round() as u32,
        voxel_albedo: add3(
            q12_color(m.diffuse_color, m.diffuse_reflectivity),
            q12_color(m.specular_color, m.specular_reflectivity),
        ),
        eta: to_q12(1.0 / m.refractive_index as f64),
        eta_exit: to_q12(m.refractive_index as f64),
        specular_exponent: specular_exponent(s),
        specular_aperture: aperture(half_angle),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specular_exponent_inverts_beckmann_mapping() {
        assert_eq!(specular_exponent(0.0), 1024);
        assert_eq!(specular_exponent(1.0), 1);
        assert_eq!(specular_exponent((2.0f32 / 66.0).sqrt()), 64);
    }
}
