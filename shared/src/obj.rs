//! Wavefront OBJ and MTL loading through `tobj`, with errors that name the file and line.
//! (About 500 lines with its tests: the line checks of both formats share one tokenizer and
//! the material mapping, so they stay together.)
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
use std::path::Path;

use glam::Vec3;

use crate::error::SceneError;
use crate::input::{limits, read_text};
use crate::scene::{vertex_normals, Material, Mesh};

/// Meshes and materials of one OBJ file; each mesh's `material` indexes `materials`.
pub struct ObjContents {
    pub meshes: Vec<Mesh>,
    pub materials: Vec<Material>,
    /// What was accepted but changed or guessed (a clamped `Ke`, a `usemtl` without MTL).
    pub warnings: Vec<String>,
}

/// Loads `path`. With `use_mtl` false, the MTL files are not read and every mesh gets material 0
/// of a one-entry default list (the caller overrides it).
pub fn load_obj(path: &Path, use_mtl: bool) -> Result<ObjContents, SceneError> {
    let text = read_text(path, limits::OBJ, "an OBJ file")?;
    let parse = |line: usize, message: String| SceneError::Parse {
        path: path.to_path_buf(),
        message: format!("line {line}: {message}"),
    };
    // tobj panics on some malformed lines (a short `Kd`) and names no line for others (an
    // index out of range), so every line is checked first.
    let summary = check_obj(&text).map_err(|(line, message)| parse(line, message))?;
    if summary.faces == 0 {
        return Err(SceneError::Parse {
            path: path.to_path_buf(),
            message: "no faces (`f` lines): is this an OBJ file?".into(),
        });
    }
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let mut warnings = Vec::new();
    let mtl_error: std::cell::RefCell<Option<SceneError>> = Default::default();
    let mtl_warnings: std::cell::RefCell<Vec<String>> = Default::default();
    let result = tobj::load_obj_buf(
        &mut BufReader::new(text.as_bytes()),
        &tobj::GPU_LOAD_OPTIONS,
        |mtl| {
            let mtl_path = dir.join(mtl);
            if !use_mtl {
                return Ok((vec![], Default::default()));
            }
            let checked = read_text(&mtl_path, limits::MTL, "an MTL file").and_then(|mtl_text| {
                let w = check_mtl(&mtl_text).map_err(|(line, message)| SceneError::Parse {
                    path: mtl_path.clone(),
                    message: format!("line {line}: {message}"),
                })?;
                Ok((mtl_text, w))
            });
            match checked {
                Err(e) => {
                    *mtl_error.borrow_mut() = Some(e);
                    Err(tobj::LoadError::OpenFileFailed)
                }
                Ok((mtl_text, w)) => {
                    mtl_warnings.borrow_mut().extend(
                        w.into_iter()
                            .map(|(line, m)| format!("{}: line {line}: {m}", mtl_path.display())),
                    );
                    let r = tobj::load_mtl_buf(&mut BufReader::new(mtl_text.as_bytes()));
                    if let Err(e) = &r {
                        *mtl_error.borrow_mut() = Some(SceneError::Parse {
                            path: mtl_path,
                            message: e.to_string(),
                        });
                    }
                    r
                }
            }
        },
    );
    if let Some(e) = mtl_error.borrow_mut().take() {
        return Err(e);
    }
    let (models, materials) = result.map_err(|e| SceneError::Parse {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    warnings.extend(mtl_warnings.into_inner());
    let materials = materials.map_err(|e| SceneError::Parse {
        path: path.to_path_buf(),
        message: format!("materials: {e}"),
    })?;
    if use_mtl {
        for (line, name) in &summary.usemtl {
            if materials.iter().any(|m| &m.name == name) {
                continue;
            }
            if summary.mtllib == 0 {
                warnings.push(format!(
                    "{}: line {line}: `usemtl {name}` without an `mtllib`: the default grey material",
                    path.display()
                ));
            } else {
                return Err(parse(
                    *line,
                    format!("`usemtl {name}`: no material `{name}` in the file's MTL files"),
                ));
            }
        }
    }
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
        warnings,
    })
}

/// A scene material from an MTL entry, by the mapping in the module documentation. The values
/// were range-checked by `check_mtl`; the clamps here are the documented ones (`Ke` above 8,
/// `Ni` outside 1..=4), which `check_mtl` warns about.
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

/// A line number (1-based) and what is wrong there.
type LineError = (usize, String);

/// What [`check_obj`] learned about a well-formed OBJ file.
#[derive(Debug, Default)]
struct ObjSummary {
    faces: usize,
    mtllib: usize,
    /// Every `usemtl` with its line, to be matched against the MTL files.
    usemtl: Vec<(usize, String)>,
}

