//! Byte-for-byte comparison of two frames (CPU reference against GPU), stage by stage, with a
//! report a person can act on: the stage, the count of differences, the first differing voxel
//! or pixel and both values.

use std::fmt;
use std::path::{Path, PathBuf};

use conetrace_gpu::{GpuError, GpuRenderer, Readback};
use conetrace_reference::empty_space::EmptySpace;
use conetrace_reference::footprints::Footprints;
use conetrace_reference::{render, Frame};
use conetrace_shared::fixed::{channel16, channel8};
use conetrace_shared::frame::{GBuffer, VoxelGrid};
use conetrace_shared::Prepared;

use crate::write_png;

/// The differences of one stage.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Mismatch {
    /// `voxels level 2`, `G-buffer depth`, `image`, …
    pub stage: String,
    /// How many elements differ, and of how many.
    pub count: usize,
    pub total: usize,
    /// Index of the first differing element, and where that is (`voxel (x, y, z)`, `pixel (x, y)`).
    pub first: usize,
    pub location: String,
    pub expected: String,
    pub actual: String,
}

impl fmt::Display for Mismatch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}: {} of {} differ; first at {}: CPU {}, GPU {}",
            self.stage, self.count, self.total, self.location, self.expected, self.actual
        )
    }
}

/// All mismatching stages of a comparison; empty when the frames agree.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Report(pub Vec<Mismatch>);

impl Report {
    pub fn is_match(&self) -> bool {
        self.0.is_empty()
    }
}

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.0.is_empty() {
            return write!(f, "identical");
        }
        for m in &self.0 {
            writeln!(f, "{m}")?;
        }
        Ok(())
    }
}

/// Compares two slices element by element.
pub fn compare_slices<T: PartialEq + fmt::Debug>(
    stage: &str,
    expected: &[T],
    actual: &[T],
    locate: impl Fn(usize) -> String,
) -> Option<Mismatch> {
    if expected.len() != actual.len() {
        return Some(Mismatch {
            stage: stage.into(),
            count: expected.len().abs_diff(actual.len()),
            total: expected.len(),
            first: expected.len().min(actual.len()),
            location: "the length".into(),
            expected: format!("{} elements", expected.len()),
            actual: format!("{} elements", actual.len()),
        });
    }
    let mut differing = expected
        .iter()
        .zip(actual)
        .enumerate()
        .filter(|(_, (a, b))| a != b);
    let (first, (a, b)) = differing.next()?;
    Some(Mismatch {
        stage: stage.into(),
        count: 1 + differing.count(),
        total: expected.len(),
        first,
        location: locate(first),
        expected: format!("{a:?}"),
        actual: format!("{b:?}"),
    })
}

/// An RGBA8 pixel written out by channel.
fn rgba8(v: u32) -> String {
    let [r, g, b, a] = [0, 1, 2, 3].map(|c| channel8(v, c));
    format!("rgba({r}, {g}, {b}, {a})")
}

/// An `RGBA16` voxel written out by channel (`Q12`: 4096 is 1.0).
fn rgba16(v: u64) -> String {
    let [r, g, b, a] = [0, 1, 2, 3].map(|c| channel16(v, c));
    format!("rgba16({r}, {g}, {b}, {a})")
}

/// [`compare_slices`] with the first differing values written out by `show`.
fn compare_shown<T: PartialEq + fmt::Debug + Copy>(
    stage: &str,
    expected: &[T],
    actual: &[T],
    locate: impl Fn(usize) -> String,
    show: fn(T) -> String,
) -> Option<Mismatch> {
    compare_slices(stage, expected, actual, locate).map(|mut m| {
        if m.first < expected.len() && m.first < actual.len() {
            m.expected = show(expected[m.first]);
            m.actual = show(actual[m.first]);
        }
        m
    })
}

/// The stage name of mip level `l`.
fn level_stage(l: usize) -> String {
    format!("voxels level {l}")
}

/// The stage name of the final image.
const IMAGE_STAGE: &str = "image";

/// The G-buffer fields, in the order they are compared.
const GBUFFER_FIELDS: [&str; 5] = ["depth", "triangle", "position", "normal", "material"];

/// The stage name of a G-buffer field.
fn gbuffer_stage(field: &str) -> String {
    format!("G-buffer {field}")
}

