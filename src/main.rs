//! The `conetrace` command line.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand, ValueEnum};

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
