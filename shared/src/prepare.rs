//! Host-side preparation: the one function, run once per frame and shared by both backends,
//! that turns a floating-point [`Scene`] into the integer inputs of the kernels. Floating point
//! is allowed here and nowhere after.
//!
//! # Coordinate formats defined here
//!
//! * **Voxel coordinates** (voxelization): grid space (one unit = one voxel) times
//!   `2^coord_bits`, with `coord_bits = 13 - log2(resolution)`, rounded to nearest. So the
//!   volume `[0, N]` spans `[0, 2^13]` and a coordinate is valid in `[-2^12, 3·2^12]`; triangles
//!   reaching further out are clipped to that box here. Differences then stay below `2^14`,
//!   2D edge functions below `2^29` and the integer normal below `2^29` in magnitude: all `i32`;
//!   only the plane test `n·(p - v0)` needs [`crate::fixed::Wide`]. Sub-voxel precision:
//!   9 bits at 16³ down to 4 bits at 512³.
//! * **Screen coordinates** (rasterization): pixels times `2^SUBPIXEL_BITS`, rounded to nearest,
//!   after clipping each triangle to the view frustum, so they lie in `[0, 2048·16] = [0, 2^15]`
//!   and edge functions stay below `2^31`.
//! * **Depth**: `1 - near / w` (`w`: distance along the view axis) in `Q24`, which is affine in
//!   screen space, so integer barycentrics interpolate it exactly.
//! * **Grid positions** (shading and cone tracing): grid space in `Q12`, clamped to
//!   `[-N, 2N]` voxels.

use glam::{DVec3, Vec3};

use crate::clip::{clip_polygon, fan};
use crate::error::SceneError;
use crate::fixed::{to_q12, ONE, ONE_Q15};
use crate::scene::{Material, Scene, Volume};
use crate::settings::{Settings, VoxelizeMode};

/// Fraction bits of screen coordinates.
pub const SUBPIXEL_BITS: u32 = 4;
/// Fraction bits of depth.
pub const DEPTH_BITS: u32 = 24;
/// Number of diffuse cones.
pub const DIFFUSE_CONES: usize = 9;
/// Entries of the gamma lookup table: one per `Q12` value in `0..=1.0`.
pub const GAMMA_LUT_SIZE: usize = ONE as usize + 1;

/// Bits of [`FrameParams::flags`].
pub mod flags {
    pub const DIRECT: u32 = 1;
    pub const INDIRECT_DIFFUSE: u32 = 2;
    pub const INDIRECT_SPECULAR: u32 = 4;
    pub const SHADOWS: u32 = 8;
    pub const REFRACTION: u32 = 16;
    pub const AMBIENT_OCCLUSION: u32 = 32;
    pub const SHADOWED_INJECTION: u32 = 64;
    pub const CONSERVATIVE: u32 = 128;
}

/// Per-frame constants of every kernel.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameParams {
    /// Voxels per side, `N`.
    pub resolution: u32,
    /// Mip levels, `log2(N) + 1` (the last is 1³).
    pub levels: u32,
    /// Fraction bits of voxel coordinates, `13 - log2(N)`.
    pub coord_bits: u32,
    pub width: u32,
    pub height: u32,
    /// Camera position, grid `Q12`.
    pub eye: [i32; 3],
    /// Unit view direction, `Q12`.
    pub forward: [i32; 3],
    /// Right and up vectors scaled by the tangent of the half field of view, `Q12`.
    pub right: [i32; 3],
    pub up: [i32; 3],
    /// Attenuation factor `k` per voxel of distance, `Q20` (a voxel is small, so `k` needs
    /// the finer format), at most 2047.
    pub attenuation_k: i32,
    pub ambient: i32,
    pub indirect_diffuse_strength: i32,
    pub indirect_specular_strength: i32,
    /// Linear background colour, `Q12`.
    pub background: [i32; 3],
    /// [`flags`] bits.
    pub flags: u32,
    /// Cone start offset along the normal, voxels in `Q12`.
    pub cone_start: i32,
    /// Sample spacing as a fraction of the cone diameter, `Q12`.
    pub cone_step: i32,
    /// Longest cone, voxels in `Q12`.
    pub cone_max_distance: i32,
    /// Cone diameter per unit of distance, `2·tan(half-angle)`, `Q12`.
    pub diffuse_aperture: i32,
    pub shadow_aperture: i32,
    /// Diffuse cone directions in the local frame (tangent, bitangent, normal), `Q12`.
    pub diffuse_dirs: [[i32; 3]; DIFFUSE_CONES],
    /// Cosine weights of the diffuse cones, `Q12`, summing to 1.0.
    pub diffuse_weights: [i32; DIFFUSE_CONES],
}