/// Every mip level of two voxel grids.
pub fn compare_grids(expected: &VoxelGrid, actual: &VoxelGrid) -> Report {
    let mut out = Vec::new();
    if expected.levels.len() != actual.levels.len() {
        out.push(Mismatch {
            stage: "voxel levels".into(),
            count: 1,
            total: 1,
            first: 0,
            location: "the number of levels".into(),
            expected: expected.levels.len().to_string(),
            actual: actual.levels.len().to_string(),
        });
        return Report(out);
    }
    for (l, (a, b)) in expected.levels.iter().zip(&actual.levels).enumerate() {
        let side = expected.side(l) as usize;
        let faces = expected.faces(l);
        let locate = |i: usize| {
            let v = i / faces;
            let at = format!(
                "voxel ({}, {}, {})",
                v % side,
                (v / side) % side,
                v / (side * side)
            );
            if faces == 1 {
                at
            } else {
                format!(
                    "{at} face {}",
                    ["+x", "-x", "+y", "-y", "+z", "-z"][i % faces]
                )
            }
        };
        out.extend(compare_shown(&level_stage(l), a, b, locate, rgba16));
    }
    let side = expected.resolution as usize;
    let locate = |v: usize| {
        format!(
            "voxel ({}, {}, {})",
            v % side,
            (v / side) % side,
            v / (side * side)
        )
    };
    out.extend(compare_slices(
        SIDES_STAGE,
        &expected.sides,
        &actual.sides,
        locate,
    ));
    Report(out)
}

/// The stage name of level 0's sides (`VoxelGrid::sides`).
const SIDES_STAGE: &str = "voxel sides";

/// The stage name of the footprint bits the GPU's cones read.
const FOOTPRINTS_STAGE: &str = "footprint bits";

/// The stage name of the empty-space distances the GPU's narrow cones read.
const EMPTY_SPACE_STAGE: &str = "empty-space distances";

/// The empty-space distances the GPU made against those of the CPU's grid: one too small
/// would cost only time, one too large would skip light.
pub fn compare_empty_space(expected: &EmptySpace, actual: &[u32]) -> Option<Mismatch> {
    let n = expected.side as usize;
    let locate = |b: usize| format!("block ({}, {}, {})", b % n, (b / n) % n, b / (n * n));
    compare_slices(EMPTY_SPACE_STAGE, &expected.blocks, actual, locate)
}

/// The footprint bits the GPU made against those of the CPU's grid: a set bit the CPU lacks
/// would cost only time, a missing one would skip light.
pub fn compare_footprints(expected: &Footprints, actual: &[u32]) -> Option<Mismatch> {
    let locate = |w: usize| {
        let level = expected
            .offsets
            .iter()
            .rposition(|&o| o as usize <= w)
            .unwrap_or(0);
        format!(
            "word {} of level {level}",
            w - expected.offsets[level] as usize
        )
    };
    compare_shown(FOOTPRINTS_STAGE, &expected.words, actual, locate, |w| {
        format!("{w:#034b}")
    })
}

/// Every field of two G-buffers.
pub fn compare_gbuffers(expected: &GBuffer, actual: &GBuffer) -> Report {
    let w = expected.width as usize;
    let locate = |i: usize| format!("pixel ({}, {})", i % w, i / w);
    let [depth, triangle, position, normal, material] = GBUFFER_FIELDS.map(gbuffer_stage);
    let out = [
        compare_slices(&depth, &expected.depth, &actual.depth, locate),
        compare_slices(&triangle, &expected.triangle, &actual.triangle, locate),
        compare_slices(&position, &expected.position, &actual.position, locate),
        compare_slices(&normal, &expected.normal, &actual.normal, locate),
        compare_slices(&material, &expected.material, &actual.material, locate),
    ];
    Report(out.into_iter().flatten().collect())
}

/// Two images of `width` pixels per row.
pub fn compare_images(expected: &[u32], actual: &[u32], width: u32) -> Report {
    let w = width as usize;
    Report(
        compare_shown(
            IMAGE_STAGE,
            expected,
            actual,
            |i| format!("pixel ({}, {})", i % w, i / w),
            rgba8,
        )
        .into_iter()
        .collect(),
    )
}

/// A picture of where two images differ: black where equal, the absolute difference (at least
/// a quarter of full brightness, so single-step differences show) where not.
pub fn difference_image(expected: &[u32], actual: &[u32]) -> Vec<u32> {
    expected
        .iter()
        .zip(actual)
        .map(|(&a, &b)| {
            if a == b {
                return 0xff00_0000;
            }
            let d = [0, 1, 2].map(|c| {
                (channel8(a, c) as i32 - channel8(b, c) as i32)
                    .unsigned_abs()
                    .clamp(64, 255)
            });
            d[0] | (d[1] << 8) | (d[2] << 16) | 0xff00_0000
        })
        .collect()
}

/// One frame rendered by the CPU reference and by the GPU port, every product compared.
pub struct Verification {
    /// The mismatching stages; empty when every byte agrees.
    pub report: Report,
    /// What was compared: each stage with its element count, in pipeline order.
    pub compared: Vec<(String, usize)>,
    pub cpu: Frame,
    pub gpu_image: Vec<u32>,
}

