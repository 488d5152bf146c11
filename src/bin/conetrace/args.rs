//! The command line's arguments (clap), and how they turn into the library's inputs.

use conetrace::tell;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::builder::{PossibleValuesParser, TypedValueParser};
use clap::{Args, Parser, Subcommand, ValueEnum};

use conetrace::gpu::{GpuRenderer, Readback};
use conetrace::overrides::{frame_scene, Overrides};
use conetrace::reference;
use conetrace::reference::truth::sampling::Sampler;
use conetrace::reference::truth::{TruthSettings, DEFAULT_MAX_DEPTH};
use conetrace::shared::{prepare, Prepared, Scene, Settings, Toggle, VoxelizeMode};

#[derive(Parser)]
#[command(
    name = "conetrace",
    version,
    about = "Voxel cone tracing global illumination: a bit-exact integer CPU reference, its WGSL GPU port, and a path-traced ground truth"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

/// Most worker threads `--threads` accepts: beyond this, threads cost more than they give on
/// any machine this runs on, and thousands exhaust the process's stack space.
pub const MAX_THREADS: u64 = 512;
/// Most triangles `bench --triangles` pads a scene to (about 1 GB of kernel inputs).
pub const MAX_BENCH_TRIANGLES: u64 = 4_000_000;

#[derive(Subcommand)]
pub enum Command {
    /// Render a scene to a PNG.
    #[command(allow_negative_numbers = true, args_override_self = true)]
    Render {
        #[command(flatten)]
        frame: FrameArgs,
        /// Output PNG.
        #[arg(long, default_value = "out.png")]
        out: PathBuf,
    },
    /// Render every frame of a scene file's `[animation]`: numbered PNGs, an animated PNG,
    /// the frame times and how much each frame differs from the one before.
    #[command(allow_negative_numbers = true, args_override_self = true)]
    Animate {
        #[command(flatten)]
        frame: FrameArgs,
        /// Frames spread over the animation's duration (default: its duration × fps).
        #[arg(long, conflicts_with = "fps", value_parser = clap::value_parser!(u32).range(1..=100_000))]
        frames: Option<u32>,
        /// Frames per second (default: the file's `fps`, else 24).
        #[arg(long)]
        fps: Option<f32>,
        /// Folder for `frame_0000.png`…, `animation.png` and `frames.csv`.
        #[arg(long, default_value = "animation")]
        out_dir: PathBuf,
    },
    /// Open a window and render the scene live (see the README for the keys).
    #[command(allow_negative_numbers = true, args_override_self = true)]
    View {
        #[command(flatten)]
        frame: FrameArgs,
        /// Save the last frame, as presented in the window, to this PNG.
        #[arg(long)]
        screenshot: Option<PathBuf>,
        /// Close the window after this many frames.
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
        exit_after_frames: Option<u32>,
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
        /// Also write level 0 as a NumPy array `a[z, y, x, c]` of `uint16` `Q12` values (4096 is
        /// 1.0; `c`: premultiplied red, green, blue, then opacity), and print the volume's world-space minimum corner and size.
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
        /// Output EXR (a PNG is written beside it; with `--slices`, a part for `merge`).
        #[arg(long, default_value = "truth.exr")]
        out: PathBuf,
        /// Split the samples into this many slices, to render on as many machines; each run
        /// renders one (`--slice`) and writes a part, and `conetrace merge` adds the parts up.
        #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=65536))]
        slices: u32,
        /// Which slice this run renders, `0..slices`: sample indices `i` with
        /// `i % slices == slice`.
        #[arg(long, default_value_t = 0)]
        slice: u32,
    },
    /// Add up truth parts (from `truth --slices K --slice I`) into one truth: with all K parts,
    /// the very truth one run of the same samples writes.
    Merge {
        /// The part EXRs, any order.
        #[arg(required = true)]
        parts: Vec<PathBuf>,
        /// Output EXR (a PNG and the standard error are written beside it).
        #[arg(long, default_value = "truth.exr")]
        out: PathBuf,
        /// Display gamma of the PNG.
        #[arg(long, default_value_t = 2.2)]
        gamma: f32,
    },
    /// Render with VCT and compare with the truth: metrics and a report folder with index.html.
    #[command(allow_negative_numbers = true, args_override_self = true)]
    Compare {
        #[command(flatten)]
        against: AgainstTruth,
        #[arg(long, default_value = "report")]
        out_dir: PathBuf,
    },
    /// VCT error against one truth image over voxel resolutions (table, JSON and plot).
    #[command(allow_negative_numbers = true, args_override_self = true)]
    Sweep {
        #[command(flatten)]
        against: AgainstTruth,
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
    Bench(BenchArgs),
}

/// `conetrace bench`'s options.
#[derive(Args)]
pub struct BenchArgs {
    /// A built-in scene or a TOML scene file.
    #[arg(long, default_value = "cornell")]
    pub scene: String,
    /// Voxel resolutions.
    #[arg(long, value_delimiter = ',', default_value = "64")]
    pub voxels: Vec<u32>,
    /// Image sizes, `WxH`.
    #[arg(long, value_delimiter = ',', default_value = "1280x720", value_parser = parse_size)]
    pub size: Vec<(u32, u32)>,
    /// Pad the scene with a subdivided sphere to about this many triangles (repeatable),
    /// 1..=4000000.
    #[arg(long, value_delimiter = ',', value_parser = clap::value_parser!(u64).range(1..=MAX_BENCH_TRIANGLES))]
    pub triangles: Vec<u64>,
    /// Timed runs per backend and case (after one warm-up run), at least 1. GPU frames
    /// after the warm-up reuse its buffers and bind groups: `--frames` says so.
    #[arg(long, visible_alias = "frames", default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..))]
    pub runs: u32,
    /// `cpu` times only the reference, `gpu` requires an adapter, `auto` uses one if present.
    #[arg(long, value_enum, default_value = "auto")]
    pub backend: Backend,
    /// Where to write the results as JSON.
    #[arg(long, default_value = "bench.json")]
    pub json: PathBuf,
    /// Worker threads of the CPU reference, 1..=512 (default: one per core).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=MAX_THREADS))]
    pub threads: Option<u64>,
    /// A TOML file of `Settings` fields that override the scene's, as `render --settings`
    /// (`--voxels` still sets the resolution); its path goes into the JSON.
    #[arg(long)]
    pub settings: Option<PathBuf>,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Backend {
    /// The integer CPU reference.
    Cpu,
    /// The WGSL port through wgpu (Vulkan).
    Gpu,
    /// The GPU when an adapter exists, else the CPU.
    Auto,
}

/// A VCT frame and the truth it is measured against: a file, or path-traced now.
#[derive(Args)]
pub struct AgainstTruth {
    #[command(flatten)]
    pub frame: FrameArgs,
    #[command(flatten)]
    pub truth: TruthArgs,
    /// A truth EXR to compare with, instead of rendering one.
    #[arg(long = "truth")]
    pub truth_file: Option<PathBuf>,
}

/// Options of the path tracer.
#[derive(Args)]
pub struct TruthArgs {
    /// Samples per pixel, at least 1.
    #[arg(long, default_value_t = 256, value_parser = clap::value_parser!(u32).range(1..))]
    pub spp: u32,
    /// The most surfaces a path visits, mirror and glass included (they are not bounces).
    #[arg(long, default_value_t = DEFAULT_MAX_DEPTH, value_parser = clap::value_parser!(u32).range(1..=1024))]
    pub max_depth: u32,
    /// Random seed; the image is the same for any thread count.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// How samples draw their numbers: `independent` (PCG32 streams) or `sobol`
    /// (Owen-scrambled Sobol points: less error for the same samples).
    #[arg(long, default_value = "independent")]
    pub sampler: Sampler,
    /// Stop at the first pass boundary after this many seconds and keep what has converged.
    #[arg(long, value_parser = parse_seconds)]
    pub time_limit: Option<std::time::Duration>,
}

/// A positive, finite number of seconds, for `--time-limit`.
pub fn parse_seconds(s: &str) -> Result<std::time::Duration, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 && v <= 1e9 => Ok(std::time::Duration::from_secs_f64(v)),
        _ => Err("expected a positive number of seconds, e.g. 30 or 0.5".into()),
    }
}

