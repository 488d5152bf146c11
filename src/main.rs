//! The `conetrace` command line.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand, ValueEnum};

use conetrace::bench::{
    bench_case, format_case, memory_copy_bandwidth, with_triangles, BenchReport,
};
use conetrace::compare::verify;
use conetrace::gpu::{list_adapters, GpuError, GpuRenderer, Readback};
use conetrace::output::{check_dir, check_file, write_atomic};
use conetrace::reference::truth::{PathTracer, TruthImage, TruthSettings};
use conetrace::reference::{self, voxel_view::voxel_view};
use conetrace::report::{
    check_metric_size, export_scene, metrics, plot, read_truth, write_report, write_truth, Metrics,
};
use conetrace::shared::scene::validate_resolution;
use conetrace::shared::{prepare, Settings, StageTimes, VoxelizeMode, BUILTIN_SCENES};
use conetrace::{load_scene, write_png};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

#[derive(Parser)]
#[command(
    name = "conetrace",
    version,
    about = "Voxel cone tracing global illumination: a bit-exact integer CPU reference, its WGSL GPU port, and a path-traced ground truth"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// Most worker threads `--threads` accepts: beyond this, threads cost more than they give on
/// any machine this runs on, and thousands exhaust the process's stack space.
const MAX_THREADS: u64 = 512;
/// Most triangles `bench --triangles` pads a scene to (about 1 GB of kernel inputs).
const MAX_BENCH_TRIANGLES: u64 = 4_000_000;

