//! Presenting frames in a window (`conetrace view`): a wgpu surface and one render pass
//! (`gpu/present/present.wgsl`) that copies a frame's bytes onto the surface texture through
//! a non-sRGB view, so the window shows exactly the bytes `render` writes to a PNG. Where the
//! surface allows copies out of it, [`Presenter::present`] can also read the presented
//! texture back: the screenshot is what was on screen, not a second render.

use crate::context::GpuContext;
use crate::error::GpuError;

/// Where the frame to present is: in host memory (uploaded first), or already in a GPU
/// buffer of the same device (the renderer's image, presented without a readback).
#[derive(Clone, Copy)]
pub enum FrameSource<'a> {
    Pixels(&'a [u32]),
    Buffer(&'a wgpu::Buffer),
}

/// A window's surface and the pass that draws frames on it.
pub struct Presenter {
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    /// The view format: the surface's own with any sRGB suffix removed.
    view_format: wgpu::TextureFormat,
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    size: wgpu::Buffer,
    image: Option<wgpu::Buffer>,
    /// Whether the surface texture can be copied out (for screenshots).
    pub can_capture: bool,
}

fn error(during: &str, message: impl ToString) -> GpuError {
    GpuError::Wgpu {
        during: during.into(),
        message: message.to_string(),
    }
}

impl Presenter {
    /// A surface for `window` (anything wgpu can make a surface of, such as a winit window
    /// in an `Arc`) of `width × height` pixels.
    pub fn new(
        gpu: &GpuContext,
        window: impl Into<wgpu::SurfaceTarget<'static>>,
        width: u32,
        height: u32,
    ) -> Result<Presenter, GpuError> {
        let surface = gpu
            .instance
            .create_surface(window)
            .map_err(|e| error("creating the window's surface", e))?;
        if !gpu.wgpu_adapter.is_surface_supported(&surface) {
            return Err(error(
                "creating the window's surface",
                format!("adapter {} cannot present to this window", gpu.adapter.name),
            ));
        }
        let caps = surface.get_capabilities(&gpu.wgpu_adapter);
        // An 8-bit RGBA or BGRA format, so that the frame's bytes fit it exactly.
        let format = caps
            .formats
            .iter()
            .copied()
            .find(|f| {
                matches!(
                    f.remove_srgb_suffix(),
                    wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Rgba8Unorm
                )
            })
            .ok_or_else(|| {
                error(
                    "creating the window's surface",
                    format!("no 8-bit RGBA surface format among {:?}", caps.formats),
                )
            })?;
        let view_format = format.remove_srgb_suffix();
        let can_capture = caps.usages.contains(wgpu::TextureUsages::COPY_SRC);
        let mut usage = wgpu::TextureUsages::RENDER_ATTACHMENT;
        if can_capture {
            usage |= wgpu::TextureUsages::COPY_SRC;
        }
        let config = wgpu::SurfaceConfiguration {
            usage,
            format,
            width: width.max(1),
            height: height.max(1),
            present_mode: wgpu::PresentMode::AutoVsync,
            desired_maximum_frame_latency: 2,
            color_space: wgpu::SurfaceColorSpace::Auto,
            alpha_mode: caps.alpha_modes[0],
            view_formats: if view_format == format {
                vec![]
            } else {
                vec![view_format]
            },
        };
        surface.configure(&gpu.device, &config);

        let device = &gpu.device;
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("present"),
            source: wgpu::ShaderSource::Wgsl(include_str!("../present/present.wgsl").into()),
        });
        let entry = |binding, ty| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("present"),
            entries: &[
                entry(0, wgpu::BufferBindingType::Uniform),
                entry(1, wgpu::BufferBindingType::Storage { read_only: true }),
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("present"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("present"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("cover"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("copy_pixel"),
                compilation_options: Default::default(),
                targets: &[Some(view_format.into())],
            }),
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: wgpu::MultisampleState::default(),
            multiview_mask: None,
            cache: None,
        });
        let size = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("present size"),
            size: 16,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Ok(Presenter {
            surface,
            config,
            view_format,
            pipeline,
            layout,
            size,
            image: None,
            can_capture,
        })
    }

    /// The surface's size, after the window's changed.
    pub fn resize(&mut self, gpu: &GpuContext, width: u32, height: u32) {
        self.config.width = width.max(1);
        self.config.height = height.max(1);
        self.surface.configure(&gpu.device, &self.config);
    }

    /// Draws a `width × height` frame (RGBA8, red in the low byte) on the surface and
    /// presents it; with `capture`, also returns the surface texture's pixels as presented,
    /// in the same layout (cropped to the frame). A surface that cannot be copied out
    /// captures nothing from a [`FrameSource::Buffer`] (ask for the pixels instead).
    pub fn present(
        &mut self,
        gpu: &GpuContext,
        frame: FrameSource<'_>,
        width: u32,
        height: u32,
        capture: bool,
    ) -> Result<Option<Vec<u32>>, GpuError> {
        let (device, queue) = (&gpu.device, &gpu.queue);
        let texture = match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t)
            | wgpu::CurrentSurfaceTexture::Suboptimal(t) => t,
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                self.surface.configure(device, &self.config);
                return Ok(None);
            }
            _ => return Ok(None),
        };
        let image = match frame {
            FrameSource::Buffer(buffer) => buffer,
            FrameSource::Pixels(pixels) => {
                let bytes = (pixels.len() * 4) as u64;
                if self.image.as_ref().is_none_or(|b| b.size() != bytes) {
                    self.image = Some(device.create_buffer(&wgpu::BufferDescriptor {
                        label: Some("present image"),
                        size: bytes,
                        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                        mapped_at_creation: false,
                    }));
                }
                let image = self.image.as_ref().expect("made above");
                queue.write_buffer(image, 0, bytemuck::cast_slice(pixels));
                image
            }
        };
        queue.write_buffer(&self.size, 0, bytemuck::cast_slice(&[width, height, 0, 0]));
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("present"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: self.size.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: image.as_entire_binding(),
                },
            ],
        });
        let view = texture.texture.create_view(&wgpu::TextureViewDescriptor {
            format: Some(self.view_format),
            ..Default::default()
        });
        let mut encoder = device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("present"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                ..Default::default()
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &bind_group, &[]);
            pass.draw(0..3, 0..1);
        }
        // Rows of a texture copy are padded to 256 bytes.
        let (w, h) = (width.min(self.config.width), height.min(self.config.height));
        let row = (w * 4).div_ceil(256) * 256;
        let staging = (capture && self.can_capture).then(|| {
            let staging = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("screenshot"),
                size: (row * h) as u64,
                usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                mapped_at_creation: false,
            });
            encoder.copy_texture_to_buffer(
                texture.texture.as_image_copy(),
                wgpu::TexelCopyBufferInfo {
                    buffer: &staging,
                    layout: wgpu::TexelCopyBufferLayout {
                        offset: 0,
                        bytes_per_row: Some(row),
                        rows_per_image: Some(h),
                    },
                },
                wgpu::Extent3d {
                    width: w,
                    height: h,
                    depth_or_array_layers: 1,
                },
            );
            staging
        });
        queue.submit([encoder.finish()]);
        let captured = match staging {
            Some(staging) => {
                staging.slice(..).map_async(wgpu::MapMode::Read, |_| {});
                device
                    .poll(wgpu::PollType::wait_indefinitely())
                    .map_err(|e| error("reading the screenshot", e))?;
                let data = staging
                    .slice(..)
                    .get_mapped_range()
                    .map_err(|e| error("reading the screenshot", e))?;
                let bgra = matches!(self.view_format, wgpu::TextureFormat::Bgra8Unorm);
                let mut pixels = Vec::with_capacity((w * h) as usize);
                for y in 0..h as usize {
                    for x in 0..w as usize {
                        let at = y * row as usize + x * 4;
                        let [a, b, c, d] = [data[at], data[at + 1], data[at + 2], data[at + 3]];
                        // Back to red in the low byte.
                        let rgba = if bgra { [c, b, a, d] } else { [a, b, c, d] };
                        pixels.push(u32::from_le_bytes(rgba));
                    }
                }
                Some(pixels)
            }
            None => match frame {
                FrameSource::Pixels(pixels) if capture => Some(pixels.to_vec()),
                _ => None,
            },
        };
        queue.present(texture);
        Ok(captured)
    }
}
