//! The buffers of a frame, one per WGSL binding name, and each stage's bind groups built from
//! the bindings naga reads in its WGSL. They are made once per frame shape (`Plan::shape`)
//! and reused: a later frame of the same shape only writes its inputs into them and clears
//! the sums on the GPU.

use conetrace_shared::log2::{log2_fraction_words, LOG2_FRACTION_WORDS};
use conetrace_shared::samples::sample_points;
use conetrace_shared::{Prepared, Stage};

use crate::error::GpuError;
use crate::layout::{GpuJobIndex, GpuPixelSample};
use crate::plan::{Plan, Shape};
use crate::shaders::Binding;

/// A stage's compiled module: its bindings (from the WGSL) and bind group layout.
pub struct StageKit {
    pub stage: Stage,
    pub bindings: Vec<Binding>,
    pub layout: wgpu::BindGroupLayout,
}

/// The buffers that the atomic sums accumulate into, and the fragment list's count: zeroed at
/// the start of every frame (or, in an animation, started from the still triangles' own).
pub const SUMS: [&str; 9] = [
    "counts",
    "alpha_sums",
    "normal_x",
    "normal_y",
    "normal_z",
    "sum_r",
    "sum_g",
    "sum_b",
    "fragment_count",
];

/// The sums of the coverage pass that an animation keeps for its still triangles, each with
/// the copy it is kept in (made once; each frame's moving triangles are added on top of it).
pub const STILL_SUMS: [(&str, &str); 6] = [
    ("counts", "still_counts"),
    ("alpha_sums", "still_alpha_sums"),
    ("normal_x", "still_normal_x"),
    ("normal_y", "still_normal_y"),
    ("normal_z", "still_normal_z"),
    ("fragment_count", "still_fragment_count"),
];

/// The grid's two halves, each with the copy the diffuse cones read in a frame with the
/// specular cones' extra bounce (made before it: `Shape::extra_bounce`).
pub const DIFFUSE_GRID: [(&str, &str); 2] = [("grid_rg", "diffuse_rg"), ("grid_ba", "diffuse_ba")];

/// The buffers of frames of one shape, by the name they are bound as.
pub struct FrameBuffers {
    pub shape: Shape,
    named: Vec<(&'static str, wgpu::Buffer)>,
    /// One uniform per mip pass: the child level of the first level it builds.
    mip_jobs: Vec<wgpu::Buffer>,
    /// One uniform per sample point: the visibility and shade passes of that sample read it.
    pixel_samples: Vec<wgpu::Buffer>,
    /// One uniform per inject pass (`Shape::inject_passes`): that pass's index.
    bounce_jobs: Vec<wgpu::Buffer>,
    /// Bytes of all buffers.
    pub bytes: u64,
}

impl FrameBuffers {
    pub fn get(&self, name: &str) -> Option<&wgpu::Buffer> {
        self.named.iter().find(|(n, _)| *n == name).map(|(_, b)| b)
    }

    /// The buffer `name`, or for a half of the grid the one the diffuse cones read: its copy
    /// where the frame has one ([`DIFFUSE_GRID`]).
    pub fn diffuse_view(&self, name: &str) -> Option<&wgpu::Buffer> {
        let copy = DIFFUSE_GRID.iter().find(|(half, _)| *half == name);
        copy.and_then(|(_, copy)| self.get(copy))
            .or_else(|| self.get(name))
    }

