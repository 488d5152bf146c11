//! The report folder of `compare`: the VCT image, the truth, a false-colour error heatmap, a
//! map of where the VCT is too bright or too dark, and an `index.html` with the numbers.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, Result};

use conetrace_reference::truth::{display_rgba8, TruthImage};

use crate::metrics::{decode_display, luminance, Metrics, NoiseTest};
use crate::output::write_atomic;
use crate::write_png;

/// The heatmap's colour ramp: `(position, linear-display RGB)`.
const HEAT_STOPS: [(f64, [f64; 3]); 5] = [
    (0.0, [0.0, 0.0, 0.0]),
    (0.3, [0.35, 0.05, 0.55]),
    (0.6, [0.9, 0.3, 0.1]),
    (0.85, [1.0, 0.85, 0.1]),
    (1.0, [1.0, 1.0, 1.0]),
];

/// The ramp as a CSS gradient, for the report's colour scale.
fn heat_gradient() -> String {
    let stops: Vec<String> = HEAT_STOPS
        .iter()
        .map(|(x, c)| {
            let [r, g, b] = c.map(|v| (v * 255.0).round() as u32);
            format!("rgb({r},{g},{b}) {:.0}%", x * 100.0)
        })
        .collect();
    format!("linear-gradient(to right, {})", stops.join(", "))
}

/// A perceptually ordered ramp black → purple → orange → yellow → white, for `x` in `0..=1`.
fn heat_color(x: f64) -> u32 {
    let stops = HEAT_STOPS;
    let x = x.clamp(0.0, 1.0);
    let k = stops
        .windows(2)
        .position(|w| x <= w[1].0)
        .unwrap_or(stops.len() - 2);
    let ((x0, c0), (x1, c1)) = (stops[k], stops[k + 1]);
    let f = (x - x0) / (x1 - x0);
    let [r, g, b] = [0, 1, 2].map(|i| ((c0[i] + (c1[i] - c0[i]) * f) * 255.0).round() as u32);
    r | (g << 8) | (b << 16) | (255 << 24)
}

/// False-colour map of the per-pixel absolute luminance error; returns it and its full scale.
pub fn heatmap(vct: &[u32], truth: &TruthImage, gamma: f32) -> (Vec<u32>, f64) {
    let v = decode_display(vct, gamma);
    let errors: Vec<f64> = v
        .iter()
        .zip(&truth.pixels)
        .map(|(a, b)| (luminance(*a) - luminance(b.map(|c| c.clamp(0.0, 1.0)))).abs())
        .collect();
    let mut sorted = errors.clone();
    sorted.sort_by(f64::total_cmp);
    let scale = sorted[(sorted.len() * 99) / 100].max(0.05);
    (
        errors.iter().map(|&e| heat_color(e / scale)).collect(),
        scale,
    )
}

/// Truth blocks darker than this fraction of the truth's mean luminance are not judged in the
/// bias map: their ratio would be mostly the truth's noise and the 8-bit steps.
pub const BIAS_FLOOR: f64 = 0.02;

/// How far off a block counts as biased in the bias map's summary.
pub const BIAS_TOLERANCE: f64 = 0.1;

/// The side of the bias map's blocks in pixels: a fortieth of the image's longer side, at
/// least 4, so that a block averages away most of the truth's noise and still lies on one
/// surface.
pub fn bias_block(width: u32, height: u32) -> u32 {
    (width.max(height) / 40).max(4)
}

/// The bias map's ends, display RGB: the VCT at half the truth and at twice.
const BIAS_DARKER: [f64; 3] = [0.13, 0.32, 0.85];
const BIAS_BRIGHTER: [f64; 3] = [0.85, 0.12, 0.1];

/// The bias map's ramp as a CSS gradient, for the report's scale.
fn bias_gradient() -> String {
    let css = |c: [f64; 3]| {
        let [r, g, b] = c.map(|v| (v * 255.0).round() as u32);
        format!("rgb({r},{g},{b})")
    };
    format!(
        "linear-gradient(to right, {}, white, {})",
        css(BIAS_DARKER),
        css(BIAS_BRIGHTER)
    )
}

/// The diverging ramp of the bias map for `x = log2(VCT/truth)`: white where they agree,
/// toward blue where the VCT is darker (full at half the truth), toward red where it is
/// brighter (full at twice), as display RGB.
fn bias_color(x: f64) -> u32 {
    let x = x.clamp(-1.0, 1.0);
    let end = if x < 0.0 { BIAS_DARKER } else { BIAS_BRIGHTER };
    let [r, g, b] = end.map(|e: f64| ((1.0 + (e - 1.0) * x.abs()) * 255.0).round() as u32);
    r | (g << 8) | (b << 16) | (255 << 24)
}