#[derive(Subcommand)]
enum Command {
    /// Render a scene to a PNG.
    #[command(allow_negative_numbers = true, args_override_self = true)]
    Render {
        #[command(flatten)]
        frame: FrameArgs,
        /// Output PNG.
        #[arg(long, default_value = "out.png")]
        out: PathBuf,
    },
    /// Pictures of the voxel grid, one per mip level, seen from the camera.
    #[command(allow_negative_numbers = true, args_override_self = true)]
    Voxels {
        #[command(flatten)]
        frame: FrameArgs,
        /// Folder for `level0.png`, `level1.png`, …
        #[arg(long, default_value = "voxels")]
        out_dir: PathBuf,
        /// Only these levels (default: all).
        #[arg(long, value_delimiter = ',')]
        levels: Vec<u32>,
        /// Also write level 0 as a NumPy array `a[z, y, x, c]` of RGBA8 (`c`: red, green,
        /// blue, opacity), and print the volume's world-space minimum corner and size.
        #[arg(long)]
        npy: Option<PathBuf>,
    },
    /// Render on the CPU reference and on the GPU, and compare every voxel of every mip level,
    /// the G-buffer and the image byte for byte; exits with an error when they differ.
    /// (`--backend` is ignored: both always run, and a missing adapter is an error.)
    #[command(allow_negative_numbers = true, args_override_self = true)]
    Verify {
        #[command(flatten)]
        frame: FrameArgs,
        /// Folder for the CPU, GPU and difference pictures when the images differ.
        #[arg(long, default_value = "verify")]
        out_dir: PathBuf,
    },
    /// List the built-in scenes.
    Scenes,
    /// List the Vulkan adapters wgpu finds, with their limits.
    Adapters,
    /// Path-trace the Monte Carlo ground truth: linear EXR plus a PNG with the VCT's gamma.
    #[command(allow_negative_numbers = true, args_override_self = true)]
    Truth {
        #[command(flatten)]
        frame: FrameArgs,
        #[command(flatten)]
        truth: TruthArgs,
        /// Output EXR (a PNG is written beside it).
        #[arg(long, default_value = "truth.exr")]
        out: PathBuf,
    },
    /// Render with VCT and compare with the truth: metrics and a report folder with index.html.
    #[command(allow_negative_numbers = true, args_override_self = true)]
    Compare {
        #[command(flatten)]
        frame: FrameArgs,
        #[command(flatten)]
        truth: TruthArgs,
        /// A truth EXR to compare with, instead of rendering one.
        #[arg(long = "truth")]
        truth_file: Option<PathBuf>,
        #[arg(long, default_value = "report")]
        out_dir: PathBuf,
    },
    /// VCT error against one truth image over voxel resolutions (table, JSON and plot).
    #[command(allow_negative_numbers = true, args_override_self = true)]
    Sweep {
        #[command(flatten)]
        frame: FrameArgs,
        #[command(flatten)]
        truth: TruthArgs,
        /// A truth EXR to compare with, instead of rendering one.
        #[arg(long = "truth")]
        truth_file: Option<PathBuf>,
        /// Voxel resolutions to sweep.
        #[arg(long, value_delimiter = ',', default_value = "16,32,64,128,256")]
        resolutions: Vec<u32>,
        #[arg(long, default_value = "sweep")]
        out_dir: PathBuf,
    },
    /// Write the scene as OBJ + MTL + camera.json, so that other renderers can render it too.
    Export {
        /// A built-in scene or a TOML scene file.
        #[arg(long, default_value = "cornell")]
        scene: String,
        #[arg(long)]
        out: PathBuf,
    },
    /// Time every stage on the CPU and the GPU, several runs each; prints a table and writes JSON.
    #[command(allow_negative_numbers = true, args_override_self = true)]
    Bench {
        /// A built-in scene or a TOML scene file.
        #[arg(long, default_value = "cornell")]
        scene: String,
        /// Voxel resolutions.
        #[arg(long, value_delimiter = ',', default_value = "64")]
        voxels: Vec<u32>,
        /// Image sizes, `WxH`.
        #[arg(long, value_delimiter = ',', default_value = "1280x720")]
        size: Vec<String>,
        /// Pad the scene with a subdivided sphere to about this many triangles (repeatable),
        /// 1..=4000000.
        #[arg(long, value_delimiter = ',', value_parser = clap::value_parser!(u64).range(1..=MAX_BENCH_TRIANGLES))]
        triangles: Vec<u64>,
        /// Timed runs per backend and case (after one warm-up run), at least 1.
        #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..))]
        runs: u32,
        /// `cpu` times only the reference, `gpu` requires an adapter, `auto` uses one if present.
        #[arg(long, value_enum, default_value = "auto")]
        backend: Backend,
        /// Where to write the results as JSON.
        #[arg(long, default_value = "bench.json")]
        json: PathBuf,
        /// Worker threads of the CPU reference, 1..=512 (default: one per core).
        #[arg(long, value_parser = clap::value_parser!(u64).range(1..=MAX_THREADS))]
        threads: Option<u64>,
    },
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Backend {
    /// The integer CPU reference.
    Cpu,
    /// The WGSL port through wgpu (Vulkan).
    Gpu,
    /// The GPU when an adapter exists, else the CPU.
    Auto,
}

/// Options of the path tracer.
#[derive(Args)]
struct TruthArgs {
    /// Samples per pixel, at least 1.
    #[arg(long, default_value_t = 256, value_parser = clap::value_parser!(u32).range(1..))]
    spp: u32,
    /// Indirect bounces (1: direct light plus one bounce, what VCT approximates).
    #[arg(long, default_value_t = 8)]
    bounces: u32,
    /// Random seed; the image is the same for any thread count.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

/// Lighting terms that `--disable` can switch off.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Term {
    Direct,
    IndirectDiffuse,
    IndirectSpecular,
    Shadows,
    Refraction,
    AmbientOcclusion,
    ShadowedInjection,
}

#[derive(Args)]
struct FrameArgs {
    /// A built-in scene (see `conetrace scenes`) or a TOML scene file.
    #[arg(long, default_value = "cornell")]
    scene: String,
    /// Image width in pixels (default: the scene's, 1280 for built-in scenes).
    #[arg(long)]
    width: Option<u32>,
    /// Image height in pixels (default: the scene's, 720 for built-in scenes).
    #[arg(long)]
    height: Option<u32>,
    /// Voxels per side: a power of two in 16..=512 (default 64).
    #[arg(long)]
    voxels: Option<u32>,
    /// Voxelization mode: `surface` (default) or `conservative`.
    #[arg(long)]
    voxelize: Option<VoxelizeMode>,
    /// A TOML file of `Settings` fields that override the scene's (see the README).
    #[arg(long)]
    settings: Option<PathBuf>,
    /// Switch off lighting terms (repeatable or comma-separated).
    #[arg(long, value_enum, value_delimiter = ',')]
    disable: Vec<Term>,
    #[arg(long, value_enum, default_value = "cpu")]
    backend: Backend,
    /// Worker threads, 1..=512 (default: one per core).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=MAX_THREADS))]
    threads: Option<u64>,
    /// Print nothing but errors.
    #[arg(long)]
    quiet: bool,
}

/// A scene with the command line's overrides, prepared for the kernels.
fn prepare_frame(
    args: &FrameArgs,
    default_size: Option<(u32, u32)>,
) -> Result<conetrace::shared::Prepared> {
    let (scene, settings) = frame_scene(args, default_size)?;
    let prepared = prepare(&scene, &settings)?;
    if !args.quiet {
        let s = &prepared.stats;
        eprintln!(
            "scene `{}`: {} triangles, {} lights, {}x{} pixels, {}³ voxels ({:?})",
            scene.name,
            s.input_triangles,
            scene.lights.len(),
            scene.camera.width,
            scene.camera.height,
            settings.resolution,
            settings.voxelize
        );
        if s.degenerate_triangles > 0 {
            eprintln!(
                "warning: skipped {} degenerate (zero-area) triangles",
                s.degenerate_triangles
            );
        }
        if s.clipped_for_voxels > 0 {
            eprintln!(
                "note: {} triangles reach far outside the voxel volume and were clipped for voxelization",
                s.clipped_for_voxels
            );
        }
    }
    Ok(prepared)
}

fn disable_terms(settings: &mut Settings, terms: &[Term]) {
    for term in terms {
        match term {
            Term::Direct => settings.direct = false,
            Term::IndirectDiffuse => settings.indirect_diffuse = false,
            Term::IndirectSpecular => settings.indirect_specular = false,
            Term::Shadows => settings.shadows = false,
            Term::Refraction => settings.refraction = false,
            Term::AmbientOcclusion => settings.ambient_occlusion = false,
            Term::ShadowedInjection => settings.shadowed_injection = false,
        }
    }
}

/// A scene by name or file with its warnings printed (unless `quiet`).
fn load_scene_warn(
    name: &str,
    quiet: bool,
) -> Result<(conetrace::shared::Scene, Option<Settings>)> {
    let loaded = load_scene(name)?;
    if !quiet {
        for w in &loaded.warnings {
            eprintln!("warning: {w}");
        }
    }
    Ok((loaded.scene, loaded.settings))
}

/// The scene and settings of the frame arguments, with the command line's overrides; every
/// caller runs `prepare` on them next, which checks both before any expensive work.
fn frame_scene(
    args: &FrameArgs,
    default_size: Option<(u32, u32)>,
) -> Result<(conetrace::shared::Scene, Settings)> {
    let (mut scene, file_settings) = load_scene_warn(&args.scene, args.quiet)?;
    let mut settings = file_settings.unwrap_or_default();
    if let Some(path) = &args.settings {
        settings = conetrace::shared::scene_file::load_settings_file(path)?;
    }
    if let Some((w, h)) = default_size {
        scene.camera.width = w;
        scene.camera.height = h;
    }
    if let Some(w) = args.width {
        scene.camera.width = w;
    }
    if let Some(h) = args.height {
        scene.camera.height = h;
    }
    if let Some(n) = args.voxels {
        settings.resolution = n;
    }
    if let Some(mode) = args.voxelize {
        settings.voxelize = mode;
    }
    disable_terms(&mut settings, &args.disable);
    Ok((scene, settings))
}

/// Path-traces the truth with a progress bar (samples per second, ETA); Ctrl-C stops after the
/// current pass and keeps what has converged.
fn render_truth_cli(
    scene: &conetrace::shared::Scene,
    settings: &Settings,
    args: &TruthArgs,
    quiet: bool,
) -> Result<TruthImage> {
    let tracer = PathTracer::new(scene)?;
    let truth_settings = TruthSettings {
        spp: args.spp,
        bounces: args.bounces,
        seed: args.seed,
        background: glam::Vec3::from(settings.background),
    };
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    // Only the first handler can be installed; a second truth render in one process reuses it.
    let _ = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst));
    let bar = if quiet {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new(args.spp as u64)
    };
    let pixels = (scene.camera.width * scene.camera.height) as f64;
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} spp, {msg}, ETA {eta} (Ctrl-C keeps what has converged)",
        )
        .expect("a valid template"),
    );
    if !quiet {
        eprintln!(
            "path tracing {}×{} at {} spp, {} bounces (Ctrl-C keeps what has converged)",
            scene.camera.width, scene.camera.height, args.spp, args.bounces
        );
    }
    let start = Instant::now();
    let image = tracer.render(&truth_settings, &|| stop.load(Ordering::SeqCst), &|done| {
        bar.set_position(done as u64);
        let rate = done as f64 * pixels / start.elapsed().as_secs_f64();
        bar.set_message(format!("{:.2} M samples/s", rate / 1e6));
    });
    bar.finish_and_clear();
    if image.spp < args.spp && !quiet {
        eprintln!("stopped after {} of {} spp", image.spp, args.spp);
    }
    Ok(image)
}

