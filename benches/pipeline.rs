//! Criterion benchmarks of every stage on the CPU reference and on the GPU port (llvmpipe in CI,
//! a real GPU where there is one). GPU stages are timed from the frame's own stage timings
//! (timestamp queries where the adapter has them), never including device creation.
//!
//! The default matrix is small enough for a laptop; `CONETRACE_BENCH_FULL=1` runs the issue's
//! whole matrix: voxels 32–256, images 640×360 and 1280×720, 1k–1M triangles.

use std::time::Duration;

use criterion::measurement::WallTime;
use criterion::{criterion_group, criterion_main, BenchmarkGroup, BenchmarkId, Criterion};

use conetrace::bench::{row_name, row_time, rows, with_triangles};
use conetrace::gpu::{GpuRenderer, Readback};
use conetrace::reference::{inject, mips, render, shade, visibility, voxelize};
use conetrace::shared::samples::PIXEL_CENTRE;
use conetrace::shared::types::flags;
use conetrace::shared::Stage;
use conetrace::shared::{builtin_scene, prepare, Prepared, Settings};

fn full() -> bool {
    std::env::var("CONETRACE_BENCH_FULL").is_ok_and(|v| v == "1")
}

fn prepared(resolution: u32, (w, h): (u32, u32), triangles: usize) -> Prepared {
    let mut scene = with_triangles(builtin_scene("cornell").unwrap(), triangles);
    scene.camera.width = w;
    scene.camera.height = h;
    prepare(
        &scene,
        &Settings {
            resolution,
            ..Settings::default()
        },
    )
    .unwrap()
}

fn cases() -> Vec<(u32, (u32, u32), usize)> {
    if full() {
        let mut v = Vec::new();
        for r in [32, 64, 128, 256] {
            for size in [(640, 360), (1280, 720)] {
                v.push((r, size, 0));
            }
        }
        for t in [1_000, 10_000, 100_000, 1_000_000] {
            v.push((64, (640, 360), t));
        }
        v
    } else {
        vec![
            (32, (320, 180), 0),
            (64, (640, 360), 0),
            (64, (320, 180), 10_000),
        ]
    }
}

fn label(r: u32, (w, h): (u32, u32), t: usize) -> String {
    format!("{r}^3/{w}x{h}/{}tris", t.max(562))
}

/// A benchmark group sized for a 2-core machine: 10 samples in about 3 s each.
fn short_group<'a>(c: &'a mut Criterion, name: &str) -> BenchmarkGroup<'a, WallTime> {
    let mut group = c.benchmark_group(name);
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_millis(500));
    group
}

fn cpu_stages(c: &mut Criterion) {
    let mut group = short_group(c, "cpu");
    for (r, size, t) in cases() {
        let prep = prepared(r, size, t);
        let id = label(r, size, t);
        let coverage = voxelize::coverage_pass(&prep);
        // One inject pass: the first bounce with no grid to gather (a frame with emitters
        // runs the emitters' pass before it, and a later bounce's cones cost more).
        let level0 = inject::radiance_pass(&prep, &coverage, None, 1);
        let anisotropic = prep.params.has(flags::ANISOTROPIC);
        let sides = match prep.params.has(flags::ONE_SIDED) {
            true => coverage.normals.clone(),
            false => Vec::new(),
        };
        let with_sides = Some(sides.as_slice()).filter(|s| !s.is_empty());
        let levels = mips::build_mips_with(level0.clone(), r, anisotropic, with_sides);
        let grid = conetrace::shared::frame::VoxelGrid {
            resolution: r,
            anisotropic,
            levels,
            sides: sides.clone(),
        };
        let front = (visibility::Layer::Front, &prep.materials[..]);
        let gbuffer =
            visibility::rasterize(&prep.raster_triangles, &prep.params, PIXEL_CENTRE, front);
        group.bench_function(BenchmarkId::new(Stage::Voxelize.name(), &id), |b| {
            b.iter(|| voxelize::coverage_pass(&prep))
        });
        group.bench_function(BenchmarkId::new(Stage::Inject.name(), &id), |b| {
            b.iter(|| inject::radiance_pass(&prep, &coverage, None, 1))
        });
        group.bench_function(BenchmarkId::new(Stage::Mips.name(), &id), |b| {
            b.iter(|| mips::build_mips_with(level0.clone(), r, anisotropic, with_sides))
        });
        group.bench_function(BenchmarkId::new(Stage::Visibility.name(), &id), |b| {
            b.iter(|| {
                visibility::rasterize(&prep.raster_triangles, &prep.params, PIXEL_CENTRE, front)
            })
        });
        group.bench_function(BenchmarkId::new(Stage::Shade.name(), &id), |b| {
            b.iter(|| shade::shade_image(&prep, &grid, &gbuffer, None))
        });
        group.bench_function(BenchmarkId::new("frame", &id), |b| b.iter(|| render(&prep)));
    }
    group.finish();
}

