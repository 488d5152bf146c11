//! The plan of a frame: every buffer's contents or size and every dispatch's workgroups,
//! checked against the adapter's limits before anything exists on the device.

use conetrace_shared::blend_normals::blend_capacity;
use conetrace_shared::bounds::fragment_bound;
use conetrace_shared::cones::{step_table, step_table_apertures, StepTable};
use conetrace_shared::frame::{empty_blocks, faces, footprint_offsets};
use conetrace_shared::log2::LOG2_FRACTION_WORDS;
use conetrace_shared::types::{flags, DIFFUSE_CONES};
use conetrace_shared::Prepared;

use crate::buffers::{DIFFUSE_GRID, STILL_SUMS};
use crate::error::GpuError;
use crate::jobs::{pixel_spans, voxel_rows, JobTable};
use crate::layout::{
    array, GpuCaustic, GpuFrameParams, GpuLight, GpuMaterial, GpuPixel, GpuRasterTriangle,
    GpuShadowNode, GpuShadowTriangle, GpuVoxelTriangle,
};
use crate::limits::check_sizes;
use crate::passes::Work;
use crate::shaders::{Depth, BLEND_RUN, WORKGROUP_SIZE};

/// The buffers' contents and sizes and the dispatches' workgroups of one frame.
pub struct Plan {
    pub voxels: u64,
    pub pixels: u64,
    /// Sample points per pixel.
    pub samples: u32,
    /// Inject and mips passes (`Prepared::inject_passes`: the emitters' pass, the bounces and
    /// the specular cones' extra bounce).
    pub inject_passes: u32,
    /// Whether the frame rasterizes the back layer (`Prepared::has_back_layer`).
    pub back_layer: bool,
    /// Whether the frame traces specular or refraction cones (`Prepared::has_mirror_cones`).
    pub mirrors: bool,
    /// Whether they read a grid of one bounce more than the diffuse cones'
    /// (`Prepared::specular_extra_bounce`).
    pub extra_bounce: bool,
    pub level_offsets: Vec<u32>,
    pub grid_words: u64,
    /// Each level's first word of footprint bits, then their total (`frame::footprint_offsets`).
    pub footprint_offsets: Vec<u32>,
    pub params: GpuFrameParams,
    pub voxel_triangles: Vec<GpuVoxelTriangle>,
    pub raster_triangles: Vec<GpuRasterTriangle>,
    pub materials: Vec<GpuMaterial>,
    pub lights: Vec<GpuLight>,
    /// The light through glass (`Prepared::caustics`): its samples; the bin table is
    /// uploaded as it is.
    pub caustic_samples: Vec<GpuCaustic>,
    pub caustic_bins_len: usize,
    pub emitter_scales_len: usize,
    /// The shadow rays' hierarchy (`Prepared::shadow_bvh`), one zeroed node and triangle in
    /// a frame without it.
    pub shadow_nodes: Vec<GpuShadowNode>,
    pub shadow_triangles: Vec<GpuShadowTriangle>,
    pub gamma_lut_len: usize,
    /// Every step table's (offset, length), then the tables (`cone.wgsl`'s `cone_steps`).
    pub cone_steps: Vec<[i32; 2]>,
    pub opacity_scale_len: usize,
    pub voxel_table: JobTable,
    /// The coverage pass's rows when it voxelizes only some triangles (`voxel_table`'s rows
    /// of the triangles `coverage` names); `None`: it walks `voxel_table`.
    pub coverage_table: Option<JobTable>,
    pub coverage: Coverage,
    pub raster_table: JobTable,
    /// Every buffer's size, by the name it is bound as.
    pub shape: Shape,
    /// Room in the fragment list: the sum of every triangle's `fragment_bound`, with room to
    /// grow (`room`).
    pub fragment_capacity: u64,
    /// Workgroups of each kind of work; `MipParents` has one entry per mip pass.
    pub coverage_rows: (u32, u32),
    pub voxels_groups: (u32, u32),
    pub mip_parents: Vec<(u32, u32)>,
    pub footprint_groups: (u32, u32),
    /// Blocks of the empty-space distances, and their workgroups.
    pub empty_blocks: u64,
    pub empty_groups: (u32, u32),
    /// Room for the texels of every blended direction's levels, and the workgroups that blend
    /// those of the frame's normals (at least one).
    pub blend_groups: (u32, u32),
    pub blend_texels: u64,
    pub mip_levels_per_pass: u32,
    /// How the visibility stage keeps the nearest triangle: `Packed` has a 64-bit word per
    /// pixel (and per back-layer pixel) besides the two 32-bit ones.
    pub depth: Depth,
    pub pixel_spans: (u32, u32),
    pub pixels_groups: (u32, u32),
}