/// The VCT image of a prepared frame on the chosen backend.
fn render_vct(prepared: &conetrace::shared::Prepared, args: &FrameArgs) -> Result<Vec<u32>> {
    Ok(match choose_backend(args.backend, args.quiet)? {
        Some(gpu) => gpu.render(prepared, Readback::default())?.image,
        None => {
            thread_pool(args.threads)?
                .install(|| reference::render(prepared))
                .image
        }
    })
}

/// The truth from a file read earlier (see [`read_truth_for`]) or rendered now.
fn load_or_render_truth(
    scene: &conetrace::shared::Scene,
    settings: &Settings,
    file: Option<TruthImage>,
    args: &TruthArgs,
    quiet: bool,
) -> Result<TruthImage> {
    match file {
        Some(truth) => Ok(truth),
        None => render_truth_cli(scene, settings, args, quiet),
    }
}

fn print_metrics(m: &Metrics) {
    println!(
        "RMSE {:.4}  relative MSE {:.4}  PSNR {:.2} dB  SSIM {:.4}  brightness VCT/truth {:.3}",
        m.rmse, m.rel_mse, m.psnr_db, m.ssim, m.brightness_ratio
    );
}

/// Each stage's time, then the host's own steps (the GPU's upload and readback), then the total.
fn print_timings(timings: &StageTimes, host: &[(&str, Duration)]) {
    eprintln!("{:<12} {:>10}", "stage", "ms");
    let stages = timings.stages.iter().map(|(s, d)| (s.name(), *d));
    for (name, d) in stages.chain(host.iter().copied()) {
        eprintln!("{:<12} {:>10.2}", name, d.as_secs_f64() * 1e3);
    }
    if timings.total > Duration::ZERO {
        eprintln!(
            "{:<12} {:>10.2}",
            "total",
            timings.total.as_secs_f64() * 1e3
        );
    }
}

