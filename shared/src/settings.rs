//! Every tunable of the pipeline in one struct. Defaults follow the report where it states a
//! value (attenuation factor 1.1, 9 diffuse cones, gamma 2.2), the path tracer's physics
//! where one exists (inverse-square light, indirect diffuse at strength 1.0 — a Lambertian
//! surface reflects `kd` times the cosine-weighted mean of the incoming radiance — and no
//! ambient term), the error against the truth where it was measured (the diffuse cones'
//! tilt, the shadow cone's half-angle), and were chosen by eye on the built-in Cornell room
//! elsewhere.

use serde::Deserialize;

use crate::error::SceneError;
use crate::samples::SAMPLE_COUNTS;
use crate::scene::validate_resolution;
use crate::types::DIFFUSE_CONES;

/// The most bounces VCT traces (`Settings::bounces`; `compare` and `sweep` default the truth's
/// bounces to the setting).
pub const MAX_BOUNCES: u32 = 4;

/// An enum of values that the command line and the files name: each value's name, the
/// value of a name, and an error that lists them all.
pub trait Named: Copy + Sized + 'static {
    /// What the values are, for errors ("sampler").
    const WHAT: &'static str;
    const ALL: &'static [Self];
    fn name(self) -> &'static str;

    fn from_name(s: &str) -> Result<Self, String> {
        Self::ALL
            .iter()
            .copied()
            .find(|v| v.name() == s)
            .ok_or_else(|| {
                let names: Vec<&str> = Self::ALL.iter().map(|v| v.name()).collect();
                format!("unknown {} `{s}` ({})", Self::WHAT, names.join(", "))
            })
    }
}

/// How triangles become voxels.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum VoxelizeMode {
    /// The report's scheme: every cell of the dominant-axis projection whose centre the
    /// triangle covers gets the one voxel that holds the triangle's point above that centre.
    /// A tilted wall becomes a staircase with diagonal gaps, which a grazing shadow cone
    /// slips through in a saw-tooth along the wall's foot.
    Surface,
    /// Every voxel whose closed box the triangle touches (exact integer overlap test): walls
    /// without gaps, the default.
    #[default]
    Conservative,
}

impl Named for VoxelizeMode {
    const WHAT: &'static str = "voxelization mode";
    const ALL: &'static [Self] = &[VoxelizeMode::Surface, VoxelizeMode::Conservative];
    fn name(self) -> &'static str {
        match self {
            VoxelizeMode::Surface => "surface",
            VoxelizeMode::Conservative => "conservative",
        }
    }
}

impl std::str::FromStr for VoxelizeMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::from_name(s)
    }
}

/// How the light of a point light falls off with distance, and how surfaces reflect it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum LightFalloff {
    /// The path tracer's physical model: radiant intensity `color × intensity`, irradiance
    /// `I·cos/d²` (`d` in world units), Lambertian `kd/π` and energy-normalized Blinn-Phong
    /// `ks·(e+8)/(8π)·(n·h)^e`; voxels hold the reflected light as seen from every direction
    /// (the glossy lobe's energy spread as if diffuse).
    #[default]
    InverseSquare,
    /// The report's: `color × intensity / (1 + (k·d)²)` with `k = attenuation_k`, reflected
    /// as `kd·cos + ks·(n·h)^e` without normalization.
    Report,
}

impl Named for LightFalloff {
    const WHAT: &'static str = "light falloff";
    const ALL: &'static [Self] = &[LightFalloff::InverseSquare, LightFalloff::Report];
    fn name(self) -> &'static str {
        match self {
            LightFalloff::InverseSquare => "inverse-square",
            LightFalloff::Report => "report",
        }
    }
}

impl std::str::FromStr for LightFalloff {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::from_name(s)
    }
}

/// How the light of a point light is shadowed: at a pixel (with `shadows`) and at a voxel
/// fragment as it is injected (with `shadowed_injection`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum DirectShadows {
    /// A segment to the light tested against the triangles, in integers
    /// (`shared/src/shadow_bvh.rs`), from the pixel or from the fragment's voxel centre moved
    /// onto its triangle's plane: hard shadows as the truth's point lights cast, whose outline
    /// follows the occluder's triangles at every voxel resolution.
    #[default]
    Rays,
    /// A shadow cone through the voxels (Crassin et al. 2011), `shadow_cone_half_angle_deg`
    /// wide: a soft shadow whose outline steps once per voxel of the occluder's; and a march
    /// through the opacity grid, a voxel a step, for the injected light.
    Cones,
}

