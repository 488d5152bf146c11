//! The path tracer against analytic answers, its convergence rate and its determinism.

mod common;

use conetrace::reference::truth::sampling::Rng;
use conetrace::reference::truth::{render_truth, PathTracer, TruthImage, TruthSettings};
use conetrace::shared::shapes::{quad, sphere};
use conetrace::shared::{builtin_scene, Camera, Material, Scene};
use glam::Vec3;

fn camera(eye: [f32; 3], target: [f32; 3], w: u32, h: u32) -> Camera {
    Camera {
        eye,
        target,
        up: [0.0, 0.0, -1.0],
        fov_deg: 60.0,
        width: w,
        height: h,
    }
}

fn mean(image: &TruthImage) -> Vec3 {
    image.pixels.iter().map(|p| Vec3::from(*p)).sum::<Vec3>() / image.pixels.len() as f32
}

/// A closed diffuse sphere of albedo `a` that also emits `Le`, seen from inside: every point
/// sees `L = Le + a·L`, so `L = Le / (1 - a)`.
#[test]
fn white_furnace() {
    let (a, le) = (0.6f32, 0.4f32);
    let scene = Scene {
        name: "furnace".into(),
        meshes: vec![sphere("shell", Vec3::ZERO, 1.0, 24, 0)],
        materials: vec![Material {
            diffuse_color: [a, a, a],
            emissivity: le,
            emissive_color: [1.0, 1.0, 1.0],
            ..Material::default()
        }],
        lights: vec![],
        camera: Camera {
            up: [0.0, 1.0, 0.0],
            ..camera([0.0, 0.0, 0.0], [0.0, 0.0, -1.0], 16, 16)
        },
        volume: None,
        moving_meshes: vec![],
    };
    let settings = TruthSettings {
        spp: 64,
        bounces: 100,
        max_depth: 101,
        ..TruthSettings::default()
    };
    let m = mean(&render_truth(&scene, &settings).unwrap());
    let expected = le / (1.0 - a);
    for c in m.to_array() {
        assert!(
            (c - expected).abs() < 0.02 * expected,
            "furnace radiance {c}, expected {expected} (64 spp, 2%)"
        );
    }
}

/// A Lambertian plane of albedo `a` under a point light of intensity `I` at height `h`: the
/// plane reflects `L = a/π · I cos θ / d²`. With nothing else in the scene, next-event
/// estimation is exact, so the tolerance is float rounding.
#[test]
fn diffuse_plane_under_a_point_light() {
    let (a, i, h) = (0.5f32, 2.0f32, 1.5f32);
    let s = 20.0;
    let floor = quad(
        "floor",
        [
            Vec3::new(-s, 0.0, s),
            Vec3::new(s, 0.0, s),
            Vec3::new(s, 0.0, -s),
            Vec3::new(-s, 0.0, -s),
        ],
        0,
    );
    let scene = Scene {
        name: "plane".into(),
        meshes: vec![floor],
        materials: vec![Material::diffuse([a, a, a])],
        lights: vec![conetrace::shared::PointLight {
            position: [0.0, h, 0.0],
            color: [1.0, 1.0, 1.0],
            intensity: i,
        }],
        camera: camera([0.0, 3.0, 0.0], [0.0, 0.0, 0.0], 8, 8),
        volume: None,
        moving_meshes: vec![],
    };
    let tracer = PathTracer::new(&scene).unwrap();
    let settings = TruthSettings {
        bounces: 1,
        ..TruthSettings::default()
    };
    for x in [0.0f32, 0.7, 2.0, -3.5] {
        let target = Vec3::new(x, 0.0, 0.25);
        let eye = Vec3::new(0.3, 3.0, -0.2);
        let mut rng = Rng::for_sample(1, 0, 0);
        let l = tracer.radiance(eye, (target - eye).normalize(), &settings, &mut rng);
        let d2 = (Vec3::new(0.0, h, 0.0) - target).length_squared();
        let expected = a / std::f32::consts::PI * i * (h / d2.sqrt()) / d2;
        assert!(
            (l.x - expected).abs() < 1e-4 * expected,
            "at x = {x}: {} expected {expected}",
            l.x
        );
    }
}

