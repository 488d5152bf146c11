//! Reading a frame back: what a caller asks for ([`Readback`]), what it gets ([`GpuFrame`]),
//! and the frame in between, submitted and not yet read ([`PendingFrame`]), which
//! [`GpuRenderer::finish`] waits for and decodes. Frames read back through one of two sets of
//! staging copies (`render.rs`' `submit` alternates them), so that one can be submitted while
//! the one before is read.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use conetrace_shared::frame::{faces, GBuffer, VoxelGrid};
use conetrace_shared::types::{flags, FrameParams};
use conetrace_shared::{Stage, StageTimes};

use crate::error::GpuError;
use crate::layout::GpuPixel;
use crate::render::{FrameCounters, GpuRenderer};

/// What to read back besides the image.
#[derive(Clone, Copy, Debug, Default)]
pub struct Readback {
    pub grid: bool,
    pub gbuffer: bool,
    /// Leave the image on the GPU (`GpuFrame::image` is empty): a window presents it from
    /// there ([`GpuRenderer::with_image`]).
    pub keep_image: bool,
}

/// How the stage times were measured.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TimingSource {
    /// Timestamp queries around every dispatch.
    Timestamps,
    /// The adapter has no timestamps: the wall clock of the whole frame's submission only,
    /// with no time per stage.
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
    /// With the grid, the footprint bits its cones read (`footprints.wgsl`).
    pub footprints: Option<Vec<u32>>,
    /// With the grid, the empty-space distances its cones read (`empty_space.wgsl`'s second
    /// half).
    pub empty_space: Option<Vec<u32>>,
    pub gbuffer: Option<GBuffer>,
    /// GPU time of each stage and their sum (with timestamps), or the frame's total alone.
    pub timings: StageTimes,
    /// Host time to plan the frame and write its inputs (and to make its buffers and bind
    /// groups when its shape is new), and to copy the results out once the GPU is done.
    pub upload: Duration,
    pub readback: Duration,
    pub timing_source: TimingSource,
    /// Bytes of all GPU buffers of the frame.
    pub buffer_bytes: u64,
    pub counters: FrameCounters,
}

