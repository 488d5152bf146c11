//! The truth image on disk: linear OpenEXR (plus a display PNG), read back with every check
//! a file from elsewhere needs.

use std::path::Path;

use anyhow::{bail, Context, Result};

use conetrace_reference::truth::{display_rgba8, TruthImage};

use crate::output::write_image;
use crate::write_png;

/// Writes the truth as linear EXR and as a display PNG with the VCT's gamma.
pub fn write_truth(exr: &Path, truth: &TruthImage, gamma: f32) -> Result<std::path::PathBuf> {
    let data: Vec<f32> = truth.pixels.iter().flatten().copied().collect();
    let img = image::Rgb32FImage::from_raw(truth.width, truth.height, data)
        .context("truth image size")?;
    write_image(exr, &img.into(), image::ImageFormat::OpenExr)?;
    let png = exr.with_extension("png");
    write_png(
        &png,
        truth.width,
        truth.height,
        &display_rgba8(truth, gamma),
    )?;
    Ok(png)
}

/// Reads a linear EXR written by [`write_truth`] (or any RGB EXR): a file that is not an
/// OpenEXR image (a PNG is display-encoded, not radiance), one larger than the rasterizer's
/// 2048² or one with a negative, NaN or infinite pixel is an error naming the file.
pub fn read_truth(path: &Path) -> Result<TruthImage> {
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
    Ok(TruthImage {
        width,
        height,
        pixels,
        spp: 0,
    })
}
