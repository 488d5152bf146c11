//! Where a scene file's object sits: scale, then rotation (degrees about X, then Y, then Z),
//! then translation. Scene files place each object once; animations place it again per frame.

use glam::{EulerRot, Mat4, Quat, Vec3};

use crate::scene::Mesh;

/// An object's transform as the scene file writes it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    pub translate: Vec3,
    pub rotate_deg: Vec3,
    pub scale: Vec3,
}

impl Placement {
    pub fn matrix(&self) -> Mat4 {
        let r = self.rotate_deg.to_array().map(f32::to_radians);
        Mat4::from_scale_rotation_translation(
            self.scale,
            Quat::from_euler(EulerRot::XYZ, r[0], r[1], r[2]),
            self.translate,
        )
    }

    /// Checks what a transform needs: finite parts and a scale with no zero axis; the error
    /// says which field is wrong.
    pub fn check(&self) -> Result<(), String> {
        if !self.scale.is_finite() || self.scale.abs().min_element() == 0.0 {
            return Err(format!(
                "`scale` must be finite and non-zero, got {:?}",
                self.scale.to_array()
            ));
        }
        for (field, v) in [
            ("translate", self.translate),
            ("rotate_deg", self.rotate_deg),
        ] {
            if !v.is_finite() {
                return Err(format!("`{field}` must be finite, got {:?}", v.to_array()));
            }
        }
        Ok(())
    }

    /// `mesh` (in object space) moved into the world, with its normals; an error when a
    /// vertex leaves `f32`'s range.
    pub fn place(&self, mesh: &Mesh) -> Result<Mesh, String> {
        let transform = self.matrix();
        let normal_matrix = transform.inverse().transpose();
        let positions: Vec<Vec3> = mesh
            .positions
            .iter()
            .map(|&p| transform.transform_point3(p))
            .collect();
        if let Some(k) = positions.iter().position(|p| !p.is_finite()) {
            return Err(format!(
                "the transform takes vertex {k} of `{}` from {:?} to {:?}: `scale` or \
                 `translate` is too large for f32",
                mesh.name, mesh.positions[k], positions[k]
            ));
        }
        Ok(Mesh {
            positions,
            normals: mesh
                .normals
                .iter()
                .map(|&n| normal_matrix.transform_vector3(n).normalize_or(Vec3::Y))
                .collect(),
            ..mesh.clone()
        })
    }
}

impl Default for Placement {
    fn default() -> Self {
        Placement {
            translate: Vec3::ZERO,
            rotate_deg: Vec3::ZERO,
            scale: Vec3::ONE,
        }
    }
}

/// `scale` as the file writes it: one number, or one per axis.
#[derive(Clone, Debug, serde::Deserialize)]
#[serde(untagged)]
pub enum Scale {
    Uniform(f32),
    /// Checked to hold three numbers by [`Scale::to_vec3`].
    PerAxis(Vec<f32>),
}

impl Scale {
    pub fn to_vec3(&self) -> Result<Vec3, String> {
        match self {
            Scale::Uniform(s) => Ok(Vec3::splat(*s)),
            Scale::PerAxis(s) => <[f32; 3]>::try_from(s.as_slice())
                .map(Vec3::from)
                .map_err(|_| format!("`scale` takes one number or 3, got {}: {s:?}", s.len())),
        }
    }
}
