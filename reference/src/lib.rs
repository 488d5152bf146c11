//! The pure-Rust CPU reference of every conetrace kernel: integer arithmetic only (see
//! `conetrace_shared::fixed`), parallel with rayon, identical bytes for any thread count.
//!
//! Stages, each in its own module: [`voxelize`] (coverage), [`inject`] (direct light into the
//! voxels), [`mips`], [`raster`] (visibility G-buffer), [`cone`] and [`shade`] (cone tracing
//! and composition).

// Kernels are written with index loops and explicit checks so that they read the same as
// their WGSL twins, which have neither iterators nor checked arithmetic.
#![allow(clippy::needless_range_loop, clippy::manual_checked_ops)]

pub mod cone;
pub mod grid;
pub mod inject;
pub mod light;
pub mod mips;
pub mod raster;
pub mod shade;
pub mod truth;
pub mod voxel_view;
pub mod voxelize;

use std::time::{Duration, Instant};

use conetrace_shared::Prepared;

pub use grid::VoxelGrid;
pub use raster::GBuffer;

/// A rendered frame with its intermediate products.
#[derive(Clone, Debug)]
pub struct Frame {
    pub width: u32,
    pub height: u32,
    /// Row-major RGBA8, red in the low byte.
    pub image: Vec<u32>,
    pub grid: VoxelGrid,
    pub gbuffer: GBuffer,
    /// Wall-clock time of each stage, in pipeline order.
    pub timings: Vec<(&'static str, Duration)>,
}

/// Names of the stages, in the order they run.
pub const STAGES: [&str; 6] = [
    "voxelize",
    "inject",
    "mips",
    "visibility",
    "cone trace",
    "total",
];

/// Voxelization, injection and mips: the voxel grid of a prepared frame.
pub fn build_grid(prep: &Prepared, timings: &mut Vec<(&'static str, Duration)>) -> VoxelGrid {
    let t = Instant::now();
    let coverage = inject::coverage_pass(prep);
    timings.push(("voxelize", t.elapsed()));
    let t = Instant::now();
    let level0 = inject::radiance_pass(prep, &coverage);
    timings.push(("inject", t.elapsed()));
    let t = Instant::now();
    let levels = mips::build_mips(level0, prep.params.resolution);
    timings.push(("mips", t.elapsed()));
    VoxelGrid {
        resolution: prep.params.resolution,
        levels,
    }
}

/// Renders a prepared frame on the CPU, in the current rayon thread pool.
pub fn render(prep: &Prepared) -> Frame {
    let start = Instant::now();
    let mut timings = Vec::new();
    let grid = build_grid(prep, &mut timings);
    let t = Instant::now();
    let gbuffer = raster::rasterize(&prep.raster_triangles, &prep.params);
    timings.push(("visibility", t.elapsed()));
    let t = Instant::now();
    let image = shade::shade_image(prep, &grid, &gbuffer);
    timings.push(("cone trace", t.elapsed()));
    timings.push(("total", start.elapsed()));
    Frame {
        width: prep.params.width,
        height: prep.params.height,
        image,
        grid,
        gbuffer,
        timings,
    }
}
