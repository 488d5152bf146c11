//! Which way a voxel's surfaces face: the mean normal of its fragments, and the weight it
//! gives each face of an anisotropic parent (`reference/src/mips.rs`) and, blended by a
//! cone's facing, each texel of level 0 a cone reads (`sampler::side_weight`). A voxel held no
//! side of its own, so a cone met a floor's voxels from above and below alike, and the far half of
//! a glowing ball as well as its near half; weighted, a voxel whose surfaces face away from a
//! cone's direction is empty along it (its light and its opacity), one seen face on or edge on
//! is as it was. Twin: `gpu/shader/sides.wgsl`.
//!
//! Format: the fragments' `Q12` normals summed per voxel (as `u32`, two's complement: the
//! GPU's atomics), divided by the fragment count (truncating), then `Q9` (`>> 3`) clamped to
//! `-511..=511`, three 10-bit two's complement fields, x in bits 0–9, y 10–19, z 20–29.
//! A voxel whose surfaces face opposite ways (a one-voxel wall) has a mean near zero and
//! weighs 1 every way.

use crate::fixed::ONE;

/// The packed mean normal of a voxel from its fragments' normal sums and count.
pub fn pack_normal(sum: [u32; 3], count: u32) -> u32 {
    if count == 0 {
        return 0;
    }
    let mut packed = 0;
    for (a, &s) in sum.iter().enumerate() {
        let mean = s as i32 / count as i32;
        let q9 = (mean >> 3).clamp(-511, 511);
        packed |= ((q9 as u32) & 0x3ff) << (10 * a);
    }
    packed
}

/// Component `axis` of a packed normal, `Q9`.
#[inline]
pub fn normal_axis(packed: u32, axis: usize) -> i32 {
    // The field's sign bit moved to bit 31, then shifted back arithmetically.
    ((packed << (22 - 10 * axis)) as i32) >> 22
}

/// The weight (`Q12`) of a voxel with packed normal `packed` in `face` (`+x, −x, +y, −y, +z,
/// −z`, the direction a cone travels): 1 while its surfaces face the cone or are edge on
/// (`cos >= 0`, `cos` the cosine between the normal and the direction back to the cone),
/// falling to 0 at `cos = −1/8`, so that a mean of opposite normals changes little.
#[inline]
pub fn face_weight(packed: u32, face: usize) -> i32 {
    let n = normal_axis(packed, face / 2);
    let cos = if face.is_multiple_of(2) { -n } else { n };
    // Q9 to Q12 is << 3, and the ramp's slope of 8 is << 3 more.
    (ONE + (cos << 6)).clamp(0, ONE)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_packed_normal_keeps_each_axis() {
        let n = [ONE, -ONE / 2, 100];
        let packed = pack_normal(n.map(|c| (3 * c) as u32), 3);
        assert_eq!([0, 1, 2].map(|a| normal_axis(packed, a)), [511, -256, 12]);
        assert_eq!(pack_normal([5, 5, 5], 0), 0);
    }

    /// A floor (normal +y) is empty to a cone going up, away from it, and whole to one coming
    /// down onto it or passing along it; a mean of opposite normals weighs 1 both ways.
    #[test]
    fn a_voxel_seen_from_behind_weighs_nothing() {
        let floor = pack_normal([0, ONE as u32, 0], 1);
        assert_eq!(face_weight(floor, 2), 0, "+y, leaving the floor");
        assert_eq!(face_weight(floor, 3), ONE, "-y, onto the floor");
        for face in [0, 1, 4, 5] {
            assert_eq!(face_weight(floor, face), ONE, "face {face}, along it");
        }
        let wall = pack_normal([(ONE - ONE) as u32, 0, 0], 2);
        assert_eq!((face_weight(wall, 0), face_weight(wall, 1)), (ONE, ONE));
        let tilted = pack_normal([0, (ONE / 16) as u32, 0], 1);
        assert_eq!(face_weight(tilted, 2), ONE / 2, "half way down the ramp");
    }
}