impl FrameParams {
    pub fn has(&self, flag: u32) -> bool {
        self.flags & flag != 0
    }
}

/// A triangle ready for voxelization.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct VoxelTriangle {
    /// Vertices in voxel coordinates.
    pub v: [[i32; 3]; 3],
    /// Unit normal for lighting, `Q12`, facing the side the mesh's vertex normals face.
    pub normal: [i32; 3],
    /// Dominant axis: the largest `|n_i|` of the integer normal; ties go to the lowest index.
    pub axis: u32,
    /// `-n_u / n_w` and `-n_v / n_w` in `Q15` for the projection axes `(u, v)` of `axis`
    /// (cyclic: x→(y,z), y→(z,x), z→(x,y)); only used to bound the voxels to test.
    pub depth_slope: [i32; 2],
    pub material: u32,
}

/// A triangle ready for rasterization, clipped to the view frustum and wound so that its edge
/// functions are positive inside.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RasterTriangle {
    /// Screen coordinates (`y` down), `SUBPIXEL_BITS` fraction bits.
    pub xy: [[i32; 2]; 3],
    /// `1 - near/w` in `Q24`.
    pub depth: [i32; 3],
    /// `1/w` relative to the largest of the three, `Q15`, at least 1.
    pub inv_w: [i32; 3],
    /// Grid positions, `Q12`.
    pub position: [[i32; 3]; 3],
    /// Unit vertex normals, `Q12`.
    pub normal: [[i32; 3]; 3],
    pub material: u32,
}

/// A material as the kernels read it; colours in `Q12`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct KernelMaterial {
    /// `diffuse_color × diffuse_reflectivity`.
    pub diffuse: [i32; 3],
    /// `specular_color × specular_reflectivity`.
    pub specular: [i32; 3],
    /// `emissivity × emissive_color`.
    pub emission: [i32; 3],
    /// `specular_color`: tints the refraction cone.
    pub refraction_tint: [i32; 3],
    pub transparency: i32,
    /// Voxel alpha, `round(255 · (1 - transparency))`.
    pub opacity8: u32,
    /// `1 / refractive_index`, `Q12`.
    pub eta: i32,
    /// Blinn-Phong exponent, see [`specular_exponent`].
    pub specular_exponent: u32,
    /// Specular and refraction cone diameter per unit distance, `Q12`.
    pub specular_aperture: i32,
}

/// A point light as the kernels read it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct KernelLight {
    /// Grid position, `Q12`.
    pub position: [i32; 3],
    /// `color × intensity`, `Q12`.
    pub color: [i32; 3],
}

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
    pub raster_triangles: Vec<RasterTriangle>,
    pub materials: Vec<KernelMaterial>,
    pub lights: Vec<KernelLight>,
    /// Linear `Q12` in `0..=1.0` to display 8-bit, by the settings' gamma.
    pub gamma_lut: Vec<u32>,
    pub stats: PrepareStats,
}

/// Voxel coordinate fraction bits for a resolution (see the module documentation).
pub fn voxel_coord_bits(resolution: u32) -> u32 {
    13 - resolution.trailing_zeros()
}

/// Blinn-Phong exponent for a specular diffusion `s`: the inverse of the Beckmann-roughness
/// mapping `s = sqrt(2 / (e + 2))`, so `e = 2/s² - 2`, clamped to `1..=1024`.
pub fn specular_exponent(specular_diffusion: f32) -> u32 {
    let s = (specular_diffusion as f64).max(1e-3);
    (2.0 / (s * s) - 2.0).round().clamp(1.0, 1024.0) as u32
}