impl Named for DirectShadows {
    const WHAT: &'static str = "direct shadows";
    const ALL: &'static [Self] = &[DirectShadows::Rays, DirectShadows::Cones];
    fn name(self) -> &'static str {
        match self {
            DirectShadows::Rays => "rays",
            DirectShadows::Cones => "cones",
        }
    }
}

impl std::str::FromStr for DirectShadows {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::from_name(s)
    }
}

/// How a cone reads the three directional values of an anisotropic texel that it faces.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum FaceBlend {
    /// Crassin et al. 2011: the faces weighted by the squared components of the cone's
    /// direction. A wall one voxel thick, opaque face on but edge on a few percent, reads
    /// about half opaque to a cone at 45° in every texel it crosses, so light leaks through it.
    #[default]
    Linear,
    /// The linear blend, or, where it is more opaque, the face the cone travels at least a
    /// quarter along (squared component `>= 1/4`) that is most opaque, at its full opacity:
    /// the thin wall stops the 45° cone. Cones then also stop at the walls they used to leak
    /// through, which brightens rooms (measured in BENCHMARKS.md).
    Occluding,
}

impl Named for FaceBlend {
    const WHAT: &'static str = "face blend";
    const ALL: &'static [Self] = &[FaceBlend::Linear, FaceBlend::Occluding];
    fn name(self) -> &'static str {
        match self {
            FaceBlend::Linear => "linear",
            FaceBlend::Occluding => "occluding",
        }
    }
}

impl std::str::FromStr for FaceBlend {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::from_name(s)
    }
}

/// A lighting term that can be switched off: one table for the settings field, the kernels'
/// flag bit (`FrameParams::flags`), the WGSL constant and the command line's `--disable`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Toggle {
    Direct,
    IndirectDiffuse,
    IndirectSpecular,
    Shadows,
    Refraction,
    AmbientOcclusion,
    ShadowedInjection,
    Dither,
}

impl Toggle {
    pub const ALL: [Toggle; 8] = [
        Toggle::Direct,
        Toggle::IndirectDiffuse,
        Toggle::IndirectSpecular,
        Toggle::Shadows,
        Toggle::Refraction,
        Toggle::AmbientOcclusion,
        Toggle::ShadowedInjection,
        Toggle::Dither,
    ];

    /// The `--disable` value (the settings field with dashes).
    pub fn name(self) -> &'static str {
        match self {
            Toggle::Direct => "direct",
            Toggle::IndirectDiffuse => "indirect-diffuse",
            Toggle::IndirectSpecular => "indirect-specular",
            Toggle::Shadows => "shadows",
            Toggle::Refraction => "refraction",
            Toggle::AmbientOcclusion => "ambient-occlusion",
            Toggle::ShadowedInjection => "shadowed-injection",
            Toggle::Dither => "dither",
        }
    }

    pub fn from_name(name: &str) -> Option<Toggle> {
        Toggle::ALL.into_iter().find(|t| t.name() == name)
    }

    /// Its bit in `FrameParams::flags` (and `FLAG_…` in WGSL).
    pub const fn flag(self) -> u32 {
        1 << self as u32
    }

    /// Its field in [`Settings`].
    pub fn field(self, s: &mut Settings) -> &mut bool {
        match self {
            Toggle::Direct => &mut s.direct,
            Toggle::IndirectDiffuse => &mut s.indirect_diffuse,
            Toggle::IndirectSpecular => &mut s.indirect_specular,
            Toggle::Shadows => &mut s.shadows,
            Toggle::Refraction => &mut s.refraction,
            Toggle::AmbientOcclusion => &mut s.ambient_occlusion,
            Toggle::ShadowedInjection => &mut s.shadowed_injection,
            Toggle::Dither => &mut s.dither,
        }
    }

    /// Whether the term is on in `s` (`Settings` is a few plain fields: the copy is cheap).
    pub fn is_on(self, s: &Settings) -> bool {
        *self.field(&mut s.clone())
    }

    /// The WGSL constant of its flag, `FLAG_…`.
    pub fn wgsl_flag(self) -> String {
        format!("FLAG_{}", self.name().to_uppercase().replace('-', "_"))
    }
}

