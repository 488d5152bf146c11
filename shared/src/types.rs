//! Kernel inputs: the integer structs every kernel reads, twin of `gpu/shader/types.wgsl`
//! (`gpu/src/layout.rs` lays them out as WGSL does, checked against naga).
//!
//! # Coordinate formats defined here
//!
//! * **Voxel coordinates** (voxelization): grid space (one unit = one voxel) times
//!   `2^coord_bits`, with `coord_bits = 13 - log2(resolution)`, rounded to nearest. So the
//!   volume `[0, N]` spans `[0, 2^13]` and a coordinate is valid in `[-2^12, 3·2^12]`; triangles
//!   reaching further out are clipped to that box here. Differences then stay below `2^14`,
//!   2D edge functions below `2^29` and the integer normal below `2^29` in magnitude: all `i32`;
//!   only the plane test `n·(p - v0)` needs [`crate::fixed::Wide`]. Sub-voxel precision:
//!   9 bits at 16³ down to 4 bits at 512³.
//! * **Screen coordinates** (rasterization): pixels times `2^SUBPIXEL_BITS`, rounded to nearest,
//!   after clipping each triangle to the view frustum, so they lie in `[0, 2048·16] = [0, 2^15]`
//!   and edge functions stay below `2^31`.
//! * **Depth**: `1 - near / w` (`w`: distance along the view axis) in `Q24`, which is affine in
//!   screen space, so integer barycentrics interpolate it exactly.
//! * **Grid positions** (shading and cone tracing): grid space in `Q12`, clamped to
//!   `[-N, 2N]` voxels.

#[cfg(doc)]
use crate::settings::Toggle;

/// Fraction bits of screen coordinates.
pub const SUBPIXEL_BITS: u32 = 4;
/// Fraction bits of depth.
pub const DEPTH_BITS: u32 = 24;
/// Number of diffuse cones.
pub const DIFFUSE_CONES: usize = 9;

/// Bits of [`FrameParams::flags`]: one per lighting [`Toggle`], then the voxelization mode.
pub mod flags {
    use crate::settings::Toggle;

    pub const DIRECT: u32 = Toggle::Direct.flag();
    pub const INDIRECT_DIFFUSE: u32 = Toggle::IndirectDiffuse.flag();
    pub const INDIRECT_SPECULAR: u32 = Toggle::IndirectSpecular.flag();
    pub const SHADOWS: u32 = Toggle::Shadows.flag();
    pub const REFRACTION: u32 = Toggle::Refraction.flag();
    pub const AMBIENT_OCCLUSION: u32 = Toggle::AmbientOcclusion.flag();
    pub const SHADOWED_INJECTION: u32 = Toggle::ShadowedInjection.flag();
    pub const DITHER: u32 = Toggle::Dither.flag();
    /// `voxelize = "conservative"`.
    pub const CONSERVATIVE: u32 = 1 << Toggle::ALL.len();
    /// `light_falloff = "inverse-square"` (else the report's).
    pub const INVERSE_SQUARE: u32 = CONSERVATIVE << 1;
    /// `anisotropic = true`: six directional values per voxel of every mip level.
    pub const ANISOTROPIC: u32 = INVERSE_SQUARE << 1;
    /// `one_sided_voxels = true` with `anisotropic`: level 0's voxels weighed by their sides.
    pub const ONE_SIDED: u32 = ANISOTROPIC << 1;
    /// `face_blend = "occluding"` with `anisotropic`.
    pub const OCCLUDING_FACES: u32 = ONE_SIDED << 1;
    /// `specular_extra_bounce = true`: specular, refraction and shadow cones read a grid of one
    /// bounce more than the diffuse cones' (where the frame traces specular or refraction
    /// cones: `Prepared::specular_extra_bounce`).
    pub const SPECULAR_EXTRA_BOUNCE: u32 = OCCLUDING_FACES << 1;
    /// `caustics = true` in a frame with glass that refracts or a mirror
    /// (`Prepared::has_caustics`): transparent voxels are opaque, and the light through them
    /// and off mirrors comes from the caustic samples.
    pub const CAUSTICS: u32 = SPECULAR_EXTRA_BOUNCE << 1;
    /// `contact_occlusion = true` with one-sided voxels: what faces a surface nearer than its
    /// cones start shadows it and is seen by its diffuse cones (`reference/src/contact.rs`).
    pub const CONTACT: u32 = CAUSTICS << 1;
    /// `direct_shadows = "rays"`: a point light's shadow at a pixel (with shadows) and at a
    /// voxel fragment (with shadowed injection) is a segment tested against the triangles
    /// (`crate::shadow_bvh`), not a shadow cone or a march through the opacity grid.
    pub const SHADOW_RAYS: u32 = CONTACT << 1;
    /// A frame whose voxel triangles include an emitter: its injection starts with a pass of
    /// the emitters' light alone, which the first bounce gathers, so that an emitter's light
    /// scatters as often as a point light's (`Prepared::inject_passes`).
    pub const EMITTER_PASS: u32 = SHADOW_RAYS << 1;
}

