//! Real meshes from the shared test assets (`CONETRACE_ASSETS`, default `../shared/assets`).

mod common;

use std::path::PathBuf;

use common::scratch_dir;
use conetrace::load_scene;
use conetrace::reference::render;
use conetrace::shared::{prepare, Settings};

fn assets() -> PathBuf {
    let dir = std::env::var("CONETRACE_ASSETS")
        .map(PathBuf::from)
        .unwrap_or_else(|_| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/assets"));
    assert!(
        dir.is_dir(),
        "test assets not found at {} (set CONETRACE_ASSETS)",
        dir.display()
    );
    dir.canonicalize().unwrap()
}

/// A scene file with one object line, written to a scratch folder.
fn scene_file(test: &str, object: &str) -> String {
    let dir = scratch_dir(test);
    let text = format!(
        "[camera]\neye = [0.0, 1.0, 3.9]\ntarget = [0.0, 1.0, 0.0]\nwidth = 64\nheight = 48\n\
         [[lights]]\nposition = [0.0, 1.7, 0.2]\n[[objects]]\n{object}\n"
    );
    let path = dir.join("scene.toml");
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_string()
}

#[test]
fn mcguire_cornell_box_loads_with_its_materials() {
    let obj = assets().join("cornellbox_mcguire/CornellBox-Original.obj");
    let path = scene_file("mcguire", &format!("obj = {:?}", obj.to_str().unwrap()));
    let scene = load_scene(&path).unwrap().scene;
    assert_eq!(scene.triangle_count(), 36);
    // The light's `Ke 1 1 1` becomes emission; the walls keep their `Kd`.
    assert!(scene.materials.iter().any(|m| m.emissivity == 1.0));
    assert!(scene
        .materials
        .iter()
        .any(|m| m.diffuse_color == [0.63, 0.065, 0.05]));
    let frame = render(
        &prepare(
            &scene,
            &Settings {
                resolution: 32,
                ..Settings::default()
            },
        )
        .unwrap(),
    );
    assert!(frame.grid.occupied(0) > 500);
}

#[test]
fn missing_mtl_is_named_unless_the_material_is_given() {
    let obj = assets().join("friduric/sphere.obj");
    let path = scene_file(
        "sphere-missing-mtl",
        &format!("obj = {:?}", obj.to_str().unwrap()),
    );
    let err = load_scene(&path).unwrap_err().to_string();
    assert!(err.contains("sphere.mtl"), "{err}");
    let path = scene_file(
        "sphere-override",
        &format!(
            "obj = {:?}\nmaterial = {{ diffuse_color = [1.0, 0.0, 0.0] }}",
            obj.to_str().unwrap()
        ),
    );
    let scene = load_scene(&path).unwrap().scene;
    assert_eq!(scene.triangle_count(), 224);
}

#[test]
fn meshes_without_normals_get_computed_ones() {
    for name in [
        "friduric/quad.obj",
        "friduric/bunny.obj",
        "friduric/susanne.obj",
        "stanford_dragon_decimated/dragon.obj",
    ] {
        let obj = assets().join(name);
        let path = scene_file(
            "no-normals",
            &format!("obj = {:?}\nmaterial = {{}}", obj.to_str().unwrap()),
        );
        let scene = load_scene(&path).unwrap().scene;
        scene.validate().unwrap();
        let prep = prepare(
            &scene,
            &Settings {
                resolution: 32,
                ..Settings::default()
            },
        )
        .unwrap();
        assert!(!prep.voxel_triangles.is_empty(), "{name}");
    }
}
