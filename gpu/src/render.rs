//! One frame on the GPU: one upload of the prepared scene, the same stages as the CPU
//! reference as compute passes, one readback of the image (and, when asked, of the voxel grid
//! and the G-buffer). Each stage is its own submission so that it can be timed: by timestamp
//! queries where the adapter has them, else by the wall clock around the submission.

use std::time::{Duration, Instant};

use wgpu::util::DeviceExt;

use conetrace_shared::frame::{GBuffer, VoxelGrid, NO_TRIANGLE};
use conetrace_shared::Prepared;

use crate::context::GpuContext;
use crate::error::GpuError;
use crate::jobs::{pixel_rows, voxel_rows, JobTable};
use crate::layout;
use crate::shaders::{Module, WORKGROUP_SIZE};

/// How a binding is declared in WGSL.
#[derive(Clone, Copy)]
enum Kind {
    Read,
    ReadWrite,
    Uniform,
}

/// The bindings of each module, in binding order (they match the `@binding` declarations).
fn bindings(module: Module) -> &'static [Kind] {
    use Kind::*;
    match module {
        Module::Coverage => &[Read, Read, Read, ReadWrite, ReadWrite, ReadWrite, Read],
        Module::Radiance => &[
            Read, Read, Read, Read, Read, Read, ReadWrite, ReadWrite, ReadWrite, ReadWrite, Read,
        ],
        Module::Mips => &[Read, ReadWrite, Uniform],
        Module::Raster => &[Read, Read, ReadWrite, ReadWrite, ReadWrite, Read],
        Module::Shade => &[Read, Read, Read, Read, Read, Read, ReadWrite],
    }
}

/// A pipeline: its name, its entry point and its override constants.
type PipelineSpec = (&'static str, &'static str, &'static [(&'static str, f64)]);

