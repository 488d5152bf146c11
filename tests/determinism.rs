//! The same bytes for any thread count and any triangle order.

mod common;

use common::{render_with_threads, small};
use conetrace::reference::render;
use conetrace::shared::{Settings, VoxelizeMode, BUILTIN_SCENES};

#[test]
fn identical_bytes_for_one_and_several_threads() {
    for (name, _) in BUILTIN_SCENES {
        for voxelize in [VoxelizeMode::Surface, VoxelizeMode::Conservative] {
            let prep = small(
                name,
                96,
                64,
                &Settings {
                    resolution: 32,
                    voxelize,
                    ..Settings::default()
                },
            );
            let one = render_with_threads(&prep, 1);
            let many = render_with_threads(&prep, 3);
            assert_eq!(
                one.grid, many.grid,
                "{name} {voxelize:?}: voxel grid differs"
            );
            assert_eq!(
                one.gbuffer, many.gbuffer,
                "{name} {voxelize:?}: G-buffer differs"
            );
            assert_eq!(one.image, many.image, "{name} {voxelize:?}: image differs");
        }
    }
}

/// Reversing both triangle lists (and rotating each voxel triangle's vertices) changes neither
/// the voxel grid nor the depth buffer: both are order-independent reductions. (Which of two
/// triangles at exactly equal depth wins does depend on the order, by design: the lower index.)
#[test]
fn triangle_order_changes_neither_grid_nor_depth() {
    let settings = Settings {
        resolution: 32,
        voxelize: VoxelizeMode::Conservative,
        ..Settings::default()
    };
    let prep = small("cornell", 64, 48, &settings);
    let mut reversed = prep.clone();
    reversed.voxel_triangles.reverse();
    // Rotating the vertices of each triangle changes neither its coverage nor its lighting.
    for t in &mut reversed.voxel_triangles {
        t.v.rotate_left(1);
        *t = conetrace::shared::snap::voxel_triangle(t.v, t.normal, t.material);
    }
    reversed.raster_triangles.reverse();
    let (a, b) = (render(&prep), render(&reversed));
    assert_eq!(a.grid, b.grid);
    assert_eq!(a.gbuffer.depth, b.gbuffer.depth);
    assert!(a.gbuffer.depth.iter().any(|&d| d != u32::MAX));
}