fn rmse(a: &TruthImage, b: &TruthImage) -> f64 {
    let sum: f64 = a
        .pixels
        .iter()
        .zip(&b.pixels)
        .map(|(p, q)| (0..3).map(|c| ((p[c] - q[c]) as f64).powi(2)).sum::<f64>())
        .sum();
    (sum / (3 * a.pixels.len()) as f64).sqrt()
}

/// RMSE against a high-sample image falls about as `1/√spp`.
#[test]
fn error_falls_as_one_over_root_spp() {
    let mut scene = builtin_scene("cornell").unwrap();
    scene.camera.width = 32;
    scene.camera.height = 18;
    let at = |spp: u32, seed: u64| {
        render_truth(
            &scene,
            &TruthSettings {
                spp,
                bounces: 3,
                seed,
                ..TruthSettings::default()
            },
        )
        .unwrap()
    };
    let reference = at(4096, 99);
    // RMSE from the mean squared error over four independent seeds, for a stable estimate.
    let error = |spp: u32| {
        ((1..=4)
            .map(|seed| rmse(&at(spp, seed * 7 + spp as u64), &reference).powi(2))
            .sum::<f64>()
            / 4.0)
            .sqrt()
    };
    let (e4, e16, e64) = (error(4), error(16), error(64));
    for (ratio, what) in [(e4 / e16, "4 → 16"), (e16 / e64, "16 → 64")] {
        assert!(
            (1.6..2.5).contains(&ratio),
            "RMSE ratio {ratio} for {what} spp (expected about 2): {e4} {e16} {e64}"
        );
    }
    // Each image's own standard error predicts that error: its root mean square over the
    // pixels is the RMSE an image of that many samples has against the truth.
    let predicted = |spp: u32| {
        let e = at(spp, 5).std_error.expect("two or more samples");
        (e.iter().flatten().map(|&s| (s as f64).powi(2)).sum::<f64>() / (3 * e.len()) as f64).sqrt()
    };
    for (spp, actual) in [(16, e16), (64, e64)] {
        let ratio = predicted(spp) / actual;
        assert!(
            (0.7..1.4).contains(&ratio),
            "{spp} spp: standard error {} against RMSE {actual}",
            predicted(spp)
        );
    }
    assert!(at(1, 5).std_error.is_none());
}

#[test]
fn identical_for_any_thread_count() {
    let mut scene = builtin_scene("glass").unwrap();
    scene.camera.width = 20;
    scene.camera.height = 12;
    let settings = TruthSettings {
        spp: 4,
        ..TruthSettings::default()
    };
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| render_truth(&scene, &settings).unwrap())
    };
    assert_eq!(run(1), run(3));
}