/// Cone diameter per unit distance for a half-angle in degrees.
fn aperture(half_angle_deg: f32) -> i32 {
    to_q12(2.0 * (half_angle_deg as f64).to_radians().tan())
}

fn q12_color(c: [f32; 3], scale: f32) -> [i32; 3] {
    c.map(|v| to_q12((v * scale) as f64))
}

fn kernel_material(m: &Material, settings: &Settings) -> KernelMaterial {
    let s = m.specular_diffusion;
    let half_angle = settings.specular_cone_min_half_angle_deg
        + s * (settings.specular_cone_max_half_angle_deg
            - settings.specular_cone_min_half_angle_deg);
    KernelMaterial {
        diffuse: q12_color(m.diffuse_color, m.diffuse_reflectivity),
        specular: q12_color(m.specular_color, m.specular_reflectivity),
        emission: q12_color(m.emissive_color, m.emissivity),
        refraction_tint: q12_color(m.specular_color, 1.0),
        transparency: to_q12(m.transparency as f64),
        opacity8: (255.0 * (1.0 - m.transparency as f64)).round() as u32,
        eta: to_q12(1.0 / m.refractive_index as f64),
        specular_exponent: specular_exponent(s),
        specular_aperture: aperture(half_angle),
    }
}

/// The 9 diffuse cones: one along the normal and 8 at `tilt` from it, 45° apart in azimuth.
/// Weights are proportional to the cosine of each cone's angle to the normal, normalized.
fn diffuse_cones(tilt_deg: f32) -> ([[i32; 3]; DIFFUSE_CONES], [i32; DIFFUSE_CONES]) {
    let tilt = (tilt_deg as f64).to_radians();
    let mut dirs = [[0, 0, ONE]; DIFFUSE_CONES];
    let total = 1.0 + 8.0 * tilt.cos();
    let mut weights = [0; DIFFUSE_CONES];
    for (k, dir) in dirs.iter_mut().enumerate().skip(1) {
        let phi = (k - 1) as f64 * std::f64::consts::FRAC_PI_4;
        *dir = [
            to_q12(tilt.sin() * phi.cos()),
            to_q12(tilt.sin() * phi.sin()),
            to_q12(tilt.cos()),
        ];
        weights[k] = to_q12(tilt.cos() / total);
    }
    // The central cone takes the rounding remainder, so the weights sum to exactly 1.0.
    weights[0] = ONE - weights[1..].iter().sum::<i32>();
    (dirs, weights)
}

