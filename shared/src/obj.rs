//! Wavefront OBJ and MTL loading through `tobj`, with errors that name the file and line.
//!
//! MTL mapping (also in the README):
//!
//! | MTL | material field |
//! |---|---|
//! | `Kd` | `diffuse_color` (`diffuse_reflectivity` 1) |
//! | `Ks` | `specular_color`; `specular_reflectivity` 1 when `Ks` is non-zero, else 0 |
//! | `Ns` | `specular_diffusion = sqrt(2 / (Ns + 2))`, the Beckmann roughness of a Phong exponent |
//! | `Ke` | `emissivity = max(Ke)` (at most 8), `emissive_color = Ke / max(Ke)` |
//! | `d` / `Tr` | `transparency = 1 - d`, or `Tr` itself |
//! | `Ni` | `refractive_index` (clamped to 1..=4) |

use std::io::BufReader;
use std::path::{Path, PathBuf};

use glam::Vec3;

use crate::error::SceneError;
use crate::scene::{vertex_normals, Material, Mesh};

/// Meshes and materials of one OBJ file; each mesh's `material` indexes `materials`.
pub struct ObjContents {
    pub meshes: Vec<Mesh>,
    pub materials: Vec<Material>,
}

/// Loads `path`. With `use_mtl` false, the MTL files are not read and every mesh gets material 0
/// of a one-entry default list (the caller overrides it).
pub fn load_obj(path: &Path, use_mtl: bool) -> Result<ObjContents, SceneError> {
    let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    // tobj panics on some malformed lines (a short `Kd`), so every line is checked first.
    check_lines(path, &text, OBJ_KEYWORDS)?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let mtl_error: std::cell::RefCell<Option<SceneError>> = Default::default();
    let result = tobj::load_obj_buf(
        &mut BufReader::new(text.as_bytes()),
        &tobj::GPU_LOAD_OPTIONS,
        |mtl| {
            let mtl_path = dir.join(mtl);
            if !use_mtl {
                return Ok((vec![], Default::default()));
            }
            match std::fs::read_to_string(&mtl_path) {
                Err(source) => {
                    *mtl_error.borrow_mut() = Some(SceneError::Io {
                        path: mtl_path,
                        source,
                    });
                    Err(tobj::LoadError::OpenFileFailed)
                }
                Ok(mtl_text) => {
                    if let Err(e) = check_lines(&mtl_path, &mtl_text, MTL_KEYWORDS) {
                        *mtl_error.borrow_mut() = Some(e);
                        return Err(tobj::LoadError::MaterialParseError);
                    }
                    let r = tobj::load_mtl_buf(&mut BufReader::new(mtl_text.as_bytes()));
                    if let Err(e) = &r {
                        *mtl_error.borrow_mut() =
                            Some(parse_error(&mtl_path, &mtl_text, MTL_KEYWORDS, e));
                    }
                    r
                }
            }
        },
    );
    let (models, materials) = result.map_err(|e| parse_error(path, &text, OBJ_KEYWORDS, &e))?;
    let materials = match (materials, mtl_error.into_inner()) {
        (_, Some(e)) => return Err(e),
        (Err(e), None) => {
            return Err(SceneError::Parse {
                path: path.to_path_buf(),
                message: format!("materials: {e}"),
            })
        }
        (Ok(m), None) => m,
    };
    let mut out_materials: Vec<Material> = materials.iter().map(mtl_material).collect();
    let default_material = out_materials.len();
    out_materials.push(Material::default());
    let mut meshes = Vec::new();
    for model in models {
        let m = &model.mesh;
        if m.indices.is_empty() {
            continue;
        }
        let positions: Vec<Vec3> = m
            .positions
            .chunks_exact(3)
            .map(|p| Vec3::new(p[0], p[1], p[2]))
            .collect();
        let normals = if m.normals.len() == m.positions.len() {
            m.normals
                .chunks_exact(3)
                .map(|n| Vec3::new(n[0], n[1], n[2]).normalize_or(Vec3::Y))
                .collect()
        } else {
            vertex_normals(&positions, &m.indices)
        };
        meshes.push(Mesh {
            name: format!("{}:{}", path.display(), model.name),
            positions,
            normals,
            indices: m.indices.clone(),
            material: if use_mtl {
                m.material_id.unwrap_or(default_material)
            } else {
                0
            },
        });
    }
    if !use_mtl {
        out_materials = vec![Material::default()];
    }
    Ok(ObjContents {
        meshes,
        materials: out_materials,
    })
}

