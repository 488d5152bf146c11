//! One frame on the GPU, in five steps: **plan** (every buffer's contents or size and every
//! dispatch's workgroups, checked against the adapter's limits before anything exists on the
//! device), **allocate** (one buffer per WGSL binding name), **bind** (each stage's bind
//! groups, from the bindings naga reads in its WGSL), **dispatch** (the `PASSES` table, one
//! submission per stage so that it can be timed: by timestamp queries where the adapter has
//! them, else by the wall clock) and **read back** (the image, and when asked the voxel grid
//! and the G-buffer).

use std::time::{Duration, Instant};

use wgpu::util::DeviceExt;

use conetrace_shared::frame::{GBuffer, VoxelGrid, NO_TRIANGLE};
use conetrace_shared::{Prepared, Stage, StageTimes};

use crate::context::GpuContext;
use crate::error::GpuError;
use crate::jobs::{pixel_rows, voxel_rows, JobTable};
use crate::layout::{
    array, GpuFrameParams, GpuLight, GpuMaterial, GpuMipJob, GpuPixel, GpuRasterTriangle,
    GpuVoxelTriangle,
};
use crate::shaders::{self, Access, Binding, WORKGROUP_SIZE};

/// What the invocations of a pass stand for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Work {
    /// One per row of a voxel triangle's bounding box (the voxelization job table).
    VoxelRows,
    /// One per voxel of level 0.
    Voxels,
    /// One per voxel of the parent level, once per mip level.
    MipParents,
    /// One per pixel row of a raster triangle's bounding box.
    PixelRows,
    /// One per pixel.
    Pixels,
}

/// One compute pass of the frame.
struct PassSpec {
    stage: Stage,
    /// The pipeline's label (entry points with override constants make several pipelines).
    label: &'static str,
    entry: &'static str,
    constants: &'static [(&'static str, f64)],
    work: Work,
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

/// Every pass of a frame, in the order they run.
const PASSES: [PassSpec; 9] = [
    // The voxelize and inject stages share their entry points (fragments.wgsl).
    pass(
        Stage::Voxelize,
        "coverage_pass",
        "fragment_pass",
        Work::VoxelRows,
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

/// What to read back besides the image.
#[derive(Clone, Copy, Debug, Default)]
pub struct Readback {
    pub grid: bool,
    pub gbuffer: bool,
}

/// How the stage times were measured.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TimingSource {
    Timestamps,
    WallClock,
}

impl TimingSource {
    pub fn name(self) -> &'static str {
        match self {
            TimingSource::Timestamps => "timestamps",
            TimingSource::WallClock => "wall clock",
        }
    }
}

/// A frame rendered on the GPU.
#[derive(Clone, Debug)]
pub struct GpuFrame {
    pub width: u32,
    pub height: u32,
    /// Row-major RGBA8, red in the low byte: the same layout as the CPU's.
    pub image: Vec<u32>,
    pub grid: Option<VoxelGrid>,
    pub gbuffer: Option<GBuffer>,
    /// GPU time of each stage; the total is their sum.
    pub timings: StageTimes,
    /// Host time to create and fill the buffers and bind groups, and to read back.
    pub upload: Duration,
    pub readback: Duration,
    pub timing_source: TimingSource,
    /// Bytes of all GPU buffers of the frame.
    pub buffer_bytes: u64,
}

/// The buffers' contents and sizes and the dispatches' workgroups of one frame.
struct Plan {
    voxels: u64,
    pixels: u64,
    level_offsets: Vec<u32>,
    grid_words: u64,
    params: GpuFrameParams,
    voxel_triangles: Vec<GpuVoxelTriangle>,
    raster_triangles: Vec<GpuRasterTriangle>,
    materials: Vec<GpuMaterial>,
    lights: Vec<GpuLight>,
    voxel_table: JobTable,
    raster_table: JobTable,
    /// Workgroups of each kind of work; `MipParents` has one entry per mip pass.
    voxel_rows: (u32, u32),
    voxels_groups: (u32, u32),
    mip_parents: Vec<(u32, u32)>,
    pixel_rows: (u32, u32),
    pixels_groups: (u32, u32),
}

