//! Helpers shared by the integration tests.
#![allow(dead_code)]

use conetrace::reference::{render, Frame};
use conetrace::shared::{builtin_scene, prepare, Prepared, Settings};

/// A built-in scene prepared at a small size, with `settings`.
pub fn small(name: &str, width: u32, height: u32, settings: &Settings) -> Prepared {
    let mut scene = builtin_scene(name).unwrap();
    scene.camera.width = width;
    scene.camera.height = height;
    prepare(&scene, settings).unwrap()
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
