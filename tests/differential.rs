//! CPU reference against the GPU port, byte for byte: every voxel at every mip level, the
//! G-buffer and the final image. Every test that needs an adapter is named `gpu_…`. Without an
//! adapter they fail with a message saying how to install one; to skip them on purpose,
//! filter them out (`cargo test -- --skip gpu_`; `CONETRACE_SKIP_GPU_TESTS=1 bash
//! scripts/test.sh` does so and counts them in its summary), so that no skipped test reports
//! `ok`.

mod common;

use std::sync::OnceLock;

use common::{setting_variants, small};
use conetrace::gpu::{GpuRenderer, Readback};
use conetrace::reference::render;
use conetrace::shared::{Prepared, Settings, VoxelizeMode, BUILTIN_SCENES};
use conetrace::verify::{
    compare_gbuffers, compare_grids, compare_images, difference_image, verify, verify_frame,
    Report, Verification,
};

/// The GPU shared by every test of this file.
fn gpu() -> &'static GpuRenderer {
    static GPU: OnceLock<GpuRenderer> = OnceLock::new();
    GPU.get_or_init(|| {
        if std::env::var("CONETRACE_SKIP_GPU_TESTS").is_ok_and(|v| v == "1") {
            panic!(
                "CONETRACE_SKIP_GPU_TESTS=1, but a GPU test ran: skip them with \
                 `cargo test -- --skip gpu_` (scripts/test.sh does), not by passing"
            );
        }
        GpuRenderer::new().unwrap_or_else(|e| panic!("{e}"))
    })
}

/// Renders `prep` on both backends and compares every product; on a mismatch of the images,
/// writes both and a difference picture under `target/tmp/differential/`.
fn differential(name: &str, prep: &Prepared) -> Report {
    let v = verify(prep, gpu()).unwrap_or_else(|e| panic!("{name}: {e}"));
    if v.images_differ() {
        let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("differential");
        v.write_pictures(&dir, name).unwrap();
        eprintln!("{name}: pictures in {}", dir.display());
    }
    v.report
}

fn assert_identical(name: &str, prep: &Prepared) {
    let report = differential(name, prep);
    assert!(report.is_match(), "{name}:\n{report}");
}

/// Names the adapter in the log (scripts/test.sh prints this line), and checks that it is
/// the one the limits were read from.
#[test]
fn gpu_names_the_adapter() {
    let adapter = &gpu().context.adapter;
    eprintln!("GPU tests run on: {adapter}");
    assert!(!adapter.name.is_empty());
    assert!(
        adapter.max_storage_buffers_per_shader_stage
            >= conetrace::gpu::shaders::storage_buffers_needed().unwrap()
    );
    assert_eq!(
        gpu().context.limits.max_storage_buffer_binding_size,
        adapter.max_storage_buffer_binding_size
    );
}

#[test]
fn gpu_every_scene_resolution_and_mode_matches() {
    for (scene, _) in BUILTIN_SCENES {
        for resolution in [16, 32, 64, 128] {
            for voxelize in [VoxelizeMode::Surface, VoxelizeMode::Conservative] {
                let settings = Settings {
                    resolution,
                    voxelize,
                    ..Settings::default()
                };
                assert_identical(
                    &format!("{scene}-{resolution}-{voxelize:?}"),
                    &small(scene, 40, 24, &settings),
                );
            }
        }
    }
}

/// At 256³ cones travel past 128 voxels, where a distance times a cosine no longer fits a
/// plain `Q12` product (`fixed::mul_unit`): the glass room there, its refraction exits too.
#[test]
fn gpu_cones_past_128_voxels_match() {
    let settings = Settings {
        resolution: 256,
        ..Settings::default()
    };
    assert_identical("glass-256", &small("glass", 40, 24, &settings));
}

#[test]
fn gpu_second_image_size_matches() {
    for (scene, _) in BUILTIN_SCENES {
        let settings = Settings {
            resolution: 32,
            ..Settings::default()
        };
        assert_identical(&format!("{scene}-97x61"), &small(scene, 97, 61, &settings));
    }
}

#[test]
fn gpu_every_toggle_and_mode_matches() {
    let base = Settings {
        resolution: 32,
        ..Settings::default()
    };
    for (name, settings) in setting_variants(&base) {
        for scene in ["glass", "glossy"] {
            assert_identical(&format!("{scene} {name}"), &small(scene, 48, 32, &settings));
        }
    }
}