/// `round(255 · x^(1/gamma))` for `x = i / 4096`.
fn gamma_lut(gamma: f32) -> Vec<u32> {
    (0..GAMMA_LUT_SIZE)
        .map(|i| (255.0 * (i as f64 / ONE as f64).powf(1.0 / gamma as f64)).round() as u32)
        .collect()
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
    let mut raster_triangles = Vec::with_capacity(stats.input_triangles);
    for mesh in &scene.meshes {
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
            let clipped = push_voxel_triangles(&mut voxel_triangles, &volume, p, face_n, material);
            stats.clipped_for_voxels += clipped as usize;
            camera.push_raster_triangles(&mut raster_triangles, &volume, p, n, material);
        }
    }

    if voxel_triangles.is_empty() {
        return Err(SceneError::Invalid(format!(
            "scene `{}` has no triangles left after skipping {} degenerate ones",
            scene.name, stats.degenerate_triangles
        )));
    }
    let (diffuse_dirs, diffuse_weights) = diffuse_cones(settings.diffuse_cone_tilt_deg);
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
        attenuation_k: ((settings.attenuation_k * voxel) as f64 * (1 << 20) as f64)
            .round()
            .min(2047.0 * (1 << 20) as f64) as i32,
        ambient: to_q12(settings.ambient as f64),
        indirect_diffuse_strength: to_q12(settings.indirect_diffuse_strength as f64),
        indirect_specular_strength: to_q12(settings.indirect_specular_strength as f64),
        background: q12_color(settings.background, 1.0),
        flags: flag(settings.direct, flags::DIRECT)
            | flag(settings.indirect_diffuse, flags::INDIRECT_DIFFUSE)
            | flag(settings.indirect_specular, flags::INDIRECT_SPECULAR)
            | flag(settings.shadows, flags::SHADOWS)
            | flag(settings.refraction, flags::REFRACTION)
            | flag(settings.ambient_occlusion, flags::AMBIENT_OCCLUSION)
            | flag(settings.shadowed_injection, flags::SHADOWED_INJECTION)
            | flag(
                settings.voxelize == VoxelizeMode::Conservative,
                flags::CONSERVATIVE,
            ),
        cone_start: to_q12(settings.cone_start_offset as f64),
        cone_step: to_q12(settings.cone_step as f64),
        cone_max_distance: to_q12((settings.cone_max_distance * volume.resolution as f32) as f64),
        diffuse_aperture: aperture(settings.diffuse_cone_half_angle_deg),
        shadow_aperture: aperture(settings.shadow_cone_half_angle_deg),
        diffuse_dirs,
        diffuse_weights,
    };
    let lights = scene
        .lights
        .iter()
        .map(|l| KernelLight {
            position: grid_q12(&volume, Vec3::from(l.position)),
            color: q12_color(l.color, l.intensity),
        })
        .collect();
    Ok(Prepared {
        params,
        volume,
        voxel_triangles,
        raster_triangles,
        materials: scene
            .materials
            .iter()
            .map(|m| kernel_material(m, settings))
            .collect(),
        lights,
        gamma_lut: gamma_lut(settings.gamma),
        stats,
    })
}

/// Grid position in `Q12`, clamped to `[-N, 2N]` voxels.
fn grid_q12(volume: &Volume, p: Vec3) -> [i32; 3] {
    let n = volume.resolution as f64;
    let g = volume
        .to_grid(p)
        .clamp(DVec3::splat(-n), DVec3::splat(2.0 * n));
    g.to_array().map(to_q12)
}

/// How far, in voxel-coordinate units, `conservative` grows every voxel's box before testing
/// it against a snapped triangle. Snapping rounds each coordinate to the nearest unit, so every
/// point of the input triangle lies within 1/2 unit per axis of the snapped triangle (a convex
/// combination of the vertices' errors); a whole unit also covers the `f64` error of
/// `Volume::to_grid`. A voxel that the input triangle touches therefore always passes, and a
/// marked voxel is at most 1.5 units (3/32 voxel at 512³) from the input triangle.
pub const SNAP_DILATION: i32 = 1;

/// Voxel coordinates of a grid point (`coord_bits` fraction bits).
fn snap_voxel(g: DVec3, coord_bits: u32) -> [i32; 3] {
    let scale = (1u32 << coord_bits) as f64;
    g.to_array().map(|c| (c * scale).round() as i32)
}

/// Integer normal `(v1 - v0) × (v2 - v0)` of snapped voxel coordinates (exact in `i64`; the
/// kernels compute the same in `i32`, which the coordinate range guarantees is enough).
pub fn integer_normal(v: &[[i32; 3]; 3]) -> [i64; 3] {
    let e1 = [0, 1, 2].map(|i| (v[1][i] - v[0][i]) as i64);
    let e2 = [0, 1, 2].map(|i| (v[2][i] - v[0][i]) as i64);
    [
        e1[1] * e2[2] - e1[2] * e2[1],
        e1[2] * e2[0] - e1[0] * e2[2],
        e1[0] * e2[1] - e1[1] * e2[0],
    ]
}

/// The projection axes `(u, v)` of dominant axis `w`, in cyclic order.
pub fn projection_axes(w: u32) -> (usize, usize) {
    match w {
        0 => (1, 2),
        1 => (2, 0),
        _ => (0, 1),
    }
}

