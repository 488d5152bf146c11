//! The truth image on disk: linear OpenEXR (plus a display PNG, and beside it
//! `<name>.stderr.exr`, each pixel's standard error), read back with every check a file from
//! elsewhere needs. Both EXR files carry the truth's provenance in one text attribute,
//! `conetrace.provenance` (`scene=…;spp=…;bounces=…;seed=…;sampler=…`), so that `compare` can
//! refuse a truth of another scene and label its report from the file; the same run writes the
//! same bytes.

use std::path::Path;

use anyhow::{bail, Context, Result};

use conetrace_reference::truth::{display_rgba8, TruthImage};

use crate::output::write_atomic;
use crate::write_png;

/// Where the standard-error image of the truth at `exr` lives: `t.exr` → `t.stderr.exr`.
pub fn std_error_path(exr: &Path) -> std::path::PathBuf {
    exr.with_extension("stderr.exr")
}

/// How a truth was made: what `compare` checks and the report says.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Provenance {
    /// [`scene_hash`] of the scene it renders.
    pub scene: String,
    pub spp: u32,
    pub bounces: u32,
    pub seed: u64,
    /// How the samples were drawn (`independent`: one random sequence per sample).
    pub sampler: String,
}

/// The EXR attribute that carries a truth's provenance (and a part's slice): one text of
/// `key=value` fields joined by `;`, in a fixed order. One attribute, because the EXR writer
/// keeps attributes in a hash map and writes several in a different order every run.
pub const PROVENANCE_ATTRIBUTE: &str = "conetrace.provenance";