/// The GPU equals the plain twin too (`render_twin`), not only the fast path.
#[test]
fn gpu_matches_the_plain_twin() {
    for (scene, _) in BUILTIN_SCENES {
        let settings = Settings {
            resolution: 32,
            ..Settings::default()
        };
        let prep = small(scene, 48, 27, &settings);
        let v = verify_frame(conetrace::reference::render_twin(&prep), &prep, gpu()).unwrap();
        assert!(v.report.is_match(), "{scene}:\n{}", v.report);
    }
}

/// The diffuse cones of blended normals read the same through the GPU's blended levels as
/// through none (and as the plain twin, which has none), at every sample point.
#[test]
fn gpu_blended_levels_read_the_same() {
    for samples_per_pixel in [1, 4] {
        let settings = Settings {
            resolution: 32,
            samples_per_pixel,
            ..Settings::default()
        };
        let blended = small("cornell", 64, 36, &settings);
        assert!(
            blended.blend_normals.len() > 3,
            "{:?}",
            blended.blend_normals
        );
        let plain = Prepared {
            blend_normals: Vec::new(),
            ..blended.clone()
        };
        let twin = conetrace::reference::render_twin(&plain);
        for prep in [&blended, &plain] {
            let v = verify_frame(twin.clone(), prep, gpu()).unwrap();
            assert!(
                v.report.is_match(),
                "{samples_per_pixel} spp:\n{}",
                v.report
            );
        }
    }
}

/// A frame of the last one's shape makes nothing on the device (no buffer, bind group or
/// query set), submits once, uploads only its inputs and reads back only what was asked for;
/// and it renders the same bytes as a fresh one. (Its own renderer: the shared one's kept
/// shape changes with whatever the other tests render.)
#[test]
fn gpu_steady_state_frames_allocate_nothing_and_submit_once() {
    let gpu = GpuRenderer::new().unwrap();
    let settings = Settings {
        resolution: 32,
        ..Settings::default()
    };
    let prep = small("cornell", 64, 36, &settings);
    let first = gpu.render(&prep, Readback::default()).unwrap();
    assert!(first.counters.allocations > 0, "{:?}", first.counters);
    let second = gpu.render(&prep, Readback::default()).unwrap();
    let c = second.counters;
    assert_eq!((c.allocations, c.submissions), (0, 1), "{c:?}");
    // Every pass once (the blended levels' too), but the inject and mips stages once per
    // inject pass (two: `cornell`'s glowing ball has the emitters' pass): the radiance pass
    // and the resolve, then the mips' pass once per level below the first, or per three, the
    // footprint bits and the four passes of the empty-space distances.
    assert!(!prep.blend_normals.is_empty());
    assert_eq!(prep.inject_passes(), 2);
    let mips = (prep.params.levels - 1).div_ceil(gpu.mip_levels_per_pass) + 1 + 4;
    assert_eq!(c.dispatches, 9 + 2 * (2 + mips), "{c:?}");
    let image_bytes = (64 * 36 * 4) as u64;
    let stamps = if gpu.context.timestamps {
        2 * 8 * c.dispatches as u64
    } else {
        0
    };
    // The image, the fragment list's count (and indirect dispatch), the timestamps.
    assert_eq!(c.bytes_read_back, image_bytes + 16 + stamps, "{c:?}");
    // The larger inputs: the gamma table, the emitters' scales, the voxel triangles and the
    // shadow rays' hierarchy (48 bytes a triangle, 32 a node).
    let inputs = 4 * (prep.gamma_lut.len() + prep.emitter_scales.len()) as u64
        + 80 * prep.voxel_triangles.len() as u64
        + 48 * prep.shadow_bvh.triangles.len() as u64
        + 32 * prep.shadow_bvh.nodes.len() as u64;
    assert!(
        c.bytes_uploaded > inputs && c.bytes_uploaded < 2 * inputs + (1 << 16),
        "{c:?}"
    );
    assert_eq!(first.image, second.image);
    assert_eq!(second.image, render(&prep).image);
    // Asking for the grid as well makes its five staging copies once (its two halves, level
    // 0's sides, the footprint bits and the empty-space distances) for each of the two
    // readback slots, then nothing again.
    let both = Readback {
        grid: true,
        ..Readback::default()
    };
    assert_eq!(gpu.render(&prep, both).unwrap().counters.allocations, 10);
    assert_eq!(gpu.render(&prep, both).unwrap().counters.allocations, 0);
    // Four samples per pixel: the visibility and shade passes four times (the blended
    // levels' pass too, which works only at the first); two bounces: injection and the mips
    // three times with the emitters' pass, each later pass's sums cleared by the resolve before;
    // glass: the back layer's four passes, and injection and the mips once more for the
    // specular cones' extra bounce (the grid copied for the diffuse cones in between). Still
    // one submission and nothing made once the shape is known; the CPU's bytes.
    for (scene, more, dispatches) in [
        (
            "cornell",
            Settings {
                samples_per_pixel: 4,
                ..settings.clone()
            },
            3 + 2 * (2 + mips) + 4 * 6,
        ),
        (
            "cornell",
            Settings {
                bounces: 2,
                ..settings.clone()
            },
            3 + 3 * (2 + mips) + 6,
        ),
        ("glass", settings.clone(), 3 + 2 * (2 + mips) + 6 + 4),
    ] {
        let prep = small(scene, 64, 36, &more);
        gpu.render(&prep, Readback::default()).unwrap();
        let again = gpu.render(&prep, Readback::default()).unwrap();
        let c = again.counters;
        assert_eq!((c.allocations, c.submissions), (0, 1), "{c:?}");
        assert_eq!(c.dispatches, dispatches, "{c:?}");
        assert_eq!(again.image, render(&prep).image);
    }
    // Another shape (another image size) makes its own objects.
    let other = small("cornell", 48, 27, &settings);
    assert!(
        gpu.render(&other, Readback::default())
            .unwrap()
            .counters
            .allocations
            > 0
    );
}

