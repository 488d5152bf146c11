//! `conetrace animate`: every frame of a scene file's animation, each re-voxelized and
//! rendered like a still frame (only the moving triangles are voxelized again, on top of the
//! still ones' kept sums, on the CPU and on the GPU: the same grid, byte for byte), with the
//! frame times and the temporal stability (how much each frame differs from the one before)
//! measured.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};

use conetrace_gpu::{Coverage, GpuRenderer, PendingFrame, Readback};
use conetrace_reference::{self as reference, StaticCoverage};
use conetrace_shared::animation::Animation;
use conetrace_shared::{prepare, Prepared, Scene, Settings, Stage, StageTimes};

use crate::output::{temporary_beside, write_atomic};
use crate::overrides::{animated_scene, Overrides};

/// An animated scene with its settings and the frames to render.
pub struct Frames {
    /// The scene as at no time, in the volume every frame shares.
    pub base: Scene,
    pub settings: Settings,
    pub animation: Animation,
    pub times: Vec<f32>,
    /// The frame rate the frames play at.
    pub fps: f32,
    pub warnings: Vec<String>,
}

impl Frames {
    /// The animation of scene file `name` with the command line's overrides; `frames` or
    /// `fps` replace the file's frame count or rate.
    pub fn new(
        name: &str,
        overrides: &Overrides,
        frames: Option<u32>,
        fps: Option<f32>,
    ) -> Result<Frames> {
        let (base, settings, animation, warnings) = animated_scene(name, overrides)?;
        let Some(animation) = animation else {
            bail!("scene `{name}` has no [animation] table to animate (see the README's \"Animation\")");
        };
        let (times, fps) = animation.frame_times(frames, fps);
        Ok(Frames {
            base,
            settings,
            animation,
            times,
            fps,
            warnings,
        })
    }

    /// The scene at time `t`.
    pub fn scene(&self, t: f32) -> Result<Scene> {
        Ok(self.animation.scene_at(&self.base, t)?)
    }

    /// Frame `t` prepared for the kernels.
    pub fn prepare(&self, t: f32) -> Result<Prepared> {
        Ok(prepare(&self.scene(t)?, &self.settings)?)
    }
}

/// A renderer of an animation's frames, each keeping the still triangles' sums.
pub enum FrameRenderer {
    Cpu {
        pool: rayon::ThreadPool,
        still: Option<StaticCoverage>,
    },
    Gpu(Box<GpuRenderer>),
}

/// One rendered frame.
pub struct RenderedFrame {
    pub image: Vec<u32>,
    pub stages: StageTimes,
    /// Host preparation (the scene at the frame's time into kernel inputs).
    pub prepare: Duration,
    /// From the start of its preparation to its image: the frame's wall time (in
    /// `write_frames`, where the GPU renders a frame while the next is prepared and
    /// submitted, no more than the time since the frame before it ended: its share of the run).
    pub wall: Duration,
}

/// A frame [`FrameRenderer::begin`] started: rendered already on the CPU, submitted on the GPU.
pub enum BegunFrame {
    Done(RenderedFrame),
    Pending {
        frame: Box<PendingFrame>,
        prepare: Duration,
        start: Instant,
    },
}

impl FrameRenderer {
    /// Prepares frame `t` and renders it on the CPU, or submits it to the GPU without waiting.
    pub fn begin(&mut self, frames: &Frames, t: f32) -> Result<BegunFrame> {
        let start = Instant::now();
        let prep = frames.prepare(t)?;
        let prepare = start.elapsed();
        Ok(match self {
            FrameRenderer::Cpu { pool, still } => {
                let still =
                    still.get_or_insert_with(|| pool.install(|| StaticCoverage::new(&prep)));
                let frame = pool.install(|| reference::render_moving(&prep, still));
                BegunFrame::Done(RenderedFrame {
                    image: frame.image,
                    stages: frame.timings,
                    prepare,
                    wall: start.elapsed(),
                })
            }
            FrameRenderer::Gpu(gpu) => BegunFrame::Pending {
                frame: Box::new(gpu.submit(&prep, Readback::default(), Coverage::Moving)?),
                prepare,
                start,
            },
        })
    }

