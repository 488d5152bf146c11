//! End to end: every built-in scene renders, and the default scene shows what voxel cone
//! tracing is for: colour bleeding, soft shadows, an emissive sphere.

mod common;

use common::small;
use conetrace::reference::{render, visibility::NO_TRIANGLE, Frame};
use conetrace::shared::fixed::{channel16, channel8};
use conetrace::shared::{DirectShadows, FaceBlend, Settings, Toggle, BUILTIN_SCENES};

/// Cornell materials, by index in `builtin.rs`.
const WHITE_WALLS: u32 = 0;
const GLOW: u32 = 4;

fn rgb(frame: &Frame, px: usize) -> [f64; 3] {
    [0, 1, 2].map(|c| channel8(frame.image[px], c) as f64)
}

/// Mean `r - g` over white-wall pixels in columns `x0..x1`.
fn red_minus_green(frame: &Frame, x0: u32, x1: u32) -> f64 {
    let mut sum = 0.0;
    let mut n = 0.0;
    for px in 0..frame.image.len() {
        let x = px as u32 % frame.width;
        if frame.gbuffer.material[px] == WHITE_WALLS
            && frame.gbuffer.triangle[px] != NO_TRIANGLE
            && (x0..x1).contains(&x)
        {
            let c = rgb(frame, px);
            sum += c[0] - c[1];
            n += 1.0;
        }
    }
    assert!(n > 100.0, "too few white pixels in columns {x0}..{x1}");
    sum / n
}

/// `settings` with one lighting term switched off.
fn without(settings: &Settings, toggle: Toggle) -> Settings {
    let mut s = settings.clone();
    *toggle.field(&mut s) = false;
    s
}

#[test]
fn every_builtin_scene_renders_something() {
    for (name, _) in BUILTIN_SCENES {
        let frame = render(&small(
            name,
            80,
            45,
            &Settings {
                resolution: 32,
                ..Settings::default()
            },
        ));
        let lit = frame
            .image
            .iter()
            .filter(|&&p| (0..3).any(|c| channel8(p, c) > 40))
            .count();
        assert!(lit > frame.image.len() / 5, "{name}: only {lit} lit pixels");
        assert!(frame.grid.occupied(0) > 1000, "{name}: few voxels");
    }
}

#[test]
fn indirect_light_bleeds_red_and_green_onto_white() {
    let on = render(&small("cornell", 160, 90, &Settings::default()));
    let off = render(&small(
        "cornell",
        160,
        90,
        &without(&Settings::default(), Toggle::IndirectDiffuse),
    ));
    // The room spans roughly columns 37..123; take the thirds next to each coloured wall.
    let left_gain = red_minus_green(&on, 37, 66) - red_minus_green(&off, 37, 66);
    let right_gain = red_minus_green(&on, 94, 123) - red_minus_green(&off, 94, 123);
    assert!(
        left_gain > 3.0,
        "white surfaces near the red wall gain only {left_gain} of red"
    );
    assert!(
        right_gain < -3.0,
        "white surfaces near the green wall gain only {} of green",
        -right_gain
    );
}

/// `direct_shadows = "cones"`: a shadow cone's penumbra.
#[test]
fn cone_shadows_are_soft() {
    let cones = Settings {
        direct_shadows: DirectShadows::Cones,
        ..Settings::default()
    };
    let on = render(&small("cornell", 160, 90, &cones));
    let off = render(&small(
        "cornell",
        160,
        90,
        &without(&cones, Toggle::Shadows),
    ));
    let (mut shadowed, mut penumbra) = (0, 0);
    for px in 0..on.image.len() {
        if on.gbuffer.material[px] != WHITE_WALLS {
            continue;
        }
        let (a, b) = (rgb(&on, px)[1], rgb(&off, px)[1]);
        if b > 40.0 {
            let ratio = a / b;
            shadowed += (ratio < 0.8) as usize;
            penumbra += (0.3..0.8).contains(&ratio) as usize;
        }
    }
    assert!(shadowed > 200, "only {shadowed} shadowed pixels");
    assert!(
        penumbra > shadowed / 4,
        "hard shadows: {penumbra} of {shadowed} in the penumbra"
    );
}