/// Mips built two or three levels per dispatch, with storage barriers inside a workgroup, as
/// on a real GPU, are the CPU's at every resolution, isotropic and anisotropic (llvmpipe's
/// own renderer builds one level per dispatch).
#[test]
fn gpu_mips_built_several_levels_per_pass_match() {
    for levels in [2, 3] {
        let gpu = GpuRenderer::with_mip_levels_per_pass(levels).unwrap();
        for resolution in [16, 32, 64, 128] {
            for anisotropic in [false, true] {
                let settings = Settings {
                    resolution,
                    anisotropic,
                    ..Settings::default()
                };
                let prep = small("glossy", 32, 18, &settings);
                let v = verify(&prep, &gpu).unwrap();
                assert!(
                    v.report.is_match(),
                    "{levels} levels a pass, {resolution}³, anisotropic {anisotropic}:\n{}",
                    v.report
                );
            }
        }
    }
}

/// The nearest triangle of each pixel is kept alike in one raster pass of 64-bit atomics
/// (the default where the adapter has them, as llvmpipe does, so every other test here runs
/// it) and in two passes of 32-bit ones: the back layer, supersampling, and depth ties
/// between triangles (the boxes' coplanar edges).
#[test]
fn gpu_rasterizes_alike_in_one_pass_and_in_two() {
    use conetrace::gpu::shaders::Depth;
    let packed = gpu().context.adapter.int64_atomics;
    assert_eq!(gpu().depth == Depth::Packed, packed);
    let mut depths = vec![Depth::Pairs];
    if packed {
        depths.push(Depth::Packed);
    }
    for depth in depths {
        let gpu = GpuRenderer::with_depth(depth).unwrap();
        for (scene, samples) in [("cornell", 4), ("glass", 1), ("emissive", 1)] {
            let settings = Settings {
                resolution: 32,
                samples_per_pixel: samples,
                ..Settings::default()
            };
            let v = verify(&small(scene, 97, 61, &settings), &gpu).unwrap();
            assert!(v.report.is_match(), "{depth:?}, {scene}:\n{}", v.report);
        }
    }
}