/// The GPU renderer for `gpu`, or for `auto` when an adapter exists; `None` means the CPU.
fn choose_backend(backend: Backend, quiet: bool) -> Result<Option<GpuRenderer>> {
    let gpu = match backend {
        Backend::Cpu => return Ok(None),
        Backend::Gpu => GpuRenderer::new()?,
        Backend::Auto => match GpuRenderer::new() {
            Ok(gpu) => gpu,
            Err(e) => {
                if !quiet {
                    eprintln!("backend: CPU ({e})");
                }
                return Ok(None);
            }
        },
    };
    if !quiet {
        eprintln!("backend: GPU, {}", gpu.context.adapter.name);
    }
    Ok(Some(gpu))
}

/// `WxH` as a pair.
fn parse_size(s: &str) -> Result<(u32, u32)> {
    let parse = || -> Option<(u32, u32)> {
        let (w, h) = s.split_once('x')?;
        Some((w.parse().ok()?, h.parse().ok()?))
    };
    parse().with_context(|| format!("`--size {s}`: expected WIDTHxHEIGHT, e.g. 1280x720"))
}

/// Today's UTC date, `YYYY-MM-DD` (civil-from-days, Howard Hinnant's algorithm).
fn today() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    let z = (secs / 86_400) as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + (m <= 2) as i64;
    format!("{y:04}-{m:02}-{d:02}")
}

