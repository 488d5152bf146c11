//! The scene model: meshes, materials, point lights, camera and voxel volume, in world units
//! and floating point. Nothing here runs in a kernel; `prepare.rs` turns it into kernel inputs.

use glam::Vec3;
use serde::{Deserialize, Deserializer};

use crate::error::SceneError;

/// Deserializes exactly three numbers: serde's `[f32; 3]` would let TOML's `[0, 1, 3.9, 7]`
/// through and drop the extra elements.
pub fn array3<'de, D: Deserializer<'de>>(d: D) -> Result<[f32; 3], D::Error> {
    let v = Vec::<f32>::deserialize(d)?;
    <[f32; 3]>::try_from(v.as_slice()).map_err(|_| {
        serde::de::Error::custom(format!("expected 3 numbers, got {}: {v:?}", v.len()))
    })
}

/// Surface description, with the fields of the report (Präntare & Johansson's course report).
/// Colours are linear RGB in `0..=1`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Material {
    #[serde(deserialize_with = "array3")]
    pub diffuse_color: [f32; 3],
    /// Scales `diffuse_color`; `0..=1`.
    pub diffuse_reflectivity: f32,
    #[serde(deserialize_with = "array3")]
    pub specular_color: [f32; 3],
    /// Scales `specular_color`; `0..=1`.
    pub specular_reflectivity: f32,
    /// Roughness of the specular lobe, `0..=1`: 0 is a mirror; it widens the specular cone and
    /// lowers the Blinn-Phong exponent (see `material::specular_exponent`).
    pub specular_diffusion: f32,
    /// Emitted radiance is `emissivity × emissive_color`.
    pub emissivity: f32,
    #[serde(deserialize_with = "array3")]
    pub emissive_color: [f32; 3],
    /// `0..=1`: 0 is opaque, 1 fully transparent (refraction only).
    pub transparency: f32,
    /// Refractive index for the refraction cone; `>= 1`.
    pub refractive_index: f32,
}

impl Default for Material {
    fn default() -> Self {
        Material {
            diffuse_color: [0.8, 0.8, 0.8],
            diffuse_reflectivity: 1.0,
            specular_color: [1.0, 1.0, 1.0],
            specular_reflectivity: 0.0,
            specular_diffusion: 0.5,
            emissivity: 0.0,
            emissive_color: [1.0, 1.0, 1.0],
            transparency: 0.0,
            refractive_index: 1.5,
        }
    }
}

impl Material {
    /// A plain Lambertian material.
    pub fn diffuse(color: [f32; 3]) -> Self {
        Material {
            diffuse_color: color,
            ..Material::default()
        }
    }

    /// A diffuse base `(colour, reflectivity)` under a specular lobe `(colour, reflectivity,
    /// diffusion)`.
    pub fn glossy(diffuse: ([f32; 3], f32), specular: ([f32; 3], f32, f32)) -> Self {
        Material {
            diffuse_color: diffuse.0,
            diffuse_reflectivity: diffuse.1,
            specular_color: specular.0,
            specular_reflectivity: specular.1,
            specular_diffusion: specular.2,
            ..Material::default()
        }
    }

    /// Checks that every field is finite and within its documented range; `at` says where
    /// the material comes from (`objects[2].material`, `material #3`).
    pub fn validate(&self, at: &str) -> Result<(), SceneError> {
        let unit = |field: &str, v: f32| {
            if v.is_finite() && (0.0..=1.0).contains(&v) {
                Ok(())
            } else {
                Err(SceneError::Invalid(format!(
                    "{at}: `{field}` must be in 0..=1, got {v}"
                )))
            }
        };
        for (field, c) in [
            ("diffuse_color", self.diffuse_color),
            ("specular_color", self.specular_color),
        ] {
            for v in c {
                unit(field, v)?;
            }
        }
        unit("diffuse_reflectivity", self.diffuse_reflectivity)?;
        unit("specular_reflectivity", self.specular_reflectivity)?;
        unit("specular_diffusion", self.specular_diffusion)?;
        unit("transparency", self.transparency)?;
        for v in self.emissive_color {
            unit("emissive_color", v)?;
        }
        if !(self.emissivity.is_finite() && (0.0..=8.0).contains(&self.emissivity)) {
            return Err(SceneError::Invalid(format!(
                "{at}: `emissivity` must be in 0..=8, got {}",
                self.emissivity
            )));
        }
        if !(self.refractive_index.is_finite() && (1.0..=4.0).contains(&self.refractive_index)) {
            return Err(SceneError::Invalid(format!(
                "{at}: `refractive_index` must be in 1..=4, got {}",
                self.refractive_index
            )));
        }
        Ok(())
    }
}

