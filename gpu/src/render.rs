//! One frame on the GPU, in five steps: **plan** (`plan.rs`: every buffer's contents or size
//! and every dispatch's workgroups, checked against the adapter's limits before anything
//! exists on the device), **allocate** and **bind** (`buffers.rs`: one buffer per WGSL binding
//! name, each stage's bind groups from the bindings naga reads in its WGSL), **dispatch**
//! (`passes.rs`' table, one submission per stage so that it can be timed: by timestamp
//! queries where the adapter has them, else by the wall clock) and **read back** (the image,
//! and when asked the voxel grid and the G-buffer).

use std::time::{Duration, Instant};

use conetrace_shared::frame::{GBuffer, VoxelGrid};
use conetrace_shared::{Prepared, Stage, StageTimes};

use crate::buffers::{allocate, bind, StageKit};
use crate::context::GpuContext;
use crate::error::GpuError;
use crate::layout::GpuPixel;
use crate::passes::PASSES;
use crate::plan::{plan, Plan};
use crate::shaders::{self, Access, Binding};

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

/// The timestamp queries of a frame: two per dispatch, and how many dispatches each stage ran.
struct Stamps {
    queries: wgpu::QuerySet,
    per_stage: Vec<usize>,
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

    /// Whether this adapter can render the frame (buffer sizes and workgroup counts), without
    /// rendering it: `verify` asks before spending the CPU reference's time.
    pub fn check(&self, prep: &Prepared) -> Result<(), GpuError> {
        plan(&self.context.limits, prep).map(|_| ())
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
        let plan = plan(&self.context.limits, prep)?;
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let buffers = allocate(device, &plan, prep);
        let bind_groups = bind(device, &self.kits, &buffers)?;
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
