//! The `conetrace` command line: argument parsing ([`args`]) and printing ([`commands`],
//! [`truth_commands`]) over the library's functions.

mod args;
mod commands;
mod truth_commands;

use anyhow::{bail, Result};
use clap::Parser;
use conetrace::{say, tell};

use conetrace::gpu::{list_adapters, GpuError};
use conetrace::shared::BUILTIN_SCENES;

use args::{Cli, Command};

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Render { frame, out } => commands::render(frame, out),
        Command::Animate {
            frame,
            frames,
            fps,
            out_dir,
        } => commands::animate(frame, frames, fps, out_dir),
        Command::View {
            frame,
            screenshot,
            exit_after_frames,
        } => commands::view(frame, screenshot, exit_after_frames),
        Command::Voxels {
            frame,
            out_dir,
            levels,
            npy,
        } => commands::voxels(frame, out_dir, levels, npy),
        Command::Verify { frame, out_dir } => commands::verify(frame, out_dir),
        Command::Scenes => {
            for (name, about) in BUILTIN_SCENES {
                say!("{name:<10} {about}");
            }
            Ok(())
        }
        Command::Adapters => {
            let adapters = list_adapters();
            if adapters.is_empty() {
                bail!("{}", GpuError::NoAdapter("no Vulkan adapter".into()));
            }
            for a in adapters {
                say!("{a}");
            }
            Ok(())
        }
        Command::Truth {
            frame,
            truth: t,
            out,
            slices,
            slice,
        } => truth_commands::truth(frame, t, out, (slices, slice)),
        Command::Merge { parts, out, gamma } => truth_commands::merge(parts, out, gamma),
        Command::Compare { against, out_dir } => truth_commands::compare(against, out_dir),
        Command::Sweep {
            against,
            resolutions,
            out_dir,
        } => truth_commands::sweep(against, resolutions, out_dir),
        Command::Export { scene, out } => commands::export(scene, out),
        Command::Bench(args) => commands::bench(args),
    }
}

fn main() -> std::process::ExitCode {
    match run(Cli::parse()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            tell!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
