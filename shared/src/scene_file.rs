//! Scene files in TOML: camera, lights, settings and objects (OBJ files or built-in shapes,
//! each with a transform and an optional material override). The format is in the README.

use std::path::Path;

use glam::{Mat4, Vec3};
use serde::Deserialize;

use crate::animation::{AnimatedObject, Animation, AnimationFile};
use crate::error::SceneError;
use crate::input::{limits, read_text};
use crate::obj::load_obj;
use crate::placement::{Placement, Scale};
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
    animation: Option<AnimationFile>,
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
    /// What animation tracks call the object (they may also say `objects[i]`).
    name: Option<String>,
    /// An OBJ file, relative to the scene file.
    obj: Option<String>,
    /// Or a built-in shape: `sphere` (radius 1), `cube` (edge 1), `quad` (`[-1,1]²` in XZ, facing +Y).
    shape: Option<String>,
    /// The `sphere`'s tessellation: rings of latitude (about `4 × rings²` triangles).
    rings: Option<u32>,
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

/// A scene file's scene, its settings if it has a `[settings]` table, and what was accepted
/// with a change the user should hear about.
#[derive(Debug)]
pub struct LoadedScene {
    /// The scene as at no time: objects where their own fields put them.
    pub scene: Scene,
    pub settings: Option<Settings>,
    /// The file's `[animation]`, with what it needs to move the objects.
    pub animation: Option<Animation>,
    pub warnings: Vec<String>,
}

/// A scene file sphere's rings of latitude by default (about 2300 triangles).
const SPHERE_RINGS: u32 = 24;
/// The most rings a sphere may have: about 4 million triangles.
const MAX_SPHERE_RINGS: u32 = 1024;

fn unit_scale() -> Scale {
    Scale::Uniform(1.0)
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
    let parse_error = |message: String| SceneError::Parse {
        path: path.into(),
        message,
    };
    if let Some(settings) = &file.settings {
        settings.validate().map_err(in_file)?;
    }
    // The animation first: its targets say which objects keep their object-space geometry.
    let names: Vec<Option<String>> = file.objects.iter().map(|o| o.name.clone()).collect();
    let (mut animation, moved) = match file.animation {
        Some(a) => {
            let (animation, moved) = a
                .check(&text, &names, file.lights.len())
                .map_err(parse_error)?;
            (Some(animation), moved)
        }
        None => (None, vec![]),
    };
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
        moving_meshes: vec![],
    };
    let mut warnings = Vec::new();
    for (i, object) in file.objects.iter().enumerate() {
        let at = |message: String| parse_error(format!("objects[{i}]: {message}"));
        let placement = Placement {
            translate: Vec3::from(object.translate),
            rotate_deg: Vec3::from(object.rotate_deg),
            scale: object.scale.to_vec3().map_err(at)?,
        };
        placement.check().map_err(at)?;
        if let Some(m) = &object.material {
            m.validate(&format!("objects[{i}].material"))
                .map_err(in_file)?;
        }
        if object.rings.is_some() && object.shape.as_deref() != Some("sphere") {
            return Err(at("`rings` is only for shape = \"sphere\"".into()));
        }
        let (meshes, materials) = match (&object.obj, &object.shape) {
            (Some(obj), None) => {
                let c = load_obj(&dir.join(obj), object.material.is_none())?;
                warnings.extend(c.warnings);
                (c.meshes, c.materials)
            }
            (None, Some(shape)) => {
                let rings = object.rings.unwrap_or(SPHERE_RINGS);
                if !(3..=MAX_SPHERE_RINGS).contains(&rings) {
                    return Err(at(format!(
                        "rings = {rings}: give 3..={MAX_SPHERE_RINGS} (default {SPHERE_RINGS})"
                    )));
                }
                let mesh = match shape.as_str() {
                    "sphere" => sphere(shape, Vec3::ZERO, 1.0, rings, 0),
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
        let first_mesh = scene.meshes.len();
        let mut local = Vec::new();
        for mesh in meshes {
            let mesh = Mesh {
                material: base
                    + if object.material.is_some() {
                        0
                    } else {
                        mesh.material
                    },
                ..mesh
            };
            scene.meshes.push(placement.place(&mesh).map_err(at)?);
            if moved.contains(&i) {
                local.push(mesh);
            }
        }
        if let Some(animation) = animation.as_mut().filter(|_| moved.contains(&i)) {
            animation.objects.push(AnimatedObject {
                object: i,
                meshes: first_mesh..scene.meshes.len(),
                local,
                placement,
            });
        }
    }
    scene.validate().map_err(in_file)?;
    Ok(LoadedScene {
        scene,
        settings: file.settings,
        animation,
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