/// Two frames in flight: the second is submitted before the first is read back, and each
/// reads back its own image (through its own staging copies), the CPU's bytes; a third is
/// refused until one is finished, and a frame dropped unread frees its slot.
#[test]
fn gpu_two_frames_in_flight_read_back_their_own_images() {
    use conetrace::gpu::Coverage;
    let gpu = GpuRenderer::new().unwrap();
    let settings = Settings {
        resolution: 32,
        ..Settings::default()
    };
    let brighter = Settings {
        ambient: 0.2,
        ..settings.clone()
    };
    let (a, b) = (
        small("cornell", 64, 36, &settings),
        small("cornell", 64, 36, &brighter),
    );
    let (want_a, want_b) = (render(&a).image, render(&b).image);
    assert_ne!(
        want_a, want_b,
        "the two frames must differ for the test to mean anything"
    );
    gpu.render(&a, Readback::default()).unwrap();
    let first = gpu.submit(&a, Readback::default(), Coverage::All).unwrap();
    let second = gpu.submit(&b, Readback::default(), Coverage::All).unwrap();
    match gpu.submit(&a, Readback::default(), Coverage::All) {
        Err(conetrace::gpu::GpuError::FramesInFlight) => {}
        other => panic!("a third frame in flight: {:?}", other.map(|_| ())),
    }
    let first = gpu.finish(first).unwrap();
    assert_eq!(first.counters.allocations, 0, "{:?}", first.counters);
    assert_eq!(first.image, want_a);
    let third = gpu.submit(&a, Readback::default(), Coverage::All).unwrap();
    assert_eq!(gpu.finish(second).unwrap().image, want_b);
    drop(third);
    assert_eq!(gpu.render(&b, Readback::default()).unwrap().image, want_b);
}

/// 512³ either works or names the limit it exceeds.
#[test]
fn gpu_the_largest_grid_works_or_names_the_limit() {
    let gpu = gpu();
    let prep = small(
        "cornell",
        16,
        16,
        &Settings {
            resolution: 512,
            ..Settings::default()
        },
    );
    match gpu.render(&prep, Readback::default()) {
        Ok(frame) => assert_eq!(frame.image.len(), 256),
        Err(e) => {
            let message = e.to_string();
            assert!(
                message.contains("max_storage_buffer_binding_size") && message.contains("bytes"),
                "{message}"
            );
        }
    }
}

/// The command line writes the same PNG bytes with either backend.
#[test]
fn gpu_cli_backends_write_identical_files() {
    gpu();
    let dir = common::scratch_dir("cli-backends");
    let bin = env!("CARGO_BIN_EXE_conetrace");
    for scene in BUILTIN_SCENES.map(|(n, _)| n) {
        let mut files = Vec::new();
        for backend in ["cpu", "gpu"] {
            let out = dir.join(format!("{scene}-{backend}.png"));
            let status = std::process::Command::new(bin)
                .args([
                    "render", "--scene", scene, "--width", "64", "--height", "36", "--voxels",
                    "32", "--quiet",
                ])
                .args(["--backend", backend, "--out", out.to_str().unwrap()])
                .status()
                .unwrap();
            assert!(status.success(), "{scene} {backend}");
            files.push(std::fs::read(out).unwrap());
        }
        assert!(files[0] == files[1], "{scene}: the CPU and GPU PNGs differ");
    }
}

/// `conetrace verify` lists every stage it compared and says they are identical.
#[test]
fn gpu_cli_verify_reports_every_stage() {
    gpu();
    let dir = common::scratch_dir("cli-verify");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_conetrace"))
        .args([
            "verify", "--scene", "glass", "--width", "64", "--height", "36",
        ])
        .args(["--voxels", "32", "--out-dir", dir.to_str().unwrap()])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for level in 0..=5 {
        assert!(
            stdout.contains(&format!("voxels level {level} ")),
            "{stdout}"
        );
    }
    for stage in ["G-buffer depth", "G-buffer normal", "image"] {
        let line = stdout.lines().find(|l| l.starts_with(stage)).unwrap_or("");
        assert!(line.ends_with("identical"), "{stage}: {stdout}");
    }
    assert!(
        stdout.contains("identical: every byte of every stage"),
        "{stdout}"
    );
}

