//! The camera, for rasterization (clipping to the view frustum, projection to snapped screen
//! coordinates, depth) and for the kernels (eye and view vectors in grid `Q12`).

use glam::{DVec3, Vec3};

use crate::clip::{clip_polygon, fan};
use crate::fixed::{to_q12, ONE_Q15};
use crate::scene::{Scene, Volume};
use crate::snap::{grid_q12, to_q12_unit};
use crate::types::{RasterTriangle, DEPTH_BITS, SUBPIXEL_BITS};

/// The camera, expressed for rasterization (view space) and for the kernels (grid `Q12`).
pub struct CameraFrame {
    eye_world: DVec3,
    right_world: DVec3,
    up_world: DVec3,
    forward_world: DVec3,
    tan_x: f64,
    tan_y: f64,
    near: f64,
    width: f64,
    height: f64,
    pub eye: [i32; 3],
    pub forward: [i32; 3],
    pub right: [i32; 3],
    pub up: [i32; 3],
}

/// A vertex while it is clipped: view-space position, world position, normal.
#[derive(Clone, Copy)]
struct ClipVertex {
    view: DVec3,
    world: DVec3,
    normal: DVec3,
}

impl CameraFrame {
    pub fn new(scene: &Scene, volume: &Volume) -> CameraFrame {
        let c = &scene.camera;
        let eye = Vec3::from(c.eye).as_dvec3();
        let forward = (Vec3::from(c.target).as_dvec3() - eye).normalize();
        let right = forward.cross(Vec3::from(c.up).as_dvec3()).normalize();
        let up = right.cross(forward);
        let tan_y = (0.5 * (c.fov_deg as f64).to_radians()).tan();
        let tan_x = tan_y * c.width as f64 / c.height as f64;
        let eye_grid = volume
            .to_grid(eye.as_vec3())
            .clamp(DVec3::splat(-65536.0), DVec3::splat(65536.0));
        CameraFrame {
            eye_world: eye,
            right_world: right,
            up_world: up,
            forward_world: forward,
            tan_x,
            tan_y,
            // A thousandth of the volume: far below any surface of interest.
            near: volume.size as f64 * 1e-3,
            width: c.width as f64,
            height: c.height as f64,
            eye: eye_grid.to_array().map(to_q12),
            forward: forward.to_array().map(to_q12),
            right: (right * tan_x).to_array().map(to_q12),
            up: (up * tan_y).to_array().map(to_q12),
        }
    }

    /// Clips one triangle to the frustum and appends its rasterizable pieces.
    pub fn push_raster_triangles(
        &self,
        out: &mut Vec<RasterTriangle>,
        volume: &Volume,
        p: [Vec3; 3],
        n: [Vec3; 3],
        material: u32,
    ) {
        let mut poly: Vec<ClipVertex> = (0..3)
            .map(|i| {
                let world = p[i].as_dvec3();
                let d = world - self.eye_world;
                ClipVertex {
                    view: DVec3::new(
                        d.dot(self.right_world),
                        d.dot(self.up_world),
                        d.dot(self.forward_world),
                    ),
                    world,
                    normal: n[i].as_dvec3(),
                }
            })
            .collect();
        let lerp = |a: &ClipVertex, b: &ClipVertex, t: f64| ClipVertex {
            view: a.view + (b.view - a.view) * t,
            world: a.world + (b.world - a.world) * t,
            normal: a.normal + (b.normal - a.normal) * t,
        };
        let (tx, ty, near) = (self.tan_x, self.tan_y, self.near);
        poly = clip_polygon(&poly, |v| v.view.z - near, lerp);
        poly = clip_polygon(&poly, |v| v.view.z * tx - v.view.x, lerp);
        poly = clip_polygon(&poly, |v| v.view.z * tx + v.view.x, lerp);
        poly = clip_polygon(&poly, |v| v.view.z * ty - v.view.y, lerp);
        poly = clip_polygon(&poly, |v| v.view.z * ty + v.view.y, lerp);
        let sub = (1u32 << SUBPIXEL_BITS) as f64;
        for [a, b, c] in fan(&poly) {
            let mut tri = [poly[a], poly[b], poly[c]];
            let xy = |v: &ClipVertex| {
                let sx = (v.view.x / (v.view.z * tx) + 1.0) * 0.5 * self.width;
                let sy = (1.0 - v.view.y / (v.view.z * ty)) * 0.5 * self.height;
                [
                    (sx * sub).round().clamp(0.0, self.width * sub) as i32,
                    (sy * sub).round().clamp(0.0, self.height * sub) as i32,
                ]
            };
            let mut s = tri.each_ref().map(xy);
            let area = (s[1][0] - s[0][0]) as i64 * (s[2][1] - s[0][1]) as i64
                - (s[1][1] - s[0][1]) as i64 * (s[2][0] - s[0][0]) as i64;
            if area == 0 {
                continue;
            }
            if area < 0 {
                tri.swap(1, 2);
                s.swap(1, 2);
            }
            let inv_w = tri.map(|v| near / v.view.z);
            let max_inv_w = inv_w.iter().cloned().fold(0.0, f64::max);
            out.push(RasterTriangle {
                xy: s,
                depth: inv_w.map(|iw| {
                    ((1.0 - iw) * (1u32 << DEPTH_BITS) as f64)
                        .round()
                        .clamp(0.0, ((1u32 << DEPTH_BITS) - 1) as f64) as i32
                }),
                inv_w: inv_w.map(|iw| ((iw / max_inv_w) * ONE_Q15 as f64).round().max(1.0) as i32),
                position: tri.map(|v| grid_q12(volume, v.world.as_vec3())),
                normal: tri.map(|v| to_q12_unit(v.normal.as_vec3())),
                material,
            });
        }
    }
}
