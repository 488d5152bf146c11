//! conetrace: voxel cone tracing global illumination with a bit-exact integer CPU reference.
//!
//! The library behind the command line (each command is a few lines over these modules) and
//! the integration tests, over the workspace crates.

use std::path::Path;

use anyhow::{Context, Result};

// Reading input and writing output.
pub mod overrides;
pub mod output;
pub mod terminal;
// The commands' work, in the order the README introduces them.
pub mod voxel_view;
pub mod verify;
pub mod truth_run;
pub mod truth_file;
pub mod truth_part;
pub mod metrics;
pub mod report;
pub mod sweep;
pub mod plot;
pub mod export;
pub mod animate;
pub mod view;
mod view_camera;
pub mod bench;

pub use conetrace_gpu as gpu;
pub use conetrace_reference as reference;
pub use conetrace_shared as shared;

use conetrace_shared::scene_file::load_scene_file;
pub use conetrace_shared::scene_file::LoadedScene;
use conetrace_shared::{builtin_scene, SceneError, BUILTIN_SCENES};

/// A built-in scene by name, or a TOML scene file by path (anything ending in `.toml` or
/// containing a path separator), with the file's `[settings]` and warnings if it has them.
pub fn load_scene(name_or_path: &str) -> Result<LoadedScene, SceneError> {
    if let Some(scene) = builtin_scene(name_or_path) {
        return Ok(LoadedScene {
            scene,
            settings: None,
            animation: None,
            warnings: vec![],
        });
    }
    if name_or_path.ends_with(".toml")
        || name_or_path.contains(std::path::MAIN_SEPARATOR)
        || name_or_path.contains('/')
    {
        return load_scene_file(Path::new(name_or_path));
    }
    let names: Vec<&str> = BUILTIN_SCENES.iter().map(|(n, _)| *n).collect();
    Err(SceneError::UnknownScene(
        name_or_path.into(),
        names.join(", "),
    ))
}

/// Writes row-major packed RGBA8 pixels (red in the low byte) as a PNG, atomically.
pub fn write_png(path: &Path, width: u32, height: u32, pixels: &[u32]) -> Result<()> {
    let bytes: Vec<u8> = pixels.iter().flat_map(|p| p.to_le_bytes()).collect();
    let img = image::RgbaImage::from_raw(width, height, bytes)
        .context("image buffer has the wrong size")?;
    output::write_image(path, &img.into(), image::ImageFormat::Png)
}