/// A scene material from an MTL entry, by the mapping in the module documentation.
pub fn mtl_material(m: &tobj::Material) -> Material {
    let mut out = Material::default();
    if let Some(kd) = m.diffuse {
        out.diffuse_color = kd.map(|c| c.clamp(0.0, 1.0));
    }
    if let Some(ks) = m.specular {
        out.specular_color = ks.map(|c| c.clamp(0.0, 1.0));
        out.specular_reflectivity = if ks.iter().any(|&c| c > 0.0) {
            1.0
        } else {
            0.0
        };
    }
    if let Some(ns) = m.shininess {
        out.specular_diffusion = (2.0 / (ns.max(0.0) + 2.0)).sqrt().clamp(0.0, 1.0);
    }
    if let Some(ke) = m.emissive {
        let peak = ke.iter().cloned().fold(0.0f32, f32::max);
        if peak > 0.0 {
            out.emissivity = peak.min(8.0);
            out.emissive_color = ke.map(|c| (c / peak).clamp(0.0, 1.0));
        }
    }
    if let Some(d) = m.dissolve {
        out.transparency = (1.0 - d).clamp(0.0, 1.0);
    } else if let Some(tr) = m
        .unknown_param
        .get("Tr")
        .and_then(|t| t.trim().parse::<f32>().ok())
    {
        out.transparency = tr.clamp(0.0, 1.0);
    }
    if let Some(ni) = m.optical_density {
        out.refractive_index = ni.clamp(1.0, 4.0);
    }
    out
}

/// Keyword and the number of numbers it takes (`usize::MAX`: face references, checked apart).
type Keywords = &'static [(&'static str, usize)];
const OBJ_KEYWORDS: Keywords = &[("v", 3), ("vn", 3), ("vt", 1), ("f", usize::MAX)];
const MTL_KEYWORDS: Keywords = &[
    ("Ka", 3),
    ("Kd", 3),
    ("Ks", 3),
    ("Ke", 3),
    ("Ns", 1),
    ("Ni", 1),
    ("d", 1),
];

/// An error naming the first malformed line, if there is one.
fn check_lines(path: &Path, text: &str, keywords: Keywords) -> Result<(), SceneError> {
    match first_bad_line(text, keywords) {
        Some((line, content)) => Err(SceneError::Parse {
            path: path.to_path_buf(),
            message: format!("line {line}: malformed `{content}`"),
        }),
        None => Ok(()),
    }
}

/// Turns a tobj error into one that names the first line tobj could not have parsed.
fn parse_error(path: &Path, text: &str, keywords: Keywords, e: &tobj::LoadError) -> SceneError {
    let message = match first_bad_line(text, keywords) {
        Some((line, content)) => format!("line {line}: {e}: `{content}`"),
        None => format!("{e}"),
    };
    SceneError::Parse {
        path: PathBuf::from(path),
        message,
    }
}

/// The first line (1-based) whose numbers do not parse, or a face with a zero or unparsable index.
fn first_bad_line(text: &str, keywords: Keywords) -> Option<(usize, String)> {
    for (i, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        let Some(key) = words.next() else { continue };
        let Some(&(_, count)) = keywords.iter().find(|(k, _)| *k == key) else {
            continue;
        };
        let rest: Vec<&str> = words.collect();
        let ok = if count == usize::MAX {
            rest.len() >= 3
                && rest.iter().all(|r| {
                    r.split('/').enumerate().all(|(j, s)| {
                        (j > 0 && s.is_empty()) || s.parse::<i64>().is_ok_and(|v| v != 0)
                    })
                })
        } else {
            rest.len() >= count && rest.iter().take(count).all(|w| w.parse::<f32>().is_ok())
        };
        if !ok {
            return Some((i + 1, line.trim().to_string()));
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_the_bad_line() {
        let text = "v 0 0 0\nv 1 0 0\nv 1 x 0\nf 1 2 3\n";
        assert_eq!(
            first_bad_line(text, OBJ_KEYWORDS),
            Some((3, "v 1 x 0".into()))
        );
        assert_eq!(first_bad_line("f 1 2\n", OBJ_KEYWORDS).unwrap().0, 1);
        assert_eq!(first_bad_line("f 1//1 2//2 3//3\n", OBJ_KEYWORDS), None);
        assert_eq!(
            first_bad_line("newmtl a\nKd 1 1\n", MTL_KEYWORDS)
                .unwrap()
                .0,
            2
        );
    }

    #[test]
    fn mtl_mapping() {
        let m = tobj::Material {
            diffuse: Some([0.5, 0.25, 1.0]),
            specular: Some([0.0, 0.0, 0.0]),
            shininess: Some(0.0),
            emissive: Some([17.0, 12.0, 4.0]),
            dissolve: Some(0.25),
            optical_density: Some(1.44),
            ..Default::default()
        };
        let out = mtl_material(&m);
        assert_eq!(out.diffuse_color, [0.5, 0.25, 1.0]);
        assert_eq!(out.specular_reflectivity, 0.0);
        assert_eq!(out.specular_diffusion, 1.0);
        assert_eq!(out.emissivity, 8.0);
        assert_eq!(out.emissive_color, [1.0, 12.0 / 17.0, 4.0 / 17.0]);
        assert_eq!(out.transparency, 0.75);
        assert_eq!(out.refractive_index, 1.44);
    }
}