#[derive(Args)]
pub struct FrameArgs {
    /// A built-in scene (see `conetrace scenes`) or a TOML scene file.
    #[arg(long, default_value = "cornell")]
    pub scene: String,
    /// Image width in pixels (default: the scene's, 1280 for built-in scenes).
    #[arg(long)]
    pub width: Option<u32>,
    /// Image height in pixels (default: the scene's, 720 for built-in scenes).
    #[arg(long)]
    pub height: Option<u32>,
    /// Voxels per side: a power of two in 16..=512 (default 64).
    #[arg(long)]
    pub voxels: Option<u32>,
    /// Voxelization mode: `conservative` (default) or `surface`.
    #[arg(long)]
    pub voxelize: Option<VoxelizeMode>,
    /// Bounces of indirect light (1: direct light plus one bounce). VCT: 1..=4, default the
    /// `bounces` setting (1); `truth`: default 8, 0 for direct light alone; `compare` and
    /// `sweep` give the truth the VCT's, so that both render one transport.
    #[arg(long)]
    pub bounces: Option<u32>,
    /// Supersampling: 1 (default), 4 or 16 samples per pixel at fixed points, averaged.
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(["1", "4", "16"])
        .map(|s| s.parse::<u32>().expect("a listed count")))]
    pub samples_per_pixel: Option<u32>,
    /// A TOML file of `Settings` fields that override the scene's (see the README).
    #[arg(long)]
    pub settings: Option<PathBuf>,
    /// Switch off lighting terms (repeatable or comma-separated).
    #[arg(long, value_delimiter = ',', value_parser = toggle_parser())]
    pub disable: Vec<Toggle>,
    /// Which backend renders (default: `cpu`; `gpu` for `view`).
    #[arg(long, value_enum)]
    pub backend: Option<Backend>,
    /// Worker threads, 1..=512 (default: one per core).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=MAX_THREADS))]
    pub threads: Option<u64>,
    /// For a scene file with an `[animation]`: the time of the frame, in seconds (default 0).
    #[arg(long)]
    pub time: Option<f32>,
    /// No warnings, progress or stage times: only errors and what the command is for (the
    /// metrics of `compare`, the table of `sweep`).
    #[arg(long)]
    pub quiet: bool,
}