/// Which voxel triangles the coverage pass voxelizes. An animation keeps the sums of the
/// triangles that do not move (`Prepared::static_voxel_triangles`) on the GPU, made once by a
/// `Still` pass, and each frame voxelizes only the `Moving` ones on top of a copy of them:
/// integer adds, so the same grid as `All`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Coverage {
    All,
    Still,
    Moving,
}

impl Coverage {
    fn covers(self, triangle: usize, still: usize) -> bool {
        match self {
            Coverage::All => true,
            Coverage::Still => triangle < still,
            Coverage::Moving => triangle >= still,
        }
    }
}

/// The byte size of every buffer a plan needs: frames of the same shape reuse one set of
/// buffers and bind groups.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Shape {
    pub sizes: Vec<(&'static str, u64)>,
    pub mip_passes: usize,
    /// Levels each mip pass builds: pass `k` starts from child level `k` times this.
    pub mip_levels_per_pass: u32,
    /// Sample points per pixel: the visibility and shade passes run once for each.
    pub samples: usize,
    /// Inject and mips passes (`Prepared::inject_passes`): the emitters' light alone where
    /// there are emitters, then one per bounce, the extra bounce included.
    pub inject_passes: usize,
    /// Whether the last bounce is the specular cones' extra one: before it, the grid is
    /// copied into `diffuse_rg` / `diffuse_ba`, which the diffuse cones then read.
    pub extra_bounce: bool,
}

impl Shape {
    /// The byte size of the buffer bound as `name`.
    pub fn size(&self, name: &str) -> Option<u64> {
        self.sizes.iter().find(|(n, _)| *n == name).map(|(_, s)| *s)
    }
}

impl Plan {
    /// Elements in each of the shadow rays' buffers: room for the voxel triangles' count, or
    /// one in a frame without shadow rays.
    fn shadow_room(&self) -> usize {
        if self.shadow_triangles.len() > 1 {
            room(self.voxel_triangles.len())
        } else {
            1
        }
    }

