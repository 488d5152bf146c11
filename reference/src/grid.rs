//! The voxel grid: level 0 at `N³` and its box-filtered mip levels down to `1³`, each voxel an
//! RGBA8 value (premultiplied colour, alpha = opacity) packed into a `u32`, red in the low byte,
//! stored x-fastest: index `x + N·(y + N·z)`.

use std::sync::atomic::{AtomicU32, Ordering};

#[derive(Clone, Debug, PartialEq, Eq)]
pub struct VoxelGrid {
    /// Voxels per side of level 0.
    pub resolution: u32,
    /// `levels[l]` holds `(N >> l)³` voxels.
    pub levels: Vec<Vec<u32>>,
}

impl VoxelGrid {
    /// Voxels per side of level `l`.
    pub fn side(&self, level: usize) -> u32 {
        self.resolution >> level
    }

    /// Number of voxels with non-zero alpha at `level`.
    pub fn occupied(&self, level: usize) -> usize {
        self.levels[level].iter().filter(|&&v| v >> 24 != 0).count()
    }
}

/// Index of voxel `(x, y, z)` in a grid of `side³`.
pub fn voxel_index(side: u32, x: u32, y: u32, z: u32) -> usize {
    (x + side * (y + side * z)) as usize
}

/// A zeroed array of atomic counters, the CPU twin of a GPU `array<atomic<u32>>`.
pub fn atomic_zeros(len: usize) -> Vec<AtomicU32> {
    (0..len).map(|_| AtomicU32::new(0)).collect()
}

/// Plain values of atomic counters once every writer has finished.
pub fn atomic_values(a: &[AtomicU32]) -> Vec<u32> {
    a.iter().map(|v| v.load(Ordering::Relaxed)).collect()
}
