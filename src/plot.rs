//! The sweep's plot: RMSE (left axis) and the brightness ratio (right axis) over the voxel
//! resolution on a log₂ axis, as an SVG drawn by `plotters`.

use std::path::Path;

use anyhow::{anyhow, Result};
use plotters::prelude::*;

use crate::metrics::Metrics;
use crate::output::write_atomic;

/// Writes the plot of `rows` (resolution, metrics) to `path`.
pub fn write_sweep_plot(path: &Path, rows: &[(u32, Metrics)]) -> Result<()> {
    let mut svg = String::new();
    draw(&mut svg, rows).map_err(|e| anyhow!("drawing {}: {e}", path.display()))?;
    write_atomic(path, svg.as_bytes())
}

fn draw(svg: &mut String, rows: &[(u32, Metrics)]) -> Result<(), Box<dyn std::error::Error>> {
    let root = SVGBackend::with_string(svg, (640, 400)).into_drawing_area();
    root.fill(&WHITE)?;
    // x is log₂ of the resolution, so each doubling is one step; labels show the resolution.
    let log2 = |r: u32| (r as f64).log2();
    let (x0, x1) = (log2(rows[0].0) - 0.5, log2(rows[rows.len() - 1].0) + 0.5);
    let top = |f: fn(&Metrics) -> f64| rows.iter().map(|(_, m)| f(m)).fold(0.0, f64::max) * 1.15;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "VCT against the truth over voxel resolution",
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .right_y_label_area_size(60)
        .build_cartesian_2d(x0..x1, 0.0..top(|m| m.rmse))?
        .set_secondary_coord(x0..x1, 0.0..top(|m| m.brightness_ratio));
    chart
        .configure_mesh()
        .x_desc("voxel resolution")
        .y_desc("RMSE")
        .x_labels(((x1 - x0) * 2.0) as usize + 1)
        .x_label_formatter(&|v| {
            // Only whole powers of two are resolutions.
            if (v - v.round()).abs() < 1e-6 {
                format!("{}³", 2f64.powf(v.round()))
            } else {
                String::new()
            }
        })
        .light_line_style(WHITE)
        .draw()?;
    chart
        .configure_secondary_axes()
        .y_desc("brightness VCT/truth")
        .draw()?;
    let rmse: Vec<(f64, f64)> = rows.iter().map(|(r, m)| (log2(*r), m.rmse)).collect();
    let bright: Vec<(f64, f64)> = rows
        .iter()
        .map(|(r, m)| (log2(*r), m.brightness_ratio))
        .collect();
    chart
        .draw_series(LineSeries::new(rmse.clone(), BLUE.stroke_width(2)))?
        .label("RMSE (left)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE));
    chart.draw_series(rmse.iter().map(|&p| Circle::new(p, 4, BLUE.filled())))?;
    chart
        .draw_secondary_series(LineSeries::new(bright.clone(), RED.stroke_width(2)))?
        .label("brightness VCT/truth (right)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED));
    chart.draw_secondary_series(bright.iter().map(|&p| Circle::new(p, 4, RED.filled())))?;
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}
