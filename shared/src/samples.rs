//! Supersampling (`samples_per_pixel = 1 | 4 | 16`): where in a pixel each sample lies.
//!
//! A frame of `S` samples per pixel rasterizes and shades the image `S` times, once per
//! sample point, and averages the samples' linear colours per pixel before the gamma table:
//! a box filter over the pixel, as the path tracer's truth is. The points are fixed (the
//! Direct3D 11 standard multisample patterns), so both backends sample the same places.
//!
//! **Format**: a sample point is a position inside the pixel in subpixel units
//! (`1 / 2^SUBPIXEL_BITS` of a pixel) from its top-left corner, `0..16` on each axis; one
//! sample per pixel is the pixel centre, `(8, 8)`, what the rasterizer always sampled.

use crate::types::SUBPIXEL_BITS;

/// The sample counts a frame may have.
pub const SAMPLE_COUNTS: [u32; 3] = [1, 4, 16];

/// The pixel centre in subpixel units on either axis …
const CENTRE: i32 = 1 << (SUBPIXEL_BITS - 1);
/// … and as a sample point: a frame's only one, unless supersampled.
pub const PIXEL_CENTRE: [i32; 2] = [CENTRE, CENTRE];

/// Direct3D's standard 4-sample pattern, offsets from the centre in 1/16 pixel: a rotated grid,
/// so that near-horizontal and near-vertical edges each see four distinct coverages.
const FOUR: [[i32; 2]; 4] = [[-2, -6], [6, -2], [-6, 2], [2, 6]];

/// Direct3D's standard 16-sample pattern, offsets from the centre in 1/16 pixel: every row
/// and every column of the 16×16 subpixel grid holds one sample.
const SIXTEEN: [[i32; 2]; 16] = [
    [1, 1],
    [-1, -3],
    [-3, 2],
    [4, -1],
    [-5, -2],
    [2, 5],
    [5, 3],
    [3, -5],
    [-2, 6],
    [0, -7],
    [-4, -6],
    [-6, 4],
    [-8, 0],
    [7, -4],
    [6, 7],
    [-7, -8],
];

/// The sample points of a frame with `samples_per_pixel` samples (one of [`SAMPLE_COUNTS`];
/// any other count is one sample, which settings validation rules out before).
pub fn sample_points(samples_per_pixel: u32) -> Vec<[i32; 2]> {
    let offsets: &[[i32; 2]] = match samples_per_pixel {
        4 => &FOUR,
        16 => &SIXTEEN,
        _ => &[[0, 0]],
    };
    offsets
        .iter()
        .map(|o| [CENTRE + o[0], CENTRE + o[1]])
        .collect()
}

/// The smallest and largest sample coordinate of a frame on either axis: a triangle's pixel
/// rows are the pixels whose sample points, any of them, can lie in its bounding box.
pub fn sample_span(samples_per_pixel: u32) -> (i32, i32) {
    if samples_per_pixel > 1 {
        (0, (1 << SUBPIXEL_BITS) - 1)
    } else {
        (CENTRE, CENTRE)
    }
}

/// Largest linear colour (`Q12`) one sample adds to its pixel's sum: 2^26, so the sum of
/// sixteen stays below 2^31 (a sample brighter than 16 384 × white is white anyway).
pub const SAMPLE_MAX: i32 = 1 << 26;

/// The mean of a pixel's `count` samples from their sum, rounded to nearest.
pub fn resolve(sum: i32, count: u32) -> i32 {
    (sum + (count / 2) as i32) / count as i32
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every pattern lies inside the pixel and inside its span, with no point twice; the
    /// 16-sample pattern has one point in each subpixel row and column.
    #[test]
    fn the_patterns_fill_the_pixel() {
        for count in SAMPLE_COUNTS {
            let points = sample_points(count);
            assert_eq!(points.len(), count as usize);
            let (lo, hi) = sample_span(count);
            for p in &points {
                assert!(p.iter().all(|&c| (lo..=hi).contains(&c)), "{p:?}");
            }
            let mut unique = points.clone();
            unique.sort();
            unique.dedup();
            assert_eq!(unique.len(), points.len());
        }
        let sixteen = sample_points(16);
        for axis in 0..2 {
            let mut coords: Vec<i32> = sixteen.iter().map(|p| p[axis]).collect();
            coords.sort();
            assert_eq!(coords, (0..16).collect::<Vec<_>>());
        }
        assert_eq!(sample_points(1), vec![PIXEL_CENTRE]);
    }

    #[test]
    fn resolve_rounds_the_mean() {
        assert_eq!(resolve(7, 1), 7);
        assert_eq!(resolve(6, 4), 2);
        assert_eq!(resolve(5, 4), 1);
        assert_eq!(resolve(16 * SAMPLE_MAX, 16), SAMPLE_MAX);
    }
}
