//! The kernel inputs as WGSL lays them out in storage buffers (`gpu/shader/types.wgsl`): one
//! `#[repr(C)]` struct per WGSL struct, fields in the same order under the same names, and
//! explicit padding where WGSL aligns (`vec3<i32>` and arrays of it to 16 bytes, a struct's
//! size to its alignment). Every field is 4-byte aligned, so `repr(C)` adds no padding of its
//! own and `bytemuck` can check each struct is plain bytes. The test compares every offset
//! and size with naga's layout of the WGSL.

use bytemuck::{Pod, Zeroable};

use conetrace_shared::blend_normals::{blended_texels, MAX_BLEND_NORMALS};
use conetrace_shared::types::{
    FrameParams, KernelCaustic, KernelLight, KernelMaterial, RasterTriangle, ShadowNode,
    ShadowTriangle, VoxelTriangle,
};

use crate::shaders::MAX_LEVELS;

/// A `vec3<i32>` followed by another 16-byte-aligned member (or in an array): 16 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct Vec3Padded {
    pub v: [i32; 3],
    pub _pad: u32,
}

fn padded(v: [i32; 3]) -> Vec3Padded {
    Vec3Padded { v, _pad: 0 }
}

/// `FrameParams` in WGSL: the shared parameters plus the light count, the word offset of
/// each mip level in the grid buffer and of each level's footprint bits (`footprints.wgsl`),
/// and the blended normals (`Prepared::blend_normals`) with where their blended levels lie
/// in the grid buffers (`blend_levels` in `shade.wgsl`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct GpuFrameParams {
    pub resolution: u32,
    pub levels: u32,
    pub coord_bits: u32,
    pub width: u32,
    pub height: u32,
    pub flags: u32,
    pub attenuation_k: i32,
    pub ambient: i32,
    pub indirect_diffuse_strength: i32,
    pub indirect_specular_strength: i32,
    pub cone_start: i32,
    pub cone_step: i32,
    pub cone_max_distance: i32,
    pub diffuse_aperture: i32,
    pub shadow_aperture: i32,
    pub light_count: u32,
    pub eye: Vec3Padded,
    pub forward: Vec3Padded,
    pub right: Vec3Padded,
    pub up: Vec3Padded,
    pub background: Vec3Padded,
    pub diffuse_dirs: [Vec3Padded; conetrace_shared::types::DIFFUSE_CONES],
    pub diffuse_weights: [i32; conetrace_shared::types::DIFFUSE_CONES],
    pub level_offsets: [u32; MAX_LEVELS],
    pub samples_per_pixel: u32,
    pub diffuse_level_cap: i32,
    pub footprint_offsets: [u32; MAX_LEVELS + 1],
    pub blend_count: u32,
    pub blend_stride: u32,
    pub _pad: [u32; 2],
    pub blend_normals: [Vec3Padded; MAX_BLEND_NORMALS],
}

