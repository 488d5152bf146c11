//! Scene files in TOML: camera, lights, settings and objects (OBJ files or built-in shapes,
//! each with a transform and an optional material override). The format is in the README.

use std::path::Path;

use glam::{EulerRot, Mat4, Quat, Vec3};
use serde::Deserialize;

use crate::error::SceneError;
use crate::obj::load_obj;
use crate::scene::{Camera, Material, Mesh, PointLight, Scene, Volume};
use crate::settings::Settings;
use crate::shapes::{cuboid, quad, sphere};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    name: Option<String>,
    camera: Camera,
    volume: Option<VolumeFile>,
    #[serde(default)]
    settings: Option<Settings>,
    #[serde(default)]
    lights: Vec<PointLight>,
    #[serde(default)]
    objects: Vec<ObjectFile>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct VolumeFile {
    center: [f32; 3],
    size: f32,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectFile {
    /// An OBJ file, relative to the scene file.
    obj: Option<String>,
    /// Or a built-in shape: `sphere` (radius 1), `cube` (edge 1), `quad` (`[-1,1]²` in XZ, facing +Y).
    shape: Option<String>,
    #[serde(default)]
    translate: [f32; 3],
    /// Rotation in degrees about X, then Y, then Z.
    #[serde(default)]
    rotate_deg: [f32; 3],
    #[serde(default = "unit_scale")]
    scale: Scale,
    /// Replaces every material of the object (then its MTL files are not read).
    material: Option<Material>,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum Scale {
    Uniform(f32),
    PerAxis([f32; 3]),
}

fn unit_scale() -> Scale {
    Scale::Uniform(1.0)
}

/// A scene file's scene, and its settings if it has a `[settings]` table.
pub struct LoadedScene {
    pub scene: Scene,
    pub settings: Option<Settings>,
}

/// Loads and validates a TOML scene file.
pub fn load_scene_file(path: &Path) -> Result<LoadedScene, SceneError> {
    let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io {
        path: path.into(),
        source,
    })?;
    let file: SceneFile = toml::from_str(&text).map_err(|e| SceneError::Parse {
        path: path.into(),
        message: e.to_string(),
    })?;
    let dir = path.parent().unwrap_or(Path::new(""));
    let mut scene = Scene {
        name: file.name.unwrap_or_else(|| {
            path.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default()
        }),
        meshes: vec![],
        materials: vec![],
        lights: file.lights,
        camera: file.camera,
        volume: file.volume.map(|v| Volume {
            center: Vec3::from(v.center),
            size: v.size,
            resolution: 0,
        }),
    };
    for (i, object) in file.objects.iter().enumerate() {
        let at = |message: String| SceneError::Parse {
            path: path.into(),
            message: format!("objects[{i}]: {message}"),
        };
        let scale = match object.scale {
            Scale::Uniform(s) => Vec3::splat(s),
            Scale::PerAxis(s) => Vec3::from(s),
        };
        if !scale.is_finite()
            || scale.min_element().abs() < 1e-12
            || scale.abs().min_element() == 0.0
        {
            return Err(at(format!(
                "`scale` must be finite and non-zero, got {scale:?}"
            )));
        }
        let r = object.rotate_deg.map(f32::to_radians);
        let transform = Mat4::from_scale_rotation_translation(
            scale,
            Quat::from_euler(EulerRot::XYZ, r[0], r[1], r[2]),
            Vec3::from(object.translate),
        );
        let (meshes, materials) = match (&object.obj, &object.shape) {
            (Some(obj), None) => {
                let c = load_obj(&dir.join(obj), object.material.is_none())?;
                (c.meshes, c.materials)
            }
            (None, Some(shape)) => {
                let mesh = match shape.as_str() {
                    "sphere" => sphere(shape, Vec3::ZERO, 1.0, 24, 0),
                    "cube" => cuboid(shape, Vec3::ONE, Mat4::IDENTITY, 0),
                    "quad" => quad(
                        shape,
                        [
                            Vec3::new(-1.0, 0.0, 1.0),
                            Vec3::new(1.0, 0.0, 1.0),
                            Vec3::new(1.0, 0.0, -1.0),
                            Vec3::new(-1.0, 0.0, -1.0),
                        ],
                        0,
                    ),
                    _ => return Err(at(format!("unknown shape `{shape}` (sphere, cube, quad)"))),
                };
                (vec![mesh], vec![Material::default()])
            }
            _ => return Err(at("give exactly one of `obj` and `shape`".into())),
        };
        let base = scene.materials.len();
        match &object.material {
            Some(m) => scene.materials.push(m.clone()),
            None => scene.materials.extend(materials),
        }
        let normal_matrix = transform.inverse().transpose();
        for mesh in meshes {
            scene.meshes.push(Mesh {
                positions: mesh
                    .positions
                    .iter()
                    .map(|&p| transform.transform_point3(p))
                    .collect(),
                normals: mesh
                    .normals
                    .iter()
                    .map(|&n| normal_matrix.transform_vector3(n).normalize_or(Vec3::Y))
                    .collect(),
                material: base
                    + if object.material.is_some() {
                        0
                    } else {
                        mesh.material
                    },
                ..mesh
            });
        }
    }
    Ok(LoadedScene {
        scene,
        settings: file.settings,
    })
}

/// Loads a TOML file of `Settings` fields; missing fields keep their defaults.
pub fn load_settings_file(path: &Path) -> Result<Settings, SceneError> {
    let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io {
        path: path.into(),
        source,
    })?;
    let settings: Settings = toml::from_str(&text).map_err(|e| SceneError::Parse {
        path: path.into(),
        message: e.to_string(),
    })?;
    settings.validate()?;
    Ok(settings)
}
