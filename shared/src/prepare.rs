//! Host-side preparation: the one function, run once per frame and shared by both backends,
//! that turns a floating-point [`Scene`] into the integer inputs of the kernels
//! ([`crate::types`]). Floating point is allowed here and nowhere after.

use glam::Vec3;

use crate::blend_normals::blend_normals;
use crate::camera::CameraFrame;
use crate::caustics::{is_mirror, trace_caustics, Caustics};
use crate::cones::{diffuse_cones, opacity_scale};
use crate::emitter_scales::emitter_scales;
use crate::error::SceneError;
use crate::fixed::{to_q12, ONE};
use crate::gamma::gamma_lut;
use crate::material::{aperture, kernel_material, q12_color};
use crate::scene::{PointLight, Scene, Volume};
use crate::settings::{DirectShadows, FaceBlend, LightFalloff, Settings, Toggle, VoxelizeMode};
use crate::shadow_bvh::{shadow_bvh, ShadowBvh};
use crate::snap::{grid_q12, push_voxel_triangles, voxel_coord_bits};
use crate::types::{
    flags, FrameParams, KernelLight, KernelMaterial, RasterTriangle, VoxelTriangle, MAX_LIGHT_COLOR,
};

/// What preparation did to the input, for the user.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct PrepareStats {
    pub input_triangles: usize,
    /// Zero-area triangles, skipped.
    pub degenerate_triangles: usize,
    /// Triangles split because they reached beyond the voxel coordinate range.
    pub clipped_for_voxels: usize,
}

/// All kernel inputs of one frame.
#[derive(Clone, Debug)]
pub struct Prepared {
    pub params: FrameParams,
    pub volume: Volume,
    pub voxel_triangles: Vec<VoxelTriangle>,
    /// The first this many voxel triangles are of meshes that do not move
    /// ([`Scene::moving_meshes`]); the moving ones follow.
    pub static_voxel_triangles: usize,
    pub raster_triangles: Vec<RasterTriangle>,
    pub materials: Vec<KernelMaterial>,
    pub lights: Vec<KernelLight>,
    /// Linear `Q12` in `0..=1.0` to display 8-bit, by the settings' gamma.
    pub gamma_lut: Vec<u32>,
    /// [`crate::cones::opacity_scale`] of the frame's `cone_step`.
    pub opacity_scale: Vec<u32>,
    /// The normals whose diffuse cones read pre-blended levels ([`crate::blend_normals`]).
    pub blend_normals: Vec<[i32; 3]>,
    /// The light through glass, with `flags::CAUSTICS` (else empty).
    pub caustics: Caustics,
    /// How brightly each emissive material's voxels shine, per face
    /// ([`crate::emitter_scales`]); empty in a frame without emitters or with surface voxels.
    pub emitter_scales: Vec<u32>,
    /// The triangles the shadow rays test, with `flags::SHADOW_RAYS` in a frame with point
    /// lights and shadows or shadowed injection (else empty).
    pub shadow_bvh: ShadowBvh,
    pub stats: PrepareStats,
}

impl Prepared {
    /// Whether the frame rasterizes a back layer (the farthest transparent surface of each
    /// pixel, where refraction leaves an object): when it refracts and some material is
    /// transparent. Both backends ask here.
    pub fn has_back_layer(&self) -> bool {
        self.params.has(flags::REFRACTION) && self.materials.iter().any(|m| m.transparency > 0)
    }

    /// Whether some pixel may trace a specular or a refraction cone: the frame has them on
    /// and a material that is specular and not wholly transparent, or transparent (the GPU
    /// shades a frame without either by a pipeline that has no code for them).
    pub fn has_mirror_cones(&self) -> bool {
        let specular = self
            .materials
            .iter()
            .any(|m| m.specular.iter().any(|&c| c > 0) && m.transparency < ONE);
        (self.params.has(flags::INDIRECT_SPECULAR) && specular) || self.has_back_layer()
    }

    /// Whether the frame builds a second grid, one bounce beyond the diffuse cones', for its
    /// specular, refraction and shadow cones: with `specular_extra_bounce`, where some pixel
    /// traces a specular or refraction cone. What a mirror or glass shows then has the light
    /// of the bounce after it, as a truth path through them does (`truth --bounces N` counts
    /// mirrors and glass as no bounce). Both backends ask here.
    pub fn specular_extra_bounce(&self) -> bool {
        self.params.has(flags::SPECULAR_EXTRA_BOUNCE) && self.has_mirror_cones()
    }

