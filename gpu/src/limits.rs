//! Every buffer of a frame within the adapter's binding and buffer limits, checked on the
//! plan before anything exists on the device, with an error that says what the buffer holds.

use crate::buffers::{DIFFUSE_GRID, STILL_SUMS};
use crate::error::GpuError;
use crate::plan::Shape;

/// What a buffer holds, for the error that says it is too large.
fn describe(name: &str) -> &str {
    // A kept copy is described as what it copies.
    if let Some((sum, _)) = STILL_SUMS.iter().find(|(_, kept)| *kept == name) {
        return describe(sum);
    }
    if let Some((half, _)) = DIFFUSE_GRID.iter().find(|(_, copy)| *copy == name) {
        return describe(half);
    }
    match name {
        "voxel_triangles" => "voxel triangle buffer",
        "raster_triangles" => "raster triangle buffer",
        "voxel_job_starts" | "coverage_job_starts" => "voxelization job table",
        "pixel_job_starts" => "rasterization job table",
        "fragments" => "fragment list (8 bytes per voxel fragment)",
        "counts" | "alpha_sums" | "opacity" | "sum_r" | "sum_g" | "sum_b" | "normal_x"
        | "normal_y" | "normal_z" | "normals" => "voxel count buffer (one u32 per voxel)",
        "grid_rg" | "grid_ba" => "voxel grid buffer (half of each voxel, all mip levels)",
        "blended" => "blended levels (a copy of the levels above 0 per diffuse cone direction)",
        "footprints" => "footprint bits (one per trilinear footprint, all mip levels)",
        "empty_space" => "empty-space distances (two per block of level 0)",
        "pixels" => "G-buffer",
        "depth" | "winner" | "back_depth" | "back_winner" | "nearest" | "farthest" => {
            "G-buffer depth buffer"
        }
        "back_pixels" => "G-buffer of the back layer",
        "image" => "image buffer",
        "sample_sums" => "supersampling buffer (three sums per pixel)",
        "materials" => "material buffer",
        "cone_steps" => "cone step tables",
        "log2_fractions" => "log2 table",
        "lights" => "light buffer",
        "caustic_samples" => "caustic samples (the light through glass)",
        "caustic_bins" => "caustic bin table (one u32 per 2³ voxels)",
        "emitter_scales" => "emitter scales (six Q12 per material)",
        "shadow_nodes" => "shadow ray hierarchy",
        "shadow_triangles" => "shadow ray triangles",
        other => other,
    }
}

/// Every buffer of the frame within the adapter's binding and buffer limits.
pub fn check_sizes(limits: &wgpu::Limits, shape: &Shape) -> Result<(), GpuError> {
    for &(name, bytes) in &shape.sizes {
        for (limit, max) in [
            (
                "max_storage_buffer_binding_size",
                limits.max_storage_buffer_binding_size,
            ),
            ("max_buffer_size", limits.max_buffer_size),
        ] {
            if bytes > max {
                return Err(GpuError::BufferTooLarge {
                    what: describe(name).into(),
                    bytes,
                    limit,
                    max,
                });
            }
        }
    }
    Ok(())
}

#[cfg(test)]
pub(crate) mod tests {
    use crate::error::GpuError;
    use crate::plan::{plan, Coverage};
    use crate::shaders::Depth;
    use conetrace_shared::{builtin_scene, prepare, Settings};

    /// llvmpipe's limits: 128 MiB per storage binding.
    pub fn llvmpipe() -> wgpu::Limits {
        wgpu::Limits {
            max_storage_buffer_binding_size: 128 << 20,
            max_buffer_size: 2047 << 20,
            max_compute_workgroups_per_dimension: 65535,
            ..wgpu::Limits::default()
        }
    }

    /// Every buffer of a 128³ and a 256³ frame at 1280×720 fits a 128 MiB binding; 512³ does
    /// not, and the error names the voxel buffers.
    #[test]
    fn a_256_cubed_frame_fits_llvmpipe() {
        let scene = builtin_scene("cornell").unwrap();
        let at = |resolution| {
            let settings = Settings {
                resolution,
                ..Settings::default()
            };
            plan(
                &llvmpipe(),
                (1, Depth::Packed),
                &prepare(&scene, &settings).unwrap(),
                Coverage::All,
            )
        };
        // At 128³ with the blended levels of six normals in a buffer of their own.
        for resolution in [128, 256] {
            let fits = at(resolution).unwrap();
            let largest = fits.shape.sizes.iter().map(|s| s.1).max().unwrap();
            assert!(largest <= 128 << 20, "{resolution}³: {largest} bytes");
            let blends = (fits.params.blend_count, resolution);
            assert!(matches!(blends, (6, 128) | (0, 256)), "{blends:?}");
        }
        match at(512) {
            Err(GpuError::BufferTooLarge { what, .. }) => assert!(what.contains("voxel"), "{what}"),
            other => panic!("512³ planned: {:?}", other.map(|p| p.shape)),
        }
    }
}
