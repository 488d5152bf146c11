//! A corpus of several hundred hostile inputs, each run through the `conetrace` binary as a
//! user would: generated OBJ, MTL, TOML scene, settings and EXR files, and bad command lines of
//! every command. Every case must fail with exit status 1 (2 for a usage error), an `error:` line that names the file
//! and line or the field (or the flag), no panic, within a few seconds, and leave every
//! pre-existing output file exactly as it was. (Long because it is a table: the cases are
//! data, one line each.)

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// One hostile input: files to write, the command line, and what the error must mention.
struct Case {
    name: String,
    files: Vec<(String, Vec<u8>)>,
    args: Vec<String>,
    needles: Vec<String>,
}

const CAMERA: &str =
    "[camera]\neye = [0.0, 0.0, 3.0]\ntarget = [0.0, 0.0, 0.0]\nwidth = 32\nheight = 24\n";
const TRIANGLE: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
const PRECIOUS: &[u8] = b"precious: must survive a failed run";
/// Output files and folders that exist before every case and must be unchanged after it.
const KEEP_FILES: [&str; 4] = ["keep.png", "keep.exr", "keep.json", "keep.npy"];
const KEEP_DIR: &str = "keepdir";

/// The output options of each command, pointing at the pre-existing outputs.
fn with_outputs(command: &str, scene: &str) -> Vec<String> {
    let mut args = vec![command.to_string(), "--scene".into(), scene.into()];
    let extra: &[&str] = match command {
        "render" => &["--out", "keep.png", "--quiet"],
        "voxels" => &["--out-dir", KEEP_DIR, "--npy", "keep.npy", "--quiet"],
        "truth" => &["--out", "keep.exr", "--spp", "1", "--quiet"],
        "compare" | "sweep" => &["--out-dir", KEEP_DIR, "--spp", "1", "--quiet"],
        "verify" => &["--out-dir", KEEP_DIR, "--quiet"],
        "export" => &["--out", KEEP_DIR],
        "bench" => &["--json", "keep.json", "--backend", "cpu", "--runs", "1"],
        _ => unreachable!(),
    };
    args.extend(extra.iter().map(|s| s.to_string()));
    args
}

const SCENE_COMMANDS: [&str; 8] = [
    "render", "voxels", "truth", "compare", "sweep", "export", "verify", "bench",
];