/// The `glossy` scene's direct light alone (with its shadows) at `resolution`.
fn direct_light(resolution: u32, shadows: DirectShadows) -> Vec<u32> {
    let settings = Settings {
        direct_shadows: shadows,
        ..Settings::default()
    };
    direct_light_with(resolution, settings)
}

fn direct_light_with(resolution: u32, settings: Settings) -> Vec<u32> {
    let mut settings = Settings {
        resolution,
        ..settings
    };
    for toggle in [
        Toggle::IndirectDiffuse,
        Toggle::IndirectSpecular,
        Toggle::AmbientOcclusion,
    ] {
        *toggle.field(&mut settings) = false;
    }
    render(&small("glossy", 160, 90, &settings)).image
}

/// Share of pixels whose channels differ by more than 8 levels.
fn changed_share(a: &[u32], b: &[u32]) -> f64 {
    let changed = a
        .iter()
        .zip(b)
        .filter(|(x, y)| (0..3).any(|c| channel8(**x, c).abs_diff(channel8(**y, c)) > 8))
        .count();
    changed as f64 / a.len() as f64
}

/// `direct_shadows = "rays"`: the shadows of the spheres follow their triangles, so the direct
/// light is the same at every voxel resolution, where a shadow cone's outline steps once per
/// voxel of the sphere's and moves with the resolution; and the shadow is hard, as a point
/// light's is.
#[test]
fn ray_shadows_follow_the_triangles_at_every_resolution() {
    let rays = changed_share(
        &direct_light(32, DirectShadows::Rays),
        &direct_light(128, DirectShadows::Rays),
    );
    let cones = changed_share(
        &direct_light(32, DirectShadows::Cones),
        &direct_light(128, DirectShadows::Cones),
    );
    eprintln!("pixels changed 32³ -> 128³: rays {rays:.4}, cones {cones:.4}");
    assert!(rays < 0.002, "rays: {rays:.4} of the pixels changed");
    assert!(cones > 10.0 * rays.max(0.001), "cones: {cones:.4}");
    // Hard: a pixel sees the light whole or not at all (no penumbra but dithering's).
    let on = direct_light(64, DirectShadows::Rays);
    let mut unshadowed = Settings::default();
    *Toggle::Shadows.field(&mut unshadowed) = false;
    let off = direct_light_with(64, unshadowed);
    let (mut shadowed, mut between) = (0, 0);
    for (a, b) in on.iter().zip(&off) {
        let (a, b) = (channel8(*a, 1) as f64, channel8(*b, 1) as f64);
        if b > 40.0 {
            shadowed += (a < 0.8 * b) as usize;
            between += (a > 0.1 * b + 2.0 && a < 0.9 * b - 2.0) as usize;
        }
    }
    assert!(shadowed > 200, "only {shadowed} shadowed pixels");
    assert_eq!(between, 0, "{between} of {shadowed} pixels in a penumbra");
}

#[test]
fn the_emissive_sphere_glows() {
    let frame = render(&small("cornell", 160, 90, &Settings::default()));
    let glow: Vec<usize> = (0..frame.image.len())
        .filter(|&px| frame.gbuffer.material[px] == GLOW)
        .collect();
    assert!(glow.len() > 10);
    let bright = glow
        .iter()
        .filter(|&&px| rgb(&frame, px)[0] > 230.0)
        .count();
    assert!(
        bright * 2 > glow.len(),
        "{bright} of {} sphere pixels are bright",
        glow.len()
    );
    let voxels = frame.grid.levels[0]
        .iter()
        .filter(|&&v| channel16(v, 0) > 3200 && channel16(v, 2) < 2900)
        .count();
    assert!(voxels > 5, "the sphere's emission is not in the voxels");
}

#[test]
fn every_toggle_changes_the_image() {
    // With an ambient term, so that ambient occlusion has something to scale.
    let base = Settings {
        ambient: 0.02,
        ..Settings::default()
    };
    let full = render(&small("glass", 96, 54, &base)).image;
    for toggle in Toggle::ALL {
        let image = render(&small("glass", 96, 54, &without(&base, toggle))).image;
        let changed = image.iter().zip(&full).filter(|(a, b)| a != b).count();
        assert!(
            changed > 20,
            "switching off {} changed only {changed} pixels",
            toggle.name()
        );
    }
}