/// An animation's voxelization: the room with a 100k-triangle sphere, in which either the
/// small glowing ball (264 triangles) or the big sphere moves, voxelized whole against only
/// the moving triangles on top of the still ones' kept sums (`animate`'s path; the same
/// grid): the cost follows the moving triangles.
fn animation_voxelize(c: &mut Criterion) {
    let mut group = short_group(c, "animation");
    let gpu = GpuRenderer::new().ok();
    for moving in ["light ball", "dense sphere"] {
        let mut scene = with_triangles(builtin_scene("cornell").unwrap(), 100_000);
        scene.moving_meshes = vec![scene
            .meshes
            .iter()
            .position(|m| m.name == moving)
            .expect("the room has the mesh")];
        let prep = prepare(&scene, &Settings::default()).unwrap();
        let moved = prep.voxel_triangles.len() - prep.static_voxel_triangles;
        let id = format!("64^3/{}of{}tris", moved, prep.voxel_triangles.len());
        let still = voxelize::StaticCoverage::new(&prep);
        group.bench_function(BenchmarkId::new("voxelize-all", &id), |b| {
            b.iter(|| voxelize::coverage_pass(&prep))
        });
        group.bench_function(BenchmarkId::new("voxelize-moving", &id), |b| {
            b.iter(|| voxelize::coverage_pass_from(&prep, &still))
        });
        // The GPU's voxelize stage (its timestamps) in a whole frame, each way, at a small
        // image: the shading would take the time, and it is not what is measured.
        let Some(gpu) = &gpu else { continue };
        (scene.camera.width, scene.camera.height) = (64, 36);
        let small = prepare(&scene, &Settings::default()).unwrap();
        for (name, split) in [("gpu-voxelize-all", false), ("gpu-voxelize-moving", true)] {
            group.bench_function(BenchmarkId::new(name, &id), |b| {
                b.iter_custom(|iters| {
                    (0..iters)
                        .map(|_| {
                            let frame = if split {
                                gpu.render_moving(&small, Readback::default())
                            } else {
                                gpu.render(&small, Readback::default())
                            };
                            frame.expect("GPU frame").timings.get(Stage::Voxelize)
                        })
                        .sum()
                })
            });
        }
    }
    group.finish();
}

fn gpu_stages(c: &mut Criterion) {
    let gpu = match GpuRenderer::new() {
        Ok(gpu) => gpu,
        Err(e) => {
            eprintln!("GPU benchmarks skipped: {e}");
            return;
        }
    };
    let mut group = short_group(c, "gpu");
    for (r, size, t) in cases() {
        let prep = prepared(r, size, t);
        let id = label(r, size, t);
        for row in rows() {
            let name = row.map_or("frame", |_| row_name(row));
            group.bench_function(BenchmarkId::new(name, &id), |b| {
                b.iter_custom(|iters| {
                    (0..iters)
                        .map(|_| {
                            let frame = gpu.render(&prep, Readback::default()).expect("GPU frame");
                            row_time(&frame.timings, row)
                        })
                        .sum()
                })
            });
        }
    }
    group.finish();
}

/// Path-tracer samples per second on the default scene, at 1 and 2 threads (one pass = one
/// sample per pixel; throughput is reported in elements = samples).
fn truth_samples(c: &mut Criterion) {
    use conetrace::reference::truth::{PathTracer, TruthSettings};
    let mut scene = builtin_scene("cornell").unwrap();
    scene.camera.width = 160;
    scene.camera.height = 90;
    let tracer = PathTracer::new(&scene).unwrap();
    let settings = TruthSettings::default();
    let mut group = short_group(c, "truth");
    group.throughput(criterion::Throughput::Elements(160 * 90));
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let mut sums = vec![conetrace::reference::truth::PixelSums::default(); 160 * 90];
        group.bench_function(
            BenchmarkId::new("samples", format!("{threads} threads")),
            |b| b.iter(|| pool.install(|| tracer.render_pass(&settings, 0, &mut sums))),
        );
    }
    group.finish();
}

criterion_group!(
    benches,
    cpu_stages,
    animation_voxelize,
    gpu_stages,
    truth_samples
);
criterion_main!(benches);
