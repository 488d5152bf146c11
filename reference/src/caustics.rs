//! The light through glass and off mirrors at one surface point, from the frame's caustic samples
//! (`conetrace_shared::caustics`, traced on the host): the samples less than a voxel away on
//! surfaces facing within about 45° of the point's normal, weighed by `1 − d²` (`d` in voxels)
//! and averaged. The host's estimate is already smooth over two voxels; this only carries it
//! from the samples, one per voxel, to every point between them.
//! Twin: `gpu/shader/caustics.wgsl`.

use conetrace_shared::caustics::{Caustics, FACING_COS};
use conetrace_shared::fixed::{dot12, sub3, ONE};

/// Radiance per unit albedo (`Q12`) arriving through glass or off a mirror at `pos` (grid `Q12`) on a surface
/// of unit normal `n`; 0 where no sample is near.
pub fn caustic_light(c: &Caustics, resolution: u32, pos: [i32; 3], n: [i32; 3]) -> [i32; 3] {
    let bins = (resolution / 2) as i32;
    // The bins of 2 voxels (`pos >> 13`) that the voxel around `pos` on each side overlaps.
    let lo = pos.map(|v| ((v - ONE) >> 13).clamp(0, bins - 1));
    let hi = pos.map(|v| ((v + ONE) >> 13).clamp(0, bins - 1));
    let mut weights = 0u32;
    let mut sums = [0u32; 3];
    for z in lo[2]..=hi[2] {
        for y in lo[1]..=hi[1] {
            for x in lo[0]..=hi[0] {
                let bin = (x + bins * (y + bins * z)) as usize;
                for i in c.bin_starts[bin]..c.bin_starts[bin + 1] {
                    let s = &c.samples[i as usize];
                    let d = sub3(s.position, pos);
                    if dot12(n, s.normal) < FACING_COS || d.iter().any(|v| v.abs() >= ONE) {
                        continue;
                    }
                    // d² in Q24, below 3·2^24; the weight 1 − d² in Q8, so that a sum of
                    // weight × value (below 2^8 · 2^14 each) over every sample in reach (at
                    // most 27 voxels × 6 faces) stays in a u32.
                    let d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                    if d2 >= ONE * ONE {
                        continue;
                    }
                    let w = ((ONE * ONE - d2) >> 16) as u32;
                    weights += w;
                    for k in 0..3 {
                        sums[k] += w * s.value[k] as u32;
                    }
                }
            }
        }
    }
    if weights == 0 {
        return [0; 3];
    }
    sums.map(|s| (s / weights) as i32)
}

#[cfg(test)]
mod tests {
    use super::*;
    use conetrace_shared::fixed::from_q12;
    use conetrace_shared::shapes::{cuboid, quad};
    use conetrace_shared::snap::grid_q12;
    use conetrace_shared::types::flags;
    use conetrace_shared::{builtin_scene, prepare, Camera, Material, Scene, Settings};
    use glam::{Mat4, Vec3};

    /// A small square emitter of radiance 8 at height 1, facing down onto a white floor, with
    /// a clear glass pane 0.05 thick and 1.2 wide at height 0.25 (and `pane: false`, without
    /// it). Light that its sides reflect (total internal reflection) lands 0.4 or more from the
    /// centre; with the pane halfway up, it would land at the centre.
    fn pane_scene(pane: bool) -> Scene {
        let v = |x: f32, y: f32, z: f32| Vec3::new(x, y, z);
        let mut meshes = vec![
            quad(
                "floor",
                [
                    v(-1., 0., 1.),
                    v(1., 0., 1.),
                    v(1., 0., -1.),
                    v(-1., 0., -1.),
                ],
                0,
            ),
            quad(
                "emitter",
                [
                    v(-0.1, 1., -0.1),
                    v(0.1, 1., -0.1),
                    v(0.1, 1., 0.1),
                    v(-0.1, 1., 0.1),
                ],
                1,
            ),
        ];
        if pane {
            meshes.push(cuboid(
                "pane",
                v(1.2, 0.05, 1.2),
                Mat4::from_translation(v(0., 0.25, 0.)),
                2,
            ));
        }
        Scene {
            name: "pane".into(),
            meshes,
            materials: vec![
                Material::diffuse([1.0, 1.0, 1.0]),
                Material {
                    emissivity: 8.0,
                    ..Material::diffuse([0.0, 0.0, 0.0])
                },
                Material {
                    transparency: 1.0,
                    refractive_index: 1.5,
                    ..Material::diffuse([0.0, 0.0, 0.0])
                },
            ],
            lights: vec![],
            camera: Camera {
                eye: [0.0, 0.5, 3.0],
                target: [0.0, 0.5, 0.0],
                up: [0.0, 1.0, 0.0],
                fov_deg: 40.0,
                width: 64,
                height: 36,
            },
            volume: None,
            moving_meshes: vec![],
        }
    }