    /// The begun frame's image and times, once the GPU has rendered it.
    pub fn end(&mut self, begun: BegunFrame) -> Result<RenderedFrame> {
        match (begun, self) {
            (BegunFrame::Done(frame), _) => Ok(frame),
            (
                BegunFrame::Pending {
                    frame,
                    prepare,
                    start,
                },
                FrameRenderer::Gpu(gpu),
            ) => {
                let frame = gpu.finish(*frame)?;
                Ok(RenderedFrame {
                    image: frame.image,
                    stages: frame.timings,
                    prepare,
                    wall: start.elapsed(),
                })
            }
            (BegunFrame::Pending { .. }, FrameRenderer::Cpu { .. }) => {
                unreachable!("only the GPU renderer begins pending frames")
            }
        }
    }

    /// One frame, begun and ended.
    pub fn render(&mut self, frames: &Frames, t: f32) -> Result<RenderedFrame> {
        let begun = self.begin(frames, t)?;
        self.end(begun)
    }
}

/// How much a frame differs from the one before, over every pixel's R, G and B (8-bit).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Change {
    pub mean: f64,
    pub max: u8,
}

pub fn change(before: &[u32], after: &[u32]) -> Change {
    let mut sum = 0u64;
    let mut max = 0u8;
    for (a, b) in before.iter().zip(after) {
        for byte in 0..3 {
            let d = ((a >> (8 * byte)) as u8).abs_diff((b >> (8 * byte)) as u8);
            sum += d as u64;
            max = max.max(d);
        }
    }
    Change {
        mean: sum as f64 / (3 * before.len().max(1)) as f64,
        max,
    }
}

/// The frame times of a run: mean and 95th percentile of the frames' wall times, and the
/// mean of each stage.
pub struct TimeSummary {
    pub mean: Duration,
    pub p95: Duration,
    pub prepare: Duration,
    pub stages: Vec<(Stage, Duration)>,
}

/// A frame's times without its image, for the summary.
struct FrameTimes {
    wall: Duration,
    prepare: Duration,
    stages: StageTimes,
}

fn summarize(frames: &[FrameTimes]) -> TimeSummary {
    let n = frames.len().max(1) as u32;
    let mut walls: Vec<Duration> = frames.iter().map(|f| f.wall).collect();
    walls.sort();
    // Nearest rank: the smallest time at or above 95% of the frames.
    let rank = ((walls.len() as f64 * 0.95).ceil() as usize).clamp(1, walls.len().max(1));
    TimeSummary {
        mean: walls.iter().sum::<Duration>() / n,
        p95: walls.get(rank - 1).copied().unwrap_or_default(),
        prepare: frames.iter().map(|f| f.prepare).sum::<Duration>() / n,
        stages: Stage::ALL
            .into_iter()
            .map(|s| {
                (
                    s,
                    frames.iter().map(|f| f.stages.get(s)).sum::<Duration>() / n,
                )
            })
            .collect(),
    }
}

/// What a run of `animate` measured.
pub struct Run {
    pub times: TimeSummary,
    /// Each frame's change from the one before (none for the first).
    pub changes: Vec<Change>,
}