    /// The inject and mips passes of a frame: one per bounce, then the specular cones' extra
    /// bounce; with emitters ([`flags::EMITTER_PASS`]) first a pass of their light alone. The
    /// diffuse cones gather an emitter as they gather a point light's voxels, so without it an
    /// emitter's light would scatter once less than a point light's (whose direct light the
    /// pixels compute) and `bounces = 1` would lack the truth's emitter → surface → surface.
    /// Both backends ask here.
    pub fn inject_passes(&self) -> u32 {
        self.bounce_passes() + self.specular_extra_bounce() as u32
    }

    /// The inject passes before the specular cones' extra bounce: the emitters' pass and the
    /// bounces (the grid the diffuse cones read is the last of them).
    pub fn bounce_passes(&self) -> u32 {
        self.first_bounce_pass() + self.params.bounces
    }

    /// The index of the pass of the first bounce: 1 after the emitters' pass, else 0. Pass `i`
    /// is bounce `i + 1 - first_bounce_pass()`, bounce 0 the emitters' light alone.
    pub fn first_bounce_pass(&self) -> u32 {
        self.params.has(flags::EMITTER_PASS) as u32
    }

    /// Whether the frame carries the light through glass and off mirrors by its caustic
    /// samples (and sees transparent voxels as opaque, a mirror's as diffuse only): with
    /// `caustics` and inverse-square light, in a frame with glass that refracts or a mirror.
    pub fn has_caustics(&self) -> bool {
        self.params.has(flags::CAUSTICS)
    }
}