    /// Under the pane, the floor receives what the emitter sends through it: `E/π` with `E`
    /// the emitter's irradiance (`Le · s²/h²` less the square's spread), seen through a slab
    /// (which brings its image `t·(1 − 1/n)` nearer) and through two surfaces of Fresnel
    /// transmittance 0.96 each; nothing arrives where the pane is not, or without it.
    #[test]
    fn light_through_a_pane_arrives_below_it() {
        let settings = Settings {
            resolution: 64,
            ..Settings::default()
        };
        let prep = prepare(&pane_scene(true), &settings).unwrap();
        assert!(prep.has_caustics());
        assert_eq!(prep.materials[2].coverage8, 255);
        let up = [0, ONE, 0];
        let at = |x: f32, z: f32| {
            let pos = grid_q12(&prep.volume, Vec3::new(x, 0.0, z));
            caustic_light(&prep.caustics, prep.params.resolution, pos, up)
        };
        // The square's irradiance at its centre below: Le·∫cos²/d² dA over the square.
        let mut e = 0.0f64;
        let n = 200;
        for i in 0..n {
            for j in 0..n {
                let x = -0.1 + 0.2 * (i as f64 + 0.5) / n as f64;
                let z = -0.1 + 0.2 * (j as f64 + 0.5) / n as f64;
                let d2 = x * x + z * z + 1.0;
                e += 8.0 * (0.2 * 0.2 / (n * n) as f64) / (d2 * d2);
            }
        }
        let nearer = 1.0 / (1.0f64 - 0.05 * (1.0 - 1.0 / 1.5)).powi(2);
        let expected = e / std::f64::consts::PI * nearer * 0.96 * 0.96;
        // The mean over a patch 0.16 across (where `E` falls by under 2%), against the noise
        // of the photons' estimate.
        let mut sum = 0.0;
        for i in -2..=2 {
            for j in -2..=2 {
                let got = at(0.04 * i as f32, 0.04 * j as f32);
                assert!(got[0] == got[1] && got[1] == got[2], "{got:?}");
                sum += from_q12(got[0]) / 25.0;
            }
        }
        let expected = expected * 0.99;
        assert!(
            (sum - expected).abs() < 0.06 * expected,
            "{sum} vs {expected}"
        );
        // Beyond the pane's shadow on the floor (0.8 from the centre) the emitter's light
        // arrives unrefracted: no caustic.
        assert_eq!(at(0.95, 0.0), [0; 3]);
        // Facing away, no light.
        let pos = grid_q12(&prep.volume, Vec3::ZERO);
        let down = [0, -ONE, 0];
        assert_eq!(caustic_light(&prep.caustics, 64, pos, down), [0; 3]);
        let none = prepare(&pane_scene(false), &settings).unwrap();
        assert!(none.caustics.samples.is_empty());
    }