/// Every statement of the OBJ format (Wavefront's specification, appendix B1); others are
/// errors, so that a file that is not an OBJ file is not read as an empty one.
const OBJ_STATEMENTS: &[&str] = &[
    "v",
    "vt",
    "vn",
    "vp",
    "f",
    "l",
    "p",
    "g",
    "o",
    "s",
    "mg",
    "mtllib",
    "usemtl",
    "maplib",
    "usemap",
    "cstype",
    "deg",
    "bmat",
    "step",
    "curv",
    "curv2",
    "surf",
    "parm",
    "trim",
    "hole",
    "scrv",
    "sp",
    "end",
    "con",
    "bevel",
    "c_interp",
    "d_interp",
    "lod",
    "shadow_obj",
    "trace_obj",
    "ctech",
    "stech",
    "call",
    "csh",
];

/// Numbers of a statement: all finite, their count in `counts`.
fn numbers(key: &str, rest: &[&str], counts: &[usize], what: &str) -> Result<Vec<f32>, String> {
    if !counts.contains(&rest.len()) {
        return Err(format!(
            "`{key}` takes {what}, got {} number(s)",
            rest.len()
        ));
    }
    rest.iter()
        .map(|w| match w.parse::<f32>() {
            Ok(v) if v.is_finite() => Ok(v),
            Ok(v) => Err(format!("`{key}`: `{w}` is not finite ({v})")),
            Err(_) => Err(format!("`{key}`: `{w}` is not a number")),
        })
        .collect()
}

/// Checks every line of an OBJ file: known statements, vertex data with the right count of
/// finite numbers, and faces whose vertex, texture and normal indices exist.
fn check_obj(text: &str) -> Result<ObjSummary, LineError> {
    // First pass: how many of each vertex kind there are (a positive index may refer to one
    // defined later; a negative one counts back from the current line).
    let count = |key: &str| {
        text.lines()
            .filter(|l| l.split_whitespace().next() == Some(key))
            .count()
    };
    let totals = [count("v"), count("vt"), count("vn")];
    let mut seen = [0usize; 3];
    let mut summary = ObjSummary::default();
    for (i, line) in text.lines().enumerate() {
        let at = |m: String| (i + 1, m);
        let line = line.split('#').next().unwrap_or("");
        let words: Vec<&str> = line.split_whitespace().collect();
        let Some((&key, rest)) = words.split_first() else {
            continue;
        };
        match key {
            "v" => {
                numbers(
                    key,
                    rest,
                    &[3, 4, 6],
                    "3 coordinates (or 4 with w, or 6 with a colour)",
                )
                .map_err(at)?;
                seen[0] += 1;
            }
            "vt" => {
                numbers(key, rest, &[1, 2, 3], "1 to 3 coordinates").map_err(at)?;
                seen[1] += 1;
            }
            "vn" => {
                numbers(key, rest, &[3], "3 coordinates").map_err(at)?;
                seen[2] += 1;
            }
            "f" => {
                if rest.len() < 3 {
                    return Err(at(format!(
                        "a face needs at least 3 vertices, got {}: `{}`",
                        rest.len(),
                        line.trim()
                    )));
                }
                let mut layout = None;
                for r in rest {
                    let parts: Vec<&str> = r.split('/').collect();
                    if parts.len() > 3 || parts[0].is_empty() {
                        return Err(at(format!("malformed face vertex `{r}`")));
                    }
                    let this: Vec<bool> = parts.iter().map(|p| !p.is_empty()).collect();
                    if *layout.get_or_insert_with(|| this.clone()) != this {
                        return Err(at(format!(
                            "face vertex `{r}` has other parts than the first vertex of the face"
                        )));
                    }
                    for (kind, part) in parts.iter().enumerate().filter(|(_, p)| !p.is_empty()) {
                        let name = ["vertex", "texture coordinate", "normal"][kind];
                        let index: i64 = part.parse().map_err(|_| {
                            at(format!("face {name} index `{part}` is not an integer"))
                        })?;
                        let ok = match index {
                            0 => false,
                            i if i > 0 => i as usize <= totals[kind],
                            i => i.unsigned_abs() as usize <= seen[kind],
                        };
                        if !ok {
                            let have = if index < 0 { seen[kind] } else { totals[kind] };
                            let plural = ["vertices", "texture coordinates", "normals"][kind];
                            return Err(at(format!(
                                "face refers to {name} {index}, but there are {have} {plural}{}",
                                if index < 0 {
                                    " before it"
                                } else {
                                    " in the file"
                                }
                            )));
                        }
                    }
                }
                summary.faces += 1;
            }
            "mtllib" => summary.mtllib += 1,
            "usemtl" => summary.usemtl.push((i + 1, rest.join(" "))),
            _ if OBJ_STATEMENTS.contains(&key) => {}
            _ => {
                return Err(at(format!(
                    "`{key}` is not an OBJ statement (is this an OBJ file?)"
                )))
            }
        }
    }
    Ok(summary)
}