/// `truth`, `compare`, `sweep` and `export` from the command line, on a tiny image.
#[test]
fn cli_truth_compare_sweep_export() {
    let dir = common::scratch_dir("truth-cli");
    let run = |args: &[&str]| common::conetrace_ok(&dir, args);
    let size = ["--width", "32", "--height", "18", "--quiet"];
    run(&[&["truth", "--spp", "4", "--out", "t.exr"][..], &size].concat());
    assert!(dir.join("t.exr").is_file() && dir.join("t.png").is_file());
    let out = run(&[
        &[
            "compare",
            "--truth",
            "t.exr",
            "--voxels",
            "16",
            "--backend",
            "cpu",
            "--out-dir",
            "rep",
        ][..],
        &size,
    ]
    .concat());
    assert!(out.contains("RMSE") && out.contains("SSIM"), "{out}");
    // The mean luminances are printed, and their ratio is the brightness printed beside them.
    let number_after = |label: &str| -> f64 {
        let rest =
            &out[out.find(label).unwrap_or_else(|| panic!("{label}: {out}")) + label.len()..];
        rest.trim_start()
            .split([' ', ')', '%'])
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    let ratio = number_after("brightness VCT/truth");
    // The bias map's summary: a share of the truth's light, in percent.
    let off = number_after("light in blocks more than 10% off the truth:");
    assert!((0.0..=100.0).contains(&off), "{out}");
    let (vct, truth) = (number_after("(mean luminance"), number_after("/ "));
    assert!(vct > 0.0 && truth > 0.0, "{out}");
    assert!((vct / truth - ratio).abs() < 0.002 + 1e-4 / truth, "{out}");
    let html = std::fs::read_to_string(dir.join("rep/index.html")).unwrap();
    // A truth read from a file is captioned from the provenance it carries, and its file.
    assert!(
        html.contains("Path-traced truth (4 spp, 8 bounces, seed 1; from t.exr)")
            && !html.contains("0 spp"),
        "{html}"
    );
    assert!(
        html.contains("linear-gradient(") && html.contains("class=\"scale\""),
        "no colour scale"
    );
    // The bias map, with its summary of how much of the truth's light lies in blocks that are off.
    assert!(
        html.contains("brightness VCT/truth per") && html.contains("of the truth's light lies"),
        "no bias map caption"
    );
    for image in ["vct.png", "truth.png", "error.png", "bias.png"] {
        assert!(
            html.contains(image) && dir.join("rep").join(image).is_file(),
            "{image}"
        );
    }
    let out = run(&[
        &[
            "sweep",
            "--spp",
            "2",
            "--resolutions",
            "16,32",
            "--backend",
            "cpu",
            "--out-dir",
            "sw",
        ][..],
        &size,
    ]
    .concat());
    assert_eq!(
        out.lines()
            .filter(|l| l.starts_with("| 16 ") || l.starts_with("| 32 "))
            .count(),
        2,
        "{out}"
    );
    assert!(dir.join("sw/sweep.json").is_file());
    // Each resolution's image and bias map.
    for r in [16, 32] {
        for image in [format!("vct{r}.png"), format!("bias{r}.png")] {
            assert!(dir.join("sw").join(&image).is_file(), "{image}");
        }
    }
    // The same table as Markdown, under a line naming the scene and the truth's samples.
    let md = std::fs::read_to_string(dir.join("sw/sweep.md")).unwrap();
    let printed: Vec<&str> = out.lines().filter(|l| l.starts_with('|')).collect();
    assert!(
        md.starts_with("`cornell` at ") && md.contains("(2 spp, 1 bounces)"),
        "{md}"
    );
    assert_eq!(
        md.lines()
            .filter(|l| l.starts_with('|'))
            .collect::<Vec<_>>(),
        printed
    );
    // Under it the two targets, met or missed by how much, printed alike.
    let targets = |text: &str| -> Vec<String> {
        text.lines()
            .filter(|l| l.starts_with("- "))
            .map(String::from)
            .collect()
    };
    assert_eq!(targets(&md).len(), 2, "{md}");
    assert!(targets(&md)[0].starts_with("- brightness VCT/truth within 0.95..1.05: "));
    assert_eq!(targets(&md), targets(&out));
    let svg = std::fs::read_to_string(dir.join("sw/plot.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    for label in ["voxel resolution", "32³", "RMSE", "brightness VCT/truth"] {
        assert!(svg.contains(label), "the plot has no `{label}`");
    }
    // A mismatched truth size is an error that says so.
    let bad = common::conetrace_in(
        &dir,
        &[
            "compare", "--truth", "t.exr", "--width", "40", "--height", "18", "--quiet",
        ],
    );
    assert!(!bad.status.success() && String::from_utf8_lossy(&bad.stderr).contains("32x18"));
    // The truth of another scene (same size) is refused, naming both scene hashes.
    let other = common::conetrace_in(
        &dir,
        &[
            &["compare", "--scene", "glass", "--truth", "t.exr"][..],
            &size,
        ]
        .concat(),
    );
    let stderr = String::from_utf8_lossy(&other.stderr);
    assert!(
        !other.status.success() && stderr.contains("renders another scene"),
        "{stderr}"
    );
    // A truth without provenance (another renderer's image) is accepted with a warning.
    let plain = conetrace::truth_file::read_truth(&dir.join("t.exr")).unwrap();
    let data: Vec<f32> = plain.pixels.iter().flatten().copied().collect();
    image::DynamicImage::from(image::Rgb32FImage::from_raw(32, 18, data).unwrap())
        .save(dir.join("plain.exr"))
        .unwrap();
    let warned = common::conetrace_in(
        &dir,
        &[
            "compare",
            "--truth",
            "plain.exr",
            "--voxels",
            "16",
            "--out-dir",
            "rep3",
            "--width",
            "32",
            "--height",
            "18",
        ],
    );
    let stderr = String::from_utf8_lossy(&warned.stderr);
    assert!(
        warned.status.success() && stderr.contains("carries no conetrace provenance"),
        "{stderr}"
    );
    let html = std::fs::read_to_string(dir.join("rep3/index.html")).unwrap();
    assert!(
        html.contains("(provenance unknown; from plain.exr)"),
        "{html}"
    );
    run(&["export", "--scene", "glass", "--out", "exported"]);
    let camera: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("exported/camera.json")).unwrap())
            .unwrap();
    assert_eq!(camera["vfov_deg"], 40.0);
    assert_eq!(camera["point_lights"].as_array().unwrap().len(), 1);
}

