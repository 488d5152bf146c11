//! Property tests of voxelization coverage and of the mips (proptest; `PROPTEST_CASES` sets the
//! number of cases, default 256). The oracles here are written independently of the kernels:
//! exact `i128` arithmetic on the snapped voxel coordinates, and `f64` with a safety margin on
//! the input (unsnapped) triangles. (Long because each property brings its own generator and
//! oracle; splitting them would scatter the shared ones.)
//!
//! Conventions under test:
//! * `conservative` marks exactly the voxels whose **closed** box, grown by `SNAP_DILATION`
//!   units, meets the snapped triangle: a triangle that only touches a face, an edge or a corner
//!   of a voxel marks it. So it marks every voxel that the **input** triangle touches, at every
//!   resolution, and only voxels within 1.5 units of it.
//! * `surface` marks a subset of that, at most one voxel per column of the dominant-axis
//!   projection, and every marked voxel contains a point of the triangle, so its centre lies
//!   within `√3/2` voxel of the triangle.
//! * On closed meshes `conservative` separates inside from outside: no 6-connected path of empty
//!   voxels leads from a voxel whose centre is inside to the border. `surface` guarantees less:
//!   every line along a triangle's dominant axis through a column centre it covers hits a
//!   marked voxel; across edges where the dominant axis changes, 6-connected leaks are possible.

use std::collections::{BTreeSet, VecDeque};

use conetrace::reference::fragments::voxelize_triangle;
use conetrace::reference::mips::build_mips;
use conetrace::reference::voxelize::coverage_pass;
use conetrace::shared::bounds::fragment_bound;
use conetrace::shared::fixed::channel16;
use conetrace::shared::prepare::prepare;
use conetrace::shared::shapes::{cuboid, sphere};
use conetrace::shared::snap::{voxel_triangle, SNAP_DILATION};
use conetrace::shared::types::{FrameParams, VoxelTriangle};
use conetrace::shared::{
    builtin_scene, Camera, Material, Mesh, Scene, Settings, Volume, VoxelizeMode,
};
use glam::{Mat4, Quat, Vec3};
use proptest::prelude::*;

/// Where shrunk failing cases are kept (commit them: proptest replays them first).
fn regressions() -> Option<Box<dyn proptest::test_runner::FailurePersistence>> {
    Some(Box::new(
        proptest::test_runner::FileFailurePersistence::Direct(
            "tests/proptest-regressions/voxel_properties.txt",
        ),
    ))
}

/// The case count: `PROPTEST_CASES` (which proptest reads into its default config) or 256.
fn cases() -> u32 {
    ProptestConfig::default().cases
}

fn params(resolution: u32, voxelize: VoxelizeMode) -> FrameParams {
    let settings = Settings {
        resolution,
        voxelize,
        ..Settings::default()
    };
    prepare(&builtin_scene("cornell").unwrap(), &settings)
        .unwrap()
        .params
}

fn voxels_of(tri: &VoxelTriangle, p: &FrameParams) -> BTreeSet<[i32; 3]> {
    let mut out = BTreeSet::new();
    voxelize_triangle(tri, p, |v| {
        out.insert(v);
    });
    out
}

/// Overlap of the triangle and the closed box of `voxel` grown by `grow` units, by the 13
/// separating axes, exactly.
fn sat_overlaps(v: [[i32; 3]; 3], voxel: [i32; 3], bits: u32, grow: i32) -> bool {
    let s = (1i128 << bits) + 2 * grow as i128;
    let v = v.map(|p| p.map(|c| c as i128));
    let b = voxel.map(|c| (c as i128) * (1i128 << bits) - grow as i128);
    let sub = |a: [i128; 3], c: [i128; 3]| [a[0] - c[0], a[1] - c[1], a[2] - c[2]];
    let cross = |a: [i128; 3], c: [i128; 3]| {
        [
            a[1] * c[2] - a[2] * c[1],
            a[2] * c[0] - a[0] * c[2],
            a[0] * c[1] - a[1] * c[0],
        ]
    };
    let dot = |a: [i128; 3], c: [i128; 3]| a[0] * c[0] + a[1] * c[1] + a[2] * c[2];
    let edges = [sub(v[1], v[0]), sub(v[2], v[1]), sub(v[0], v[2])];
    let units = [[1, 0, 0], [0, 1, 0], [0, 0, 1]];
    let mut axes = units.to_vec();
    axes.push(cross(edges[0], edges[1]));
    for e in edges {
        for u in units {
            axes.push(cross(e, u));
        }
    }
    axes.iter().filter(|a| **a != [0, 0, 0]).all(|&a| {
        let t = v.map(|p| dot(a, p));
        let (lo_t, hi_t) = (*t.iter().min().unwrap(), *t.iter().max().unwrap());
        let base = dot(a, b);
        let lo_b = base + a.iter().map(|&c| (c * s).min(0)).sum::<i128>();
        let hi_b = base + a.iter().map(|&c| (c * s).max(0)).sum::<i128>();
        hi_t >= lo_b && lo_t <= hi_b
    })
}

