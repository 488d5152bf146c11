//! The `conetrace` command line.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand, ValueEnum};

use conetrace::bench::{
    bench_case, format_case, memory_copy_bandwidth, with_triangles, BenchReport,
};
use conetrace::gpu::{list_adapters, GpuError, GpuRenderer, Readback};
use conetrace::reference::{self, voxel_view::voxel_view};
use conetrace::shared::{prepare, Settings, VoxelizeMode, BUILTIN_SCENES};
use conetrace::{load_scene, write_png};

#[derive(Parser)]
#[command(
    name = "conetrace",
    version,
    about = "Voxel cone tracing global illumination: bit-exact integer CPU reference"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene to a PNG.
    Render {
        #[command(flatten)]
        frame: FrameArgs,
        /// Output PNG.
        #[arg(long, default_value = "out.png")]
        out: PathBuf,
    },
    /// Pictures of the voxel grid, one per mip level, seen from the camera.
    Voxels {
        #[command(flatten)]
        frame: FrameArgs,
        /// Folder for `level0.png`, `level1.png`, …
        #[arg(long, default_value = "voxels")]
        out_dir: PathBuf,
        /// Only these levels (default: all).
        #[arg(long, value_delimiter = ',')]
        levels: Vec<u32>,
    },
    /// List the built-in scenes.
    Scenes,
    /// List the Vulkan adapters wgpu finds, with their limits.
    Adapters,
    /// Time every stage on the CPU and the GPU, several runs each; prints a table and writes JSON.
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
        /// Pad the scene with a subdivided sphere to about this many triangles (repeatable).
        #[arg(long, value_delimiter = ',')]
        triangles: Vec<usize>,
        /// Timed runs per backend and case (after one warm-up run).
        #[arg(long, default_value_t = 3)]
        runs: usize,
        /// `cpu` times only the reference, `gpu` requires an adapter, `auto` uses one if present.
        #[arg(long, value_enum, default_value = "auto")]
        backend: Backend,
        /// Where to write the results as JSON.
        #[arg(long, default_value = "bench.json")]
        json: PathBuf,
        /// Worker threads of the CPU reference (default: one per core).
        #[arg(long)]
        threads: Option<usize>,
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
    /// Voxelization mode.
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
    /// Worker threads (default: one per core).
    #[arg(long)]
    threads: Option<usize>,
    /// Print nothing but errors.
    #[arg(long)]
    quiet: bool,
}

/// A scene with the command line's overrides, prepared for the kernels.
fn prepare_frame(
    args: &FrameArgs,
    default_size: Option<(u32, u32)>,
) -> Result<conetrace::shared::Prepared> {
    let (mut scene, file_settings) = load_scene(&args.scene)?;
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

fn print_timings(timings: &[(&str, Duration)]) {
    eprintln!("{:<12} {:>10}", "stage", "ms");
    for (name, d) in timings {
        eprintln!("{:<12} {:>10.2}", name, d.as_secs_f64() * 1e3);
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

fn thread_pool(threads: Option<usize>) -> Result<rayon::ThreadPool> {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        if n == 0 {
            bail!("--threads must be at least 1");
        }
        b = b.num_threads(n);
    }
    b.build().context("starting the worker threads")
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
            let pool = thread_pool(threads)?;
            let gpu = choose_backend(backend, false)?;
            let sizes = size
                .iter()
                .map(|s| parse_size(s))
                .collect::<Result<Vec<_>>>()?;
            let (base, file_settings) = load_scene(&scene)?;
            let counts: Vec<Option<usize>> = if triangles.is_empty() {
                vec![None]
            } else {
                triangles.into_iter().map(Some).collect()
            };
            let cases = voxels.len() * sizes.len() * counts.len();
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
            std::fs::write(&json, serde_json::to_string_pretty(&report)?)
                .with_context(|| format!("writing {}", json.display()))?;
            println!("wrote {}", json.display());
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
        Command::Scenes => {
            for (name, about) in BUILTIN_SCENES {
                println!("{name:<10} {about}");
            }
        }
        Command::Render { frame, out } => {
            let pool = thread_pool(frame.threads)?;
            let prepared = prepare_frame(&frame, None)?;
            let (image, timings) = match choose_backend(frame.backend, frame.quiet)? {
                Some(gpu) => {
                    let result = gpu.render(&prepared, Readback::default())?;
                    (result.image, result.timings)
                }
                None => {
                    let result = pool.install(|| reference::render(&prepared));
                    (result.image, result.timings)
                }
            };
            write_png(&out, prepared.params.width, prepared.params.height, &image)?;
            if !frame.quiet {
                print_timings(&timings);
                eprintln!("wrote {}", out.display());
            }
        }
        Command::Voxels {
            frame,
            out_dir,
            levels,
        } => {
            let pool = thread_pool(frame.threads)?;
            let prepared = prepare_frame(&frame, Some((640, 360)))?;
            let mut timings = Vec::new();
            let grid = pool.install(|| reference::build_grid(&prepared, &mut timings));
            let all: Vec<u32> = (0..grid.levels.len() as u32).collect();
            let levels = if levels.is_empty() { all } else { levels };
            for level in levels {
                if level as usize >= grid.levels.len() {
                    bail!(
                        "level {level} does not exist: the grid has levels 0..={}",
                        grid.levels.len() - 1
                    );
                }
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
                print_timings(&timings);
            }
        }
    }
    Ok(())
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
