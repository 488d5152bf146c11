//! One frame on the GPU: **plan** (`plan.rs`: every buffer's contents or size and every
//! dispatch's workgroups, checked against the adapter's limits before anything exists on the
//! device), **allocate** and **bind** (`buffers.rs`: one buffer per WGSL binding name, each
//! stage's bind groups from the bindings naga reads in its WGSL; only when the frame's shape
//! differs from the last one's), **upload** (the inputs written into the kept buffers),
//! **dispatch** (`passes.rs`' table, the sums cleared on the GPU first, every pass in one
//! submission, timed by timestamp queries where the adapter has them) and **read back** (the
//! image, and when asked the voxel grid and the G-buffer, through kept staging buffers).
//! `render` does it all; `submit` stops before reading back and `finish` (`readback.rs`) reads
//! back, with two sets of staging buffers, so that a frame can be submitted while the one
//! before it is read (`conetrace animate` does).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use conetrace_shared::types::flags;
use conetrace_shared::{Prepared, Stage};

use crate::buffers::{
    allocate, bind, upload, FrameBuffers, StageKit, DIFFUSE_GRID, STILL_SUMS, SUMS,
};
use crate::context::GpuContext;
use crate::error::GpuError;
use crate::passes::{PassSpec, Repeat, Work, PASSES};
use crate::plan::{plan, Coverage, Groups, Plan};
use crate::readback::{GpuFrame, PendingFrame, Readback};
use crate::shaders::{self, Access, Binding, Depth, MAX_MIP_LEVELS_PER_PASS};

/// What one frame did on the device.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FrameCounters {
    /// Buffers, bind groups and query sets created (none for a frame of the last one's shape).
    pub allocations: u32,
    pub submissions: u32,
    pub dispatches: u32,
    pub bytes_uploaded: u64,
    pub bytes_read_back: u64,
}

/// The device objects of frames of one shape, kept from one frame to the next.
struct Resources {
    buffers: FrameBuffers,
    bind_groups: Vec<Vec<wgpu::BindGroup>>,
    /// Mappable copies of what has been read back so far, by buffer name, a set per slot:
    /// frames alternate between the two, so that one can be submitted while the one before
    /// is still being read ([`GpuRenderer::submit`]).
    staging: [Vec<(&'static str, wgpu::Buffer)>; 2],
    /// The timestamp queries (two per dispatch), their resolve buffer and a mappable copy of
    /// it per slot.
    stamps: Option<(wgpu::QuerySet, wgpu::Buffer, [wgpu::Buffer; 2])>,
    /// The slot the next frame reads back through, and whether each slot's frame is still
    /// pending.
    slot: usize,
    busy: [Arc<AtomicBool>; 2],
    /// What the kept still sums (`buffers::STILL_SUMS`) were made from.
    still_key: Option<u64>,
}

/// What the still triangles' coverage sums depend on: the triangles themselves, their
/// materials' opacity and the grid.
fn still_key(plan: &Plan, prep: &Prepared) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::hash::DefaultHasher::new();
    let still = &plan.voxel_triangles[..prep.static_voxel_triangles];
    bytemuck::cast_slice::<_, u8>(still).hash(&mut h);
    bytemuck::cast_slice::<_, u8>(&plan.materials).hash(&mut h);
    let p = &prep.params;
    (p.resolution, p.coord_bits, p.flags).hash(&mut h);
    h.finish()
}

/// The compiled pipelines on one device.
pub struct GpuRenderer {
    pub context: GpuContext,
    kits: Vec<StageKit>,
    /// One pipeline per entry of [`PASSES`] that runs with `depth`, in the same order.
    pipelines: Vec<Option<wgpu::ComputePipeline>>,
    /// The last frame's buffers and bind groups, reused while the shape stays the same.
    resources: Mutex<Option<Resources>>,
    /// Mip levels per dispatch of `build_mip`, up to `MAX_MIP_LEVELS_PER_PASS` (fewer
    /// dispatches) on a GPU, 1 on a CPU adapter: llvmpipe runs a workgroup barrier through
    /// coroutines, and three levels a pass made its mips stage 2.2× slower (BENCHMARKS.md).
    pub mip_levels_per_pass: u32,
    /// How the visibility stage keeps each pixel's nearest triangle: in one pass of 64-bit
    /// atomics where the adapter has them (`AdapterSummary::int64_atomics`), else in two.
    pub depth: Depth,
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
        GpuRenderer::with_display(None)
    }