/// Per-frame constants of every kernel.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameParams {
    /// Voxels per side, `N`.
    pub resolution: u32,
    /// Mip levels, `log2(N) + 1` (the last is 1³).
    pub levels: u32,
    /// Fraction bits of voxel coordinates, `13 - log2(N)`.
    pub coord_bits: u32,
    pub width: u32,
    pub height: u32,
    /// Camera position, grid `Q12`.
    pub eye: [i32; 3],
    /// Unit view direction, `Q12`.
    pub forward: [i32; 3],
    /// Right and up vectors scaled by the tangent of the half field of view, `Q12`.
    pub right: [i32; 3],
    pub up: [i32; 3],
    /// The report's attenuation factor `k` per voxel of distance, `Q20` (a voxel is small, so
    /// `k` needs the finer format), at most 2047.
    pub attenuation_k: i32,
    pub ambient: i32,
    pub indirect_diffuse_strength: i32,
    pub indirect_specular_strength: i32,
    /// Linear background colour, `Q12`.
    pub background: [i32; 3],
    /// [`flags`] bits.
    pub flags: u32,
    /// Cone start offset along the normal, voxels in `Q12`.
    pub cone_start: i32,
    /// Sample spacing as a fraction of the cone diameter, `Q12`.
    pub cone_step: i32,
    /// Longest cone, voxels in `Q12`.
    pub cone_max_distance: i32,
    /// Cone diameter per unit of distance, `2·tan(half-angle)`, `Q12`.
    pub diffuse_aperture: i32,
    pub shadow_aperture: i32,
    /// `Settings::diffuse_level_cap`, `Q12`: `ONE` leaves the levels alone (the kernels skip
    /// the cap's `log2` then).
    pub diffuse_level_cap: i32,
    /// Diffuse cone directions in the local frame (tangent, bitangent, normal), `Q12`.
    pub diffuse_dirs: [[i32; 3]; DIFFUSE_CONES],
    /// Cosine weights of the diffuse cones, `Q12`, summing to 1.0.
    pub diffuse_weights: [i32; DIFFUSE_CONES],
    /// Samples per pixel, 1, 4 or 16 (see `samples`).
    pub samples_per_pixel: u32,
    /// Bounces of indirect light, `1..=4`: the inject stage runs once per bounce (after a pass
    /// of the emitters' light alone, with `flags::EMITTER_PASS`), each pass after the first
    /// gathering the grid of the one before through diffuse cones.
    pub bounces: u32,
}

impl FrameParams {
    pub fn has(&self, flag: u32) -> bool {
        self.flags & flag != 0
    }
}

/// A triangle ready for voxelization.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct VoxelTriangle {
    /// Vertices in voxel coordinates.
    pub v: [[i32; 3]; 3],
    /// Unit normal for lighting, `Q12`, facing the side the mesh's vertex normals face.
    pub normal: [i32; 3],
    /// Dominant axis: the largest `|n_i|` of the integer normal; ties go to the lowest index.
    pub axis: u32,
    /// `-n_u / n_w` and `-n_v / n_w` in `Q15` for the projection axes `(u, v)` of `axis`
    /// (cyclic: x→(y,z), y→(z,x), z→(x,y)); only used to bound the voxels to test.
    pub depth_slope: [i32; 2],
    pub material: u32,
}

/// A triangle ready for rasterization, clipped to the view frustum and wound so that its edge
/// functions are positive inside.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RasterTriangle {
    /// Screen coordinates (`y` down), `SUBPIXEL_BITS` fraction bits.
    pub xy: [[i32; 2]; 3],
    /// `1 - near/w` in `Q24`.
    pub depth: [i32; 3],
    /// `1/w` relative to the largest of the three, `Q15`, at least 1.
    pub inv_w: [i32; 3],
    /// Grid positions, `Q12`.
    pub position: [[i32; 3]; 3],
    /// Unit vertex normals, `Q12`.
    pub normal: [[i32; 3]; 3],
    pub material: u32,
}

