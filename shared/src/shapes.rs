//! Procedural meshes for the built-in scenes: quads, boxes and spheres.

use glam::{Mat4, Vec3};

use crate::scene::Mesh;

/// A planar quad with corners `a, b, c, d` in counter-clockwise order seen from its front.
pub fn quad(name: &str, corners: [Vec3; 4], material: usize) -> Mesh {
    let n = (corners[1] - corners[0])
        .cross(corners[3] - corners[0])
        .normalize();
    Mesh {
        name: name.into(),
        positions: corners.to_vec(),
        normals: vec![n; 4],
        indices: vec![0, 1, 2, 0, 2, 3],
        material,
    }
}

/// An axis-aligned box of `size` centred at the origin, then moved by `transform`.
/// Faces point outwards; each face has its own four vertices (flat normals).
pub fn cuboid(name: &str, size: Vec3, transform: Mat4, material: usize) -> Mesh {
    let h = size * 0.5;
    let mut mesh = Mesh::empty(name, material);
    // For each face: its outward normal and two tangents u, v with u × v = normal.
    let faces = [
        (Vec3::X, Vec3::NEG_Z, Vec3::Y),
        (Vec3::NEG_X, Vec3::Z, Vec3::Y),
        (Vec3::Y, Vec3::X, Vec3::NEG_Z),
        (Vec3::NEG_Y, Vec3::X, Vec3::Z),
        (Vec3::Z, Vec3::X, Vec3::Y),
        (Vec3::NEG_Z, Vec3::NEG_X, Vec3::Y),
    ];
    for (n, u, v) in faces {
        let base = mesh.positions.len() as u32;
        for (su, sv) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            let p = (n + u * su + v * sv) * h;
            mesh.positions.push(transform.transform_point3(p));
            mesh.normals
                .push(transform.transform_vector3(n).normalize());
        }
        mesh.indices
            .extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
    }
    mesh
}

/// A UV sphere with smooth normals: `rings` latitude bands, `2·rings` longitude segments.
pub fn sphere(name: &str, center: Vec3, radius: f32, rings: u32, material: usize) -> Mesh {
    let segments = rings * 2;
    let mut mesh = Mesh::empty(name, material);
    for i in 0..=rings {
        let theta = std::f32::consts::PI * i as f32 / rings as f32;
        for j in 0..=segments {
            let phi = std::f32::consts::TAU * j as f32 / segments as f32;
            let n = Vec3::new(
                theta.sin() * phi.cos(),
                theta.cos(),
                -theta.sin() * phi.sin(),
            );
            mesh.positions.push(center + n * radius);
            mesh.normals.push(n);
        }
    }
    let row = segments + 1;
    for i in 0..rings {
        for j in 0..segments {
            let a = i * row + j;
            let b = a + row;
            // Skip the zero-area triangles at the poles.
            if i != 0 {
                mesh.indices.extend_from_slice(&[a, b, a + 1]);
            }
            if i != rings - 1 {
                mesh.indices.extend_from_slice(&[a + 1, b, b + 1]);
            }
        }
    }
    mesh
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each triangle's winding must agree with its vertex normals (outward faces).
    fn assert_outward(mesh: &Mesh) {
        for t in mesh.indices.chunks_exact(3) {
            let [a, b, c] = [t[0], t[1], t[2]].map(|i| mesh.positions[i as usize]);
            let n = (b - a).cross(c - a);
            let vn = mesh.normals[t[0] as usize];
            assert!(
                n.dot(vn) > 0.0,
                "{}: triangle {t:?} winds against its normal",
                mesh.name
            );
        }
    }

    #[test]
    fn shapes_wind_with_their_normals() {
        assert_outward(&cuboid("box", Vec3::ONE, Mat4::from_rotation_y(0.3), 0));
        assert_outward(&sphere("ball", Vec3::ZERO, 1.0, 8, 0));
        assert_outward(&quad(
            "floor",
            [
                Vec3::new(-1.0, 0.0, 1.0),
                Vec3::new(1.0, 0.0, 1.0),
                Vec3::new(1.0, 0.0, -1.0),
                Vec3::new(-1.0, 0.0, -1.0),
            ],
            0,
        ));
    }
}
