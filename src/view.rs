//! `conetrace view`: the scene live in a window (winit), rendered every frame by the
//! persistent GPU renderer (or the CPU reference) and presented by
//! [`conetrace_gpu::Presenter`], which puts the frame's bytes on screen unchanged. Orbit and
//! fly the camera, toggle lighting terms, switch the voxel resolution and voxelization mode,
//! look at each mip level of the voxel grid, play an animation; the title bar shows the
//! adapter, the frame rate and each stage's time.
//!
//! `--screenshot FILE --exit-after-frames N` renders N frames in the real window and saves the
//! last one as presented (read back from the surface texture where the surface allows it).

use crate::tell;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use glam::Vec3;
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{KeyCode, PhysicalKey};
use winit::window::{Window, WindowId};

use conetrace_gpu::{FrameSource, GpuRenderer, Presenter, Readback};
use conetrace_reference as reference;
use conetrace_shared::animation::Animation;
use conetrace_shared::scene::MAX_IMAGE_SIDE;
use conetrace_shared::settings::MAX_BOUNCES;
use conetrace_shared::{
    prepare, DirectShadows, Named, Scene, Settings, StageTimes, Toggle, VoxelizeMode,
};

use crate::overrides::{animated_scene, Overrides};
use crate::view_camera::CameraState;
use crate::voxel_view::voxel_view;
use crate::write_png;

/// What `view` was asked for.
pub struct ViewOptions {
    pub scene: String,
    pub overrides: Overrides,
    /// Render on the CPU reference instead of the GPU.
    pub cpu: bool,
    pub threads: Option<u64>,
    pub screenshot: Option<PathBuf>,
    pub exit_after_frames: Option<u32>,
}

/// The keys, printed when the window opens.
pub const KEYS: &str = "\
mouse drag: orbit · right drag: look around · wheel: zoom · W A S D Q E: fly
1-8: toggle direct, indirect-diffuse, indirect-specular, shadows, refraction,
     ambient-occlusion, shadowed-injection, dither
V: voxel resolution 32/64/128 · M: surface/conservative voxelization
B: bounces 1-4 · N: samples per pixel 1/4/16 · C: diffuse cones 9/7
X: mirrors and glass one bounce ahead / on the diffuse cones' grid · G: caustics on/off
H: point lights' shadows by rays against the triangles / by shadow cones
L: step through the voxel grid's mip levels (and back to the image)
Space: play/pause the animation · P: screenshot · Esc: quit";

/// Fails, with the way out, when there is no display to open a window on.
pub fn check_display() -> Result<()> {
    let set = |v: &str| std::env::var_os(v).is_some_and(|s| !s.is_empty());
    if !set("DISPLAY") && !set("WAYLAND_DISPLAY") {
        bail!(
            "no display to open a window on: neither DISPLAY (X11) nor WAYLAND_DISPLAY (Wayland) \
             is set. On a machine without a screen run it under a virtual X server, e.g. \
             `xvfb-run -a conetrace view --screenshot shot.png --exit-after-frames 3`, or \
             render to a file with `conetrace render`"
        );
    }
    Ok(())
}

struct Viewer {
    options: ViewOptions,
    base: Scene,
    settings: Settings,
    animation: Option<Animation>,
    time: f32,
    playing: bool,
    camera: CameraState,
    /// `None`: the image; `Some(l)`: mip level `l` of the voxel grid.
    level: Option<u32>,
    /// Renders the frames, and presents them whichever backend renders.
    gpu: Box<GpuRenderer>,
    /// `Some`: the CPU reference renders the frames in this pool.
    cpu: Option<rayon::ThreadPool>,
    window: Option<(Arc<Window>, Presenter)>,
    size: (u32, u32),
    frames: u32,
    last_frame: Instant,
    fps: f32,
    drag: Option<(MouseButton, (f64, f64))>,
    cursor: (f64, f64),
    screenshots: u32,
    want_screenshot: bool,
    error: Option<anyhow::Error>,
}

impl Viewer {
    /// The scene as it is now: the animation at the current time, the user's camera and size.
    fn scene_now(&self) -> Result<Scene> {
        let mut scene = match &self.animation {
            Some(a) => a.scene_at(&self.base, self.time)?,
            None => self.base.clone(),
        };
        let c = &mut scene.camera;
        c.eye = self.camera.eye.to_array();
        c.target = self.camera.target.to_array();
        c.fov_deg = self.camera.fov_deg;
        c.width = self.size.0;
        c.height = self.size.1;
        Ok(scene)
    }