#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Settings {
    /// Voxels per side of the cubic volume: a power of two in 16..=512.
    pub resolution: u32,
    pub voxelize: VoxelizeMode,
    /// Margin around the scene bounds when the volume is fitted, as a fraction of its size.
    pub volume_margin: f32,

    /// How point lights fall off with distance: `inverse-square` (the path tracer's) or
    /// `report`.
    pub light_falloff: LightFalloff,
    /// `k` of the report's attenuation `1 / (1 + (k·d)²)`, `d` in world units (only with
    /// `light_falloff = "report"`).
    pub attenuation_k: f32,
    /// Test each point light's visibility through the opacity grid when injecting, so that
    /// voxels behind walls receive no direct light (the report injects unshadowed light).
    pub shadowed_injection: bool,

    pub direct: bool,
    pub indirect_diffuse: bool,
    pub indirect_specular: bool,
    /// Soft shadows of point lights from one shadow cone each (else lights are unoccluded).
    pub shadows: bool,
    pub refraction: bool,
    /// Scale the ambient term by the diffuse cones' unoccluded fraction.
    pub ambient_occlusion: bool,

    /// Bounces of indirect light, `1..=4`, as `truth --bounces`: 1 is direct light plus the
    /// one bounce the pixels' diffuse cones gather; each more re-injects the indirect light
    /// that diffuse cones from every voxel fragment gather into the grid, before the pixels'.
    pub bounces: u32,
    /// Specular and refraction cones (and shadow cones, which read the same opacity) read a
    /// grid of one bounce more than the diffuse cones': what a mirror or glass shows has its
    /// own indirect light, as the truth's paths through them do, at the cost of one more
    /// injection and mips in a frame with specular or transparent materials (README, "Accuracy
    /// against the truth"). `false`: the diffuse cones' grid.
    pub specular_extra_bounce: bool,
    /// Light through glass and off mirrors as photons traced on the host
    /// (`shared/src/caustics.rs`): what leaves every lit surface and reaches a diffuse one
    /// through transparent objects, refracted in and out, or off perfect mirrors; the glass's
    /// voxels are then opaque to every cone (as the truth's shadow rays see glass) and a
    /// mirror's shine only its diffuse share. With `light_falloff = "inverse-square"` only.
    /// `false`: the cones read a transparent material's voxels at `1 − transparency` of their
    /// opacity (light passes them unfocused) and a mirror's voxels shine `kd + ks` (README,
    /// "Caustics").
    pub caustics: bool,
    /// With `one_sided_voxels`: the level-0 voxels within `cone_start` of a surface along its
    /// normal whose surfaces face back toward it shadow it and are what its diffuse cones see
    /// first (`reference/src/contact.rs`), since every cone starts past them; without it, a
    /// floor under a sphere resting on it is lit in a bright ring, the cones starting inside
    /// the sphere (README, "Contact").
    pub contact_occlusion: bool,

    /// Six directional mip pyramids (Crassin et al. 2011) instead of one isotropic one, so that
    /// a wall stays opaque to a wide cone that meets it face on, at every level.
    pub anisotropic: bool,
    /// With `anisotropic`: a voxel of level 0 counts in a parent's directional value, and in
    /// a cone's sample of level 0, only as far as its surfaces face the way back to the cone
    /// (`shared/src/sides.rs`), so that a cone leaving a floor does not see the floor's own
    /// voxels and a glowing ball's far half neither shines nor occludes.
    pub one_sided_voxels: bool,
    /// With `anisotropic`: how a cone blends the directional values it faces ([`FaceBlend`]).
    pub face_blend: FaceBlend,

    /// Constant ambient radiance (times the diffuse albedo and the ambient occlusion).
    pub ambient: f32,
    pub indirect_diffuse_strength: f32,
    pub indirect_specular_strength: f32,

    /// How many diffuse cones a surface point traces, `1..=9`: one along the normal and a ring
    /// of the others around it. 9 by default (a ring of eight); 7 (a ring of six) traces 22%
    /// fewer cones for 0.1–0.6 dB less PSNR on most built-in scenes (README, "Fewer diffuse
    /// cones").
    pub diffuse_cone_count: u32,
    /// Half-angle of each diffuse cone.
    pub diffuse_cone_half_angle_deg: f32,
    /// Angle between the normal and each cone of the outer ring. 60° by default, where
    /// 30° cones tile the hemisphere (the outer ring touches the central cone and reaches the
    /// horizon); the report's 45° overlapped the central cone and left the last 15° above
    /// the surface unseen, 0.2–1.7 dB PSNR worse on every scene (README, "Accuracy against
    /// the truth").
    pub diffuse_cone_tilt_deg: f32,
    /// What shadows a point light's light, in the image and in the voxels ([`DirectShadows`]).
    pub direct_shadows: DirectShadows,
    /// Half-angle of the shadow cone (`direct_shadows = "cones"`): the angular radius of the soft shadow's penumbra. 3° by
    /// default: the truth's point lights cast hard shadows, and at 6° (the default before) the
    /// penumbra darkened the lit surfaces beside every occluder (README, "Accuracy against the
    /// truth").
    pub shadow_cone_half_angle_deg: f32,
    /// Specular cone half-angle at specular diffusion 0 (mirror) …
    pub specular_cone_min_half_angle_deg: f32,
    /// … and at specular diffusion 1; linear in between.
    pub specular_cone_max_half_angle_deg: f32,

    /// Cones start this many voxels off the surface along the normal (against self-occlusion).
    /// The default 2.0 clears a conservative wall's own voxels (their centres sit up to √3/2
    /// voxel in front of the surface, and a level-0 sample reaches one voxel): at 1.5, shadow
    /// cones shaded tilted walls in stripes along their voxel staircase.
    pub cone_start_offset: f32,
    /// Distance between samples as a fraction of the cone's diameter there (at least 1/2 voxel).
    pub cone_step: f32,
    /// A cone stops after this many volume edge lengths.
    pub cone_max_distance: f32,
    /// The coarsest mip level a diffuse cone's sample reads, as a fraction of its height above
    /// the surface it left: a texel at most this many heights wide (`0.25..=1`). At 1.0 the
    /// sample reads its footprint's level, and its trilinear filter (one texel each way, from
    /// a texel whose centre may sit half a texel nearer the surface) reads the surface's own
    /// voxels: a cone leaving a wall into empty space ended 85% opaque, which darkened walls
    /// near every corner, and more so the finer the grid. The default 2/3 keeps the filter's
    /// finer level off the surface (README: "Where the bias comes from").
    pub diffuse_level_cap: f32,

    /// Display gamma of the final image.
    pub gamma: f32,
    /// An ordered (4×4 Bayer) dither at the final 8-bit quantization, so that smooth gradients
    /// do not show as contour bands.
    pub dither: bool,
    /// Samples per pixel, 1, 4 or 16: supersampling at fixed points, averaged in linear light
    /// (a box filter, as the truth's), against stair-stepped silhouettes; each costs a frame's
    /// visibility and shading again.
    pub samples_per_pixel: u32,
    /// Colour of pixels that hit nothing, linear RGB.
    #[serde(deserialize_with = "crate::scene::array3")]
    pub background: [f32; 3],
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            resolution: 64,
            voxelize: VoxelizeMode::Conservative,
            volume_margin: 0.03,
            light_falloff: LightFalloff::InverseSquare,
            attenuation_k: 1.1,
            shadowed_injection: true,
            direct: true,
            indirect_diffuse: true,
            indirect_specular: true,
            shadows: true,
            refraction: true,
            ambient_occlusion: true,
            bounces: 1,
            specular_extra_bounce: true,
            caustics: true,
            contact_occlusion: true,
            anisotropic: true,
            one_sided_voxels: true,
            face_blend: FaceBlend::Linear,
            ambient: 0.0,
            indirect_diffuse_strength: 1.0,
            indirect_specular_strength: 1.0,
            diffuse_cone_half_angle_deg: 30.0,
            diffuse_cone_count: DIFFUSE_CONES as u32,
            diffuse_cone_tilt_deg: 60.0,
            direct_shadows: DirectShadows::Rays,
            shadow_cone_half_angle_deg: 3.0,
            specular_cone_min_half_angle_deg: 0.6,
            specular_cone_max_half_angle_deg: 25.0,
            cone_start_offset: 2.0,
            cone_step: 0.5,
            cone_max_distance: 1.0,
            diffuse_level_cap: 2.0 / 3.0,
            gamma: 2.2,
            dither: true,
            samples_per_pixel: 1,
            background: [0.0, 0.0, 0.0],
        }
    }
}

