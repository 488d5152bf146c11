//! End to end: every built-in scene renders, and the default scene shows what voxel cone
//! tracing is for: colour bleeding, soft shadows, an emissive sphere.

mod common;

use common::small;
use conetrace::reference::{render, visibility::NO_TRIANGLE, Frame};
use conetrace::shared::fixed::{channel16, channel8};
use conetrace::shared::{Settings, Toggle, BUILTIN_SCENES};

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

#[test]
fn shadows_are_soft() {
    let on = render(&small("cornell", 160, 90, &Settings::default()));
    let off = render(&small(
        "cornell",
        160,
        90,
        &without(&Settings::default(), Toggle::Shadows),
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