    /// As [`GpuRenderer::new`], on an instance that knows the display of the window the
    /// frames will be presented in.
    pub fn with_display(
        display: Option<Box<dyn wgpu::wgt::WgpuHasDisplayHandle>>,
    ) -> Result<GpuRenderer, GpuError> {
        GpuRenderer::build(display, None, None)
    }

    /// As [`GpuRenderer::new`], building `levels` mip levels per dispatch (1..=3) whatever the
    /// adapter: the tests check that every way gives the same bytes.
    pub fn with_mip_levels_per_pass(levels: u32) -> Result<GpuRenderer, GpuError> {
        assert!((1..=MAX_MIP_LEVELS_PER_PASS).contains(&levels));
        GpuRenderer::build(None, Some(levels), None)
    }

    /// As [`GpuRenderer::new`], keeping the nearest triangle by `depth` whatever the adapter
    /// (`Packed` needs 64-bit atomics): the tests check that both give the same bytes.
    pub fn with_depth(depth: Depth) -> Result<GpuRenderer, GpuError> {
        GpuRenderer::build(None, None, Some(depth))
    }

    fn build(
        display: Option<Box<dyn wgpu::wgt::WgpuHasDisplayHandle>>,
        mip_levels_per_pass: Option<u32>,
        depth: Option<Depth>,
    ) -> Result<GpuRenderer, GpuError> {
        let wgsl_error = |message: String| GpuError::Wgpu {
            during: "reading the WGSL bindings".into(),
            message,
        };
        // Each stage's WGSL is read once: its bindings give the adapter check and the layouts.
        let all_bindings = shaders::all_bindings().map_err(wgsl_error)?;
        let context = GpuContext::new(shaders::storage_buffers_in(&all_bindings), display)?;
        let on_cpu = context.wgpu_adapter.get_info().device_type == wgpu::DeviceType::Cpu;
        let mip_levels_per_pass = mip_levels_per_pass.unwrap_or(match on_cpu {
            true => 1,
            false => MAX_MIP_LEVELS_PER_PASS,
        });
        let mip_constants = [("MIP_LEVELS_PER_PASS", mip_levels_per_pass as f64)];
        let depth = depth.unwrap_or(match context.adapter.int64_atomics {
            true => Depth::Packed,
            false => Depth::Pairs,
        });
        // The visibility stage's module, and so its bindings, are those of its `depth`
        // (`all_bindings` has those of `Pairs`).
        let mut all_bindings = all_bindings;
        if depth == Depth::Packed {
            all_bindings[Stage::Visibility.index()] =
                shaders::bindings_with(Stage::Visibility, depth).map_err(wgsl_error)?;
        }
        let device = &context.device;
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let mut kits = Vec::new();
        let mut modules = Vec::new();
        for (stage, bindings) in Stage::ALL.into_iter().zip(all_bindings) {
            let entries: Vec<_> = bindings.iter().map(layout_entry).collect();
            let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some(stage.name()),
                entries: &entries,
            });
            let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(stage.name()),
                source: wgpu::ShaderSource::Wgsl(shaders::source_with(stage, depth).into()),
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
                if !spec.runs_with(depth) {
                    return None;
                }
                let (shader, layout) = &modules[spec.stage.index()];
                Some(
                    device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                        label: Some(spec.label),
                        layout: Some(layout),
                        module: shader,
                        entry_point: Some(spec.entry),
                        compilation_options: wgpu::PipelineCompilationOptions {
                            constants: match spec.work {
                                Work::MipParents => &mip_constants,
                                _ => spec.constants,
                            },
                            ..Default::default()
                        },
                        cache: None,
                    }),
                )
            })
            .collect();
        let error = pollster::block_on(scope.pop());
        wgpu_error("compiling the WGSL kernels", error, ())?;
        Ok(GpuRenderer {
            context,
            kits,
            pipelines,
            resources: Mutex::new(None),
            mip_levels_per_pass,
            depth,
        })
    }

    /// Whether this adapter can render the frame (buffer sizes and workgroup counts), without
    /// rendering it: `verify` asks before spending the CPU reference's time.
    pub fn check(&self, prep: &Prepared) -> Result<(), GpuError> {
        plan(
            &self.context.limits,
            (self.mip_levels_per_pass, self.depth),
            prep,
            Coverage::All,
        )
        .map(|_| ())
    }

    /// Renders a prepared frame, reusing the last frame's device objects when its shape is
    /// the same.
    pub fn render(&self, prep: &Prepared, readback: Readback) -> Result<GpuFrame, GpuError> {
        self.render_with(prep, readback, Coverage::All)
    }

    /// Renders a frame of an animation as [`GpuRenderer::render`] does, voxelizing only the
    /// moving triangles on top of the still ones' sums, which stay on the GPU from frame to
    /// frame (made by one more submission whenever the still triangles change).
    pub fn render_moving(&self, prep: &Prepared, readback: Readback) -> Result<GpuFrame, GpuError> {
        self.render_with(prep, readback, Coverage::Moving)
    }

    /// Runs `f` on the GPU buffer that holds the last frame's image (row-major RGBA8, red in
    /// the low byte), or gives `None` before the first frame.
    pub fn with_image<R>(&self, f: impl FnOnce(&wgpu::Buffer) -> R) -> Option<R> {
        let kept = self.resources.lock().unwrap_or_else(|e| e.into_inner());
        kept.as_ref().and_then(|r| r.buffers.get("image")).map(f)
    }

    /// Voxelizes the still triangles alone, in a submission of its own, into the kept copies
    /// of `buffers::STILL_SUMS`.
    fn keep_still_sums(
        &self,
        res: &Resources,
        prep: &Prepared,
        counters: &mut FrameCounters,
    ) -> Result<(), GpuError> {
        let ctx = &self.context;
        let modes = (self.mip_levels_per_pass, self.depth);
        let still = plan(&ctx.limits, modes, prep, Coverage::Still)?;
        counters.bytes_uploaded += upload(&ctx.queue, &res.buffers, &still, prep);
        let buffer = |name| res.buffers.get(name).expect("allocated");
        let mut encoder = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("still coverage"),
            });
        for (name, _) in STILL_SUMS {
            encoder.clear_buffer(buffer(name), 0, None);
        }
        let coverage = PASSES
            .iter()
            .position(|spec| spec.work == Work::CoverageRows)
            .expect("the coverage pass");
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("still coverage"),
                timestamp_writes: None,
            });
            let pipeline = self.pipelines[coverage].as_ref();
            pass.set_pipeline(pipeline.expect("the coverage pass runs with either depth"));
            pass.set_bind_group(0, &res.bind_groups[PASSES[coverage].stage.index()][0], &[]);
            let (x, y) = still.coverage_rows;
            pass.dispatch_workgroups(x, y, 1);
        }
        // The still triangles' fragments stay at the front of the list, and their count is
        // where each frame's moving ones start (a frame of all triangles has another shape,
        // without the coverage table, so it never shares these buffers).
        for (from, to) in STILL_SUMS {
            encoder.copy_buffer_to_buffer(buffer(from), 0, buffer(to), 0, buffer(from).size());
        }
        ctx.queue.submit([encoder.finish()]);
        counters.submissions += 1;
        counters.dispatches += 1;
        Ok(())
    }

    fn render_with(
        &self,
        prep: &Prepared,
        readback: Readback,
        coverage: Coverage,
    ) -> Result<GpuFrame, GpuError> {
        let frame = self.submit(prep, readback, coverage)?;
        self.finish(frame)
    }

    /// Plans, uploads and submits a frame (`coverage`: all triangles, or an animation's moving
    /// ones on the kept still sums) and returns without waiting for it: [`GpuRenderer::finish`]
    /// reads it back. Two frames may be pending at once, each reading back through its own
    /// staging copies, so that the host prepares and submits the next frame while the GPU
    /// renders this one; a third is an error until one of them is finished.
    pub fn submit(
        &self,
        prep: &Prepared,
        readback: Readback,
        coverage: Coverage,
    ) -> Result<PendingFrame, GpuError> {
        let ctx = &self.context;
        let (device, queue) = (&ctx.device, &ctx.queue);
        let p = &prep.params;
        let start = Instant::now();
        let plan = plan(
            &ctx.limits,
            (self.mip_levels_per_pass, self.depth),
            prep,
            coverage,
        )?;
        let shape = &plan.shape;
        let mut counters = FrameCounters::default();
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        // A poisoned lock only means an earlier frame panicked; its objects are still valid.
        let mut kept = self.resources.lock().unwrap_or_else(|e| e.into_inner());
        if kept.as_ref().is_none_or(|r| r.buffers.shape != *shape) {
            let (buffers, uploaded) = allocate(device, queue, shape);
            let bind_groups = bind(device, &self.kits, &buffers)?;
            counters.allocations += (shape.sizes.len() + shape.mip_passes) as u32;
            counters.allocations += bind_groups.iter().map(Vec::len).sum::<usize>() as u32;
            counters.bytes_uploaded += uploaded;
            *kept = Some(Resources {
                buffers,
                bind_groups,
                staging: [Vec::new(), Vec::new()],
                stamps: None,
                slot: 0,
                busy: [Arc::default(), Arc::default()],
                still_key: None,
            });
        }
        let res = kept.as_mut().expect("made above");
        let slot = res.slot;
        if res.busy[slot].load(Ordering::Acquire) {
            return Err(GpuError::FramesInFlight);
        }
        if coverage == Coverage::Moving {
            let key = still_key(&plan, prep);
            if res.still_key != Some(key) {
                self.keep_still_sums(res, prep, &mut counters)?;
                res.still_key = Some(key);
            }
        }
        counters.bytes_uploaded += upload(queue, &res.buffers, &plan, prep);

        // Every dispatch in order: (stage, pipeline, label, bind group, groups); the
        // coverage once, injection and mips once per bounce, visibility and shading once per
        // sample point. A round's bind group copy is its bounce or sample, a mip pass's its level.
        let mut dispatches = Vec::new();
        // With the specular cones' extra bounce, where the grid is copied for the diffuse
        // cones: before the first dispatch of the last bounce.
        let mut copy_at = None;
        let rounds = [
            (Repeat::Once, 1),
            (Repeat::PerBounce, shape.inject_passes),
            (Repeat::PerSample, shape.samples),
        ];
        for (repeat, count) in rounds {
            for round in 0..count {
                if repeat == Repeat::PerBounce && shape.extra_bounce && round + 1 == count {
                    copy_at = Some(dispatches.len());
                }
                // The passes of this renderer's `depth` (the others have no pipeline).
                let passes = PASSES
                    .iter()
                    .zip(&self.pipelines)
                    .filter_map(|(spec, pipeline)| Some((spec, pipeline.as_ref()?)));
                let runs = |spec: &PassSpec| {
                    Repeat::of(spec.stage) == repeat
                        && (plan.back_layer || !spec.back_layer)
                        && spec.mirrors.is_none_or(|m| m == plan.mirrors)
                };
                for (spec, pipeline) in passes.filter(|(spec, _)| runs(spec)) {
                    for (level, groups) in plan.groups(spec.work).into_iter().enumerate() {
                        // The footprint and empty-space passes read no `job`: any copy of the
                        // mips stage's group.
                        let copy = match spec.work {
                            Work::MipParents => level,
                            Work::FootprintWords | Work::EmptyBlocks => 0,
                            _ => round,
                        };
                        let bind_group = &res.bind_groups[spec.stage.index()][copy];
                        dispatches.push((spec.stage, pipeline, spec.label, bind_group, groups));
                    }
                }
            }
        }
        counters.dispatches += dispatches.len() as u32;
        let stamp_count = 2 * dispatches.len() as u32;
        if ctx.timestamps
            && res
                .stamps
                .as_ref()
                .is_none_or(|(q, _, _)| q.count() != stamp_count)
        {
            let bytes = stamp_count as u64 * 8;
            let buffer = |label, usage| {
                device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some(label),
                    size: bytes,
                    usage,
                    mapped_at_creation: false,
                })
            };
            res.stamps = Some((
                device.create_query_set(&wgpu::QuerySetDescriptor {
                    label: Some("stage timestamps"),
                    ty: wgpu::QueryType::Timestamp,
                    count: stamp_count,
                }),
                buffer(
                    "timestamps",
                    wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                ),
                [0, 1].map(|_| {
                    buffer(
                        "timestamps readback",
                        wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                    )
                }),
            ));
            counters.allocations += 4;
        }
        // The fragment count always: a frame whose list overflowed is an error, not an image.
        let mut reads = vec!["fragment_count"];
        if !readback.keep_image {
            reads.push("image");
        }
        if readback.grid {
            reads.extend(["grid_rg", "grid_ba"]);
            // Level 0's sides, only where the grid has them.
            if p.has(flags::ONE_SIDED) {
                reads.push("normals");
            }
            reads.extend(["footprints", "empty_space"]);
        }
        if readback.gbuffer {
            reads.extend(["depth", "winner", "pixels"]);
        }
        // Both slots' copies at once, so that the frame after this one makes none either.
        for name in &reads {
            if !res.staging[0].iter().any(|(n, _)| n == name) {
                let (_, size) = plan.read_range(name, res.buffers.get(name).expect("allocated"));
                for staging in &mut res.staging {
                    let copy = device.create_buffer(&wgpu::BufferDescriptor {
                        label: Some("readback"),
                        size,
                        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                        mapped_at_creation: false,
                    });
                    staging.push((name, copy));
                    counters.allocations += 1;
                }
            }
        }
        let upload_time = start.elapsed();

        // One submission: clear the sums, run every pass, copy the results out.
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("frame"),
        });
        for name in SUMS {
            let sums = res.buffers.get(name).expect("allocated");
            let still = match STILL_SUMS.iter().find(|(sum, _)| *sum == name) {
                Some((_, kept)) if coverage == Coverage::Moving => res.buffers.get(kept),
                _ => None,
            };
            match still {
                Some(still) => encoder.copy_buffer_to_buffer(still, 0, sums, 0, still.size()),
                None => encoder.clear_buffer(sums, 0, None),
            }
        }
        let fragment_count = res.buffers.get("fragment_count").expect("allocated");
        for (i, (_, pipeline, label, bind_group, groups)) in dispatches.iter().enumerate() {
            if copy_at == Some(i) {
                for (grid, copy) in DIFFUSE_GRID {
                    let from = res.buffers.get(grid).expect("allocated");
                    let to = res
                        .buffers
                        .get(copy)
                        .expect("allocated with the extra bounce");
                    encoder.copy_buffer_to_buffer(from, 0, to, 0, from.size());
                }
            }
            let timestamp_writes =
                res.stamps
                    .as_ref()
                    .map(|(q, _, _)| wgpu::ComputePassTimestampWrites {
                        query_set: q,
                        beginning_of_pass_write_index: Some(2 * i as u32),
                        end_of_pass_write_index: Some(2 * i as u32 + 1),
                    });
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some(label),
                timestamp_writes,
            });
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, Some(*bind_group), &[]);
            match *groups {
                Groups::Direct(x, y) => pass.dispatch_workgroups(x, y, 1),
                // Words 1..4 of the count, after the count itself.
                Groups::Indirect => pass.dispatch_workgroups_indirect(fragment_count, 4),
            }
        }
        let mut mapped: Vec<wgpu::Buffer> = Vec::new();
        for name in &reads {
            // The grid read back is the diffuse cones' (the CPU's `Frame::grid`).
            let src = res.buffers.diffuse_view(name).expect("allocated");
            let (_, dst) = res.staging[slot]
                .iter()
                .find(|(n, _)| n == name)
                .expect("made above");
            let (offset, size) = plan.read_range(name, src);
            encoder.copy_buffer_to_buffer(src, offset, dst, 0, size);
            counters.bytes_read_back += size;
            mapped.push(dst.clone());
        }
        if let Some((queries, resolve, copies)) = &res.stamps {
            encoder.resolve_query_set(queries, 0..stamp_count, resolve, 0);
            encoder.copy_buffer_to_buffer(resolve, 0, &copies[slot], 0, resolve.size());
            counters.bytes_read_back += resolve.size();
            mapped.push(copies[slot].clone());
        }
        let submission = queue.submit([encoder.finish()]);
        let submitted = Instant::now();
        counters.submissions += 1;
        for buffer in &mapped {
            buffer.slice(..).map_async(wgpu::MapMode::Read, |_| {});
        }
        let error = pollster::block_on(scope.pop());
        wgpu_error("the frame", error, ())?;
        res.busy[slot].store(true, Ordering::Release);
        res.slot = 1 - slot;
        Ok(PendingFrame {
            device: device.clone(),
            submission,
            submitted,
            mapped,
            busy: res.busy[slot].clone(),
            read: false,
            stamps: res.stamps.is_some(),
            stages: dispatches.iter().map(|d| d.0).collect(),
            readback,
            params: p.clone(),
            level_offsets: plan.level_offsets.clone(),
            fragment_capacity: plan.fragment_capacity,
            upload: upload_time,
            buffer_bytes: res.buffers.bytes,
            counters,
        })
    }
}