/// An exported scene loads back with the same triangles and equivalent materials.
#[test]
fn export_round_trips_through_the_obj_loader() {
    let scene = builtin_scene("glossy").unwrap();
    let dir = common::scratch_dir("export-roundtrip");
    conetrace::export::export_scene(&scene, &dir).unwrap();
    let back = conetrace::shared::obj::load_obj(&dir.join("scene.obj"), true).unwrap();
    let triangles: usize = back.meshes.iter().map(|m| m.triangle_count()).sum();
    assert_eq!(triangles, scene.triangle_count());
    for (mesh, original) in back.meshes.iter().zip(&scene.meshes) {
        let (a, b) = (
            &back.materials[mesh.material],
            &scene.materials[original.material],
        );
        let kd = |m: &Material| m.diffuse_color.map(|c| c * m.diffuse_reflectivity);
        let ks = |m: &Material| m.specular_color.map(|c| c * m.specular_reflectivity);
        for c in 0..3 {
            assert!(
                (kd(a)[c] - kd(b)[c]).abs() < 1e-5 && (ks(a)[c] - ks(b)[c]).abs() < 1e-5,
                "{}",
                original.name
            );
        }
        assert!(
            (a.specular_diffusion - b.specular_diffusion).abs() < 0.02,
            "{}: {} vs {}",
            original.name,
            a.specular_diffusion,
            b.specular_diffusion
        );
        assert!(
            (a.transparency - b.transparency).abs() < 1e-5
                && (a.refractive_index - b.refractive_index).abs() < 1e-5
        );
    }
}

/// Truth and comparison metrics on every built-in scene.
#[test]
fn every_builtin_scene_has_a_truth_and_metrics() {
    use conetrace::metrics::metrics;
    use conetrace::shared::{prepare, Settings, BUILTIN_SCENES};
    for (name, _) in BUILTIN_SCENES {
        let mut scene = builtin_scene(name).unwrap();
        scene.camera.width = 24;
        scene.camera.height = 16;
        let truth = render_truth(
            &scene,
            &TruthSettings {
                spp: 4,
                ..TruthSettings::default()
            },
        )
        .unwrap();
        assert!(mean(&truth).max_element() > 0.01, "{name}: black truth");
        let vct = conetrace::reference::render(
            &prepare(
                &scene,
                &Settings {
                    resolution: 16,
                    ..Settings::default()
                },
            )
            .unwrap(),
        );
        let m = metrics(&vct.image, &truth, 2.2).unwrap();
        assert!(
            m.rmse.is_finite() && m.psnr_db.is_finite() && (-1.0..=1.0).contains(&m.ssim),
            "{name}: {m:?}"
        );
        assert!(m.rmse > 0.0 && m.brightness_ratio > 0.0, "{name}: {m:?}");
    }
}