    /// The buffers by the WGSL name they are bound as (`voxel_job_starts` and
    /// `pixel_job_starts` are both `job_starts` in WGSL), with their sizes.
    fn buffer_sizes(&self) -> Shape {
        let bytes = |n: usize, each: usize| (n * each) as u64;
        let voxels = self.voxels * 4;
        let mut shape = Shape {
            sizes: vec![
                ("params", size_of::<GpuFrameParams>() as u64),
                (
                    "voxel_triangles",
                    bytes(
                        room(self.voxel_triangles.len()),
                        size_of::<GpuVoxelTriangle>(),
                    ),
                ),
                (
                    "raster_triangles",
                    bytes(
                        room(self.raster_triangles.len()),
                        size_of::<GpuRasterTriangle>(),
                    ),
                ),
                (
                    "materials",
                    bytes(self.materials.len(), size_of::<GpuMaterial>()),
                ),
                ("lights", bytes(self.lights.len(), size_of::<GpuLight>())),
                // A binding is never empty.
                (
                    "caustic_samples",
                    bytes(room(self.caustic_samples.len()), size_of::<GpuCaustic>()),
                ),
                ("caustic_bins", bytes(self.caustic_bins_len.max(4), 4)),
                // Its exact length: `inject.wgsl` reads none from a shorter one.
                ("emitter_scales", bytes(self.emitter_scales_len.max(1), 4)),
                // Room for the hierarchy of as many triangles as the voxel triangles have
                // (a hierarchy has at most one node per triangle: `node_count`).
                (
                    "shadow_nodes",
                    bytes(self.shadow_room(), size_of::<GpuShadowNode>()),
                ),
                (
                    "shadow_triangles",
                    bytes(self.shadow_room(), size_of::<GpuShadowTriangle>()),
                ),
                ("gamma_lut", bytes(self.gamma_lut_len, 4)),
                ("cone_steps", bytes(room(self.cone_steps.len()), 8)),
                ("opacity_scale", bytes(self.opacity_scale_len, 4)),
                ("log2_fractions", bytes(LOG2_FRACTION_WORDS, 4)),
                ("voxel_job_starts", bytes(self.voxel_table.starts.len(), 4)),
                ("pixel_job_starts", bytes(self.raster_table.starts.len(), 4)),
                ("fragments", self.fragment_capacity * 8),
                // The count and the indirect dispatch (voxelize.wgsl).
                ("fragment_count", 16),
                ("counts", voxels),
                ("normal_x", voxels),
                ("normal_y", voxels),
                ("normal_z", voxels),
                ("normals", voxels),
                ("alpha_sums", voxels),
                ("opacity", voxels),
                ("sum_r", voxels),
                ("sum_g", voxels),
                ("sum_b", voxels),
                ("grid_rg", self.grid_words * 4),
                ("grid_ba", self.grid_words * 4),
                // A binding is never empty.
                ("blended", (self.blend_texels * 8).max(16)),
                ("footprints", self.footprint_words() as u64 * 4),
                // Two halves: the passes read one and write the other (`empty_space.wgsl`).
                ("empty_space", 2 * self.empty_blocks * 4),
                ("depth", self.pixels * 4),
                ("winner", self.pixels * 4),
                ("pixels", self.pixels * size_of::<GpuPixel>() as u64),
                // The back layer's, when the frame has one (a binding is never empty).
                ("back_depth", self.layer_bytes(4)),
                ("back_winner", self.layer_bytes(4)),
                (
                    "back_pixels",
                    self.layer_bytes(size_of::<GpuPixel>() as u64),
                ),
                ("image", self.pixels * 4),
                // Three sums per pixel when there are samples to sum (a binding is never empty).
                (
                    "sample_sums",
                    self.pixels * 12 * (self.samples > 1) as u64 + 16,
                ),
            ],
            mip_passes: self.mip_parents.len(),
            mip_levels_per_pass: self.mip_levels_per_pass,
            samples: self.samples as usize,
            inject_passes: self.inject_passes as usize,
            extra_bounce: self.extra_bounce,
        };
        // What the inject stage binds for the sampler's grid of the extra bounce, which it
        // never reads (a binding is never empty).
        shape.sizes.push(("no_ahead", 16));
        // The diffuse cones' grid, kept apart from the extra bounce's.
        if self.extra_bounce {
            for (_, copy) in DIFFUSE_GRID {
                shape.sizes.push((copy, self.grid_words * 4));
            }
        }
        // The packed (depth, triangle) of the one-pass rasterizer.
        if self.depth == Depth::Packed {
            shape.sizes.push(("nearest", self.pixels * 8));
            shape.sizes.push(("farthest", self.layer_bytes(8)));
        }
        // The coverage pass's own table and the still triangles' kept sums, only for the
        // frames of an animation.
        if let Some(table) = &self.coverage_table {
            shape
                .sizes
                .push(("coverage_job_starts", bytes(table.starts.len(), 4)));
            for (sum, kept) in STILL_SUMS {
                let size = shape.size(sum).expect("every kept sum has its buffer");
                shape.sizes.push((kept, size));
            }
        }
        shape
    }

    /// Bytes of a back-layer buffer of `each` bytes per pixel: one pixel's (at least 16)
    /// without a back layer.
    fn layer_bytes(&self, each: u64) -> u64 {
        if self.back_layer {
            self.pixels * each
        } else {
            each.max(16)
        }
    }

    /// The bytes of buffer `name` that a readback copies, `(offset, size)`: the second half
    /// of the empty-space distances (where their last pass leaves them), all of any other.
    pub fn read_range(&self, name: &str, buffer: &wgpu::Buffer) -> (u64, u64) {
        match name {
            "empty_space" => (self.empty_blocks * 4, self.empty_blocks * 4),
            _ => (0, buffer.size()),
        }
    }

    /// Words of footprint bits, of every level.
    pub fn footprint_words(&self) -> u32 {
        *self.footprint_offsets.last().expect("a grid has a level")
    }

    /// The dispatches of a kind of work: one, or one per mip pass.
    pub fn groups(&self, work: Work) -> Vec<Groups> {
        let direct = |g: &(u32, u32)| Groups::Direct(g.0, g.1);
        match work {
            Work::CoverageRows => vec![direct(&self.coverage_rows)],
            Work::Single => vec![Groups::Direct(1, 1)],
            Work::Fragments => vec![Groups::Indirect],
            Work::Voxels => vec![direct(&self.voxels_groups)],
            Work::MipParents => self.mip_parents.iter().map(direct).collect(),
            Work::FootprintWords => vec![direct(&self.footprint_groups)],
            Work::EmptyBlocks => vec![direct(&self.empty_groups)],
            Work::BlendTexels => vec![direct(&self.blend_groups)],
            Work::PixelSpans => vec![direct(&self.pixel_spans)],
            Work::Pixels => vec![direct(&self.pixels_groups)],
        }
    }
}

