//! One function per command: check the inputs, call the library, print what it did. The
//! truth's commands (`truth`, `merge`, `compare`, `sweep`) are in `truth_commands.rs`.

use conetrace::{say, tell};
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};

use conetrace::animate::{write_frames, FrameRenderer, Frames, Run};
use conetrace::bench::{format_case, run_matrix, BenchMatrix};
use conetrace::export::export_scene;
use conetrace::gpu::{GpuRenderer, Readback};
use conetrace::metrics::Metrics;
use conetrace::output::{check_dir, check_file, write_atomic};
use conetrace::overrides::settings_with;
use conetrace::reference;
use conetrace::shared::animation::MAX_FPS;
use conetrace::shared::scene::validate_resolution;
use conetrace::shared::{prepare, Scene, Settings, StageTimes};
use conetrace::view::ViewOptions;
use conetrace::voxel_view::{level0_npy, voxel_view};
use conetrace::{load_scene, write_png};

use crate::args::{choose_backend, thread_pool, Backend, BenchArgs, FrameArgs};

/// A scene by name or file with its warnings printed.
fn load_scene_warn(name: &str) -> Result<(Scene, Option<Settings>)> {
    let loaded = load_scene(name)?;
    for w in &loaded.warnings {
        tell!("warning: {w}");
    }
    Ok((loaded.scene, loaded.settings))
}

pub(crate) fn print_metrics(m: &Metrics) {
    say!(
        "RMSE {:.4}  relative MSE {:.4}  PSNR {:.2} dB  SSIM {:.4}  brightness VCT/truth {:.3} (mean luminance {:.5} / {:.5})",
        m.rmse, m.rel_mse, m.psnr_db, m.ssim, m.brightness_ratio, m.vct_luminance, m.truth_luminance
    );
}

/// Each stage's time, then the host's own steps (the GPU's upload and readback), then the total.
fn print_timings(timings: &StageTimes, host: &[(&str, Duration)]) {
    tell!("{:<12} {:>10}", "stage", "ms");
    let stages = timings.stages.iter().map(|(s, d)| (s.name(), *d));
    for (name, d) in stages.chain(host.iter().copied()) {
        tell!("{:<12} {:>10.2}", name, d.as_secs_f64() * 1e3);
    }
    if timings.total > Duration::ZERO {
        tell!(
            "{:<12} {:>10.2}",
            "total",
            timings.total.as_secs_f64() * 1e3
        );
    }
}

pub fn render(frame: FrameArgs, out: PathBuf) -> Result<()> {
    check_file(&out, &["png"], "--out")?;
    let pool = frame.pool()?;
    let prepared = frame.prepare(None)?;
    let (image, timings, host) = match choose_backend(frame.backend(), frame.quiet)? {
        Some(gpu) => {
            let result = gpu.render(&prepared, Readback::default())?;
            let host = vec![("upload", result.upload), ("readback", result.readback)];
            (result.image, result.timings, host)
        }
        None => {
            let result = pool.install(|| reference::render(&prepared));
            (result.image, result.timings, vec![])
        }
    };
    write_png(&out, prepared.params.width, prepared.params.height, &image)?;
    if !frame.quiet {
        print_timings(&timings, &host);
        tell!("wrote {}", out.display());
    }
    Ok(())
}

