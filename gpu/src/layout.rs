//! Kernel inputs as the 32-bit words of WGSL storage-buffer structs (`types.wgsl`): scalars
//! take one word, `vec2` aligns to 2 words, `vec3` aligns to 4 words and takes 3, a struct
//! ends padded to its alignment.

use conetrace_shared::prepare::{
    FrameParams, KernelLight, KernelMaterial, RasterTriangle, VoxelTriangle,
};

use crate::shaders::MAX_LEVELS;

#[derive(Default)]
pub struct Words(pub Vec<u32>);

impl Words {
    fn align(&mut self, words: usize) {
        while !self.0.len().is_multiple_of(words) {
            self.0.push(0);
        }
    }
    fn u32(&mut self, v: u32) {
        self.0.push(v);
    }
    fn i32(&mut self, v: i32) {
        self.0.push(v as u32);
    }
    fn vec2(&mut self, v: [i32; 2]) {
        self.align(2);
        v.iter().for_each(|&c| self.i32(c));
    }
    fn vec3(&mut self, v: [i32; 3]) {
        self.align(4);
        v.iter().for_each(|&c| self.i32(c));
    }
    /// Ends a struct whose largest member alignment is `words`.
    fn end(&mut self, words: usize) {
        self.align(words);
    }
}

/// `FrameParams` plus the light count and each mip level's word offset in the grid buffer.
pub fn params(p: &FrameParams, light_count: u32, level_offsets: &[u32]) -> Vec<u32> {
    let mut w = Words::default();
    for v in [
        p.resolution,
        p.levels,
        p.coord_bits,
        p.width,
        p.height,
        p.flags,
    ] {
        w.u32(v);
    }
    for v in [
        p.attenuation_k,
        p.ambient,
        p.indirect_diffuse_strength,
        p.indirect_specular_strength,
        p.cone_start,
        p.cone_step,
        p.cone_max_distance,
        p.diffuse_aperture,
        p.shadow_aperture,
    ] {
        w.i32(v);
    }
    w.u32(light_count);
    for v in [p.eye, p.forward, p.right, p.up, p.background] {
        w.vec3(v);
    }
    for d in p.diffuse_dirs {
        w.vec3(d);
    }
    w.align(4);
    for v in p.diffuse_weights {
        w.i32(v);
    }
    for l in 0..MAX_LEVELS {
        w.u32(level_offsets.get(l).copied().unwrap_or(0));
    }
    w.end(4);
    w.0
}

pub fn voxel_triangles(tris: &[VoxelTriangle]) -> Vec<u32> {
    let mut w = Words::default();
    for t in tris {
        t.v.iter().for_each(|&v| w.vec3(v));
        w.vec3(t.normal);
        w.u32(t.axis);
        w.vec2(t.depth_slope);
        w.u32(t.material);
        w.end(4);
    }
    w.0
}

pub fn raster_triangles(tris: &[RasterTriangle]) -> Vec<u32> {
    let mut w = Words::default();
    for t in tris {
        t.xy.iter().for_each(|&v| w.vec2(v));
        w.u32(t.material);
        w.vec3(t.depth);
        w.vec3(t.inv_w);
        t.position.iter().for_each(|&v| w.vec3(v));
        t.normal.iter().for_each(|&v| w.vec3(v));
        w.end(4);
    }
    w.0
}

pub fn materials(ms: &[KernelMaterial]) -> Vec<u32> {
    let mut w = Words::default();
    for m in ms {
        for v in [m.diffuse, m.specular, m.emission, m.refraction_tint] {
            w.vec3(v);
        }
        w.i32(m.transparency);
        w.u32(m.opacity8);
        w.i32(m.eta);
        w.u32(m.specular_exponent);
        w.i32(m.specular_aperture);
        w.end(4);
    }
    w.0
}

/// The lights; one zeroed light when there are none (bindings cannot be empty).
pub fn lights(ls: &[KernelLight]) -> Vec<u32> {
    let mut w = Words::default();
    for l in ls {
        w.vec3(l.position);
        w.vec3(l.color);
        w.end(4);
    }
    if ls.is_empty() {
        w.0 = vec![0; 8];
    }
    w.0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Struct sizes in words as WGSL lays them out (see `types.wgsl`).
    #[test]
    fn struct_sizes_match_wgsl() {
        let vt = VoxelTriangle {
            v: [[0; 3]; 3],
            normal: [0; 3],
            axis: 0,
            depth_slope: [0; 2],
            material: 0,
        };
        assert_eq!(voxel_triangles(&[vt]).len(), 80 / 4);
        let rt = RasterTriangle {
            xy: [[0; 2]; 3],
            depth: [0; 3],
            inv_w: [0; 3],
            position: [[0; 3]; 3],
            normal: [[0; 3]; 3],
            material: 0,
        };
        assert_eq!(raster_triangles(&[rt]).len(), 160 / 4);
        assert_eq!(lights(&[]).len(), 32 / 4);
    }
}