/// The workgroups of a dispatch.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Groups {
    /// `(x, y)` workgroups, known on the host.
    Direct(u32, u32),
    /// Read on the GPU from words 1..4 of `fragment_count`, which `fragment_dispatch` writes.
    Indirect,
}

/// Room for `n` triangles in a buffer: `n` rounded up to a granule of at least an eighth of
/// it (a power of two), so that an animation whose culled or clipped triangle count moves a
/// little from frame to frame keeps one set of buffers. The job tables are padded to the same
/// room with their total, which `find_job` never lands in.
pub fn room(n: usize) -> usize {
    let granule = (n / 8).max(1).next_power_of_two();
    n.div_ceil(granule).max(1) * granule
}

/// Workgroups `(x, y)` for `jobs` invocations.
fn workgroups(
    limits: &wgpu::Limits,
    jobs: u64,
    what: &'static str,
) -> Result<(u32, u32), GpuError> {
    let max = limits.max_compute_workgroups_per_dimension;
    let groups = jobs.div_ceil(WORKGROUP_SIZE as u64).max(1);
    let x = groups.min(max as u64);
    let y = groups.div_ceil(x);
    if y > max as u64 {
        return Err(GpuError::TooManyWorkgroups { what, groups, max });
    }
    Ok((x as u32, y as u32))
}

/// Plans a frame: every buffer's contents or size and every dispatch's workgroups,
/// checked against the adapter's limits; `coverage` says which triangles the coverage pass
/// voxelizes.
/// `modes`: the renderer's mip levels per pass and its way of keeping the nearest triangle.
pub fn plan(
    limits: &wgpu::Limits,
    (mip_levels_per_pass, depth): (u32, Depth),
    prep: &Prepared,
    coverage: Coverage,
) -> Result<Plan, GpuError> {
    let p = &prep.params;
    let voxels = (p.resolution as u64).pow(3);
    let pixels = (p.width * p.height) as u64;
    let mut level_offsets = Vec::new();
    let mut grid_words = 0u64;
    let anisotropic = p.has(flags::ANISOTROPIC);
    for l in 0..p.levels {
        level_offsets.push(grid_words as u32);
        grid_words += ((p.resolution >> l) as u64).pow(3) * faces(anisotropic, l as usize) as u64;
    }
    let footprint_offsets = footprint_offsets(p.resolution, p.levels);
    let params = GpuFrameParams::new(
        p,
        prep.lights.len() as u32,
        (&level_offsets, &footprint_offsets),
        &prep.blend_normals,
    );
    // Room for every blended direction's copy of the levels above 0, a texel's two words side
    // by side in a buffer of their own: for as many normals as the frame may blend, so that
    // the buffers stay when the scene's normals change (`blend_capacity`).
    let blend_texels = (blend_capacity(p) * DIFFUSE_CONES) as u64 * params.blend_stride as u64;
    // A workgroup per run of BLEND_RUN · WORKGROUP_SIZE texels of a direction.
    let run = (BLEND_RUN * WORKGROUP_SIZE) as u64;
    let runs = (params.blend_stride as u64).div_ceil(run);
    let blend_invocations =
        (prep.blend_normals.len() * DIFFUSE_CONES) as u64 * runs * WORKGROUP_SIZE as u64;
    let footprint_words = *footprint_offsets.last().expect("a grid has a level") as u64;
    let empty_blocks = empty_blocks(p.resolution) as u64;
    let voxel_triangles: Vec<GpuVoxelTriangle> = array(&prep.voxel_triangles);
    let raster_triangles: Vec<GpuRasterTriangle> = array(&prep.raster_triangles);
    let materials: Vec<GpuMaterial> = array(&prep.materials);
    let lights: Vec<GpuLight> = array(&prep.lights);
    let rows: Vec<u32> = prep
        .voxel_triangles
        .iter()
        .map(|t| voxel_rows(t, p))
        .collect();
    let voxel_table = JobTable::new(rows.iter().copied(), "voxelization")?;
    let still = prep.static_voxel_triangles;
    let coverage_table = match coverage {
        Coverage::All => None,
        _ => Some(JobTable::new(
            rows.iter()
                .enumerate()
                .map(|(i, &r)| if coverage.covers(i, still) { r } else { 0 }),
            "voxelization",
        )?),
    };
    let coverage_jobs = coverage_table.as_ref().unwrap_or(&voxel_table).jobs();
    let raster_table = JobTable::new(
        prep.raster_triangles.iter().map(|t| pixel_spans(t, p)),
        "rasterization",
    )?;
    // One pass per `mip_levels_per_pass` levels, a workgroup per 4×4×4 block of its first.
    let mip_parents = (0..p.levels - 1)
        .step_by(mip_levels_per_pass as usize)
        .map(|child| {
            let blocks = ((p.resolution >> (child + 1)) as u64 / 4).max(1);
            workgroups(limits, blocks.pow(3) * WORKGROUP_SIZE as u64, "mips")
        })
        .collect::<Result<_, _>>()?;
    let (voxel_room, raster_room) = (room(voxel_triangles.len()), room(raster_triangles.len()));
    let fragments: u64 = prep
        .voxel_triangles
        .iter()
        .map(|t| fragment_bound(t, p))
        .sum();
    let mut plan = Plan {
        shape: Shape::default(),
        fragment_capacity: room(fragments as usize).max(2) as u64,
        coverage_rows: workgroups(limits, coverage_jobs as u64, "voxelization")?,
        voxels_groups: workgroups(limits, voxels, "voxel resolve")?,
        mip_parents,
        footprint_groups: workgroups(limits, footprint_words, "footprint bits")?,
        empty_groups: workgroups(limits, empty_blocks, "empty-space distances")?,
        empty_blocks,
        blend_groups: workgroups(limits, blend_invocations.max(1), "blended levels")?,
        blend_texels,
        mip_levels_per_pass,
        depth,
        pixel_spans: workgroups(limits, raster_table.jobs() as u64, "rasterization")?,
        pixels_groups: workgroups(limits, pixels, "shading")?,
        voxels,
        pixels,
        samples: p.samples_per_pixel,
        inject_passes: prep.inject_passes(),
        back_layer: prep.has_back_layer(),
        mirrors: prep.has_mirror_cones(),
        extra_bounce: prep.specular_extra_bounce(),
        level_offsets,
        grid_words,
        footprint_offsets,
        params,
        voxel_triangles,
        raster_triangles,
        materials,
        lights,
        caustic_samples: array(&prep.caustics.samples),
        caustic_bins_len: prep.caustics.bin_starts.len(),
        emitter_scales_len: prep.emitter_scales.len(),
        shadow_nodes: array(&prep.shadow_bvh.nodes),
        shadow_triangles: array(&prep.shadow_bvh.triangles),
        gamma_lut_len: prep.gamma_lut.len(),
        cone_steps: cone_steps(prep),
        opacity_scale_len: prep.opacity_scale.len(),
        voxel_table: voxel_table.padded(voxel_room),
        coverage_table: coverage_table.map(|t| t.padded(voxel_room)),
        coverage,
        raster_table: raster_table.padded(raster_room),
    };
    plan.shape = plan.buffer_sizes();
    check_sizes(limits, &plan.shape)?;
    Ok(plan)
}

