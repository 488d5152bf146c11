//! A check of a scene's normals against how VCT lights its voxels. A voxel fragment takes
//! light only on the side its triangle's normal faces (so that a wall one voxel thick, whose two
//! faces share voxels, is lit on one side only), where the path tracer and the pixels' shading
//! light both sides. A mesh that encloses the camera with its normals facing out (a room built
//! from an outward-facing cube) therefore keeps dark voxels: no indirect light, black
//! refractions, nothing like the truth. This finds such meshes, for a warning with the scene
//! file's own when a command loads the scene (not once per frame).

use glam::Vec3;

use crate::scene::Scene;

/// The names of the meshes whose bounding box holds the camera and nine in ten of whose
/// triangles face away from it (vertex normals summed per triangle): rooms with their normals
/// out.
pub fn enclosing_meshes_facing_out(scene: &Scene) -> Vec<String> {
    let eye = Vec3::from(scene.camera.eye);
    let mut out = Vec::new();
    for mesh in &scene.meshes {
        let (lo, hi) = mesh.positions.iter().fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(lo, hi), p| (lo.min(*p), hi.max(*p)),
        );
        if !(eye.cmpgt(lo).all() && eye.cmplt(hi).all()) {
            continue;
        }
        let (mut away, mut total) = (0usize, 0usize);
        for t in mesh.indices.chunks_exact(3) {
            let i = [t[0], t[1], t[2]].map(|i| i as usize);
            let normal = mesh.normals[i[0]] + mesh.normals[i[1]] + mesh.normals[i[2]];
            let centre = (mesh.positions[i[0]] + mesh.positions[i[1]] + mesh.positions[i[2]]) / 3.0;
            total += 1;
            if normal.dot(eye - centre) < 0.0 {
                away += 1;
            }
        }
        if total > 0 && away * 10 >= total * 9 {
            out.push(mesh.name.clone());
        }
    }
    out
}

/// The warning for each mesh [`enclosing_meshes_facing_out`] finds.
pub fn facing_out_warnings(scene: &Scene) -> Vec<String> {
    enclosing_meshes_facing_out(scene)
        .into_iter()
        .map(|name| {
            format!(
                "mesh `{name}` surrounds the camera with its normals facing out: VCT lights a voxel only on the side its triangle's normal faces, so this mesh's voxels stay dark (no indirect light, black refractions) while the path tracer lights it; flip its normals and winding"
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builtin::{builtin_scene, BUILTIN_SCENES};
    use crate::shapes::cuboid;
    use glam::Mat4;

    /// A camera inside an outward-facing cube is found; the built-in rooms (normals in) and a
    /// cube seen from outside are not.
    #[test]
    fn an_outward_room_around_the_camera_is_found() {
        for (name, _) in BUILTIN_SCENES {
            assert!(
                enclosing_meshes_facing_out(&builtin_scene(name).unwrap()).is_empty(),
                "{name}"
            );
        }
        let mut scene = builtin_scene("cornell").unwrap();
        scene.meshes = vec![cuboid("room", Vec3::splat(4.0), Mat4::IDENTITY, 0)];
        scene.camera.eye = [0.0, 0.0, 1.0];
        assert_eq!(
            enclosing_meshes_facing_out(&scene),
            vec!["room".to_string()]
        );
        scene.camera.eye = [0.0, 0.0, 3.0];
        assert!(enclosing_meshes_facing_out(&scene).is_empty());
    }
}
