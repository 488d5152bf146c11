//! Scene files in TOML: camera, lights, settings and objects (OBJ files or built-in shapes,
//! each with a transform and an optional material override). The format is in the README.

use std::path::Path;

use glam::{EulerRot, Mat4, Quat, Vec3};
use serde::Deserialize;

use crate::error::SceneError;
use crate::input::{limits, read_text};
use crate::obj::load_obj;
use crate::scene::{array3, Camera, Material, Mesh, PointLight, Scene, Volume};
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
    #[serde(deserialize_with = "array3")]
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
    #[serde(default, deserialize_with = "array3")]
    translate: [f32; 3],
    /// Rotation in degrees about X, then Y, then Z.
    #[serde(default, deserialize_with = "array3")]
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
    /// Checked to hold three numbers when the object is loaded.
    PerAxis(Vec<f32>),
}

fn unit_scale() -> Scale {
    Scale::Uniform(1.0)
}

/// A scene file's scene, its settings if it has a `[settings]` table, and what was accepted
/// with a change the user should hear about.
#[derive(Debug)]
pub struct LoadedScene {
    pub scene: Scene,
    pub settings: Option<Settings>,
    pub warnings: Vec<String>,
}

/// Loads and validates a TOML scene file; every error names the file and the line or field.
pub fn load_scene_file(path: &Path) -> Result<LoadedScene, SceneError> {
    let text = read_text(path, limits::TOML, "a scene file")?;
    let file: SceneFile = toml::from_str(&text).map_err(|e| SceneError::Parse {
        path: path.into(),
        message: e.to_string(),
    })?;
    let dir = path.parent().unwrap_or(Path::new(""));
    let in_file = |e: SceneError| e.in_file(path);
    if let Some(settings) = &file.settings {
        settings.validate().map_err(in_file)?;
    }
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
    let mut warnings = Vec::new();
    for (i, object) in file.objects.iter().enumerate() {
        let at = |message: String| SceneError::Parse {
            path: path.into(),
            message: format!("objects[{i}]: {message}"),
        };
        let scale = match &object.scale {
            Scale::Uniform(s) => Vec3::splat(*s),
            Scale::PerAxis(s) => match <[f32; 3]>::try_from(s.as_slice()) {
                Ok(s) => Vec3::from(s),
                Err(_) => {
                    return Err(at(format!(
                        "`scale` takes one number or 3, got {}: {s:?}",
                        s.len()
                    )))
                }
            },
        };
        if !scale.is_finite() || scale.abs().min_element() == 0.0 {
            return Err(at(format!(
                "`scale` must be finite and non-zero, got {scale:?}"
            )));
        }
        for (field, v) in [
            ("translate", object.translate),
            ("rotate_deg", object.rotate_deg),
        ] {
            if !v.iter().all(|c| c.is_finite()) {
                return Err(at(format!("`{field}` must be finite, got {v:?}")));
            }
        }
        if let Some(m) = &object.material {
            m.validate(&format!("objects[{i}].material"))
                .map_err(in_file)?;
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
                warnings.extend(c.warnings);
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
            let positions: Vec<Vec3> = mesh
                .positions
                .iter()
                .map(|&p| transform.transform_point3(p))
                .collect();
            if let Some(k) = positions.iter().position(|p| !p.is_finite()) {
                return Err(at(format!(
                    "the transform takes vertex {k} of `{}` from {:?} to {:?}: `scale` or \
                     `translate` is too large for f32",
                    mesh.name, mesh.positions[k], positions[k]
                )));
            }
            scene.meshes.push(Mesh {
                positions,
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
    scene.validate().map_err(in_file)?;
    Ok(LoadedScene {
        scene,
        settings: file.settings,
        warnings,
    })
}

/// Loads a TOML file of `Settings` fields; missing fields keep their defaults.
pub fn load_settings_file(path: &Path) -> Result<Settings, SceneError> {
    let text = read_text(path, limits::TOML, "a settings file")?;
    let settings: Settings = toml::from_str(&text).map_err(|e| SceneError::Parse {
        path: path.into(),
        message: e.to_string(),
    })?;
    settings.validate().map_err(|e| e.in_file(path))?;
    Ok(settings)
}