/// Distance from `p` to the triangle `a b c` (Ericson, Real-Time Collision Detection 5.1.5).
fn point_triangle_distance(p: [f64; 3], t: [[f64; 3]; 3]) -> f64 {
    let v = |x: [f64; 3]| glam::DVec3::from(x);
    let (p, a, b, c) = (v(p), v(t[0]), v(t[1]), v(t[2]));
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    let closest = if d1 <= 0.0 && d2 <= 0.0 {
        a
    } else {
        let bp = p - b;
        let (d3, d4) = (ab.dot(bp), ac.dot(bp));
        let cp = p - c;
        let (d5, d6) = (ab.dot(cp), ac.dot(cp));
        let (vc, vb, va) = (d1 * d4 - d3 * d2, d5 * d2 - d1 * d6, d3 * d6 - d5 * d4);
        if d3 >= 0.0 && d4 <= d3 {
            b
        } else if d6 >= 0.0 && d5 <= d6 {
            c
        } else if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
            a + ab * (d1 / (d1 - d3))
        } else if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
            a + ac * (d2 / (d2 - d6))
        } else if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
            b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)))
        } else {
            let denom = 1.0 / (va + vb + vc);
            a + ab * (vb * denom) + ac * (vc * denom)
        }
    };
    (p - closest).length()
}

/// Snapped triangles of every kind the issue names, for a grid of `n` voxels with `bits`
/// fraction bits: anywhere in the coordinate range (so partly outside), tiny, slivers,
/// axis-aligned, edge-on, and with vertices exactly on voxel faces, edges and corners.
fn snapped_triangle(n: i32, bits: u32) -> impl Strategy<Value = [[i32; 3]; 3]> {
    let s = 1i32 << bits;
    let lo = -(n / 2) * s;
    let hi = 3 * (n / 2) * s;
    let anywhere = move || prop::array::uniform3(lo..=hi);
    let on_grid =
        move || prop::array::uniform3((-(n / 2))..=(3 * n / 2)).prop_map(move |c| c.map(|v| v * s));
    (
        anywhere(),
        anywhere(),
        anywhere(),
        on_grid(),
        on_grid(),
        on_grid(),
        0u8..8,
        1i32..64,
    )
        .prop_map(move |(a, b, c, ga, gb, gc, kind, small)| {
            let near = |p: [i32; 3], q: [i32; 3]| {
                [0, 1, 2].map(|i| p[i] + (q[i] - p[i]).signum() * small.min((q[i] - p[i]).abs()))
            };
            let clamp = |p: [i32; 3]| p.map(|x| x.clamp(lo, hi));
            match kind {
                0 => [a, b, c],
                1 => [a, clamp(near(a, b)), clamp(near(a, c))],
                2 => [
                    a,
                    b,
                    clamp(
                        [0, 1, 2]
                            .map(|i| (a[i] + b[i]) / 2 + (c[i] - a[i]).signum() * small.min(3)),
                    ),
                ],
                3 => [a, [b[0], b[1], a[2]], [c[0], c[1], a[2]]],
                4 => [a, [a[0], b[1], b[2]], [a[0], c[1], a[2]]],
                5 => [ga, gb, gc],
                6 => [ga, [gb[0], gb[1], ga[2]], [gc[0], gc[1], ga[2]]],
                _ => [ga, [ga[0], ga[1] + s, ga[2]], [ga[0], ga[1], ga[2] + s]],
            }
        })
}