/// Renders every frame of `frames` (`width × height` pixels) into `out_dir`:
/// `frame_0000.png`…, `animation.png` and `frames.csv` (every frame's times and its change
/// from the one before); `progress` is called after each frame.
pub fn write_frames(
    frames: &Frames,
    renderer: &mut FrameRenderer,
    (width, height): (u32, u32),
    out_dir: &Path,
    mut progress: impl FnMut(),
) -> Result<Run> {
    let n = frames.times.len();
    let mut apng = Apng::create(
        &out_dir.join("animation.png"),
        width,
        height,
        n as u32,
        frames.fps,
    )?;
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    let stage_columns: String = Stage::ALL
        .iter()
        .map(|s| format!(",{}_ms", s.name()))
        .collect();
    let mut csv = format!("frame,t_s,wall_ms,prepare_ms{stage_columns},mean_change,max_change\n");
    let mut times = Vec::with_capacity(n);
    let mut changes = Vec::with_capacity(n);
    let mut previous: Option<Vec<u32>> = None;
    let mut write = |i: usize, t: f32, f: RenderedFrame| -> Result<()> {
        crate::write_png(
            &out_dir.join(format!("frame_{i:04}.png")),
            width,
            height,
            &f.image,
        )?;
        apng.push(&f.image)?;
        let c = previous.as_ref().map(|p| change(p, &f.image));
        csv += &format!("{i},{t},{:.3},{:.3}", ms(f.wall), ms(f.prepare));
        for stage in Stage::ALL {
            csv += &format!(",{:.3}", ms(f.stages.get(stage)));
        }
        csv += &match c {
            Some(c) => format!(",{:.4},{}\n", c.mean, c.max),
            None => ",,\n".into(),
        };
        changes.extend(c);
        times.push(FrameTimes {
            wall: f.wall,
            prepare: f.prepare,
            stages: f.stages,
        });
        previous = Some(f.image);
        progress();
        Ok(())
    };
    // Frame i + 1 is begun (on the GPU: prepared and submitted) before frame i is ended and
    // written, so that the host's work overlaps the GPU's.
    let mut begun: Option<(usize, f32, BegunFrame)> = None;
    let mut last_end: Option<Instant> = None;
    let mut end = |renderer: &mut FrameRenderer, frame| -> Result<RenderedFrame> {
        let mut f = renderer.end(frame)?;
        let now = Instant::now();
        if let Some(last) = last_end.replace(now) {
            f.wall = f.wall.min(now - last);
        }
        Ok(f)
    };
    for (i, &t) in frames.times.iter().enumerate() {
        let next = renderer.begin(frames, t)?;
        if let Some((j, tj, frame)) = begun.replace((i, t, next)) {
            write(j, tj, end(renderer, frame)?)?;
        }
    }
    if let Some((j, tj, frame)) = begun.take() {
        write(j, tj, end(renderer, frame)?)?;
    }
    apng.finish()?;
    write_atomic(&out_dir.join("frames.csv"), csv.as_bytes())?;
    Ok(Run {
        times: summarize(&times),
        changes,
    })
}

/// An animated PNG of RGBA8 frames (red in each pixel's low byte) that loops forever,
/// written frame by frame to a temporary file beside `path` and renamed onto it by
/// [`Apng::finish`] (dropped unfinished, the temporary file goes).
pub struct Apng {
    writer: Option<png::Writer<BufWriter<File>>>,
    tmp: PathBuf,
    path: PathBuf,
}

impl Apng {
    pub fn create(path: &Path, width: u32, height: u32, frames: u32, fps: f32) -> Result<Apng> {
        let tmp = temporary_beside(path)?;
        let file = File::create(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
        let mut apng = Apng {
            writer: None,
            tmp,
            path: path.into(),
        };
        let mut encoder = png::Encoder::new(BufWriter::new(file), width, height);
        encoder.set_color(png::ColorType::Rgba);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_animated(frames, 0)?;
        // The delay is a fraction of a second: 100 / (100·fps) keeps two decimals of the rate.
        encoder.set_frame_delay(
            100,
            (fps * 100.0).round().clamp(1.0, u16::MAX as f32) as u16,
        )?;
        apng.writer = Some(encoder.write_header()?);
        Ok(apng)
    }

    pub fn push(&mut self, pixels: &[u32]) -> Result<()> {
        let bytes: Vec<u8> = pixels.iter().flat_map(|p| p.to_le_bytes()).collect();
        let writer = self
            .writer
            .as_mut()
            .context("the animated PNG is finished")?;
        writer
            .write_image_data(&bytes)
            .with_context(|| format!("writing {}", self.tmp.display()))
    }

    /// Ends the file once every frame is in, and puts it in place.
    pub fn finish(mut self) -> Result<()> {
        if let Some(writer) = self.writer.take() {
            writer
                .finish()
                .with_context(|| format!("writing {}", self.tmp.display()))?;
        }
        std::fs::rename(&self.tmp, &self.path)
            .with_context(|| format!("renaming onto {}", self.path.display()))
    }
}

impl Drop for Apng {
    fn drop(&mut self) {
        if self.writer.is_some() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}