/// The harness itself: one perturbed voxel or pixel is reported exactly.
#[test]
fn the_harness_reports_a_single_difference_exactly() {
    let prep = small(
        "cornell",
        32,
        20,
        &Settings {
            resolution: 16,
            ..Settings::default()
        },
    );
    let cpu = render(&prep);
    let mut grid = cpu.grid.clone();
    let i = 5 + 16 * (6 + 16 * 7);
    grid.levels[0][i] ^= 0x0000_0100;
    let report = compare_grids(&cpu.grid, &grid);
    assert_eq!(report.0.len(), 1, "{report}");
    let m = &report.0[0];
    assert_eq!(
        (m.stage.as_str(), m.count, m.first, m.location.as_str()),
        ("voxels level 0", 1, i, "voxel (5, 6, 7)")
    );
    assert_ne!(m.expected, m.actual);

    let mut image = cpu.image.clone();
    image[3 * 32 + 17] ^= 1;
    let report = compare_images(&cpu.image, &image, 32);
    assert_eq!(report.0.len(), 1);
    assert_eq!(
        (report.0[0].count, report.0[0].location.as_str()),
        (1, "pixel (17, 3)")
    );
    let diff = difference_image(&cpu.image, &image);
    assert_eq!(diff.iter().filter(|&&p| p != 0xff00_0000).count(), 1);

    let mut gbuffer = cpu.gbuffer.clone();
    gbuffer.normal[40][1] += 1;
    let report = compare_gbuffers(&cpu.gbuffer, &gbuffer);
    assert_eq!(
        (
            report.0.len(),
            report.0[0].stage.as_str(),
            report.0[0].location.as_str()
        ),
        (1, "G-buffer normal", "pixel (8, 1)")
    );

    // What `conetrace verify` prints and writes for that image.
    let pixels = cpu.image.len();
    let v = Verification {
        report: compare_images(&cpu.image, &image, 32),
        compared: vec![("G-buffer depth".into(), pixels), ("image".into(), pixels)],
        cpu,
        gpu_image: image,
    };
    let lines = v.lines();
    assert!(lines[0].ends_with("identical"), "{lines:?}");
    assert!(
        lines[1].starts_with("image") && lines[1].contains("1 differ; first at pixel (17, 3)"),
        "{lines:?}"
    );
    let dir = common::scratch_dir("harness-pictures");
    let diff = v.write_pictures(&dir, "one-pixel").unwrap();
    assert!(diff.is_file() && dir.join("one-pixel-cpu.png").is_file());
    assert!(dir.join("one-pixel-gpu.png").is_file());
}

mod soups {
    //! Random triangle soups, materials, lights and cameras.

    use super::*;
    use conetrace::shared::{Camera, Material, Mesh, PointLight, Scene};
    use glam::Vec3;
    use proptest::prelude::*;

    /// A triangle: large, tiny, a thin sliver, axis-aligned or edge-on to an axis.
    fn triangle() -> impl Strategy<Value = [Vec3; 3]> {
        let point =
            || (-1.2f32..1.2, -1.2f32..1.2, -1.2f32..1.2).prop_map(|(x, y, z)| Vec3::new(x, y, z));
        (point(), point(), point(), 0u8..5, 0.001f32..0.05).prop_map(
            |(a, b, c, kind, s)| match kind {
                0 => [a, b, c],
                1 => [a, a + (b - a) * s, a + (c - a) * s],
                2 => [a, b, a + (b - a) * 0.5 + (c - a) * s * 0.1],
                3 => [a, Vec3::new(b.x, a.y, b.z), Vec3::new(c.x, a.y, c.z)],
                _ => [a, Vec3::new(a.x, b.y, b.z), Vec3::new(a.x, c.y, a.z)],
            },
        )
    }

    fn material() -> impl Strategy<Value = Material> {
        (
            0.0f32..1.0,
            0.0f32..1.0,
            0.0f32..1.0,
            0.0f32..1.0,
            0.0f32..2.0,
            0.0f32..1.0,
            1.0f32..2.5,
        )
            .prop_map(|(d, s, rough, t, e, hue, ior)| Material {
                diffuse_color: [d, hue, 1.0 - d],
                specular_reflectivity: s,
                specular_diffusion: rough,
                transparency: if t > 0.7 { t } else { 0.0 },
                emissivity: if e > 1.5 { e - 1.5 } else { 0.0 },
                refractive_index: ior,
                ..Material::default()
            })
    }