/// The surface rule, independently and exactly: the dominant axis `w` is the largest `|n_i|`
/// (ties to the lower axis); a column whose centre lies in the closed projected triangle gets
/// voxel `floor(w* / S)`, `w*` the plane's depth at the centre, when that is inside the grid.
fn surface_oracle(tri: [[i32; 3]; 3], n: i32, bits: u32) -> BTreeSet<[i32; 3]> {
    let v = tri.map(|p| p.map(|c| c as i128));
    let e1 = [0, 1, 2].map(|i| v[1][i] - v[0][i]);
    let e2 = [0, 1, 2].map(|i| v[2][i] - v[0][i]);
    let nn = [
        e1[1] * e2[2] - e1[2] * e2[1],
        e1[2] * e2[0] - e1[0] * e2[2],
        e1[0] * e2[1] - e1[1] * e2[0],
    ];
    let a = nn.map(i128::abs);
    let w = if a[0] >= a[1] && a[0] >= a[2] {
        0
    } else if a[1] >= a[2] {
        1
    } else {
        2
    };
    let (u, t) = conetrace::shared::bounds::projection_axes(w as u32);
    let mut out = BTreeSet::new();
    if nn[w] == 0 {
        return out;
    }
    let s = 1i128 << bits;
    let cross2 = |p: [i128; 2], q: [i128; 2], r: [i128; 2]| {
        (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])
    };
    let proj = v.map(|p| [p[u], p[t]]);
    let orient = cross2(proj[0], proj[1], proj[2]).signum();
    let range = |i: usize| {
        let lo = v.iter().map(|p| p[i]).min().unwrap().div_euclid(s) - 1;
        let hi = v.iter().map(|p| p[i]).max().unwrap().div_euclid(s) + 1;
        (lo.max(0), hi.min(n as i128 - 1))
    };
    let ((u0, u1), (t0, t1)) = (range(u), range(t));
    for iu in u0..=u1 {
        for it in t0..=t1 {
            let c = [iu * s + s / 2, it * s + s / 2];
            let covered = (0..3).all(|j| cross2(proj[j], proj[(j + 1) % 3], c) * orient >= 0);
            if !covered {
                continue;
            }
            // n·(p - v0) = 0 at p = (c, w*): w* = v0_w - (n_u (c_u - v0_u) + n_t (c_t - v0_t)) / n_w.
            let num = nn[w] * v[0][w] - nn[u] * (c[0] - v[0][u]) - nn[t] * (c[1] - v[0][t]);
            let k = num.div_euclid(nn[w] * s);
            let k = if nn[w] < 0 {
                (-num).div_euclid(-nn[w] * s)
            } else {
                k
            };
            if (0..n as i128).contains(&k) {
                let mut voxel = [0i32; 3];
                voxel[u] = iu as i32;
                voxel[t] = it as i32;
                voxel[w] = k as i32;
                out.insert(voxel);
            }
        }
    }
    out
}

/// Nor is the bound so loose that the fragment list wastes most of its room, on the built-in
/// scenes in both modes.
#[test]
fn the_fragment_bound_is_near_the_fragment_count() {
    for (scene, _) in conetrace::shared::BUILTIN_SCENES {
        for mode in [VoxelizeMode::Surface, VoxelizeMode::Conservative] {
            let settings = Settings {
                resolution: 64,
                voxelize: mode,
                ..Settings::default()
            };
            let prep = prepare(&builtin_scene(scene).unwrap(), &settings).unwrap();
            let p = &prep.params;
            let (mut marked, mut bound) = (0u64, 0u64);
            for t in &prep.voxel_triangles {
                voxelize_triangle(t, p, |_| marked += 1);
                bound += fragment_bound(t, p);
            }
            let ratio = bound as f64 / marked as f64;
            eprintln!("{scene} {mode:?}: {marked} fragments, bound {bound} ({ratio:.2}×)");
            assert!((1.0..4.0).contains(&ratio), "{scene} {mode:?}: {ratio}");
        }
    }
}

fn resolution() -> impl Strategy<Value = u32> {
    prop::sample::select(vec![16u32, 32, 64, 512])
}

