//! Every example in the README runs: each `conetrace …` line of its `sh` blocks (at a small
//! size, in order, in one folder, so that `compare --truth truth.exr` finds the truth that the
//! line before wrote), the scene-file example (with the shared assets' bunny as its mesh) and
//! the `--settings` example.

mod common;

use common::conetrace_ok;

use std::path::{Path, PathBuf};

fn readme() -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md")).unwrap()
}

/// The fenced blocks of one language, in order.
fn blocks(text: &str, lang: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut current: Option<String> = None;
    for line in text.lines() {
        match (&mut current, line.trim_start().strip_prefix("```")) {
            (None, Some(l)) if l.trim() == lang => current = Some(String::new()),
            (Some(_), Some("")) => out.push(current.take().unwrap()),
            (Some(b), _) => {
                b.push_str(line);
                b.push('\n');
            }
            _ => {}
        }
    }
    out
}

fn assets() -> PathBuf {
    std::env::var("CONETRACE_ASSETS")
        .map(PathBuf::from)
        .unwrap_or_else(|_| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/assets"))
}

/// Small-size overrides for a command, appended after the README's own flags.
fn small(command: &str) -> Vec<String> {
    let image = "--width 32 --height 18";
    let extra = match command {
        "render" | "verify" => format!("{image} --voxels 16"),
        "voxels" => format!("{image} --voxels 16 --levels 0"),
        "truth" | "compare" => format!("{image} --voxels 16 --spp 2 --bounces 1"),
        "sweep" => format!("{image} --spp 2 --bounces 1 --resolutions 16,32"),
        "bench" => "--voxels 16 --size 32x18 --runs 1 --backend cpu".into(),
        "animate" => format!("{image} --voxels 16 --frames 2"),
        _ => String::new(),
    };
    extra.split_whitespace().map(String::from).collect()
}

#[test]
fn every_readme_command_line_runs() {
    let dir = common::scratch_dir("readme-commands");
    // The README's lines name `examples/…` from the repository's root.
    let examples = dir.join("examples");
    if !examples.exists() {
        std::os::unix::fs::symlink(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("examples"),
            examples,
        )
        .unwrap();
    }
    let mut ran = 0;
    for block in blocks(&readme(), "sh") {
        for line in block.lines() {
            let line = line.split(" #").next().unwrap().trim();
            let words: Vec<String> = line.split_whitespace().map(String::from).collect();
            let args = match words.first().map(String::as_str) {
                Some("conetrace") => words[1..].to_vec(),
                Some("cargo") if line.starts_with("cargo run --release --") => words[4..].to_vec(),
                _ => continue,
            };
            let mut args = args;
            args.extend(small(&args[0]));
            conetrace_ok(&dir, &args);
            ran += 1;
        }
    }
    assert!(ran >= 5, "only {ran} command lines found in the README");
}

#[test]
fn the_readme_scene_and_settings_files_work() {
    let dir = common::scratch_dir("readme-files");
    let tomls = blocks(&readme(), "toml");
    let scene = tomls
        .iter()
        .find(|b| b.contains("[camera]"))
        .expect("a scene-file example");
    let settings = tomls
        .iter()
        .find(|b| !b.contains("[camera]") && !b.contains("[animation]"))
        .expect("a settings-file example");
    let animation = tomls
        .iter()
        .find(|b| b.contains("[animation]"))
        .expect("an animation example");
    std::fs::create_dir_all(dir.join("meshes")).unwrap();
    std::fs::copy(
        assets().join("friduric/bunny.obj"),
        dir.join("meshes/bunny.obj"),
    )
    .unwrap();
    std::fs::write(dir.join("scene.toml"), scene).unwrap();
    std::fs::write(dir.join("settings.toml"), settings).unwrap();
    std::fs::write(dir.join("animated.toml"), format!("{scene}\n{animation}")).unwrap();
    let args = |a: &[&str]| a.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    let small = args(&["--width", "32", "--height", "18", "--quiet"]);
    for command in [
        args(&["render", "--scene", "scene.toml", "--out", "scene.png"]),
        args(&["voxels", "--scene", "scene.toml", "--levels", "0"]),
        args(&[
            "render",
            "--settings",
            "settings.toml",
            "--out",
            "settings.png",
        ]),
        args(&[
            "render",
            "--scene",
            "scene.toml",
            "--settings",
            "settings.toml",
        ]),
        args(&[
            "animate",
            "--scene",
            "animated.toml",
            "--frames",
            "3",
            "--voxels",
            "16",
        ]),
        args(&[
            "render",
            "--scene",
            "animated.toml",
            "--time",
            "1.5",
            "--voxels",
            "16",
        ]),
    ] {
        conetrace_ok(&dir, &[command, small.clone()].concat());
    }
}

/// Every scene file in `examples/` (which the README points to) renders.
#[test]
fn every_example_scene_renders() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = common::scratch_dir("readme-examples");
    let mut count = 0;
    for entry in std::fs::read_dir(root.join("examples")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let args: Vec<String> = ["render", "--scene", path.to_str().unwrap()]
                .iter()
                .map(|s| s.to_string())
                .chain(small("render"))
                .chain([
                    "--out".into(),
                    dir.join("example.png").display().to_string(),
                ])
                .collect();
            conetrace_ok(&dir, &args);
            count += 1;
        }
    }
    assert!(count >= 1);
}
