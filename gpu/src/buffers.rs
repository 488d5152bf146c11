//! The buffers of a frame, one per WGSL binding name, and each stage's bind groups built from
//! the bindings naga reads in its WGSL.

use wgpu::util::DeviceExt;

use conetrace_shared::frame::NO_TRIANGLE;
use conetrace_shared::{Prepared, Stage};

use crate::error::GpuError;
use crate::layout::{GpuMipJob, GpuPixel};
use crate::plan::Plan;
use crate::shaders::Binding;

/// A stage's compiled module: its bindings (from the WGSL) and bind group layout.
pub struct StageKit {
    pub stage: Stage,
    pub bindings: Vec<Binding>,
    pub layout: wgpu::BindGroupLayout,
}

/// The buffers of one frame, by the WGSL name they are bound as.
pub struct FrameBuffers {
    named: Vec<(&'static str, wgpu::Buffer)>,
    voxel_jobs: wgpu::Buffer,
    pixel_jobs: wgpu::Buffer,
    /// One uniform per mip pass: the child level it reads.
    mip_jobs: Vec<wgpu::Buffer>,
    pub bytes: u64,
}

impl FrameBuffers {
    pub fn get(&self, name: &str) -> Option<&wgpu::Buffer> {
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

/// Creates and fills every buffer of the frame.
pub fn allocate(device: &wgpu::Device, plan: &Plan, prep: &Prepared) -> FrameBuffers {
    let storage =
        wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST;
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
pub fn bind(
    device: &wgpu::Device,
    kits: &[StageKit],
    buffers: &FrameBuffers,
) -> Result<Vec<Vec<wgpu::BindGroup>>, GpuError> {
    let mut out = Vec::new();
    for kit in kits {
        let copies = if kit.stage == Stage::Mips {
            buffers.mip_jobs.len()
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