/// A triangle mesh with one material. `normals` is per vertex, same length as `positions`.
#[derive(Clone, Debug)]
pub struct Mesh {
    pub name: String,
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    /// Three vertex indices per triangle.
    pub indices: Vec<u32>,
    pub material: usize,
}

impl Mesh {
    /// A mesh with no triangles yet.
    pub fn empty(name: &str, material: usize) -> Mesh {
        Mesh {
            name: name.into(),
            positions: vec![],
            normals: vec![],
            indices: vec![],
            material,
        }
    }

    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }
}

/// An isotropic point light of radiant intensity `color × intensity`: irradiance at distance
/// `d` is `I·cos/d²` (or, with `light_falloff = "report"`, the report's `I / (1 + (k·d)²)`).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointLight {
    #[serde(deserialize_with = "array3")]
    pub position: [f32; 3],
    #[serde(default = "white", deserialize_with = "array3")]
    pub color: [f32; 3],
    #[serde(default = "one")]
    pub intensity: f32,
}

impl PointLight {
    /// Checks each field; `at` names the light (`lights[2]`).
    pub fn validate(&self, at: &str) -> Result<(), SceneError> {
        if !self.position.iter().all(|v| v.is_finite()) {
            return Err(SceneError::Invalid(format!(
                "{at}: `position` must be finite, got {:?}",
                self.position
            )));
        }
        if !self.color.iter().all(|c| (0.0..=1.0).contains(c)) {
            return Err(SceneError::Invalid(format!(
                "{at}: `color` must be in 0..=1, got {:?}",
                self.color
            )));
        }
        if !(0.0..=64.0).contains(&self.intensity) {
            return Err(SceneError::Invalid(format!(
                "{at}: `intensity` must be in 0..=64, got {}",
                self.intensity
            )));
        }
        Ok(())
    }
}

fn white() -> [f32; 3] {
    [1.0, 1.0, 1.0]
}
fn one() -> f32 {
    1.0
}

/// A pinhole camera. `fov_deg` is the full vertical angle.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Camera {
    #[serde(deserialize_with = "array3")]
    pub eye: [f32; 3],
    #[serde(deserialize_with = "array3")]
    pub target: [f32; 3],
    #[serde(default = "up", deserialize_with = "array3")]
    pub up: [f32; 3],
    #[serde(default = "fov")]
    pub fov_deg: f32,
    #[serde(default = "width")]
    pub width: u32,
    #[serde(default = "height")]
    pub height: u32,
}

fn up() -> [f32; 3] {
    [0.0, 1.0, 0.0]
}
fn fov() -> f32 {
    40.0
}
fn width() -> u32 {
    1280
}
fn height() -> u32 {
    720
}

/// Largest image side the integer rasterizer supports (see `types::SUBPIXEL_BITS`).
pub const MAX_IMAGE_SIDE: u32 = 2048;

