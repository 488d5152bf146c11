//! The products of a frame that both backends produce and the tests compare byte for byte.

/// The voxel grid: level 0 at `N³` and its box-filtered mip levels down to `1³`, each voxel an
/// `RGBA16` value (premultiplied `Q12` colour with headroom to 16.0, alpha = opacity; see
/// `fixed::pack_rgba16`), stored x-fastest: index `x + N·(y + N·z)`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct VoxelGrid {
    /// Voxels per side of level 0.
    pub resolution: u32,
    /// `levels[l]` holds `(N >> l)³` voxels.
    pub levels: Vec<Vec<u64>>,
}

impl VoxelGrid {
    /// Voxels per side of level `l`.
    pub fn side(&self, level: usize) -> u32 {
        self.resolution >> level
    }

    /// Number of voxels with non-zero alpha at `level`.
    pub fn occupied(&self, level: usize) -> usize {
        self.levels[level].iter().filter(|&&v| v >> 48 != 0).count()
    }
}

/// Index of voxel `(x, y, z)` in a grid of `side³`.
pub fn voxel_index(side: u32, x: u32, y: u32, z: u32) -> usize {
    (x + side * (y + side * z)) as usize
}

/// Triangle index of a pixel that nothing covers.
pub const NO_TRIANGLE: u32 = u32::MAX;

/// Per-pixel surface attributes, row-major from the top-left pixel.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct GBuffer {
    pub width: u32,
    pub height: u32,
    /// `Q24` depth, `u32::MAX` where empty.
    pub depth: Vec<u32>,
    /// Index into `Prepared::raster_triangles`, or [`NO_TRIANGLE`].
    pub triangle: Vec<u32>,
    /// Grid position, `Q12`.
    pub position: Vec<[i32; 3]>,
    /// Unit normal facing the camera, `Q12`.
    pub normal: Vec<[i32; 3]>,
    pub material: Vec<u32>,
}
