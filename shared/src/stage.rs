//! The stages of the pipeline, in the order they run. One name per stage for the files that
//! implement it (`reference/src/<stem>.rs`, `gpu/shader/<stem>.wgsl`), the timings, `bench`,
//! `verify` and the reports.

use std::time::Duration;

/// One stage of a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Stage {
    /// Which voxels the triangles cover, and their opacity.
    Voxelize,
    /// Direct light (point lights, emission) into the covered voxels.
    Inject,
    /// The box-filtered mip levels of the voxel grid.
    Mips,
    /// The G-buffer: the visible triangle of every pixel, by an integer rasterizer.
    Visibility,
    /// Cone tracing through the mips and composition of the final image.
    Shade,
}

impl Stage {
    /// Every stage, in pipeline order.
    pub const ALL: [Stage; 5] = [
        Stage::Voxelize,
        Stage::Inject,
        Stage::Mips,
        Stage::Visibility,
        Stage::Shade,
    ];

    /// Its place in [`Stage::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// The stage's name: the file stem of its kernels and its label in every table.
    pub fn name(self) -> &'static str {
        match self {
            Stage::Voxelize => "voxelize",
            Stage::Inject => "inject",
            Stage::Mips => "mips",
            Stage::Visibility => "visibility",
            Stage::Shade => "shade",
        }
    }
}

impl std::fmt::Display for Stage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The time of each stage of one frame, in pipeline order, and of the whole frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StageTimes {
    pub stages: Vec<(Stage, Duration)>,
    /// The frame: the stages' sum on the GPU, the wall clock around them on the CPU.
    pub total: Duration,
}

impl StageTimes {
    /// The time of `stage`, zero if the frame did not run it.
    pub fn get(&self, stage: Stage) -> Duration {
        self.stages
            .iter()
            .filter(|(s, _)| *s == stage)
            .map(|(_, d)| *d)
            .sum()
    }

    /// Runs `f` as `stage` and adds its wall-clock time to the stage's (a frame of several
    /// samples per pixel runs visibility and shading once per sample).
    pub fn time<T>(&mut self, stage: Stage, f: impl FnOnce() -> T) -> T {
        let start = std::time::Instant::now();
        let value = f();
        let elapsed = start.elapsed();
        match self.stages.iter_mut().find(|(s, _)| *s == stage) {
            Some((_, d)) => *d += elapsed,
            None => self.stages.push((stage, elapsed)),
        }
        value
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `index` is the declaration order, which `ALL` must follow.
    #[test]
    fn index_is_the_place_in_all() {
        for (i, stage) in Stage::ALL.into_iter().enumerate() {
            assert_eq!(stage.index(), i, "{stage}");
        }
    }
}