    /// A white floor, a small square emitter of radiance 8 at (0.5, 0.5, 0) facing up, and a
    /// mirror of `ks` 0.95 facing down at height 1: the floor receives the emitter's light only
    /// off the mirror, as from its image at height 1.5 (`E = ks·Le·∫h²/d⁴ dA`).
    #[test]
    fn light_off_a_mirror_arrives_from_its_image() {
        let v = |x: f32, y: f32, z: f32| Vec3::new(x, y, z);
        let mut scene = pane_scene(false);
        scene.meshes[1] = quad(
            "emitter",
            [
                v(0.35, 0.5, 0.15),
                v(0.65, 0.5, 0.15),
                v(0.65, 0.5, -0.15),
                v(0.35, 0.5, -0.15),
            ],
            1,
        );
        scene.meshes.push(quad(
            "mirror",
            [
                v(-1., 1., -1.),
                v(1., 1., -1.),
                v(1., 1., 1.),
                v(-1., 1., 1.),
            ],
            2,
        ));
        scene.materials[2] = Material::glossy(([0.0; 3], 0.0), ([1.0; 3], 0.95, 0.0));
        let prep = prepare(&scene, &Settings::default()).unwrap();
        assert!(prep.has_caustics());
        // The mirror's voxels shine only its diffuse share (none).
        assert_eq!(prep.materials[2].voxel_albedo, [0; 3]);
        let mut e = 0.0f64;
        let n = 200;
        for i in 0..n {
            for j in 0..n {
                let x = 0.35 + 0.3 * (i as f64 + 0.5) / n as f64;
                let z = -0.15 + 0.3 * (j as f64 + 0.5) / n as f64;
                let d2 = (x + 0.5).powi(2) + z * z + 1.5 * 1.5;
                e += 0.95 * 8.0 * (0.09 / (n * n) as f64) * 1.5 * 1.5 / (d2 * d2);
            }
        }
        let expected = e / std::f64::consts::PI;
        let mut sum = 0.0;
        for i in -2..=2 {
            for j in -2..=2 {
                let pos = grid_q12(
                    &prep.volume,
                    Vec3::new(-0.5 + 0.04 * i as f32, 0.0, 0.04 * j as f32),
                );
                let got = caustic_light(&prep.caustics, prep.params.resolution, pos, [0, ONE, 0]);
                sum += from_q12(got[0]) / 25.0;
            }
        }
        assert!(
            (sum - expected).abs() < 0.08 * expected,
            "{sum} vs {expected}"
        );
    }

    /// Only a frame with glass that refracts or a mirror, in the physical light model, has
    /// caustics; `caustics = false` keeps the glass's voxels at their own opacity and a
    /// mirror's light as before.
    #[test]
    fn only_glass_that_refracts_or_a_mirror_has_caustics() {
        let glass = builtin_scene("glass").unwrap();
        let on = prepare(&glass, &Settings::default()).unwrap();
        assert!(on.params.has(flags::CAUSTICS) && !on.caustics.samples.is_empty());
        for settings in [
            Settings {
                caustics: false,
                ..Settings::default()
            },
            Settings {
                refraction: false,
                ..Settings::default()
            },
            // The photons' light is the physical model's.
            Settings {
                light_falloff: conetrace_shared::LightFalloff::Report,
                ..Settings::default()
            },
        ] {
            let off = prepare(&glass, &settings).unwrap();
            assert!(!off.has_caustics() && off.caustics.bin_starts.is_empty());
            assert!(off.materials.iter().all(|m| m.coverage8 == m.opacity8));
        }
        let cornell = prepare(&builtin_scene("cornell").unwrap(), &Settings::default()).unwrap();
        assert!(!cornell.has_caustics());
        let glossy = builtin_scene("glossy").unwrap();
        assert!(prepare(&glossy, &Settings::default())
            .unwrap()
            .has_caustics());
        let off = Settings {
            caustics: false,
            ..Settings::default()
        };
        let off = prepare(&glossy, &off).unwrap();
        assert!(!off.has_caustics());
        assert!(off
            .materials
            .iter()
            .all(|m| m.voxel_albedo == conetrace_shared::fixed::add3(m.diffuse, m.specular)));
    }
}
