//! Helpers for the voxel grid (the type itself is shared with the GPU backend).

use std::sync::atomic::{AtomicU32, Ordering};

pub use conetrace_shared::frame::{voxel_index, VoxelGrid};

/// A zeroed array of atomic counters, the CPU twin of a GPU `array<atomic<u32>>`.
pub fn atomic_zeros(len: usize) -> Vec<AtomicU32> {
    (0..len).map(|_| AtomicU32::new(0)).collect()
}

/// Plain values of atomic counters once every writer has finished.
pub fn atomic_values(a: &[AtomicU32]) -> Vec<u32> {
    a.iter().map(|v| v.load(Ordering::Relaxed)).collect()
}