/// Mean linear brightness of the `leak` scene's lit room (left of the partition) and dark room
/// (right of it), two voxels clear of it, from the G-buffer's positions.
fn leak_rooms(settings: &Settings) -> (f64, f64) {
    let frame = render(&small("leak", 160, 90, settings));
    let middle = (settings.resolution as i32) << 11;
    let clear = 2 << 12;
    let (mut lit, mut dark) = ((0.0, 0), (0.0, 0));
    for px in 0..frame.image.len() {
        if frame.gbuffer.triangle[px] == NO_TRIANGLE {
            continue;
        }
        let x = frame.gbuffer.position[px][0];
        let c = rgb(&frame, px).map(|v| (v / 255.0).powf(2.2));
        let brightness = (c[0] + c[1] + c[2]) / 3.0;
        if x < middle - clear {
            lit = (lit.0 + brightness, lit.1 + 1);
        } else if x > middle + clear {
            dark = (dark.0 + brightness, dark.1 + 1);
        }
    }
    assert!(lit.1 > 1000 && dark.1 > 1000, "{lit:?} {dark:?}");
    (lit.0 / lit.1 as f64, dark.0 / dark.1 as f64)
}

/// At 64³ the dark room of `leak` gets at most 5% of the lit room's brightness (the truth's is
/// 0) through a wall one voxel thick, with the default anisotropic voxels, and more bounces a
/// little more. (#9's target is 2%: met at 1.6% before the diffuse level cap, whose cones no
/// longer stop on their own wall and so reach the light that coarse texels spread across the
/// partition; README, "Where the bias comes from". Measured now: 3.7%, 5.3% and 6.2% with 2
/// and 3 bounces.) All of it comes through the diffuse cones: the shadow rays let no direct
/// light through; shadow cones let 0.3% of the lit room's light through, isotropic voxels' 1.6
/// times as much
/// (0.30% against 0.48%; with 6° shadow cones 0.65% against 4.7%, most of isotropic voxels'
/// 8.0% then). Isotropic voxels' dark room, 3.7% of their lit room's, is no win: their lit
/// room is itself a fifth darker, and every surface of theirs 20–35% too dark (README,
/// "Accuracy against the truth"). With `face_blend = "occluding"`, where the cones that
/// crossed the wall about half opaque stop at it: 2.2%.
#[test]
fn a_one_voxel_wall_holds_the_light() {
    let settings = Settings::default();
    let (lit, dark) = leak_rooms(&settings);
    // The direct light that shadow cones let through the wall, anisotropic and isotropic, as
    // a fraction of the lit room's whole light (`lit`) in the same voxels.
    let direct_only = |with: &Settings, lit: f64| {
        let (_, dark) = leak_rooms(&Settings {
            indirect_diffuse: false,
            ..with.clone()
        });
        dark / lit
    };
    let ratio = dark / lit;
    // Shadow rays see the wall's triangles: none of the direct light gets through.
    assert_eq!(
        direct_only(&settings, lit),
        0.0,
        "direct light through the wall"
    );
    let cones = Settings {
        direct_shadows: DirectShadows::Cones,
        ..settings.clone()
    };
    let isotropic = Settings {
        anisotropic: false,
        ..cones.clone()
    };
    let direct = direct_only(&cones, leak_rooms(&cones).0);
    let iso_direct = direct_only(&isotropic, leak_rooms(&isotropic).0);
    let (occ_lit, occ_dark) = leak_rooms(&Settings {
        face_blend: FaceBlend::Occluding,
        ..settings.clone()
    });
    let occluding = occ_dark / occ_lit;
    eprintln!(
        "leak at 64³: {ratio:.4} (shadow cones' direct light {direct:.4}, isotropic voxels' \
         {iso_direct:.4}), \
         occluding faces {occluding:.4}"
    );
    assert!(ratio <= 0.05, "dark/lit = {ratio}");
    assert!(direct <= 0.005, "direct light through the wall: {direct}");
    assert!(
        iso_direct > 1.4 * direct,
        "isotropic voxels' direct light {iso_direct} vs {direct}"
    );
    // Measured 0.0221 (the linear blend's 0.0407): #9's target is 0.02.
    assert!(
        occluding <= 0.023,
        "occluding faces: dark/lit = {occluding}"
    );
    for bounces in [2, 3] {
        let (lit, dark) = leak_rooms(&Settings {
            bounces,
            ..Settings::default()
        });
        // Each bounce re-injects what leaked before: a guard.
        eprintln!("leak at 64³ with {bounces} bounces: {:.4}", dark / lit);
        assert!(
            dark / lit <= 0.08,
            "{bounces} bounces: dark/lit = {}",
            dark / lit
        );
    }
}