    /// Renders and presents one frame; returns its stage times. The GPU's image is
    /// presented straight from its buffer on the device, without a readback, unless the
    /// window shows a mip level (drawn on the host) or a screenshot must come from the
    /// pixels because the surface cannot be copied out.
    fn frame(&mut self) -> Result<StageTimes> {
        let prep = prepare(&self.scene_now()?, &self.settings)?;
        let want_grid = self.level.is_some();
        let last = self.options.exit_after_frames == Some(self.frames + 1);
        let capture = self.want_screenshot || (last && self.options.screenshot.is_some());
        let (window, presenter) = self.window.as_mut().context("no window")?;
        let in_place = self.cpu.is_none() && !want_grid && (presenter.can_capture || !capture);
        let (image, grid, timings) = match &self.cpu {
            None => {
                let readback = Readback {
                    grid: want_grid,
                    gbuffer: false,
                    keep_image: in_place,
                };
                // An animation's still triangles stay voxelized on the GPU between frames.
                let f = match self.animation {
                    Some(_) => self.gpu.render_moving(&prep, readback)?,
                    None => self.gpu.render(&prep, readback)?,
                };
                (f.image, f.grid, f.timings)
            }
            Some(pool) => {
                let f = pool.install(|| reference::render(&prep));
                (f.image, want_grid.then_some(f.grid), f.timings)
            }
        };
        let image = match (self.level, grid) {
            (Some(l), Some(grid)) => voxel_view(&prep, &grid, l.min(prep.params.levels - 1)),
            _ => image,
        };
        let (ctx, size) = (&self.gpu.context, self.size);
        let shown = if in_place {
            self.gpu
                .with_image(|buffer| {
                    presenter.present(ctx, FrameSource::Buffer(buffer), size.0, size.1, capture)
                })
                .context("the GPU has rendered no frame")??
        } else {
            presenter.present(ctx, FrameSource::Pixels(&image), size.0, size.1, capture)?
        };
        if let Some(pixels) = shown.filter(|_| capture) {
            let path = match (&self.options.screenshot, last) {
                (Some(p), true) => p.clone(),
                _ => {
                    self.screenshots += 1;
                    PathBuf::from(format!("conetrace-view-{}.png", self.screenshots))
                }
            };
            if !presenter.can_capture {
                tell!(
                    "note: the surface cannot be read back; the screenshot is the rendered frame"
                );
            }
            write_png(&path, self.size.0, self.size.1, &pixels)?;
            tell!("wrote {}", path.display());
            self.want_screenshot = false;
        }
        window.pre_present_notify();
        Ok(timings)
    }

    fn title(&self, timings: &StageTimes) -> String {
        let stages: Vec<String> = timings
            .stages
            .iter()
            .map(|(s, d)| format!("{} {:.1}", s.name(), d.as_secs_f64() * 1e3))
            .collect();
        let off: Vec<&str> = Toggle::ALL
            .iter()
            .filter(|t| !*t.field(&mut self.settings.clone()))
            .map(|t| t.name())
            .collect();
        format!(
            "conetrace · {}{} · {:.1} fps · ms: {} · {}³ {} · {} bounce{} · {} spp · {} cones{}{}{}{}{}{}",
            self.gpu.context.adapter.name,
            if self.cpu.is_some() {
                " (frames on the CPU)"
            } else {
                ""
            },
            self.fps,
            stages.join(" "),
            self.settings.resolution,
            self.settings.voxelize.name(),
            self.settings.bounces,
            if self.settings.bounces == 1 { "" } else { "s" },
            self.settings.samples_per_pixel,
            self.settings.diffuse_cone_count,
            match self.settings.specular_extra_bounce {
                true => "",
                false => " · mirrors without the extra bounce",
            },
            match self.settings.caustics {
                true => "",
                false => " · glass and mirrors without caustics",
            },
            match self.settings.direct_shadows {
                DirectShadows::Rays => "",
                DirectShadows::Cones => " · shadow cones",
            },
            self.level
                .map(|l| format!(" · mip level {l}"))
                .unwrap_or_default(),
            if off.is_empty() {
                String::new()
            } else {
                format!(" · off: {}", off.join(","))
            },
            if self.animation.is_some() {
                format!(
                    " · t {:.2} s{}",
                    self.time,
                    if self.playing { "" } else { " (paused)" }
                )
            } else {
                String::new()
            }
        )
    }

