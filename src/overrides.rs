//! What the command line changes in a scene and its settings, in one place: the image size,
//! the voxel resolution and mode, the bounces, the samples per pixel, a settings file, and
//! lighting terms switched off.

use std::path::{Path, PathBuf};

use anyhow::{bail, Result};

use conetrace_shared::animation::Animation;
use conetrace_shared::facing::facing_out_warnings;
use conetrace_shared::scene_file::load_settings_file;
use conetrace_shared::settings::MAX_BOUNCES;
use conetrace_shared::{Scene, Settings, Toggle, VoxelizeMode};

use crate::load_scene;

/// The overrides of one command; `None` and empty leave the scene's own values.
#[derive(Clone, Debug, Default)]
pub struct Overrides {
    pub width: Option<u32>,
    pub height: Option<u32>,
    pub voxels: Option<u32>,
    pub voxelize: Option<VoxelizeMode>,
    pub samples_per_pixel: Option<u32>,
    /// VCT's bounces of indirect light.
    pub bounces: Option<u32>,
    /// A TOML file of `Settings` fields, replacing the scene file's `[settings]`.
    pub settings_file: Option<PathBuf>,
    pub disable: Vec<Toggle>,
    /// For an animated scene file: the time (seconds) of the still frame.
    pub time: Option<f32>,
}

/// A scene (built-in name or file) with its settings and the overrides applied, and the
/// scene file's warnings. `default_size` replaces the scene's image size unless
/// `--width`/`--height` say otherwise. Every caller prepares the result next, which checks
/// both before any expensive work.
pub fn frame_scene(
    name: &str,
    overrides: &Overrides,
    default_size: Option<(u32, u32)>,
) -> Result<(Scene, Settings, Vec<String>)> {
    let (scene, settings, animation, warnings) =
        scene_with_overrides(name, overrides, default_size)?;
    // An animated file's still frame is its frame at `time` (0 s unless the command asks).
    if let Some(t) = overrides.time {
        if animation.is_none() {
            bail!("--time {t}: scene `{name}` has no [animation] table");
        }
        if !(t.is_finite() && t >= 0.0) {
            bail!("--time must be a number of seconds >= 0, got {t}");
        }
    }
    let scene = match animation {
        Some(a) => a
            .scene_at(&scene, overrides.time.unwrap_or(0.0))
            .map_err(|e| e.in_file(Path::new(name)))?,
        None => scene,
    };
    Ok((scene, settings, warnings))
}

/// A scene file with its animation (if it has one) and the overrides applied; an animated
/// scene comes in the volume all its frames share.
pub fn animated_scene(
    name: &str,
    overrides: &Overrides,
) -> Result<(Scene, Settings, Option<Animation>, Vec<String>)> {
    scene_with_overrides(name, overrides, None)
}

/// The settings a command runs with: those of `file` (`--settings`) if given, which replace
/// the scene file's `[settings]` whole, else the scene's, else the defaults.
pub fn settings_with(file: Option<&Path>, scene_settings: Option<Settings>) -> Result<Settings> {
    Ok(match file {
        Some(path) => load_settings_file(path)?,
        None => scene_settings.unwrap_or_default(),
    })
}

fn scene_with_overrides(
    name: &str,
    overrides: &Overrides,
    default_size: Option<(u32, u32)>,
) -> Result<(Scene, Settings, Option<Animation>, Vec<String>)> {
    let loaded = load_scene(name)?;
    let mut scene = loaded.scene;
    let mut settings = settings_with(overrides.settings_file.as_deref(), loaded.settings)?;
    if let Some((w, h)) = default_size {
        scene.camera.width = w;
        scene.camera.height = h;
    }
    if let Some(w) = overrides.width {
        scene.camera.width = w;
    }
    if let Some(h) = overrides.height {
        scene.camera.height = h;
    }
    if let Some(n) = overrides.voxels {
        settings.resolution = n;
    }
    if let Some(mode) = overrides.voxelize {
        settings.voxelize = mode;
    }
    if let Some(n) = overrides.samples_per_pixel {
        settings.samples_per_pixel = n;
    }
    if let Some(n) = overrides.bounces {
        if !(1..=MAX_BOUNCES).contains(&n) {
            bail!("--bounces {n}: VCT traces 1..={MAX_BOUNCES} bounces (the path tracer, `conetrace truth`, any number; for VCT's direct light alone, --disable indirect-diffuse)");
        }
        settings.bounces = n;
    }
    for toggle in &overrides.disable {
        *toggle.field(&mut settings) = false;
    }
    // Every frame of an animation is voxelized in the one volume the animation spans, so
    // that what stays still voxelizes the same in each (and `--time T` is `animate`'s frame).
    if let Some(a) = &loaded.animation {
        let volume = a
            .volume(&scene, settings.resolution, settings.volume_margin)
            .map_err(|e| e.in_file(Path::new(name)))?;
        scene.volume = Some(volume);
    }
    let mut warnings = loaded.warnings;
    warnings.extend(facing_out_warnings(&scene));
    warnings.extend(settings.without_effect());
    Ok((scene, settings, loaded.animation, warnings))
}

/// The worker threads of a command: `threads`, or one per core.
pub fn pool(threads: Option<u64>) -> Result<rayon::ThreadPool> {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        b = b.num_threads(n as usize);
    }
    Ok(b.build()?)
}
