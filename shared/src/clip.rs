//! Sutherland–Hodgman clipping of convex polygons by half-spaces, on the host in `f64`.
//! Used to keep every kernel coordinate inside the range its fixed-point format covers.

/// Clips `polygon` to the half-space where `distance(v) >= 0`; `lerp(a, b, t)` makes the vertex
/// at parameter `t` from `a` to `b`. Returns fewer than 3 vertices when nothing is left.
pub fn clip_polygon<V: Copy>(
    polygon: &[V],
    distance: impl Fn(&V) -> f64,
    lerp: impl Fn(&V, &V, f64) -> V,
) -> Vec<V> {
    let mut out = Vec::with_capacity(polygon.len() + 1);
    for (i, a) in polygon.iter().enumerate() {
        let b = &polygon[(i + 1) % polygon.len()];
        let (da, db) = (distance(a), distance(b));
        if da >= 0.0 {
            out.push(*a);
        }
        if (da >= 0.0) != (db >= 0.0) {
            out.push(lerp(a, b, da / (da - db)));
        }
    }
    out
}

/// Splits a convex polygon into a triangle fan around its first vertex.
pub fn fan(polygon: &[impl Copy]) -> impl Iterator<Item = [usize; 3]> + '_ {
    (1..polygon.len().saturating_sub(1)).map(|i| [0, i, i + 1])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clips_a_triangle_to_a_half_plane() {
        let tri = [[0.0, 0.0], [2.0, 0.0], [0.0, 2.0]];
        let out = clip_polygon(
            &tri,
            |p| 1.0 - p[0],
            |a, b, t| [a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t],
        );
        assert_eq!(out, vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 2.0]]);
        assert_eq!(fan(&out).count(), 2);
        assert!(clip_polygon(&tri, |p| p[0] - 5.0, |a, _, _| *a).len() < 3);
    }
}
