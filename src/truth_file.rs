//! The truth image on disk: linear OpenEXR (plus a display PNG, and beside it
//! `<name>.stderr.exr`, each pixel's standard error), read back with every check a file from
//! elsewhere needs.

use std::path::Path;

use anyhow::{bail, Context, Result};

use conetrace_reference::truth::{display_rgba8, TruthImage};

use crate::output::write_image;
use crate::write_png;

/// Where the standard-error image of the truth at `exr` lives: `t.exr` → `t.stderr.exr`.
pub fn std_error_path(exr: &Path) -> std::path::PathBuf {
    exr.with_extension("stderr.exr")
}

fn write_exr(path: &Path, width: u32, height: u32, pixels: &[[f32; 3]]) -> Result<()> {
    let data: Vec<f32> = pixels.iter().flatten().copied().collect();
    let img = image::Rgb32FImage::from_raw(width, height, data).context("truth image size")?;
    write_image(path, &img.into(), image::ImageFormat::OpenExr)
}

/// Writes the truth as linear EXR, its standard error (when it has one) beside it, and a
/// display PNG with the VCT's gamma; returns the PNG's path.
pub fn write_truth(exr: &Path, truth: &TruthImage, gamma: f32) -> Result<std::path::PathBuf> {
    write_exr(exr, truth.width, truth.height, &truth.pixels)?;
    if let Some(std_error) = &truth.std_error {
        write_exr(&std_error_path(exr), truth.width, truth.height, std_error)?;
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
    let (width, height, pixels) = read_exr(path)?;
    // The standard error beside it, when there is one of the same size.
    let beside = std_error_path(path);
    let std_error = if beside.is_file() {
        let (w, h, e) = read_exr(&beside)?;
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
    Ok(TruthImage {
        width,
        height,
        pixels,
        spp: 0,
        std_error,
    })
}

/// A linear RGB EXR's size and pixels, every pixel finite and non-negative.
fn read_exr(path: &Path) -> Result<(u32, u32, Vec<[f32; 3]>)> {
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
    Ok((width, height, pixels))
}