/// Ctrl-C (SIGINT) stops after the current pass and still writes what has converged. The
/// signal is sent once the handler is installed (the start line says so), whatever the timing.
#[test]
fn interrupt_writes_what_has_converged() {
    use std::io::BufRead;
    let dir = common::scratch_dir("truth-interrupt");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_conetrace"))
        .args([
            "truth", "--spp", "1000000", "--width", "48", "--height", "27", "--out", "t.exr",
        ])
        .current_dir(&dir)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut stderr = String::new();
    let mut lines = std::io::BufReader::new(child.stderr.take().unwrap()).lines();
    for line in lines.by_ref() {
        let line = line.unwrap();
        stderr += &line;
        if line.starts_with("path tracing") {
            break;
        }
    }
    let status = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    for line in lines {
        stderr += &line.unwrap();
        stderr.push('\n');
    }
    assert!(child.wait().unwrap().success(), "{stderr}");
    assert!(
        stderr.contains("stopped after") && stderr.contains("of 1000000 spp"),
        "{stderr}"
    );
    let truth = conetrace::truth_file::read_truth(&dir.join("t.exr")).unwrap();
    assert!(mean(&truth).max_element() > 0.01);
}

/// `--time-limit` stops the truth at the first pass boundary after it and keeps the samples.
#[test]
fn the_time_limit_stops_the_truth_and_keeps_what_converged() {
    let dir = common::scratch_dir("truth-time-limit");
    let out = common::conetrace_in(
        &dir,
        &[
            "truth",
            "--spp",
            "1000000",
            "--width",
            "24",
            "--height",
            "16",
            "--time-limit",
            "0.3",
            "--out",
            "t.exr",
        ],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("of 1000000 spp (the time limit)"),
        "{stderr}"
    );
    let truth = conetrace::truth_file::read_truth(&dir.join("t.exr")).unwrap();
    assert!(mean(&truth).max_element() > 0.01);
    for bad in ["0", "-1", "nan", "inf", "soon"] {
        let out = common::conetrace_in(&dir, &["truth", "--time-limit", bad, "--out", "t.exr"]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            !out.status.success() && stderr.contains("--time-limit"),
            "{bad}: {stderr}"
        );
    }
}

/// With a standard-error image beside the truth (`truth` writes one), `compare` says how many
/// pixels differ by more than 3σ of the truth's noise and maps |z|; more samples shrink the
/// noise and not the VCT's bias, so the fraction grows with the truth's samples.
#[test]
fn compare_tests_the_differences_against_the_truths_noise() {
    let dir = common::scratch_dir("truth-noise");
    let run = |args: &[&str]| {
        let size = ["--width", "48", "--height", "27", "--quiet"];
        common::conetrace_ok(&dir, &[args, &size].concat())
    };
    let compare = |out_dir: &str| {
        run(&[
            "compare",
            "--truth",
            "t.exr",
            "--voxels",
            "16",
            "--out-dir",
            out_dir,
        ])
    };
    let beyond = |spp: &str| {
        run(&["truth", "--spp", spp, "--bounces", "1", "--out", "t.exr"]);
        assert!(dir.join("t.stderr.exr").is_file());
        let out = compare("rep");
        let line = out
            .lines()
            .find(|l| l.starts_with("beyond 3σ"))
            .unwrap_or_else(|| panic!("{out}"));
        let html = std::fs::read_to_string(dir.join("rep/index.html")).unwrap();
        assert!(html.contains("zscore.png") && dir.join("rep/zscore.png").is_file());
        line.split(": ")
            .nth(1)
            .unwrap()
            .trim_end_matches("% of pixels")
            .parse::<f64>()
            .unwrap()
    };
    let (few, many) = (beyond("4"), beyond("256"));
    assert!(few < many, "beyond 3σ: {few}% at 4 spp, {many}% at 256 spp");
    // Without the standard-error file the report says so instead of guessing.
    std::fs::remove_file(dir.join("t.stderr.exr")).unwrap();
    let out = compare("rep2");
    assert!(out.contains("no standard-error image"), "{out}");
}

