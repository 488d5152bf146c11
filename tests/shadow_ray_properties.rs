//! Property tests of the shadow rays' segment–triangle test (proptest; `PROPTEST_CASES` sets
//! the number of cases, default 256), against oracles written apart from the kernel: the
//! crossing in `f64` (Möller–Trumbore) wherever it is not within a margin of an edge or of the
//! triangle's plane, and, on a closed box, the count of faces a segment from inside to outside
//! crosses: one, wherever it misses the corners, through the edges and the faces' diagonals
//! included (the edge rule, `edge_keeps`).

use conetrace::reference::shadow_rays::segment_crosses;
use conetrace::shared::shadow_bvh::SHADOW_OFFSET;
use conetrace::shared::types::ShadowTriangle;
use proptest::prelude::*;

fn tri(a: [i32; 3], b: [i32; 3], c: [i32; 3]) -> ShadowTriangle {
    ShadowTriangle {
        a,
        transmittance: 0,
        b,
        c,
    }
}

fn f(v: [i32; 3]) -> [f64; 3] {
    v.map(|c| c as f64)
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The `f64` answer where it is clear: `Some(crossing)`, or `None` within a margin of an edge,
/// of either end, or of the triangle's plane at the start (the kernel's `SHADOW_OFFSET` zone).
fn oracle(o: [i32; 3], l: [i32; 3], t: &ShadowTriangle) -> Option<bool> {
    let (o, l) = (f(o), f(l));
    let (a, b, c) = (f(t.a), f(t.b), f(t.c));
    let n = cross(sub(b, a), sub(c, a));
    let area = dot(n, n).sqrt();
    if area < 1.0 {
        return None;
    }
    let start_height = dot(n, sub(o, a)) / area;
    if start_height.abs() < SHADOW_OFFSET as f64 + 1.0 {
        return None;
    }
    let d = sub(l, o);
    let denom = dot(n, d);
    if denom.abs() < 1e-9 {
        return Some(false);
    }
    let t_hit = dot(n, sub(a, o)) / denom;
    let length = dot(d, d).sqrt();
    if (t_hit * length).abs() < 1.0 || ((1.0 - t_hit) * length).abs() < 1.0 {
        return None;
    }
    if !(0.0..=1.0).contains(&t_hit) {
        return Some(false);
    }
    let p = [0, 1, 2].map(|k| o[k] + d[k] * t_hit);
    // Distances from p to each edge's line, inside positive.
    let edge = |u: [f64; 3], v: [f64; 3]| {
        let e = sub(v, u);
        dot(cross(e, sub(p, u)), n) / area / dot(e, e).sqrt()
    };
    let dists = [edge(a, b), edge(b, c), edge(c, a)];
    if dists.iter().any(|x| x.abs() < 0.5) {
        return None;
    }
    Some(dists.iter().all(|&x| x > 0.0))
}

fn point(lo: i32, hi: i32) -> impl Strategy<Value = [i32; 3]> {
    [lo..hi, lo..hi, lo..hi]
}

proptest! {
    /// Away from edges and ends the integer test is the crossing in floating point; the
    /// segment's far end aimed at a point near the triangle, so that about half cross.
    #[test]
    fn the_integer_test_is_the_crossing_away_from_edges(
        a in point(-1024, 3072),
        b in point(-1024, 3072),
        c in point(-1024, 3072),
        o in point(-2048, 4096),
        bary in (-0.3f64..1.3, -0.3f64..1.3),
        beyond in 1.05f64..3.0,
    ) {
        let t = tri(a, b, c);
        let target = [0, 1, 2].map(|k| {
            a[k] as f64 + bary.0 * (b[k] - a[k]) as f64 + bary.1 * (c[k] - a[k]) as f64
        });
        let l = [0, 1, 2].map(|k| {
            (o[k] as f64 + beyond * (target[k] - o[k] as f64)).round().clamp(-2048.0, 4096.0) as i32
        });
        if let Some(want) = oracle(o, l, &t) {
            prop_assert_eq!(segment_crosses(o, l, &t), want, "{:?} -> {:?} against {:?}", o, l, t);
        }
    }

    /// A segment from inside a closed box to outside crosses exactly one of its twelve
    /// triangles, through a face's diagonal or along an edge between two faces too; only a
    /// line through a corner is left out. Small coordinates make edge hits common.
    #[test]
    fn a_segment_leaves_a_closed_box_once(
        o in point(9, 24),
        l in point(-40, 72),
    ) {
        prop_assume!(!(0..=32).contains(&l[0]) || !(0..=32).contains(&l[1]) || !(0..=32).contains(&l[2]));
        let corners: Vec<[i32; 3]> = (0..8).map(|i| [(i & 1) * 32, (i >> 1 & 1) * 32, (i >> 2 & 1) * 32]).collect();
        let d = [0, 1, 2].map(|k| (l[k] - o[k]) as i64);
        let through_corner = corners.iter().any(|v| {
            let w = [0, 1, 2].map(|k| (v[k] - o[k]) as i64);
            let x = [d[1] * w[2] - d[2] * w[1], d[2] * w[0] - d[0] * w[2], d[0] * w[1] - d[1] * w[0]];
            x == [0, 0, 0]
        });
        prop_assume!(!through_corner);
        // Each face as two triangles wound outward (counter-clockwise seen from outside).
        let quad = |p: [usize; 4]| {
            let v = p.map(|i| corners[i]);
            [tri(v[0], v[1], v[2]), tri(v[0], v[2], v[3])]
        };
        let faces = [
            quad([0, 2, 3, 1]), // z = 0, outward -z
            quad([4, 5, 7, 6]), // z = 32
            quad([0, 1, 5, 4]), // y = 0
            quad([2, 6, 7, 3]), // y = 32
            quad([0, 4, 6, 2]), // x = 0
            quad([1, 3, 7, 5]), // x = 32
        ];
        let crossings = faces.iter().flatten().filter(|t| segment_crosses(o, l, t)).count();
        prop_assert_eq!(crossings, 1, "{:?} -> {:?}", o, l);
    }
}