/// Prepares a validated scene for the kernels.
pub fn prepare(scene: &Scene, settings: &Settings) -> Result<Prepared, SceneError> {
    settings.validate()?;
    scene.validate()?;
    let bounds = scene
        .bounds()
        .ok_or_else(|| SceneError::Invalid(format!("scene `{}` has no triangles", scene.name)))?;
    let volume = match &scene.volume {
        Some(v) => Volume {
            resolution: settings.resolution,
            ..v.clone()
        },
        None => Volume::fit(bounds, settings.resolution, settings.volume_margin)?,
    };
    volume.validate()?;

    let mut stats = PrepareStats {
        input_triangles: scene.triangle_count(),
        ..PrepareStats::default()
    };
    let camera = CameraFrame::new(scene, &volume);
    let mut voxel_triangles = Vec::with_capacity(stats.input_triangles);
    let mut moving_voxel_triangles = Vec::new();
    let mut raster_triangles = Vec::with_capacity(stats.input_triangles);
    for (m, mesh) in scene.meshes.iter().enumerate() {
        let voxel_list = if scene.moving_meshes.contains(&m) {
            &mut moving_voxel_triangles
        } else {
            &mut voxel_triangles
        };
        for t in mesh.indices.chunks_exact(3) {
            let idx = [t[0], t[1], t[2]].map(|i| i as usize);
            let p = idx.map(|i| mesh.positions[i]);
            let n = idx.map(|i| mesh.normals[i]);
            // Degenerate in f64, where neither a micrometre nor 1e20 units under- or overflow.
            let d = p.map(|q| q.as_dvec3());
            let face64 = (d[1] - d[0]).cross(d[2] - d[0]);
            let longest = (d[1] - d[0])
                .length_squared()
                .max((d[2] - d[1]).length_squared())
                .max((d[0] - d[2]).length_squared());
            if face64.length() <= 1e-7 * longest || longest == 0.0 {
                stats.degenerate_triangles += 1;
                continue;
            }
            // Lighting normal: the winding's normal, turned to the side the vertex normals
            // face; from the f32 cross product where that is finite and non-zero (the bytes
            // of ordinary scenes depend on it), else from the f64 one.
            let face32 = (p[1] - p[0]).cross(p[2] - p[0]);
            let face = if face32.is_finite() && face32 != Vec3::ZERO {
                face32
            } else {
                face64.normalize().as_vec3()
            };
            let vertex_side = n[0] + n[1] + n[2];
            let face_n = if face.dot(vertex_side) < 0.0 {
                -face
            } else {
                face
            }
            .normalize();
            let material = mesh.material as u32;
            let clipped = push_voxel_triangles(voxel_list, &volume, p, face_n, material);
            stats.clipped_for_voxels += clipped as usize;
            camera.push_raster_triangles(&mut raster_triangles, &volume, p, n, material);
        }
    }

    // The voxel grid does not depend on the order of triangles; the image does (ties in
    // depth go to the first), so raster triangles keep the scene's order.
    let static_voxel_triangles = voxel_triangles.len();
    voxel_triangles.append(&mut moving_voxel_triangles);
    if voxel_triangles.is_empty() {
        return Err(SceneError::Invalid(format!(
            "scene `{}` has no triangles left after skipping {} degenerate ones",
            scene.name, stats.degenerate_triangles
        )));
    }
    let (diffuse_dirs, diffuse_weights) = diffuse_cones(
        settings.diffuse_cone_tilt_deg,
        settings.diffuse_cone_count as usize,
    );
    let voxel = volume.voxel_size();
    let flag = |on: bool, bit: u32| if on { bit } else { 0 };
    let params = FrameParams {
        resolution: volume.resolution,
        levels: volume.resolution.trailing_zeros() + 1,
        coord_bits: voxel_coord_bits(volume.resolution),
        width: scene.camera.width,
        height: scene.camera.height,
        eye: camera.eye,
        forward: camera.forward,
        right: camera.right,
        up: camera.up,
        // Q20, capped at 2047.0: the largest whole value whose Q20 form fits an i32.
        attenuation_k: ((settings.attenuation_k * voxel) as f64 * (1 << 20) as f64)
            .round()
            .min(2047.0 * (1 << 20) as f64) as i32,
        ambient: to_q12(settings.ambient as f64),
        indirect_diffuse_strength: to_q12(settings.indirect_diffuse_strength as f64),
        indirect_specular_strength: to_q12(settings.indirect_specular_strength as f64),
        background: q12_color(settings.background, 1.0),
        flags: Toggle::ALL
            .iter()
            .map(|t| flag(t.is_on(settings), t.flag()))
            .fold(0, |a, b| a | b)
            | flag(
                settings.voxelize == VoxelizeMode::Conservative,
                flags::CONSERVATIVE,
            )
            | flag(
                settings.light_falloff == LightFalloff::InverseSquare,
                flags::INVERSE_SQUARE,
            )
            | flag(settings.anisotropic, flags::ANISOTROPIC)
            | flag(
                settings.anisotropic && settings.one_sided_voxels,
                flags::ONE_SIDED,
            )
            | flag(
                settings.anisotropic && settings.face_blend == FaceBlend::Occluding,
                flags::OCCLUDING_FACES,
            )
            | flag(settings.specular_extra_bounce, flags::SPECULAR_EXTRA_BOUNCE)
            | flag(
                settings.anisotropic && settings.one_sided_voxels && settings.contact_occlusion,
                flags::CONTACT,
            )
            | flag(
                settings.direct_shadows == DirectShadows::Rays,
                flags::SHADOW_RAYS,
            ),
        cone_start: to_q12(settings.cone_start_offset as f64),
        cone_step: to_q12(settings.cone_step as f64),
        cone_max_distance: to_q12((settings.cone_max_distance * volume.resolution as f32) as f64),
        diffuse_aperture: aperture(settings.diffuse_cone_half_angle_deg),
        shadow_aperture: aperture(settings.shadow_cone_half_angle_deg),
        diffuse_level_cap: to_q12(settings.diffuse_level_cap as f64),
        diffuse_dirs,
        diffuse_weights,
        samples_per_pixel: settings.samples_per_pixel,
        bounces: settings.bounces,
    };
    let lights: Vec<KernelLight> = scene
        .lights
        .iter()
        .enumerate()
        .map(|(i, l)| kernel_light(i, l, &volume, settings.light_falloff))
        .collect::<Result<_, _>>()?;
    let mut materials: Vec<KernelMaterial> = scene
        .materials
        .iter()
        .map(|m| kernel_material(m, settings))
        .collect();
    // Caustics where glass refracts or a mirror reflects, in the physical light model: the
    // glass's voxels opaque and a mirror's shining its diffuse share, the rest traced here.
    let glass = settings.refraction && materials.iter().any(|m| m.transparency > 0);
    let mirrors = scene.materials.iter().any(is_mirror);
    let physical = settings.light_falloff == LightFalloff::InverseSquare;
    let mut params = params;
    let caustics = if settings.caustics && physical && (glass || mirrors) {
        params.flags |= flags::CAUSTICS;
        for (k, m) in materials.iter_mut().zip(&scene.materials) {
            if glass && k.transparency > 0 {
                k.coverage8 = 255;
            }
            if is_mirror(m) {
                k.voxel_albedo = k.diffuse;
            }
        }
        trace_caustics(scene, &volume, settings.refraction)
    } else {
        Caustics::default()
    };
    // An emitter's own light is its direct light, which the first bounce must gather too.
    if voxel_triangles
        .iter()
        .any(|t| materials[t.material as usize].emits())
    {
        params.flags |= flags::EMITTER_PASS;
    }
    let blend_normals = blend_normals(&params, &raster_triangles, &materials);
    let emitter_scales = emitter_scales(&voxel_triangles, &materials, &params);
    let shadows = params.has(flags::DIRECT) && params.has(flags::SHADOWS);
    let shadow_bvh = if params.has(flags::SHADOW_RAYS)
        && (shadows || params.has(flags::SHADOWED_INJECTION))
        && !lights.is_empty()
    {
        shadow_bvh(&voxel_triangles, &materials)
    } else {
        ShadowBvh::default()
    };
    Ok(Prepared {
        params,
        volume,
        voxel_triangles,
        static_voxel_triangles,
        raster_triangles,
        materials,
        lights,
        gamma_lut: gamma_lut(settings.gamma),
        opacity_scale: opacity_scale(settings.cone_step),
        blend_normals,
        caustics,
        emitter_scales,
        shadow_bvh,
        stats,
    })
}