impl Camera {
    pub fn validate(&self) -> Result<(), SceneError> {
        let eye = Vec3::from(self.eye);
        let target = Vec3::from(self.target);
        let up = Vec3::from(self.up);
        if !(eye.is_finite() && target.is_finite() && up.is_finite()) {
            return Err(SceneError::Invalid(
                "camera: eye, target and up must be finite".into(),
            ));
        }
        // In f64 and exact, so that a scene a micrometre across can still be looked at.
        let (eye, target, up) = (eye.as_dvec3(), target.as_dvec3(), up.as_dvec3());
        if target == eye {
            return Err(SceneError::Invalid(format!(
                "camera: `eye` and `target` are the same point {:?}",
                self.eye
            )));
        }
        if up.cross(target - eye).length() <= 1e-6 * up.length() * (target - eye).length() {
            return Err(SceneError::Invalid(
                "camera: `up` is zero or parallel to the view direction".into(),
            ));
        }
        if !(self.fov_deg.is_finite() && (0.1..=179.0).contains(&self.fov_deg)) {
            return Err(SceneError::Invalid(format!(
                "camera: `fov_deg` must be in 0.1..=179 degrees, got {}",
                self.fov_deg
            )));
        }
        for (field, v) in [("width", self.width), ("height", self.height)] {
            if v == 0 || v > MAX_IMAGE_SIDE {
                return Err(SceneError::Invalid(format!(
                    "camera: `{field}` must be in 1..={MAX_IMAGE_SIDE}, got {v}"
                )));
            }
        }
        Ok(())
    }
}

/// The cubic region that is voxelized. `resolution` is a power of two in `16..=512`.
#[derive(Clone, Debug, PartialEq)]
pub struct Volume {
    pub center: Vec3,
    /// Edge length in world units.
    pub size: f32,
    pub resolution: u32,
}

pub const MIN_RESOLUTION: u32 = 16;
pub const MAX_RESOLUTION: u32 = 512;

/// Checks that a voxel resolution is a power of two in the supported range.
pub fn validate_resolution(resolution: u32) -> Result<(), SceneError> {
    if !resolution.is_power_of_two() || !(MIN_RESOLUTION..=MAX_RESOLUTION).contains(&resolution) {
        return Err(SceneError::Invalid(format!(
            "voxel resolution must be a power of two in {MIN_RESOLUTION}..={MAX_RESOLUTION}, got {resolution}"
        )));
    }
    Ok(())
}

impl Volume {
    /// The cube around the scene's bounds with `margin` (a fraction of the size) on each side.
    /// Any scale works (a micrometre or a light year across) as long as the volume's size is
    /// a finite `f32`.
    pub fn fit(bounds: (Vec3, Vec3), resolution: u32, margin: f32) -> Result<Volume, SceneError> {
        let (lo, hi) = bounds;
        let extent = (hi - lo).max_element().max(f32::MIN_POSITIVE);
        let volume = Volume {
            center: (lo + hi) * 0.5,
            size: extent * (1.0 + 2.0 * margin),
            resolution,
        };
        if !(volume.size.is_finite() && (volume.center.abs() + volume.size).is_finite()) {
            return Err(SceneError::Invalid(format!(
                "the scene's bounds {:?}..{:?} are too large to voxelize (the volume's size \
                 overflows f32): scale the objects down",
                bounds.0, bounds.1
            )));
        }
        Ok(volume)
    }

    pub fn voxel_size(&self) -> f32 {
        self.size / self.resolution as f32
    }

    /// The corner with the smallest coordinates.
    pub fn min_corner(&self) -> Vec3 {
        self.center - Vec3::splat(self.size * 0.5)
    }

    /// World position to grid position (voxel units, `0..resolution` inside the volume).
    pub fn to_grid(&self, p: Vec3) -> glam::DVec3 {
        let scale = self.resolution as f64 / self.size as f64;
        (p.as_dvec3() - self.min_corner().as_dvec3()) * scale
    }

    /// Checks the region alone; the resolution comes from the settings and is checked there.
    pub fn validate_extent(&self) -> Result<(), SceneError> {
        if !self.center.is_finite() {
            return Err(SceneError::Invalid(format!(
                "volume: `center` must be finite, got {:?}",
                self.center
            )));
        }
        if !(self.size.is_finite()
            && self.size > 0.0
            && (self.center.abs() + self.size).is_finite())
        {
            return Err(SceneError::Invalid(format!(
                "volume: `size` must be positive and finite, got {}",
                self.size
            )));
        }
        Ok(())
    }