/// Mirror reflection is not a bounce: with `bounces = 0` (direct light only) the `glossy`
/// scene's mirror sphere shows the directly lit room, as it does with more bounces, and it is
/// black only when the path length (`max_depth = 1`) forbids the reflection itself.
#[test]
fn specular_events_are_not_bounces() {
    use conetrace::shared::{prepare, Settings};
    let mut scene = builtin_scene("glossy").unwrap();
    scene.camera.width = 64;
    scene.camera.height = 36;
    let prep = prepare(&scene, &Settings::default()).unwrap();
    let g = conetrace::reference::render(&prep).gbuffer;
    const MIRROR: u32 = 3;
    let mirror: Vec<usize> = (0..g.material.len())
        .filter(|&i| g.material[i] == MIRROR && g.triangle[i] != u32::MAX)
        .collect();
    assert!(mirror.len() > 50, "{} mirror pixels", mirror.len());
    let mean = |bounces, max_depth| {
        let truth = render_truth(
            &scene,
            &TruthSettings {
                spp: 16,
                bounces,
                max_depth,
                ..TruthSettings::default()
            },
        )
        .unwrap();
        mirror
            .iter()
            .map(|&i| truth.pixels[i].iter().sum::<f32>() as f64)
            .sum::<f64>()
            / mirror.len() as f64
    };
    let direct = mean(0, 16);
    let more = mean(3, 16);
    assert!(direct > 0.3 * more && direct > 0.01, "{direct} vs {more}");
    let first_surface = mean(0, 1);
    assert!(
        first_surface < 0.25 * direct,
        "max_depth 1: {first_surface} vs {direct}"
    );
}