impl GpuFrameParams {
    pub fn new(
        p: &FrameParams,
        light_count: u32,
        (level_offsets, footprint_offsets): (&[u32], &[u32]),
        blend_normals: &[[i32; 3]],
    ) -> Self {
        let mut normals = [padded([0; 3]); MAX_BLEND_NORMALS];
        for (slot, &n) in normals.iter_mut().zip(blend_normals) {
            *slot = padded(n);
        }
        let mut offsets = [0; MAX_LEVELS];
        offsets[..level_offsets.len()].copy_from_slice(level_offsets);
        let mut footprints = [0; MAX_LEVELS + 1];
        footprints[..footprint_offsets.len()].copy_from_slice(footprint_offsets);
        GpuFrameParams {
            resolution: p.resolution,
            levels: p.levels,
            coord_bits: p.coord_bits,
            width: p.width,
            height: p.height,
            flags: p.flags,
            attenuation_k: p.attenuation_k,
            ambient: p.ambient,
            indirect_diffuse_strength: p.indirect_diffuse_strength,
            indirect_specular_strength: p.indirect_specular_strength,
            cone_start: p.cone_start,
            cone_step: p.cone_step,
            cone_max_distance: p.cone_max_distance,
            diffuse_aperture: p.diffuse_aperture,
            shadow_aperture: p.shadow_aperture,
            light_count,
            eye: padded(p.eye),
            forward: padded(p.forward),
            right: padded(p.right),
            up: padded(p.up),
            background: padded(p.background),
            diffuse_dirs: p.diffuse_dirs.map(padded),
            diffuse_weights: p.diffuse_weights,
            level_offsets: offsets,
            samples_per_pixel: p.samples_per_pixel,
            diffuse_level_cap: p.diffuse_level_cap,
            footprint_offsets: footprints,
            blend_count: blend_normals.len() as u32,
            blend_stride: blended_texels(p) as u32,
            _pad: [0; 2],
            blend_normals: normals,
        }
    }
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct GpuVoxelTriangle {
    pub v: [Vec3Padded; 3],
    /// `axis` fills the 4 bytes after the `vec3`.
    pub normal: [i32; 3],
    pub axis: u32,
    pub depth_slope: [i32; 2],
    pub material: u32,
    pub _pad: u32,
}

impl From<&VoxelTriangle> for GpuVoxelTriangle {
    fn from(t: &VoxelTriangle) -> Self {
        GpuVoxelTriangle {
            v: t.v.map(padded),
            normal: t.normal,
            axis: t.axis,
            depth_slope: t.depth_slope,
            material: t.material,
            _pad: 0,
        }
    }
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct GpuRasterTriangle {
    pub xy: [[i32; 2]; 3],
    pub material: u32,
    pub _pad: u32,
    pub depth: Vec3Padded,
    pub inv_w: Vec3Padded,
    pub position: [Vec3Padded; 3],
    pub normal: [Vec3Padded; 3],
}

impl From<&RasterTriangle> for GpuRasterTriangle {
    fn from(t: &RasterTriangle) -> Self {
        GpuRasterTriangle {
            xy: t.xy,
            material: t.material,
            _pad: 0,
            depth: padded(t.depth),
            inv_w: padded(t.inv_w),
            position: t.position.map(padded),
            normal: t.normal.map(padded),
        }
    }
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct GpuMaterial {
    pub diffuse: Vec3Padded,
    /// `specular_norm` fills the 4 bytes after the `vec3`.
    pub specular: [i32; 3],
    pub specular_norm: i32,
    pub emission: Vec3Padded,
    /// `transparency` fills the 4 bytes after the `vec3`.
    pub refraction_tint: [i32; 3],
    pub transparency: i32,
    pub opacity8: u32,
    pub eta: i32,
    pub specular_exponent: u32,
    pub specular_aperture: i32,
    pub eta_exit: i32,
    pub coverage8: u32,
    pub _pad: [u32; 2],
    pub voxel_albedo: Vec3Padded,
}

impl From<&KernelMaterial> for GpuMaterial {
    fn from(m: &KernelMaterial) -> Self {
        GpuMaterial {
            diffuse: padded(m.diffuse),
            specular: m.specular,
            specular_norm: m.specular_norm,
            emission: padded(m.emission),
            refraction_tint: m.refraction_tint,
            transparency: m.transparency,
            opacity8: m.opacity8,
            eta: m.eta,
            specular_exponent: m.specular_exponent,
            specular_aperture: m.specular_aperture,
            eta_exit: m.eta_exit,
            coverage8: m.coverage8,
            _pad: [0; 2],
            voxel_albedo: padded(m.voxel_albedo),
        }
    }
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct GpuLight {
    pub position: Vec3Padded,
    pub color: [i32; 3],
    pub _pad: u32,
}

impl From<&KernelLight> for GpuLight {
    fn from(l: &KernelLight) -> Self {
        GpuLight {
            position: padded(l.position),
            color: l.color,
            _pad: 0,
        }
    }
}

/// `KernelCaustic`: one sample of the light through glass.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct GpuCaustic {
    pub position: Vec3Padded,
    pub normal: Vec3Padded,
    pub value: Vec3Padded,
}

impl From<&KernelCaustic> for GpuCaustic {
    fn from(c: &KernelCaustic) -> Self {
        GpuCaustic {
            position: padded(c.position),
            normal: padded(c.normal),
            value: padded(c.value),
        }
    }
}

/// `ShadowTriangle`: a triangle the shadow rays test.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct GpuShadowTriangle {
    pub a: [i32; 3],
    pub transmittance: i32,
    pub b: Vec3Padded,
    pub c: Vec3Padded,
}

impl From<&ShadowTriangle> for GpuShadowTriangle {
    fn from(t: &ShadowTriangle) -> Self {
        GpuShadowTriangle {
            a: t.a,
            transmittance: t.transmittance,
            b: padded(t.b),
            c: padded(t.c),
        }
    }
}

/// `ShadowNode`: a node of the shadow rays' hierarchy.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct GpuShadowNode {
    pub lo: [i32; 3],
    pub skip: u32,
    pub hi: [i32; 3],
    pub leaf: u32,
}

impl From<&ShadowNode> for GpuShadowNode {
    fn from(n: &ShadowNode) -> Self {
        GpuShadowNode {
            lo: n.lo,
            skip: n.skip,
            hi: n.hi,
            leaf: n.leaf,
        }
    }
}

/// `GPixel`: one G-buffer entry as the visibility stage writes it.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct GpuPixel {
    pub position: [i32; 3],
    pub material: u32,
    pub normal: [i32; 3],
    pub triangle: u32,
}

