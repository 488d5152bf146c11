//! The pure-Rust CPU reference of every conetrace kernel: integer arithmetic only (see
//! `conetrace_shared::fixed`), parallel with rayon, identical bytes for any thread count.
//!
//! One module per [`Stage`], named after it, each the twin of `gpu/shader/<stage>.wgsl`:
//! [`voxelize`] → [`inject`] → [`mips`] → [`visibility`] → [`shade`]. The helpers they share
//! have twins of the same stem too: [`fragments`] (which voxels a triangle covers), [`light`]
//! (Blinn-Phong of a point light), [`footprints`] (which cone samples can be skipped),
//! [`empty_space`] (where a narrow cone may pass without sampling), [`sampler`] (one sample of a cone), [`cone`] (cone marching), [`shadow_rays`] (a point light's shadow
//! against the triangles). The path tracer that gives the ground truth (floating
//! point: the yardstick, not part of the bit-exact pipeline) is the module tree [`truth`].

// Kernels are written with index loops and explicit checks so that they read the same as
// their WGSL twins, which have neither iterators nor checked arithmetic.
#![allow(clippy::needless_range_loop, clippy::manual_checked_ops)]

pub mod grid;
pub mod fragments;
pub mod voxelize;
pub mod light;
pub mod caustics;
pub mod inject;
pub mod mips;
pub mod visibility;
pub mod footprints;
pub mod empty_space;
pub mod sampler;
pub mod cone;
pub mod contact;
pub mod shadow_rays;
pub mod traced_grid;
pub mod diffuse_blends;
pub mod shade;
pub mod truth;

use std::time::Instant;

use conetrace_shared::samples::sample_points;
use conetrace_shared::types::{flags, FrameParams, RasterTriangle};
use conetrace_shared::{Prepared, Stage, StageTimes};
use visibility::LayerOf;

pub use grid::VoxelGrid;
pub use visibility::{GBuffer, Layer};
pub use voxelize::StaticCoverage;

/// A rendered frame with its intermediate products.
#[derive(Clone, Debug)]
pub struct Frame {
    pub width: u32,
    pub height: u32,
    /// Row-major RGBA8, red in the low byte.
    pub image: Vec<u32>,
    pub grid: VoxelGrid,
    /// The G-buffer of the frame's last sample point (its only one, unless supersampled).
    pub gbuffer: GBuffer,
    pub timings: StageTimes,
}

/// Voxelization, injection and mips: the voxel grid of a prepared frame (the one its diffuse
/// cones read), by the fast path.
pub fn build_grid(prep: &Prepared, timings: &mut StageTimes) -> VoxelGrid {
    grid_by(prep, None, timings, Path::FAST, false).0
}

