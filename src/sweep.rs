//! `conetrace sweep`: the VCT error against one truth over voxel resolutions, with its table
//! (printed and as `sweep.md`), `sweep.json`, the per-resolution images and the plot.

use std::path::Path;

use anyhow::Result;

use conetrace_reference::truth::TruthImage;
use conetrace_shared::{prepare, Prepared, Scene, Settings};

use crate::metrics::{metrics, Metrics};
use crate::output::write_atomic;
use crate::plot::write_sweep_plot;
use crate::report::bias_map;
use crate::truth_file::{write_truth, Provenance};
use crate::write_png;

/// The Markdown table's header; [`table_row`] gives its rows.
pub const TABLE_HEADER: &str = "| voxels | RMSE | relative MSE | PSNR dB | SSIM | brightness VCT/truth |\n|---:|---:|---:|---:|---:|---:|";

pub fn table_row(voxels: u32, m: &Metrics) -> String {
    format!(
        "| {voxels} | {:.4} | {:.4} | {:.2} | {:.4} | {:.3} |",
        m.rmse, m.rel_mse, m.psnr_db, m.ssim, m.brightness_ratio
    )
}

/// #9's brightness band: VCT's mean luminance within this of the truth's at every resolution.
pub const BRIGHTNESS_BAND: (f64, f64) = (0.95, 1.05);

/// What a sweep's rows say about the two targets that hold for any scene (#9): brightness
/// VCT/truth within [`BRIGHTNESS_BAND`] at every resolution, and RMSE that does not rise as the
/// grid gets finer. One Markdown line each, naming every miss and by how much; `rows` in the
/// order measured (resolutions rising).
pub fn target_lines(rows: &[(u32, Metrics)]) -> Vec<String> {
    let (lo, hi) = BRIGHTNESS_BAND;
    let band: Vec<String> = rows
        .iter()
        .filter_map(|(r, m)| {
            let b = m.brightness_ratio;
            let by = if b < lo { b - lo } else { b - hi };
            (!(lo..=hi).contains(&b)).then(|| format!("{r}³ at {b:.3} ({by:+.3})"))
        })
        .collect();
    let rises: Vec<String> = rows
        .windows(2)
        .filter(|w| w[1].1.rmse > w[0].1.rmse)
        .map(|w| {
            let by = 100.0 * (w[1].1.rmse / w[0].1.rmse - 1.0);
            format!("{}³ → {}³ by {by:.1}%", w[0].0, w[1].0)
        })
        .collect();
    let verdict = |misses: Vec<String>, what: &str| match misses.is_empty() {
        true => "met".to_string(),
        false => format!("missed: {what} {}", misses.join(", ")),
    };
    vec![
        format!(
            "- brightness VCT/truth within {lo}..{hi}: {}",
            verdict(band, "outside at")
        ),
        format!(
            "- RMSE non-increasing as the grid gets finer: {}",
            verdict(rises, "rises")
        ),
    ]
}

/// [`target_lines`] under a heading, as `sweep.md` ends and `sweep` prints them.
pub fn targets_section(rows: &[(u32, Metrics)]) -> String {
    let mut out = String::from("Targets:\n\n");
    for line in target_lines(rows) {
        out.push_str(&line);
        out.push('\n');
    }
    out
}

/// The Markdown table of a sweep, under a line naming the scene and the truth it was measured
/// against, and over the targets it meets and misses ([`targets_section`]).
pub fn markdown_table(
    scene: &Scene,
    truth: &TruthImage,
    provenance: Option<&Provenance>,
    rows: &[(u32, Metrics)],
) -> String {
    // A file's samples and bounces are known from its provenance only.
    let (spp, bounces) = match provenance {
        Some(p) => (p.spp.to_string(), p.bounces.to_string()),
        None if truth.spp > 0 => (truth.spp.to_string(), "unknown".into()),
        None => ("unknown".into(), "unknown".into()),
    };
    let mut out = format!(
        "`{}` at {}×{} against the path-traced truth ({spp} spp, {bounces} bounces):\n\n{TABLE_HEADER}\n",
        scene.name, truth.width, truth.height
    );
    for (r, m) in rows {
        out.push_str(&table_row(*r, m));
        out.push('\n');
    }
    out.push('\n');
    out.push_str(&targets_section(rows));
    out
}

/// Renders `scene` at every resolution with `render`, measures each against `truth`, and
/// writes `truth.exr` (with its `provenance`, when known), `vct<N>.png`, `bias<N>.png` (the
/// report's bias map), `sweep.md`,
/// `sweep.json` and `plot.svg` into `out_dir`; `row` is told each result as it comes.
pub fn sweep(
    scene: &Scene,
    settings: &Settings,
    (truth, provenance): (&TruthImage, Option<&Provenance>),
    resolutions: &[u32],
    out_dir: &Path,
    render: &dyn Fn(&Prepared) -> Result<Vec<u32>>,
    row: &mut dyn FnMut(u32, &Metrics),
) -> Result<Vec<(u32, Metrics)>> {
    write_truth(
        &out_dir.join("truth.exr"),
        truth,
        settings.gamma,
        provenance,
    )?;
    let mut rows = Vec::new();
    for &r in resolutions {
        let s = Settings {
            resolution: r,
            ..settings.clone()
        };
        let vct = render(&prepare(scene, &s)?)?;
        let (w, h) = (scene.camera.width, scene.camera.height);
        write_png(&out_dir.join(format!("vct{r}.png")), w, h, &vct)?;
        // Where it is too bright or too dark at this resolution (the report's map).
        let (bias, _) = bias_map(&vct, truth, settings.gamma);
        write_png(&out_dir.join(format!("bias{r}.png")), w, h, &bias)?;
        let m = metrics(&vct, truth, settings.gamma)?;
        row(r, &m);
        rows.push((r, m));
    }
    write_sweep_plot(&out_dir.join("plot.svg"), &rows)?;
    let table = markdown_table(scene, truth, provenance, &rows);
    write_atomic(&out_dir.join("sweep.md"), table.as_bytes())?;
    let json: Vec<serde_json::Value> = rows
        .iter()
        .map(|(r, m)| serde_json::json!({ "voxels": r, "metrics": m }))
        .collect();
    write_atomic(
        &out_dir.join("sweep.json"),
        serde_json::to_string_pretty(&json)?.as_bytes(),
    )?;
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(voxels: u32, rmse: f64, brightness_ratio: f64) -> (u32, Metrics) {
        let m = Metrics {
            rmse,
            brightness_ratio,
            ..Metrics::default()
        };
        (voxels, m)
    }

    /// Each miss is named with its resolution and by how much; a sweep inside the band with
    /// falling RMSE meets both.
    #[test]
    fn the_targets_name_every_miss() {
        let rows = [
            row(32, 0.030, 1.069),
            row(64, 0.022, 0.997),
            row(128, 0.024, 0.941),
            row(256, 0.021, 0.95),
        ];
        assert_eq!(
            target_lines(&rows),
            [
                "- brightness VCT/truth within 0.95..1.05: missed: outside at 32³ at 1.069 (+0.019), 128³ at 0.941 (-0.009)",
                "- RMSE non-increasing as the grid gets finer: missed: rises 64³ → 128³ by 9.1%",
            ]
        );
        let good = [row(32, 0.03, 0.96), row(64, 0.03, 1.05)];
        assert!(target_lines(&good).iter().all(|l| l.ends_with(": met")));
    }
}
