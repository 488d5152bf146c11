//! How far voxel cone tracing is from the Monte Carlo truth: error metrics, a false-colour
//! heatmap, an HTML report, the resolution sweep's plot, and the scene exporter that lets
//! other renderers render exactly the same scene.
//!
//! Images are compared in linear radiance on the display range: the VCT's 8-bit output is
//! decoded with its gamma, the truth is clamped to `0..=1` as the VCT's output is.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{bail, Context, Result};
use serde::Serialize;

use conetrace_reference::truth::{display_rgba8, TruthImage};
use conetrace_shared::fixed::channel8;
use conetrace_shared::material::specular_exponent;
use conetrace_shared::Scene;

use crate::output::{write_atomic, write_image};
use crate::write_png;

/// Smallest image side the metrics accept: one SSIM window.
pub const MIN_METRIC_SIDE: u32 = 8;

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
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Metrics {
    /// Root mean squared error of linear RGB in `0..=1`.
    pub rmse: f64,
    /// Mean of `(vct − truth)² / (truth² + 0.01)`: relative error, robust in the darks.
    pub rel_mse: f64,
    /// `10·log10(1 / MSE)`, peak 1.
    pub psnr_db: f64,
    /// Structural similarity of the display luminance (8×8 windows, stride 4), 1 = identical.
    pub ssim: f64,
    /// Mean VCT luminance over mean truth luminance: brightness drift.
    pub brightness_ratio: f64,
}

/// Linear RGB of an 8-bit display image with the given gamma.
pub fn decode_display(pixels: &[u32], gamma: f32) -> Vec<[f32; 3]> {
    pixels
        .iter()
        .map(|&p| [0, 1, 2].map(|c| (channel8(p, c) as f32 / 255.0).powf(gamma)))
        .collect()
}

fn luminance(c: [f32; 3]) -> f64 {
    0.2126 * c[0] as f64 + 0.7152 * c[1] as f64 + 0.0722 * c[2] as f64
}

/// SSIM of two luminance images (Wang et al. 2004), mean over 8×8 windows at stride 4.
fn ssim(a: &[f64], b: &[f64], width: usize, height: usize) -> f64 {
    let (c1, c2) = (0.01f64.powi(2), 0.03f64.powi(2));
    let (mut total, mut windows) = (0.0, 0);
    let win = 8.min(width).min(height);
    for y0 in (0..=height - win).step_by(4) {
        for x0 in (0..=width - win).step_by(4) {
            let at = |img: &[f64], i: usize| img[(y0 + i / win) * width + x0 + i % win];
            let n = (win * win) as f64;
            let (ma, mb) = (
                (0..win * win).map(|i| at(a, i)).sum::<f64>() / n,
                (0..win * win).map(|i| at(b, i)).sum::<f64>() / n,
            );
            let (mut va, mut vb, mut cov) = (0.0, 0.0, 0.0);
            for i in 0..win * win {
                let (da, db) = (at(a, i) - ma, at(b, i) - mb);
                va += da * da;
                vb += db * db;
                cov += da * db;
            }
            let (va, vb, cov) = (va / (n - 1.0), vb / (n - 1.0), cov / (n - 1.0));
            total += ((2.0 * ma * mb + c1) * (2.0 * cov + c2))
                / ((ma * ma + mb * mb + c1) * (va + vb + c2));
            windows += 1;
        }
    }
    total / windows.max(1) as f64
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
        ),
        brightness_ratio: lv / lt,
    };
    let all = [m.rmse, m.rel_mse, m.psnr_db, m.ssim, m.brightness_ratio];
    if !all.iter().all(|v| v.is_finite()) {
        bail!("a metric is not finite: {m:?}");
    }
    Ok(m)
}

