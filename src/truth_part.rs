//! Truth across many machines: `truth --slices K --slice I` writes a *part*, the integer sums
//! of its slice of the samples as an EXR of `u32` channels (each `u128` sum as four words)
//! with the provenance and the slice as attributes; [`merge_parts`] adds any set of parts of
//! one truth back together. Sums are integers (`PixelSums`), so the merge of all `K` parts is
//! the very image one run with the same samples makes.

use std::path::Path;

use anyhow::{bail, Context, Result};

use conetrace_reference::truth::{PixelSums, TruthImage};

use crate::truth_file::{write_encoded, Provenance, PROVENANCE_ATTRIBUTE};

/// A part of a truth: its sums, samples and where it sits among the slices.
#[derive(Clone, Debug, PartialEq)]
pub struct Part {
    pub width: u32,
    pub height: u32,
    pub sums: Vec<PixelSums>,
    /// `spp` counts this part's samples.
    pub provenance: Provenance,
    pub slices: u32,
    pub slice: u32,
}

const CHANNELS: [&str; 3] = ["R", "G", "B"];
/// The provenance field that marks a part and says which slice of how many it is: `I/K`.
const SLICE_FIELD: &str = "slice";

/// The 24 channel names of a part, in the order their words are written: for each of the
/// sums and the squares, each colour, each 32-bit word of the `u128`, lowest first.
fn channel_names() -> Vec<String> {
    let mut out = Vec::new();
    for what in ["sum", "squares"] {
        for c in CHANNELS {
            for word in 0..4 {
                out.push(format!("{what}.{c}.{word}"));
            }
        }
    }
    out
}

/// Word `word` of the value that channel `k` (of [`channel_names`]) holds for `s`.
fn word_of(s: &PixelSums, k: usize) -> u32 {
    let (what, c, word) = (k / 12, (k / 4) % 3, k % 4);
    let v = if what == 0 { s.sum[c] } else { s.squares[c] };
    (v >> (32 * word)) as u32
}

/// Writes a part.
pub fn write_part(path: &Path, part: &Part) -> Result<()> {
    use exr::prelude::*;
    let mut attributes = LayerAttributes::named("truth part");
    let slice = format!("{}/{}", part.slice, part.slices);
    let text = part.provenance.attribute(&[(SLICE_FIELD, slice)]);
    attributes.other.insert(
        Text::from(PROVENANCE_ATTRIBUTE),
        AttributeValue::Text(Text::from(text.as_str())),
    );
    let channels: SmallVec<[AnyChannel<FlatSamples>; 4]> = channel_names()
        .iter()
        .enumerate()
        .map(|(k, name)| {
            let words = part.sums.iter().map(|s| word_of(s, k)).collect();
            AnyChannel::new(name.as_str(), FlatSamples::U32(words))
        })
        .collect();
    let layer = Layer::new(
        (part.width as usize, part.height as usize),
        attributes,
        Encoding::SMALL_LOSSLESS,
        AnyChannels::sort(channels),
    );
    write_encoded(path, |bytes| {
        Image::from_layer(layer).write().to_buffered(bytes)
    })
}

/// Reads a part written by [`write_part`]; any other file is an error that says what it is.
pub fn read_part(path: &Path) -> Result<Part> {
    use conetrace_shared::input::{limits, read_capped};
    use exr::prelude::*;
    let bytes = read_capped(path, limits::EXR, "a truth part (EXR)")?;
    let image = std::panic::catch_unwind(|| {
        read()
            .no_deep_data()
            .largest_resolution_level()
            .all_channels()
            .first_valid_layer()
            .all_attributes()
            .from_buffered(std::io::Cursor::new(&bytes))
    })
    .map_err(|_| anyhow::anyhow!("{}: the EXR decoder failed on this file", path.display()))?
    .with_context(|| format!("{}: not an OpenEXR truth part", path.display()))?;
    let layer = &image.layer_data;
    let other = &layer.attributes.other;
    let Some(slice) = Provenance::fields(other).and_then(|f| f.get(SLICE_FIELD).cloned()) else {
        bail!(
            "{}: not a truth part (its provenance has no slice): `merge` takes the files that \
             `truth --slices K --slice I` writes",
            path.display()
        );
    };
    let (slice, slices) = slice
        .split_once('/')
        .and_then(|(i, k)| Some((i.parse::<u32>().ok()?, k.parse::<u32>().ok()?)))
        .filter(|&(i, k)| i < k)
        .with_context(|| format!("{}: slice `{slice}` is not `I/K`", path.display()))?;
    let provenance = Provenance::from_attributes(path, other)?
        .with_context(|| format!("{}: a truth part without provenance", path.display()))?;
    let (w, h) = (layer.size.width(), layer.size.height());
    let mut sums = vec![PixelSums::default(); w * h];
    let names = channel_names();
    for (k, name) in names.iter().enumerate() {
        let channel = layer
            .channel_data
            .list
            .iter()
            .find(|c| c.name.to_string() == *name)
            .with_context(|| format!("{}: channel {name} is missing", path.display()))?;
        let FlatSamples::U32(words) = &channel.sample_data else {
            bail!("{}: channel {name} is not u32", path.display());
        };
        let (what, c, word) = (k / 12, (k / 4) % 3, k % 4);
        for (s, &v) in sums.iter_mut().zip(words) {
            let target = if what == 0 {
                &mut s.sum[c]
            } else {
                &mut s.squares[c]
            };
            *target |= (v as u128) << (32 * word);
        }
    }
    Ok(Part {
        width: w as u32,
        height: h as u32,
        sums,
        provenance,
        slices,
        slice,
    })
}

/// The truth of a set of parts of one truth: every part of the same scene, size, bounces,
/// seed, sampler and slice count, no slice twice. With all `K` slices it is the truth one
/// run of the total samples renders, byte for byte.
pub fn merge_parts(parts: &[(std::path::PathBuf, Part)]) -> Result<(TruthImage, Provenance)> {
    let Some((first_path, first)) = parts.first() else {
        bail!("merge needs at least one part");
    };
    let mut sums = first.sums.clone();
    let mut spp = first.provenance.spp;
    let mut seen = vec![first.slice];
    for (path, part) in &parts[1..] {
        let differs = |what: &str, a: String, b: String| -> Result<()> {
            if a != b {
                bail!(
                    "{} is a part of another truth: its {what} is {b}, {}'s is {a}",
                    path.display(),
                    first_path.display()
                );
            }
            Ok(())
        };
        let (p, q) = (&first.provenance, &part.provenance);
        // The size first: the scene hash covers the camera, so it differs too.
        differs(
            "size",
            format!("{}x{}", first.width, first.height),
            format!("{}x{}", part.width, part.height),
        )?;
        differs("scene hash", p.scene.clone(), q.scene.clone())?;
        differs("bounces", p.bounces.to_string(), q.bounces.to_string())?;
        differs("seed", p.seed.to_string(), q.seed.to_string())?;
        differs("sampler", p.sampler.clone(), q.sampler.clone())?;
        differs(
            "slice count",
            first.slices.to_string(),
            part.slices.to_string(),
        )?;
        if seen.contains(&part.slice) {
            bail!(
                "{} is slice {}/{} again: parts overlap",
                path.display(),
                part.slice,
                part.slices
            );
        }
        seen.push(part.slice);
        for (s, t) in sums.iter_mut().zip(&part.sums) {
            s.merge(t);
        }
        spp += q.spp;
    }
    let truth = TruthImage::from_sums(first.width, first.height, &sums, spp);
    let provenance = Provenance {
        spp,
        ..first.provenance.clone()
    };
    Ok((truth, provenance))
}
