//! Bad input gets a clear error naming the file, line or field; never a panic.

mod common;

use std::path::Path;
use std::process::Command;

use common::{conetrace_in, conetrace_ok, scratch_dir};
use conetrace::load_scene;
use conetrace::shared::fixed::channel16;
use conetrace::shared::{builtin_scene, prepare, Settings};

const CAMERA: &str =
    "[camera]\neye = [0.0, 0.0, 3.0]\ntarget = [0.0, 0.0, 0.0]\nwidth = 32\nheight = 24\n";
const TRIANGLE: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";

/// Writes `files` into a scratch folder and loads and prepares `scene.toml` from it.
fn load(test: &str, files: &[(&str, &str)]) -> Result<conetrace::shared::Prepared, String> {
    let dir = scratch_dir(test);
    for (name, text) in files {
        std::fs::write(dir.join(name), text).unwrap();
    }
    let path = dir.join("scene.toml");
    let loaded = load_scene(path.to_str().unwrap()).map_err(|e| e.to_string())?;
    prepare(&loaded.scene, &loaded.settings.unwrap_or_default()).map_err(|e| e.to_string())
}

fn scene_with_obj(extra: &str) -> String {
    format!("{CAMERA}{extra}[[objects]]\nobj = \"mesh.obj\"\n")
}

fn expect_error(result: Result<conetrace::shared::Prepared, String>, needles: &[&str]) {
    let message = result.expect_err("expected an error");
    for needle in needles {
        assert!(
            message.contains(needle),
            "error `{message}` does not mention `{needle}`"
        );
    }
}

#[test]
fn a_good_scene_file_loads() {
    let prep = load(
        "good",
        &[("scene.toml", &scene_with_obj("")), ("mesh.obj", TRIANGLE)],
    )
    .unwrap();
    assert_eq!(prep.stats.input_triangles, 1);
}

#[test]
fn missing_obj_names_the_file() {
    expect_error(
        load("missing-obj", &[("scene.toml", &scene_with_obj(""))]),
        &["mesh.obj", "No such file"],
    );
}

#[test]
fn malformed_obj_names_file_and_line() {
    let obj = "v 0 0 0\nv 1 0 0\nv 0 one 0\nf 1 2 3\n";
    expect_error(
        load(
            "bad-obj",
            &[("scene.toml", &scene_with_obj("")), ("mesh.obj", obj)],
        ),
        &["mesh.obj", "line 3", "`one` is not a number"],
    );
}

#[test]
fn obj_face_out_of_range_is_an_error() {
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n";
    expect_error(
        load(
            "bad-face",
            &[("scene.toml", &scene_with_obj("")), ("mesh.obj", obj)],
        ),
        &["mesh.obj"],
    );
}

#[test]
fn malformed_and_missing_mtl_are_named() {
    let obj = format!("mtllib mesh.mtl\nusemtl a\n{TRIANGLE}");
    expect_error(
        load(
            "bad-mtl",
            &[
                ("scene.toml", &scene_with_obj("")),
                ("mesh.obj", &obj),
                ("mesh.mtl", "newmtl a\nKd 1 0.5\n"),
            ],
        ),
        &["mesh.mtl", "line 2"],
    );
    expect_error(
        load(
            "missing-mtl",
            &[("scene.toml", &scene_with_obj("")), ("mesh.obj", &obj)],
        ),
        &["mesh.mtl"],
    );
}

#[test]
fn malformed_toml_names_the_line() {
    expect_error(
        load("bad-toml", &[("scene.toml", "[camera]\neye = [0, 0\n")]),
        &["scene.toml", "line 2"],
    );
    expect_error(
        load(
            "unknown-field",
            &[("scene.toml", &format!("{CAMERA}colour = 3\n"))],
        ),
        &["scene.toml", "colour"],
    );
}

#[test]
fn non_finite_vertices_are_rejected() {
    let obj = "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    expect_error(
        load(
            "nan",
            &[("scene.toml", &scene_with_obj("")), ("mesh.obj", obj)],
        ),
        &["mesh.obj", "line 1", "not finite"],
    );
    let obj = "v inf 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    expect_error(
        load(
            "inf",
            &[("scene.toml", &scene_with_obj("")), ("mesh.obj", obj)],
        ),
        &["mesh.obj", "line 1", "not finite"],
    );
}