/// Where the VCT is biased against the truth: the brightness ratio VCT/truth of each block of
/// [`bias_block`] pixels (of their mean luminances) on a blue–white–red ramp, mid-grey where
/// the truth's block is darker than [`BIAS_FLOOR`] of its mean. Also returns the fraction of
/// the truth's light in the judged blocks that lies in blocks more than [`BIAS_TOLERANCE`] off,
/// or `None` when no block is bright enough to judge.
pub fn bias_map(vct: &[u32], truth: &TruthImage, gamma: f32) -> (Vec<u32>, Option<f64>) {
    let (w, h) = (truth.width as usize, truth.height as usize);
    let block = bias_block(truth.width, truth.height) as usize;
    let v = decode_display(vct, gamma);
    let (bw, bh) = (w.div_ceil(block), h.div_ceil(block));
    // Per block: the sums of the VCT's and the truth's luminance.
    let mut sums = vec![(0.0f64, 0.0f64); bw * bh];
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            let t = luminance(truth.pixels[i].map(|c| c.clamp(0.0, 1.0)));
            let s = &mut sums[(y / block) * bw + x / block];
            s.0 += luminance(v[i]);
            s.1 += t;
        }
    }
    let mean: f64 = sums.iter().map(|s| s.1).sum::<f64>() / (w * h) as f64;
    let grey = 0x80 | (0x80 << 8) | (0x80 << 16) | (255 << 24);
    let mut judged = 0.0;
    let mut off = 0.0;
    let colors: Vec<u32> = (0..bw * bh)
        .map(|b| {
            let (vs, ts) = sums[b];
            let pixels = (block.min(w - (b % bw) * block) * block.min(h - (b / bw) * block)) as f64;
            if ts / pixels <= BIAS_FLOOR * mean {
                return grey;
            }
            let ratio = vs / ts;
            judged += ts;
            if (ratio - 1.0).abs() > BIAS_TOLERANCE {
                off += ts;
            }
            // A black VCT block against a lit truth is as far off as the ramp goes.
            bias_color(if ratio > 0.0 { ratio.log2() } else { -1.0 })
        })
        .collect();
    let map = (0..w * h)
        .map(|i| colors[(i / w / block) * bw + (i % w) / block])
        .collect();
    (map, (judged > 0.0).then(|| off / judged))
}

/// `&`, `<`, `>` and `"` as HTML entities, for text from the user (a scene's name).
pub fn escape_html(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// What the report shows.
pub struct Report<'a> {
    pub vct: &'a [u32],
    pub truth: &'a TruthImage,
    /// What is known of the truth: `512 spp, 1 bounces`, or where it came from.
    pub truth_label: &'a str,
    pub gamma: f32,
    pub metrics: &'a Metrics,
    /// The noise test, when the truth has a standard error.
    pub noise: Option<&'a NoiseTest>,
    /// HTML shown under the numbers.
    pub notes: &'a str,
}

