//! The GPU's job tables. Voxelization runs one invocation per row of a triangle's bounding
//! box (rows along the grid's `u` axis), rasterization one per span of [`RASTER_SPAN`] pixels
//! of a pixel row of it; triangle `i`'s jobs are `starts[i]..starts[i + 1]`, an exclusive
//! prefix sum of the counts.
//! An invocation finds its triangle and row by binary search ([`find_job`], twin of
//! `gpu/shader/jobs.wgsl`), so every invocation has a row to do, however small the triangles. (A grid of
//! `triangles × N` invocations left most of them idle at 100k+ triangles.)
//!
//! The table is host-side integer bookkeeping: it decides which invocation does a row, never
//! what the row computes, and the rows are the CPU's (`for_each_fragment`,
//! `for_each_covered`).

use conetrace_shared::bounds::{pixel_bounds, projection_axes, voxel_bounds};
use conetrace_shared::types::{FrameParams, RasterTriangle, VoxelTriangle};

use crate::error::GpuError;

/// Job starts per triangle, then the total.
pub struct JobTable {
    pub starts: Vec<u32>,
}

impl JobTable {
    /// The table of triangles with `rows` rows each; `what` names the stage in the error.
    pub fn new(rows: impl Iterator<Item = u32>, what: &'static str) -> Result<Self, GpuError> {
        let mut starts = vec![0u32];
        let mut total = 0u64;
        for r in rows {
            total += r as u64;
            let start = u32::try_from(total).map_err(|_| GpuError::TooManyJobs { what, total })?;
            starts.push(start);
        }
        Ok(JobTable { starts })
    }

    /// The table of room for `triangles`: the starts of the missing ones are the total, so
    /// they have no jobs.
    pub fn padded(mut self, triangles: usize) -> Self {
        let total = self.jobs();
        self.starts
            .resize(triangles.max(self.starts.len() - 1) + 1, total);
        self
    }

    /// All jobs of all triangles.
    pub fn jobs(&self) -> u32 {
        self.starts[self.starts.len() - 1]
    }
}

/// Voxelization rows of a triangle: its `u` range, or none when its columns are empty.
pub fn voxel_rows(tri: &VoxelTriangle, p: &FrameParams) -> u32 {
    let (lo, hi) = voxel_bounds(tri, p);
    let (u, t) = projection_axes(tri.axis);
    if hi[u] < lo[u] || hi[t] < lo[t] {
        0
    } else {
        (hi[u] - lo[u] + 1) as u32
    }
}

/// Pixels of one rasterization job: a short span of a row, so that a big triangle's rows
/// (up to 1280 pixels, each one invocation's loop before) spread over many invocations.
pub const RASTER_SPAN: u32 = 16;

/// Rasterization jobs of a triangle: the `RASTER_SPAN`-pixel spans of its bounding box's
/// pixel rows (`(x1 - x0) / RASTER_SPAN + 1` per row, as `visibility.wgsl`'s `raster_job`
/// counts them), or none when it covers no pixel column.
pub fn pixel_spans(t: &RasterTriangle, p: &FrameParams) -> u32 {
    let (x0, x1, y0, y1) = pixel_bounds(t, p);
    if x1 < x0 || y1 < y0 {
        0
    } else {
        (y1 - y0 + 1) as u32 * ((x1 - x0) as u32 / RASTER_SPAN + 1)
    }
}

/// `(triangle, row)` of job `job < jobs()`: the last triangle whose start is at most `job`.
pub fn find_job(starts: &[u32], job: u32) -> (u32, u32) {
    let mut lo = 0usize;
    let mut hi = starts.len() - 1;
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if starts[mid] <= job {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (lo as u32, job - starts[lo])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_row_is_exactly_one_job() {
        let mut x = 12345u32;
        for len in [1usize, 2, 3, 7, 64, 1000] {
            let rows: Vec<u32> = (0..len)
                .map(|_| {
                    // A linear congruential sequence (Numerical Recipes' constants).
                    x = x.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                    // A third of the triangles have no rows.
                    if x.is_multiple_of(3) {
                        0
                    } else {
                        x % 9
                    }
                })
                .collect();
            // Padded with room for more triangles, which have no jobs.
            let table = JobTable::new(rows.iter().copied(), "test")
                .unwrap()
                .padded(len + 5);
            let found: Vec<(u32, u32)> = (0..table.jobs())
                .map(|j| find_job(&table.starts, j))
                .collect();
            let expected: Vec<(u32, u32)> = rows
                .iter()
                .enumerate()
                .flat_map(|(i, &r)| (0..r).map(move |row| (i as u32, row)))
                .collect();
            assert_eq!(found, expected, "rows {rows:?}");
        }
    }

    #[test]
    fn too_many_jobs_is_an_error() {
        let rows = [u32::MAX, 1];
        assert!(matches!(
            JobTable::new(rows.into_iter(), "test"),
            Err(GpuError::TooManyJobs { total, .. }) if total == 1 << 32
        ));
    }
}