/// A point light in grid units. Inverse-square light is scaled to one voxel of distance with
/// the Lambertian `1/π` folded in, so that kernels compute `color / d²` with `d` in voxels.
fn kernel_light(
    index: usize,
    l: &PointLight,
    volume: &Volume,
    falloff: LightFalloff,
) -> Result<KernelLight, SceneError> {
    let scale = match falloff {
        LightFalloff::InverseSquare => {
            let voxel = volume.voxel_size() as f64;
            1.0 / (std::f64::consts::PI * voxel * voxel)
        }
        LightFalloff::Report => 1.0,
    };
    let color = l.color.map(|c| c as f64 * l.intensity as f64 * scale);
    let brightest = color.iter().cloned().fold(0.0, f64::max);
    if brightest * ONE as f64 > MAX_LIGHT_COLOR as f64 {
        return Err(SceneError::Invalid(format!(
            "lights[{index}]: `color × intensity / (π·voxel²)` is {brightest:.0} at {}³ voxels of \
             {} world units, above the fixed-point limit {}; lower `intensity` or the resolution",
            volume.resolution,
            volume.voxel_size(),
            MAX_LIGHT_COLOR / ONE
        )));
    }
    Ok(KernelLight {
        position: grid_q12(volume, Vec3::from(l.position)),
        color: color.map(to_q12),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builtin::builtin_scene;
    use crate::fixed::ONE_Q15;
    use crate::gamma::GAMMA_LUT_SIZE;

    /// The frames that trace specular or refraction cones: the glossy spheres' and the glass
    /// sphere's, not the matte scenes', and none with both kinds of cone switched off.
    #[test]
    fn a_frame_knows_whether_it_traces_mirror_cones() {
        let off = Settings {
            indirect_specular: false,
            refraction: false,
            ..Settings::default()
        };
        for (name, mirrors) in [
            ("cornell", false),
            ("emissive", false),
            ("leak", false),
            ("glossy", true),
            ("glass", true),
        ] {
            let scene = builtin_scene(name).unwrap();
            let p = prepare(&scene, &Settings::default()).unwrap();
            assert_eq!(p.has_mirror_cones(), mirrors, "{name}");
            assert!(!prepare(&scene, &off).unwrap().has_mirror_cones(), "{name}");
        }
    }

    #[test]
    fn cornell_prepares_within_formats() {
        let scene = builtin_scene("cornell").unwrap();
        let p = prepare(&scene, &Settings::default()).unwrap();
        assert_eq!(p.stats.degenerate_triangles, 0);
        assert_eq!(p.stats.clipped_for_voxels, 0);
        assert_eq!(p.voxel_triangles.len(), scene.triangle_count());
        let limit = 1 << 13;
        for t in &p.voxel_triangles {
            for v in t.v {
                assert!(v.iter().all(|&c| (0..=limit).contains(&c)), "{v:?}");
            }
            assert!(t.depth_slope.iter().all(|s| s.abs() <= ONE_Q15));
        }
        for t in &p.raster_triangles {
            for xy in t.xy {
                assert!(xy[0] <= 1280 * 16 && xy[1] <= 720 * 16);
            }
        }
        assert!(!p.raster_triangles.is_empty());
        assert_eq!(p.gamma_lut[0], 0);
        assert_eq!(p.gamma_lut[GAMMA_LUT_SIZE - 1], 255 << 4);
    }

    /// A light too bright for the fixed-point range at this voxel size is an error naming it,
    /// not a wrapped integer; the same light with the report's falloff is fine.
    #[test]
    fn a_light_beyond_the_range_is_named() {
        let mut scene = builtin_scene("cornell").unwrap();
        scene.lights[0].intensity = 64.0;
        let settings = Settings {
            resolution: 512,
            ..Settings::default()
        };
        let err = prepare(&scene, &settings).unwrap_err().to_string();
        assert!(
            err.contains("lights[0]") && err.contains("intensity"),
            "{err}"
        );
        let report = Settings {
            light_falloff: LightFalloff::Report,
            ..settings.clone()
        };
        assert!(prepare(&scene, &report).is_ok());
        scene.lights[0].intensity = 1.6;
        assert!(prepare(&scene, &settings).is_ok());
    }
}
