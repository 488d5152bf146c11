//! Adapter and device: the Vulkan backend (the GL backend loses WGSL's integer semantics for
//! `%`, `/` and float-to-int conversion), the adapter's own limits, timestamps when offered.

use crate::error::GpuError;

/// A description of one adapter and the limits that matter here.
#[derive(Clone, Debug)]
pub struct AdapterSummary {
    pub name: String,
    pub backend: String,
    pub device_type: String,
    pub driver: String,
    pub max_storage_buffer_binding_size: u64,
    pub max_buffer_size: u64,
    pub max_storage_buffers_per_shader_stage: u32,
    pub max_compute_workgroups_per_dimension: u32,
    pub timestamps: bool,
    /// 64-bit integers and every 64-bit atomic in shaders, which a one-pass rasterizer (an
    /// atomic minimum of `(depth, triangle)`, #14) needs; `conetrace adapters` says.
    pub int64_atomics: bool,
}

/// 64-bit integers and all 64-bit atomic operations in shaders.
pub const INT64_ATOMICS: wgpu::Features =
    wgpu::Features::SHADER_INT64.union(wgpu::Features::SHADER_INT64_ATOMIC_ALL_OPS);

impl AdapterSummary {
    fn of(adapter: &wgpu::Adapter) -> AdapterSummary {
        let info = adapter.get_info();
        let limits = adapter.limits();
        AdapterSummary {
            name: info.name,
            backend: format!("{:?}", info.backend),
            device_type: format!("{:?}", info.device_type),
            driver: format!("{} {}", info.driver, info.driver_info)
                .trim()
                .to_string(),
            max_storage_buffer_binding_size: limits.max_storage_buffer_binding_size,
            max_buffer_size: limits.max_buffer_size,
            max_storage_buffers_per_shader_stage: limits.max_storage_buffers_per_shader_stage,
            max_compute_workgroups_per_dimension: limits.max_compute_workgroups_per_dimension,
            timestamps: adapter.features().contains(wgpu::Features::TIMESTAMP_QUERY),
            int64_atomics: adapter.features().contains(INT64_ATOMICS),
        }
    }
}

impl std::fmt::Display for AdapterSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} ({}, {}, driver {}): max storage binding {} MiB, max buffer {} MiB, {} storage buffers per stage, {} workgroups per dimension, timestamps {}, 64-bit atomics {}",
            self.name,
            self.backend,
            self.device_type,
            self.driver,
            self.max_storage_buffer_binding_size >> 20,
            self.max_buffer_size >> 20,
            self.max_storage_buffers_per_shader_stage,
            self.max_compute_workgroups_per_dimension,
            if self.timestamps { "yes" } else { "no" },
            if self.int64_atomics { "yes" } else { "no" }
        )
    }
}

/// A Vulkan instance; with the display of a window when frames are to be presented in it.
fn instance(display: Option<Box<dyn wgpu::wgt::WgpuHasDisplayHandle>>) -> wgpu::Instance {
    let descriptor = match display {
        Some(d) => wgpu::InstanceDescriptor::new_with_display_handle_from_env(d),
        None => wgpu::InstanceDescriptor::new_without_display_handle_from_env(),
    };
    wgpu::Instance::new(wgpu::InstanceDescriptor {
        backends: wgpu::Backends::VULKAN,
        ..descriptor
    })
}

/// Every Vulkan adapter on this machine.
pub fn list_adapters() -> Vec<AdapterSummary> {
    let adapters = pollster::block_on(instance(None).enumerate_adapters(wgpu::Backends::VULKAN));
    adapters.iter().map(AdapterSummary::of).collect()
}

/// The device every GPU frame runs on.
pub struct GpuContext {
    /// The instance and adapter, for a window's surface (`conetrace view`).
    pub instance: wgpu::Instance,
    pub wgpu_adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub adapter: AdapterSummary,
    pub limits: wgpu::Limits,
    pub timestamps: bool,
}

impl GpuContext {
    /// The high-performance Vulkan adapter, with its own limits requested; it must allow
    /// `storage_buffers` storage buffers per shader stage; `display`: the display of the
    /// window it will present to, if any.
    pub fn new(
        storage_buffers: u32,
        display: Option<Box<dyn wgpu::wgt::WgpuHasDisplayHandle>>,
    ) -> Result<GpuContext, GpuError> {
        let instance = instance(display);
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            ..Default::default()
        }))
        .map_err(|e| GpuError::NoAdapter(e.to_string()))?;
        let summary = AdapterSummary::of(&adapter);
        if summary.max_storage_buffers_per_shader_stage < storage_buffers {
            return Err(GpuError::Limit {
                limit: "max_storage_buffers_per_shader_stage",
                have: summary.max_storage_buffers_per_shader_stage as u64,
                need: storage_buffers as u64,
            });
        }
        let limits = adapter.limits();
        let timestamps = summary.timestamps;
        let mut features = wgpu::Features::empty();
        if timestamps {
            features |= wgpu::Features::TIMESTAMP_QUERY;
        }
        if summary.int64_atomics {
            features |= INT64_ATOMICS;
        }
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("conetrace"),
            required_features: features,
            required_limits: limits.clone(),
            ..Default::default()
        }))
        .map_err(|e| GpuError::Device {
            adapter: summary.name.clone(),
            message: e.to_string(),
        })?;
        Ok(GpuContext {
            instance,
            wgpu_adapter: adapter,
            device,
            queue,
            adapter: summary,
            limits,
            timestamps,
        })
    }
}
