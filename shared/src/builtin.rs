//! The built-in scenes, generated in code: the project ships no third-party meshes.
//!
//! All share the report's Cornell room: the cube `[-1, 1]³` with a red wall at `x = -1`, a
//! green wall at `x = +1`, white floor, roof and back wall, and no front wall; the camera looks
//! in through the open front.

use glam::{Mat4, Vec3};

use crate::scene::{Camera, Material, Mesh, PointLight, Scene};
use crate::shapes::{cuboid, quad, sphere};

/// Names and one-line descriptions of the built-in scenes, the default first.
pub const BUILTIN_SCENES: [(&str, &str); 5] = [
    (
        "cornell",
        "the Cornell room with two white boxes, an emissive sphere and a point light near the roof",
    ),
    (
        "glossy",
        "the room with a mirror sphere and a rough glossy sphere",
    ),
    (
        "glass",
        "the room with a refractive glass sphere in front of a blue box",
    ),
    (
        "emissive",
        "the room lit only by coloured emissive objects, no point light",
    ),
    (
        "leak",
        "a lit room beside a dark one, split by a wall one voxel thick at 64³: light in the dark room is a leak",
    ),
];

/// The `leak` scene's partition: one voxel of the fitted 64³ volume (the room `[-1, 1]³` with
/// the default 3% margin on each side), centred on `x = 0`.
pub const LEAK_WALL_THICKNESS: f32 = 2.0 * 1.06 / 64.0;

/// The built-in scene called `name`, or `None`.
pub fn builtin_scene(name: &str) -> Option<Scene> {
    let mut b = Builder::room(name);
    match name {
        "cornell" => {
            let white = b.material(Material::diffuse([0.75, 0.75, 0.75]));
            b.tall_box(white);
            b.short_box(white);
            let glow = b.material(Material {
                emissivity: 1.0,
                emissive_color: [1.0, 0.8, 0.5],
                diffuse_color: [1.0, 0.8, 0.5],
                ..Material::default()
            });
            b.sphere("light ball", [0.05, 0.2, 0.35], 0.1, 12, glow);
            b.roof_light(1.6);
        }
        "glossy" => {
            let mirror = b.material(Material::glossy(
                ([0.05, 0.05, 0.05], 1.0),
                ([0.95, 0.95, 0.95], 1.0, 0.0),
            ));
            let rough = b.material(Material::glossy(
                ([0.25, 0.35, 0.8], 0.6),
                ([1.0, 1.0, 1.0], 0.5, 0.45),
            ));
            b.sphere("mirror sphere", [-0.45, -0.6, -0.25], 0.4, 24, mirror);
            b.sphere("glossy sphere", [0.45, -0.6, 0.2], 0.4, 24, rough);
            b.roof_light(1.6);
        }
        "glass" => {
            let glass = b.material(Material {
                transparency: 0.9,
                refractive_index: 1.5,
                ..Material::glossy(([0.9, 0.9, 0.9], 0.2), ([1.0, 1.0, 1.0], 0.3, 0.05))
            });
            let blue = b.material(Material::diffuse([0.2, 0.3, 0.85]));
            b.meshes.push(cuboid(
                "blue box",
                Vec3::new(0.5, 1.0, 0.5),
                Mat4::from_translation(Vec3::new(0.2, -0.5, -0.55)) * Mat4::from_rotation_y(0.4),
                blue,
            ));
            b.sphere("glass sphere", [-0.1, -0.55, 0.2], 0.42, 24, glass);
            b.roof_light(1.6);
        }
        "emissive" => {
            let white = b.material(Material::diffuse([0.75, 0.75, 0.75]));
            b.tall_box(white);
            let emit = |c: [f32; 3]| Material {
                diffuse_color: c,
                emissivity: 1.0,
                emissive_color: c,
                ..Material::default()
            };
            let cyan = b.material(emit([0.2, 0.9, 1.0]));
            let magenta = b.material(emit([1.0, 0.25, 0.8]));
            let yellow = b.material(emit([1.0, 0.9, 0.2]));
            b.sphere("cyan ball", [0.45, -0.7, 0.3], 0.3, 16, cyan);
            b.meshes.push(cuboid(
                "magenta block",
                Vec3::new(0.3, 0.3, 0.3),
                Mat4::from_translation(Vec3::new(-0.5, -0.85, 0.45)) * Mat4::from_rotation_y(0.6),
                magenta,
            ));
            b.sphere("yellow ball", [0.3, 0.55, -0.4], 0.15, 12, yellow);
        }
        "leak" => {
            let white = b.material(Material::diffuse([0.75, 0.75, 0.75]));
            b.meshes.push(cuboid(
                "partition",
                Vec3::new(LEAK_WALL_THICKNESS, 2.0, 2.0),
                Mat4::IDENTITY,
                white,
            ));
            b.lights.push(PointLight {
                position: [-0.5, 0.6, 0.0],
                color: [1.0, 0.95, 0.9],
                intensity: 1.6,
            });
        }
        _ => return None,
    }
    Some(b.finish())
}