/// `--disable` values: the lighting toggles by name.
pub fn toggle_parser() -> impl TypedValueParser<Value = Toggle> {
    PossibleValuesParser::new(Toggle::ALL.map(Toggle::name))
        .map(|name| Toggle::from_name(&name).expect("a listed toggle"))
}

/// `WxH` as a pair, for `--size`.
pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let parse = || -> Option<(u32, u32)> {
        let (w, h) = s.split_once('x')?;
        Some((w.parse().ok()?, h.parse().ok()?))
    };
    parse().ok_or_else(|| "expected WIDTHxHEIGHT, e.g. 1280x720".into())
}

impl FrameArgs {
    pub fn overrides(&self) -> Overrides {
        Overrides {
            width: self.width,
            height: self.height,
            voxels: self.voxels,
            voxelize: self.voxelize,
            samples_per_pixel: self.samples_per_pixel,
            bounces: self.bounces,
            settings_file: self.settings.clone(),
            disable: self.disable.clone(),
            time: self.time,
        }
    }

    /// The scene and settings with the overrides, its warnings printed (unless `--quiet`).
    pub fn scene(&self, default_size: Option<(u32, u32)>) -> Result<(Scene, Settings)> {
        let (scene, settings, warnings) =
            frame_scene(&self.scene, &self.overrides(), default_size)?;
        if !self.quiet {
            for w in &warnings {
                tell!("warning: {w}");
            }
        }
        Ok((scene, settings))
    }

    /// The scene prepared for the kernels, with a summary of what preparation did.
    pub fn prepare(&self, default_size: Option<(u32, u32)>) -> Result<Prepared> {
        let (scene, settings) = self.scene(default_size)?;
        let prepared = prepare(&scene, &settings)?;
        if !self.quiet {
            let s = &prepared.stats;
            tell!(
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
                tell!(
                    "warning: skipped {} degenerate (zero-area) triangles",
                    s.degenerate_triangles
                );
            }
            if s.clipped_for_voxels > 0 {
                tell!(
                    "note: {} triangles reach far outside the voxel volume and were clipped for voxelization",
                    s.clipped_for_voxels
                );
            }
        }
        Ok(prepared)
    }

    /// `--backend`, the CPU unless given.
    pub fn backend(&self) -> Backend {
        self.backend.unwrap_or(Backend::Cpu)
    }

    pub fn pool(&self) -> Result<rayon::ThreadPool> {
        thread_pool(self.threads)
    }

    /// The VCT image of a prepared frame on the chosen backend.
    pub fn render_vct(&self, prepared: &Prepared) -> Result<Vec<u32>> {
        Ok(match choose_backend(self.backend(), self.quiet)? {
            Some(gpu) => gpu.render(prepared, Readback::default())?.image,
            None => self.pool()?.install(|| reference::render(prepared)).image,
        })
    }
}

/// `truth`'s default bounces: enough for the full light transport of the built-in rooms.
pub const TRUTH_BOUNCES: u32 = 8;

impl TruthArgs {
    /// The path tracer's settings, tracing `bounces`.
    pub fn settings(&self, settings: &Settings, bounces: u32) -> TruthSettings {
        TruthSettings {
            spp: self.spp,
            bounces,
            max_depth: self.max_depth,
            slices: 1,
            slice: 0,
            sampler: self.sampler,
            seed: self.seed,
            background: glam::Vec3::from(settings.background),
        }
    }
}

/// The GPU renderer for `gpu`, or for `auto` when an adapter exists; `None` means the CPU.
pub fn choose_backend(backend: Backend, quiet: bool) -> Result<Option<GpuRenderer>> {
    let gpu = match backend {
        Backend::Cpu => return Ok(None),
        Backend::Gpu => GpuRenderer::new()?,
        Backend::Auto => match GpuRenderer::new() {
            Ok(gpu) => gpu,
            Err(e) => {
                if !quiet {
                    tell!("backend: CPU ({e})");
                }
                return Ok(None);
            }
        },
    };
    if !quiet {
        tell!("backend: GPU, {}", gpu.context.adapter.name);
    }
    Ok(Some(gpu))
}

pub fn thread_pool(threads: Option<u64>) -> Result<rayon::ThreadPool> {
    conetrace::overrides::pool(threads).context("starting the worker threads")
}