#[test]
fn degenerate_triangles_are_skipped_and_counted() {
    let obj = format!("{TRIANGLE}v 2 2 2\nv 3 3 3\nv 4 4 4\nf 4 5 6\nf 1 1 2\n");
    let prep = load(
        "degenerate",
        &[("scene.toml", &scene_with_obj("")), ("mesh.obj", &obj)],
    )
    .unwrap();
    assert_eq!(prep.stats.input_triangles, 3);
    assert_eq!(prep.stats.degenerate_triangles, 2);
    assert_eq!(prep.voxel_triangles.len(), 1);
}

#[test]
fn empty_scene_is_an_error() {
    expect_error(load("empty", &[("scene.toml", CAMERA)]), &["no triangles"]);
    let only_degenerate = "v 0 0 0\nv 1 1 1\nv 2 2 2\nf 1 2 3\n";
    let result = load(
        "all-degenerate",
        &[
            ("scene.toml", &scene_with_obj("")),
            ("mesh.obj", only_degenerate),
        ],
    );
    expect_error(result, &["no triangles"]);
}

#[test]
fn bad_resolutions_are_rejected() {
    let scene = builtin_scene("cornell").unwrap();
    for resolution in [0, 8, 48, 1024] {
        let err = prepare(
            &scene,
            &Settings {
                resolution,
                ..Settings::default()
            },
        )
        .unwrap_err()
        .to_string();
        assert!(
            err.contains("power of two") && err.contains(&resolution.to_string()),
            "{err}"
        );
    }
    let mut big = scene.clone();
    big.camera.width = 100_000;
    assert!(prepare(&big, &Settings::default())
        .unwrap_err()
        .to_string()
        .contains("width"));
}

#[test]
fn bad_cameras_are_rejected() {
    let mut scene = builtin_scene("cornell").unwrap();
    scene.camera.target = scene.camera.eye;
    assert!(prepare(&scene, &Settings::default())
        .unwrap_err()
        .to_string()
        .contains("same point"));
    let mut scene = builtin_scene("cornell").unwrap();
    scene.camera.fov_deg = 0.0;
    assert!(prepare(&scene, &Settings::default())
        .unwrap_err()
        .to_string()
        .contains("fov_deg"));
    let mut scene = builtin_scene("cornell").unwrap();
    scene.camera.up = [0.0, 0.0, -1.0];
    assert!(prepare(&scene, &Settings::default())
        .unwrap_err()
        .to_string()
        .contains("up"));
}

#[test]
fn out_of_range_settings_name_the_field() {
    let result = load(
        "bad-settings",
        &[
            ("scene.toml", &scene_with_obj("[settings]\ngamma = -1.0\n")),
            ("mesh.obj", TRIANGLE),
        ],
    );
    expect_error(result, &["gamma"]);
    let result = load(
        "bad-samples",
        &[
            (
                "scene.toml",
                &scene_with_obj("[settings]\nsamples_per_pixel = 3\n"),
            ),
            ("mesh.obj", TRIANGLE),
        ],
    );
    expect_error(result, &["samples_per_pixel", "1, 4 or 16", "3"]);
    let result = load(
        "bad-bounces",
        &[
            ("scene.toml", &scene_with_obj("[settings]\nbounces = 5\n")),
            ("mesh.obj", TRIANGLE),
        ],
    );
    expect_error(result, &["bounces", "1..=4", "5"]);
}

#[test]
fn unknown_scene_lists_the_builtin_ones() {
    let err = load_scene("nosuchscene").unwrap_err().to_string();
    assert!(
        err.contains("nosuchscene") && err.contains("cornell"),
        "{err}"
    );
}