/// Assembles a built-in scene around the Cornell room.
struct Builder {
    name: String,
    meshes: Vec<Mesh>,
    materials: Vec<Material>,
    lights: Vec<PointLight>,
}

impl Builder {
    /// Adds a UV sphere (see [`sphere`]).
    fn sphere(&mut self, name: &str, center: [f32; 3], radius: f32, rings: u32, material: usize) {
        self.meshes
            .push(sphere(name, Vec3::from(center), radius, rings, material));
    }

    fn room(name: &str) -> Builder {
        let mut b = Builder {
            name: name.into(),
            meshes: vec![],
            materials: vec![],
            lights: vec![],
        };
        let white = b.material(Material::diffuse([0.75, 0.75, 0.75]));
        let red = b.material(Material::diffuse([0.8, 0.1, 0.08]));
        let green = b.material(Material::diffuse([0.1, 0.7, 0.12]));
        let p = |x: f32, y: f32, z: f32| Vec3::new(x, y, z);
        // Corners counter-clockwise seen from inside the room.
        let walls = [
            (
                "floor",
                [
                    p(-1., -1., 1.),
                    p(1., -1., 1.),
                    p(1., -1., -1.),
                    p(-1., -1., -1.),
                ],
                white,
            ),
            (
                "roof",
                [
                    p(-1., 1., -1.),
                    p(1., 1., -1.),
                    p(1., 1., 1.),
                    p(-1., 1., 1.),
                ],
                white,
            ),
            (
                "back wall",
                [
                    p(-1., -1., -1.),
                    p(1., -1., -1.),
                    p(1., 1., -1.),
                    p(-1., 1., -1.),
                ],
                white,
            ),
            (
                "red wall",
                [
                    p(-1., -1., 1.),
                    p(-1., -1., -1.),
                    p(-1., 1., -1.),
                    p(-1., 1., 1.),
                ],
                red,
            ),
            (
                "green wall",
                [
                    p(1., -1., -1.),
                    p(1., -1., 1.),
                    p(1., 1., 1.),
                    p(1., 1., -1.),
                ],
                green,
            ),
        ];
        for (name, corners, m) in walls {
            b.meshes.push(quad(name, corners, m));
        }
        b
    }

    fn material(&mut self, m: Material) -> usize {
        self.materials.push(m);
        self.materials.len() - 1
    }

    fn tall_box(&mut self, material: usize) {
        self.meshes.push(cuboid(
            "tall box",
            Vec3::new(0.55, 1.2, 0.55),
            Mat4::from_translation(Vec3::new(-0.38, -0.4, -0.35)) * Mat4::from_rotation_y(0.35),
            material,
        ));
    }

    fn short_box(&mut self, material: usize) {
        self.meshes.push(cuboid(
            "short box",
            Vec3::new(0.55, 0.6, 0.55),
            Mat4::from_translation(Vec3::new(0.4, -0.7, 0.3)) * Mat4::from_rotation_y(-0.3),
            material,
        ));
    }

    fn roof_light(&mut self, intensity: f32) {
        self.lights.push(PointLight {
            position: [0.0, 0.8, 0.1],
            color: [1.0, 0.95, 0.9],
            intensity,
        });
    }

    fn finish(self) -> Scene {
        Scene {
            name: self.name,
            meshes: self.meshes,
            materials: self.materials,
            lights: self.lights,
            camera: Camera {
                eye: [0.0, 0.0, 3.9],
                target: [0.0, 0.0, 0.0],
                up: [0.0, 1.0, 0.0],
                fov_deg: 40.0,
                width: 1280,
                height: 720,
            },
            volume: None,
            moving_meshes: vec![],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_scene_is_valid() {
        for (name, _) in BUILTIN_SCENES {
            let scene = builtin_scene(name).unwrap();
            scene.validate().unwrap();
            assert!(scene.triangle_count() > 10, "{name}");
        }
        assert!(builtin_scene("nope").is_none());
    }
}