/// `JobIndex`, a uniform: which copy of a pass runs (a mips pass's child level, an inject
/// pass's bounce). Uniform bindings are padded to 16 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct GpuJobIndex {
    pub index: u32,
    pub _pad: [u32; 3],
}

/// `PixelSample`, a uniform: the sample the visibility and shade passes of one sample of a
/// frame work on (see `conetrace_shared::samples`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct GpuPixelSample {
    pub point: [i32; 2],
    pub index: u32,
    pub _pad: u32,
}

/// The array of a storage binding, with one zeroed element when `items` is empty (a binding
/// cannot be empty).
pub fn array<'a, T: 'a, G: Pod + From<&'a T>>(items: &'a [T]) -> Vec<G> {
    if items.is_empty() {
        vec![G::zeroed()]
    } else {
        items.iter().map(G::from).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shaders::parse;
    use conetrace_shared::Stage;
    use std::mem::{offset_of, size_of};

    /// A Rust struct as (WGSL name, size, named fields with offsets); `_pad` fields are left
    /// out, since WGSL's padding is implicit.
    macro_rules! layout {
        ($wgsl:literal, $t:ty { $($field:ident),* $(,)? }) => {
            ($wgsl, size_of::<$t>(), vec![$((stringify!($field), offset_of!($t, $field))),*])
        };
    }

    /// Every struct's size and every field's name, order and offset, as naga lays out the
    /// WGSL (`gpu/shader/types.wgsl`).
    #[test]
    fn layouts_match_naga() {
        let ours = [
            layout!(
                "FrameParams",
                GpuFrameParams {
                    resolution,
                    levels,
                    coord_bits,
                    width,
                    height,
                    flags,
                    attenuation_k,
                    ambient,
                    indirect_diffuse_strength,
                    indirect_specular_strength,
                    cone_start,
                    cone_step,
                    cone_max_distance,
                    diffuse_aperture,
                    shadow_aperture,
                    light_count,
                    eye,
                    forward,
                    right,
                    up,
                    background,
                    diffuse_dirs,
                    diffuse_weights,
                    level_offsets,
                    samples_per_pixel,
                    diffuse_level_cap,
                    footprint_offsets,
                    blend_count,
                    blend_stride,
                    blend_normals,
                }
            ),
            layout!(
                "VoxelTriangle",
                GpuVoxelTriangle {
                    v,
                    normal,
                    axis,
                    depth_slope,
                    material
                }
            ),
            layout!(
                "RasterTriangle",
                GpuRasterTriangle {
                    xy,
                    material,
                    depth,
                    inv_w,
                    position,
                    normal,
                }
            ),
            layout!(
                "KernelMaterial",
                GpuMaterial {
                    diffuse,
                    specular,
                    specular_norm,
                    emission,
                    refraction_tint,
                    transparency,
                    opacity8,
                    eta,
                    specular_exponent,
                    specular_aperture,
                    eta_exit,
                    coverage8,
                    voxel_albedo,
                }
            ),
            layout!("KernelLight", GpuLight { position, color }),
            layout!(
                "KernelCaustic",
                GpuCaustic {
                    position,
                    normal,
                    value
                }
            ),
            layout!(
                "ShadowTriangle",
                GpuShadowTriangle {
                    a,
                    transmittance,
                    b,
                    c
                }
            ),
            layout!("ShadowNode", GpuShadowNode { lo, skip, hi, leaf }),
            layout!(
                "GPixel",
                GpuPixel {
                    position,
                    material,
                    normal,
                    triangle
                }
            ),
            layout!("JobIndex", GpuJobIndex { index }),
            layout!("PixelSample", GpuPixelSample { point, index }),
        ];
        let mut seen = Vec::new();
        for stage in Stage::ALL {
            let module = parse(stage).unwrap();
            for (_, ty) in module.types.iter() {
                let naga::TypeInner::Struct { members, span } = &ty.inner else {
                    continue;
                };
                let Some((name, size, fields)) =
                    ours.iter().find(|(n, _, _)| Some(*n) == ty.name.as_deref())
                else {
                    continue;
                };
                let naga_fields: Vec<(&str, usize)> = members
                    .iter()
                    .map(|m| (m.name.as_deref().unwrap_or(""), m.offset as usize))
                    .collect();
                assert_eq!(&naga_fields, fields, "{name} in the {stage} module");
                // Uniforms bind whole 16-byte blocks; storage structs are exactly the span.
                let expected = if ["JobIndex", "PixelSample"].contains(name) {
                    16
                } else {
                    *span as usize
                };
                assert_eq!(*size, expected, "size of {name} in the {stage} module");
                seen.push(*name);
            }
        }
        for (name, _, _) in &ours {
            assert!(seen.contains(name), "no WGSL module declares {name}");
        }
    }
}