    /// The buffer bound as `name` in `stage`'s module, for the `copy`-th bind group of the
    /// stage. `job_starts` is the job table of whatever the stage walks (`jobs.wgsl` reads it
    /// under one name); `job` is the mips pass's level.
    fn for_binding(&self, stage: Stage, name: &str, copy: usize) -> Option<&wgpu::Buffer> {
        match (stage, name) {
            (Stage::Visibility, "job_starts") => self.get("pixel_job_starts"),
            // The coverage pass's own table where a frame has one (an animation's).
            (Stage::Voxelize, "job_starts") => self
                .get("coverage_job_starts")
                .or_else(|| self.get("voxel_job_starts")),
            (_, "job_starts") => self.get("voxel_job_starts"),
            (Stage::Mips, "job") => self.mip_jobs.get(copy),
            (_, "pixel_sample") => self.pixel_samples.get(copy),
            (_, "bounce") => self.bounce_jobs.get(copy),
            // With the specular cones' extra bounce, the grid ends one bounce beyond the
            // diffuse cones', which read the copy made before it; the other cones read the
            // grid itself, as every cone does without one.
            (Stage::Shade, "grid_rg" | "grid_ba") => self.diffuse_view(name),
            // The inject stage writes the grid, and its cones never read these.
            (Stage::Inject, "ahead_rg" | "ahead_ba") => self.get("no_ahead"),
            (_, "ahead_rg") => self.get("grid_rg"),
            (_, "ahead_ba") => self.get("grid_ba"),
            _ => self.get(name),
        }
    }
}

/// A uniform buffer holding `value`, written once.
fn uniform<T: bytemuck::Pod>(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    label: &str,
    value: &T,
) -> wgpu::Buffer {
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: size_of::<T>() as u64,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    queue.write_buffer(&buffer, 0, bytemuck::bytes_of(value));
    buffer
}

/// Creates every buffer of a frame shape (wgpu zeroes them); the mip jobs, the sample points
/// and the `log2` table, which depend on the shape alone or on nothing, are written once
/// here. Returns the buffers and the bytes uploaded.
pub fn allocate(device: &wgpu::Device, queue: &wgpu::Queue, shape: &Shape) -> (FrameBuffers, u64) {
    let storage =
        wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST;
    let named: Vec<(&'static str, wgpu::Buffer)> = shape
        .sizes
        .iter()
        .map(|&(name, size)| {
            // The fragment count holds the inject stage's indirect dispatch too.
            let indirect = match name {
                "fragment_count" => wgpu::BufferUsages::INDIRECT,
                _ => wgpu::BufferUsages::empty(),
            };
            let buffer = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(name),
                size,
                usage: storage | indirect,
                mapped_at_creation: false,
            });
            (name, buffer)
        })
        .collect();
    let indices = |label, count: usize, step: u32| {
        (0..count as u32)
            .map(|k| {
                let index = k * step;
                let job = GpuJobIndex {
                    index,
                    _pad: [0; 3],
                };
                uniform(device, queue, label, &job)
            })
            .collect()
    };
    let mip_jobs = indices("mip job", shape.mip_passes, shape.mip_levels_per_pass);
    let points = sample_points(shape.samples as u32);
    let pixel_samples = (0..)
        .zip(points)
        .map(|(index, point)| {
            let sample = GpuPixelSample {
                point,
                index,
                _pad: 0,
            };
            uniform(device, queue, "pixel sample", &sample)
        })
        .collect();
    let bounce_jobs = indices("bounce job", shape.inject_passes, 1);
    let log2 = log2_fraction_words();
    let table = named.iter().find(|(n, _)| *n == "log2_fractions");
    let table = table.expect("every frame has the log2 table");
    queue.write_buffer(&table.1, 0, bytemuck::cast_slice(&log2));
    let uniforms = ((shape.mip_passes + shape.inject_passes) * size_of::<GpuJobIndex>()
        + shape.samples * size_of::<GpuPixelSample>()) as u64;
    let bytes = shape.sizes.iter().map(|(_, s)| s).sum::<u64>() + uniforms;
    let buffers = FrameBuffers {
        shape: shape.clone(),
        named,
        mip_jobs,
        pixel_samples,
        bounce_jobs,
        bytes,
    };
    (buffers, uniforms + 4 * LOG2_FRACTION_WORDS as u64)
}

/// Writes a frame's inputs into its buffers; returns the bytes uploaded.
pub fn upload(queue: &wgpu::Queue, buffers: &FrameBuffers, plan: &Plan, prep: &Prepared) -> u64 {
    let coverage = plan.coverage_table.as_ref().map(|t| t.starts.as_slice());
    let inputs: [(&str, &[u8]); 16] = [
        ("params", bytemuck::bytes_of(&plan.params)),
        (
            "voxel_triangles",
            bytemuck::cast_slice(&plan.voxel_triangles),
        ),
        (
            "raster_triangles",
            bytemuck::cast_slice(&plan.raster_triangles),
        ),
        ("materials", bytemuck::cast_slice(&plan.materials)),
        ("lights", bytemuck::cast_slice(&plan.lights)),
        (
            "caustic_samples",
            bytemuck::cast_slice(&plan.caustic_samples),
        ),
        (
            "caustic_bins",
            bytemuck::cast_slice(&prep.caustics.bin_starts),
        ),
        ("emitter_scales", bytemuck::cast_slice(&prep.emitter_scales)),
        ("shadow_nodes", bytemuck::cast_slice(&plan.shadow_nodes)),
        (
            "shadow_triangles",
            bytemuck::cast_slice(&plan.shadow_triangles),
        ),
        ("gamma_lut", bytemuck::cast_slice(&prep.gamma_lut)),
        ("cone_steps", bytemuck::cast_slice(&plan.cone_steps)),
        ("opacity_scale", bytemuck::cast_slice(&prep.opacity_scale)),
        (
            "voxel_job_starts",
            bytemuck::cast_slice(&plan.voxel_table.starts),
        ),
        (
            "coverage_job_starts",
            bytemuck::cast_slice(coverage.unwrap_or_default()),
        ),
        (
            "pixel_job_starts",
            bytemuck::cast_slice(&plan.raster_table.starts),
        ),
    ];
    let mut bytes = 0;
    for (name, data) in inputs {
        if data.is_empty() {
            continue;
        }
        let buffer = buffers.get(name).expect("every input has its buffer");
        queue.write_buffer(buffer, 0, data);
        bytes += data.len() as u64;
    }
    bytes
}

/// Each stage's bind groups, built from its WGSL bindings by name: one per stage, or one per
/// uniform the stage binds a copy of: per mip pass (mips), per bounce (inject), per sample
/// point (visibility, shade).
pub fn bind(
    device: &wgpu::Device,
    kits: &[StageKit],
    buffers: &FrameBuffers,
) -> Result<Vec<Vec<wgpu::BindGroup>>, GpuError> {
    let mut out = Vec::new();
    for kit in kits {
        let binds = |name: &str| kit.bindings.iter().any(|b| b.name == name);
        let copies = if kit.stage == Stage::Mips {
            buffers.mip_jobs.len()
        } else if binds("pixel_sample") {
            buffers.pixel_samples.len()
        } else if binds("bounce") {
            buffers.bounce_jobs.len()
        } else {
            1
        };
        let mut groups = Vec::new();
        for copy in 0..copies {
            let mut entries = Vec::new();
            for b in &kit.bindings {
                let buffer = buffers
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