    fn key(&mut self, code: KeyCode, event_loop: &ActiveEventLoop) {
        let toggles = [
            KeyCode::Digit1,
            KeyCode::Digit2,
            KeyCode::Digit3,
            KeyCode::Digit4,
            KeyCode::Digit5,
            KeyCode::Digit6,
            KeyCode::Digit7,
            KeyCode::Digit8,
        ];
        if let Some(i) = toggles.iter().position(|k| *k == code) {
            let on = Toggle::ALL[i].field(&mut self.settings);
            *on = !*on;
            return;
        }
        match code {
            KeyCode::Escape => event_loop.exit(),
            KeyCode::KeyW => self.camera.fly(1.0, 0.0, 0.0),
            KeyCode::KeyS => self.camera.fly(-1.0, 0.0, 0.0),
            KeyCode::KeyA => self.camera.fly(0.0, -1.0, 0.0),
            KeyCode::KeyD => self.camera.fly(0.0, 1.0, 0.0),
            KeyCode::KeyQ => self.camera.fly(0.0, 0.0, -1.0),
            KeyCode::KeyE => self.camera.fly(0.0, 0.0, 1.0),
            KeyCode::KeyV => {
                self.settings.resolution = match self.settings.resolution {
                    32 => 64,
                    64 => 128,
                    _ => 32,
                }
            }
            KeyCode::KeyM => {
                self.settings.voxelize = match self.settings.voxelize {
                    VoxelizeMode::Surface => VoxelizeMode::Conservative,
                    VoxelizeMode::Conservative => VoxelizeMode::Surface,
                }
            }
            KeyCode::KeyB => self.settings.bounces = self.settings.bounces % MAX_BOUNCES + 1,
            KeyCode::KeyN => {
                self.settings.samples_per_pixel = match self.settings.samples_per_pixel {
                    1 => 4,
                    4 => 16,
                    _ => 1,
                }
            }
            // The default's nine diffuse cones or the ring of six (README, "Fewer diffuse cones").
            KeyCode::KeyC => {
                self.settings.diffuse_cone_count = match self.settings.diffuse_cone_count {
                    9 => 7,
                    _ => 9,
                }
            }
            // Mirrors and glass one bounce ahead of the diffuse cones, or on their grid.
            KeyCode::KeyX => {
                self.settings.specular_extra_bounce = !self.settings.specular_extra_bounce
            }
            // The light through glass and off mirrors as the host's photons, or without them.
            KeyCode::KeyG => self.settings.caustics = !self.settings.caustics,
            // Point lights' shadows by rays against the triangles, or by shadow cones.
            KeyCode::KeyH => {
                self.settings.direct_shadows = match self.settings.direct_shadows {
                    DirectShadows::Rays => DirectShadows::Cones,
                    DirectShadows::Cones => DirectShadows::Rays,
                }
            }
            KeyCode::KeyL => {
                let levels = self.settings.resolution.trailing_zeros() + 1;
                self.level = match self.level {
                    None => Some(0),
                    Some(l) if l + 1 < levels => Some(l + 1),
                    Some(_) => None,
                }
            }
            KeyCode::Space => self.playing = !self.playing,
            KeyCode::KeyP => self.want_screenshot = true,
            _ => {}
        }
    }
}