impl GpuRenderer {
    /// Waits for a submitted frame and reads it back: the image (unless kept on the GPU), the
    /// grid and the G-buffer when asked, the stage times.
    pub fn finish(&self, mut frame: PendingFrame) -> Result<GpuFrame, GpuError> {
        frame.wait()?;
        let frame_time = frame.submitted.elapsed();
        let t = Instant::now();
        let mut words: Vec<Vec<u32>> = Vec::new();
        // Each copy leaves `mapped` as it is read and unmapped; should one fail, the rest stay
        // there for `Drop` to unmap.
        let mut unread = std::mem::take(&mut frame.mapped).into_iter();
        while let Some(buffer) = unread.next() {
            let data = match buffer.slice(..).get_mapped_range() {
                Ok(data) => data,
                Err(e) => {
                    frame.mapped = unread.collect();
                    return Err(GpuError::Wgpu {
                        during: "mapping a readback buffer".into(),
                        message: e.to_string(),
                    });
                }
            };
            words.push(bytemuck::cast_slice::<u8, u32>(&data).to_vec());
            drop(data);
            buffer.unmap();
        }
        frame.read = true;
        let readback_time = t.elapsed();
        let (p, readback, counters) = (&frame.params, frame.readback, frame.counters);

        // Each stage is the sum of its dispatches' timestamps; without them, the frame alone.
        let mut timings = StageTimes::default();
        let timing_source = if frame.stamps {
            let stamps = words.pop().expect("the timestamps were read back");
            let period = self.context.queue.get_timestamp_period() as f64;
            let ticks = |i: usize| stamps[2 * i] as u64 | ((stamps[2 * i + 1] as u64) << 32);
            // A pass starts where the one before ended (they run in order, one queue): the
            // beginning-of-pass stamp alone is not enough, since llvmpipe writes it after
            // the pass's work on a device that also presents to a window.
            let start_of = |i: usize| if i == 0 { ticks(0) } else { ticks(2 * i - 1) };
            for stage in Stage::ALL {
                let ns: f64 = frame
                    .stages
                    .iter()
                    .enumerate()
                    .filter(|(_, s)| **s == stage)
                    .map(|(i, _)| ticks(2 * i + 1).saturating_sub(start_of(i)) as f64 * period)
                    .sum();
                timings
                    .stages
                    .push((stage, Duration::from_nanos(ns as u64)));
            }
            timings.total = timings.stages.iter().map(|(_, d)| *d).sum();
            TimingSource::Timestamps
        } else {
            timings.total = frame_time;
            TimingSource::WallClock
        };

        let mut words = words.into_iter();
        let count = words.next().expect("the fragment count was read back")[0] as u64;
        if count > frame.fragment_capacity {
            return Err(GpuError::FragmentListOverflow {
                count,
                capacity: frame.fragment_capacity,
            });
        }
        let image = match readback.keep_image {
            true => vec![],
            false => words.next().expect("the image was read back"),
        };
        let grid = readback.grid.then(|| {
            let rg = words.next().expect("the grid was read back");
            let ba = words.next().expect("the grid was read back");
            let anisotropic = p.has(flags::ANISOTROPIC);
            let levels = (0..p.levels as usize)
                .map(|l| {
                    let from = frame.level_offsets[l] as usize;
                    let to = from + ((p.resolution >> l) as usize).pow(3) * faces(anisotropic, l);
                    let halves = rg[from..to].iter().zip(&ba[from..to]);
                    halves
                        .map(|(&lo, &hi)| lo as u64 | (hi as u64) << 32)
                        .collect()
                })
                .collect();
            let sides = match p.has(flags::ONE_SIDED) {
                true => words.next().expect("the sides were read back"),
                false => Vec::new(),
            };
            let bits = words.next().expect("the footprint bits were read back");
            let empty = words
                .next()
                .expect("the empty-space distances were read back");
            let grid = VoxelGrid {
                resolution: p.resolution,
                anisotropic,
                levels,
                sides,
            };
            (grid, (bits, empty))
        });
        let (grid, products) = grid.unzip();
        let (footprints, empty_space) = products.unzip();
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
            footprints,
            empty_space,
            gbuffer,
            timings,
            upload: frame.upload,
            readback: readback_time,
            timing_source,
            buffer_bytes: frame.buffer_bytes,
            counters,
        })
    }
}

/// A frame submitted by [`GpuRenderer::submit`], not read back yet. Dropped unread, it waits
/// for the GPU and frees its slot.
pub struct PendingFrame {
    pub(crate) device: wgpu::Device,
    pub(crate) submission: wgpu::SubmissionIndex,
    pub(crate) submitted: Instant,
    /// The staging copies being mapped, in the order `finish` reads them.
    pub(crate) mapped: Vec<wgpu::Buffer>,
    /// Whether its slot's staging copies are in use; cleared once it is read or dropped.
    pub(crate) busy: Arc<AtomicBool>,
    pub(crate) read: bool,
    pub(crate) stamps: bool,
    /// The stage of each dispatch, in order (two timestamps each).
    pub(crate) stages: Vec<Stage>,
    pub(crate) readback: Readback,
    pub(crate) params: FrameParams,
    pub(crate) level_offsets: Vec<u32>,
    pub(crate) fragment_capacity: u64,
    pub(crate) upload: Duration,
    pub(crate) buffer_bytes: u64,
    pub(crate) counters: FrameCounters,
}

impl PendingFrame {
    /// Blocks until this frame (not any submitted after it) has run and its copies are mapped.
    fn wait(&self) -> Result<(), GpuError> {
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: Some(self.submission.clone()),
                timeout: None,
            })
            .map(|_| ())
            .map_err(|e| GpuError::Wgpu {
                during: "the frame".into(),
                message: e.to_string(),
            })
    }
}

impl Drop for PendingFrame {
    /// Unread (dropped, or `finish` failed part way), it waits for the GPU and unmaps the
    /// copies not read yet; read or not, it frees its slot.
    fn drop(&mut self) {
        if !self.read && self.wait().is_ok() {
            for buffer in &self.mapped {
                buffer.unmap();
            }
        }
        self.busy.store(false, Ordering::Release);
    }
}