/// A supersampled frame is the rounded mean of its sample points' linear colours: each point
/// rasterized and shaded on its own, summed, averaged and encoded by hand, gives the image
/// `render` makes. The points really differ (their G-buffers do), and so do the images.
/// (Without the specular cones' extra bounce, whose grid `build_grid` does not make.)
#[test]
fn supersampling_is_the_mean_of_its_sample_points() {
    use conetrace::reference::{build_grid, shade, visibility};
    use conetrace::shared::samples::{resolve, sample_points};
    for samples_per_pixel in [4, 16] {
        let settings = Settings {
            resolution: 32,
            samples_per_pixel,
            specular_extra_bounce: false,
            ..Settings::default()
        };
        let prep = small("glossy", 64, 36, &settings);
        let grid = build_grid(&prep, &mut Default::default());
        let pixels = (64 * 36) as usize;
        let mut sums = vec![[0i64; 3]; pixels];
        let mut triangles = Vec::new();
        for point in sample_points(samples_per_pixel) {
            let front = (visibility::Layer::Front, &prep.materials[..]);
            let g = visibility::rasterize(&prep.raster_triangles, &prep.params, point, front);
            let mut one = vec![[0; 3]; pixels];
            shade::Shader::fast(&prep, &grid).add_sample(&g, None, &mut one);
            for (sum, c) in sums.iter_mut().zip(&one) {
                for k in 0..3 {
                    sum[k] += c[k] as i64;
                }
            }
            triangles.push(g.triangle);
        }
        let by_hand: Vec<u32> = sums
            .iter()
            .enumerate()
            .map(|(px, s)| {
                let mean = s.map(|v| resolve(v as i32, samples_per_pixel));
                shade::encode_pixel(&prep, mean, px)
            })
            .collect();
        let frame = render(&prep);
        assert_eq!(frame.image, by_hand, "{samples_per_pixel} samples");
        assert_eq!(frame.gbuffer.triangle, *triangles.last().unwrap());
        triangles.dedup();
        assert_eq!(triangles.len(), samples_per_pixel as usize);
        let one = render(&small(
            "glossy",
            64,
            36,
            &Settings {
                samples_per_pixel: 1,
                ..settings
            },
        ));
        assert_ne!(frame.image, one.image);
    }
}

/// The mean over the image of the sum of a pixel's three 8-bit channels.
fn mean_brightness(frame: &Frame) -> f64 {
    let px = frame.image.len();
    (0..px)
        .map(|i| rgb(frame, i).iter().sum::<f64>())
        .sum::<f64>()
        / px as f64
}

/// Supersampling smooths silhouettes without moving the brightness: the image's total
/// variation (the sum of 8-bit steps between neighbours, which every stair-stepped edge
/// adds to) falls with 4 and again with 16 samples, and the mean stays within 1%.
#[test]
fn supersampling_smooths_edges_and_keeps_the_brightness() {
    let measure = |samples_per_pixel| {
        let settings = Settings {
            resolution: 32,
            samples_per_pixel,
            ..Settings::default()
        };
        let frame = render(&small("glossy", 160, 90, &settings));
        let luma = |px: usize| rgb(&frame, px).iter().sum::<f64>();
        let (w, h) = (frame.width as usize, frame.height as usize);
        let mut variation = 0.0;
        for y in 0..h - 1 {
            for x in 0..w - 1 {
                let px = y * w + x;
                variation += (luma(px + 1) - luma(px)).abs() + (luma(px + w) - luma(px)).abs();
            }
        }
        (variation, mean_brightness(&frame))
    };
    let (tv1, mean1) = measure(1);
    let (tv4, mean4) = measure(4);
    let (tv16, mean16) = measure(16);
    eprintln!("total variation 1: {tv1:.0}, 4: {tv4:.0}, 16: {tv16:.0}; mean {mean1:.2} {mean4:.2} {mean16:.2}");
    assert!(tv4 < 0.97 * tv1 && tv16 < tv4, "{tv1} {tv4} {tv16}");
    for mean in [mean4, mean16] {
        assert!((mean / mean1 - 1.0).abs() < 0.01, "{mean} against {mean1}");
    }
}