/// A snapped triangle for an `n`³ grid whose bounding box spans at most 34 voxels per axis,
/// so that the exact oracle's work is bounded without rejecting cases: a 16³-sized window of
/// triangles of every kind, placed anywhere in the coordinate range.
fn bounded_triangle(n: u32) -> impl Strategy<Value = [[i32; 3]; 3]> {
    let bits = 13 - n.trailing_zeros();
    let window = n.min(16) as i32;
    let s = 1i32 << bits;
    let n = n as i32;
    // Window coordinates lie in [-w/2, 3w/2] voxels; the offset keeps them in [-n/2, 3n/2].
    let room = (window / 2 - n / 2)..=(3 * n / 2 - 3 * window / 2);
    (snapped_triangle(window, bits), prop::array::uniform3(room))
        .prop_map(move |(t, o)| t.map(|v| [0, 1, 2].map(|i| v[i] + o[i] * s)))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), failure_persistence: regressions(), ..ProptestConfig::default() })]

    #[test]
    fn conservative_marks_exactly_the_overlapping_voxels(
        (resolution, tri) in resolution().prop_flat_map(|n| (Just(n), bounded_triangle(n)))
    ) {
        let p = params(resolution, VoxelizeMode::Conservative);
        let marked = voxels_of(&voxel_triangle(tri, [0, 0, 4096], 0), &p);
        let n = resolution as i32;
        // Every voxel the oracle finds inside the triangle's bounding box (plus one), and no other.
        let bound = |i: usize| {
            let lo = tri.iter().map(|v| v[i] >> p.coord_bits).min().unwrap() - 1;
            let hi = tri.iter().map(|v| v[i] >> p.coord_bits).max().unwrap() + 1;
            (lo.max(0), hi.min(n - 1))
        };
        let (bx, by, bz) = (bound(0), bound(1), bound(2));
        let mut expected = BTreeSet::new();
        for x in bx.0..=bx.1 {
            for y in by.0..=by.1 {
                for z in bz.0..=bz.1 {
                    if bx.0 <= bx.1 && sat_overlaps(tri, [x, y, z], p.coord_bits, SNAP_DILATION) {
                        expected.insert([x, y, z]);
                    }
                }
            }
        }
        prop_assert_eq!(marked, expected);
    }

    #[test]
    fn surface_is_within_conservative_and_near_the_triangle(
        (resolution, tri) in resolution().prop_flat_map(|n| (Just(n), bounded_triangle(n)))
    ) {
        let ps = params(resolution, VoxelizeMode::Surface);
        let pc = params(resolution, VoxelizeMode::Conservative);
        let t = voxel_triangle(tri, [0, 0, 4096], 0);
        let surface = voxels_of(&t, &ps);
        let conservative = voxels_of(&t, &pc);
        prop_assert!(surface.is_subset(&conservative));
        prop_assert_eq!(&surface, &surface_oracle(tri, resolution as i32, ps.coord_bits));
        let scale = (1u32 << ps.coord_bits) as f64;
        let tf = tri.map(|v| v.map(|c| c as f64 / scale));
        let mut columns = BTreeSet::new();
        for v in &surface {
            let centre = v.map(|c| c as f64 + 0.5);
            let d = point_triangle_distance(centre, tf);
            prop_assert!(d <= 3f64.sqrt() / 2.0 + 1e-9, "voxel {:?} is {} voxels from the triangle", v, d);
            let (u, w) = conetrace::shared::bounds::projection_axes(t.axis);
            prop_assert!(columns.insert([v[u], v[w]]), "two voxels in one column at {:?}", v);
        }
    }

    #[test]
    fn whole_voxel_translation_moves_the_set(
        // Coordinates in voxels 5..26 of a 32³ grid (8 fraction bits), so that a shift of up
        // to 3 voxels keeps every touched voxel, closed boxes included, inside the grid.
        tri in snapped_triangle(11, 8).prop_map(|t| t.map(|v| v.map(|c| c + (10 << 8)))),
        shift in prop::array::uniform3(-3i32..=3),
        conservative in any::<bool>(),
    ) {
        let mode = if conservative { VoxelizeMode::Conservative } else { VoxelizeMode::Surface };
        let p = params(32, mode);
        let s = 1 << p.coord_bits;
        let moved = tri.map(|v| [0, 1, 2].map(|i| v[i] + shift[i] * s));
        let a = voxels_of(&voxel_triangle(tri, [0, 0, 4096], 0), &p);
        let b = voxels_of(&voxel_triangle(moved, [0, 0, 4096], 0), &p);
        let a_moved: BTreeSet<[i32; 3]> = a.iter().map(|v| [0, 1, 2].map(|i| v[i] + shift[i])).collect();
        prop_assert_eq!(a_moved, b);
    }

    #[test]
    fn vertex_order_changes_nothing(tri in snapped_triangle(32, 8), conservative in any::<bool>()) {
        let mode = if conservative { VoxelizeMode::Conservative } else { VoxelizeMode::Surface };
        let p = params(32, mode);
        let base = voxels_of(&voxel_triangle(tri, [0, 0, 4096], 0), &p);
        let rotated = [tri[1], tri[2], tri[0]];
        let flipped = [tri[0], tri[2], tri[1]];
        prop_assert_eq!(&base, &voxels_of(&voxel_triangle(rotated, [0, 0, 4096], 0), &p));
        prop_assert_eq!(&base, &voxels_of(&voxel_triangle(flipped, [0, 0, 4096], 0), &p));
    }

    /// The GPU's fragment list is sized by `fragment_bound`: it never counts fewer fragments
    /// than voxelization marks.
    #[test]
    fn the_fragment_bound_holds(
        (resolution, tri) in resolution().prop_flat_map(|n| (Just(n), bounded_triangle(n))),
        conservative in any::<bool>(),
    ) {
        let mode = if conservative { VoxelizeMode::Conservative } else { VoxelizeMode::Surface };
        let p = params(resolution, mode);
        let t = voxel_triangle(tri, [0, 0, 4096], 0);
        let mut marked = 0u64;
        voxelize_triangle(&t, &p, |_| marked += 1);
        let bound = fragment_bound(&t, &p);
        prop_assert!(marked <= bound, "{} fragments, bound {}", marked, bound);
    }

    #[test]
    fn fragment_counts_ignore_triangle_order(
        tris in prop::collection::vec(snapped_triangle(16, 9), 2..12),
        conservative in any::<bool>(),
    ) {
        let mode = if conservative { VoxelizeMode::Conservative } else { VoxelizeMode::Surface };
        let settings = Settings { resolution: 16, voxelize: mode, ..Settings::default() };
        let mut prep = prepare(&builtin_scene("cornell").unwrap(), &settings).unwrap();
        prep.voxel_triangles = tris.iter().map(|&t| voxel_triangle(t, [0, 0, 4096], 0)).collect();
        let forward = coverage_pass(&prep).count;
        prep.voxel_triangles.reverse();
        prop_assert_eq!(forward, coverage_pass(&prep).count);
    }

    #[test]
    fn mips_average_by_eight(level0 in prop::collection::vec(any::<u64>(), 8 * 8 * 8), empty in 0usize..8) {
        // A random 8³ level 0, with one empty and one fully opaque 2×2×2 block.
        let mut level0 = level0;
        let block = |i: usize| {
            let (bx, by, bz) = (2 * (i % 4), 2 * ((i / 4) % 4), 2 * (i / 16));
            (0..8).map(move |k| (bx + (k & 1)) + 8 * ((by + ((k >> 1) & 1)) + 8 * (bz + (k >> 2))))
        };
        for v in block(empty) {
            level0[v] = 0;
        }
        for v in block(empty + 9) {
            level0[v] = (level0[v] & 0x0000_ffff_ffff_ffff) | (4096 << 48);
        }
        let levels = build_mips(level0, 8, false);
        prop_assert_eq!(levels.len(), 4);
        for l in 1..levels.len() {
            let side = 8 >> l;
            let child_side = side * 2;
            for z in 0..side {
                for y in 0..side {
                    for x in 0..side {
                        let parent = levels[l][x + side * (y + side * z)];
                        for c in 0..4 {
                            let sum: u32 = (0..8)
                                .map(|k| levels[l - 1][(2 * x + (k & 1)) + child_side * ((2 * y + ((k >> 1) & 1)) + child_side * (2 * z + (k >> 2)))])
                                .map(|v| channel16(v, c as u32))
                                .sum();
                            let p = channel16(parent, c as u32);
                            prop_assert!(8 * p <= sum + 4 && sum + 4 < 8 * p + 8, "level {} channel {}: {} from {}", l, c, p, sum);
                            if sum == 0 {
                                prop_assert_eq!(p, 0);
                            }
                            if c == 3 && sum == 8 * 4096 {
                                prop_assert_eq!(p, 4096);
                            }
                        }
                    }
                }
            }
        }
    }
}