/// A material as the kernels read it; colours in `Q12`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct KernelMaterial {
    /// `diffuse_color × diffuse_reflectivity`.
    pub diffuse: [i32; 3],
    /// `specular_color × specular_reflectivity`.
    pub specular: [i32; 3],
    /// The point lights' Blinn-Phong lobe scale, `Q12`: `(e + 8)/8` with inverse-square
    /// falloff (energy-normalized with the `1/π` folded into the light), 1.0 with the report's.
    pub specular_norm: i32,
    /// `emissivity × emissive_color`.
    pub emission: [i32; 3],
    /// `specular_color`: tints the refraction cone.
    pub refraction_tint: [i32; 3],
    pub transparency: i32,
    /// `round(255 · (1 - transparency))`: the share of a voxel's light that is the surface's own
    /// (its radiance is premultiplied by it) …
    pub opacity8: u32,
    /// … and the voxel alpha: `opacity8`, or 255 for a transparent material in a frame with
    /// caustics (the light through it comes from `crate::caustics`).
    pub coverage8: u32,
    /// What a voxel fragment reflects, of direct light and (in a later bounce) of gathered
    /// light, as if diffuse, with inverse-square falloff: `kd + ks`, or `kd` for a mirror in
    /// a frame with caustics (what it reflects comes from `crate::caustics`).
    pub voxel_albedo: [i32; 3],
    /// `1 / refractive_index`, `Q12`: the refraction into the object …
    pub eta: i32,
    /// … and `refractive_index`, `Q12`: the refraction out of it, at its back face.
    pub eta_exit: i32,
    /// Blinn-Phong exponent, see [`crate::material::specular_exponent`].
    pub specular_exponent: u32,
    /// Specular and refraction cone diameter per unit distance, `Q12`.
    pub specular_aperture: i32,
}

impl KernelMaterial {
    /// Whether it emits light (the kernels' test: any emission channel not zero).
    pub fn emits(&self) -> bool {
        self.emission != [0; 3]
    }
}

/// The most light a surface receives from one point light, `Q12` (256.0): far above anything
/// a pixel (clamped to 1.0) or a voxel (to 16.0) shows, and small enough that reflecting it
/// stays an `i32`.
pub const MAX_INCOMING: i32 = 1 << 20;

/// The brightest [`KernelLight::color`], `Q12` (256K): with lights taken as at least one voxel
/// away, `color / d²` stays an `i32`.
pub const MAX_LIGHT_COLOR: i32 = 1 << 30;

/// One sample of the light that reaches a surface through glass or off a mirror
/// (`crate::caustics`), as the kernels read it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct KernelCaustic {
    /// Grid position, `Q12`: the mean of the photons that landed in its voxel on its face.
    pub position: [i32; 3],
    /// The receiving surface's unit normal, `Q12`, on the side the light arrived from.
    pub normal: [i32; 3],
    /// Radiance per unit albedo, `Q12` in `0..=MAX_CAUSTIC` (4.0): a Lambertian surface of
    /// albedo `kd` there reflects `kd · value`.
    pub value: [i32; 3],
}

/// A triangle as the shadow rays test it ([`crate::shadow_bvh`]): vertices in shadow units.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ShadowTriangle {
    pub a: [i32; 3],
    /// The share of a light crossing the triangle that passes it, `Q12`: 0 for an opaque
    /// material, and for glass in a frame with caustics (its light comes from the caustics).
    pub transmittance: i32,
    pub b: [i32; 3],
    pub c: [i32; 3],
}

/// A node of the shadow rays' bounding volume hierarchy, in depth-first order
/// ([`crate::shadow_bvh`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ShadowNode {
    /// The box of the node's triangles, shadow units, inclusive.
    pub lo: [i32; 3],
    /// The node after this one's subtree: where a ray that misses the box goes on.
    pub skip: u32,
    pub hi: [i32; 3],
    /// A leaf's triangles, `first << 3 | count` (`count` in `1..=4`); 0 for an inner node,
    /// whose first child is the next node.
    pub leaf: u32,
}

/// A point light as the kernels read it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct KernelLight {
    /// Grid position, `Q12`.
    pub position: [i32; 3],
    /// `Q12`. With inverse-square falloff, `color × intensity / (π·voxel²)`: the radiance a
    /// white Lambertian surface facing the light reflects one voxel away from it (so distances
    /// stay in voxels); with the report's, `color × intensity`.
    pub color: [i32; 3],
}
