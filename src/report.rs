//! The report folder of `compare`: the VCT image, the truth, a false-colour error heatmap and
//! an `index.html` with the numbers.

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

/// The report folder: `vct.png`, `truth.png`, `error.png` and an `index.html` with the numbers
/// and the error's colour scale.
pub fn write_report(dir: &Path, title: &str, r: &Report<'_>) -> Result<()> {
    let (vct, truth, gamma, m) = (r.vct, r.truth, r.gamma, r.metrics);
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let (w, h) = (truth.width, truth.height);
    write_png(&dir.join("vct.png"), w, h, vct)?;
    write_png(&dir.join("truth.png"), w, h, &display_rgba8(truth, gamma))?;
    let (heat, scale) = heatmap(vct, truth, gamma);
    write_png(&dir.join("error.png"), w, h, &heat)?;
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
.scale{{width:{iw}px;height:12px;border:1px solid #888;background:{gradient}}} .ticks{{width:{iw}px;display:flex;justify-content:space-between;font-size:.85em}}</style>
</head><body>
<h1>{title}</h1>
<figure><img src="vct.png" alt="voxel cone tracing"><figcaption>Voxel cone tracing</figcaption></figure>
<figure><img src="truth.png" alt="path traced truth"><figcaption>Path-traced truth ({label})</figcaption></figure>
<figure><img src="error.png" alt="error heatmap"><div class="scale"></div><div class="ticks"><span>0</span><span>{half:.3}</span><span>{scale:.3}</span></div><figcaption>|luminance error|: white from the 99th percentile (at least 0.05) up</figcaption></figure>
{z_figure}
<table><tr><th>RMSE</th><th>relative MSE</th><th>PSNR</th><th>SSIM</th><th>brightness VCT/truth</th><th>mean luminance VCT / truth</th></tr>
<tr><td>{rmse:.4}</td><td>{rel:.4}</td><td>{psnr:.2} dB</td><td>{ssim:.4}</td><td>{bright:.3}</td><td>{lv:.5} / {lt:.5}</td></tr></table>
<p>{notes}</p>
</body></html>
"#,
        iw = w.clamp(160, 480),
        gradient = heat_gradient(),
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
    write_atomic(&dir.join("index.html"), html.as_bytes())
}
