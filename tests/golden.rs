//! The CPU reference's exact output, pinned: a hash of the image, every mip level and the
//! G-buffer of each built-in scene (and the default scene voxelized conservatively). The
//! differential tests pin the GPU to the CPU; this pins the CPU to itself, so that a change
//! meant to be a pure speed-up cannot change a byte unnoticed.
//!
//! When a change is *meant* to alter the algorithm's output, update the hashes here (the
//! failure prints the new ones) and say so in the commit. The hashes hold for x86-64 Linux,
//! where CI runs: the host-side preparation uses the platform's `libm`.

mod common;

use common::small;
use conetrace::reference::render;
use conetrace::shared::{Settings, VoxelizeMode};

/// 64-bit FNV-1a over a sequence of words.
fn fnv(words: impl IntoIterator<Item = u32>) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    for w in words {
        for b in w.to_le_bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    h
}

/// `(image, grid, G-buffer)` hashes of a scene at 32³, 160×90.
fn hashes(scene: &str, voxelize: VoxelizeMode) -> [u64; 3] {
    let settings = Settings {
        resolution: 32,
        voxelize,
        ..Settings::default()
    };
    let frame = render(&small(scene, 160, 90, &settings));
    let g = &frame.gbuffer;
    let gbuffer = g
        .depth
        .iter()
        .chain(&g.triangle)
        .chain(&g.material)
        .copied()
        .chain(
            g.position
                .iter()
                .chain(&g.normal)
                .flatten()
                .map(|&c| c as u32),
        );
    [
        fnv(frame.image.iter().copied()),
        fnv(frame
            .grid
            .levels
            .iter()
            .flatten()
            .flat_map(|&v| [v as u32, (v >> 32) as u32])),
        fnv(gbuffer),
    ]
}

#[test]
fn the_reference_output_is_unchanged() {
    // Images changed deliberately: the shadow cone's half-angle went from 6° to 3° (the
    // truth's point lights cast hard shadows; the wider penumbra darkened lit floor beside
    // every occluder: PSNR +0.1–0.9 dB on every point-lit scene at 32³–256³), then the
    // diffuse cones' tilt from 45° to 60°, where they tile the hemisphere (PSNR +0.2–1.7 dB
    // on every scene); then what faces a surface nearer than its cones start began to shadow
    // it and to be seen by its diffuse cones (`contact_occlusion`: the contact shadow under
    // a sphere resting on the floor; then with its edge interpolated across the surface),
    // which moves pixels of every scene but not its grid; then a point light's shadow became
    // a segment tested against the triangles (`direct_shadows = "rays"`), not a shadow cone,
    // in the image and then in the voxels' injected light (not a march through the opacity
    // grid): the image and grid of every point-lit scene; then a frame with emitters began
    // with a pass of their light alone, which the first bounce gathers, so that an emitter's
    // light scatters as often as a point light's (`Prepared::inject_passes`): the image and
    // grid of `cornell` (its glowing ball) and `emissive`; then an emitter's conservative
    // voxels shine by its area over theirs, per material and face (`emitter_scales`), not by
    // the share of each column it covers: `cornell`'s glowing ball; then a voxel fragment's
    // shadow is the mean of four rays from points across its voxel, not one from its centre,
    // so that a shadow's edge in the voxels is not a staircase (a mirror showed it): the
    // image and grid of every point-lit scene; then a cone that leaves the volume takes its
    // last sample where it leaves, weighed by the share of its step inside, not a whole one
    // on the edge (a band down the short box's front): every image, the grids of the scenes
    // whose bounces gather with cones; then a diffuse cone's samples are lifted as far as
    // the volume allows and it ends where its axis leaves, not where a sample lifted out of
    // it would have jumped back (bands across `emissive`'s ceiling), its level capped by the
    // height it is lifted to: the same.
    let expected: [(&str, VoxelizeMode, [u64; 3]); 5] = [
        (
            "cornell",
            VoxelizeMode::Surface,
            [0xc8599f20d7e8a9fe, 0xfa6e42c1a1d47691, 0x32c559b59a4c6c85],
        ),
        (
            "cornell",
            VoxelizeMode::Conservative,
            // Changed deliberately: conservative boxes grow by SNAP_DILATION so that coverage
            // holds for the input triangles, not only for their snapped vertices; then its
            // glowing ball shines by the share of each column it covers (`emitter_columns`),
            // no longer a voxel wider all round.
            [0x99aa9c29e7d5ae5, 0x3a91b26c56feac2a, 0x32c559b59a4c6c85],
        ),
        (
            "glossy",
            VoxelizeMode::Surface,
            // Changed deliberately: specular cones read a grid of one bounce more than the
            // diffuse cones' (`specular_extra_bounce`), as the truth's paths off a mirror do;
            // then the mirror's reflections of the lit room come from the host's photons
            // (`caustics`), and its voxels shine only its diffuse share (the grid changes).
            [0xeab6f649214f439, 0x8be823eeca7e48c6, 0x502291034c09ace9],
        ),
        (
            "glass",
            VoxelizeMode::Surface,
            // Changed deliberately: a refraction cone leaves the sphere fitted to the front and
            // back surfaces (`curved_exit`), not the back point's normal as from a slab, which
            // reflected cones back into the sphere in rings; then its refraction cones read a
            // grid of one bounce more (`specular_extra_bounce`); then the light through the
            // sphere comes from the host's photons (`caustics`) and its voxels are opaque.
            [0xa3bcca0a3b2126dc, 0xcf82988148361bc2, 0x642d0472f18c5817],
        ),
        (
            "emissive",
            VoxelizeMode::Surface,
            [0xd16ea74380fe1129, 0x3db92b12f673e6d1, 0xab0f03c3c90b27aa],
        ),
    ];
    let mut changed = Vec::new();
    for (scene, mode, want) in expected {
        let got = hashes(scene, mode);
        if got != want {
            changed.push(format!(
                "(\"{scene}\", VoxelizeMode::{mode:?}, [{:#x}, {:#x}, {:#x}]),",
                got[0], got[1], got[2]
            ));
        }
    }
    assert!(
        changed.is_empty(),
        "the CPU reference's output changed (image, grid, G-buffer hashes); if that is \
         intended, the new entries are:\n{}",
        changed.join("\n")
    );
}
