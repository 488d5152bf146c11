//! `conetrace bench`: the pipeline on both backends, several runs each, stage by stage, with
//! the GPU's speedup over the CPU reference, a throughput per stage and peak memory.

use std::time::{Duration, Instant};

use anyhow::Result;
use glam::Vec3;
use rayon::prelude::*;
use serde::Serialize;

use conetrace_gpu::{GpuRenderer, Readback, TimingSource};
use conetrace_shared::shapes::sphere;
use conetrace_shared::{prepare, Prepared, Scene, Settings, Stage, StageTimes};

/// One stage of one case.
#[derive(Clone, Debug, Serialize)]
pub struct StageRow {
    pub stage: String,
    /// Median milliseconds over the runs.
    pub cpu_ms: Option<f64>,
    pub gpu_ms: Option<f64>,
    /// `cpu_ms / gpu_ms`.
    pub speedup: Option<f64>,
    /// Work units per second on the CPU and on the GPU.
    pub cpu_throughput: Option<f64>,
    pub gpu_throughput: Option<f64>,
    pub unit: String,
}

/// One configuration: a resolution, an image size and a triangle count.
#[derive(Clone, Debug, Serialize)]
pub struct BenchCase {
    pub scene: String,
    pub resolution: u32,
    pub width: u32,
    pub height: u32,
    pub triangles: usize,
    pub runs: usize,
    pub rows: Vec<StageRow>,
    /// Median wall time of the host preparation both backends share (`prepare`: triangles
    /// snapped, materials, the caustics' photons), which no stage row counts.
    pub prepare_ms: f64,
    /// Peak resident memory of this process during the CPU runs (Linux only).
    pub cpu_peak_rss_bytes: Option<u64>,
    pub gpu_buffer_bytes: Option<u64>,
    /// Median host wall time of a whole GPU frame (plan, upload, submission, wait, readback),
    /// in the steady state: every timed frame reuses the warm-up frame's device objects.
    pub gpu_frame_wall_ms: Option<f64>,
    /// What the last steady-state GPU frame did on the device.
    pub gpu_counters: Option<GpuCounters>,
    /// `timestamps` or `wall clock`.
    pub gpu_timing: Option<String>,
    /// Why the GPU did not run this case, if it did not.
    pub gpu_error: Option<String>,
}

/// [`conetrace_gpu::FrameCounters`] for the JSON.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct GpuCounters {
    pub allocations: u32,
    pub submissions: u32,
    pub dispatches: u32,
    pub bytes_uploaded: u64,
    pub bytes_read_back: u64,
}

/// The whole benchmark.
#[derive(Clone, Debug, Serialize)]
pub struct BenchReport {
    pub date: String,
    pub cpu_threads: usize,
    pub adapter: Option<String>,
    /// `memcpy` of 256 MiB, bytes read plus written per second.
    pub memory_copy_bytes_per_s: f64,
    /// The `--settings` file the cases ran with, if any (else the scene's own settings).
    pub settings_file: Option<String>,
    pub cases: Vec<BenchCase>,
}

/// Adds a sphere of about `triangles` triangles to a scene (a subdivided mesh for scaling runs).
pub fn with_triangles(mut scene: Scene, triangles: usize) -> Scene {
    let have = scene.triangle_count();
    if triangles > have {
        // A UV sphere of r rings has about 4r² triangles.
        let rings = (((triangles - have) as f64 / 4.0).sqrt().round() as u32).max(3);
        let material = scene.materials.len();
        scene
            .materials
            .push(conetrace_shared::Material::diffuse([0.7, 0.7, 0.8]));
        scene.meshes.push(sphere(
            "dense sphere",
            Vec3::new(0.1, -0.55, 0.5),
            0.3,
            rings,
            material,
        ));
    }
    scene
}

/// The rows of a bench table: every stage, then the whole frame (`None`).
pub fn rows() -> impl Iterator<Item = Option<Stage>> {
    Stage::ALL.into_iter().map(Some).chain([None])
}

/// The time of a row in a frame's timings.
pub fn row_time(timings: &StageTimes, row: Option<Stage>) -> Duration {
    row.map_or(timings.total, |s| timings.get(s))
}

/// The label of a row.
pub fn row_name(row: Option<Stage>) -> &'static str {
    row.map_or("total", Stage::name)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Peak resident set size since the last reset, from `/proc/self/status`.
fn peak_rss() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

fn reset_peak_rss() {
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}

/// Bytes read plus written per second by `copy_from_slice` of 256 MiB, split over the
/// threads of the current rayon pool.
pub fn memory_copy_bandwidth() -> f64 {
    let n = 64 << 20;
    let src = vec![1u32; n];
    let mut dst = vec![0u32; n];
    // In one chunk per thread of the current pool, as the stages run.
    let chunk = n.div_ceil(rayon::current_num_threads());
    let copy = |dst: &mut [u32], src: &[u32]| {
        dst.par_chunks_mut(chunk)
            .zip(src.par_chunks(chunk))
            .for_each(|(d, s)| d.copy_from_slice(s));
    };
    copy(&mut dst, &src);
    let t = Instant::now();
    for _ in 0..3 {
        copy(&mut dst, std::hint::black_box(&src));
    }
    std::hint::black_box(&dst);
    (3 * 2 * n * 4) as f64 / t.elapsed().as_secs_f64()
}