    fn soup() -> impl Strategy<Value = Scene> {
        (
            prop::collection::vec((triangle(), 0usize..3), 1..40),
            prop::collection::vec(material(), 3),
            prop::collection::vec(
                (-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0, 0.2f32..3.0),
                0..3,
            ),
            (-3.0f32..3.0, -3.0f32..3.0, 2.0f32..4.0, 20.0f32..90.0),
        )
            .prop_map(|(tris, materials, lights, (ex, ey, ez, fov))| Scene {
                name: "soup".into(),
                meshes: tris
                    .into_iter()
                    .map(|(t, m)| {
                        let n = (t[1] - t[0]).cross(t[2] - t[0]).normalize_or(Vec3::Y);
                        Mesh {
                            name: "tri".into(),
                            positions: t.to_vec(),
                            normals: vec![n; 3],
                            indices: vec![0, 1, 2],
                            material: m,
                        }
                    })
                    .collect(),
                materials,
                lights: lights
                    .into_iter()
                    .map(|(x, y, z, i)| PointLight {
                        position: [x, y, z],
                        color: [1.0, 0.9, 0.8],
                        intensity: i,
                    })
                    .collect(),
                camera: Camera {
                    eye: [ex, ey, ez],
                    target: [0.0, 0.0, 0.0],
                    up: [0.0, 1.0, 0.0],
                    fov_deg: fov,
                    width: 36,
                    height: 28,
                },
                volume: None,
                moving_meshes: vec![],
            })
    }

    proptest! {
        #![proptest_config(ProptestConfig {
            cases: case_count(),
            failure_persistence: Some(Box::new(proptest::test_runner::FileFailurePersistence::Direct(
                "tests/proptest-regressions/differential.txt",
            ))),
            ..ProptestConfig::default()
        })]
        #[test]
        fn gpu_random_soups_match(scene in soup(), conservative in any::<bool>(), big in any::<bool>()) {
            let settings = Settings {
                resolution: if big { 32 } else { 16 },
                voxelize: if conservative { VoxelizeMode::Conservative } else { VoxelizeMode::Surface },
                ..Settings::default()
            };
            // Soups whose every triangle is degenerate are rejected by prepare; nothing to compare.
            if let Ok(prep) = conetrace::shared::prepare(&scene, &settings) {
                let report = differential("soup", &prep);
                prop_assert!(report.is_match(), "{}", report);
            }
        }
    }

    /// Cases per run: 24 (each renders on both backends), or `PROPTEST_CASES` when set.
    fn case_count() -> u32 {
        std::env::var("PROPTEST_CASES")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(24)
    }
}

/// The frames of an animation (an object and a light moving, the volume shared by all
/// frames) are the same on both backends when each voxelizes only the moving triangles on top
/// of the still ones' kept sums: every voxel and the image. On its own renderer, the first
/// frame makes the still sums in a second submission; later frames allocate nothing and
/// submit once.
#[test]
fn gpu_animated_frames_match() {
    use conetrace::animate::{FrameRenderer, Frames};
    use conetrace::overrides::Overrides;
    let example = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/animation.toml");
    // Two bounces and four samples: each bounce's injection on top of the kept still sums.
    let overrides = Overrides {
        width: Some(64),
        height: Some(36),
        voxels: Some(32),
        bounces: Some(2),
        samples_per_pixel: Some(4),
        ..Overrides::default()
    };
    let frames = Frames::new(example.to_str().unwrap(), &overrides, Some(3), None).unwrap();
    let mut cpu = FrameRenderer::Cpu {
        pool: rayon::ThreadPoolBuilder::new().build().unwrap(),
        still: None,
    };
    let own = GpuRenderer::new().unwrap();
    for (i, &t) in frames.times.iter().enumerate() {
        let name = format!("animation at {t} s");
        let prep = frames.prepare(t).unwrap();
        assert_identical(&name, &prep);
        let from_cpu = cpu.render(&frames, t).unwrap().image;
        let moving = own
            .render_moving(
                &prep,
                Readback {
                    grid: true,
                    ..Readback::default()
                },
            )
            .unwrap();
        let c = moving.counters;
        if i == 0 {
            assert_eq!(c.submissions, 2, "{c:?}");
        } else {
            assert_eq!((c.allocations, c.submissions), (0, 1), "{c:?}");
        }
        let full = render(&prep);
        let grids = compare_grids(&full.grid, moving.grid.as_ref().unwrap());
        assert!(grids.is_match(), "{name}:\n{grids}");
        assert!(from_cpu == moving.image, "{name}: images differ");
        assert!(full.image == moving.image, "{name}: images differ");
    }
}
