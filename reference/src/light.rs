//! Blinn-Phong reflection of a point light, shared by light injection (per voxel fragment)
//! and the direct term of the final image (per pixel). All `Q12`; distances in voxels.

use conetrace_shared::fixed::{dot12, length3, mul12, mul_shr, normalize3, pow12, sub3, ONE};
use conetrace_shared::types::{KernelLight, KernelMaterial};

/// `1 / (1 + (k·d)²)` in `Q12` for `k` per voxel in `Q20` and `d` in voxels in `Q12`.
pub fn attenuation(k: i32, distance: i32) -> i32 {
    let x = mul_shr(k, distance, 20);
    let x2 = mul_shr(x, x, 12);
    (ONE << 12) / (ONE + x2)
}

/// Direction and distance from a surface point to a light.
#[derive(Clone, Copy, Debug)]
pub struct LightRay {
    /// Unit vector towards the light.
    pub dir: [i32; 3],
    /// Distance in voxels.
    pub distance: i32,
}

pub fn light_ray(light: &KernelLight, p: [i32; 3]) -> LightRay {
    let to_light = sub3(light.position, p);
    LightRay {
        dir: normalize3(to_light),
        distance: length3(to_light),
    }
}

/// Light reflected towards the unit vector `e` by a surface with normal `n`, before
/// occlusion: `color · atten · (diffuse_weight · kd · max(n·l, 0) + ks · max(n·h, 0)^exp)` with
/// `h = normalize3(l + e)`. Injection passes `e = n` (voxel radiance is view-independent, so
/// the lobe is evaluated for a viewer along the normal); the final image passes the direction
/// to the eye.
pub fn reflected_light(
    light: &KernelLight,
    ray: &LightRay,
    m: &KernelMaterial,
    n: [i32; 3],
    e: [i32; 3],
    diffuse_weight: i32,
    attenuation_k: i32,
) -> [i32; 3] {
    let ndl = dot12(n, ray.dir).max(0);
    let h = normalize3([ray.dir[0] + e[0], ray.dir[1] + e[1], ray.dir[2] + e[2]]);
    let ndh = dot12(n, h).max(0);
    let spec = if ndl > 0 {
        pow12(ndh, m.specular_exponent)
    } else {
        0
    };
    let diffuse = mul12(diffuse_weight, ndl);
    let atten = attenuation(attenuation_k, ray.distance);
    let mut out = [0; 3];
    for c in 0..3 {
        let reflectance = mul12(m.diffuse[c], diffuse) + mul12(m.specular[c], spec);
        let incoming = mul12(light.color[c], atten);
        out[c] = mul_shr(incoming, reflectance, 12);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use conetrace_shared::fixed::{from_q12, to_q12};

    #[test]
    fn attenuation_matches_formula() {
        for (k, d) in [(1.1, 0.0), (0.034, 10.0), (0.017, 64.0), (0.5, 3.25)] {
            let exact = 1.0 / (1.0 + (k * d) * (k * d));
            let got = from_q12(attenuation(
                (k * (1 << 20) as f64).round() as i32,
                to_q12(d),
            ));
            assert!(
                (got - exact).abs() < 3.0 / 4096.0,
                "k {k} d {d}: {got} vs {exact}"
            );
        }
    }
}
