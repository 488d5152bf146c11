//! Pictures of the voxel grid (`conetrace voxels`), a debugging view in the same integer
//! arithmetic as the kernels: for one mip level, a ray from the camera through every pixel
//! marches the level in quarter-texel steps with nearest lookups, accumulating front to back,
//! so each voxel shows as a cube of its stored colour (like the report's figures 4 and 5); an
//! anisotropic level shows the blend of directional values that a cone along the ray reads.

use rayon::prelude::*;

use conetrace_shared::fixed::{add3, channel16, mul12, mul_shr, normalize3, scale_wide, sub3, ONE};
use conetrace_shared::types::flags;
use conetrace_shared::Prepared;

use conetrace_reference::cone::OPAQUE;
use conetrace_reference::grid::{voxel_index, VoxelGrid};
use conetrace_reference::sampler::{facing, voxel_value};
use conetrace_reference::shade::encode_pixel;

/// Unit camera ray through the centre of pixel `(x, y)`, `Q12`.
pub fn camera_ray(prep: &Prepared, x: u32, y: u32) -> [i32; 3] {
    let p = &prep.params;
    let ndc_x = (((2 * x + 1) as i32) << 12) / p.width as i32 - ONE;
    let ndc_y = ONE - (((2 * y + 1) as i32) << 12) / p.height as i32;
    normalize3(
        [0, 1, 2]
            .map(|c| p.forward[c] + mul_shr(p.right[c], ndc_x, 12) + mul_shr(p.up[c], ndc_y, 12)),
    )
}

/// One pixel of the view of `level`, RGBA8.
pub fn voxel_view_pixel(prep: &Prepared, grid: &VoxelGrid, level: u32, x: u32, y: u32) -> u32 {
    let p = &prep.params;
    let dir = camera_ray(prep, x, y);
    let side = grid.side(level as usize) as i32;
    let data = &grid.levels[level as usize];
    let faces = grid.faces(level as usize);
    let facing = facing(dir, p.has(flags::OCCLUDING_FACES));
    let n = (p.resolution as i32) << 12;
    // From the eye to past the far side of the volume.
    let center = [n / 2, n / 2, n / 2];
    let to_center = sub3(center, p.eye);
    let reach = conetrace_shared::fixed::length3(to_center) + n;
    let step = (ONE << level) / 4;
    let mut acc = [0; 4];
    let mut t = 0;
    while t < reach && acc[3] < OPAQUE {
        let q = add3(p.eye, scale_wide(dir, t));
        let i = q.map(|c| (c >> 12) >> level);
        if q.iter().all(|&c| c >= 0 && c < n) && i.iter().all(|&c| c < side) {
            let voxel = voxel_index(side as u32, i[0] as u32, i[1] as u32, i[2] as u32);
            let s = voxel_value(&data[voxel * faces..(voxel + 1) * faces], &facing);
            let free = ONE - acc[3];
            for c in 0..4 {
                acc[c] += mul12(free, s[c]);
            }
        }
        t += step;
    }
    let free = ONE - acc[3];
    let color = [0, 1, 2].map(|c| acc[c] + mul12(free, p.background[c]));
    encode_pixel(prep, color, (x + y * p.width) as usize)
}

/// The whole view of one level, row-major RGBA8.
pub fn voxel_view(prep: &Prepared, grid: &VoxelGrid, level: u32) -> Vec<u32> {
    let (w, h) = (prep.params.width, prep.params.height);
    (0..w * h)
        .into_par_iter()
        .map(|i| voxel_view_pixel(prep, grid, level, i % w, i / w))
        .collect()
}

/// Level 0 of the grid as a `.npy` file: shape `(N, N, N, 4)`, `u16` (`Q12`: 4096 is 1.0;
/// premultiplied RGB and alpha), C order, so `a[z, y, x]` is the voxel at `x + N·(y + N·z)`,
/// the grid's own layout.
pub fn level0_npy(grid: &VoxelGrid) -> anyhow::Result<Vec<u8>> {
    use npyz::WriterBuilder;
    let n = grid.resolution as u64;
    let mut bytes = Vec::new();
    let mut writer = npyz::WriteOptions::<u16>::new()
        .default_dtype()
        .shape(&[n, n, n, 4])
        .writer(&mut bytes)
        .begin_nd()?;
    let channels = |&v: &u64| [0, 1, 2, 3].map(|c| channel16(v, c) as u16);
    writer.extend(grid.levels[0].iter().flat_map(channels))?;
    writer.finish()?;
    Ok(bytes)
}