impl Plan {
    fn groups(&self, work: Work) -> Vec<(u32, u32)> {
        match work {
            Work::VoxelRows => vec![self.voxel_rows],
            Work::Voxels => vec![self.voxels_groups],
            Work::MipParents => self.mip_parents.clone(),
            Work::PixelRows => vec![self.pixel_rows],
            Work::Pixels => vec![self.pixels_groups],
        }
    }
}

/// The timestamp queries of a frame: two per dispatch, and how many dispatches each stage ran.
struct Stamps {
    queries: wgpu::QuerySet,
    per_stage: Vec<usize>,
}

/// A stage's compiled module: its bindings (from the WGSL) and bind group layout.
struct StageKit {
    stage: Stage,
    bindings: Vec<Binding>,
    layout: wgpu::BindGroupLayout,
}

/// The buffers of one frame, by the WGSL name they are bound as.
struct FrameBuffers {
    named: Vec<(&'static str, wgpu::Buffer)>,
    voxel_jobs: wgpu::Buffer,
    pixel_jobs: wgpu::Buffer,
    /// One uniform per mip pass: the child level it reads.
    mip_jobs: Vec<wgpu::Buffer>,
    bytes: u64,
}

impl FrameBuffers {
    fn get(&self, name: &str) -> Option<&wgpu::Buffer> {
        self.named.iter().find(|(n, _)| *n == name).map(|(_, b)| b)
    }