impl Settings {
    /// Settings that the others make do nothing, each as a warning: a user who asks for the
    /// occluding face blend with isotropic voxels would otherwise get the same image unawares.
    pub fn without_effect(&self) -> Vec<String> {
        let mut out = Vec::new();
        if self.face_blend == FaceBlend::Occluding && !self.anisotropic {
            out.push(
                "settings: `face_blend = \"occluding\"` has no effect with `anisotropic = false` \
                 (isotropic voxels hold one value per texel, not faces to blend)"
                    .into(),
            );
        }
        out
    }

    /// Checks every field's range, naming the first one out of it.
    pub fn validate(&self) -> Result<(), SceneError> {
        validate_resolution(self.resolution)?;
        let check = |field: &str, v: f32, lo: f32, hi: f32| {
            if v.is_finite() && v >= lo && v <= hi {
                Ok(())
            } else {
                Err(SceneError::Invalid(format!(
                    "settings: `{field}` must be in {lo}..={hi}, got {v}"
                )))
            }
        };
        check("volume_margin", self.volume_margin, 0.0, 1.0)?;
        check("attenuation_k", self.attenuation_k, 0.0, 100.0)?;
        check("ambient", self.ambient, 0.0, 1.0)?;
        check(
            "indirect_diffuse_strength",
            self.indirect_diffuse_strength,
            0.0,
            8.0,
        )?;
        check(
            "indirect_specular_strength",
            self.indirect_specular_strength,
            0.0,
            8.0,
        )?;
        check(
            "diffuse_cone_half_angle_deg",
            self.diffuse_cone_half_angle_deg,
            1.0,
            60.0,
        )?;
        check(
            "diffuse_cone_tilt_deg",
            self.diffuse_cone_tilt_deg,
            0.0,
            85.0,
        )?;
        check(
            "shadow_cone_half_angle_deg",
            self.shadow_cone_half_angle_deg,
            0.0,
            45.0,
        )?;
        check(
            "specular_cone_min_half_angle_deg",
            self.specular_cone_min_half_angle_deg,
            0.0,
            45.0,
        )?;
        check(
            "specular_cone_max_half_angle_deg",
            self.specular_cone_max_half_angle_deg,
            0.0,
            60.0,
        )?;
        check("cone_start_offset", self.cone_start_offset, 0.0, 16.0)?;
        check("cone_step", self.cone_step, 0.05, 4.0)?;
        check("cone_max_distance", self.cone_max_distance, 0.0, 2.0)?;
        check("diffuse_level_cap", self.diffuse_level_cap, 0.25, 1.0)?;
        check("gamma", self.gamma, 0.5, 4.0)?;
        if !(1..=MAX_BOUNCES).contains(&self.bounces) {
            return Err(SceneError::Invalid(format!(
                "settings: `bounces` must be in 1..={MAX_BOUNCES}, got {}",
                self.bounces
            )));
        }
        if !(1..=DIFFUSE_CONES as u32).contains(&self.diffuse_cone_count) {
            return Err(SceneError::Invalid(format!(
                "settings: `diffuse_cone_count` must be in 1..={DIFFUSE_CONES}, got {}",
                self.diffuse_cone_count
            )));
        }
        if !SAMPLE_COUNTS.contains(&self.samples_per_pixel) {
            return Err(SceneError::Invalid(format!(
                "settings: `samples_per_pixel` must be 1, 4 or 16, got {}",
                self.samples_per_pixel
            )));
        }
        for c in self.background {
            check("background", c, 0.0, 1.0)?;
        }
        Ok(())
    }
}
