//! Point lights: the light arriving at a surface ([`incoming`], with the frame's falloff) and
//! the Blinn-Phong fraction of it a surface reflects ([`reflectance`] towards an eye,
//! [`voxel_reflectance`] into a voxel), shared by light injection (per voxel fragment) and the
//! direct term of the final image (per pixel). All `Q12`; distances in voxels.

use conetrace_shared::fixed::{
    bit_length, dot12, length3, mul12, mul_shr, normalize3, pow12, sub3, ONE,
};
use conetrace_shared::types::{flags, FrameParams, KernelLight, KernelMaterial, MAX_INCOMING};

/// `1 / (1 + (k·d)²)` in `Q12` for `k` per voxel in `Q20` and `d` in voxels in `Q12`.
pub fn attenuation(k: i32, distance: i32) -> i32 {
    let x = mul_shr(k, distance, 20);
    let x2 = mul_shr(x, x, 12);
    (ONE << 12) / (ONE + x2)
}

/// `c / d²` for `c` in `Q12` (below 2^30) and `d = distance` voxels (`Q12`, taken as at least
/// one voxel), relative error below 2^-13.
pub fn inverse_square(c: i32, distance: i32) -> i32 {
    let d = distance.max(ONE) as u32;
    let b = bit_length(d);
    // The top 16 bits of d: d ≈ m·2^(b-16) with m in [2^15, 2^16).
    let m = if b >= 16 {
        d >> (b - 16)
    } else {
        d << (16 - b)
    };
    // 2^46 / m² by two floor divisions that stay in u32: q in (2^14, 2^16].
    let q = ((0x8000_0000u32 / m) << 15) / m;
    // c/d² = c·q·2^(10-2b) in Q12; a shift past 31 goes in two steps (a floor of a floor of
    // a non-negative value is the floor of the whole).
    let s = 2 * b - 10;
    let first = s.min(31);
    mul_shr(c, q as i32, first) >> (s - first)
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

/// Light arriving from `light` along `ray`, before the surface's cosine: `color / d²` with
/// inverse-square falloff (the light's colour holds the `1/(π·voxel²)`), else the report's
/// `color · 1/(1 + (k·d)²)`.
pub fn incoming(light: &KernelLight, ray: &LightRay, p: &FrameParams) -> [i32; 3] {
    if p.has(flags::INVERSE_SQUARE) {
        light
            .color
            .map(|c| inverse_square(c, ray.distance).min(MAX_INCOMING))
    } else {
        let atten = attenuation(p.attenuation_k, ray.distance);
        light.color.map(|c| mul12(c, atten))
    }
}

/// The fraction of a light's incoming light that a surface with normal `n` reflects towards the
/// unit vector `e`: `diffuse_weight · kd · max(n·l, 0) + ks · lobe` with `h = normalize3(l + e)`;
/// the lobe is `norm · (n·h)^exp · (n·l)` with inverse-square falloff (energy-normalized), the
/// report's `(n·h)^exp` otherwise.
pub fn reflectance(
    m: &KernelMaterial,
    n: [i32; 3],
    l: [i32; 3],
    e: [i32; 3],
    diffuse_weight: i32,
    p: &FrameParams,
) -> [i32; 3] {
    let ndl = dot12(n, l).max(0);
    if ndl == 0 {
        return [0; 3];
    }
    let h = normalize3([l[0] + e[0], l[1] + e[1], l[2] + e[2]]);
    let mut lobe = pow12(dot12(n, h).max(0), m.specular_exponent);
    if p.has(flags::INVERSE_SQUARE) {
        lobe = mul12(mul12(lobe, m.specular_norm), ndl);
    }
    let diffuse = mul12(diffuse_weight, ndl);
    [0, 1, 2].map(|c| mul12(m.diffuse[c], diffuse) + mul12(m.specular[c], lobe))
}

/// The fraction a voxel fragment takes in, as radiance the same in every direction: with
/// inverse-square falloff `voxel_albedo · max(n·l, 0)` (`kd + ks`: the glossy lobe's energy
/// spread as if diffuse), with the report's [`reflectance`] for a viewer along the normal.
pub fn voxel_reflectance(
    m: &KernelMaterial,
    n: [i32; 3],
    l: [i32; 3],
    p: &FrameParams,
) -> [i32; 3] {
    if !p.has(flags::INVERSE_SQUARE) {
        return reflectance(m, n, l, n, ONE, p);
    }
    let ndl = dot12(n, l).max(0);
    [0, 1, 2].map(|c| mul12(m.voxel_albedo[c], ndl))
}

/// The albedo a voxel fragment reflects gathered indirect light with (a later bounce's):
/// `voxel_albedo` (`kd + ks`), as direct light with inverse-square falloff, or `kd` with the
/// report's.
pub fn voxel_albedo(m: &KernelMaterial, p: &FrameParams) -> [i32; 3] {
    if p.has(flags::INVERSE_SQUARE) {
        m.voxel_albedo
    } else {
        m.diffuse
    }
}

/// `incoming × reflectance`, channel by channel.
pub fn reflected(incoming: [i32; 3], reflectance: [i32; 3]) -> [i32; 3] {
    [0, 1, 2].map(|c| mul_shr(incoming[c], reflectance[c], 12))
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

    /// Within 2^-13 of `c / d²` plus one unit of rounding, from one voxel to beyond any volume
    /// (lights may sit outside it), and `d` below one voxel counts as one.
    #[test]
    fn inverse_square_matches_formula() {
        let mut worst = 0.0f64;
        for c in [1, 4096, 77_777, 3 << 20, (1 << 30) - 1] {
            for d in (4096..40_000_000)
                .step_by(9_973)
                .chain([4096, 65535, 65536, 1 << 24])
            {
                let exact = c as f64 / (d as f64 / 4096.0).powi(2);
                let got = inverse_square(c, d) as f64;
                let err = (exact - got).abs();
                assert!(err <= exact / 8192.0 + 1.0, "c {c} d {d}: {got} vs {exact}");
                worst = worst.max(err / exact.max(1.0));
            }
        }
        assert!(worst > 0.0);
        assert_eq!(inverse_square(4096, 100), inverse_square(4096, 4096));
        assert_eq!(inverse_square(4096, 4096), 4096);
        assert_eq!(inverse_square(4096, 8192), 1024);
    }
}
