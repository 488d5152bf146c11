//! How far voxel cone tracing is from the Monte Carlo truth, in numbers.
//!
//! Images are compared in linear radiance on the display range: the VCT's 8-bit output is
//! decoded with its gamma, the truth is clamped to `0..=1` as the VCT's output is.

use anyhow::{bail, Result};
use serde::Serialize;

use conetrace_reference::truth::TruthImage;
use conetrace_shared::fixed::channel8;

/// Smallest image side the metrics accept: one SSIM window.
pub const MIN_METRIC_SIDE: u32 = 11;

/// Whether images of this size can be compared; `compare` and `sweep` ask before rendering.
pub fn check_metric_size(width: u32, height: u32) -> Result<()> {
    let min = MIN_METRIC_SIDE;
    if width < min || height < min {
        bail!(
            "comparing needs images of at least {min}×{min} pixels (the SSIM window), got {width}×{height}"
        );
    }
    Ok(())
}

/// Errors of one VCT image against the truth.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct Metrics {
    /// Root mean squared error of linear RGB in `0..=1`.
    pub rmse: f64,
    /// Mean of `(vct − truth)² / (truth² + 0.01)`: relative error, robust in the darks.
    pub rel_mse: f64,
    /// `10·log10(1 / MSE)`, peak 1.
    pub psnr_db: f64,
    /// Structural similarity of the display luminance (standard SSIM), 1 = identical.
    pub ssim: f64,
    /// Mean VCT luminance over mean truth luminance: brightness drift.
    pub brightness_ratio: f64,
    /// The two means themselves (linear, on the display range), so that two comparisons
    /// can be subtracted: VCT's direct light (`--disable indirect-diffuse`) against
    /// `truth --bounces 0`, the rest against the one-bounce truth, splits an error between
    /// the shadow cones and the diffuse cones.
    pub vct_luminance: f64,
    pub truth_luminance: f64,
}

/// Linear RGB of an 8-bit display image with the given gamma.
pub fn decode_display(pixels: &[u32], gamma: f32) -> Vec<[f32; 3]> {
    pixels
        .iter()
        .map(|&p| [0, 1, 2].map(|c| (channel8(p, c) as f32 / 255.0).powf(gamma)))
        .collect()
}

/// Rec. 709 luminance weights of linear RGB.
const LUMA: [f64; 3] = [0.2126, 0.7152, 0.0722];

/// Rec. 709 luminance of linear RGB.
pub fn luminance(c: [f32; 3]) -> f64 {
    (0..3).map(|i| LUMA[i] * c[i] as f64).sum()
}

/// The smallest standard error a difference is measured against: half an 8-bit step. The
/// VCT's output is quantized to 1/255 anyway, and a truth pixel without noise (the
/// background) would otherwise divide by zero.
const SIGMA_FLOOR: f64 = 0.5 / 255.0;

/// Whether the VCT's differences from the truth are above the truth's own noise.
#[derive(Clone, Debug, Serialize)]
pub struct NoiseTest {
    /// Fraction of pixels whose luminance differs from the truth's by more than 3 standard
    /// errors of the truth.
    pub beyond_3_sigma: f64,
    /// `|z|` of every pixel, row-major: the difference over the standard error.
    #[serde(skip)]
    pub z: Vec<f64>,
}

/// The noise test of a VCT image against a truth with a standard-error image; `None` for a
/// truth without one. Luminance's standard error treats the channels' errors as independent.
pub fn noise_test(vct: &[u32], truth: &TruthImage, gamma: f32) -> Option<NoiseTest> {
    let std_error = truth.std_error.as_ref()?;
    let v = decode_display(vct, gamma);
    let z: Vec<f64> = v
        .iter()
        .zip(&truth.pixels)
        .zip(std_error)
        .map(|((a, b), e)| {
            let d = luminance(*a) - luminance(b.map(|c| c.clamp(0.0, 1.0)));
            let sigma = (0..3)
                .map(|c| (LUMA[c] * e[c] as f64).powi(2))
                .sum::<f64>()
                .sqrt()
                .max(SIGMA_FLOOR);
            d.abs() / sigma
        })
        .collect();
    let beyond = z.iter().filter(|&&z| z > 3.0).count();
    Some(NoiseTest {
        beyond_3_sigma: beyond as f64 / z.len().max(1) as f64,
        z,
    })
}

/// Mean SSIM of two display-luminance images in `0..=1`: the standard index of Wang et al. 2004
/// as MATLAB's `ssim.m` computes it (11×11 Gaussian window, σ = 1.5, `K1 = 0.01`,
/// `K2 = 0.03`, subsampled by `round(min(w, h) / 256)` first), through `blazediff-ssim`, which
/// is checked against that reference.
fn ssim(a: &[f64], b: &[f64], width: usize, height: usize) -> Result<f64> {
    let plane = |img: &[f64]| blazediff_ssim::Plane {
        samples: img.iter().map(|&v| (v * 255.0) as f32).collect(),
        width,
        height,
    };
    let outcome = blazediff_ssim::ssim(&plane(a), &plane(b), &Default::default())
        .map_err(|e| anyhow::anyhow!("SSIM: {e}"))?;
    Ok(outcome.score)
}

/// Metrics of a VCT display image against the truth; an error, never a NaN, when they cannot
/// be computed (images under [`MIN_METRIC_SIDE`], a truth that is black everywhere).
pub fn metrics(vct: &[u32], truth: &TruthImage, gamma: f32) -> Result<Metrics> {
    check_metric_size(truth.width, truth.height)?;
    if vct.len() != truth.pixels.len() {
        bail!(
            "the VCT image has {} pixels, the truth {}",
            vct.len(),
            truth.pixels.len()
        );
    }
    let v = decode_display(vct, gamma);
    let t: Vec<[f32; 3]> = truth
        .pixels
        .iter()
        .map(|p| p.map(|c| c.clamp(0.0, 1.0)))
        .collect();
    let n = (3 * v.len()) as f64;
    let (mut se, mut rel) = (0.0, 0.0);
    for (a, b) in v.iter().zip(&t) {
        for c in 0..3 {
            let d = (a[c] - b[c]) as f64;
            se += d * d;
            rel += d * d / ((b[c] as f64).powi(2) + 0.01);
        }
    }
    let mse = se / n;
    let display = |img: &[[f32; 3]]| -> Vec<f64> {
        img.iter()
            .map(|&p| luminance(p.map(|c| c.powf(1.0 / gamma))))
            .collect()
    };
    let (lv, lt) = (
        v.iter().map(|&p| luminance(p)).sum::<f64>(),
        t.iter().map(|&p| luminance(p)).sum::<f64>(),
    );
    if lt <= 0.0 {
        bail!("the truth is black everywhere: the brightness ratio is undefined");
    }
    let m = Metrics {
        rmse: mse.sqrt(),
        rel_mse: rel / n,
        psnr_db: 10.0 * (1.0 / mse.max(1e-12)).log10(),
        ssim: ssim(
            &display(&v),
            &display(&t),
            truth.width as usize,
            truth.height as usize,
        )?,
        brightness_ratio: lv / lt,
        vct_luminance: lv / v.len() as f64,
        truth_luminance: lt / t.len() as f64,
    };
    let all = [
        m.rmse,
        m.rel_mse,
        m.psnr_db,
        m.ssim,
        m.brightness_ratio,
        m.vct_luminance,
        m.truth_luminance,
    ];
    if !all.iter().all(|v| v.is_finite()) {
        bail!("a metric is not finite: {m:?}");
    }
    Ok(m)
}