/// A torus around the Y axis: `major` radius of the ring, `minor` of the tube.
fn torus(major: f32, minor: f32, rings: u32, sides: u32) -> Mesh {
    let mut positions = Vec::new();
    let mut normals = Vec::new();
    for i in 0..rings {
        let a = std::f32::consts::TAU * i as f32 / rings as f32;
        for j in 0..sides {
            let b = std::f32::consts::TAU * j as f32 / sides as f32;
            let ring = Vec3::new(a.cos(), 0.0, a.sin());
            let n = ring * b.cos() + Vec3::Y * b.sin();
            positions.push(ring * major + n * minor);
            normals.push(n);
        }
    }
    let mut indices = Vec::new();
    for i in 0..rings {
        for j in 0..sides {
            let at = |di: u32, dj: u32| ((i + di) % rings) * sides + (j + dj) % sides;
            indices.extend_from_slice(&[
                at(0, 0),
                at(0, 1),
                at(1, 1),
                at(0, 0),
                at(1, 1),
                at(1, 0),
            ]);
        }
    }
    Mesh {
        name: "torus".into(),
        positions,
        normals,
        indices,
        material: 0,
    }
}

/// Marked voxels of one mesh in a `[-1.1, 1.1]³` volume of `resolution³`.
fn marked_voxels(mesh: Mesh, resolution: u32, voxelize: VoxelizeMode) -> Vec<u32> {
    let scene = Scene {
        name: "closed".into(),
        meshes: vec![mesh],
        materials: vec![Material::default()],
        lights: vec![],
        camera: Camera {
            eye: [0.0, 0.0, 4.0],
            target: [0.0; 3],
            up: [0.0, 1.0, 0.0],
            fov_deg: 40.0,
            width: 8,
            height: 8,
        },
        volume: Some(Volume {
            center: Vec3::ZERO,
            size: 2.2,
            resolution,
        }),
        moving_meshes: vec![],
    };
    let prep = prepare(
        &scene,
        &Settings {
            resolution,
            voxelize,
            ..Settings::default()
        },
    )
    .unwrap();
    coverage_pass(&prep).count
}

