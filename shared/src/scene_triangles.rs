//! The scene's triangles as the floating-point tracers read them, the path tracer and the
//! caustics' photons alike: vertices, vertex normals, the winding's unit normal, area and
//! material, built once in one place so that both tracers see and orient the same surfaces.
//! Triangles of zero or non-finite area are left out.

use glam::Vec3;

use crate::scene::Scene;

/// One triangle of the scene, in world units.
#[derive(Clone, Copy, Debug)]
pub struct SceneTriangle {
    pub vertices: [Vec3; 3],
    pub normals: [Vec3; 3],
    /// The unit normal of the winding.
    pub normal: Vec3,
    pub area: f32,
    pub material: usize,
}

impl SceneTriangle {
    /// The winding's normal turned to the side its vertex normals face: the side that is lit
    /// (`prepare` orients the voxel triangles' lighting normal the same way).
    pub fn facing_normal(&self) -> Vec3 {
        let side = self.normals[0] + self.normals[1] + self.normals[2];
        if self.normal.dot(side) < 0.0 {
            -self.normal
        } else {
            self.normal
        }
    }
}

/// Every triangle of every mesh, in the scene's order, less those of zero or non-finite area.
pub fn scene_triangles(scene: &Scene) -> Vec<SceneTriangle> {
    let mut triangles = Vec::new();
    for mesh in &scene.meshes {
        for t in mesh.indices.chunks_exact(3) {
            let idx = [t[0], t[1], t[2]].map(|i| i as usize);
            let vertices = idx.map(|i| mesh.positions[i]);
            let cross = (vertices[1] - vertices[0]).cross(vertices[2] - vertices[0]);
            if cross.length_squared() == 0.0 || !cross.is_finite() {
                continue;
            }
            triangles.push(SceneTriangle {
                vertices,
                normals: idx.map(|i| mesh.normals[i]),
                normal: cross.normalize(),
                area: 0.5 * cross.length(),
                material: mesh.material,
            });
        }
    }
    triangles
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builtin::builtin_scene;

    /// A zero-area triangle is left out; the rest keep their order, area and lit side.
    #[test]
    fn degenerate_triangles_are_left_out() {
        let mut scene = builtin_scene("cornell").unwrap();
        let all: usize = scene.meshes.iter().map(|m| m.indices.len() / 3).sum();
        let mesh = &mut scene.meshes[0];
        let first = mesh.indices[0];
        mesh.indices.extend([first, first, first]);
        let triangles = scene_triangles(&scene);
        assert_eq!(triangles.len(), all);
        for t in &triangles {
            let [a, b, c] = t.vertices;
            assert!((t.area - 0.5 * (b - a).cross(c - a).length()).abs() <= 1e-6 * t.area.max(1.0));
            assert!(
                t.facing_normal()
                    .dot(t.normals[0] + t.normals[1] + t.normals[2])
                    >= 0.0
            );
        }
    }
}