/// Each bounce adds the light of one more reflection: the image brightens with 2 and 3
/// bounces, by less each time (a geometric series of the walls' albedo).
#[test]
fn more_bounces_add_less_and_less_light() {
    let mean = |bounces| {
        let settings = Settings {
            resolution: 32,
            bounces,
            ..Settings::default()
        };
        mean_brightness(&render(&small("cornell", 80, 45, &settings)))
    };
    let (one, two, three) = (mean(1), mean(2), mean(3));
    eprintln!("mean brightness: 1 bounce {one:.2}, 2 {two:.2}, 3 {three:.2}");
    assert!(two > one * 1.02, "{one} {two}");
    assert!(
        three > two && three - two < two - one,
        "{one} {two} {three}"
    );
}

/// `bench --settings` runs its cases with the file's settings (a bad one is refused before the
/// first run, `bad_input_corpus.rs`) and names the file in its JSON.
#[test]
fn bench_runs_with_a_settings_file() {
    let dir = common::scratch_dir("bench-settings");
    std::fs::write(dir.join("fast.toml"), "diffuse_cone_count = 7\n").unwrap();
    let args =
        "bench --voxels 16 --size 32x18 --runs 1 --backend cpu --settings fast.toml --json b.json";
    common::conetrace_ok(&dir, &args.split(' ').collect::<Vec<_>>());
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("b.json")).unwrap()).unwrap();
    assert_eq!(json["settings_file"], "fast.toml");
    assert_eq!(json["cases"].as_array().map(Vec::len), Some(1), "{json}");
    let without = "bench --voxels 16 --size 32x18 --runs 1 --backend cpu --json c.json";
    common::conetrace_ok(&dir, &without.split(' ').collect::<Vec<_>>());
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("c.json")).unwrap()).unwrap();
    assert!(json["settings_file"].is_null(), "{json}");
}

/// With `specular_extra_bounce` (the default), the specular, refraction and shadow cones read a
/// grid of one bounce more than the diffuse cones': in `glossy` and `glass` exactly pixels of
/// specular or transparent materials change, and the frame's grid (the diffuse cones') does
/// not; a scene without such materials renders the same bytes either way.
#[test]
fn only_mirror_pixels_see_the_extra_bounce() {
    for (scene, mirrors) in [("glossy", true), ("glass", true), ("cornell", false)] {
        let on = Settings {
            resolution: 32,
            ..Settings::default()
        };
        let off = Settings {
            specular_extra_bounce: false,
            ..on.clone()
        };
        let prep = small(scene, 64, 36, &on);
        assert_eq!(prep.specular_extra_bounce(), mirrors, "{scene}");
        let (a, b) = (render(&prep), render(&small(scene, 64, 36, &off)));
        assert!(a.grid == b.grid, "{scene}: the diffuse cones' grid changed");
        let changed: Vec<usize> = (0..a.image.len())
            .filter(|&px| a.image[px] != b.image[px])
            .collect();
        assert_eq!(
            changed.is_empty(),
            !mirrors,
            "{scene}: {} pixels",
            changed.len()
        );
        for px in changed {
            let m = &prep.materials[a.gbuffer.material[px] as usize];
            let specular = m.specular.iter().any(|&c| c > 0);
            assert!(
                specular || m.transparency > 0,
                "{scene}: pixel {px} of a matte material changed"
            );
        }
    }
}