/// The binary reports errors on stderr with a non-zero exit code, and does not panic.
#[test]
fn cli_reports_errors_without_panicking() {
    let bin = Path::new(env!("CARGO_BIN_EXE_conetrace"));
    for args in [
        vec!["render", "--voxels", "48", "--quiet"],
        vec!["render", "--width", "0", "--quiet"],
        vec!["render", "--scene", "nosuch.toml", "--quiet"],
        vec!["render", "--threads", "0", "--quiet"],
        vec!["voxels", "--levels", "42", "--voxels", "16", "--quiet"],
        vec!["bench", "--runs", "0", "--backend", "cpu"],
        vec!["bench", "--size", "640by360", "--backend", "cpu"],
        vec!["truth", "--spp", "0", "--quiet"],
        vec!["render", "--samples-per-pixel", "3", "--quiet"],
        vec!["truth", "--samples-per-pixel", "4", "--quiet"],
        vec!["render", "--bounces", "5", "--quiet"],
        vec!["render", "--bounces", "0", "--quiet"],
        vec!["truth", "--bounces", "-1", "--quiet"],
        vec!["compare", "--truth", "missing.exr", "--quiet"],
    ] {
        let out = Command::new(bin)
            .args(&args)
            .current_dir(scratch_dir("cli"))
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} succeeded");
        assert!(stderr.starts_with("error: "), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    }
}