impl Provenance {
    const KEYS: [&'static str; 5] = ["scene", "spp", "bounces", "seed", "sampler"];

    fn values(&self) -> [String; 5] {
        [
            self.scene.clone(),
            self.spp.to_string(),
            self.bounces.to_string(),
            self.seed.to_string(),
            self.sampler.clone(),
        ]
    }

    /// The attribute's text: these fields, then `extra` ones (a part's `slice`).
    pub(crate) fn attribute(&self, extra: &[(&str, String)]) -> String {
        let fields = Self::KEYS.iter().copied().zip(self.values());
        let extra = extra.iter().map(|(k, v)| (*k, v.clone()));
        fields
            .chain(extra)
            .map(|(k, v)| format!("{k}={v}"))
            .collect::<Vec<_>>()
            .join(";")
    }

    /// The fields of an EXR's provenance: from [`PROVENANCE_ATTRIBUTE`], or from the five
    /// separate `conetrace.<key>` attributes that files written before it carry; `None` when
    /// it has neither (another renderer's image).
    pub(crate) fn fields(
        other: &std::collections::HashMap<
            exr::meta::attribute::Text,
            exr::meta::attribute::AttributeValue,
        >,
    ) -> Option<std::collections::BTreeMap<String, String>> {
        let text = |key: &str| match other.get(&exr::meta::attribute::Text::from(key)) {
            Some(exr::meta::attribute::AttributeValue::Text(t)) => Some(t.to_string()),
            _ => None,
        };
        if let Some(all) = text(PROVENANCE_ATTRIBUTE) {
            return Some(
                all.split(';')
                    .filter_map(|f| f.split_once('='))
                    .map(|(k, v)| (k.to_string(), v.to_string()))
                    .collect(),
            );
        }
        let legacy: std::collections::BTreeMap<String, String> = Self::KEYS
            .iter()
            .filter_map(|k| Some((k.to_string(), text(&format!("conetrace.{k}"))?)))
            .collect();
        (!legacy.is_empty()).then_some(legacy)
    }

    /// From an EXR's attributes: `None` when it has none of ours (another renderer's image),
    /// an error when they are there but malformed.
    pub(crate) fn from_attributes(
        path: &Path,
        other: &std::collections::HashMap<
            exr::meta::attribute::Text,
            exr::meta::attribute::AttributeValue,
        >,
    ) -> Result<Option<Provenance>> {
        let Some(fields) = Self::fields(other) else {
            return Ok(None);
        };
        let field = |key: &str| -> Result<String> {
            fields
                .get(key)
                .cloned()
                .with_context(|| format!("{}: provenance field `{key}` is missing", path.display()))
        };
        let number = |key: &str| -> Result<u64> {
            field(key)?.parse().with_context(|| {
                format!(
                    "{}: provenance field `{key}` is not a number",
                    path.display()
                )
            })
        };
        Ok(Some(Provenance {
            scene: field("scene")?,
            spp: number("spp")?.try_into().context("spp")?,
            bounces: number("bounces")?.try_into().context("bounces")?,
            seed: number("seed")?,
            sampler: field("sampler")?,
        }))
    }
}

/// A stable name for what the path tracer sees of a scene: 64-bit FNV-1a over the bits of the
/// camera, every mesh's positions, normals, indices and material, the materials and the lights,
/// in order. Names, the voxel volume and which meshes move change no ray, so they are left
/// out, and a truth stays valid when the scene model gains a field of that kind. (It hashed
/// the scene's debug text before, which any new field changed.)
pub fn scene_hash(scene: &conetrace_shared::Scene) -> String {
    let mut w: Vec<u32> = Vec::new();
    let floats = |w: &mut Vec<u32>, v: &[f32]| w.extend(v.iter().map(|f| f.to_bits()));
    let c = &scene.camera;
    floats(&mut w, &[c.eye, c.target, c.up].concat());
    floats(&mut w, &[c.fov_deg]);
    w.extend([c.width, c.height]);
    for m in &scene.meshes {
        w.extend([m.positions.len(), m.indices.len(), m.material].map(|n| n as u32));
        for v in m.positions.iter().chain(&m.normals) {
            floats(&mut w, &v.to_array());
        }
        w.extend(&m.indices);
    }
    for m in &scene.materials {
        floats(
            &mut w,
            &[m.diffuse_color, m.specular_color, m.emissive_color].concat(),
        );
        floats(
            &mut w,
            &[
                m.diffuse_reflectivity,
                m.specular_reflectivity,
                m.specular_diffusion,
                m.emissivity,
                m.transparency,
                m.refractive_index,
            ],
        );
    }
    for l in &scene.lights {
        floats(&mut w, &[l.position, l.color].concat());
        floats(&mut w, &[l.intensity]);
    }
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in w.iter().flat_map(|w| w.to_le_bytes()) {
        h = (h ^ b as u64).wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

fn write_exr(
    path: &Path,
    width: u32,
    height: u32,
    pixels: &[[f32; 3]],
    provenance: Option<&Provenance>,
) -> Result<()> {
    use exr::meta::attribute::{AttributeValue, Text};
    use exr::prelude::*;
    let w = width as usize;
    let mut attributes = LayerAttributes::named("truth");
    if let Some(p) = provenance {
        attributes.other.insert(
            Text::from(PROVENANCE_ATTRIBUTE),
            AttributeValue::Text(Text::from(p.attribute(&[]).as_str())),
        );
    }
    let layer = Layer::new(
        (w, height as usize),
        attributes,
        Encoding::SMALL_LOSSLESS,
        SpecificChannels::rgb(|p: Vec2<usize>| {
            let [r, g, b] = pixels[p.y() * w + p.x()];
            (r, g, b)
        }),
    );
    write_encoded(path, |bytes| {
        Image::from_layer(layer).write().to_buffered(bytes)
    })
}

/// The EXR that `encode` writes into a buffer, written to `path` through a temporary file.
pub(crate) fn write_encoded(
    path: &Path,
    encode: impl FnOnce(&mut std::io::Cursor<Vec<u8>>) -> exr::error::UnitResult,
) -> Result<()> {
    let mut bytes = std::io::Cursor::new(Vec::new());
    encode(&mut bytes).with_context(|| format!("encoding {}", path.display()))?;
    write_atomic(path, bytes.get_ref())
}

/// Writes the truth as linear EXR with its provenance (when known), its standard error (when
/// it has one) beside it, and a display PNG with the VCT's gamma; returns the PNG's path.
pub fn write_truth(
    exr: &Path,
    truth: &TruthImage,
    gamma: f32,
    provenance: Option<&Provenance>,
) -> Result<std::path::PathBuf> {
    write_exr(exr, truth.width, truth.height, &truth.pixels, provenance)?;
    if let Some(std_error) = &truth.std_error {
        write_exr(
            &std_error_path(exr),
            truth.width,
            truth.height,
            std_error,
            provenance,
        )?;
    }
    let png = exr.with_extension("png");
    write_png(
        &png,
        truth.width,
        truth.height,
        &display_rgba8(truth, gamma),
    )?;
    Ok(png)
}

/// Reads a linear EXR written by [`write_truth`] (or any RGB EXR), and its standard error from
/// `<name>.stderr.exr` when that is beside it: a file that is not an
/// OpenEXR image (a PNG is display-encoded, not radiance), one larger than the rasterizer's
/// 2048² or one with a negative, NaN or infinite pixel is an error naming the file.
pub fn read_truth(path: &Path) -> Result<TruthImage> {
    Ok(read_truth_with_provenance(path)?.0)
}

/// [`read_truth`] and the provenance attributes of the file, from one read of it; `None` for
/// a file without them (another renderer's image).
pub fn read_truth_with_provenance(path: &Path) -> Result<(TruthImage, Option<Provenance>)> {
    let (width, height, pixels, provenance) = read_exr(path)?;
    // The standard error beside it, when there is one of the same size.
    let beside = std_error_path(path);
    let std_error = if beside.is_file() {
        let (w, h, e, _) = read_exr(&beside)?;
        if (w, h) != (width, height) {
            bail!(
                "{} is {w}x{h}, but {} is {width}x{height}",
                beside.display(),
                path.display()
            );
        }
        Some(e)
    } else {
        None
    };
    let truth = TruthImage {
        width,
        height,
        pixels,
        spp: 0,
        std_error,
    };
    Ok((truth, provenance))
}

/// A linear RGB EXR's size, pixels (every one finite and non-negative) and provenance.
#[allow(clippy::type_complexity)]
fn read_exr(path: &Path) -> Result<(u32, u32, Vec<[f32; 3]>, Option<Provenance>)> {
    use conetrace_shared::input::{limits, read_capped};
    use conetrace_shared::scene::MAX_IMAGE_SIDE;
    let bytes = read_capped(path, limits::EXR, "an EXR image")?;
    let format = image::guess_format(&bytes).ok();
    if format != Some(image::ImageFormat::OpenExr) {
        bail!(
            "{}: not an OpenEXR image ({}): the truth must be linear radiance, as `conetrace truth` writes it",
            path.display(),
            match format {
                Some(f) => format!("it is {f:?}"),
                None => "unknown format".into(),
            }
        );
    }
    let mut reader =
        image::ImageReader::with_format(std::io::Cursor::new(&bytes), image::ImageFormat::OpenExr);
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_IMAGE_SIDE);
    limits.max_image_height = Some(MAX_IMAGE_SIDE);
    limits.max_alloc = Some(256 << 20);
    reader.limits(limits);
    // The EXR decoder is a dependency: a panic on a malformed file becomes an error too.
    let decoded = std::panic::catch_unwind(move || reader.decode())
        .map_err(|_| anyhow::anyhow!("{}: the EXR decoder failed on this file", path.display()))?
        .with_context(|| format!("reading {}", path.display()))?
        .to_rgb32f();
    let (width, height) = decoded.dimensions();
    let pixels: Vec<[f32; 3]> = decoded.pixels().map(|p| p.0).collect();
    if let Some(i) = pixels
        .iter()
        .position(|p| !p.iter().all(|c| c.is_finite() && *c >= 0.0))
    {
        bail!(
            "{}: pixel ({}, {}) is {:?}: radiance must be finite and non-negative",
            path.display(),
            i as u32 % width,
            i as u32 / width,
            pixels[i]
        );
    }
    // The attributes, from the header of the bytes just decoded.
    let meta = exr::meta::MetaData::read_from_buffered(std::io::Cursor::new(&bytes), false)
        .with_context(|| format!("reading the attributes of {}", path.display()))?;
    let provenance = match meta.headers.first() {
        Some(header) => Provenance::from_attributes(path, &header.own_attributes.other)?,
        None => None,
    };
    Ok((width, height, pixels, provenance))
}

#[cfg(test)]
mod tests {
    use super::*;
    use exr::meta::attribute::{AttributeValue, Text};

    fn attributes(pairs: &[(&str, &str)]) -> std::collections::HashMap<Text, AttributeValue> {
        pairs
            .iter()
            .map(|(k, v)| (Text::from(*k), AttributeValue::Text(Text::from(*v))))
            .collect()
    }

    /// The one attribute round-trips, files with the five separate attributes of before read
    /// the same, and a file with neither has no provenance.
    #[test]
    fn provenance_reads_from_either_form() {
        let p = Provenance {
            scene: "00ff".into(),
            spp: 64,
            bounces: 1,
            seed: 7,
            sampler: "independent".into(),
        };
        let path = Path::new("t.exr");
        let one = attributes(&[(PROVENANCE_ATTRIBUTE, &p.attribute(&[]))]);
        assert_eq!(
            Provenance::from_attributes(path, &one).unwrap(),
            Some(p.clone())
        );
        let legacy = attributes(&[
            ("conetrace.scene", "00ff"),
            ("conetrace.spp", "64"),
            ("conetrace.bounces", "1"),
            ("conetrace.seed", "7"),
            ("conetrace.sampler", "independent"),
        ]);
        assert_eq!(Provenance::from_attributes(path, &legacy).unwrap(), Some(p));
        assert_eq!(
            Provenance::from_attributes(path, &attributes(&[])).unwrap(),
            None
        );
        let broken = attributes(&[(PROVENANCE_ATTRIBUTE, "scene=1;spp=many")]);
        let err = Provenance::from_attributes(path, &broken)
            .unwrap_err()
            .to_string();
        assert!(err.contains("spp"), "{err}");
    }

    /// The hash follows every ray-visible part of a scene, and nothing else: names, the voxel
    /// volume and the moving meshes leave it alone.
    #[test]
    fn the_scene_hash_follows_what_rays_see() {
        let scene = conetrace_shared::builtin_scene("cornell").unwrap();
        let hash = scene_hash(&scene);
        let same = |f: &dyn Fn(&mut conetrace_shared::Scene)| {
            let mut s = scene.clone();
            f(&mut s);
            scene_hash(&s) == hash
        };
        assert!(same(&|s| s.name = "renamed".into()));
        assert!(same(&|s| s.meshes[0].name = "renamed".into()));
        assert!(same(&|s| s.moving_meshes = vec![0]));
        assert!(same(&|s| {
            s.volume = Some(conetrace_shared::Volume {
                center: glam::Vec3::ZERO,
                size: 3.0,
                resolution: 32,
            })
        }));
        assert!(!same(&|s| s.meshes[1].positions[0].x += 1e-3));
        assert!(!same(&|s| s.meshes[1].indices.swap(0, 1)));
        assert!(!same(&|s| s.materials[0].specular_diffusion += 0.01));
        assert!(!same(&|s| s.lights[0].intensity *= 2.0));
        assert!(!same(&|s| s.camera.width += 1));
        assert!(!same(&|s| s.camera.eye[2] += 0.1));
    }
}
