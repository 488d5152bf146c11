//! Animation: frames that do not move are identical, a moving object changes the voxels only
//! where it was or is, voxelizing only the moving triangles gives the full grid, runs repeat
//! byte for byte, and `animate` writes what it says (numbered PNGs, an APNG, frames.csv).

mod common;

use std::path::{Path, PathBuf};

use conetrace::animate::Frames;
use conetrace::overrides::Overrides;
use conetrace::reference::voxelize::{coverage_pass, coverage_pass_from, StaticCoverage};
use conetrace::reference::{render, render_moving};
use conetrace::shared::bounds::voxel_bounds;
use conetrace::shared::frame::voxel_index;

fn example() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/animation.toml")
}

/// The example at a small size.
fn small_example(frames: u32) -> Frames {
    let overrides = Overrides {
        width: Some(64),
        height: Some(36),
        voxels: Some(32),
        ..Overrides::default()
    };
    Frames::new(example().to_str().unwrap(), &overrides, Some(frames), None).unwrap()
}

#[test]
fn voxelizing_only_what_moves_gives_the_full_grid_and_image() {
    let frames = small_example(4);
    let still = StaticCoverage::new(&frames.prepare(0.0).unwrap());
    for &t in &frames.times {
        let prep = frames.prepare(t).unwrap();
        assert!(prep.static_voxel_triangles < prep.voxel_triangles.len());
        let full = coverage_pass(&prep);
        let split = coverage_pass_from(&prep, &still);
        assert_eq!(full.count, split.count, "t = {t}");
        assert_eq!(full.opacity, split.opacity, "t = {t}");
        assert_eq!(
            render(&prep).image,
            render_moving(&prep, &still).image,
            "t = {t}"
        );
    }
}

#[test]
fn a_moving_object_changes_opacity_only_where_it_was_or_is() {
    // 0, 0.5, 1 and 1.5 s: the ball goes and comes back, so every pair of neighbours differs.
    let frames = small_example(4);
    let preps: Vec<_> = frames
        .times
        .iter()
        .map(|&t| frames.prepare(t).unwrap())
        .collect();
    // The voxel box of the moving triangles of a frame.
    let moving_box = |prep: &conetrace::shared::Prepared| {
        let mut lo = [i32::MAX; 3];
        let mut hi = [i32::MIN; 3];
        for tri in &prep.voxel_triangles[prep.static_voxel_triangles..] {
            let (l, h) = voxel_bounds(tri, &prep.params);
            for a in 0..3 {
                lo[a] = lo[a].min(l[a]);
                hi[a] = hi[a].max(h[a]);
            }
        }
        (lo, hi)
    };
    for pair in preps.windows(2) {
        let (a, b) = (&pair[0], &pair[1]);
        let (before, after) = (coverage_pass(a).opacity, coverage_pass(b).opacity);
        assert!(before != after, "the ball moves");
        let boxes = [moving_box(a), moving_box(b)];
        let n = a.params.resolution;
        let mut outside = 0;
        for z in 0..n {
            for y in 0..n {
                for x in 0..n {
                    let v = [x as i32, y as i32, z as i32];
                    let inside = boxes
                        .iter()
                        .any(|(lo, hi)| (0..3).all(|k| lo[k] <= v[k] && v[k] <= hi[k]));
                    if !inside {
                        let i = voxel_index(n, x, y, z);
                        assert_eq!(before[i], after[i], "voxel {v:?} changed outside the ball");
                        outside += 1;
                    }
                }
            }
        }
        assert!(
            outside > (n * n * n / 2) as usize,
            "{outside} voxels outside"
        );
    }
}

/// The small frame every command line of these tests renders.
const SMALL: [&str; 7] = [
    "--width", "48", "--height", "27", "--voxels", "16", "--quiet",
];

/// Runs the binary; panics on failure, returns stdout.
fn conetrace(args: &[&str]) -> String {
    common::conetrace_ok(&std::env::temp_dir(), args)
}

fn small_args<'a>(scene: &'a str, dir: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec!["animate", "--scene", scene, "--out-dir", dir];
    args.extend(SMALL);
    args.extend(extra);
    args
}

