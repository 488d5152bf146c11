//! Where a ray refracted into a curved transparent object leaves it. A pixel knows its front
//! surface and, in the back layer, the surface behind it at the same pixel; the refracted ray
//! leaves elsewhere. Leaving through the back point with the back point's normal, as through a
//! slab, turns it wrong on a curved surface: on a sphere the ray meets that normal at
//! `2θi − θt` instead of `θt`, so that from a few degrees off centre on, total internal
//! reflection sent the cones back into the sphere (the `glass` scene's rings and crescent).
//!
//! So the surface is taken for the sphere that touches the front surface at the front point
//! (its centre on the front normal's line) and passes through the back point: its radius is
//! `|D| / (2·cos φ)` for the chord `D` from front to back at angle `φ` to that line. Where the
//! sphere's normal at the back point agrees with the back layer's there (within about 8°),
//! the ray leaves where it meets that sphere again, through the sphere's normal there: exact
//! for a sphere (the G-buffer's normals are the mesh's interpolated ones), and a slab seen
//! head on is such a sphere too. Elsewhere (a slab seen obliquely, shapes that no sphere fits)
//! the caller keeps the slab's exit. Kernel arithmetic, shared by the CPU and
//! `gpu/shader/curved_exit.wgsl`.

use crate::fixed::{add3, div12, dot12, length3, mul_unit, normalize3, scale_unit, sub3, ONE};

/// The smallest cosine (`Q12`) between the chord and the front normal's line for which a
/// sphere is fitted (about 86°): nearer grazing, its radius is a quotient of rounding errors.
pub const MIN_COS: i32 = ONE / 16;

/// The smallest cosine (`Q12`) between the fitted sphere's normal at the back point and the
/// back layer's normal there for which the sphere is taken (about 8°).
pub const MIN_AGREEMENT: i32 = ONE * 99 / 100;

/// The largest radius (voxels) a fitted sphere may have: every grid fits in it, and it keeps
/// `div12`'s quotient and the chord below their bounds.
pub const MAX_RADIUS: i32 = 4096;