/// Builds the voxel triangle(s) of one scene triangle; returns whether it had to be clipped.
fn push_voxel_triangles(
    out: &mut Vec<VoxelTriangle>,
    volume: &Volume,
    p: [Vec3; 3],
    normal: Vec3,
    material: u32,
) -> bool {
    let n = volume.resolution as f64;
    let (lo, hi) = (-0.5 * n, 1.5 * n);
    let mut poly: Vec<DVec3> = p.iter().map(|&q| volume.to_grid(q)).collect();
    let inside = poly
        .iter()
        .all(|g| g.min_element() >= lo && g.max_element() <= hi);
    if !inside {
        for axis in 0..3 {
            let lerp = |a: &DVec3, b: &DVec3, t: f64| *a + (*b - *a) * t;
            poly = clip_polygon(&poly, |g| g[axis] - lo, lerp);
            poly = clip_polygon(&poly, |g| hi - g[axis], lerp);
        }
    }
    let coord_bits = voxel_coord_bits(volume.resolution);
    let normal = to_q12_unit(normal);
    for [a, b, c] in fan(&poly) {
        let v = [poly[a], poly[b], poly[c]].map(|g| snap_voxel(g, coord_bits));
        out.push(voxel_triangle(v, normal, material));
    }
    !inside
}

/// Dominant axis and depth slopes of snapped vertices.
pub fn voxel_triangle(v: [[i32; 3]; 3], normal: [i32; 3], material: u32) -> VoxelTriangle {
    let nn = integer_normal(&v);
    let abs = nn.map(i64::abs);
    let axis = if abs[0] >= abs[1] && abs[0] >= abs[2] {
        0
    } else if abs[1] >= abs[2] {
        1
    } else {
        2
    };
    let (u, w) = (projection_axes(axis), axis as usize);
    let slope = |c: usize| {
        if nn[w] == 0 {
            0
        } else {
            (-(nn[c] as f64) / nn[w] as f64 * ONE_Q15 as f64).round() as i32
        }
    };
    VoxelTriangle {
        v,
        normal,
        axis,
        depth_slope: [slope(u.0), slope(u.1)],
        material,
    }
}

fn to_q12_unit(v: Vec3) -> [i32; 3] {
    v.normalize_or(Vec3::Y).as_dvec3().to_array().map(to_q12)
}

/// The camera, expressed for rasterization (view space) and for the kernels (grid `Q12`).
struct CameraFrame {
    eye_world: DVec3,
    right_world: DVec3,
    up_world: DVec3,
    forward_world: DVec3,
    tan_x: f64,
    tan_y: f64,
    near: f64,
    width: f64,
    height: f64,
    eye: [i32; 3],
    forward: [i32; 3],
    right: [i32; 3],
    up: [i32; 3],
}

/// A vertex while it is clipped: view-space position, world position, normal.
#[derive(Clone, Copy)]
struct ClipVertex {
    view: DVec3,
    world: DVec3,
    normal: DVec3,
}

impl CameraFrame {
    fn new(scene: &Scene, volume: &Volume) -> CameraFrame {
        let c = &scene.camera;
        let eye = Vec3::from(c.eye).as_dvec3();
        let forward = (Vec3::from(c.target).as_dvec3() - eye).normalize();
        let right = forward.cross(Vec3::from(c.up).as_dvec3()).normalize();
        let up = right.cross(forward);
        let tan_y = (0.5 * (c.fov_deg as f64).to_radians()).tan();
        let tan_x = tan_y * c.width as f64 / c.height as f64;
        let eye_grid = volume
            .to_grid(eye.as_vec3())
            .clamp(DVec3::splat(-65536.0), DVec3::splat(65536.0));
        CameraFrame {
            eye_world: eye,
            right_world: right,
            up_world: up,
            forward_world: forward,
            tan_x,
            tan_y,
            // A thousandth of the volume: far below any surface of interest.
            near: volume.size as f64 * 1e-3,
            width: c.width as f64,
            height: c.height as f64,
            eye: eye_grid.to_array().map(to_q12),
            forward: forward.to_array().map(to_q12),
            right: (right * tan_x).to_array().map(to_q12),
            up: (up * tan_y).to_array().map(to_q12),
        }
    }