/// The frame's step tables behind a header of each one's (offset, length), each followed by
/// its step at the maximum distance (`StepTable::end`, at `offset + length`).
fn cone_steps(prep: &Prepared) -> Vec<[i32; 2]> {
    let tables: Vec<StepTable> = step_table_apertures(&prep.params, &prep.materials)
        .into_iter()
        .map(|aperture| step_table(&prep.params, aperture))
        .collect();
    let mut header = Vec::new();
    let mut steps = Vec::new();
    for table in &tables {
        header.push([
            (tables.len() + steps.len()) as i32,
            table.steps.len() as i32,
        ]);
        let end = std::iter::once(&table.end);
        steps.extend(
            table
                .steps
                .iter()
                .chain(end)
                .map(|&(level, next)| [level, next]),
        );
    }
    header.extend(steps);
    header
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::limits::tests::llvmpipe;
    use conetrace_shared::{builtin_scene, prepare, Settings};

    /// A frame whose scene blends fewer normals (an animation's next frame, its boxes turned)
    /// has the same buffers, and dispatches fewer blends.
    #[test]
    fn the_buffers_do_not_change_with_the_blended_normals() {
        let scene = builtin_scene("cornell").unwrap();
        let prep = prepare(&scene, &Settings::default()).unwrap();
        let fewer = Prepared {
            blend_normals: prep.blend_normals[..3].to_vec(),
            ..prep.clone()
        };
        let planned =
            |prep: &Prepared| plan(&llvmpipe(), (1, Depth::Packed), prep, Coverage::All).unwrap();
        let (all, three) = (planned(&prep), planned(&fewer));
        assert!(prep.blend_normals.len() > 3);
        assert_eq!(all.shape, three.shape);
        let groups = |p: &Plan| p.blend_groups.0 as u64 * p.blend_groups.1 as u64;
        assert!(groups(&three) < groups(&all));
    }
}