/// An emitter sends the light of its area at every resolution: seen along the floor's
/// normal in level 0, `bias-panel`'s glowing square (0.8 × 0.8, emission 1) holds 0.64 of
/// emission × area within 3% from 32³ to 128³, and `bias-ball`'s glowing ball (radius 0.15,
/// 2.3 voxels at 32³) the light of its disc, π·0.15², within 15% at 32³ and 5% at 64³ and
/// 128³ (measured 1.13, 1.03, 1.00: the voxels on its rim seen from below are its sides',
/// which shine by the sides' scale). Each conservative voxel an emitter touched had
/// shone as a whole voxel of it, which made the panel up to a voxel wider on each side (1.34
/// times its light at 32³) and the ball 1.6 times as bright at 32³; now each emitter's
/// voxels shine by its area over theirs (`shared/src/emitter_scales.rs`).
#[test]
fn an_emitter_sends_the_light_of_its_area() {
    for (file, area, tolerances) in [
        ("examples/bias-panel.toml", 0.64, [0.03; 3]),
        (
            "examples/bias-ball.toml",
            std::f64::consts::PI * 0.15 * 0.15,
            [0.15, 0.05, 0.05],
        ),
    ] {
        let loaded = conetrace::load_scene(file).unwrap();
        for (resolution, tolerance) in [32, 64, 128].into_iter().zip(tolerances) {
            let settings = Settings {
                resolution,
                ..Settings::default()
            };
            let prep = conetrace::shared::prepare(&loaded.scene, &settings).unwrap();
            let grid = conetrace::reference::build_grid(&prep, &mut Default::default());
            let n = resolution as usize;
            let at = |x: usize, y: usize, z: usize| grid.levels[0][(z * n + y) * n + x];
            let opaque = |y: usize| (0..n * n).any(|i| channel16(at(i % n, y, i / n), 3) > 0);
            let floor = (0..n).find(|&y| opaque(y)).unwrap();
            // Per column along y, the brightest voxel above the floor (whose voxels hold the
            // emitter's light too): the emitter's own.
            let mut light = 0.0;
            for z in 0..n {
                for x in 0..n {
                    let brightest = (floor + 2..n)
                        .map(|y| channel16(at(x, y, z), 0))
                        .max()
                        .unwrap();
                    light += brightest as f64 / 4096.0;
                }
            }
            let voxel = prep.volume.size as f64 / n as f64;
            let flux = light * voxel * voxel;
            eprintln!("{file} at {resolution}³: {flux:.4} of {area:.4}");
            assert!(
                (flux / area - 1.0).abs() < tolerance,
                "{file} at {resolution}³: {flux:.4} of {area:.4}"
            );
        }
    }
}

/// An emitter's light scatters as often as a point light's. With `bounces = 1` the voxels of
/// a floor lit by a glowing panel alone hold the panel's light, as a point-lit floor's hold
/// the point light's: the frame starts with a pass of the emitters' light, which the first
/// bounce gathers (`Prepared::inject_passes`). Without it the floor's voxels were black and
/// the truth's emitter → floor → floor paths missing from `bounces = 1`.
#[test]
fn an_emitters_light_bounces_as_often_as_a_point_lights() {
    use conetrace::reference::build_grid;
    use conetrace::shared::frame::voxel_index;
    use conetrace::shared::scene_file::load_scene_file;
    use conetrace::shared::{prepare, StageTimes};
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/bias-panel.toml");
    let scene = load_scene_file(&path).unwrap().scene;
    let floor = |bounces| {
        let settings = Settings {
            resolution: 32,
            bounces,
            ..Settings::default()
        };
        let prep = prepare(&scene, &settings).unwrap();
        assert_eq!(
            prep.inject_passes(),
            1 + bounces,
            "the emitters' pass, then the bounces"
        );
        let grid = build_grid(&prep, &mut StageTimes::default());
        let n = grid.resolution;
        let level0 = &grid.levels[0];
        // The lowest layer with voxels is the floor's; its centre lies under the panel.
        let y = (0..n)
            .find(|&y| {
                (0..n * n).any(|i| channel16(level0[voxel_index(n, i % n, y, i / n)], 3) > 0)
            })
            .unwrap();
        let v = level0[voxel_index(n, n / 2, y, n / 2)];
        (channel16(v, 0), channel16(v, 3))
    };
    let (red, alpha) = floor(1);
    let (red2, _) = floor(2);
    eprintln!("the floor under the panel: red {red} (Q12) at 1 bounce, {red2} at 2");
    assert!(alpha > 0, "the floor's voxel is opaque");
    // The panel (emission 1.0, 0.8 wide, 0.6 up) gives the floor under it about a third of
    // its radiance, times the albedo 0.75: about 0.24 of 1.0.
    assert!(red > 400 && red < 2000, "the floor's light: {red}");
    // The panel has no albedo and the floor nothing but it to see: a second bounce adds almost
    // nothing (what the floor's widest samples read of the floor itself).
    assert!(red2 >= red && red2 - red <= red / 100, "{red} {red2}");
}
