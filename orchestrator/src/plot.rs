//! SVG plots of a recording: each measured signal with its reference, and the plant inputs.

use std::path::Path;

use anyhow::{Result, anyhow};
use plotters::prelude::*;

use crate::engine::Recording;

/// One panel: the named signals against time.
#[derive(Debug, Clone)]
pub struct Panel {
    pub title: String,
    pub signals: Vec<String>,
}

const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

/// Draws the panels stacked vertically into an SVG file.
pub fn plot_svg(recording: &Recording, panels: &[Panel], path: &Path) -> Result<()> {
    let t = recording
        .column("time")
        .ok_or_else(|| anyhow!("the recording has no time column"))?;
    if t.len() < 2 || panels.is_empty() {
        return Ok(());
    }
    let height = 320 * panels.len() as u32;
    let root = SVGBackend::new(path, (900, height)).into_drawing_area();
    let err = |e: &dyn std::fmt::Display| anyhow!("plotting '{}': {e}", path.display());
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let areas = root.split_evenly((panels.len(), 1));
    let (t0, t1) = (t[0], t[t.len() - 1]);
    for (panel, area) in panels.iter().zip(areas) {
        let series: Vec<(String, Vec<f64>)> = panel
            .signals
            .iter()
            .filter_map(|name| {
                let unit = recording
                    .signals
                    .iter()
                    .find(|s| &s.name == name)?
                    .unit
                    .clone();
                Some((format!("{name} [{unit}]"), recording.column(name)?))
            })
            .collect();
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for (_, ys) in &series {
            for &y in ys.iter().filter(|y| y.is_finite()) {
                lo = lo.min(y);
                hi = hi.max(y);
            }
        }
        if !lo.is_finite() {
            continue;
        }
        let pad = ((hi - lo) * 0.08).max(1e-9);
        let mut chart = ChartBuilder::on(&area)
            .caption(&panel.title, ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(60)
            .build_cartesian_2d(t0..t1, (lo - pad)..(hi + pad))
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc("time [s]")
            .draw()
            .map_err(|e| err(&e))?;
        for (i, (label, ys)) in series.iter().enumerate() {
            let color = COLORS[i % COLORS.len()];
            chart
                .draw_series(LineSeries::new(
                    t.iter().copied().zip(ys.iter().copied()),
                    color.stroke_width(2),
                ))
                .map_err(|e| err(&e))?
                .label(label.clone())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| err(&e))?;
    }
    root.present().map_err(|e| err(&e))?;
    Ok(())
}