/// A perceptually ordered ramp black → purple → orange → yellow → white, for `x` in `0..=1`.
fn heat_color(x: f64) -> u32 {
    let stops = [
        (0.0, [0.0, 0.0, 0.0]),
        (0.3, [0.35, 0.05, 0.55]),
        (0.6, [0.9, 0.3, 0.1]),
        (0.85, [1.0, 0.85, 0.1]),
        (1.0, [1.0, 1.0, 1.0]),
    ];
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

/// `&`, `<`, `>` and `"` as HTML entities, for text from the user (a scene's name).
pub fn escape_html(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The report folder: `vct.png`, `truth.png`, `error.png` and an `index.html` with the numbers.
pub fn write_report(
    dir: &Path,
    title: &str,
    vct: &[u32],
    truth: &TruthImage,
    gamma: f32,
    m: &Metrics,
    notes: &str,
) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let (w, h) = (truth.width, truth.height);
    write_png(&dir.join("vct.png"), w, h, vct)?;
    write_png(&dir.join("truth.png"), w, h, &display_rgba8(truth, gamma))?;
    let (heat, scale) = heatmap(vct, truth, gamma);
    write_png(&dir.join("error.png"), w, h, &heat)?;
    let title = escape_html(title);
    let mut html = String::new();
    let _ = write!(
        html,
        r#"<!doctype html>
<html><head><meta charset="utf-8"><title>{title}</title>
<style>body{{font-family:sans-serif;margin:2em;background:#f4f4f4}} figure{{display:inline-block;margin:0 1em 1em 0}}
img{{width:{iw}px;image-rendering:pixelated;border:1px solid #888}} table{{border-collapse:collapse}} td,th{{padding:.3em .8em;border:1px solid #bbb;text-align:right}}</style>
</head><body>
<h1>{title}</h1>
<figure><img src="vct.png" alt="voxel cone tracing"><figcaption>Voxel cone tracing</figcaption></figure>
<figure><img src="truth.png" alt="path traced truth"><figcaption>Path-traced truth ({spp} spp)</figcaption></figure>
<figure><img src="error.png" alt="error heatmap"><figcaption>|luminance error|, black 0 → white {scale:.3}</figcaption></figure>
<table><tr><th>RMSE</th><th>relative MSE</th><th>PSNR</th><th>SSIM</th><th>brightness VCT/truth</th></tr>
<tr><td>{rmse:.4}</td><td>{rel:.4}</td><td>{psnr:.2} dB</td><td>{ssim:.4}</td><td>{bright:.3}</td></tr></table>
<p>{notes}</p>
</body></html>
"#,
        iw = w.clamp(160, 480),
        spp = truth.spp,
        rmse = m.rmse,
        rel = m.rel_mse,
        psnr = m.psnr_db,
        ssim = m.ssim,
        bright = m.brightness_ratio,
    );
    write_atomic(&dir.join("index.html"), html.as_bytes())
}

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

/// A line plot of `series` (each a list of `(x, y)`) on log₂ x, one colour each, with dots.
pub fn plot(width: u32, height: u32, series: &[(u32, Vec<(f64, f64)>)]) -> Vec<u32> {
    let mut img = vec![0xffff_ffffu32; (width * height) as usize];
    let margin = 30i64;
    let (xs, ys): (Vec<f64>, Vec<f64>) = series
        .iter()
        .flat_map(|(_, s)| s.iter().map(|&(x, y)| (x.log2(), y)))
        .unzip();
    let (x0, x1) = (
        xs.iter().cloned().fold(f64::MAX, f64::min),
        xs.iter().cloned().fold(f64::MIN, f64::max),
    );
    let (y1, y0) = (ys.iter().cloned().fold(f64::MIN, f64::max) * 1.1, 0.0);
    let to_px = |x: f64, y: f64| {
        let px =
            margin as f64 + (x - x0) / (x1 - x0).max(1e-9) * (width as i64 - 2 * margin) as f64;
        let py = (height as i64 - margin) as f64
            - (y - y0) / (y1 - y0).max(1e-9) * (height as i64 - 2 * margin) as f64;
        (px.round() as i64, py.round() as i64)
    };
    let mut put = |x: i64, y: i64, c: u32| {
        if x >= 0 && y >= 0 && x < width as i64 && y < height as i64 {
            img[(y as u32 * width + x as u32) as usize] = c;
        }
    };
    for x in margin..width as i64 - margin {
        put(x, height as i64 - margin, 0xff00_0000);
    }
    for y in margin..height as i64 - margin {
        put(margin, y, 0xff00_0000);
    }
    for (color, s) in series {
        let pts: Vec<(i64, i64)> = s.iter().map(|&(x, y)| to_px(x.log2(), y)).collect();
        for w in pts.windows(2) {
            let steps = (w[1].0 - w[0].0).abs().max((w[1].1 - w[0].1).abs()).max(1);
            for i in 0..=steps {
                let x = w[0].0 + (w[1].0 - w[0].0) * i / steps;
                let y = w[0].1 + (w[1].1 - w[0].1) * i / steps;
                put(x, y, *color);
                put(x, y + 1, *color);
            }
        }
        for &(x, y) in &pts {
            for dy in -3..=3 {
                for dx in -3..=3 {
                    put(x + dx, y + dy, *color);
                }
            }
        }
    }
    img
}
