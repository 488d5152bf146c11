//! `conetrace view` in a real window: under Xvfb (Debian's `xvfb`, which `scripts/test.sh`
//! installs) with llvmpipe, the screenshot read back from the window's surface equals
//! `conetrace render` on the same backend at the same size and camera, byte for byte; without a
//! display it says what to set and how to run it anyway.

mod common;

use std::process::Command;

fn pixels(path: &std::path::Path) -> Vec<u8> {
    image::open(path).unwrap().to_rgba8().into_raw()
}

#[test]
fn gpu_view_screenshot_is_the_render() {
    let dir = common::scratch_dir("view");
    if Command::new("xvfb-run").arg("--help").output().is_err() {
        panic!("xvfb-run is missing: `apt-get install xvfb xauth` (scripts/test.sh does)");
    }
    let size = ["--width", "96", "--height", "54", "--voxels", "32"];
    // Each scene on a backend: the GPU renders, or the CPU does and the window presents it.
    // The animation's frames keep the still triangles voxelized on the GPU; the GPU's frames
    // go to the window without leaving the device; one frame has two bounces and four samples.
    let animation = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/animation.toml");
    let more: &[&str] = &["--bounces", "2", "--samples-per-pixel", "4"];
    // Another with seven diffuse cones and its mirrors on the diffuse cones' grid, which its
    // title line says.
    let cones7 = dir.join("cones7.toml");
    std::fs::write(
        &cones7,
        "diffuse_cone_count = 7\nspecular_extra_bounce = false\n",
    )
    .unwrap();
    let fewer: &[&str] = &["--settings", cones7.to_str().unwrap()];
    // And glass without caustics and with shadow cones, which its title line says too.
    let plain = dir.join("plain-glass.toml");
    std::fs::write(&plain, "caustics = false\ndirect_shadows = \"cones\"\n").unwrap();
    let unbent: &[&str] = &["--settings", plain.to_str().unwrap()];
    for (i, (scene, backend, extra)) in [
        ("cornell", "gpu", more),
        ("glossy", "gpu", fewer),
        ("glass", "cpu", &[]),
        ("glass", "gpu", unbent),
        (animation, "gpu", &[]),
    ]
    .into_iter()
    .enumerate()
    {
        let shot = dir.join(format!("{i}-view.png"));
        let out = Command::new("xvfb-run")
            .args(["-a", "-s", "-screen 0 640x480x24"])
            .arg(env!("CARGO_BIN_EXE_conetrace"))
            .args(["view", "--scene", scene, "--backend", backend])
            .args(size)
            .args(extra)
            .args(["--exit-after-frames", "3", "--screenshot"])
            .arg(&shot)
            .env_remove("WAYLAND_DISPLAY")
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{scene}: view failed:\n{stderr}");
        assert!(!stderr.contains("cannot be read back"), "{stderr}");
        assert!(stderr.contains("fps"), "the title line: {stderr}");
        let cones = if extra == fewer {
            "· 7 cones"
        } else {
            "· 9 cones"
        };
        assert!(stderr.contains(cones), "the title line: {stderr}");
        assert_eq!(
            stderr.contains("mirrors without the extra bounce"),
            extra == fewer,
            "the title line: {stderr}"
        );
        assert_eq!(
            stderr.contains("glass and mirrors without caustics"),
            extra == unbent,
            "the title line: {stderr}"
        );
        assert_eq!(
            stderr.contains("· shadow cones"),
            extra == unbent,
            "the title line: {stderr}"
        );
        let rendered = format!("{i}-render.png");
        let render = ["render", "--scene", scene, "--backend", backend, "--quiet"];
        let args = [&render[..], &size, extra, &["--out", &rendered]].concat();
        common::conetrace_ok(&dir, &args);
        let rendered = dir.join(rendered);
        assert!(
            pixels(&shot) == pixels(&rendered),
            "{scene}: the window shows other pixels"
        );
    }
}

#[test]
fn view_without_a_display_names_the_variables_and_the_way_round() {
    let out = Command::new(env!("CARGO_BIN_EXE_conetrace"))
        .args(["view", "--exit-after-frames", "1"])
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    for needle in [
        "DISPLAY",
        "WAYLAND_DISPLAY",
        "xvfb-run",
        "--screenshot",
        "conetrace render",
    ] {
        assert!(
            stderr.contains(needle),
            "`{stderr}` does not mention `{needle}`"
        );
    }
    assert!(!stderr.contains("panicked"), "{stderr}");
}