/// Voxels reachable from the border through 6-connected empty voxels.
fn outside(marked: &[u32], n: usize) -> Vec<bool> {
    let mut seen = vec![false; n * n * n];
    let mut queue = VecDeque::new();
    for i in 0..n * n * n {
        let (x, y, z) = (i % n, (i / n) % n, i / (n * n));
        if marked[i] == 0 && [x, y, z].iter().any(|&c| c == 0 || c == n - 1) {
            seen[i] = true;
            queue.push_back(i);
        }
    }
    while let Some(i) = queue.pop_front() {
        let (x, y, z) = ((i % n) as i64, ((i / n) % n) as i64, (i / (n * n)) as i64);
        for (dx, dy, dz) in [
            (1, 0, 0),
            (-1, 0, 0),
            (0, 1, 0),
            (0, -1, 0),
            (0, 0, 1),
            (0, 0, -1),
        ] {
            let (a, b, c) = (x + dx, y + dy, z + dz);
            if [a, b, c].iter().all(|&v| v >= 0 && v < n as i64) {
                let j = a as usize + n * (b as usize + n * c as usize);
                if !seen[j] && marked[j] == 0 {
                    seen[j] = true;
                    queue.push_back(j);
                }
            }
        }
    }
    seen
}

#[derive(Clone, Copy, Debug)]
enum Shape {
    /// A scaled, rotated UV sphere: a convex polyhedron.
    Ellipsoid,
    Cuboid,
    Torus,
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases() / 8 + 8, failure_persistence: regressions(), ..ProptestConfig::default() })]

    #[test]
    fn conservative_shells_separate_inside_from_outside(
        shape in prop::sample::select(vec![Shape::Ellipsoid, Shape::Cuboid, Shape::Torus]),
        scale in prop::array::uniform3(0.35f32..0.6),
        angles in prop::array::uniform3(0.0f32..6.3),
        offset in prop::array::uniform3(-1.0f32..1.0),
        coarse in any::<bool>(),
    ) {
        // The torus's tube is thin: only 64³ is sure to have voxels safely inside it.
        let resolution = if coarse && !matches!(shape, Shape::Torus) { 32u32 } else { 64 };
        // The offset is a fraction of the room left around the shape's bounding sphere, so
        // that every shape lies inside the volume (else the flood fill enters through the cut).
        let radius = scale.iter().cloned().fold(0.0, f32::max)
            * match shape { Shape::Cuboid => 3f32.sqrt(), _ => 1.0 };
        let offset = offset.map(|f| f * (1.04 - radius).max(0.0));
        let rotation = Quat::from_euler(glam::EulerRot::XYZ, angles[0], angles[1], angles[2]);
        let transform = Mat4::from_scale_rotation_translation(Vec3::from(scale), rotation, Vec3::from(offset));
        let base = match shape {
            Shape::Ellipsoid => sphere("ellipsoid", Vec3::ZERO, 1.0, 10, 0),
            Shape::Cuboid => cuboid("cuboid", Vec3::splat(2.0), Mat4::IDENTITY, 0),
            Shape::Torus => torus(0.7, 0.3, 24, 12),
        };
        let inverse = transform.inverse();
        let mut mesh = base.clone();
        mesh.positions = base.positions.iter().map(|&p| transform.transform_point3(p)).collect();
        prop_assert!(mesh.positions.iter().all(|p| p.abs().max_element() < 1.05));
        let n = resolution as usize;
        let voxel = 2.2 / n as f32;
        // Inside, with a margin of a voxel so that tessellation and voxel size cannot matter.
        let inside = |c: Vec3| {
            let q = inverse.transform_point3(c);
            let margin = voxel / scale.iter().cloned().fold(f32::MAX, f32::min) * 1.8;
            match shape {
                Shape::Ellipsoid => q.length() < 0.95 - margin,
                Shape::Cuboid => q.abs().max_element() < 1.0 - margin,
                Shape::Torus => {
                    let ring = Vec3::new(q.x, 0.0, q.z).length() - 0.7;
                    (ring * ring + q.y * q.y).sqrt() < 0.29 - margin
                }
            }
        };
        let marked = marked_voxels(mesh, resolution, VoxelizeMode::Conservative);
        let reached = outside(&marked, n);
        let mut interior = 0;
        for (i, &from_border) in reached.iter().enumerate() {
            let g = Vec3::new((i % n) as f32, ((i / n) % n) as f32, (i / (n * n)) as f32) + Vec3::splat(0.5);
            let c = g * voxel - Vec3::splat(1.1);
            if inside(c) {
                interior += 1;
                prop_assert!(!from_border, "{:?}: interior voxel {} reached from the border", shape, i);
            }
        }
        prop_assert!(interior > 0, "{:?} at {}³ has no voxel safely inside", shape, resolution);
    }
}

