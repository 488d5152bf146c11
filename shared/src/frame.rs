//! The products of a frame that both backends produce and the tests compare byte for byte.

/// The voxel grid: level 0 at `N³` and its filtered mip levels down to `1³`, each value an
/// `RGBA16` (premultiplied `Q12` colour with headroom to 16.0, alpha = opacity; see
/// `fixed::pack_rgba16`), voxels stored x-fastest: voxel `x + N·(y + N·z)`.
///
/// Level 0 holds one value per voxel. An isotropic grid's mips hold one value per voxel too;
/// an anisotropic grid's hold [`FACES`] per voxel (what a cone travelling along +x, −x, +y,
/// −y, +z, −z sees: see `reference/src/mips.rs`), value `k` of voxel `i` at `FACES·i + k`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct VoxelGrid {
    /// Voxels per side of level 0.
    pub resolution: u32,
    pub anisotropic: bool,
    /// `levels[l]` holds `(N >> l)³` voxels of [`VoxelGrid::faces`] values each.
    pub levels: Vec<Vec<u64>>,
    /// Level 0's packed mean normals (`sides.rs`), one per voxel, with `one_sided_voxels`;
    /// else empty.
    pub sides: Vec<u32>,
}

/// Directional values per voxel of an anisotropic mip level.
pub const FACES: usize = 6;

impl VoxelGrid {
    /// Voxels per side of level `l`.
    pub fn side(&self, level: usize) -> u32 {
        self.resolution >> level
    }

    /// Values per voxel of level `l`: 1, or [`FACES`] for an anisotropic mip level.
    pub fn faces(&self, level: usize) -> usize {
        faces(self.anisotropic, level)
    }

    /// Number of voxels with a non-zero alpha (in any direction) at `level`.
    pub fn occupied(&self, level: usize) -> usize {
        let faces = self.faces(level);
        self.levels[level]
            .chunks_exact(faces)
            .filter(|v| v.iter().any(|&v| v >> 48 != 0))
            .count()
    }
}

/// Values per voxel of level `l` of an (an)isotropic grid.
pub fn faces(anisotropic: bool, level: usize) -> usize {
    if anisotropic && level > 0 {
        FACES
    } else {
        1
    }
}

/// Where each level's footprint bits start (`reference/src/footprints.rs`), in 32-bit words,
/// then the total: level `l` of side `s` has `(s + 1)³` trilinear footprints, one bit each.
pub fn footprint_offsets(resolution: u32, levels: u32) -> Vec<u32> {
    let mut offsets = vec![0];
    for l in 0..levels {
        let footprints = ((resolution >> l) + 1).pow(3);
        offsets.push(offsets[l as usize] + footprints.div_ceil(32));
    }
    offsets
}

/// The farthest the empty-space distances count, in blocks (`reference/src/empty_space.rs`):
/// a block farther than this from anything holds `EMPTY_REACH`.
pub const EMPTY_REACH: u32 = 16;
/// Blocks per side of the empty-space distances, at most: a block is one voxel up to 64³.
pub const EMPTY_BLOCKS_MAX: u32 = 64;

/// The empty-space distances' blocks of a grid of `resolution³` (a power of two), as
/// `log2`s: of the blocks per side (at most [`EMPTY_BLOCKS_MAX`]) and of the voxels per side
/// of a block (one below it). Shifts, so that no GPU lane divides.
pub fn empty_shifts(resolution: u32) -> (u32, u32) {
    let all = resolution.trailing_zeros();
    let side = all.min(EMPTY_BLOCKS_MAX.trailing_zeros());
    (side, all - side)
}

/// Blocks of the empty-space distances of a grid of `resolution³`, all of them (`n³`).
pub fn empty_blocks(resolution: u32) -> u32 {
    1 << (3 * empty_shifts(resolution).0)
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