/// Work done by a stage, in its throughput unit.
fn work(prep: &Prepared, row: Option<Stage>) -> (f64, &'static str) {
    let p = &prep.params;
    let Some(stage) = row else {
        return (1.0, "frames/s");
    };
    match stage {
        Stage::Voxelize | Stage::Inject => (prep.voxel_triangles.len() as f64, "triangles/s"),
        Stage::Mips => {
            // Bytes read (every level but the last) and written (every level but the first).
            let voxels: f64 = (0..p.levels)
                .map(|l| ((p.resolution >> l) as f64).powi(3))
                .sum();
            let level0 = (p.resolution as f64).powi(3);
            ((voxels - 1.0) * 4.0 + (voxels - level0) * 4.0, "bytes/s")
        }
        Stage::Visibility => (prep.raster_triangles.len() as f64, "triangles/s"),
        Stage::Shade => ((p.width * p.height) as f64, "pixels/s"),
    }
}

/// Runs one case; `progress` is told after every run.
pub fn bench_case(
    scene: &Scene,
    settings: &Settings,
    gpu: Option<&GpuRenderer>,
    runs: usize,
    progress: &dyn Fn(),
) -> Result<BenchCase> {
    let start = Instant::now();
    let prep = prepare(scene, settings)?;
    let mut prepares = vec![start.elapsed().as_secs_f64() * 1e3];
    for _ in 1..runs {
        let start = Instant::now();
        prepare(scene, settings)?;
        prepares.push(start.elapsed().as_secs_f64() * 1e3);
    }
    let stages: Vec<Option<Stage>> = rows().collect();
    let mut cpu: Vec<Vec<f64>> = vec![Vec::new(); stages.len()];
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    reset_peak_rss();
    for run in 0..=runs {
        let frame = conetrace_reference::render(&prep);
        if run > 0 {
            for (i, stage) in stages.iter().enumerate() {
                cpu[i].push(ms(row_time(&frame.timings, *stage)));
            }
        }
        progress();
    }
    let cpu_peak_rss_bytes = peak_rss();
    let mut gpu_times: Option<Vec<Vec<f64>>> = None;
    let (mut gpu_buffer_bytes, mut gpu_timing, mut gpu_error) = (None, None, None);
    let (mut walls, mut gpu_counters) = (Vec::new(), None);
    if let Some(gpu) = gpu {
        let mut times = vec![Vec::new(); stages.len()];
        for run in 0..=runs {
            let start = Instant::now();
            match gpu.render(&prep, Readback::default()) {
                Ok(frame) => {
                    if run > 0 {
                        walls.push(ms(start.elapsed()));
                        for (i, stage) in stages.iter().enumerate() {
                            // Without timestamps a frame has its total only.
                            if stage.is_none() || frame.timing_source == TimingSource::Timestamps {
                                times[i].push(ms(row_time(&frame.timings, *stage)));
                            }
                        }
                        let c = frame.counters;
                        gpu_counters = Some(GpuCounters {
                            allocations: c.allocations,
                            submissions: c.submissions,
                            dispatches: c.dispatches,
                            bytes_uploaded: c.bytes_uploaded,
                            bytes_read_back: c.bytes_read_back,
                        });
                    }
                    gpu_buffer_bytes = Some(frame.buffer_bytes);
                    gpu_timing = Some(frame.timing_source.name().to_string());
                }
                Err(e) => {
                    gpu_error = Some(e.to_string());
                    break;
                }
            }
            progress();
        }
        if gpu_error.is_none() {
            gpu_times = Some(times);
        }
    }
    let rows = stages
        .iter()
        .enumerate()
        .map(|(i, stage)| {
            let (amount, unit) = work(&prep, *stage);
            let cpu_ms = median(cpu[i].clone());
            let gpu_ms = gpu_times
                .as_ref()
                .filter(|g| !g[i].is_empty())
                .map(|g| median(g[i].clone()));
            StageRow {
                stage: row_name(*stage).to_string(),
                cpu_ms: Some(cpu_ms),
                gpu_ms,
                speedup: gpu_ms.map(|g| cpu_ms / g),
                cpu_throughput: Some(amount / (cpu_ms / 1e3)),
                gpu_throughput: gpu_ms.map(|g| amount / (g / 1e3)),
                unit: unit.to_string(),
            }
        })
        .collect();
    Ok(BenchCase {
        scene: scene.name.clone(),
        resolution: settings.resolution,
        width: scene.camera.width,
        height: scene.camera.height,
        triangles: prep.voxel_triangles.len(),
        runs,
        rows,
        prepare_ms: median(prepares),
        cpu_peak_rss_bytes,
        gpu_buffer_bytes,
        gpu_frame_wall_ms: (!walls.is_empty()).then(|| median(walls)),
        gpu_counters,
        gpu_timing,
        gpu_error,
    })
}