/// `truth --slices 3` run three times and `merge`d, in any order, writes the very files one
/// `truth` run of the same samples writes (the truth, its standard error, the PNG); a subset
/// merges into a truth of fewer samples; bad sets of parts are errors that say why.
#[test]
fn sliced_truths_merge_into_the_single_run() {
    let dir = common::scratch_dir("slices");
    // Command lines as text, split at spaces.
    let truth =
        |size: &str, extra: &str| format!("truth {size} --spp 7 --bounces 1 --quiet {extra}");
    let base = |extra: &str| truth("--width 24 --height 16", extra);
    let ok = |line: &str| {
        let args: Vec<&str> = line.split_whitespace().collect();
        let out = common::conetrace_in(&dir, &args);
        assert!(
            out.status.success(),
            "{line}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    let fails = |line: &str, why: &str| {
        let args: Vec<&str> = line.split_whitespace().collect();
        let out = common::conetrace_in(&dir, &args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && err.contains(why), "{line}: {err}");
    };
    ok(&base("--out one.exr"));
    for i in 0..3 {
        ok(&base(&format!("--slices 3 --slice {i} --out part-{i}.exr")));
    }
    ok("merge part-2.exr part-0.exr part-1.exr --out merged.exr");
    for (a, b) in [
        ("one.exr", "merged.exr"),
        ("one.stderr.exr", "merged.stderr.exr"),
        ("one.png", "merged.png"),
    ] {
        let read = |f: &str| std::fs::read(dir.join(f)).unwrap();
        assert!(read(a) == read(b), "{a} and {b} differ");
    }
    // Two of the three slices: a truth of their 5 samples, with provenance to say so.
    ok("merge part-0.exr part-1.exr --out two.exr");
    let (two, provenance) =
        conetrace::truth_file::read_truth_with_provenance(&dir.join("two.exr")).unwrap();
    assert_eq!(provenance.unwrap().spp, 5);
    assert_eq!(two.width, 24);
    // Bad parts.
    fails("merge part-0.exr part-0.exr", "overlap");
    fails("merge one.exr", "not a truth part");
    ok(&base(
        "--scene glass --slices 3 --slice 1 --out glass-1.exr",
    ));
    fails("merge part-0.exr glass-1.exr", "scene hash");
    ok(&truth(
        "--width 20 --height 16",
        "--slices 3 --slice 1 --out small-1.exr",
    ));
    fails("merge part-0.exr small-1.exr", "size");
    fails(&base("--slices 3 --slice 3"), "--slice 3");
    fails(&base("--slices 9 --slice 0"), "fewer than --slices");
}

/// Owen-scrambled Sobol samples reach a lower error than independent ones at the same
/// samples per pixel (against a 2048-spp reference), and stay deterministic.
#[test]
fn sobol_samples_have_less_error() {
    use conetrace::reference::truth::sampling::Sampler;
    let mut scene = builtin_scene("cornell").unwrap();
    scene.camera.width = 48;
    scene.camera.height = 27;
    let at = |spp, sampler, seed| {
        render_truth(
            &scene,
            &TruthSettings {
                spp,
                bounces: 1,
                sampler,
                seed,
                ..TruthSettings::default()
            },
        )
        .unwrap()
    };
    let reference = at(2048, Sampler::Independent, 99);
    let rmse = |t: &TruthImage| {
        let sum: f64 = t
            .pixels
            .iter()
            .zip(&reference.pixels)
            .flat_map(|(a, b)| (0..3).map(move |c| (a[c] as f64 - b[c] as f64).powi(2)))
            .sum();
        (sum / (3 * t.pixels.len()) as f64).sqrt()
    };
    for spp in [16, 64] {
        let independent = rmse(&at(spp, Sampler::Independent, 1));
        let sobol = rmse(&at(spp, Sampler::Sobol, 1));
        eprintln!("{spp} spp: independent {independent:.5}, sobol {sobol:.5}");
        assert!(
            sobol < 0.9 * independent,
            "{spp} spp: sobol {sobol} vs {independent}"
        );
    }
    assert_eq!(at(4, Sampler::Sobol, 3), at(4, Sampler::Sobol, 3));
}

/// `--bounces` on `compare` and `sweep` sets VCT's bounces and the truth they render alike;
/// a truth file of other bounces than VCT's is compared with a warning that says so.
#[test]
fn compare_and_sweep_give_the_truth_the_vct_bounces() {
    let dir = common::scratch_dir("truth-bounces");
    let size = [
        "--width",
        "24",
        "--height",
        "14",
        "--voxels",
        "16",
        "--backend",
        "cpu",
    ];
    let run = |args: &[&str]| common::conetrace_in(&dir, &[args, &size].concat());
    let run_ok = |args: &[&str]| common::conetrace_ok(&dir, &[args, &size].concat());
    run_ok(&[
        "sweep",
        "--spp",
        "2",
        "--bounces",
        "2",
        "--resolutions",
        "16",
        "--quiet",
    ]);
    let md = std::fs::read_to_string(dir.join("sweep/sweep.md")).unwrap();
    assert!(md.contains("(2 spp, 2 bounces)"), "{md}");
    run_ok(&[
        "truth",
        "--spp",
        "2",
        "--bounces",
        "3",
        "--out",
        "t.exr",
        "--quiet",
    ]);
    let out = run(&["compare", "--truth", "t.exr", "--bounces", "2"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("traces 3 bounces, VCT 2"), "{stderr}");
    let html = std::fs::read_to_string(dir.join("report/index.html")).unwrap();
    assert!(html.contains("3 bounces"), "{html}");
    // The truth of direct light alone; VCT has no such transport and says what to use.
    run_ok(&[
        "truth",
        "--spp",
        "2",
        "--bounces",
        "0",
        "--out",
        "d.exr",
        "--quiet",
    ]);
    let out = run(&["compare", "--truth", "d.exr", "--bounces", "0"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(stderr.contains("--disable indirect-diffuse"), "{stderr}");
}