/// Every mip level, G-buffer field and pixel of two CPU frames (the fast path against the
/// plain twin, in the tests).
pub fn compare_frames(expected: &Frame, actual: &Frame) -> Report {
    let mut report = compare_grids(&expected.grid, &actual.grid);
    report
        .0
        .extend(compare_gbuffers(&expected.gbuffer, &actual.gbuffer).0);
    report
        .0
        .extend(compare_images(&expected.image, &actual.image, expected.width).0);
    report
}

/// Renders `prep` on both backends (the CPU in the current rayon pool) and compares every mip
/// level of the voxel grid, every G-buffer field and the image.
pub fn verify(prep: &Prepared, gpu: &GpuRenderer) -> Result<Verification, GpuError> {
    verify_frame(render(prep), prep, gpu)
}

/// [`verify`] against a CPU frame rendered already (by the fast path or the plain twin).
pub fn verify_frame(
    cpu: Frame,
    prep: &Prepared,
    gpu: &GpuRenderer,
) -> Result<Verification, GpuError> {
    let out = gpu.render(
        prep,
        Readback {
            grid: true,
            gbuffer: true,
            keep_image: false,
        },
    )?;
    let products = (&out.grid, &out.footprints, &out.empty_space, &out.gbuffer);
    let (grid, footprints, empty, gbuffer) = match products {
        (Some(g), Some(f), Some(e), Some(b)) => (g, f, e, b),
        _ => unreachable!("a readback of the grid and the G-buffer returns all four"),
    };
    let cpu_footprints = Footprints::new(&cpu.grid);
    let cpu_empty = EmptySpace::new(&cpu.grid);
    let mut report = compare_grids(&cpu.grid, grid);
    report
        .0
        .extend(compare_footprints(&cpu_footprints, footprints));
    report.0.extend(compare_empty_space(&cpu_empty, empty));
    report.0.extend(compare_gbuffers(&cpu.gbuffer, gbuffer).0);
    report
        .0
        .extend(compare_images(&cpu.image, &out.image, cpu.width).0);
    let pixels = cpu.image.len();
    let mut compared: Vec<(String, usize)> = cpu
        .grid
        .levels
        .iter()
        .enumerate()
        .map(|(l, level)| (level_stage(l), level.len()))
        .collect();
    compared.push((SIDES_STAGE.into(), cpu.grid.sides.len()));
    compared.push((FOOTPRINTS_STAGE.into(), cpu_footprints.words.len()));
    compared.push((EMPTY_SPACE_STAGE.into(), cpu_empty.blocks.len()));
    compared.extend(GBUFFER_FIELDS.map(|f| (gbuffer_stage(f), pixels)));
    compared.push((IMAGE_STAGE.into(), pixels));
    Ok(Verification {
        report,
        compared,
        cpu,
        gpu_image: out.image,
    })
}

impl Verification {
    /// Whether the final images differ (then [`Self::write_pictures`] has something to show).
    pub fn images_differ(&self) -> bool {
        self.report.0.iter().any(|m| m.stage == IMAGE_STAGE)
    }

    /// One line per compared stage (`identical`, or how many differ and the first), then any
    /// mismatch outside those stages (a differing length or level count).
    pub fn lines(&self) -> Vec<String> {
        let mut out: Vec<String> = self
            .compared
            .iter()
            .map(
                |(stage, count)| match self.report.0.iter().find(|m| &m.stage == stage) {
                    None => format!("{stage:<18} {count:>10}  identical"),
                    Some(m) => format!(
                        "{stage:<18} {count:>10}  {} differ; first at {}: CPU {}, GPU {}",
                        m.count, m.location, m.expected, m.actual
                    ),
                },
            )
            .collect();
        for m in &self.report.0 {
            if !self.compared.iter().any(|(stage, _)| stage == &m.stage) {
                out.push(m.to_string());
            }
        }
        out
    }

    /// Writes `NAME-cpu.png`, `NAME-gpu.png` and `NAME-diff.png` (see [`difference_image`])
    /// into `dir`; returns the path of the difference picture.
    pub fn write_pictures(&self, dir: &Path, name: &str) -> anyhow::Result<PathBuf> {
        let (w, h) = (self.cpu.width, self.cpu.height);
        write_png(&dir.join(format!("{name}-cpu.png")), w, h, &self.cpu.image)?;
        write_png(&dir.join(format!("{name}-gpu.png")), w, h, &self.gpu_image)?;
        let diff = dir.join(format!("{name}-diff.png"));
        write_png(
            &diff,
            w,
            h,
            &difference_image(&self.cpu.image, &self.gpu_image),
        )?;
        Ok(diff)
    }
}