impl ApplicationHandler for Viewer {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.window.is_some() {
            return;
        }
        let attributes = Window::default_attributes()
            .with_title("conetrace")
            .with_inner_size(PhysicalSize::new(self.size.0, self.size.1));
        let opened = event_loop
            .create_window(attributes)
            .context("opening the window")
            .and_then(|window| {
                let window = Arc::new(window);
                let presenter =
                    Presenter::new(&self.gpu.context, window.clone(), self.size.0, self.size.1)?;
                Ok((window, presenter))
            });
        match opened {
            Ok(w) => {
                w.0.request_redraw();
                self.window = Some(w);
            }
            Err(e) => {
                self.error = Some(e);
                event_loop.exit();
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => {
                let side = |v: u32| v.clamp(1, MAX_IMAGE_SIDE);
                self.size = (side(size.width), side(size.height));
                if let Some((_, presenter)) = &mut self.window {
                    presenter.resize(&self.gpu.context, self.size.0, self.size.1);
                }
            }
            WindowEvent::KeyboardInput { event, .. } if event.state == ElementState::Pressed => {
                if let PhysicalKey::Code(code) = event.physical_key {
                    self.key(code, event_loop);
                }
            }
            WindowEvent::MouseInput { state, button, .. } => {
                self.drag = (state == ElementState::Pressed).then_some((button, self.cursor));
            }
            WindowEvent::CursorMoved { position, .. } => {
                self.cursor = (position.x, position.y);
                if let Some((button, from)) = self.drag {
                    let (dx, dy) = ((position.x - from.0) as f32, (position.y - from.1) as f32);
                    let scale = 0.005;
                    match button {
                        MouseButton::Right => self.camera.look(dx * scale, dy * scale),
                        _ => self.camera.orbit(dx * scale, dy * scale),
                    }
                    self.drag = Some((button, self.cursor));
                }
            }
            WindowEvent::MouseWheel { delta, .. } => {
                let steps = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => p.y as f32 / 40.0,
                };
                self.camera.zoom(steps);
            }
            WindowEvent::RedrawRequested => {
                let now = Instant::now();
                let dt = now - self.last_frame;
                self.last_frame = now;
                if let (Some(a), true) = (&self.animation, self.playing) {
                    self.time = (self.time + dt.as_secs_f32()) % a.duration;
                }
                let start = Instant::now();
                match self.frame() {
                    Ok(timings) => {
                        self.frames += 1;
                        // The rate of the last frames: render and present, smoothed.
                        let rate = 1.0 / start.elapsed().as_secs_f32().max(1e-6);
                        self.fps = if self.frames == 1 {
                            rate
                        } else {
                            0.8 * self.fps + 0.2 * rate
                        };
                        let title = self.title(&timings);
                        if let Some((window, _)) = &self.window {
                            window.set_title(&title);
                        }
                        if self.options.exit_after_frames == Some(self.frames) {
                            tell!("{title}");
                            event_loop.exit();
                        }
                    }
                    Err(e) => {
                        self.error = Some(e);
                        event_loop.exit();
                    }
                }
            }
            _ => {}
        }
    }

    fn about_to_wait(&mut self, _: &ActiveEventLoop) {
        if let Some((window, _)) = &self.window {
            window.request_redraw();
        }
    }
}

/// Opens the window and runs until it is closed (or `--exit-after-frames`).
pub fn view(options: ViewOptions) -> Result<()> {
    check_display()?;
    if let Some(path) = &options.screenshot {
        crate::output::check_file(path, &["png"], "--screenshot")?;
        if options.exit_after_frames.is_none() {
            bail!("--screenshot needs --exit-after-frames N: the frame to save is the Nth");
        }
    }
    if options.overrides.time.is_some() {
        bail!("--time picks a frame of `render`; `view` plays the animation (Space pauses)");
    }
    let (base, settings, animation, warnings) = animated_scene(&options.scene, &options.overrides)?;
    for w in &warnings {
        tell!("warning: {w}");
    }
    // Checked once before the window opens: a bad scene is an error, not an empty window.
    prepare(&base, &settings)?;
    let event_loop = EventLoop::new().context(
        "opening the display (DISPLAY / WAYLAND_DISPLAY is set but cannot be reached; \
         without a screen use `xvfb-run -a conetrace view …`)",
    )?;
    event_loop.set_control_flow(ControlFlow::Poll);
    let display = event_loop.owned_display_handle();
    // The window presents through a GPU device even when the CPU renders the frames.
    let gpu = Box::new(GpuRenderer::with_display(Some(Box::new(display)))?);
    let cpu = match options.cpu {
        true => Some(crate::overrides::pool(options.threads)?),
        false => None,
    };
    let c = &base.camera;
    let camera = CameraState {
        eye: Vec3::from(c.eye),
        target: Vec3::from(c.target),
        up: Vec3::from(c.up),
        fov_deg: c.fov_deg,
    };
    let size = (c.width, c.height);
    tell!("{KEYS}");
    // A run that ends by itself shows the animation's first frame: the same as `render`.
    let playing = options.exit_after_frames.is_none();
    let mut viewer = Viewer {
        options,
        base,
        settings,
        animation,
        time: 0.0,
        playing,
        camera,
        level: None,
        gpu,
        cpu,
        window: None,
        size,
        frames: 0,
        last_frame: Instant::now(),
        fps: 0.0,
        drag: None,
        cursor: (0.0, 0.0),
        screenshots: 0,
        want_screenshot: false,
        error: None,
    };
    event_loop
        .run_app(&mut viewer)
        .context("running the window")?;
    match viewer.error {
        Some(e) => Err(e),
        None => Ok(()),
    }
}