fn strings(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

/// Cases of a bad OBJ file (`body` holds the bad line at line `line`).
fn obj_cases(out: &mut Vec<Case>) {
    let bad_lines = [
        "v 0 x 0",
        "v nan 0 0",
        "v inf 0 0",
        "v 1e39 0 0",
        "v 0 0",
        "v 1 2 3 4 5",
        "v",
        "vn 0 0",
        "vn a b c",
        "vn 0 0 nan",
        "vt x",
        "vt 1 2 3 4",
        "f 1 2",
        "f 1 2 9",
        "f 0 1 2",
        "f -9 1 2",
        "f 1/5 2/1 3/1",
        "f 1//7 2//1 3//1",
        "f a b c",
        "f 1/1/1/1 2 3",
        "f 1 2/1 3",
        "f 1.5 2 3",
        "f",
        "[camera]",
        "eye = [0, 1, 2]",
        "hello world",
        "{\"json\": 1}",
        "<html>",
        "Kd 1 1 1",
        "newmtl a",
    ];
    for (k, bad) in bad_lines.iter().enumerate() {
        for (p, prefix) in ["", TRIANGLE, "# a comment\nv 5 5 5\n\n"]
            .iter()
            .enumerate()
        {
            let line = prefix.lines().count() + 1;
            let body = format!("{prefix}{bad}\nv 0 0 1\nv 1 0 1\nv 0 1 1\nf 1 2 3\n");
            out.push(Case {
                name: format!("obj line {bad:?} after {p}"),
                files: vec![
                    (
                        "scene.toml".into(),
                        format!("{CAMERA}[[objects]]\nobj = \"mesh.obj\"\n").into(),
                    ),
                    ("mesh.obj".into(), body.into()),
                ],
                args: with_outputs(SCENE_COMMANDS[(k + p) % 8], "scene.toml"),
                needles: vec!["mesh.obj".into(), format!("line {line}")],
            });
        }
    }
    let whole: [(&str, &[u8], &str); 7] = [
        ("empty obj", b"", "no faces"),
        ("vertices only", b"v 0 0 0\nv 1 0 0\nv 0 1 0\n", "no faces"),
        ("a toml file as obj", CAMERA.as_bytes(), "line 1"),
        (
            "binary garbage",
            b"\x00\x01\x02\xff\xfe\n\x89PNG\r\n",
            "line 1",
        ),
        ("comments only", b"# nothing\n# here\n", "no faces"),
        (
            "latin-1 in a face",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 \xe9\n",
            "line 4",
        ),
        ("bom then garbage", b"\xef\xbb\xbfgarbage here\n", "line 1"),
    ];
    for (k, (name, body, needle)) in whole.iter().enumerate() {
        out.push(Case {
            name: name.to_string(),
            files: vec![
                (
                    "scene.toml".into(),
                    format!("{CAMERA}[[objects]]\nobj = \"mesh.obj\"\n").into(),
                ),
                ("mesh.obj".into(), body.to_vec()),
            ],
            args: with_outputs(SCENE_COMMANDS[k % 8], "scene.toml"),
            needles: strings(&["mesh.obj", needle]),
        });
    }
    for (k, (name, obj, needle)) in [
        ("obj is /dev/zero", "/dev/zero", "not a regular file"),
        ("obj is a folder", ".", "directory"),
        ("obj missing", "missing.obj", "No such file"),
    ]
    .iter()
    .enumerate()
    {
        out.push(Case {
            name: name.to_string(),
            files: vec![(
                "scene.toml".into(),
                format!("{CAMERA}[[objects]]\nobj = \"{obj}\"\n").into(),
            )],
            args: with_outputs(SCENE_COMMANDS[k % 8], "scene.toml"),
            needles: strings(&[needle]),
        });
    }
}

fn mtl_cases(out: &mut Vec<Case>) {
    let bad = [
        "Kd -1 0 0",
        "Kd 1e38 0 0",
        "Kd nan 0 0",
        "Kd 1 1",
        "Kd x y z",
        "Ks 2 0 0",
        "Ks 0 0 -1",
        "Ke -10 0 0",
        "Ke inf 0 0",
        "Ke nan 1 1",
        "Ns nan",
        "Ns -1",
        "Ni -3",
        "Ni nan",
        "d -5",
        "d 2",
        "Tr 1.5",
        "Kd 1 1 1 1",
        "Ns",
        "d x",
    ];
    let obj = format!("mtllib mesh.mtl\nusemtl a\n{TRIANGLE}");
    for (k, line) in bad.iter().enumerate() {
        for (p, prefix) in ["newmtl a\n", "newmtl a\nKd 0.5 0.5 0.5\nNs 10\n"]
            .iter()
            .enumerate()
        {
            let at = prefix.lines().count() + 1;
            out.push(Case {
                name: format!("mtl {line:?} after {p}"),
                files: vec![
                    (
                        "scene.toml".into(),
                        format!("{CAMERA}[[objects]]\nobj = \"mesh.obj\"\n").into(),
                    ),
                    ("mesh.obj".into(), obj.clone().into()),
                    ("mesh.mtl".into(), format!("{prefix}{line}\n").into()),
                ],
                args: with_outputs(SCENE_COMMANDS[(k + p) % 8], "scene.toml"),
                needles: vec![
                    "mesh.mtl".into(),
                    format!("line {at}"),
                    "material `a`".into(),
                ],
            });
        }
    }
    for (k, (name, mtl, needles)) in [
        (
            "usemtl undefined",
            Some("newmtl b\nKd 1 0 0\n"),
            vec!["mesh.obj", "line 2", "usemtl a"],
        ),
        ("mtl missing", None, vec!["mesh.mtl", "No such file"]),
        ("mtl empty", Some(""), vec!["mesh.obj", "usemtl a"]),
        ("mtl is toml", Some(CAMERA), vec!["mesh.obj", "usemtl a"]),
    ]
    .into_iter()
    .enumerate()
    {
        let mut files = vec![
            (
                "scene.toml".to_string(),
                format!("{CAMERA}[[objects]]\nobj = \"mesh.obj\"\n").into_bytes(),
            ),
            ("mesh.obj".to_string(), obj.clone().into_bytes()),
        ];
        if let Some(m) = mtl {
            files.push(("mesh.mtl".into(), m.into()));
        }
        out.push(Case {
            name: name.into(),
            files,
            args: with_outputs(SCENE_COMMANDS[k % 8], "scene.toml"),
            needles: strings(&needles),
        });
    }
}

/// A scene file with one field replaced: `(table, field, bad value, needle)`.
fn toml_cases(out: &mut Vec<Case>) {
    let mut edits: Vec<(String, String)> = Vec::new();
    let camera_fields = [
        (
            "eye",
            vec![
                "[0, 1]",
                "[0, 1, 3.9, 7]",
                "[nan, 0, 3]",
                "\"front\"",
                "[0, 0, inf]",
            ],
        ),
        (
            "target",
            vec!["[0, 1]", "[0, 0, 0, 0]", "[nan, 0, 0]", "[0, 0, 3]"],
        ),
        (
            "up",
            vec!["[0, 0, 1]", "[0, 0, 0]", "[0, 1]", "[nan, 1, 0]"],
        ),
        (
            "fov_deg",
            vec!["0", "0.05", "-10", "180", "nan", "inf", "\"wide\""],
        ),
        ("width", vec!["0", "5000", "-1", "\"x\"", "1.5"]),
        ("height", vec!["0", "4096", "-3", "[1]"]),
    ];
    for (field, values) in camera_fields {
        for v in values {
            let camera = CAMERA
                .lines()
                .filter(|l| !l.starts_with(field))
                .collect::<Vec<_>>()
                .join("\n");
            edits.push((
                format!("{camera}\n{field} = {v}\n[[objects]]\nshape = \"cube\"\n"),
                field.to_string(),
            ));
        }
    }
    let object = |extra: &str| format!("{CAMERA}[[objects]]\nshape = \"cube\"\n{extra}\n");
    let object_fields = [
        (
            "scale",
            vec![
                "0",
                "nan",
                "[1, 2]",
                "[1, 2, 3, 4]",
                "[1, 0, 1]",
                "inf",
                "\"big\"",
            ],
        ),
        (
            "translate",
            vec!["[nan, 0, 0]", "[0, 0]", "[1, 2, 3, 4]", "[inf, 0, 0]"],
        ),
        (
            "rotate_deg",
            vec!["[nan, 0, 0]", "[0, 0]", "[0, 0, 0, 0]", "[0, -inf, 0]"],
        ),
        ("shape", vec!["\"blob\"", "3"]),
        ("colour", vec!["1"]),
        (
            "rings",
            vec!["2", "1025", "-1", "\"many\"", "8 # on a cube"],
        ),
    ];
    for (field, values) in object_fields {
        for v in values {
            let text = if field == "shape" {
                format!("{CAMERA}[[objects]]\nshape = {v}\n")
            } else if field == "rings" && !v.contains("cube") {
                format!("{CAMERA}[[objects]]\nshape = \"sphere\"\nrings = {v}\n")
            } else {
                object(&format!("{field} = {v}"))
            };
            edits.push((text, field.to_string()));
        }
    }
    let material_fields = [
        (
            "diffuse_color",
            vec![
                "[2, 0, 0]",
                "[nan, 0, 0]",
                "[0, 0]",
                "[0, 0, 0, 0]",
                "[-1, 0, 0]",
            ],
        ),
        ("diffuse_reflectivity", vec!["-1", "2", "nan"]),
        ("specular_color", vec!["[0, 0, 9]", "[inf, 0, 0]"]),
        ("specular_reflectivity", vec!["1.5", "nan"]),
        ("specular_diffusion", vec!["-0.5", "inf"]),
        ("emissivity", vec!["9", "-1", "nan"]),
        ("emissive_color", vec!["[1, 1, 2]", "[1, 1]"]),
        ("transparency", vec!["2", "-1"]),
        ("refractive_index", vec!["0.5", "5", "nan"]),
        ("glow", vec!["1"]),
    ];
    for (field, values) in material_fields {
        for v in values {
            edits.push((
                object(&format!("material = {{ {field} = {v} }}")),
                field.to_string(),
            ));
        }
    }
    let light_fields = [
        ("position", vec!["[nan, 0, 0]", "[0, 0]", "[0, 0, 0, 0]"]),
        ("color", vec!["[2, 0, 0]", "[nan, 1, 1]", "[1, 1, 1, 1]"]),
        ("intensity", vec!["-1", "100", "nan", "inf"]),
    ];
    for (field, values) in light_fields {
        for v in values {
            let light = if field == "position" {
                format!("[[lights]]\nposition = {v}\n")
            } else {
                format!("[[lights]]\nposition = [0, 1, 0]\n{field} = {v}\n")
            };
            edits.push((format!("{}{light}", object("")), field.to_string()));
        }
    }
    let volume_cases = [
        ("center = [0, 0, 0]\nsize = 0", "size"),
        ("center = [0, 0, 0]\nsize = -1", "size"),
        ("center = [0, 0, 0]\nsize = nan", "size"),
        ("center = [0, 0, 0]\nsize = inf", "size"),
        ("center = [nan, 0, 0]\nsize = 2", "center"),
        ("center = [0, 0]\nsize = 2", "center"),
        ("center = [0, 0, 0]", "size"),
        ("size = 2", "center"),
        (
            "center = [0, 0, 0]\nsize = 2\nresolution = 64",
            "resolution",
        ),
    ];
    for (v, field) in volume_cases {
        edits.push((format!("{}[volume]\n{v}\n", object("")), field.to_string()));
    }
    for (v, field) in settings_edits() {
        edits.push((format!("{}[settings]\n{v}\n", object("")), field));
    }
    for (text, field) in [
        ("[camera\neye = [0, 0, 3]\n", "line 1"),
        ("[camera]\neye = [0, 0\n", "line 2"),
        ("[[objects]]\nshape = \"cube\"\n", "camera"),
        (&*format!("{CAMERA}[[objects]]\n"), "obj"),
        (
            &*format!("{CAMERA}[[objects]]\nshape = \"cube\"\nobj = \"x.obj\"\n"),
            "obj",
        ),
        (&*format!("{CAMERA}name = 3\n"), "name"),
        (CAMERA, "no triangles"),
    ] {
        edits.push((text.to_string(), field.to_string()));
    }
    for (k, (text, field)) in edits.into_iter().enumerate() {
        out.push(Case {
            name: format!("scene file: {field} ({k})"),
            files: vec![("scene.toml".into(), text.into())],
            args: with_outputs(SCENE_COMMANDS[k % 8], "scene.toml"),
            needles: vec!["scene.toml".into(), field],
        });
    }
}

/// Bad `Settings` fields: `(toml line, field)`.
fn settings_edits() -> Vec<(String, String)> {
    let mut v = Vec::new();
    for field in [
        "volume_margin",
        "attenuation_k",
        "ambient",
        "indirect_diffuse_strength",
        "indirect_specular_strength",
        "diffuse_cone_half_angle_deg",
        "diffuse_cone_tilt_deg",
        "shadow_cone_half_angle_deg",
        "specular_cone_min_half_angle_deg",
        "specular_cone_max_half_angle_deg",
        "cone_start_offset",
        "cone_step",
        "cone_max_distance",
        "diffuse_level_cap",
        "gamma",
    ] {
        for bad in ["nan", "-1e9", "1e9"] {
            v.push((format!("{field} = {bad}"), field.to_string()));
        }
    }
    for (line, field) in [
        ("diffuse_level_cap = 0.1", "diffuse_level_cap"),
        ("diffuse_cone_count = 0", "diffuse_cone_count"),
        ("diffuse_cone_count = 10", "diffuse_cone_count"),
        ("diffuse_cone_count = -7", "diffuse_cone_count"),
        ("specular_extra_bounce = 1", "specular_extra_bounce"),
        ("specular_extra_bounce = \"yes\"", "specular_extra_bounce"),
        ("caustics = 1", "caustics"),
        ("contact_occlusion = \"on\"", "contact_occlusion"),
        ("caustics = \"photons\"", "caustics"),
        ("direct_shadows = \"maps\"", "maps"),
        ("direct_shadows = true", "direct_shadows"),
        ("resolution = 0", "resolution"),
        ("resolution = 7", "resolution"),
        ("resolution = 48", "resolution"),
        ("resolution = 1024", "resolution"),
        ("resolution = -64", "resolution"),
        ("voxelize = \"fast\"", "fast"),
        ("background = [nan, 0, 0]", "background"),
        ("background = [0, 0]", "background"),
        ("background = [0, 0, 2]", "background"),
        ("shadows = \"yes\"", "shadows"),
        ("colour = 1", "colour"),
    ] {
        v.push((line.to_string(), field.to_string()));
    }
    v
}

fn settings_file_cases(out: &mut Vec<Case>) {
    for (k, (line, field)) in settings_edits().into_iter().enumerate() {
        let command = ["render", "voxels", "truth", "compare", "sweep", "verify"][k % 6];
        let mut args = with_outputs(command, "cornell");
        args.extend(strings(&[
            "--settings",
            "s.toml",
            "--width",
            "16",
            "--height",
            "16",
        ]));
        out.push(Case {
            name: format!("settings file: {line}"),
            files: vec![("s.toml".into(), format!("{line}\n").into())],
            args,
            needles: vec!["s.toml".into(), field],
        });
    }
    // `bench --settings` too, before its first run (it takes sizes, not a width and height).
    for (line, field) in settings_edits().into_iter().step_by(7) {
        let mut args = with_outputs("bench", "cornell");
        args.extend(strings(&["--settings", "s.toml", "--size", "16x16"]));
        out.push(Case {
            name: format!("bench settings file: {line}"),
            files: vec![("s.toml".into(), format!("{line}\n").into())],
            args,
            needles: vec!["s.toml".into(), field],
        });
    }
}

/// A small valid EXR with `pixel` at (1, 2), the rest grey.
fn exr_with(width: u32, height: u32, pixel: [f32; 3]) -> Vec<u8> {
    let mut img = image::Rgb32FImage::from_pixel(width, height, image::Rgb([0.5, 0.5, 0.5]));
    img.put_pixel(1, 2, image::Rgb(pixel));
    let mut bytes = std::io::Cursor::new(Vec::new());
    image::DynamicImage::from(img)
        .write_to(&mut bytes, image::ImageFormat::OpenExr)
        .unwrap();
    bytes.into_inner()
}

fn exr_cases(out: &mut Vec<Case>) {
    let good = exr_with(16, 16, [0.5; 3]);
    let png = {
        let mut bytes = std::io::Cursor::new(Vec::new());
        image::DynamicImage::from(image::RgbImage::new(16, 16))
            .write_to(&mut bytes, image::ImageFormat::Png)
            .unwrap();
        bytes.into_inner()
    };
    let cases: Vec<(&str, &str, Vec<u8>, &str)> = vec![
        (
            "nan pixel",
            "t.exr",
            exr_with(16, 16, [f32::NAN, 0.0, 0.0]),
            "pixel (1, 2)",
        ),
        (
            "inf pixel",
            "t.exr",
            exr_with(16, 16, [0.0, f32::INFINITY, 0.0]),
            "pixel (1, 2)",
        ),
        (
            "negative pixel",
            "t.exr",
            exr_with(16, 16, [0.0, 0.0, -1.0]),
            "pixel (1, 2)",
        ),
        ("wrong size", "t.exr", exr_with(20, 16, [0.5; 3]), "20x16"),
        ("png as truth", "t.png", png.clone(), "not an OpenEXR"),
        ("png named exr", "t.exr", png, "not an OpenEXR"),
        (
            "truncated",
            "t.exr",
            good[..good.len() / 2].to_vec(),
            "t.exr",
        ),
        ("header only", "t.exr", good[..40].to_vec(), "t.exr"),
        ("empty", "t.exr", vec![], "not an OpenEXR"),
        (
            "random bytes",
            "t.exr",
            (0..999u32).map(|i| (i * 7919 % 251) as u8).collect(),
            "not an OpenEXR",
        ),
        ("text", "t.exr", b"hello".to_vec(), "not an OpenEXR"),
        (
            "magic then junk",
            "t.exr",
            [&good[..4], &[0xff; 64][..]].concat(),
            "t.exr",
        ),
    ];
    for (k, (name, file, bytes, needle)) in cases.into_iter().enumerate() {
        let command = if k % 2 == 0 { "compare" } else { "sweep" };
        let mut args = with_outputs(command, "cornell");
        args.extend(strings(&[
            "--truth",
            file,
            "--width",
            "16",
            "--height",
            "16",
            "--resolutions",
            "16",
        ]));
        out.push(Case {
            name: format!("truth exr: {name}"),
            files: vec![(file.into(), bytes)],
            args: fix_compare(args),
            needles: strings(&[file, needle]),
        });
    }
}

/// `compare` has no `--resolutions`; drop it and its value.
fn fix_compare(args: Vec<String>) -> Vec<String> {
    if args[0] != "compare" {
        return args;
    }
    let mut out = Vec::new();
    let mut skip = false;
    for a in args {
        if skip {
            skip = false;
            continue;
        }
        if a == "--resolutions" {
            skip = true;
            continue;
        }
        out.push(a);
    }
    out
}

/// Bad command lines of every command: `(args, needle)`.
fn cli_cases(out: &mut Vec<Case>) {
    let line = |l: &str| strings(&l.split_whitespace().collect::<Vec<_>>());
    let render = |extra: &[&str]| {
        let mut a = with_outputs("render", "cornell");
        a.extend(strings(extra));
        a
    };
    let mut cases: Vec<(Vec<String>, &str)> = vec![
        (render(&["--voxels", "48"]), "48"),
        (render(&["--voxels", "0"]), "resolution"),
        (render(&["--voxels", "1024"]), "1024"),
        (render(&["--voxels", "-64"]), "--voxels"),
        (render(&["--width", "0"]), "width"),
        (render(&["--width", "-1"]), "--width"),
        (render(&["--height", "99999"]), "height"),
        (render(&["--width", "abc"]), "--width"),
        (render(&["--threads", "0"]), "--threads"),
        (render(&["--threads", "100000"]), "--threads"),
        (render(&["--threads", "18446744073709551615"]), "--threads"),
        (render(&["--backend", "metal"]), "--backend"),
        (render(&["--disable", "everything"]), "--disable"),
        (render(&["--voxelize", "fast"]), "fast"),
        (render(&["--settings", "missing.toml"]), "missing.toml"),
        (render(&["--settings", "/dev/zero"]), "not a regular file"),
        (render(&["--scene", "nosuch"]), "nosuch"),
        (render(&["--scene", "nosuch.toml"]), "nosuch.toml"),
        (render(&["--scene", "/dev/zero"]), "not a regular file"),
        (render(&["--bogus"]), "--bogus"),
        (line("render --out keep.jpg"), "--out"),
        (line("render --out keep.exr"), "--out"),
        (line("render --out keep"), "--out"),
        (line("render --out keepdir"), "folder"),
        (line("render --out keep.png/x.png"), "not a folder"),
        (
            line("voxels --levels 42 --voxels 16 --out-dir keepdir"),
            "level 42",
        ),
        (line("voxels --npy keep.png --out-dir keepdir"), "--npy"),
        (line("voxels --out-dir keep.png"), "not a folder"),
        (line("verify --voxels 7 --out-dir keepdir"), "7"),
        (line("verify --out-dir keep.json"), "not a folder"),
        (line("truth --spp 0 --out keep.exr"), "--spp"),
        (line("truth --spp -5 --out keep.exr"), "--spp"),
        (line("truth --out keep.png"), "--out"),
        (line("truth --bounces -1 --out keep.exr"), "--bounces"),
        (line("truth --seed x --out keep.exr"), "--seed"),
        (line("truth --width 0 --out keep.exr"), "width"),
        (
            line("compare --truth missing.exr --out-dir keepdir"),
            "missing.exr",
        ),
        (
            line("compare --width 4 --height 4 --spp 1 --out-dir keepdir"),
            "11×11",
        ),
        (line("compare --out-dir keep.png"), "not a folder"),
        (line("compare --truth keepdir --out-dir keepdir"), KEEP_DIR),
        (
            line("sweep --resolutions 16,7 --spp 1 --out-dir keepdir"),
            "7",
        ),
        (
            strings(&["sweep", "--resolutions", "", "--out-dir", KEEP_DIR]),
            "--resolutions",
        ),
        (
            line("sweep --resolutions 16,x --out-dir keepdir"),
            "--resolutions",
        ),
        (line("sweep --out-dir keep.npy"), "not a folder"),
        (line("export --scene nosuch --out keepdir"), "nosuch"),
        (line("export --out keep.json"), "not a folder"),
        (line("export"), "--out"),
        (line("bench --runs 0 --json keep.json"), "--runs"),
        (line("bench --size 640by360 --json keep.json"), "640by360"),
        (
            line("bench --size 0x0 --json keep.json --backend cpu"),
            "0x0",
        ),
        (
            line("bench --size 9999x10 --json keep.json --backend cpu"),
            "9999x10",
        ),
        (line("bench --triangles 0 --json keep.json"), "--triangles"),
        (
            line("bench --triangles 20000000000 --json keep.json"),
            "--triangles",
        ),
        (line("bench --voxels 7 --json keep.json --backend cpu"), "7"),
        (line("bench --json keep.txt --backend cpu"), "--json"),
        (line("bench --threads 0 --json keep.json"), "--threads"),
        (
            line("bench --scene nosuch --json keep.json --backend cpu"),
            "nosuch",
        ),
        (line("scenes extra"), "extra"),
        (line("adapters --all"), "--all"),
        (line("nosuchcommand"), "nosuchcommand"),
    ];
    for (k, (args, needle)) in cases.drain(..).enumerate() {
        out.push(Case {
            name: format!("cli {k}: {}", args.join(" ")),
            files: vec![],
            args,
            needles: strings(&[needle]),
        });
    }
}

fn corpus() -> Vec<Case> {
    let mut cases = Vec::new();
    obj_cases(&mut cases);
    mtl_cases(&mut cases);
    toml_cases(&mut cases);
    settings_file_cases(&mut cases);
    exr_cases(&mut cases);
    cli_cases(&mut cases);
    cases
}

/// Runs one case in a fresh folder; returns what went wrong, if anything.
fn run_case(case: &Case, dir: &Path) -> Option<String> {
    for (name, bytes) in &case.files {
        std::fs::write(dir.join(name), bytes).unwrap();
    }
    for keep in KEEP_FILES {
        std::fs::write(dir.join(keep), PRECIOUS).unwrap();
    }
    std::fs::create_dir_all(dir.join(KEEP_DIR)).unwrap();
    for keep in ["index.html", "truth.exr", "level0.png", "scene.obj"] {
        std::fs::write(dir.join(KEEP_DIR).join(keep), PRECIOUS).unwrap();
    }
    let start = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_conetrace"))
        .args(&case.args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let limit = Duration::from_secs(20);
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            return Some(format!("still running after {limit:?}"));
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let output = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    let mut problems = Vec::new();
    if status.code() != Some(1) && status.code() != Some(2) {
        problems.push(format!("exit status {status}"));
    }
    if !stderr.lines().any(|l| l.starts_with("error: ")) {
        problems.push("no `error: ` line on stderr".into());
    }
    if stderr.contains("panicked") || stderr.contains("RUST_BACKTRACE") {
        problems.push("panicked".into());
    }
    for needle in &case.needles {
        if !stderr.contains(needle.as_str()) {
            problems.push(format!("the error does not mention `{needle}`"));
        }
    }
    let mut kept: Vec<PathBuf> = KEEP_FILES.iter().map(|k| dir.join(k)).collect();
    kept.extend(
        ["index.html", "truth.exr", "level0.png", "scene.obj"].map(|k| dir.join(KEEP_DIR).join(k)),
    );
    for path in kept {
        if std::fs::read(&path).ok().as_deref() != Some(PRECIOUS) {
            problems.push(format!("{} was changed", path.display()));
        }
    }
    (!problems.is_empty()).then(|| format!("{}\n  stderr: {}", problems.join("; "), stderr.trim()))
}

#[test]
fn every_hostile_input_fails_cleanly_and_keeps_the_outputs() {
    let cases = corpus();
    assert!(cases.len() >= 300, "the corpus has {} cases", cases.len());
    let next = AtomicUsize::new(0);
    let failures = std::sync::Mutex::new(Vec::new());
    let root = common::scratch_dir("corpus");
    std::thread::scope(|scope| {
        for worker in 0..4 {
            let (cases, next, failures, root) = (&cases, &next, &failures, &root);
            scope.spawn(move || loop {
                let i = next.fetch_add(1, Ordering::SeqCst);
                let Some(case) = cases.get(i) else { break };
                let dir = root.join(format!("{worker}-{i}"));
                std::fs::create_dir_all(&dir).unwrap();
                if let Some(problem) = run_case(case, &dir) {
                    failures.lock().unwrap().push(format!(
                        "case {i} `{}` ({}): {problem}",
                        case.name,
                        case.args.join(" ")
                    ));
                }
                let _ = std::fs::remove_dir_all(&dir);
            });
        }
    });
    let failures = failures.into_inner().unwrap();
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}
