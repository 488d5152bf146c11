//! Helpers shared by the integration tests.
#![allow(dead_code)]

use conetrace::reference::{render, Frame};
use conetrace::shared::{
    builtin_scene, prepare, DirectShadows, FaceBlend, LightFalloff, Prepared, Settings, Toggle,
};

/// A built-in scene prepared at a small size, with `settings`.
pub fn small(name: &str, width: u32, height: u32, settings: &Settings) -> Prepared {
    let mut scene = builtin_scene(name).unwrap();
    scene.camera.width = width;
    scene.camera.height = height;
    prepare(&scene, settings).unwrap()
}

/// Every setting that switches a different path through the kernels, away from `base` (given
/// an ambient term, so that ambient occlusion runs): each lighting term off, and each
/// non-default mode; named for the test's messages.
pub fn setting_variants(base: &Settings) -> Vec<(String, Settings)> {
    let base = &Settings {
        ambient: base.ambient.max(0.02),
        ..base.clone()
    };
    let mut out: Vec<(String, Settings)> = Toggle::ALL
        .iter()
        .map(|t| {
            let mut s = base.clone();
            *t.field(&mut s) = false;
            (format!("without {}", t.name()), s)
        })
        .collect();
    out.push((
        "anisotropic = false".into(),
        Settings {
            anisotropic: false,
            ..base.clone()
        },
    ));
    out.push((
        "one_sided_voxels = false".into(),
        Settings {
            one_sided_voxels: false,
            ..base.clone()
        },
    ));
    out.push((
        "specular_extra_bounce = false".into(),
        Settings {
            specular_extra_bounce: false,
            ..base.clone()
        },
    ));
    out.push((
        "caustics = false".into(),
        Settings {
            caustics: false,
            ..base.clone()
        },
    ));
    out.push((
        "contact_occlusion = false".into(),
        Settings {
            contact_occlusion: false,
            ..base.clone()
        },
    ));
    out.push((
        "direct_shadows = cones".into(),
        Settings {
            direct_shadows: DirectShadows::Cones,
            ..base.clone()
        },
    ));
    out.push((
        "face_blend = occluding".into(),
        Settings {
            face_blend: FaceBlend::Occluding,
            ..base.clone()
        },
    ));
    out.push((
        "light_falloff = report".into(),
        Settings {
            light_falloff: LightFalloff::Report,
            ..base.clone()
        },
    ));
    out.push((
        "diffuse_level_cap = 1".into(),
        Settings {
            diffuse_level_cap: 1.0,
            ..base.clone()
        },
    ));
    out.push((
        "diffuse_cone_count = 7".into(),
        Settings {
            diffuse_cone_count: 7,
            ..base.clone()
        },
    ));
    out.push((
        "diffuse_cone_count = 1, bounces = 2".into(),
        Settings {
            diffuse_cone_count: 1,
            bounces: 2,
            ..base.clone()
        },
    ));
    for bounces in [2, 3] {
        out.push((
            format!("bounces = {bounces}"),
            Settings {
                bounces,
                ..base.clone()
            },
        ));
    }
    for samples_per_pixel in [4, 16] {
        out.push((
            format!("samples_per_pixel = {samples_per_pixel}"),
            Settings {
                samples_per_pixel,
                ..base.clone()
            },
        ));
    }
    out
}

/// Renders in a fresh rayon pool of `threads` workers.
pub fn render_with_threads(prep: &Prepared, threads: usize) -> Frame {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| render(prep))
}

/// A fresh, empty folder for one test's files.
pub fn scratch_dir(test: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("conetrace-test-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs the `conetrace` binary in `dir`.
pub fn conetrace_in<S: AsRef<std::ffi::OsStr>>(
    dir: &std::path::Path,
    args: &[S],
) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_conetrace"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

/// Runs the `conetrace` binary in `dir`, which must succeed; returns its standard output.
pub fn conetrace_ok<S: AsRef<std::ffi::OsStr> + std::fmt::Debug>(
    dir: &std::path::Path,
    args: &[S],
) -> String {
    let out = conetrace_in(dir, args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}