    pub fn validate(&self) -> Result<(), SceneError> {
        validate_resolution(self.resolution)?;
        self.validate_extent()
    }
}

/// Everything that is rendered.
#[derive(Clone, Debug)]
pub struct Scene {
    pub name: String,
    pub meshes: Vec<Mesh>,
    pub materials: Vec<Material>,
    pub lights: Vec<PointLight>,
    pub camera: Camera,
    /// `None`: fitted to the scene bounds when prepared.
    pub volume: Option<Volume>,
    /// Meshes an animation moves (indices into `meshes`); `prepare` puts their voxel
    /// triangles after everyone else's, so that what stays still is voxelized once.
    pub moving_meshes: Vec<usize>,
}

impl Scene {
    pub fn triangle_count(&self) -> usize {
        self.meshes.iter().map(Mesh::triangle_count).sum()
    }

    /// Bounds of all vertices, or `None` for a scene without triangles.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        let mut it = self.meshes.iter().flat_map(|m| m.positions.iter().copied());
        let first = it.next()?;
        Some(it.fold((first, first), |(lo, hi), p| (lo.min(p), hi.max(p))))
    }

    /// Checks the whole scene: camera, materials, lights, finite geometry, valid indices.
    pub fn validate(&self) -> Result<(), SceneError> {
        self.camera.validate()?;
        if self.triangle_count() == 0 {
            return Err(SceneError::Invalid(format!(
                "scene `{}` has no triangles",
                self.name
            )));
        }
        for (i, m) in self.materials.iter().enumerate() {
            m.validate(&format!("material #{i}"))?;
        }
        for (i, l) in self.lights.iter().enumerate() {
            l.validate(&format!("lights[{i}]"))?;
        }
        for mesh in &self.meshes {
            if mesh.material >= self.materials.len() {
                return Err(SceneError::Invalid(format!(
                    "mesh `{}` uses material #{} of {}",
                    mesh.name,
                    mesh.material,
                    self.materials.len()
                )));
            }
            if let Some(i) = mesh.positions.iter().position(|p| !p.is_finite()) {
                return Err(SceneError::Invalid(format!(
                    "mesh `{}`: vertex {i} is not finite: {:?}",
                    mesh.name, mesh.positions[i]
                )));
            }
            if let Some(i) = mesh.normals.iter().position(|n| !n.is_finite()) {
                return Err(SceneError::Invalid(format!(
                    "mesh `{}`: normal {i} is not finite: {:?}",
                    mesh.name, mesh.normals[i]
                )));
            }
            if mesh.normals.len() != mesh.positions.len() || mesh.indices.len() % 3 != 0 {
                return Err(SceneError::Invalid(format!(
                    "mesh `{}`: {} normals for {} positions, {} indices",
                    mesh.name,
                    mesh.normals.len(),
                    mesh.positions.len(),
                    mesh.indices.len()
                )));
            }
            if let Some(&i) = mesh
                .indices
                .iter()
                .find(|&&i| i as usize >= mesh.positions.len())
            {
                return Err(SceneError::Invalid(format!(
                    "mesh `{}`: index {i} out of range ({} vertices)",
                    mesh.name,
                    mesh.positions.len()
                )));
            }
        }
        if let Some(v) = &self.volume {
            v.validate_extent()?;
        }
        Ok(())
    }
}

/// Per-vertex normals for a mesh without them: each vertex gets the area-weighted sum of the
/// face normals around it, normalized (zero-area faces contribute nothing).
pub fn vertex_normals(positions: &[Vec3], indices: &[u32]) -> Vec<Vec3> {
    let mut sums = vec![Vec3::ZERO; positions.len()];
    for t in indices.chunks_exact(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| positions[i as usize]);
        let n = (b - a).cross(c - a);
        for &i in t {
            sums[i as usize] += n;
        }
    }
    sums.into_iter().map(|n| n.normalize_or(Vec3::Y)).collect()
}
