//! The diffuse cone table: directions in the local frame of a surface and their weights.

use crate::fixed::{to_q12, ONE};
use crate::types::DIFFUSE_CONES;

/// The 9 diffuse cones: one along the normal and 8 at `tilt` from it, 45° apart in azimuth.
/// Weights are proportional to the cosine of each cone's angle to the normal, normalized.
pub fn diffuse_cones(tilt_deg: f32) -> ([[i32; 3]; DIFFUSE_CONES], [i32; DIFFUSE_CONES]) {
    let tilt = (tilt_deg as f64).to_radians();
    let mut dirs = [[0, 0, ONE]; DIFFUSE_CONES];
    let total = 1.0 + 8.0 * tilt.cos();
    let mut weights = [0; DIFFUSE_CONES];
    for (k, dir) in dirs.iter_mut().enumerate().skip(1) {
        let phi = (k - 1) as f64 * std::f64::consts::FRAC_PI_4;
        *dir = [
            to_q12(tilt.sin() * phi.cos()),
            to_q12(tilt.sin() * phi.sin()),
            to_q12(tilt.cos()),
        ];
        weights[k] = to_q12(tilt.cos() / total);
    }
    // The central cone takes the rounding remainder, so the weights sum to exactly 1.0.
    weights[0] = ONE - weights[1..].iter().sum::<i32>();
    (dirs, weights)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn diffuse_cone_weights_sum_to_one() {
        let (dirs, weights) = diffuse_cones(45.0);
        assert_eq!(weights.iter().sum::<i32>(), ONE);
        assert_eq!(dirs[0], [0, 0, ONE]);
        for d in &dirs[1..] {
            let len = ((d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) as f64).sqrt();
            assert!((len - ONE as f64).abs() < 2.0);
        }
    }
}
