//! Helpers for the voxel grid (the type itself is shared with the GPU backend).

use std::sync::atomic::AtomicU32;

use rayon::prelude::*;

pub use conetrace_shared::frame::{voxel_index, VoxelGrid};

/// A zeroed array of atomic counters, the CPU twin of a GPU `array<atomic<u32>>` (zeroed in
/// parallel: at 256³ one is 64 MiB of fresh pages).
pub fn atomic_zeros(len: usize) -> Vec<AtomicU32> {
    (0..len)
        .into_par_iter()
        .map(|_| AtomicU32::new(0))
        .collect()
}

/// Atomic counters starting from `values`.
pub fn atomic_from(values: &[u32]) -> Vec<AtomicU32> {
    values.par_iter().map(|&v| AtomicU32::new(v)).collect()
}

/// Plain values of atomic counters once every writer has finished (in place: same layout).
pub fn atomic_values(a: Vec<AtomicU32>) -> Vec<u32> {
    a.into_iter().map(AtomicU32::into_inner).collect()
}

/// The four rows of a `side³` level that a 2×2 block in (y, z) starting at `(y, z)` spans, in
/// the order `(y, z)`, `(y + 1, z)`, `(y, z + 1)`, `(y + 1, z + 1)`: what a mip parent and a
/// cone-sample footprint both read.
pub fn four_rows<T>(level: &[T], side: usize, y: usize, z: usize) -> [&[T]; 4] {
    [(0, 0), (1, 0), (0, 1), (1, 1)].map(|(dy, dz)| {
        let start = voxel_index(side as u32, 0, (y + dy) as u32, (z + dz) as u32);
        &level[start..start + side]
    })
}

/// Deterministic noise for the tests (xorshift32): the next value of `x`.
#[cfg(test)]
pub(crate) fn noise(x: &mut u32) -> u32 {
    *x ^= *x << 13;
    *x ^= *x >> 17;
    *x ^= *x << 5;
    *x
}

/// A sparse random grid for the tests, mips built: of `side³` level-0 voxels, those where the
/// noise is a multiple of `one_in` hold it shifted up by `shift` bits (opacity and colour),
/// the rest are empty.
#[cfg(test)]
pub(crate) fn sparse_grid(
    side: u32,
    seed: u32,
    one_in: u32,
    shift: u32,
    anisotropic: bool,
) -> VoxelGrid {
    let mut x = seed;
    let level0: Vec<u64> = (0..side.pow(3))
        .map(|_| {
            noise(&mut x);
            if x.is_multiple_of(one_in) {
                (x as u64) << shift
            } else {
                0
            }
        })
        .collect();
    VoxelGrid {
        resolution: side,
        anisotropic,
        levels: crate::mips::build_mips(level0, side, anisotropic),
        sides: Vec::new(),
    }
}
