//! The CPU's fast path against its plain twin (`render_twin`, the WGSL transcribed line by
//! line), byte for byte: every built-in scene at several resolutions in both voxelization
//! modes, and with each lighting term off. (The GPU is held to the twin in
//! `tests/differential.rs`.)

mod common;

use common::{setting_variants, small};
use conetrace::reference::{render, render_twin};
use conetrace::shared::{Settings, VoxelizeMode, BUILTIN_SCENES};
use conetrace::verify::compare_frames;

fn assert_twin(name: &str, settings: &Settings) {
    let prep = small(name, 64, 36, settings);
    let report = compare_frames(&render_twin(&prep), &render(&prep));
    assert!(
        report.is_match(),
        "{name} at {}³ {:?}:\n{report}",
        settings.resolution,
        settings.voxelize
    );
}

#[test]
fn the_fast_path_is_the_twin_for_every_scene() {
    for (scene, _) in BUILTIN_SCENES {
        for resolution in [16, 32, 64] {
            for voxelize in [VoxelizeMode::Surface, VoxelizeMode::Conservative] {
                let settings = Settings {
                    resolution,
                    voxelize,
                    ..Settings::default()
                };
                assert_twin(scene, &settings);
            }
        }
    }
}

#[test]
fn the_fast_path_is_the_twin_with_each_term_off_and_each_mode() {
    let base = Settings {
        resolution: 32,
        ..Settings::default()
    };
    for (_, settings) in setting_variants(&base) {
        assert_twin("glass", &settings);
    }
}