    /// The buffer bound as `name` in `stage`'s module, for the `copy`-th bind group of the
    /// stage. `job_starts` is the job table of whatever the stage walks (`jobs.wgsl` reads it
    /// under one name); `job` is the mips pass's level.
    fn for_binding(&self, stage: Stage, name: &str, copy: usize) -> Option<&wgpu::Buffer> {
        match (stage, name) {
            (Stage::Visibility, "job_starts") => Some(&self.pixel_jobs),
            (_, "job_starts") => Some(&self.voxel_jobs),
            (Stage::Mips, "job") => self.mip_jobs.get(copy),
            _ => self.get(name),
        }
    }
}

/// The compiled pipelines on one device.
pub struct GpuRenderer {
    pub context: GpuContext,
    kits: Vec<StageKit>,
    /// One pipeline per entry of [`PASSES`], in the same order.
    pipelines: Vec<wgpu::ComputePipeline>,
}

fn wgpu_error<T>(during: &str, result: Option<wgpu::Error>, value: T) -> Result<T, GpuError> {
    match result {
        Some(e) => Err(GpuError::Wgpu {
            during: during.into(),
            message: e.to_string(),
        }),
        None => Ok(value),
    }
}

fn layout_entry(b: &Binding) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding: b.index,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: match b.access {
                Access::Read => wgpu::BufferBindingType::Storage { read_only: true },
                Access::ReadWrite => wgpu::BufferBindingType::Storage { read_only: false },
                Access::Uniform => wgpu::BufferBindingType::Uniform,
            },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

impl GpuRenderer {
    /// Opens the adapter and compiles every pipeline.
    pub fn new() -> Result<GpuRenderer, GpuError> {
        let wgsl_error = |message: String| GpuError::Wgpu {
            during: "reading the WGSL bindings".into(),
            message,
        };
        let context = GpuContext::new(shaders::storage_buffers_needed().map_err(wgsl_error)?)?;
        let device = &context.device;
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let mut kits = Vec::new();
        let mut modules = Vec::new();
        for stage in Stage::ALL {
            let bindings = shaders::bindings(stage).map_err(wgsl_error)?;
            let entries: Vec<_> = bindings.iter().map(layout_entry).collect();
            let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some(stage.name()),
                entries: &entries,
            });
            let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(stage.name()),
                source: wgpu::ShaderSource::Wgsl(shaders::source(stage).into()),
            });
            let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(stage.name()),
                bind_group_layouts: &[Some(&layout)],
                immediate_size: 0,
            });
            modules.push((shader, pipeline_layout));
            kits.push(StageKit {
                stage,
                bindings,
                layout,
            });
        }
        let pipelines = PASSES
            .iter()
            .map(|spec| {
                let i = Stage::ALL
                    .iter()
                    .position(|s| *s == spec.stage)
                    .unwrap_or(0);
                let (shader, layout) = &modules[i];
                device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some(spec.label),
                    layout: Some(layout),
                    module: shader,
                    entry_point: Some(spec.entry),
                    compilation_options: wgpu::PipelineCompilationOptions {
                        constants: spec.constants,
                        ..Default::default()
                    },
                    cache: None,
                })
            })
            .collect();
        let error = pollster::block_on(scope.pop());
        wgpu_error("compiling the WGSL kernels", error, ())?;
        Ok(GpuRenderer {
            context,
            kits,
            pipelines,
        })
    }

    /// Workgroups `(x, y)` for `jobs` invocations.
    fn groups(&self, jobs: u64, what: &'static str) -> Result<(u32, u32), GpuError> {
        let max = self.context.limits.max_compute_workgroups_per_dimension;
        let groups = jobs.div_ceil(WORKGROUP_SIZE as u64).max(1);
        let x = groups.min(max as u64);
        let y = groups.div_ceil(x);
        if y > max as u64 {
            return Err(GpuError::TooManyWorkgroups { what, groups, max });
        }
        Ok((x as u32, y as u32))
    }

    /// Plans a frame: every buffer's contents or size and every dispatch's workgroups,
    /// checked against the adapter's limits.
    fn plan(&self, prep: &Prepared) -> Result<Plan, GpuError> {
        let limits = &self.context.limits;
        let p = &prep.params;
        let voxels = (p.resolution as u64).pow(3);
        let pixels = (p.width * p.height) as u64;
        let mut level_offsets = Vec::new();
        let mut grid_words = 0u64;
        for l in 0..p.levels {
            level_offsets.push(grid_words as u32);
            grid_words += ((p.resolution >> l) as u64).pow(3);
        }
        let params = GpuFrameParams::new(p, prep.lights.len() as u32, &level_offsets);
        let voxel_triangles: Vec<GpuVoxelTriangle> = array(&prep.voxel_triangles);
        let raster_triangles: Vec<GpuRasterTriangle> = array(&prep.raster_triangles);
        let materials: Vec<GpuMaterial> = array(&prep.materials);
        let lights: Vec<GpuLight> = array(&prep.lights);
        let voxel_table = JobTable::new(
            prep.voxel_triangles.iter().map(|t| voxel_rows(t, p)),
            "voxelization",
        )?;
        let raster_table = JobTable::new(
            prep.raster_triangles.iter().map(|t| pixel_rows(t, p)),
            "rasterization",
        )?;
        let bytes = |n: usize, each: usize| (n * each) as u64;
        let sizes: [(&str, u64); 10] = [
            (
                "voxel triangle buffer",
                bytes(voxel_triangles.len(), size_of::<GpuVoxelTriangle>()),
            ),
            (
                "raster triangle buffer",
                bytes(raster_triangles.len(), size_of::<GpuRasterTriangle>()),
            ),
            ("voxelization job table", bytes(voxel_table.starts.len(), 4)),
            (
                "rasterization job table",
                bytes(raster_table.starts.len(), 4),
            ),
            ("voxel count buffer (one u32 per voxel)", voxels * 4),
            ("voxel grid buffer (all mip levels)", grid_words * 4),
            ("G-buffer", pixels * size_of::<GpuPixel>() as u64),
            ("image buffer", pixels * 4),
            (
                "material buffer",
                bytes(materials.len(), size_of::<GpuMaterial>()),
            ),
            ("light buffer", bytes(lights.len(), size_of::<GpuLight>())),
        ];
        for (what, bytes) in sizes {
            for (limit, max) in [
                (
                    "max_storage_buffer_binding_size",
                    limits.max_storage_buffer_binding_size,
                ),
                ("max_buffer_size", limits.max_buffer_size),
            ] {
                if bytes > max {
                    return Err(GpuError::BufferTooLarge {
                        what: what.into(),
                        bytes,
                        limit,
                        max,
                    });
                }
            }
        }
        let mip_parents = (1..p.levels)
            .map(|l| self.groups(((p.resolution >> l) as u64).pow(3), "mips"))
            .collect::<Result<_, _>>()?;
        Ok(Plan {
            voxel_rows: self.groups(voxel_table.jobs() as u64, "voxelization")?,
            voxels_groups: self.groups(voxels, "voxel resolve")?,
            mip_parents,
            pixel_rows: self.groups(raster_table.jobs() as u64, "rasterization")?,
            pixels_groups: self.groups(pixels, "shading")?,
            voxels,
            pixels,
            level_offsets,
            grid_words,
            params,
            voxel_triangles,
            raster_triangles,
            materials,
            lights,
            voxel_table,
            raster_table,
        })
    }

    /// Whether this adapter can render the frame (buffer sizes and workgroup counts), without
    /// rendering it: `verify` asks before spending the CPU reference's time.
    pub fn check(&self, prep: &Prepared) -> Result<(), GpuError> {
        self.plan(prep).map(|_| ())
    }

    /// Creates and fills every buffer of the frame.
    fn allocate(&self, plan: &Plan, prep: &Prepared) -> FrameBuffers {
        let device = &self.context.device;
        let storage = wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_SRC
            | wgpu::BufferUsages::COPY_DST;
        let mut bytes = 0u64;
        let mut init = |label: &str, contents: &[u8], usage: wgpu::BufferUsages| {
            bytes += contents.len() as u64;
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage,
            })
        };
        let cast = bytemuck::cast_slice::<u32, u8>;
        let pixels = plan.pixels as usize;
        let mut named = vec![
            (
                "params",
                init("params", bytemuck::bytes_of(&plan.params), storage),
            ),
            (
                "voxel_triangles",
                init(
                    "voxel_triangles",
                    bytemuck::cast_slice(&plan.voxel_triangles),
                    storage,
                ),
            ),
            (
                "raster_triangles",
                init(
                    "raster_triangles",
                    bytemuck::cast_slice(&plan.raster_triangles),
                    storage,
                ),
            ),
            (
                "materials",
                init("materials", bytemuck::cast_slice(&plan.materials), storage),
            ),
            (
                "lights",
                init("lights", bytemuck::cast_slice(&plan.lights), storage),
            ),
            (
                "gamma_lut",
                init("gamma_lut", cast(&prep.gamma_lut), storage),
            ),
            (
                "depth",
                init("depth", cast(&vec![u32::MAX; pixels]), storage),
            ),
            (
                "winner",
                init("winner", cast(&vec![NO_TRIANGLE; pixels]), storage),
            ),
        ];
        let voxel_jobs = init("voxel job starts", cast(&plan.voxel_table.starts), storage);
        let pixel_jobs = init("pixel job starts", cast(&plan.raster_table.starts), storage);
        let mip_jobs = (0..plan.level_offsets.len().saturating_sub(1) as u32)
            .map(|child_level| {
                let job = GpuMipJob {
                    child_level,
                    _pad: [0; 3],
                };
                init(
                    "mip job",
                    bytemuck::bytes_of(&job),
                    wgpu::BufferUsages::UNIFORM,
                )
            })
            .collect();
        let voxel_words = plan.voxels * 4;
        for (name, size) in [
            ("counts", voxel_words),
            ("alpha_sums", voxel_words),
            ("opacity", voxel_words),
            ("sum_r", voxel_words),
            ("sum_g", voxel_words),
            ("sum_b", voxel_words),
            ("grid", plan.grid_words * 4),
            ("pixels", plan.pixels * size_of::<GpuPixel>() as u64),
            ("image", plan.pixels * 4),
        ] {
            bytes += size;
            let buffer = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(name),
                size,
                usage: storage,
                mapped_at_creation: false,
            });
            named.push((name, buffer));
        }
        FrameBuffers {
            named,
            voxel_jobs,
            pixel_jobs,
            mip_jobs,
            bytes,
        }
    }

    /// Each stage's bind groups, built from its WGSL bindings by name: one per stage, and one
    /// per mip pass for the mips stage.
    fn bind(&self, buffers: &FrameBuffers) -> Result<Vec<Vec<wgpu::BindGroup>>, GpuError> {
        let device = &self.context.device;
        let mut out = Vec::new();
        for kit in &self.kits {
            let copies = if kit.stage == Stage::Mips {
                buffers.mip_jobs.len()
            } else {
                1
            };
            let mut groups = Vec::new();
            for copy in 0..copies {
                let mut entries = Vec::new();
                for b in &kit.bindings {
                    let buffer =
                        buffers
                            .for_binding(kit.stage, &b.name, copy)
                            .ok_or_else(|| GpuError::Binding {
                                stage: kit.stage.name(),
                                name: b.name.clone(),
                            })?;
                    entries.push(wgpu::BindGroupEntry {
                        binding: b.index,
                        resource: buffer.as_entire_binding(),
                    });
                }
                groups.push(device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some(kit.stage.name()),
                    layout: &kit.layout,
                    entries: &entries,
                }));
            }
            out.push(groups);
        }
        Ok(out)
    }

    /// Runs every pass, one submission per stage, and returns each stage's wall-clock time
    /// and, where the adapter has timestamps, the query set with two stamps per dispatch.
    fn dispatch(
        &self,
        plan: &Plan,
        bind_groups: &[Vec<wgpu::BindGroup>],
    ) -> Result<(StageTimes, Option<Stamps>), GpuError> {
        let ctx = &self.context;
        let device = &ctx.device;
        // Dispatches of each stage, in order: (pipeline, bind group, workgroups).
        let mut stages = Vec::new();
        for (s, stage) in Stage::ALL.iter().enumerate() {
            let mut dispatches = Vec::new();
            for (spec, pipeline) in PASSES.iter().zip(&self.pipelines) {
                if spec.stage != *stage {
                    continue;
                }
                for (copy, groups) in plan.groups(spec.work).into_iter().enumerate() {
                    dispatches.push((pipeline, spec.label, &bind_groups[s][copy], groups));
                }
            }
            stages.push((*stage, dispatches));
        }
        let dispatch_count: usize = stages.iter().map(|(_, d)| d.len()).sum();
        let queries = ctx.timestamps.then(|| {
            device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("stage timestamps"),
                ty: wgpu::QueryType::Timestamp,
                count: 2 * dispatch_count as u32,
            })
        });
        let mut times = StageTimes::default();
        let mut query = 0u32;
        for (stage, dispatches) in &stages {
            let t = Instant::now();
            let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some(stage.name()),
            });
            for (pipeline, label, bind_group, (x, y)) in dispatches {
                let timestamp_writes = queries.as_ref().map(|q| wgpu::ComputePassTimestampWrites {
                    query_set: q,
                    beginning_of_pass_write_index: Some(query),
                    end_of_pass_write_index: Some(query + 1),
                });
                query += 2;
                let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some(label),
                    timestamp_writes,
                });
                pass.set_pipeline(pipeline);
                pass.set_bind_group(0, Some(*bind_group), &[]);
                pass.dispatch_workgroups(*x, *y, 1);
            }
            ctx.queue.submit([encoder.finish()]);
            device
                .poll(wgpu::PollType::wait_indefinitely())
                .map_err(|e| GpuError::Wgpu {
                    during: format!("the {stage} stage"),
                    message: e.to_string(),
                })?;
            times.stages.push((*stage, t.elapsed()));
        }
        let per_stage = stages.iter().map(|(_, d)| d.len()).collect();
        Ok((times, queries.map(|queries| Stamps { queries, per_stage })))
    }

    /// Renders a prepared frame.
    pub fn render(&self, prep: &Prepared, readback: Readback) -> Result<GpuFrame, GpuError> {
        let ctx = &self.context;
        let device = &ctx.device;
        let p = &prep.params;
        let start = Instant::now();
        let plan = self.plan(prep)?;
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let buffers = self.allocate(&plan, prep);
        let bind_groups = self.bind(&buffers)?;
        let upload = start.elapsed();
        let (mut timings, stamps) = self.dispatch(&plan, &bind_groups)?;

        // Read back what was asked for, and the timestamps.
        let t = Instant::now();
        let named = |name: &str| buffers.get(name).expect("allocated");
        let mut reads: Vec<(&wgpu::Buffer, u64)> = vec![(named("image"), plan.pixels * 4)];
        if readback.grid {
            reads.push((named("grid"), plan.grid_words * 4));
        }
        if readback.gbuffer {
            reads.push((named("depth"), plan.pixels * 4));
            reads.push((named("winner"), plan.pixels * 4));
            reads.push((named("pixels"), plan.pixels * size_of::<GpuPixel>() as u64));
        }
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("readback"),
        });
        let query_buffer = stamps.as_ref().map(|Stamps { queries, per_stage }| {
            let count = 2 * per_stage.iter().sum::<usize>() as u32;
            let buffer = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("timestamps"),
                size: count as u64 * 8,
                usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            });
            encoder.resolve_query_set(queries, 0..count, &buffer, 0);
            buffer
        });
        if let Some(qb) = &query_buffer {
            reads.push((qb, qb.size()));
        }
        let staging: Vec<wgpu::Buffer> = reads
            .iter()
            .map(|(src, bytes)| {
                let dst = device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("readback"),
                    size: *bytes,
                    usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                });
                encoder.copy_buffer_to_buffer(src, 0, &dst, 0, *bytes);
                dst
            })
            .collect();
        ctx.queue.submit([encoder.finish()]);
        for buffer in &staging {
            buffer.slice(..).map_async(wgpu::MapMode::Read, |_| {});
        }
        device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| GpuError::Wgpu {
                during: "the readback".into(),
                message: e.to_string(),
            })?;
        let error = pollster::block_on(scope.pop());
        wgpu_error("the frame", error, ())?;
        let mut words: Vec<Vec<u32>> = staging
            .iter()
            .map(|b| {
                let data = b.slice(..).get_mapped_range().map_err(|e| GpuError::Wgpu {
                    during: "mapping a readback buffer".into(),
                    message: e.to_string(),
                })?;
                Ok(bytemuck::cast_slice::<u8, u32>(&data).to_vec())
            })
            .collect::<Result<_, GpuError>>()?;
        let readback_time = t.elapsed();

        // Timestamps replace the wall clock: each stage is the sum of its dispatches.
        let mut timing_source = TimingSource::WallClock;
        if let Some(Stamps { per_stage, .. }) = &stamps {
            let ticks_words = words.pop().expect("the timestamps were read back");
            timing_source = TimingSource::Timestamps;
            let period = ctx.queue.get_timestamp_period() as f64;
            let ticks =
                |i: usize| ticks_words[2 * i] as u64 | ((ticks_words[2 * i + 1] as u64) << 32);
            let mut q = 0;
            for (slot, dispatches) in timings.stages.iter_mut().zip(per_stage) {
                let mut ns = 0.0;
                for _ in 0..*dispatches {
                    ns += ticks(q + 1).saturating_sub(ticks(q)) as f64 * period;
                    q += 2;
                }
                slot.1 = Duration::from_nanos(ns as u64);
            }
        }
        timings.total = timings.stages.iter().map(|(_, d)| *d).sum();

        let mut words = words.into_iter();
        let image = words.next().expect("the image was read back");
        let grid = readback.grid.then(|| {
            let all = words.next().expect("the grid was read back");
            let levels = (0..p.levels as usize)
                .map(|l| {
                    let from = plan.level_offsets[l] as usize;
                    all[from..from + ((p.resolution >> l) as usize).pow(3)].to_vec()
                })
                .collect();
            VoxelGrid {
                resolution: p.resolution,
                levels,
            }
        });
        let gbuffer = readback.gbuffer.then(|| {
            let depth = words.next().expect("depth was read back");
            let triangle = words.next().expect("winners were read back");
            let g = words.next().expect("the G-buffer was read back");
            let g: &[GpuPixel] = bytemuck::cast_slice(&g);
            GBuffer {
                width: p.width,
                height: p.height,
                depth,
                triangle,
                position: g.iter().map(|px| px.position).collect(),
                normal: g.iter().map(|px| px.normal).collect(),
                material: g.iter().map(|px| px.material).collect(),
            }
        });
        Ok(GpuFrame {
            width: p.width,
            height: p.height,
            image,
            grid,
            gbuffer,
            timings,
            upload,
            readback: readback_time,
            timing_source,
            buffer_bytes: buffers.bytes,
        })
    }
}