fn thread_pool(threads: Option<u64>) -> Result<rayon::ThreadPool> {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        b = b.num_threads(n as usize);
    }
    b.build().context("starting the worker threads")
}

/// Reads a truth EXR for `--truth`, checked against the image size, before any rendering.
fn read_truth_for(path: &Path, scene: &conetrace::shared::Scene) -> Result<TruthImage> {
    let truth = read_truth(path)?;
    if (truth.width, truth.height) != (scene.camera.width, scene.camera.height) {
        bail!(
            "{} is {}x{}, but the VCT image is {}x{}: pass the same --width and --height",
            path.display(),
            truth.width,
            truth.height,
            scene.camera.width,
            scene.camera.height
        );
    }
    Ok(truth)
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Bench {
            scene,
            voxels,
            size,
            triangles,
            runs,
            backend,
            json,
            threads,
        } => {
            // Everything the matrix needs is checked before the first allocation.
            check_file(&json, &["json"], "--json")?;
            let sizes = size
                .iter()
                .map(|s| parse_size(s))
                .collect::<Result<Vec<_>>>()?;
            for &r in &voxels {
                validate_resolution(r).context("--voxels")?;
            }
            let (base, file_settings) = load_scene_warn(&scene, false)?;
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
            let counts: Vec<Option<usize>> = if triangles.is_empty() {
                vec![None]
            } else {
                triangles.into_iter().map(|n| Some(n as usize)).collect()
            };
            let cases = voxels.len() * sizes.len() * counts.len();
            let runs = runs as usize;
            let per_case = (runs + 1) * (1 + gpu.is_some() as usize);
            let bar = indicatif::ProgressBar::new((cases * per_case) as u64);
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{bar:40} {pos}/{len} runs, {elapsed} elapsed, ETA {eta} {msg}",
                )
                .expect("a valid template"),
            );
            let mut report = BenchReport {
                date: today(),
                cpu_threads: pool.current_num_threads(),
                adapter: gpu.as_ref().map(|g| g.context.adapter.to_string()),
                memory_copy_bytes_per_s: pool.install(memory_copy_bandwidth),
                cases: Vec::new(),
            };
            for &resolution in &voxels {
                for &(w, h) in &sizes {
                    for &count in &counts {
                        let mut s = match count {
                            Some(n) => with_triangles(base.clone(), n),
                            None => base.clone(),
                        };
                        s.camera.width = w;
                        s.camera.height = h;
                        let settings = Settings {
                            resolution,
                            ..file_settings.clone().unwrap_or_default()
                        };
                        bar.set_message(format!(
                            "{resolution}³ {w}x{h} {} triangles",
                            s.triangle_count()
                        ));
                        let case = pool.install(|| {
                            bench_case(&s, &settings, gpu.as_ref(), runs, &|| bar.inc(1))
                        })?;
                        bar.suspend(|| println!("{}", format_case(&case)));
                        report.cases.push(case);
                    }
                }
            }
            bar.finish_and_clear();
            println!(
                "memory copy bandwidth (read + written): {:.1} GB/s on {} threads",
                report.memory_copy_bytes_per_s / 1e9,
                report.cpu_threads
            );
            write_atomic(&json, serde_json::to_string_pretty(&report)?.as_bytes())?;
            println!("wrote {}", json.display());
        }
        Command::Truth { frame, truth, out } => {
            check_file(&out, &["exr"], "--out")?;
            let (scene, settings) = frame_scene(&frame, None)?;
            // The deep checks (volume, degenerate-only scenes) before the long render.
            prepare(&scene, &settings)?;
            let pool = thread_pool(frame.threads)?;
            let image =
                pool.install(|| render_truth_cli(&scene, &settings, &truth, frame.quiet))?;
            let png = write_truth(&out, &image, settings.gamma)?;
            if !frame.quiet {
                eprintln!(
                    "wrote {} and {} ({} spp)",
                    out.display(),
                    png.display(),
                    image.spp
                );
            }
        }
        Command::Compare {
            frame,
            truth,
            truth_file,
            out_dir,
        } => {
            check_dir(&out_dir, "--out-dir")?;
            let (scene, settings) = frame_scene(&frame, None)?;
            check_metric_size(scene.camera.width, scene.camera.height)?;
            let prepared = prepare(&scene, &settings)?;
            let file = truth_file
                .as_deref()
                .map(|p| read_truth_for(p, &scene))
                .transpose()?;
            let pool = thread_pool(frame.threads)?;
            let image = pool
                .install(|| load_or_render_truth(&scene, &settings, file, &truth, frame.quiet))?;
            let vct = render_vct(&prepared, &frame)?;
            let m = metrics(&vct, &image, settings.gamma)?;
            print_metrics(&m);
            let notes = format!(
                "Scene <code>{}</code>, {}³ voxels ({:?}), {}×{}; truth with {} bounces.",
                conetrace::report::escape_html(&scene.name),
                settings.resolution,
                settings.voxelize,
                scene.camera.width,
                scene.camera.height,
                truth.bounces
            );
            write_report(
                &out_dir,
                &format!("VCT against path-traced truth: {}", scene.name),
                &vct,
                &image,
                settings.gamma,
                &m,
                &notes,
            )?;
            println!("wrote {}", out_dir.join("index.html").display());
        }
        Command::Sweep {
            frame,
            truth,
            truth_file,
            resolutions,
            out_dir,
        } => {
            check_dir(&out_dir, "--out-dir")?;
            let (scene, settings) = frame_scene(&frame, Some((320, 180)))?;
            check_metric_size(scene.camera.width, scene.camera.height)?;
            for &r in &resolutions {
                validate_resolution(r).context("--resolutions")?;
            }
            // The rest of preparation's checks do not depend on the resolution.
            prepare(&scene, &settings)?;
            let file = truth_file
                .as_deref()
                .map(|p| read_truth_for(p, &scene))
                .transpose()?;
            let pool = thread_pool(frame.threads)?;
            let image = pool
                .install(|| load_or_render_truth(&scene, &settings, file, &truth, frame.quiet))?;
            write_truth(&out_dir.join("truth.exr"), &image, settings.gamma)?;
            println!("| voxels | RMSE | relative MSE | PSNR dB | SSIM | brightness VCT/truth |\n|---:|---:|---:|---:|---:|---:|");
            let mut rows = Vec::new();
            for &r in &resolutions {
                let s = Settings {
                    resolution: r,
                    ..settings.clone()
                };
                let vct = render_vct(&prepare(&scene, &s)?, &frame)?;
                write_png(
                    &out_dir.join(format!("vct{r}.png")),
                    scene.camera.width,
                    scene.camera.height,
                    &vct,
                )?;
                let m = metrics(&vct, &image, settings.gamma)?;
                println!(
                    "| {r} | {:.4} | {:.4} | {:.2} | {:.4} | {:.3} |",
                    m.rmse, m.rel_mse, m.psnr_db, m.ssim, m.brightness_ratio
                );
                rows.push((r, m));
            }
            let rmse: Vec<(f64, f64)> = rows.iter().map(|(r, m)| (*r as f64, m.rmse)).collect();
            let bright: Vec<(f64, f64)> = rows
                .iter()
                .map(|(r, m)| {
                    (
                        *r as f64,
                        m.brightness_ratio * rows[0].1.rmse.max(1e-6)
                            / rows[0].1.brightness_ratio.max(1e-6),
                    )
                })
                .collect();
            write_png(
                &out_dir.join("plot.png"),
                480,
                300,
                &plot(480, 300, &[(0xffd0_3020, rmse), (0xff20_80d0, bright)]),
            )?;
            let json: Vec<serde_json::Value> = rows
                .iter()
                .map(|(r, m)| serde_json::json!({ "voxels": r, "metrics": m }))
                .collect();
            write_atomic(
                &out_dir.join("sweep.json"),
                serde_json::to_string_pretty(&json)?.as_bytes(),
            )?;
            println!("wrote {} (blue: RMSE; orange: brightness ratio, scaled to meet RMSE at the first resolution)", out_dir.join("plot.png").display());
        }
        Command::Export { scene, out } => {
            check_dir(&out, "--out")?;
            let (scene, settings) = load_scene_warn(&scene, false)?;
            // Exactly what `render` would accept: the same scene, settings and volume checks.
            prepare(&scene, &settings.unwrap_or_default())?;
            export_scene(&scene, &out)?;
            println!("wrote {}", out.display());
        }
        Command::Adapters => {
            let adapters = list_adapters();
            if adapters.is_empty() {
                bail!("{}", GpuError::NoAdapter("no Vulkan adapter".into()));
            }
            for a in adapters {
                println!("{a}");
            }
        }
        Command::Verify { frame, out_dir } => {
            check_dir(&out_dir, "--out-dir")?;
            let pool = thread_pool(frame.threads)?;
            let prepared = prepare_frame(&frame, None)?;
            let gpu = GpuRenderer::new()?;
            // The adapter's limits before the CPU reference spends its time and memory.
            gpu.check(&prepared)?;
            let p = &prepared.params;
            println!(
                "CPU reference against {}: {} at {}³, {}×{}",
                gpu.context.adapter.name, frame.scene, p.resolution, p.width, p.height
            );
            let v = pool.install(|| verify(&prepared, &gpu))?;
            for line in v.lines() {
                println!("{line}");
            }
            if !v.report.is_match() {
                if v.images_differ() {
                    let diff = v.write_pictures(&out_dir, &frame.scene.replace('/', "_"))?;
                    println!("pictures: {} (and -cpu.png, -gpu.png)", diff.display());
                }
                bail!(
                    "the GPU differs from the CPU reference in {} of {} stages",
                    v.report.0.len(),
                    v.compared.len()
                );
            }
            println!("identical: every byte of every stage");
        }
        Command::Scenes => {
            for (name, about) in BUILTIN_SCENES {
                println!("{name:<10} {about}");
            }
        }
        Command::Render { frame, out } => {
            check_file(&out, &["png"], "--out")?;
            let pool = thread_pool(frame.threads)?;
            let prepared = prepare_frame(&frame, None)?;
            let (image, timings, host) = match choose_backend(frame.backend, frame.quiet)? {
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
                eprintln!("wrote {}", out.display());
            }
        }
        Command::Voxels {
            frame,
            out_dir,
            levels,
            npy,
        } => {
            check_dir(&out_dir, "--out-dir")?;
            if let Some(path) = &npy {
                check_file(path, &["npy"], "--npy")?;
            }
            let pool = thread_pool(frame.threads)?;
            let prepared = prepare_frame(&frame, Some((640, 360)))?;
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
                write_atomic(path, &voxels_npy(&grid)?)?;
                let v = &prepared.volume;
                println!(
                    "wrote {}: {n}³ voxels, a[z, y, x, c] RGBA8; volume min corner {:?}, size {} (voxel {})",
                    path.display(),
                    v.min_corner().to_array(),
                    v.size,
                    v.voxel_size(),
                    n = grid.resolution,
                );
            }
            let all: Vec<u32> = (0..count).collect();
            let levels = if levels.is_empty() { all } else { levels };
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
                    eprintln!(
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
        }
    }
    Ok(())
}

/// Level 0 of the grid as a `.npy` file: shape `(N, N, N, 4)`, `u8`, C order, so `a[z, y, x]`
/// is the voxel at `x + N·(y + N·z)`, the grid's own layout.
fn voxels_npy(grid: &reference::VoxelGrid) -> Result<Vec<u8>> {
    use npyz::WriterBuilder;
    let n = grid.resolution as u64;
    let mut bytes = Vec::new();
    let mut writer = npyz::WriteOptions::new()
        .default_dtype()
        .shape(&[n, n, n, 4])
        .writer(&mut bytes)
        .begin_nd()?;
    writer.extend(grid.levels[0].iter().flat_map(|v| v.to_le_bytes()))?;
    writer.finish()?;
    Ok(bytes)
}

fn main() -> std::process::ExitCode {
    match run(Cli::parse()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