/// A compiled module: its bind group layout and its pipelines by entry point.
struct Kit {
    module: Module,
    layout: wgpu::BindGroupLayout,
    pipelines: Vec<(&'static str, wgpu::ComputePipeline)>,
}

impl Kit {
    fn pipeline(&self, entry: &str) -> &wgpu::ComputePipeline {
        &self
            .pipelines
            .iter()
            .find(|(e, _)| *e == entry)
            .expect("pipeline was created")
            .1
    }
}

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

/// A frame rendered on the GPU.
#[derive(Clone, Debug)]
pub struct GpuFrame {
    pub width: u32,
    pub height: u32,
    /// Row-major RGBA8, red in the low byte: the same layout as the CPU's.
    pub image: Vec<u32>,
    pub grid: Option<VoxelGrid>,
    pub gbuffer: Option<GBuffer>,
    /// Stage times in the CPU's stage names, plus `upload` and `readback`.
    pub timings: Vec<(&'static str, Duration)>,
    pub timing_source: TimingSource,
    /// Bytes of all GPU buffers of the frame.
    pub buffer_bytes: u64,
}

/// The buffers and dispatches of one frame, before anything exists on the device.
struct Plan {
    voxels: u64,
    pixels: u64,
    level_offsets: Vec<u32>,
    grid_words: u64,
    params_words: Vec<u32>,
    vtri_words: Vec<u32>,
    rtri_words: Vec<u32>,
    material_words: Vec<u32>,
    light_words: Vec<u32>,
    voxel_table: JobTable,
    raster_table: JobTable,
    voxel_jobs: (u32, u32),
    voxel_each: (u32, u32),
    raster_jobs: (u32, u32),
    pixel_each: (u32, u32),
}

/// The compiled pipelines on one device.
pub struct GpuRenderer {
    pub context: GpuContext,
    kits: Vec<Kit>,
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

impl GpuRenderer {
    /// Opens the adapter and compiles every pipeline.
    pub fn new() -> Result<GpuRenderer, GpuError> {
        let context = GpuContext::new()?;
        let device = &context.device;
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let specs: [(Module, &[PipelineSpec]); 5] = [
            (
                Module::Coverage,
                &[
                    ("coverage_pass", "coverage_pass", &[]),
                    ("resolve_opacity", "resolve_opacity", &[]),
                ],
            ),
            (
                Module::Radiance,
                &[
                    ("radiance_pass", "radiance_pass", &[]),
                    ("resolve_voxels", "resolve_voxels", &[]),
                ],
            ),
            (Module::Mips, &[("build_mip", "build_mip", &[])]),
            (
                Module::Raster,
                &[
                    ("raster_depth", "raster_pass", &[("WINNER_PASS", 0.0)]),
                    ("raster_winner", "raster_pass", &[("WINNER_PASS", 1.0)]),
                    ("resolve_pixels", "resolve_pixels", &[]),
                ],
            ),
            (Module::Shade, &[("shade_pass", "shade_pass", &[])]),
        ];
        let mut kits = Vec::new();
        for (module, entries) in specs {
            let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(module.name()),
                source: wgpu::ShaderSource::Wgsl(module.source().into()),
            });
            let entries_layout: Vec<wgpu::BindGroupLayoutEntry> = bindings(module)
                .iter()
                .enumerate()
                .map(|(i, kind)| wgpu::BindGroupLayoutEntry {
                    binding: i as u32,
                    visibility: wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::Buffer {
                        ty: match kind {
                            Kind::Read => wgpu::BufferBindingType::Storage { read_only: true },
                            Kind::ReadWrite => {
                                wgpu::BufferBindingType::Storage { read_only: false }
                            }
                            Kind::Uniform => wgpu::BufferBindingType::Uniform,
                        },
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                })
                .collect();
            let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some(module.name()),
                entries: &entries_layout,
            });
            let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(module.name()),
                bind_group_layouts: &[Some(&layout)],
                immediate_size: 0,
            });
            let pipelines = entries
                .iter()
                .map(|(name, entry, constants)| {
                    let pipeline =
                        device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                            label: Some(name),
                            layout: Some(&pipeline_layout),
                            module: &shader,
                            entry_point: Some(entry),
                            compilation_options: wgpu::PipelineCompilationOptions {
                                constants,
                                ..Default::default()
                            },
                            cache: None,
                        });
                    (*name, pipeline)
                })
                .collect();
            kits.push(Kit {
                module,
                layout,
                pipelines,
            });
        }
        let error = pollster::block_on(scope.pop());
        wgpu_error("compiling the WGSL kernels", error, ())?;
        Ok(GpuRenderer { context, kits })
    }

    fn kit(&self, module: Module) -> &Kit {
        self.kits
            .iter()
            .find(|k| k.module == module)
            .expect("every module is compiled")
    }

    /// Workgroup counts `(x, y)` for `jobs` invocations.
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

    /// What a frame needs: every buffer's contents or size and every dispatch's workgroups,
    /// checked against the adapter's limits before anything is made on the device.
    fn plan(&self, prep: &Prepared) -> Result<Plan, GpuError> {
        let ctx = &self.context;
        let p = &prep.params;
        let voxels = (p.resolution as u64).pow(3);
        let pixels = (p.width * p.height) as u64;
        let mut level_offsets = Vec::new();
        let mut grid_words = 0u64;
        for l in 0..p.levels {
            level_offsets.push(grid_words as u32);
            grid_words += ((p.resolution >> l) as u64).pow(3);
        }

        // Every buffer's size, checked against the adapter's limits before anything is made.
        let params_words = layout::params(p, prep.lights.len() as u32, &level_offsets);
        let vtri_words = layout::voxel_triangles(&prep.voxel_triangles);
        let rtri_words = if prep.raster_triangles.is_empty() {
            vec![0; 40]
        } else {
            layout::raster_triangles(&prep.raster_triangles)
        };
        let material_words = layout::materials(&prep.materials);
        let light_words = layout::lights(&prep.lights);
        let voxel_table = JobTable::new(
            prep.voxel_triangles.iter().map(|t| voxel_rows(t, p)),
            "voxelization",
        )?;
        let raster_table = JobTable::new(
            prep.raster_triangles.iter().map(|t| pixel_rows(t, p)),
            "rasterization",
        )?;
        let sizes: [(&str, u64); 10] = [
            ("voxel triangle buffer", vtri_words.len() as u64 * 4),
            ("raster triangle buffer", rtri_words.len() as u64 * 4),
            (
                "voxelization job table",
                voxel_table.starts.len() as u64 * 4,
            ),
            (
                "rasterization job table",
                raster_table.starts.len() as u64 * 4,
            ),
            ("voxel count buffer (one u32 per voxel)", voxels * 4),
            ("voxel grid buffer (all mip levels)", grid_words * 4),
            ("G-buffer", pixels * 32),
            ("image buffer", pixels * 4),
            ("material buffer", material_words.len() as u64 * 4),
            ("light buffer", light_words.len() as u64 * 4),
        ];
        for (what, bytes) in sizes {
            for (limit, max) in [
                (
                    "max_storage_buffer_binding_size",
                    ctx.limits.max_storage_buffer_binding_size,
                ),
                ("max_buffer_size", ctx.limits.max_buffer_size),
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
        let voxel_jobs = self.groups(voxel_table.jobs() as u64, "voxelization")?;
        let voxel_each = self.groups(voxels, "voxel resolve")?;
        let raster_jobs = self.groups(raster_table.jobs() as u64, "rasterization")?;
        let pixel_each = self.groups(pixels, "shading")?;
        Ok(Plan {
            voxels,
            pixels,
            level_offsets,
            grid_words,
            params_words,
            vtri_words,
            rtri_words,
            material_words,
            light_words,
            voxel_table,
            raster_table,
            voxel_jobs,
            voxel_each,
            raster_jobs,
            pixel_each,
        })
    }

    /// Whether this adapter can render the frame (buffer sizes and workgroup counts), without
    /// rendering it: `verify` asks before spending the CPU reference's time.
    pub fn check(&self, prep: &Prepared) -> Result<(), GpuError> {
        self.plan(prep).map(|_| ())
    }

    /// Renders a prepared frame.
    pub fn render(&self, prep: &Prepared, readback: Readback) -> Result<GpuFrame, GpuError> {
        let ctx = &self.context;
        let device = &ctx.device;
        let p = &prep.params;
        let start = Instant::now();
        let Plan {
            voxels,
            pixels,
            level_offsets,
            grid_words,
            params_words,
            vtri_words,
            rtri_words,
            material_words,
            light_words,
            voxel_table,
            raster_table,
            voxel_jobs,
            voxel_each,
            raster_jobs,
            pixel_each,
        } = self.plan(prep)?;

        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let storage = wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_SRC
            | wgpu::BufferUsages::COPY_DST;
        let mut buffer_bytes = 0u64;
        let mut init = |label: &str, words: &[u32], usage: wgpu::BufferUsages| {
            buffer_bytes += words.len() as u64 * 4;
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytemuck::cast_slice(words),
                usage,
            })
        };
        let params = init("params", &params_words, storage);
        let vtris = init("voxel triangles", &vtri_words, storage);
        let rtris = init("raster triangles", &rtri_words, storage);
        let materials = init("materials", &material_words, storage);
        let lights = init("lights", &light_words, storage);
        let lut = init("gamma lut", &prep.gamma_lut, storage);
        let voxel_starts = init("voxelization jobs", &voxel_table.starts, storage);
        let raster_starts = init("rasterization jobs", &raster_table.starts, storage);
        let depth = init("depth", &vec![u32::MAX; pixels as usize], storage);
        let winner = init("winner", &vec![NO_TRIANGLE; pixels as usize], storage);
        let mip_jobs: Vec<wgpu::Buffer> = (0..p.levels.saturating_sub(1))
            .map(|l| init("mip job", &[l, 0, 0, 0], wgpu::BufferUsages::UNIFORM))
            .collect();
        let mut zeroed = |label: &str, bytes: u64| {
            buffer_bytes += bytes;
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: bytes,
                usage: storage,
                mapped_at_creation: false,
            })
        };
        let counts = zeroed("counts", voxels * 4);
        let alpha_sums = zeroed("alpha sums", voxels * 4);
        let opacity = zeroed("opacity", voxels * 4);
        let sums = [
            zeroed("red sums", voxels * 4),
            zeroed("green sums", voxels * 4),
            zeroed("blue sums", voxels * 4),
        ];
        let grid = zeroed("grid", grid_words * 4);
        let gpixels = zeroed("g-buffer", pixels * 32);
        let image = zeroed("image", pixels * 4);

        let bind = |module: Module, buffers: &[&wgpu::Buffer]| {
            let entries: Vec<wgpu::BindGroupEntry> = buffers
                .iter()
                .enumerate()
                .map(|(i, b)| wgpu::BindGroupEntry {
                    binding: i as u32,
                    resource: b.as_entire_binding(),
                })
                .collect();
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(module.name()),
                layout: &self.kit(module).layout,
                entries: &entries,
            })
        };
        let coverage_bg = bind(
            Module::Coverage,
            &[
                &params,
                &vtris,
                &materials,
                &counts,
                &alpha_sums,
                &opacity,
                &voxel_starts,
            ],
        );
        let radiance_bg = bind(
            Module::Radiance,
            &[
                &params,
                &vtris,
                &materials,
                &lights,
                &counts,
                &opacity,
                &sums[0],
                &sums[1],
                &sums[2],
                &grid,
                &voxel_starts,
            ],
        );
        let mip_bgs: Vec<wgpu::BindGroup> = mip_jobs
            .iter()
            .map(|j| bind(Module::Mips, &[&params, &grid, j]))
            .collect();
        let raster_bg = bind(
            Module::Raster,
            &[&params, &rtris, &depth, &winner, &gpixels, &raster_starts],
        );
        let shade_bg = bind(
            Module::Shade,
            &[&params, &materials, &lights, &grid, &gpixels, &lut, &image],
        );
        let upload = start.elapsed();

        // The stages, each a list of (module, pipeline, bind group, workgroups).
        type Pass<'a> = (Module, &'static str, &'a wgpu::BindGroup, (u32, u32));
        let mut stages: Vec<(&'static str, Vec<Pass>)> = vec![
            (
                "voxelize",
                vec![
                    (Module::Coverage, "coverage_pass", &coverage_bg, voxel_jobs),
                    (
                        Module::Coverage,
                        "resolve_opacity",
                        &coverage_bg,
                        voxel_each,
                    ),
                ],
            ),
            (
                "inject",
                vec![
                    (Module::Radiance, "radiance_pass", &radiance_bg, voxel_jobs),
                    (Module::Radiance, "resolve_voxels", &radiance_bg, voxel_each),
                ],
            ),
        ];
        let mut mip_passes = Vec::new();
        for (l, bg) in mip_bgs.iter().enumerate() {
            let parent = ((p.resolution >> (l + 1)) as u64).pow(3);
            mip_passes.push((Module::Mips, "build_mip", bg, self.groups(parent, "mips")?));
        }
        stages.push(("mips", mip_passes));
        stages.push((
            "visibility",
            vec![
                (Module::Raster, "raster_depth", &raster_bg, raster_jobs),
                (Module::Raster, "raster_winner", &raster_bg, raster_jobs),
                (Module::Raster, "resolve_pixels", &raster_bg, pixel_each),
            ],
        ));
        stages.push((
            "cone trace",
            vec![(Module::Shade, "shade_pass", &shade_bg, pixel_each)],
        ));

        let pass_count: u32 = stages.iter().map(|(_, passes)| passes.len() as u32).sum();
        let queries = ctx.timestamps.then(|| {
            device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("stage timestamps"),
                ty: wgpu::QueryType::Timestamp,
                count: 2 * pass_count,
            })
        });
        let mut timings = vec![("upload", upload)];
        let mut query = 0u32;
        for (name, passes) in &stages {
            let t = Instant::now();
            let mut encoder = device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some(name) });
            for (module, entry, bg, (x, y)) in passes {
                let timestamp_writes = queries.as_ref().map(|q| wgpu::ComputePassTimestampWrites {
                    query_set: q,
                    beginning_of_pass_write_index: Some(query),
                    end_of_pass_write_index: Some(query + 1),
                });
                query += 2;
                let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some(entry),
                    timestamp_writes,
                });
                pass.set_pipeline(self.kit(*module).pipeline(entry));
                pass.set_bind_group(0, Some(*bg), &[]);
                pass.dispatch_workgroups(*x, *y, 1);
            }
            ctx.queue.submit([encoder.finish()]);
            device
                .poll(wgpu::PollType::wait_indefinitely())
                .map_err(|e| GpuError::Wgpu {
                    during: format!("the {name} stage"),
                    message: e.to_string(),
                })?;
            timings.push((*name, t.elapsed()));
        }

        // Readback.
        let t = Instant::now();
        let mut reads: Vec<(&wgpu::Buffer, u64)> = vec![(&image, pixels * 4)];
        if readback.grid {
            reads.push((&grid, grid_words * 4));
        }
        if readback.gbuffer {
            reads.push((&depth, pixels * 4));
            reads.push((&winner, pixels * 4));
            reads.push((&gpixels, pixels * 32));
        }
        let query_bytes = 2 * pass_count as u64 * 8;
        let query_buffer = queries.as_ref().map(|_| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("timestamps"),
                size: query_bytes,
                usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            })
        });
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("readback"),
        });
        if let (Some(q), Some(qb)) = (&queries, &query_buffer) {
            encoder.resolve_query_set(q, 0..2 * pass_count, qb, 0);
        }
        let mut staging: Vec<wgpu::Buffer> = Vec::new();
        let mut copy = |encoder: &mut wgpu::CommandEncoder, src: &wgpu::Buffer, bytes: u64| {
            let dst = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("readback"),
                size: bytes,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            encoder.copy_buffer_to_buffer(src, 0, &dst, 0, bytes);
            staging.push(dst);
        };
        for (src, bytes) in &reads {
            copy(&mut encoder, src, *bytes);
        }
        if let Some(qb) = &query_buffer {
            copy(&mut encoder, qb, query_bytes);
        }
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
        let words: Vec<Vec<u32>> = staging
            .iter()
            .map(|b| {
                let data = b.slice(..).get_mapped_range().map_err(|e| GpuError::Wgpu {
                    during: "mapping a readback buffer".into(),
                    message: e.to_string(),
                })?;
                Ok(bytemuck::cast_slice::<u8, u32>(&data).to_vec())
            })
            .collect::<Result<_, GpuError>>()?;
        timings.push(("readback", t.elapsed()));

        let mut timing_source = TimingSource::WallClock;
        if let Some(stamps) = query_buffer.as_ref().and_then(|_| words.last()) {
            timing_source = TimingSource::Timestamps;
            let period = ctx.queue.get_timestamp_period() as f64;
            let ticks = |i: usize| stamps[2 * i] as u64 | ((stamps[2 * i + 1] as u64) << 32);
            let mut q = 0;
            for (stage_index, (_, passes)) in stages.iter().enumerate() {
                let mut ns = 0.0;
                for _ in passes {
                    ns += ticks(q + 1).saturating_sub(ticks(q)) as f64 * period;
                    q += 2;
                }
                timings[1 + stage_index].1 = Duration::from_nanos(ns as u64);
            }
        }
        let gpu_total: Duration = timings[1..1 + stages.len()].iter().map(|t| t.1).sum();
        timings.push(("total", gpu_total));

        let grid_out = readback.grid.then(|| {
            let all = &words[1];
            let levels = (0..p.levels as usize)
                .map(|l| {
                    let from = level_offsets[l] as usize;
                    all[from..from + ((p.resolution >> l) as usize).pow(3)].to_vec()
                })
                .collect();
            VoxelGrid {
                resolution: p.resolution,
                levels,
            }
        });
        let gbuffer = readback.gbuffer.then(|| {
            let base = 1 + readback.grid as usize;
            let g = &words[base + 2];
            let at = |px: usize, k: usize| g[8 * px + k];
            GBuffer {
                width: p.width,
                height: p.height,
                depth: words[base].clone(),
                triangle: words[base + 1].clone(),
                position: (0..pixels as usize)
                    .map(|px| [0, 1, 2].map(|k| at(px, k) as i32))
                    .collect(),
                normal: (0..pixels as usize)
                    .map(|px| [4, 5, 6].map(|k| at(px, k) as i32))
                    .collect(),
                material: (0..pixels as usize).map(|px| at(px, 3)).collect(),
            }
        });
        Ok(GpuFrame {
            width: p.width,
            height: p.height,
            image: words[0].clone(),
            grid: grid_out,
            gbuffer,
            timings,
            timing_source,
            buffer_bytes,
        })
    }
}