pub fn animate(
    frame: FrameArgs,
    frames: Option<u32>,
    fps: Option<f32>,
    out_dir: PathBuf,
) -> Result<()> {
    if frame.time.is_some() {
        bail!("--time picks one frame of `render`; `animate` renders them all");
    }
    if let Some(f) = fps {
        if !(f.is_finite() && f > 0.0 && f <= MAX_FPS) {
            bail!("--fps must be in (0, {MAX_FPS}], got {f}");
        }
    }
    check_dir(&out_dir, "--out-dir")?;
    let animation = Frames::new(&frame.scene, &frame.overrides(), frames, fps)?;
    if !frame.quiet {
        for w in &animation.warnings {
            tell!("warning: {w}");
        }
    }
    // Every frame prepared before any is rendered would cost memory; the first one here
    // checks the scene and the settings before the expensive work, the others as they come.
    let first = animation.prepare(animation.times[0])?;
    let (width, height) = (first.params.width, first.params.height);
    let mut renderer = match choose_backend(frame.backend(), frame.quiet)? {
        Some(gpu) => FrameRenderer::Gpu(Box::new(gpu)),
        None => FrameRenderer::Cpu {
            pool: frame.pool()?,
            still: None,
        },
    };
    let n = animation.times.len();
    if !frame.quiet {
        tell!(
            "animation `{}`: {n} frames at {:.2} fps, {width}x{height} pixels, {}³ voxels, {} of {} triangles moving",
            animation.base.name,
            animation.fps,
            animation.settings.resolution,
            first.voxel_triangles.len() - first.static_voxel_triangles,
            first.voxel_triangles.len(),
        );
    }
    drop(first);
    let bar = if frame.quiet {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new(n as u64)
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} frames, {elapsed} (eta {eta})",
        )
        .expect("a valid template"),
    );
    let Run { times, changes } =
        write_frames(&animation, &mut renderer, (width, height), &out_dir, || {
            bar.inc(1)
        })?;
    bar.finish_and_clear();
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    say!(
        "{n} frames: mean {:.1} ms, p95 {:.1} ms per frame (prepare {:.1} ms)",
        ms(times.mean),
        ms(times.p95),
        ms(times.prepare)
    );
    let stages: Vec<String> = times
        .stages
        .iter()
        .map(|(s, d)| format!("{} {:.1}", s.name(), ms(*d)))
        .collect();
    say!("mean per stage (ms): {}", stages.join(", "));
    if let Some(worst) = changes.iter().map(|c| c.max).max() {
        let mean = changes.iter().map(|c| c.mean).sum::<f64>() / changes.len() as f64;
        say!(
            "frame to frame: mean |change| {mean:.3} of 255, largest {worst} (every pair in frames.csv)"
        );
    }
    if !frame.quiet {
        tell!(
            "wrote {n} frames, animation.png and frames.csv in {}",
            out_dir.display()
        );
        // Frames of an earlier, longer run stay (they are the user's files): say so.
        let older = (n..)
            .take_while(|i| out_dir.join(format!("frame_{i:04}.png")).exists())
            .count();
        if older > 0 {
            tell!(
                "note: {} also holds {older} frame_NNNN.png of an earlier, longer run (from frame_{n:04}.png on), not of this one",
                out_dir.display()
            );
        }
    }
    Ok(())
}

pub fn view(
    frame: FrameArgs,
    screenshot: Option<PathBuf>,
    exit_after_frames: Option<u32>,
) -> Result<()> {
    conetrace::view::view(ViewOptions {
        scene: frame.scene.clone(),
        overrides: frame.overrides(),
        cpu: frame.backend == Some(Backend::Cpu),
        threads: frame.threads,
        screenshot,
        exit_after_frames,
    })
}

pub fn voxels(
    frame: FrameArgs,
    out_dir: PathBuf,
    levels: Vec<u32>,
    npy: Option<PathBuf>,
) -> Result<()> {
    check_dir(&out_dir, "--out-dir")?;
    if let Some(path) = &npy {
        check_file(path, &["npy"], "--npy")?;
    }
    let pool = frame.pool()?;
    let prepared = frame.prepare(Some((640, 360)))?;
    let count = prepared.params.levels;
    if let Some(&level) = levels.iter().find(|&&l| l >= count) {
        bail!(
            "--levels: level {level} does not exist: the grid has levels 0..={}",
            count - 1
        );
    }
    let mut timings = StageTimes::default();
    let grid = pool.install(|| reference::build_grid(&prepared, &mut timings));
    if let Some(path) = &npy {
        write_atomic(path, &level0_npy(&grid)?)?;
        let v = &prepared.volume;
        say!(
            "wrote {}: {n}³ voxels, a[z, y, x, c] uint16 Q12 (4096 = 1.0); volume min corner {:?}, size {} (voxel {})",
            path.display(),
            v.min_corner().to_array(),
            v.size,
            v.voxel_size(),
            n = grid.resolution,
        );
    }
    let levels = if levels.is_empty() {
        (0..count).collect()
    } else {
        levels
    };
    for level in levels {
        let t = Instant::now();
        let pixels = pool.install(|| voxel_view(&prepared, &grid, level));
        let path = out_dir.join(format!("level{level}.png"));
        write_png(
            &path,
            prepared.params.width,
            prepared.params.height,
            &pixels,
        )?;
        if !frame.quiet {
            tell!(
                "level {level}: {}³ voxels, {} occupied, {:.0} ms -> {}",
                grid.side(level as usize),
                grid.occupied(level as usize),
                t.elapsed().as_secs_f64() * 1e3,
                path.display()
            );
        }
    }
    if !frame.quiet {
        print_timings(&timings, &[]);
    }
    Ok(())
}