    /// Clips one triangle to the frustum and appends its rasterizable pieces.
    fn push_raster_triangles(
        &self,
        out: &mut Vec<RasterTriangle>,
        volume: &Volume,
        p: [Vec3; 3],
        n: [Vec3; 3],
        material: u32,
    ) {
        let mut poly: Vec<ClipVertex> = (0..3)
            .map(|i| {
                let world = p[i].as_dvec3();
                let d = world - self.eye_world;
                ClipVertex {
                    view: DVec3::new(
                        d.dot(self.right_world),
                        d.dot(self.up_world),
                        d.dot(self.forward_world),
                    ),
                    world,
                    normal: n[i].as_dvec3(),
                }
            })
            .collect();
        let lerp = |a: &ClipVertex, b: &ClipVertex, t: f64| ClipVertex {
            view: a.view + (b.view - a.view) * t,
            world: a.world + (b.world - a.world) * t,
            normal: a.normal + (b.normal - a.normal) * t,
        };
        let (tx, ty, near) = (self.tan_x, self.tan_y, self.near);
        poly = clip_polygon(&poly, |v| v.view.z - near, lerp);
        poly = clip_polygon(&poly, |v| v.view.z * tx - v.view.x, lerp);
        poly = clip_polygon(&poly, |v| v.view.z * tx + v.view.x, lerp);
        poly = clip_polygon(&poly, |v| v.view.z * ty - v.view.y, lerp);
        poly = clip_polygon(&poly, |v| v.view.z * ty + v.view.y, lerp);
        let sub = (1u32 << SUBPIXEL_BITS) as f64;
        for [a, b, c] in fan(&poly) {
            let mut tri = [poly[a], poly[b], poly[c]];
            let xy = |v: &ClipVertex| {
                let sx = (v.view.x / (v.view.z * tx) + 1.0) * 0.5 * self.width;
                let sy = (1.0 - v.view.y / (v.view.z * ty)) * 0.5 * self.height;
                [
                    (sx * sub).round().clamp(0.0, self.width * sub) as i32,
                    (sy * sub).round().clamp(0.0, self.height * sub) as i32,
                ]
            };
            let mut s = tri.each_ref().map(xy);
            let area = (s[1][0] - s[0][0]) as i64 * (s[2][1] - s[0][1]) as i64
                - (s[1][1] - s[0][1]) as i64 * (s[2][0] - s[0][0]) as i64;
            if area == 0 {
                continue;
            }
            if area < 0 {
                tri.swap(1, 2);
                s.swap(1, 2);
            }
            let inv_w = tri.map(|v| near / v.view.z);
            let max_inv_w = inv_w.iter().cloned().fold(0.0, f64::max);
            out.push(RasterTriangle {
                xy: s,
                depth: inv_w.map(|iw| {
                    ((1.0 - iw) * (1u32 << DEPTH_BITS) as f64)
                        .round()
                        .clamp(0.0, ((1u32 << DEPTH_BITS) - 1) as f64) as i32
                }),
                inv_w: inv_w.map(|iw| ((iw / max_inv_w) * ONE_Q15 as f64).round().max(1.0) as i32),
                position: tri.map(|v| grid_q12(volume, v.world.as_vec3())),
                normal: tri.map(|v| to_q12_unit(v.normal.as_vec3())),
                material,
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builtin::builtin_scene;

    #[test]
    fn diffuse_cone_weights_sum_to_one() {
        let (dirs, weights) = diffuse_cones(45.0);
        assert_eq!(weights.iter().sum::<i32>(), ONE);
        assert_eq!(dirs[0], [0, 0, ONE]);
        for d in &dirs[1..] {
            let len = ((d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) as f64).sqrt();
            assert!((len - ONE as f64).abs() < 2.0);
        }
    }

    #[test]
    fn specular_exponent_inverts_beckmann_mapping() {
        assert_eq!(specular_exponent(0.0), 1024);
        assert_eq!(specular_exponent(1.0), 1);
        assert_eq!(specular_exponent((2.0f32 / 66.0).sqrt()), 64);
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
        assert_eq!(p.gamma_lut[GAMMA_LUT_SIZE - 1], 255);
    }
}