/// The report folder: `vct.png`, `truth.png`, `error.png`, `bias.png` and an `index.html`
/// with the numbers and the maps' colour scales. Returns the bias map's summary (see
/// [`bias_map`]).
pub fn write_report(dir: &Path, title: &str, r: &Report<'_>) -> Result<Option<f64>> {
    let (vct, truth, gamma, m) = (r.vct, r.truth, r.gamma, r.metrics);
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let (w, h) = (truth.width, truth.height);
    write_png(&dir.join("vct.png"), w, h, vct)?;
    write_png(&dir.join("truth.png"), w, h, &display_rgba8(truth, gamma))?;
    let (heat, scale) = heatmap(vct, truth, gamma);
    write_png(&dir.join("error.png"), w, h, &heat)?;
    let (bias, summary) = bias_map(vct, truth, gamma);
    write_png(&dir.join("bias.png"), w, h, &bias)?;
    let off = match summary {
        Some(f) => format!(
            "{:.0}% of the truth's light lies in blocks more than {:.0}% off",
            100.0 * f,
            100.0 * BIAS_TOLERANCE
        ),
        None => "the truth is too dark to judge anywhere".to_string(),
    };
    // |z| on the same ramp, white at 6 standard errors.
    let z_figure = match r.noise {
        Some(noise) => {
            let map: Vec<u32> = noise.z.iter().map(|z| heat_color(z / 6.0)).collect();
            write_png(&dir.join("zscore.png"), w, h, &map)?;
            format!(
                r#"<figure><img src="zscore.png" alt="z-score map"><div class="scale"></div><div class="ticks"><span>0</span><span>3σ</span><span>6σ</span></div><figcaption>|VCT − truth| in standard errors of the truth: {:.1}% of pixels beyond 3σ</figcaption></figure>"#,
                100.0 * noise.beyond_3_sigma
            )
        }
        None => String::new(),
    };
    let title = escape_html(title);
    let mut html = String::new();
    let _ = write!(
        html,
        r#"<!doctype html>
<html><head><meta charset="utf-8"><title>{title}</title>
<style>body{{font-family:sans-serif;margin:2em;background:#f4f4f4}} figure{{display:inline-block;margin:0 1em 1em 0;vertical-align:top}}
img{{width:{iw}px;image-rendering:pixelated;border:1px solid #888}} table{{border-collapse:collapse}} td,th{{padding:.3em .8em;border:1px solid #bbb;text-align:right}}
.scale{{width:{iw}px;height:12px;border:1px solid #888;background:{gradient}}} .ticks{{width:{iw}px;display:flex;justify-content:space-between;font-size:.85em}}
.bias{{width:{iw}px;height:12px;border:1px solid #888;background:{bias_gradient}}}</style>
</head><body>
<h1>{title}</h1>
<figure><img src="vct.png" alt="voxel cone tracing"><figcaption>Voxel cone tracing</figcaption></figure>
<figure><img src="truth.png" alt="path traced truth"><figcaption>Path-traced truth ({label})</figcaption></figure>
<figure><img src="error.png" alt="error heatmap"><div class="scale"></div><div class="ticks"><span>0</span><span>{half:.3}</span><span>{scale:.3}</span></div><figcaption>|luminance error|: white from the 99th percentile (at least 0.05) up</figcaption></figure>
<figure><img src="bias.png" alt="bias map"><div class="bias"></div><div class="ticks"><span>½×</span><span>1×</span><span>2×</span></div><figcaption>brightness VCT/truth per {block}×{block} block, grey where the truth is dark: {off}</figcaption></figure>
{z_figure}
<table><tr><th>RMSE</th><th>relative MSE</th><th>PSNR</th><th>SSIM</th><th>brightness VCT/truth</th><th>mean luminance VCT / truth</th></tr>
<tr><td>{rmse:.4}</td><td>{rel:.4}</td><td>{psnr:.2} dB</td><td>{ssim:.4}</td><td>{bright:.3}</td><td>{lv:.5} / {lt:.5}</td></tr></table>
<p>{notes}</p>
</body></html>
"#,
        iw = w.clamp(160, 480),
        gradient = heat_gradient(),
        bias_gradient = bias_gradient(),
        block = bias_block(w, h),
        label = escape_html(r.truth_label),
        half = scale / 2.0,
        notes = r.notes,
        rmse = m.rmse,
        rel = m.rel_mse,
        psnr = m.psnr_db,
        ssim = m.ssim,
        bright = m.brightness_ratio,
        lv = m.vct_luminance,
        lt = m.truth_luminance,
    );
    write_atomic(&dir.join("index.html"), html.as_bytes())?;
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A display pixel of grey level `g` (8-bit, all three channels).
    fn grey(g: u32) -> u32 {
        g | (g << 8) | (g << 16) | (255 << 24)
    }

    /// Each block is coloured by its own ratio: white where the VCT equals the truth, full red
    /// where it is twice as bright, full blue where it is black, grey where the truth is dark;
    /// the summary weighs the off blocks by the truth's light.
    #[test]
    fn the_bias_map_colours_each_block_by_its_ratio() {
        // 16×4 pixels: four 4×4 blocks.
        let (w, h) = (16u32, 4u32);
        assert_eq!(bias_block(w, h), 4);
        // The truth: display 128's linear value at gamma 2 in the first three blocks, black
        // in the last.
        let lit = (128.0f32 / 255.0).powi(2);
        let truth = TruthImage {
            width: w,
            height: h,
            pixels: (0..w * h)
                .map(|i| match i % w < 12 {
                    true => [lit; 3],
                    false => [0.0; 3],
                })
                .collect(),
            spp: 1,
            std_error: None,
        };
        // Equal, over twice as bright (182² / 128² = 2.02: the ramp's end), black.
        let vct: Vec<u32> = (0..w * h)
            .map(|i| match i % w {
                0..4 => grey(128),
                4..8 => grey(182),
                _ => grey(0),
            })
            .collect();
        let (map, off) = bias_map(&vct, &truth, 2.0);
        let at = |x: u32| map[(2 * w + x) as usize];
        assert_eq!(at(1), bias_color(0.0), "agreeing block");
        assert_eq!(at(1) & 0xffffff, 0xffffff, "white where they agree");
        assert_eq!(at(5), bias_color(1.0), "twice as bright: full red");
        assert_eq!(
            at(9),
            bias_color(-1.0),
            "black against a lit truth: full blue"
        );
        assert_eq!(at(13) & 0xffffff, 0x808080, "dark truth: not judged");
        // Two of the three judged blocks, all equally lit, are more than 10% off.
        let off = off.expect("judged");
        assert!((off - 2.0 / 3.0).abs() < 1e-9, "{off}");
        // A truth dark everywhere judges nothing.
        let dark = TruthImage {
            pixels: vec![[0.0; 3]; (w * h) as usize],
            ..truth
        };
        assert_eq!(bias_map(&vct, &dark, 2.0).1, None);
    }
}