/// Checks the MTL statements that become material fields: the count of numbers, and each
/// value against the range the mapping accepts. Returns warnings for the documented clamps.
fn check_mtl(text: &str) -> Result<Vec<LineError>, LineError> {
    let mut material = None;
    let mut warnings = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("");
        let words: Vec<&str> = line.split_whitespace().collect();
        let Some((&key, rest)) = words.split_first() else {
            continue;
        };
        let of = material
            .as_ref()
            .map(|m| format!(" (material `{m}`)"))
            .unwrap_or_default();
        let at = |m: String| (i + 1, format!("{m}{of}"));
        let range = |v: &[f32], lo: f32, hi: f32| match v.iter().find(|x| !(lo..=hi).contains(*x)) {
            Some(x) => Err(at(format!("`{key}` must be in {lo}..={hi}, got {x}"))),
            None => Ok(()),
        };
        match key {
            "newmtl" => material = Some(rest.join(" ")),
            "Ka" | "Kd" | "Ks" => {
                let v = numbers(key, rest, &[3], "3 numbers (r g b)").map_err(at)?;
                if key != "Ka" {
                    range(&v, 0.0, 1.0)?;
                }
            }
            "Ke" => {
                let v = numbers(key, rest, &[3], "3 numbers (r g b)").map_err(at)?;
                range(&v, 0.0, f32::MAX)?;
                if v.iter().any(|&x| x > 8.0) {
                    warnings.push(at(format!(
                        "`Ke {} {} {}` is above 8: emissivity is clamped to 8",
                        v[0], v[1], v[2]
                    )));
                }
            }
            "Ns" => range(
                &numbers(key, rest, &[1], "1 number").map_err(at)?,
                0.0,
                f32::MAX,
            )?,
            "d" | "Tr" => range(&numbers(key, rest, &[1], "1 number").map_err(at)?, 0.0, 1.0)?,
            "Ni" => {
                let v = numbers(key, rest, &[1], "1 number").map_err(at)?;
                range(&v, 0.0, f32::MAX)?;
                if !(1.0..=4.0).contains(&v[0]) {
                    warnings.push(at(format!(
                        "`Ni {}` is outside 1..=4: the refractive index is clamped to {}",
                        v[0],
                        v[0].clamp(1.0, 4.0)
                    )));
                }
            }
            _ => {}
        }
    }
    Ok(warnings)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn obj_error(text: &str) -> LineError {
        check_obj(text).unwrap_err()
    }

    #[test]
    fn names_the_bad_line() {
        assert_eq!(obj_error("v 0 0 0\nv 1 0 0\nv 1 x 0\nf 1 2 3\n").0, 3);
        assert_eq!(obj_error("f 1 2\n").0, 1);
        assert!(check_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\n").is_ok());
        assert_eq!(check_mtl("newmtl a\nKd 1 1\n").unwrap_err().0, 2);
    }

    #[test]
    fn face_indices_must_exist() {
        let tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
        let (line, m) = obj_error(&format!("{tri}f 1 2 9\n"));
        assert_eq!(line, 4);
        assert!(m.contains("vertex 9") && m.contains("3 vertices"), "{m}");
        assert!(obj_error(&format!("{tri}f 1/1 2/1 3/1\n"))
            .1
            .contains("texture coordinate 1"));
        assert!(obj_error(&format!("{tri}vn 0 0 1\nf 1//1 2//2 3//1\n"))
            .1
            .contains("normal 2"));
        assert!(obj_error(&format!("f -1 -2 -3\n{tri}"))
            .1
            .contains("before it"));
        assert!(check_obj(&format!("{tri}f -3 -2 -1\n")).is_ok());
    }

    #[test]
    fn vertex_counts_and_statements() {
        assert!(obj_error("v 1 2 3 4 5\n").1.contains("got 5"));
        assert!(check_obj("v 1 2 3 1\nv 1 2 3 0.5 0.5 0.5\n").is_ok());
        assert!(obj_error("[camera]\n").1.contains("not an OBJ statement"));
        assert!(obj_error("v 1e39 0 0\n").1.contains("not finite"));
    }

    #[test]
    fn mtl_values_out_of_range_are_errors_or_warnings() {
        for bad in [
            "Kd -1 0 0",
            "Kd 1e38 0 0",
            "Ke -10 0 0",
            "Ns nan",
            "Ni -3",
            "d -5",
            "Ke inf 0 0",
        ] {
            let (line, m) = check_mtl(&format!("newmtl a\n{bad}\n")).unwrap_err();
            assert_eq!(line, 2, "{bad}");
            assert!(m.contains("material `a`"), "{bad}: {m}");
        }
        let warnings = check_mtl("newmtl a\nKe 17 12 4\nNi 0\n").unwrap();
        assert_eq!(warnings.len(), 2);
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
