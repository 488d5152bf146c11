//! Every compute pass of a frame, described once: its stage, pipeline, entry point, override
//! constants and what its invocations stand for. The renderer compiles one pipeline per entry
//! and dispatches them in this order.

use conetrace_shared::Stage;

/// What the invocations of a pass stand for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Work {
    /// One per row of a voxel triangle's bounding box (the voxelization job table).
    VoxelRows,
    /// The same rows, of the triangles the coverage pass voxelizes this frame (all of them,
    /// or in an animation only the moving ones: see `plan::Coverage`).
    CoverageRows,
    /// One per voxel of level 0.
    Voxels,
    /// One per voxel of the parent level, once per mip level.
    MipParents,
    /// One per pixel row of a raster triangle's bounding box.
    PixelRows,
    /// One per pixel.
    Pixels,
}

impl Work {
    /// Whether the pass runs once per sample point of the frame (the visibility and shade
    /// passes; their bind group's copy `i` binds sample `i`).
    pub fn per_sample(self) -> bool {
        matches!(self, Work::PixelRows | Work::Pixels)
    }
}

/// One compute pass of the frame.
pub struct PassSpec {
    pub stage: Stage,
    /// The pipeline's label (entry points with override constants make several pipelines).
    pub label: &'static str,
    pub entry: &'static str,
    pub constants: &'static [(&'static str, f64)],
    pub work: Work,
}

const fn pass(stage: Stage, label: &'static str, entry: &'static str, work: Work) -> PassSpec {
    PassSpec {
        stage,
        label,
        entry,
        constants: &[],
        work,
    }
}

/// Every pass of a frame, in the order they run: those of the grid once, then the per-sample
/// ones once per sample point.
pub const PASSES: [PassSpec; 10] = [
    // The voxelize and inject stages share their entry points (fragments.wgsl).
    pass(
        Stage::Voxelize,
        "coverage_pass",
        "fragment_pass",
        Work::CoverageRows,
    ),
    pass(
        Stage::Voxelize,
        "resolve_opacity",
        "resolve_pass",
        Work::Voxels,
    ),
    pass(
        Stage::Inject,
        "radiance_pass",
        "fragment_pass",
        Work::VoxelRows,
    ),
    pass(
        Stage::Inject,
        "resolve_voxels",
        "resolve_pass",
        Work::Voxels,
    ),
    pass(Stage::Mips, "build_mip", "build_mip", Work::MipParents),
    pass(
        Stage::Visibility,
        "clear_pixels",
        "clear_pixels",
        Work::Pixels,
    ),
    PassSpec {
        stage: Stage::Visibility,
        label: "raster_depth",
        entry: "raster_pass",
        constants: &[("WINNER_PASS", 0.0)],
        work: Work::PixelRows,
    },
    PassSpec {
        stage: Stage::Visibility,
        label: "raster_winner",
        entry: "raster_pass",
        constants: &[("WINNER_PASS", 1.0)],
        work: Work::PixelRows,
    },
    pass(
        Stage::Visibility,
        "resolve_pixels",
        "resolve_pixels",
        Work::Pixels,
    ),
    pass(Stage::Shade, "shade_pass", "shade_pass", Work::Pixels),
];
