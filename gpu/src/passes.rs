//! Every compute pass of a frame, described once: its stage, pipeline, entry point, override
//! constants and what its invocations stand for. The renderer compiles one pipeline per entry
//! and dispatches them in this order.

use conetrace_shared::Stage;

use crate::shaders::Depth;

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
    /// One per 32-bit word of the footprint bits of every level (`footprints.wgsl`).
    FootprintWords,
    /// One per block of the empty-space distances (`empty_space.wgsl`).
    EmptyBlocks,
    /// One per `BLEND_RUN` texels of a blended direction's levels above 0 (`shade.wgsl`'s
    /// `blend_levels`).
    BlendTexels,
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
    /// Once per inject pass (`Shape::inject_passes`): injection and the mips; the inject
    /// stage's bind group copy `b` binds pass `b`.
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
    /// Runs only with this way of keeping the nearest triangle (`None`: with either).
    pub depth: Option<Depth>,
    /// Runs only in a frame that traces specular or refraction cones (`Some(true)`), or only
    /// in one that does not (`Some(false)`; `Prepared::has_mirror_cones`).
    pub mirrors: Option<bool>,
}

impl PassSpec {
    /// Whether the pass is one of a renderer that keeps the nearest triangle by `depth`.
    pub fn runs_with(&self, depth: Depth) -> bool {
        self.depth.is_none_or(|d| d == depth)
    }
}

const fn pass(stage: Stage, label: &'static str, entry: &'static str, work: Work) -> PassSpec {
    PassSpec {
        stage,
        label,
        entry,
        constants: &[],
        work,
        back_layer: false,
        depth: None,
        mirrors: None,
    }
}

/// A pass of the visibility stage: of the back layer (`visibility.wgsl` with `BACK_LAYER`)
/// or the front one, kept by `depth` (`None`: either way).
const fn visibility(
    label: &'static str,
    entry: &'static str,
    constants: &'static [(&'static str, f64)],
    work: Work,
    (back_layer, depth): (bool, Option<Depth>),
) -> PassSpec {
    PassSpec {
        stage: Stage::Visibility,
        label,
        entry,
        constants,
        work,
        back_layer,
        depth,
        mirrors: None,
    }
}

/// A pass of the front layer's rasterization, kept by `depth` (`None`: either way).
const fn front(
    label: &'static str,
    entry: &'static str,
    constants: &'static [(&'static str, f64)],
    work: Work,
    depth: Option<Depth>,
) -> PassSpec {
    visibility(label, entry, constants, work, (false, depth))
}

/// A pass of the back layer's rasterization, kept by `depth` (`None`: either way).
const fn back(
    label: &'static str,
    entry: &'static str,
    constants: &'static [(&'static str, f64)],
    work: Work,
    depth: Option<Depth>,
) -> PassSpec {
    visibility(label, entry, constants, work, (true, depth))
}

/// A pass of the empty-space distances along the axis its constants name.
const fn spread_empty(label: &'static str, constants: &'static [(&'static str, f64)]) -> PassSpec {
    PassSpec {
        constants,
        ..pass(Stage::Mips, label, "spread_empty", Work::EmptyBlocks)
    }
}

const PAIRS: Option<Depth> = Some(Depth::Pairs);
const PACKED: Option<Depth> = Some(Depth::Packed);
const BACK: &[(&str, f64)] = &[("BACK_LAYER", 1.0)];

/// Every pass of a frame, in the order they run within each [`Repeat`]: the coverage once, then
/// injection and mips once per bounce, then visibility and shading once per sample point. A
/// renderer runs the visibility passes of its [`Depth`]: four either way.
pub const PASSES: [PassSpec; 26] = [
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
        Stage::Mips,
        "mark_footprints",
        "mark_footprints",
        Work::FootprintWords,
    ),
    pass(Stage::Mips, "mark_empty", "mark_empty", Work::EmptyBlocks),
    spread_empty("spread_empty_x", &[("AXIS", 0.0)]),
    spread_empty("spread_empty_y", &[("AXIS", 1.0)]),
    spread_empty("spread_empty_z", &[("AXIS", 2.0)]),
    front("clear_pixels", "clear_pixels", &[], Work::Pixels, None),
    front(
        "raster_depth",
        "raster_pass",
        &[("WINNER_PASS", 0.0)],
        Work::PixelSpans,
        PAIRS,
    ),
    front(
        "raster_winner",
        "raster_pass",
        &[("WINNER_PASS", 1.0)],
        Work::PixelSpans,
        PAIRS,
    ),
    front(
        "raster_packed",
        "raster_pass",
        &[],
        Work::PixelSpans,
        PACKED,
    ),
    front("unpack_pixels", "unpack_pixels", &[], Work::Pixels, PACKED),
    front("resolve_pixels", "resolve_pixels", &[], Work::Pixels, None),
    back(
        "clear_back_pixels",
        "clear_pixels",
        BACK,
        Work::Pixels,
        None,
    ),
    back(
        "raster_back_depth",
        "raster_pass",
        &[("WINNER_PASS", 0.0), ("BACK_LAYER", 1.0)],
        Work::PixelSpans,
        PAIRS,
    ),
    back(
        "raster_back_winner",
        "raster_pass",
        &[("WINNER_PASS", 1.0), ("BACK_LAYER", 1.0)],
        Work::PixelSpans,
        PAIRS,
    ),
    back(
        "raster_back_packed",
        "raster_pass",
        BACK,
        Work::PixelSpans,
        PACKED,
    ),
    back(
        "unpack_back_pixels",
        "unpack_pixels",
        BACK,
        Work::Pixels,
        PACKED,
    ),
    back(
        "resolve_back_pixels",
        "resolve_pixels",
        BACK,
        Work::Pixels,
        None,
    ),
    pass(
        Stage::Shade,
        "blend_levels",
        "blend_levels",
        Work::BlendTexels,
    ),
    shade("shade_pass", true),
    shade("shade_matte", false),
];

/// The shading pass of a frame that traces specular or refraction cones (`mirrors`), or of
/// one that does not, whose pipeline has no code for them (`shade.wgsl`'s `MIRRORS`).
const fn shade(label: &'static str, mirrors: bool) -> PassSpec {
    PassSpec {
        constants: match mirrors {
            true => &[("MIRRORS", 1.0)],
            false => &[("MIRRORS", 0.0)],
        },
        mirrors: Some(mirrors),
        ..pass(Stage::Shade, label, "shade_pass", Work::Pixels)
    }
}