/// What `conetrace bench` measures: every combination of these.
#[derive(Clone, Debug)]
pub struct BenchMatrix {
    pub resolutions: Vec<u32>,
    pub sizes: Vec<(u32, u32)>,
    /// Triangle counts to pad the scene to; `None` is the scene as it is.
    pub triangles: Vec<Option<usize>>,
    pub runs: usize,
}

impl BenchMatrix {
    pub fn cases(&self) -> usize {
        self.resolutions.len() * self.sizes.len() * self.triangles.len()
    }
}

/// Today's UTC date, `YYYY-MM-DD`.
pub fn today() -> String {
    time::OffsetDateTime::now_utc().date().to_string()
}

/// Runs every case of `matrix` on `base` (with `settings`, the resolution replaced) in the
/// current rayon pool; `progress` is told after every run and `case_done` after every case.
pub fn run_matrix(
    base: &Scene,
    settings: &Settings,
    matrix: &BenchMatrix,
    gpu: Option<&GpuRenderer>,
    progress: &(dyn Fn(&str) + Sync),
    case_done: &mut dyn FnMut(&BenchCase),
) -> Result<BenchReport> {
    let mut report = BenchReport {
        date: today(),
        cpu_threads: rayon::current_num_threads(),
        adapter: gpu.map(|g| g.context.adapter.to_string()),
        memory_copy_bytes_per_s: memory_copy_bandwidth(),
        settings_file: None,
        cases: Vec::new(),
    };
    for &resolution in &matrix.resolutions {
        for &(w, h) in &matrix.sizes {
            for &count in &matrix.triangles {
                let mut s = match count {
                    Some(n) => with_triangles(base.clone(), n),
                    None => base.clone(),
                };
                s.camera.width = w;
                s.camera.height = h;
                let settings = Settings {
                    resolution,
                    ..settings.clone()
                };
                let label = format!("{resolution}³ {w}x{h} {} triangles", s.triangle_count());
                let case = bench_case(&s, &settings, gpu, matrix.runs, &|| progress(&label))?;
                case_done(&case);
                report.cases.push(case);
            }
        }
    }
    Ok(report)
}

/// A number with an SI prefix.
fn si(v: f64) -> String {
    let (scaled, prefix) = if v >= 1e9 {
        (v / 1e9, "G")
    } else if v >= 1e6 {
        (v / 1e6, "M")
    } else if v >= 1e3 {
        (v / 1e3, "k")
    } else {
        (v, "")
    };
    format!("{scaled:.1}{prefix}")
}

/// The table of one case, as Markdown.
pub fn format_case(c: &BenchCase) -> String {
    let opt = |v: Option<f64>, f: &dyn Fn(f64) -> String| v.map(f).unwrap_or_else(|| "-".into());
    let mut out = format!(
        "{} at {}³, {}×{}, {} triangles, median of {} runs{}\n\n",
        c.scene,
        c.resolution,
        c.width,
        c.height,
        c.triangles,
        c.runs,
        c.gpu_timing
            .as_ref()
            .map(|t| format!(", GPU timed by {t}"))
            .unwrap_or_default()
    );
    out.push_str("| stage | CPU ms | GPU ms | GPU/CPU speedup | CPU throughput | GPU throughput |\n|---|---:|---:|---:|---:|---:|\n");
    for r in &c.rows {
        out.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} |\n",
            r.stage,
            opt(r.cpu_ms, &|v| format!("{v:.2}")),
            opt(r.gpu_ms, &|v| format!("{v:.2}")),
            opt(r.speedup, &|v| format!("{v:.2}×")),
            opt(r.cpu_throughput, &|v| format!("{} {}", si(v), r.unit)),
            opt(r.gpu_throughput, &|v| format!("{} {}", si(v), r.unit)),
        ));
    }
    out.push_str(&format!(
        "\nHost preparation (both backends) {:.2} ms",
        c.prepare_ms
    ));
    if let Some(rss) = c.cpu_peak_rss_bytes {
        out.push_str(&format!(
            ", CPU peak RSS {:.1} MiB",
            rss as f64 / (1 << 20) as f64
        ));
    }
    if let Some(b) = c.gpu_buffer_bytes {
        out.push_str(&format!(
            ", GPU buffers {:.1} MiB",
            b as f64 / (1 << 20) as f64
        ));
    }
    if let (Some(wall), Some(k)) = (c.gpu_frame_wall_ms, &c.gpu_counters) {
        out.push_str(&format!(
            "\nGPU steady-state frame: {wall:.2} ms wall; {} allocations, {} submission(s), {} dispatches, {:.1} KiB uploaded, {:.1} KiB read back",
            k.allocations,
            k.submissions,
            k.dispatches,
            k.bytes_uploaded as f64 / 1024.0,
            k.bytes_read_back as f64 / 1024.0
        ));
    }
    if let Some(e) = &c.gpu_error {
        out.push_str(&format!("\nGPU: {e}"));
    }
    out.push('\n');
    out
}