/// With no Vulkan driver at all, `--backend gpu` says how to install one and `auto` falls back
/// to the CPU, saying so.
#[test]
fn no_adapter_is_explained() {
    let bin = Path::new(env!("CARGO_BIN_EXE_conetrace"));
    let dir = scratch_dir("no-adapter");
    let no_driver = dir.join("none.json");
    let run = |backend: &str| {
        Command::new(bin)
            .args([
                "render",
                "--width",
                "16",
                "--height",
                "16",
                "--voxels",
                "16",
                "--backend",
                backend,
            ])
            .arg("--out")
            .arg(dir.join("out.png"))
            .env("VK_ICD_FILENAMES", &no_driver)
            .env("VK_DRIVER_FILES", &no_driver)
            .output()
            .unwrap()
    };
    let out = run("gpu");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        stderr.contains("no GPU adapter") && stderr.contains("mesa-vulkan-drivers"),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
    let out = run("auto");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("backend: CPU"), "{stderr}");
    // `verify` needs both backends: no adapter is an error, not a CPU-only "success".
    let out = Command::new(bin)
        .args([
            "verify", "--width", "16", "--height", "16", "--voxels", "16",
        ])
        .arg("--out-dir")
        .arg(&dir)
        .env("VK_ICD_FILENAMES", &no_driver)
        .env("VK_DRIVER_FILES", &no_driver)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(stderr.contains("no GPU adapter"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}

/// A scene of one cube at `scale`, seen from `distance` cube edges away, voxelized at 16³.
fn scaled_cube(
    test: &str,
    scale: &str,
    eye_z: &str,
) -> Result<conetrace::shared::Prepared, String> {
    let text = format!(
        "[camera]\neye = [0.0, 0.0, {eye_z}]\ntarget = [0.0, 0.0, 0.0]\nwidth = 16\nheight = 16\n\
         [[objects]]\nshape = \"cube\"\nscale = {scale}\n[settings]\nresolution = 16\n"
    );
    load(test, &[("scene.toml", &text)])
}

/// A micrometre or 1e20 units across, the same cube voxelizes to the same voxels; a scene
/// whose bounds overflow `f32` is an error saying so, not a blamed `[volume]`.
#[test]
fn extreme_scales_voxelize_like_unit_scale() {
    let occupied = |prep: conetrace::shared::Prepared| {
        conetrace::reference::voxelize::coverage_pass(&prep)
            .count
            .iter()
            .filter(|&&c| c > 0)
            .count()
    };
    let unit = occupied(scaled_cube("unit", "1.0", "3.0").unwrap());
    assert!(unit > 0);
    for (scale, eye) in [("1e-6", "3e-6"), ("1e20", "3e20"), ("1e30", "3e30")] {
        let prep = scaled_cube(&format!("scale-{scale}"), scale, eye).unwrap();
        assert_eq!(prep.stats.degenerate_triangles, 0, "scale {scale}");
        assert_eq!(occupied(prep), unit, "scale {scale}");
    }
    let text = format!(
        "{CAMERA}[[objects]]\nshape = \"cube\"\ntranslate = [3e38, 0, 0]\n\
         [[objects]]\nshape = \"cube\"\ntranslate = [-3e38, 0, 0]\n"
    );
    expect_error(load("huge", &[("scene.toml", &text)]), &["too large"]);
}

/// The README's own `[volume]` example table works, and a bad one names its field.
#[test]
fn a_volume_table_is_used() {
    let text = format!(
        "{CAMERA}[volume]\ncenter = [0.0, 0.0, 0.0]\nsize = 4.0\n[[objects]]\nshape = \"cube\"\n"
    );
    let prep = load("volume", &[("scene.toml", &text)]).unwrap();
    assert_eq!(prep.volume.size, 4.0);
    assert_eq!(prep.volume.resolution, 64);
    let bad = text.replace("size = 4.0", "size = -4.0");
    expect_error(
        load("volume-bad", &[("scene.toml", &bad)]),
        &["scene.toml", "`size`"],
    );
}

/// `voxels --npy` writes level 0 as a `(N, N, N, 4)` u16 array in the grid's own order.
#[test]
fn voxels_npy_is_the_level_zero_grid() {
    let dir = scratch_dir("npy");
    let stdout = conetrace_ok(
        &dir,
        &[
            "voxels", "--voxels", "16", "--levels", "0", "--npy", "g.npy", "--quiet",
        ],
    );
    assert!(
        stdout.contains("min corner") && stdout.contains("size"),
        "{stdout}"
    );
    let bytes = std::fs::read(dir.join("g.npy")).unwrap();
    let npy = npyz::NpyFile::new(&bytes[..]).unwrap();
    assert_eq!(npy.shape(), &[16, 16, 16, 4]);
    let data: Vec<u16> = npy.into_vec().unwrap();
    let mut scene = builtin_scene("cornell").unwrap();
    scene.camera.width = 640;
    scene.camera.height = 360;
    let prep = prepare(
        &scene,
        &Settings {
            resolution: 16,
            ..Settings::default()
        },
    )
    .unwrap();
    let grid = conetrace::reference::build_grid(&prep, &mut Default::default());
    let expected: Vec<u16> = grid.levels[0]
        .iter()
        .flat_map(|&v| [0, 1, 2, 3].map(|c| channel16(v, c) as u16))
        .collect();
    assert_eq!(data, expected);
}

/// Unsorted, out-of-range or NaN keys, unknown targets and fields a target does not have:
/// errors naming the file, the key's line and the field.
#[test]
fn bad_keyframes_name_file_line_and_field() {
    let animated = |tracks: &str| {
        format!(
            "{}[[objects]]\nname = \"tri\"\nobj = \"mesh.obj\"\n\n[[lights]]\nposition = [0.0, 1.0, 1.0]\n\n\
             [animation]\nduration = 2.0\n\n[[animation.tracks]]\n{tracks}",
            CAMERA
        )
    };
    // The first track's `target` is on line 17 of the file, its keys from line 18.
    let cases: [(&str, &str, &[&str]); 8] = [
        (
            "unsorted",
            "target = \"tri\"\nkeys = [\n  { t = 1.0, translate = [0.0, 0.0, 0.0] },\n  { t = 0.5, translate = [1.0, 0.0, 0.0] },\n]\n",
            &["line 20", "animation.tracks[0].keys[1].t", "increasing time"],
        ),
        (
            "nan",
            "target = \"lights[0]\"\nkeys = [{ t = 0.0, intensity = nan }]\n",
            &["line 18", "keys[0]", "`intensity` must be finite"],
        ),
        (
            "unknown-target",
            "target = \"teapot\"\nkeys = [{ t = 0.0, translate = [0.0, 0.0, 0.0] }]\n",
            &["line 17", "animation.tracks[0].target", "unknown target `teapot`", "tri"],
        ),
        (
            "light-out-of-range",
            "target = \"lights[3]\"\nkeys = [{ t = 0.0, intensity = 1.0 }]\n",
            &["line 17", "`lights[3]`: the file has 1 lights"],
        ),
        (
            "wrong-field",
            "target = \"camera\"\nkeys = [{ t = 0.0, translate = [0.0, 0.0, 0.0] }]\n",
            &["line 18", "`translate` does not apply", "eye, target, fov_deg"],
        ),
        (
            "after-the-end",
            "target = \"tri\"\nkeys = [{ t = 3.0, translate = [0.0, 0.0, 0.0] }]\n",
            &["line 18", "`t` must be in 0..=2"],
        ),
        (
            "unknown-field",
            "target = \"tri\"\nkeys = [{ t = 0.0, translat = [0.0, 0.0, 0.0] }]\n",
            &["scene.toml", "line 18", "translat"],
        ),
        (
            "zero-scale",
            "target = \"tri\"\nkeys = [{ t = 0.0, scale = 0.0 }]\n",
            &["scene.toml", "line 18", "keys[0]", "`scale` must be non-zero"],
        ),
    ];
    for (name, tracks, needles) in cases {
        let scene = animated(tracks);
        let dir = scratch_dir(&format!("keys-{name}"));
        std::fs::write(dir.join("mesh.obj"), TRIANGLE).unwrap();
        std::fs::write(dir.join("scene.toml"), &scene).unwrap();
        let scene = dir.join("scene.toml");
        // Through `animate`, as a user meets it: before any frame is rendered.
        let frames = dir.join("frames");
        let out = conetrace_in(
            &dir,
            &[
                "animate",
                "--scene",
                scene.to_str().unwrap(),
                "--out-dir",
                frames.to_str().unwrap(),
            ],
        );
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{name}: accepted");
        assert!(!stderr.contains("panicked"), "{name}: {stderr}");
        assert!(stderr.contains("scene.toml"), "{name}: {stderr}");
        for needle in needles {
            assert!(
                stderr.contains(needle),
                "{name}: `{stderr}` does not mention `{needle}`"
            );
        }
        assert!(!dir.join("frames").exists(), "{name}: wrote frames");
    }
}

/// A room built from an outward-facing cube around the camera renders, with a warning that
/// names the mesh and says why its voxels stay dark; the built-in rooms give none.
#[test]
fn an_outward_room_around_the_camera_is_warned_about() {
    let dir = scratch_dir("outward-room");
    std::fs::write(
        dir.join("room.toml"),
        "[camera]\neye = [0.0, 0.0, 0.9]\ntarget = [0.0, 0.0, 0.0]\n\
         [[lights]]\nposition = [0.0, 0.8, 0.0]\n\
         [[objects]]\nshape = \"cube\"\nscale = 2.0\n",
    )
    .unwrap();
    let small = [
        "--width", "32", "--height", "18", "--voxels", "16", "--out", "x.png",
    ];
    let out = conetrace_in(
        &dir,
        &[&["render", "--scene", "room.toml"][..], &small].concat(),
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("mesh `cube` surrounds the camera with its normals facing out"),
        "{stderr}"
    );
    let out = conetrace_in(
        &dir,
        &[&["render", "--scene", "cornell"][..], &small].concat(),
    );
    assert!(!String::from_utf8_lossy(&out.stderr).contains("warning"));
}

/// A setting that the others make do nothing is warned about, naming both; the same setting
/// where it acts gives no warning.
#[test]
fn the_occluding_blend_without_anisotropic_voxels_is_warned_about() {
    let dir = scratch_dir("occluding-isotropic");
    let small = [
        "--width", "32", "--height", "18", "--voxels", "16", "--out", "x.png",
    ];
    for (settings, warned) in [
        ("face_blend = \"occluding\"\nanisotropic = false\n", true),
        ("face_blend = \"occluding\"\n", false),
    ] {
        std::fs::write(dir.join("s.toml"), settings).unwrap();
        let args = ["render", "--scene", "cornell", "--settings", "s.toml"];
        let out = conetrace_in(&dir, &[&args[..], &small].concat());
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{stderr}");
        let says = stderr
            .contains("`face_blend = \"occluding\"` has no effect with `anisotropic = false`");
        assert_eq!(says, warned, "{settings}: {stderr}");
    }
}

/// A reader that closes the pipe early (`conetrace render | head -1`) costs the text, never
/// the run: the binary neither panics nor stops before writing its image.
#[test]
fn a_closed_pipe_loses_text_not_the_image() {
    let dir = scratch_dir("closed-pipe");
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let out = Command::new(env!("CARGO_BIN_EXE_conetrace"))
        .args([
            "render", "--width", "48", "--height", "27", "--voxels", "16",
        ])
        .args(["--out", "out.png", "--backend", "cpu"])
        .current_dir(&dir)
        .stdout(writer.try_clone().unwrap())
        .stderr(writer)
        .status()
        .unwrap();
    assert!(out.success(), "{out}");
    let image = image::open(dir.join("out.png")).unwrap();
    assert_eq!((image.width(), image.height()), (48, 27));
}