/// Frames of an `animate` run's folder, in order.
fn frames_in(dir: &Path) -> Vec<Vec<u8>> {
    let mut names: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.file_name()
                .unwrap()
                .to_str()
                .unwrap()
                .starts_with("frame_")
        })
        .collect();
    names.sort();
    names.iter().map(|p| std::fs::read(p).unwrap()).collect()
}

#[test]
fn animate_writes_frames_an_apng_and_the_stability_table() {
    let dir = common::scratch_dir("animate");
    let (one, two) = (dir.join("one"), dir.join("two"));
    let scene = example();
    let scene = scene.to_str().unwrap();
    let stdout = conetrace(&small_args(
        scene,
        one.to_str().unwrap(),
        &["--frames", "4"],
    ));
    assert!(stdout.contains("4 frames: mean"), "{stdout}");
    assert!(stdout.contains("frame to frame"), "{stdout}");
    // A second run, with one thread: the same frames byte for byte.
    conetrace(&small_args(
        scene,
        two.to_str().unwrap(),
        &["--frames", "4", "--threads", "1"],
    ));
    let frames = frames_in(&one);
    assert_eq!(frames.len(), 4);
    assert_eq!(frames, frames_in(&two));
    assert_ne!(frames[0], frames[1], "the animation moves");

    // The APNG: 4 frames that loop, the first of them frame_0000.png's pixels.
    let file = std::fs::File::open(one.join("animation.png")).unwrap();
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .unwrap();
    let control = reader.info().animation_control.unwrap();
    assert_eq!((control.num_frames, control.num_plays), (4, 0));
    let mut apng_frame = vec![0; reader.output_buffer_size().unwrap()];
    reader.next_frame(&mut apng_frame).unwrap();
    let first = image::load_from_memory(&frames[0]).unwrap().to_rgba8();
    assert_eq!(apng_frame, first.into_raw());

    // frames.csv: a header and a row per frame, the changes of every pair after the first.
    let csv = std::fs::read_to_string(one.join("frames.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows.len(), 5, "{csv}");
    assert!(rows[0].ends_with("mean_change,max_change"));
    assert!(rows[1].ends_with(",,"));
    let max_change: u32 = rows[2].rsplit(',').next().unwrap().parse().unwrap();
    assert!(max_change > 0, "{csv}");

    // `render --time` is the frame at that time: frame 2 of 4 over 2 s is at 1 s.
    let still = dir.join("still.png");
    let render = [
        "render",
        "--scene",
        scene,
        "--time",
        "1",
        "--out",
        still.to_str().unwrap(),
    ];
    conetrace(&[&render[..], &SMALL].concat());
    assert_eq!(std::fs::read(&still).unwrap(), frames[2]);
}

#[test]
fn an_animation_in_which_nothing_moves_gives_identical_frames() {
    let dir = common::scratch_dir("animate-still");
    let text = std::fs::read_to_string(example()).unwrap();
    // Every key of the ball and the light at the same place: nothing moves.
    let keys_at = text.find("[animation]").unwrap();
    let still = format!(
        "{}[animation]\nduration = 1.0\n\n[[animation.tracks]]\ntarget = \"ball\"\n\
         keys = [{{ t = 0.0, translate = [-0.6, -0.72, 0.35] }}, {{ t = 1.0, translate = [-0.6, -0.72, 0.35] }}]\n\n\
         [[animation.tracks]]\ntarget = \"lights[0]\"\n\
         keys = [{{ t = 0.0, intensity = 1.6 }}, {{ t = 1.0, intensity = 1.6 }}]\n",
        &text[..keys_at]
    );
    let scene = dir.join("still.toml");
    std::fs::write(&scene, still).unwrap();
    let out = dir.join("frames");
    let stdout = conetrace(&small_args(
        scene.to_str().unwrap(),
        out.to_str().unwrap(),
        &["--frames", "3"],
    ));
    let frames = frames_in(&out);
    assert_eq!(frames.len(), 3);
    assert!(frames.iter().all(|f| *f == frames[0]));
    assert!(
        stdout.contains("mean |change| 0.000 of 255, largest 0"),
        "{stdout}"
    );
}
