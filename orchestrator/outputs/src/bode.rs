//! Bode plots as SVG (plotters' SVG backend: text is written as SVG `<text>`, so no font files
//! are needed on the machine).

use control_math::freq::Bode;
use plotters::prelude::*;
use std::path::Path;

const COLORS: [RGBColor; 6] = [BLUE, RED, GREEN, MAGENTA, CYAN, BLACK];

/// Why a Bode plot could not be drawn or written.
#[derive(Debug, thiserror::Error)]
pub enum BodeError {
    #[error("invalid argument: nothing to plot")]
    NoCurves,
    /// Plotters' message.
    #[error("output: {0}")]
    Draw(String),
}

type Result<T> = std::result::Result<T, BodeError>;

fn err<E: std::fmt::Display>(e: E) -> BodeError {
    BodeError::Draw(e.to_string())
}

/// Writes magnitude (dB) and phase (degrees) panels of the named curves to `path`, with a
/// horizontal marker line at `phase_marker` degrees (e.g. −180) if given.
pub fn bode_svg(
    path: &Path,
    title: &str,
    curves: &[(String, Bode)],
    phase_marker: Option<f64>,
) -> Result<()> {
    let first = curves.first().ok_or(BodeError::NoCurves)?;
    let (w0, w1) = (first.1.omega[0], first.1.omega[first.1.omega.len() - 1]);
    let finite = |v: &[f64]| {
        v.iter()
            .copied()
            .filter(|x| x.is_finite())
            .collect::<Vec<_>>()
    };
    let range = |sel: &dyn Fn(&Bode) -> &Vec<f64>| {
        let all: Vec<f64> = curves.iter().flat_map(|(_, b)| finite(sel(b))).collect();
        let lo = all.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = all.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let pad = ((hi - lo) * 0.05).max(1.0);
        (lo - pad, hi + pad)
    };
    let (m0, m1) = range(&|b| &b.mag_db);
    let (p0, p1) = range(&|b| &b.phase_deg);
    let root = SVGBackend::new(path, (900, 700)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let (top, bottom) = root.split_vertically(350);
    let mut mag = ChartBuilder::on(&top)
        .caption(title, ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(60)
        .build_cartesian_2d((w0..w1).log_scale(), m0..m1)
        .map_err(err)?;
    mag.configure_mesh()
        .y_desc("magnitude (dB)")
        .draw()
        .map_err(err)?;
    let mut ph = ChartBuilder::on(&bottom)
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d((w0..w1).log_scale(), p0..p1)
        .map_err(err)?;
    ph.configure_mesh()
        .x_desc("ω (rad/s)")
        .y_desc("phase (deg)")
        .draw()
        .map_err(err)?;
    for (i, (name, b)) in curves.iter().enumerate() {
        let c = COLORS[i % COLORS.len()];
        let pts = |v: &Vec<f64>| {
            b.omega
                .iter()
                .copied()
                .zip(v.iter().copied())
                .filter(|p| p.1.is_finite())
                .collect::<Vec<_>>()
        };
        mag.draw_series(LineSeries::new(pts(&b.mag_db), c))
            .map_err(err)?
            .label(name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c));
        ph.draw_series(LineSeries::new(pts(&b.phase_deg), c))
            .map_err(err)?;
    }
    mag.draw_series(LineSeries::new(vec![(w0, 0.0), (w1, 0.0)], BLACK.mix(0.4)))
        .map_err(err)?;
    if let Some(pm) = phase_marker {
        ph.draw_series(LineSeries::new(vec![(w0, pm), (w1, pm)], BLACK.mix(0.4)))
            .map_err(err)?;
    }
    mag.configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE.mix(0.8))
        .draw()
        .map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}