/// A rasterization of one layer at one sample point.
type Rasterizer = fn(&[RasterTriangle], &FrameParams, [i32; 2], LayerOf<'_>) -> GBuffer;
/// The mips of a level 0 (`resolution`, anisotropic or not, with level 0's sides or without).
type MipBuilder = fn(Vec<u64>, u32, bool, Option<&[u32]>) -> Vec<Vec<u64>>;
/// The shading of a frame's grid, made once and used for every sample point.
type MakeShader = for<'a> fn(&'a Prepared, &'a VoxelGrid) -> shade::Shader<'a>;

/// The stage functions a frame runs: the fast paths or the WGSL kernels' plain twins.
#[derive(Clone, Copy)]
struct Path {
    inject: fn(&Prepared, &voxelize::Coverage, Option<&VoxelGrid>, u32) -> Vec<u64>,
    mips: MipBuilder,
    rasterize: Rasterizer,
    shader: MakeShader,
}

impl Path {
    const FAST: Path = Path {
        inject: inject::radiance_pass,
        mips: mips::build_mips_with,
        rasterize: visibility::rasterize,
        shader: shade::Shader::fast,
    };
    const TWIN: Path = Path {
        inject: inject::radiance_pass_twin,
        mips: mips::build_mips_twin,
        rasterize: visibility::rasterize_twin,
        shader: shade::Shader::twin,
    };
}

/// The grid the diffuse cones read and, with `extra`, the grid of one bounce more that the
/// other cones read. `still`: the sums of the triangles that do not move, when only the moving
/// ones are voxelized again (an animation's frames). Injection and mips run once per pass
/// (`Prepared::inject_passes`: the emitters' light alone first where there are emitters, then
/// one per bounce), each pass after the first gathering from the grid of the one before.
fn grid_by(
    prep: &Prepared,
    still: Option<&StaticCoverage>,
    timings: &mut StageTimes,
    path: Path,
    extra: bool,
) -> (VoxelGrid, Option<VoxelGrid>) {
    let coverage = timings.time(Stage::Voxelize, || match still {
        Some(still) => voxelize::coverage_pass_from(prep, still),
        None => voxelize::coverage_pass(prep),
    });
    let p = &prep.params;
    let anisotropic = p.has(flags::ANISOTROPIC);
    // Level 0's sides, which the mips and the cones read, when one-sided.
    let sides = match p.has(flags::ONE_SIDED) {
        true => coverage.normals.clone(),
        false => Vec::new(),
    };
    let (mut before, mut grid): (Option<VoxelGrid>, Option<VoxelGrid>) = (None, None);
    for pass in 0..prep.bounce_passes() + extra as u32 {
        let bounce = pass + 1 - prep.first_bounce_pass();
        let level0 = timings.time(Stage::Inject, || {
            (path.inject)(prep, &coverage, grid.as_ref(), bounce)
        });
        let levels = timings.time(Stage::Mips, || {
            let sides = Some(sides.as_slice()).filter(|s| !s.is_empty());
            (path.mips)(level0, p.resolution, anisotropic, sides)
        });
        let next = VoxelGrid {
            resolution: p.resolution,
            anisotropic,
            levels,
            sides: sides.clone(),
        };
        before = grid.replace(next);
    }
    let last = grid.expect("every frame has a bounce");
    match extra {
        true => (before.expect("the extra bounce follows one"), Some(last)),
        false => (last, None),
    }
}

/// Renders a prepared frame on the CPU by the fast path, in the current rayon thread pool.
pub fn render(prep: &Prepared) -> Frame {
    render_by(prep, None, Path::FAST)
}

/// Renders a prepared frame as the WGSL kernels do, stage by stage: the plain twins (the
/// voxelize and inject stages have no other path; mips, visibility and the cone tracer use
/// their `_twin` versions). Slower than [`render`] and byte-equal to it, which the tests hold.
pub fn render_twin(prep: &Prepared) -> Frame {
    render_by(prep, None, Path::TWIN)
}

/// Renders a frame of an animation as [`render`] does, voxelizing only the moving triangles
/// on top of `still` (made once, from any frame: the still triangles are the same in all).
pub fn render_moving(prep: &Prepared, still: &StaticCoverage) -> Frame {
    render_by(prep, Some(still), Path::FAST)
}

fn render_by(prep: &Prepared, still: Option<&StaticCoverage>, path: Path) -> Frame {
    let start = Instant::now();
    let mut timings = StageTimes::default();
    let extra = prep.specular_extra_bounce();
    let (grid, ahead) = grid_by(prep, still, &mut timings, path, extra);
    let p = &prep.params;
    // Visibility and shading once per sample point, into one sum per pixel.
    let mut sums = vec![[0; 3]; (p.width * p.height) as usize];
    let mut gbuffer = None;
    let materials = &prep.materials[..];
    let back_layer = prep.has_back_layer();
    let shader = timings.time(Stage::Shade, || {
        let shader = (path.shader)(prep, &grid);
        match &ahead {
            Some(ahead) => shader.with_ahead(ahead),
            None => shader,
        }
    });
    for point in sample_points(p.samples_per_pixel) {
        let (g, back) = timings.time(Stage::Visibility, || {
            let layer = |l| (path.rasterize)(&prep.raster_triangles, p, point, (l, materials));
            (layer(Layer::Front), back_layer.then(|| layer(Layer::Back)))
        });
        timings.time(Stage::Shade, || {
            shader.add_sample(&g, back.as_ref(), &mut sums)
        });
        gbuffer = Some(g);
    }
    let gbuffer = gbuffer.expect("every frame has a sample");
    let image = timings.time(Stage::Shade, || shade::resolve_samples(prep, &sums));
    timings.total = start.elapsed();
    Frame {
        width: prep.params.width,
        height: prep.params.height,
        image,
        grid,
        gbuffer,
        timings,
    }
}
