//! SVG plots: a run's measured signals with their references and its plant inputs, and the
//! overlay of one signal across the runs of a sweep. (SVG needs no fonts on the machine.)

use std::path::Path;

use anyhow::{Result, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::engine::Recording;

/// One panel of a run plot: the named signals against time.
#[derive(Debug, Clone)]
pub struct Panel {
    pub title: String,
    pub signals: Vec<String>,
}

/// A labelled time series.
#[derive(Debug, Clone)]
pub struct Curve {
    pub label: String,
    pub t: Vec<f64>,
    pub y: Vec<f64>,
}

const COLORS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

/// Draws the panels of a run stacked vertically into an SVG file.
pub fn plot_svg(recording: &Recording, panels: &[Panel], path: &Path) -> Result<()> {
    let Some(t) = recording.column("time") else {
        return Err(anyhow!("the recording has no time column"));
    };
    if t.len() < 2 || panels.is_empty() {
        return Ok(());
    }
    let root = SVGBackend::new(path, (900, 320 * panels.len() as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_error(path, &e))?;
    for (panel, area) in panels.iter().zip(root.split_evenly((panels.len(), 1))) {
        let curves: Vec<Curve> = panel
            .signals
            .iter()
            .filter_map(|name| {
                let unit = &recording.signals.iter().find(|s| &s.name == name)?.unit;
                Some(Curve {
                    label: format!("{name} [{unit}]"),
                    t: t.clone(),
                    y: recording.column(name)?,
                })
            })
            .collect();
        draw_panel(&area, &panel.title, &curves).map_err(|e| plot_error(path, &e))?;
    }
    root.present().map_err(|e| plot_error(path, &e))
}

/// Draws the curves in one panel into an SVG file.
pub fn plot_overlay(curves: &[Curve], title: &str, path: &Path) -> Result<()> {
    let root = SVGBackend::new(path, (900, 480)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_error(path, &e))?;
    draw_panel(&root, title, curves).map_err(|e| plot_error(path, &e))?;
    root.present().map_err(|e| plot_error(path, &e))
}

fn plot_error(path: &Path, e: &dyn std::fmt::Display) -> anyhow::Error {
    anyhow!("plotting '{}': {e}", path.display())
}

type DrawResult =
    Result<(), DrawingAreaErrorKind<<SVGBackend<'static> as DrawingBackend>::ErrorType>>;

fn draw_panel(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    title: &str,
    curves: &[Curve],
) -> DrawResult {
    let finite = |v: &&f64| v.is_finite();
    let (t0, t1) = curves
        .iter()
        .flat_map(|c| c.t.iter().filter(finite))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    let (lo, hi) = curves
        .iter()
        .flat_map(|c| c.y.iter().filter(finite))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    if !(t0.is_finite() && t1 > t0 && lo.is_finite()) {
        return Ok(());
    }
    let pad = ((hi - lo) * 0.08).max(1e-9);
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(60)
        .build_cartesian_2d(t0..t1, (lo - pad)..(hi + pad))?;
    chart.configure_mesh().x_desc("time [s]").draw()?;
    for (i, c) in curves.iter().enumerate() {
        let color = COLORS[i % COLORS.len()];
        chart
            .draw_series(LineSeries::new(
                c.t.iter().copied().zip(c.y.iter().copied()),
                color.stroke_width(2),
            ))?
            .label(c.label.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
}
