//! The scene exporter: OBJ + MTL + `camera.json` in world units, so that other renderers can
//! render exactly the same scene (and their images serve as `--truth`).

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, Result};
use serde::Serialize;

use conetrace_shared::material::specular_exponent;
use conetrace_shared::Scene;

use crate::output::write_atomic;

/// Writes the scene as `scene.obj` + `scene.mtl` + `camera.json` in world units.
pub fn export_scene(scene: &Scene, dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let mut mtl = String::from("# conetrace export: the MTL mapping of the README, inverted\n");
    for (i, m) in scene.materials.iter().enumerate() {
        let kd = m.diffuse_color.map(|c| c * m.diffuse_reflectivity);
        let ks = m.specular_color.map(|c| c * m.specular_reflectivity);
        let ke = m.emissive_color.map(|c| c * m.emissivity);
        let ns = if m.specular_diffusion > 0.0 {
            specular_exponent(m.specular_diffusion) as f32
        } else {
            100_000.0
        };
        let _ = writeln!(
            mtl,
            "newmtl material{i}\nKd {} {} {}\nKs {} {} {}\nNs {ns}\nKe {} {} {}\nd {}\nNi {}\n",
            kd[0],
            kd[1],
            kd[2],
            ks[0],
            ks[1],
            ks[2],
            ke[0],
            ke[1],
            ke[2],
            1.0 - m.transparency,
            m.refractive_index
        );
    }
    let mut obj = String::from("# conetrace export\nmtllib scene.mtl\n");
    let mut base = 1;
    for mesh in &scene.meshes {
        let _ = writeln!(
            obj,
            "o {}\nusemtl material{}",
            mesh.name.replace(char::is_whitespace, "_"),
            mesh.material
        );
        for p in &mesh.positions {
            let _ = writeln!(obj, "v {} {} {}", p.x, p.y, p.z);
        }
        for n in &mesh.normals {
            let _ = writeln!(obj, "vn {} {} {}", n.x, n.y, n.z);
        }
        for t in mesh.indices.chunks_exact(3) {
            let [a, b, c] = [t[0], t[1], t[2]].map(|i| i as usize + base);
            let _ = writeln!(obj, "f {a}//{a} {b}//{b} {c}//{c}");
        }
        base += mesh.positions.len();
    }
    #[derive(Serialize)]
    struct LightJson {
        position: [f32; 3],
        /// Radiant intensity, RGB.
        intensity: [f32; 3],
    }
    #[derive(Serialize)]
    struct CameraJson {
        eye: [f32; 3],
        target: [f32; 3],
        up: [f32; 3],
        /// The full vertical angle, degrees.
        vfov_deg: f32,
        width: u32,
        height: u32,
        point_lights: Vec<LightJson>,
    }
    let c = &scene.camera;
    let camera = CameraJson {
        eye: c.eye,
        target: c.target,
        up: c.up,
        vfov_deg: c.fov_deg,
        width: c.width,
        height: c.height,
        point_lights: scene
            .lights
            .iter()
            .map(|l| LightJson {
                position: l.position,
                intensity: l.color.map(|v| v * l.intensity),
            })
            .collect(),
    };
    write_atomic(&dir.join("scene.obj"), obj.as_bytes())?;
    write_atomic(&dir.join("scene.mtl"), mtl.as_bytes())?;
    write_atomic(
        &dir.join("camera.json"),
        serde_json::to_string_pretty(&camera)?.as_bytes(),
    )?;
    Ok(())
}
