//! `conetrace sweep`: the VCT error against one truth over voxel resolutions, with its table
//! (printed and as `sweep.md`), `sweep.json`, the per-resolution images and the plot.

use std::path::Path;

use anyhow::Result;

use conetrace_reference::truth::TruthImage;
use conetrace_shared::{prepare, Prepared, Scene, Settings};

use crate::metrics::{metrics, Metrics};
use crate::output::write_atomic;
use crate::plot::write_sweep_plot;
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

/// The Markdown table of a sweep, under a line naming the scene and the truth it was measured
/// against.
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
    out
}

/// Renders `scene` at every resolution with `render`, measures each against `truth`, and
/// writes `truth.exr` (with its `provenance`, when known), `vct<N>.png`, `sweep.md`,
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
