//! Every compute pass of a frame, described once: its stage, pipeline, entry point, override
//! constants and what its invocations stand for. The renderer compiles one pipeline per entry
//! and dispatches them in this order.

use conetrace_shared::Stage;

/// What the invocations of a pass stand for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Work {
    /// One per row of the bounding box of a triangle the coverage pass voxelizes this frame
    /// (the voxelization job table of all of them, or in an animation only of the moving
    /// ones: see `plan::Coverage`).
    CoverageRows,
    /// A single invocation.
    Single,
    /// One per fragment of the coverage pass's list, dispatched indirectly: the count is
    /// known only on the GPU.
    Fragments,
    /// One per voxel of level 0.
    Voxels,
    /// One workgroup per 4×4×4 block of a parent level, once per `MIP_LEVELS_PER_PASS`
    /// levels (`mips.wgsl`'s `build_mip`).
    MipParents,
    /// One per span of `RASTER_SPAN` pixels of a pixel row of a raster triangle's bounding box.
    PixelSpans,
    /// One per pixel.
    Pixels,
}

/// How often a pass runs in a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Repeat {
    /// Once: the coverage of the voxelize stage.
    Once,
    /// Once per bounce: injection and the mips; the inject stage's bind group copy `b` binds
    /// bounce `b`.
    PerBounce,
    /// Once per sample point: visibility and shading; their bind group copy `s` binds sample
    /// `s`.
    PerSample,
}

impl Repeat {
    pub fn of(stage: Stage) -> Repeat {
        match stage {
            Stage::Voxelize => Repeat::Once,
            Stage::Inject | Stage::Mips => Repeat::PerBounce,
            Stage::Visibility | Stage::Shade => Repeat::PerSample,
        }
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
    /// Runs only in a frame with a back layer (transparent materials, refraction on).
    pub back_layer: bool,
}

const fn pass(stage: Stage, label: &'static str, entry: &'static str, work: Work) -> PassSpec {
    PassSpec {
        stage,
        label,
        entry,
        constants: &[],
        work,
        back_layer: false,
    }
}

/// A pass of the back layer's rasterization (`visibility.wgsl` with `BACK_LAYER`).
const fn back(
    label: &'static str,
    entry: &'static str,
    constants: &'static [(&'static str, f64)],
    work: Work,
) -> PassSpec {
    PassSpec {
        stage: Stage::Visibility,
        label,
        entry,
        constants,
        work,
        back_layer: true,
    }
}

/// Every pass of a frame, in the order they run within each [`Repeat`]: the coverage once, then
/// injection and mips once per bounce, then visibility and shading once per sample point.
pub const PASSES: [PassSpec; 15] = [
    // The voxelize and inject stages share the resolve's entry point (fragments.wgsl).
    pass(
        Stage::Voxelize,
        "coverage_pass",
        "fragment_pass",
        Work::CoverageRows,
    ),
    pass(
        Stage::Voxelize,
        "fragment_dispatch",
        "fragment_dispatch",
        Work::Single,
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
        "radiance_pass",
        Work::Fragments,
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
        work: Work::PixelSpans,
        back_layer: false,
    },
    PassSpec {
        stage: Stage::Visibility,
        label: "raster_winner",
        entry: "raster_pass",
        constants: &[("WINNER_PASS", 1.0)],
        work: Work::PixelSpans,
        back_layer: false,
    },
    pass(
        Stage::Visibility,
        "resolve_pixels",
        "resolve_pixels",
        Work::Pixels,
    ),
    back("clear_back_pixels", "clear_back_pixels", &[], Work::Pixels),
    back(
        "raster_back_depth",
        "raster_pass",
        &[("WINNER_PASS", 0.0), ("BACK_LAYER", 1.0)],
        Work::PixelSpans,
    ),
    back(
        "raster_back_winner",
        "raster_pass",
        &[("WINNER_PASS", 1.0), ("BACK_LAYER", 1.0)],
        Work::PixelSpans,
    ),
    back(
        "resolve_back_pixels",
        "resolve_pixels",
        &[("BACK_LAYER", 1.0)],
        Work::Pixels,
    ),
    pass(Stage::Shade, "shade_pass", "shade_pass", Work::Pixels),
];