pub fn verify(frame: FrameArgs, out_dir: PathBuf) -> Result<()> {
    check_dir(&out_dir, "--out-dir")?;
    let pool = frame.pool()?;
    let prepared = frame.prepare(None)?;
    let gpu = GpuRenderer::new()?;
    // The adapter's limits before the CPU reference spends its time and memory.
    gpu.check(&prepared)?;
    let p = &prepared.params;
    say!(
        "CPU reference against {}: {} at {}³, {}×{}",
        gpu.context.adapter.name,
        frame.scene,
        p.resolution,
        p.width,
        p.height
    );
    let v = pool.install(|| conetrace::verify::verify(&prepared, &gpu))?;
    for line in v.lines() {
        say!("{line}");
    }
    if !v.report.is_match() {
        if v.images_differ() {
            let diff = v.write_pictures(&out_dir, &frame.scene.replace('/', "_"))?;
            say!("pictures: {} (and -cpu.png, -gpu.png)", diff.display());
        }
        bail!(
            "the GPU differs from the CPU reference in {} of {} stages",
            v.report.0.len(),
            v.compared.len()
        );
    }
    say!("identical: every byte of every stage");
    Ok(())
}

pub fn bench(args: BenchArgs) -> Result<()> {
    let BenchArgs {
        scene,
        voxels,
        size: sizes,
        triangles,
        runs,
        backend,
        json,
        threads,
        settings: settings_file,
    } = args;
    // Everything the matrix needs is checked before the first allocation.
    check_file(&json, &["json"], "--json")?;
    for &r in &voxels {
        validate_resolution(r).context("--voxels")?;
    }
    let (base, file_settings) = load_scene_warn(&scene)?;
    let settings = settings_with(settings_file.as_deref(), file_settings)?;
    for &(w, h) in &sizes {
        let mut s = base.clone();
        s.camera.width = w;
        s.camera.height = h;
        s.camera
            .validate()
            .with_context(|| format!("--size {w}x{h}"))?;
    }
    let pool = thread_pool(threads)?;
    let gpu = choose_backend(backend, false)?;
    let matrix = BenchMatrix {
        resolutions: voxels,
        sizes,
        triangles: if triangles.is_empty() {
            vec![None]
        } else {
            triangles.into_iter().map(|n| Some(n as usize)).collect()
        },
        runs: runs as usize,
    };
    let per_case = (matrix.runs + 1) * (1 + gpu.is_some() as usize);
    let bar = indicatif::ProgressBar::new((matrix.cases() * per_case) as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} runs, {elapsed} elapsed, ETA {eta} {msg}",
        )
        .expect("a valid template"),
    );
    let mut report = pool.install(|| {
        run_matrix(
            &base,
            &settings,
            &matrix,
            gpu.as_ref(),
            &|label| {
                bar.set_message(label.to_string());
                bar.inc(1)
            },
            &mut |case| bar.suspend(|| say!("{}", format_case(case))),
        )
    })?;
    bar.finish_and_clear();
    report.settings_file = settings_file.map(|p| p.display().to_string());
    say!(
        "memory copy bandwidth (read + written): {:.1} GB/s on {} threads",
        report.memory_copy_bytes_per_s / 1e9,
        report.cpu_threads
    );
    write_atomic(&json, serde_json::to_string_pretty(&report)?.as_bytes())?;
    say!("wrote {}", json.display());
    Ok(())
}

pub fn export(scene: String, out: PathBuf) -> Result<()> {
    check_dir(&out, "--out")?;
    let (scene, settings) = load_scene_warn(&scene)?;
    // Exactly what `render` would accept: the same scene, settings and volume checks.
    prepare(&scene, &settings.unwrap_or_default())?;
    export_scene(&scene, &out)?;
    say!("wrote {}", out.display());
    Ok(())
}