/// The exit point (grid `Q12`) and the unit normal there facing into the object (`Q12`, the
/// way a back-layer normal faces, toward the camera), of a ray refracted along the unit vector
/// `inside` at the `front` point with unit normal `front_normal` (facing out, toward the
/// camera), given the `back` point behind it and its unit normal `back_normal` (facing in):
/// `None` where no sphere fits both.
pub fn curved_exit(
    front: [i32; 3],
    front_normal: [i32; 3],
    back: [i32; 3],
    back_normal: [i32; 3],
    inside: [i32; 3],
) -> Option<([i32; 3], [i32; 3])> {
    // The front normal's line into the object, `front + u·a`.
    let a = front_normal.map(|c| -c);
    let chord = sub3(back, front);
    let cos_phi = dot12(normalize3(chord), a);
    if cos_phi < MIN_COS {
        return None;
    }
    // The radius `|D| / (2·cos φ)`, in voxels below `MAX_RADIUS`.
    let (span, twice) = (length3(chord), 2 * cos_phi);
    if span / twice >= MAX_RADIUS {
        return None;
    }
    let radius = div12(span, twice);
    let centre = add3(front, scale_unit(a, radius));
    if dot12(normalize3(sub3(centre, back)), back_normal) < MIN_AGREEMENT {
        return None;
    }
    // The ray's chord through that sphere from `front` along `inside`: `2r·cos θt`.
    let through = 2 * mul_unit(dot12(inside, a), radius);
    if through <= 0 {
        return None;
    }
    let exit = add3(front, scale_unit(inside, through));
    Some((exit, normalize3(sub3(centre, exit))))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn q12(v: [f64; 3]) -> [i32; 3] {
        v.map(|c| (c * ONE as f64).round() as i32)
    }

    fn unit(v: [f64; 3]) -> [f64; 3] {
        let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        v.map(|c| c / l)
    }

    fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    }

    /// A camera ray along `view` meeting a sphere of radius 12 voxels at `angle` from its
    /// normal: the front point and normal (out), the back point and normal (in), the ray
    /// refracted into glass of index 1.5, and where it leaves, in floating point.
    #[allow(clippy::type_complexity)]
    fn sphere_ray(angle: f64) -> ([f64; 3], [f64; 3], [f64; 3], [f64; 3], [f64; 3], [f64; 3]) {
        let (centre, radius) = ([30.0, 20.0, 40.0], 12.0);
        let view = unit([0.1, -0.2, -1.0]);
        let side = unit(cross(cross(view, [1.0, 0.3, 0.1]), view));
        let n_front: [f64; 3] =
            std::array::from_fn(|c| -view[c] * angle.cos() + side[c] * angle.sin());
        let front: [f64; 3] = std::array::from_fn(|c| centre[c] + radius * n_front[c]);
        let back: [f64; 3] =
            std::array::from_fn(|c| front[c] + 2.0 * radius * angle.cos() * view[c]);
        let n_back: [f64; 3] = std::array::from_fn(|c| (centre[c] - back[c]) / radius);
        let eta = 1.0 / 1.5;
        let cos_t = (1.0 - eta * eta * angle.sin().powi(2)).sqrt();
        let inside = unit(std::array::from_fn(|c| {
            eta * view[c] + (eta * angle.cos() - cos_t) * n_front[c]
        }));
        let exit: [f64; 3] = std::array::from_fn(|c| front[c] + 2.0 * radius * cos_t * inside[c]);
        (front, n_front, back, n_back, inside, exit)
    }

    /// Rays refracted into a sphere leave it where the exact geometry says (within a
    /// hundredth of a voxel, two near grazing), through the sphere's normal there, from its
    /// centre to 86° off it.
    #[test]
    fn a_sphere_is_left_where_it_is_left() {
        for k in 0..40 {
            let angle = k as f64 * 0.0384;
            let (front, n_front, back, n_back, inside, exact) = sphere_ray(angle);
            let (exit, normal) = curved_exit(
                q12(front),
                q12(n_front),
                q12(back),
                q12(n_back),
                q12(inside),
            )
            .unwrap_or_else(|| panic!("no sphere at {angle} rad"));
            let exact_normal: [f64; 3] =
                std::array::from_fn(|c| (front[c] - n_front[c] * 12.0 - exact[c]) / 12.0);
            let tolerance = if angle < 1.45 { 0.01 } else { 0.03 };
            for c in 0..3 {
                let off = exit[c] as f64 / ONE as f64 - exact[c];
                assert!(
                    off.abs() < tolerance,
                    "exit {exit:?} vs {exact:?} at {angle} rad"
                );
                let turn = normal[c] as f64 / ONE as f64 - exact_normal[c];
                assert!(turn.abs() < 0.001, "normal {normal:?} at {angle} rad");
            }
        }
    }

    /// A slab seen obliquely, and a sphere whose back normal is turned 20°, are not taken for
    /// spheres; nor is a surface met at 87° to its normal.
    #[test]
    fn slabs_and_other_shapes_keep_the_slab_exit() {
        let n = q12([0.0, 0.0, 1.0]);
        let view = [0.5, 0.0, -(0.75f64).sqrt()];
        let front = [10.0, 10.0, 20.0];
        let back: [f64; 3] = std::array::from_fn(|c| front[c] + 4.0 / view[2].abs() * view[c]);
        let inside = q12(unit([0.3, 0.0, -1.0]));
        assert_eq!(curved_exit(q12(front), n, q12(back), n, inside), None);
        let (front, n_front, back, n_back, inside, _) = sphere_ray(0.5);
        let turn = 20f64.to_radians();
        let turned = [
            n_back[0] * turn.cos() + n_back[2] * turn.sin(),
            n_back[1],
            n_back[2] * turn.cos() - n_back[0] * turn.sin(),
        ];
        let turned = unit(turned);
        assert!(curved_exit(
            q12(front),
            q12(n_front),
            q12(back),
            q12(n_back),
            q12(inside)
        )
        .is_some());
        assert_eq!(
            curved_exit(
                q12(front),
                q12(n_front),
                q12(back),
                q12(turned),
                q12(inside)
            ),
            None
        );
        let (front, n_front, back, n_back, inside, _) = sphere_ray(87f64.to_radians());
        assert_eq!(
            curved_exit(
                q12(front),
                q12(n_front),
                q12(back),
                q12(n_back),
                q12(inside)
            ),
            None
        );
    }
}