/// Overlap of a triangle and the axis-aligned cube `[lo, lo + size]³` in `f64` by the 13
/// separating axes (Akenine-Möller's formulation: box centre at the origin).
fn sat_overlaps_f64(t: [glam::DVec3; 3], lo: glam::DVec3, size: f64) -> bool {
    use glam::DVec3;
    let h = size / 2.0;
    let c = lo + DVec3::splat(h);
    let v = t.map(|p| p - c);
    let edges = [v[1] - v[0], v[2] - v[1], v[0] - v[2]];
    let mut axes = vec![DVec3::X, DVec3::Y, DVec3::Z, edges[0].cross(edges[1])];
    for e in edges {
        for u in [DVec3::X, DVec3::Y, DVec3::Z] {
            axes.push(e.cross(u));
        }
    }
    axes.iter().all(|a| {
        let p = v.map(|q| a.dot(q));
        let r = h * (a.x.abs() + a.y.abs() + a.z.abs());
        p.iter().cloned().fold(f64::MAX, f64::min) <= r
            && p.iter().cloned().fold(f64::MIN, f64::max) >= -r
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), failure_persistence: regressions(), ..ProptestConfig::default() })]

    /// `conservative` holds for the triangles the user gave, not only for their snapped
    /// coordinates: every voxel that an input triangle touches is marked (checked with the box
    /// shrunk by 1e-6 voxel, so that `f64` rounding cannot decide), and every marked voxel is
    /// within 1.5 snapping units of it (the box grown by that, plus 1e-6 voxel). Triangles go
    /// through the whole host path (`f32` world coordinates, a volume anywhere, `prepare`).
    #[test]
    fn conservative_covers_the_input_triangles(
        resolution in prop::sample::select(vec![16u32, 32, 64, 128, 256, 512]),
        anchor in prop::array::uniform3(-0.2f64..1.2),
        offsets in prop::array::uniform3(prop::array::uniform3(-6.0f64..6.0)),
        on_faces in prop::array::uniform3(any::<bool>()),
        tiny in -1e-4f64..1e-4,
        center in prop::array::uniform3(-100.0f32..100.0),
        size in 0.01f32..1000.0,
        samples in prop::collection::vec((0.0f64..1.0, 0.0f64..1.0), 32),
    ) {
        use glam::DVec3;
        let n = resolution as f64;
        let volume = Volume { center: Vec3::from(center), size, resolution };
        // Grid-space vertices near `anchor`; some pushed to within `tiny` of a voxel face.
        let grid: Vec<DVec3> = (0..3).map(|i| {
            let g = DVec3::from(anchor) * n + DVec3::from(offsets[i]);
            if on_faces[i] { g.round() + DVec3::splat(tiny) } else { g }
        }).collect();
        let scale = size as f64 / n;
        let world: Vec<Vec3> = grid.iter().map(|g| (volume.min_corner().as_dvec3() + *g * scale).as_vec3()).collect();
        let input = [0, 1, 2].map(|i| volume.to_grid(world[i]));
        let scene = Scene {
            name: "one triangle".into(),
            meshes: vec![Mesh {
                name: "t".into(),
                positions: world.clone(),
                normals: vec![Vec3::Z; 3],
                indices: vec![0, 1, 2],
                material: 0,
            }],
            materials: vec![Material::default()],
            lights: vec![],
            camera: Camera {
                eye: (volume.center + Vec3::new(0.0, 0.0, 2.0 * size)).to_array(),
                target: center,
                up: [0.0, 1.0, 0.0],
                fov_deg: 40.0,
                width: 8,
                height: 8,
            },
            volume: Some(volume.clone()),
            moving_meshes: vec![],
        };
        let settings = Settings { resolution, voxelize: VoxelizeMode::Conservative, ..Settings::default() };
        // A sliver that prepare skips as degenerate has no voxels to check.
        let Ok(prep) = prepare(&scene, &settings) else { return Ok(()) };
        let mut marked = BTreeSet::new();
        for t in &prep.voxel_triangles {
            voxelize_triangle(t, &prep.params, |v| { marked.insert(v); });
        }
        let unit = 1.0 / (1u32 << prep.params.coord_bits) as f64;
        let eps = 1e-6;
        let lo = input.iter().fold(DVec3::MAX, |a, b| a.min(*b)).floor() - DVec3::splat(2.0);
        let hi = input.iter().fold(DVec3::MIN, |a, b| a.max(*b)).floor() + DVec3::splat(2.0);
        let clamp = |v: f64| v.clamp(0.0, n - 1.0) as i32;
        for v in &marked {
            prop_assert!((0..3).all(|i| (clamp(lo[i])..=clamp(hi[i])).contains(&v[i])), "voxel {:?} far from the triangle", v);
            let near = sat_overlaps_f64(input, DVec3::from(v.map(|c| c as f64)) - DVec3::splat(1.5 * unit + eps), 1.0 + 3.0 * unit + 2.0 * eps);
            prop_assert!(near, "voxel {:?} is marked but more than 1.5 units from the input triangle", v);
        }
        for x in clamp(lo.x)..=clamp(hi.x) {
            for y in clamp(lo.y)..=clamp(hi.y) {
                for z in clamp(lo.z)..=clamp(hi.z) {
                    let c = DVec3::new(x as f64, y as f64, z as f64);
                    if sat_overlaps_f64(input, c + DVec3::splat(eps), 1.0 - 2.0 * eps) {
                        prop_assert!(marked.contains(&[x, y, z]), "the input triangle touches voxel {:?}, which is not marked", [x, y, z]);
                    }
                }
            }
        }
        // Points on the input triangle lie in marked voxels (when inside the grid).
        for (a, b) in samples {
            let (a, b) = if a + b > 1.0 { (1.0 - a, 1.0 - b) } else { (a, b) };
            let p = input[0] + (input[1] - input[0]) * a + (input[2] - input[0]) * b;
            let v = p.floor();
            if v.min_element() >= 0.0 && v.max_element() < n {
                prop_assert!(marked.contains(&[v.x as i32, v.y as i32, v.z as i32]), "point {:?} of the input triangle is in no marked voxel", p);
            }
        }
    }
}
