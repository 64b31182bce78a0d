//! SVG plots: a run's measured signals with their references and its plant inputs, and the
//! overlay of one signal across the runs of a sweep. (SVG needs no fonts on the machine.)
//!
//! Plots of long runs stay small and quick: while the run goes, [`MinMaxDecimator`] keeps, per
//! bucket of consecutive samples, each signal's minimum and maximum (with their times), in a
//! fixed number of buckets (two per pixel column of the plot; when they are full, neighbours
//! merge and a bucket spans twice as many samples). At drawing time the points are reduced to
//! one minimum and one maximum per pixel column of the chart ([`per_pixel_column`]). Every peak
//! is drawn, and a curve has at most two points per pixel column whatever the run's length.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use cosim_core::engine::Signal;
use cosim_core::observer::{Observer, Outcome, RecordingError};

/// A plot that could not be drawn or written: the file and what the plotting backend said.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("plotting '{}': {message}", path.display())]
pub struct PlotError {
    /// The SVG file.
    pub path: PathBuf,
    /// The backend's message.
    pub message: String,
}

type Result<T, E = PlotError> = std::result::Result<T, E>;

/// Width of the SVG images in pixels.
pub const WIDTH: u32 = 900;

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

/// Extremes of one signal in one bucket (times NaN while no finite value was seen).
#[derive(Debug, Clone, Copy)]
struct Extrema {
    min_t: f64,
    min: f64,
    max_t: f64,
    max: f64,
}

impl Extrema {
    const EMPTY: Self = Self {
        min_t: f64::NAN,
        min: f64::INFINITY,
        max_t: f64::NAN,
        max: f64::NEG_INFINITY,
    };

    fn push(&mut self, t: f64, v: f64) {
        if !v.is_finite() {
            return;
        }
        if v < self.min {
            (self.min_t, self.min) = (t, v);
        }
        if v > self.max {
            (self.max_t, self.max) = (t, v);
        }
    }

    /// `self` is the earlier bucket; on ties the earlier sample stays.
    fn merge(self, later: Self) -> Self {
        let (min_t, min) = if later.min < self.min {
            (later.min_t, later.min)
        } else {
            (self.min_t, self.min)
        };
        let (max_t, max) = if later.max > self.max {
            (later.max_t, later.max)
        } else {
            (self.max_t, self.max)
        };
        Self {
            min_t,
            min,
            max_t,
            max,
        }
    }
}

/// Streaming min/max decimation of several signals sampled together, in bounded memory: at most
/// `capacity` buckets of `samples_per_bucket` consecutive samples each.
#[derive(Debug, Clone)]
pub struct MinMaxDecimator {
    columns: usize,
    capacity: usize,
    per_bucket: u64,
    in_last: u64,
    /// `buckets × columns`, bucket-major.
    extrema: Vec<Extrema>,
    t_first: f64,
    t_last: f64,
}

impl MinMaxDecimator {
    /// `capacity` is rounded up to an even number ≥ 2.
    pub fn new(columns: usize, capacity: usize) -> Self {
        Self {
            columns,
            capacity: capacity.max(2).next_multiple_of(2),
            per_bucket: 1,
            in_last: 0,
            extrema: Vec::new(),
            t_first: f64::NAN,
            t_last: f64::NAN,
        }
    }

    fn buckets(&self) -> usize {
        self.extrema.len().checked_div(self.columns).unwrap_or(0)
    }

    /// Adds one sample at time `t` of every signal: `value(j)` for column j.
    pub fn push(&mut self, t: f64, mut value: impl FnMut(usize) -> f64) {
        if self.t_first.is_nan() {
            self.t_first = t;
        }
        self.t_last = t;
        if self.columns == 0 {
            return;
        }
        if self.extrema.is_empty() || self.in_last == self.per_bucket {
            if self.buckets() == self.capacity {
                self.halve();
            }
            self.extrema
                .extend(std::iter::repeat_n(Extrema::EMPTY, self.columns));
            self.in_last = 0;
        }
        let start = self.extrema.len() - self.columns;
        for (j, e) in self.extrema[start..].iter_mut().enumerate() {
            e.push(t, value(j));
        }
        self.in_last += 1;
    }

    /// Merges neighbouring buckets (all full): half as many, each twice as long.
    fn halve(&mut self) {
        let c = self.columns;
        let pairs = self.buckets() / 2;
        for p in 0..pairs {
            for j in 0..c {
                self.extrema[p * c + j] =
                    self.extrema[2 * p * c + j].merge(self.extrema[(2 * p + 1) * c + j]);
            }
        }
        self.extrema.truncate(pairs * c);
        self.per_bucket *= 2;
    }

    /// Time of the first and the last sample.
    pub fn time_range(&self) -> Option<(f64, f64)> {
        (!self.t_first.is_nan()).then_some((self.t_first, self.t_last))
    }

    /// Column j's points in time order: each bucket's minimum and maximum.
    pub fn points(&self, j: usize) -> (Vec<f64>, Vec<f64>) {
        let (mut t, mut y) = (Vec::new(), Vec::new());
        if j >= self.columns {
            return (t, y);
        }
        for e in self.extrema.iter().skip(j).step_by(self.columns) {
            if e.min_t.is_nan() {
                continue;
            }
            let (a, b) = if e.min_t <= e.max_t {
                ((e.min_t, e.min), (e.max_t, e.max))
            } else {
                ((e.max_t, e.max), (e.min_t, e.min))
            };
            t.push(a.0);
            y.push(a.1);
            if a.0 != b.0 {
                t.push(b.0);
                y.push(b.1);
            }
        }
        (t, y)
    }
}

/// Reduces a time-ordered series to at most two points per pixel column (its minimum and
/// maximum there, in time order) for an x axis `t0..t1` that is `columns` pixels wide.
pub fn per_pixel_column(t: &[f64], y: &[f64], t0: f64, t1: f64, columns: u32) -> Vec<(f64, f64)> {
    let columns = columns.max(1);
    let span = t1 - t0;
    let column = |ti: f64| {
        if span > 0.0 {
            (((ti - t0) / span * f64::from(columns)).floor()).clamp(0.0, f64::from(columns - 1))
                as u32
        } else {
            0
        }
    };
    let mut out = Vec::new();
    let mut current: Option<(u32, Extrema)> = None;
    let flush = |c: Option<(u32, Extrema)>, out: &mut Vec<(f64, f64)>| {
        if let Some((_, e)) = c
            && !e.min_t.is_nan()
        {
            let (a, b) = if e.min_t <= e.max_t {
                ((e.min_t, e.min), (e.max_t, e.max))
            } else {
                ((e.max_t, e.max), (e.min_t, e.min))
            };
            out.push(a);
            if a.0 != b.0 {
                out.push(b);
            }
        }
    };
    for (&ti, &yi) in t.iter().zip(y) {
        let c = column(ti);
        match &mut current {
            Some((cc, e)) if *cc == c => e.push(ti, yi),
            _ => {
                flush(current.take(), &mut out);
                let mut e = Extrema::EMPTY;
                e.push(ti, yi);
                current = Some((c, e));
            }
        }
    }
    flush(current, &mut out);
    out
}

/// The run plot as an [`Observer`]: decimates the panels' signals while the run goes and draws
/// `plot.svg` at `finish`. A plot that cannot be drawn is not an error of the run: see
/// [`PlotRecorder::warning`].
#[derive(Debug)]
pub struct PlotRecorder {
    panels: Vec<Panel>,
    path: PathBuf,
    /// Tracked signals: name, unit, bus index.
    tracked: Vec<(String, String, usize)>,
    time: Option<usize>,
    decimator: MinMaxDecimator,
    warning: Option<String>,
}

impl PlotRecorder {
    pub fn new(panels: Vec<Panel>, path: impl Into<PathBuf>) -> Self {
        Self {
            panels,
            path: path.into(),
            tracked: Vec::new(),
            time: None,
            decimator: MinMaxDecimator::new(0, 2),
            warning: None,
        }
    }

    /// Why the plot was not drawn, if it was not.
    pub fn warning(&self) -> Option<&str> {
        self.warning.as_deref()
    }

    /// The decimated series of a plotted signal (label `name [unit]`).
    pub fn curve(&self, name: &str) -> Option<Curve> {
        let j = self.tracked.iter().position(|(n, _, _)| n == name)?;
        let (t, y) = self.decimator.points(j);
        Some(Curve {
            label: format!("{name} [{}]", self.tracked[j].1),
            t,
            y,
        })
    }

    fn draw(&self) -> Result<()> {
        let panels: Vec<(String, Vec<Curve>)> = self
            .panels
            .iter()
            .map(|p| {
                (
                    p.title.clone(),
                    p.signals.iter().filter_map(|s| self.curve(s)).collect(),
                )
            })
            .collect();
        let Some((t0, t1)) = self.decimator.time_range() else {
            return Ok(());
        };
        if t1 <= t0 || panels.is_empty() {
            return Ok(());
        }
        plot_panels(&panels, &self.path)
    }
}

impl Observer for PlotRecorder {
    fn start(&mut self, signals: &[Signal]) -> Result<(), RecordingError> {
        self.time = signals.iter().position(|s| s.name == "time");
        self.tracked.clear();
        for name in self.panels.iter().flat_map(|p| &p.signals) {
            if let Some(i) = signals.iter().position(|s| &s.name == name)
                && !self.tracked.iter().any(|(n, _, _)| n == name)
            {
                self.tracked
                    .push((name.clone(), signals[i].unit.clone(), i));
            }
        }
        self.decimator = MinMaxDecimator::new(self.tracked.len(), 2 * WIDTH as usize);
        Ok(())
    }

    fn step(&mut self, _step: u64, values: &[f64]) -> Result<(), RecordingError> {
        if let Some(time) = self.time {
            let tracked = &self.tracked;
            self.decimator.push(values[time], |j| values[tracked[j].2]);
        }
        Ok(())
    }

    fn finish(&mut self, _outcome: &Outcome) -> Result<(), RecordingError> {
        self.warning = self.draw().err().map(|e| format!("{e:#}"));
        Ok(())
    }
}

/// Draws panels of curves stacked vertically into an SVG file.
pub fn plot_panels(panels: &[(String, Vec<Curve>)], path: &Path) -> Result<()> {
    let root = SVGBackend::new(path, (WIDTH, 320 * panels.len() as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_error(path, &e))?;
    for ((title, curves), area) in panels.iter().zip(root.split_evenly((panels.len(), 1))) {
        draw_panel(&area, title, curves).map_err(|e| plot_error(path, &e))?;
    }
    root.present().map_err(|e| plot_error(path, &e))
}

/// Draws the curves in one panel into an SVG file.
pub fn plot_overlay(curves: &[Curve], title: &str, path: &Path) -> Result<()> {
    let root = SVGBackend::new(path, (WIDTH, 480)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_error(path, &e))?;
    draw_panel(&root, title, curves).map_err(|e| plot_error(path, &e))?;
    root.present().map_err(|e| plot_error(path, &e))
}

/// One panel of an envelope plot.
#[derive(Debug, Clone)]
pub struct EnvelopePanel {
    pub title: String,
    /// `(t, min, max)` per time column.
    pub band: Vec<(f64, f64, f64)>,
    pub band_label: String,
    pub nominal: Option<Curve>,
}

/// Draws envelopes, as in the papers' robustness figures: per panel, the band of a signal over
/// many runs, shaded, with the nominal run's curve on top.
pub fn plot_envelope(panels: &[EnvelopePanel], path: &Path) -> Result<()> {
    let root = SVGBackend::new(path, (WIDTH, 360 * panels.len() as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_error(path, &e))?;
    for (panel, area) in panels.iter().zip(root.split_evenly((panels.len(), 1))) {
        draw_envelope(&area, panel).map_err(|e| plot_error(path, &e))?;
    }
    root.present().map_err(|e| plot_error(path, &e))
}

type TimeChart<'a, 'b> =
    ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A titled chart over `t0..t1` s and `lo..hi` (padded by 8 %), with its mesh drawn.
fn time_chart<'a, 'b>(
    area: &'a DrawingArea<SVGBackend<'b>, Shift>,
    title: &str,
    (t0, t1): (f64, f64),
    (lo, hi): (f64, f64),
) -> Result<TimeChart<'a, 'b>, DrawingAreaErrorKind<<SVGBackend<'b> as DrawingBackend>::ErrorType>>
{
    let pad = ((hi - lo) * 0.08).max(1e-9);
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(60)
        .build_cartesian_2d(t0..t1, (lo - pad)..(hi + pad))?;
    chart.configure_mesh().x_desc("time [s]").draw()?;
    Ok(chart)
}

fn draw_legend<'a, 'b: 'a>(chart: &mut TimeChart<'a, 'b>) -> DrawResult {
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
}

fn draw_envelope(area: &DrawingArea<SVGBackend<'_>, Shift>, panel: &EnvelopePanel) -> DrawResult {
    let (band, title) = (&panel.band, panel.title.as_str());
    let nominal = panel.nominal.as_ref();
    let nominal_points = nominal.map(|c| c.t.iter().copied().zip(c.y.iter().copied()));
    let t0 = band.first().map_or(0.0, |p| p.0).min(0.0);
    let t1 = band.last().map_or(1.0, |p| p.0);
    let (mut lo, mut hi) = band
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
            (l.min(p.1), h.max(p.2))
        });
    if let Some(points) = nominal_points.clone() {
        for (_, y) in points.filter(|(_, y)| y.is_finite()) {
            lo = lo.min(y);
            hi = hi.max(y);
        }
    }
    if !(t1 > t0 && lo.is_finite() && hi.is_finite()) {
        return Ok(());
    }
    let mut chart = time_chart(area, title, (t0, t1), (lo, hi))?;
    let shade = COLORS[0].mix(0.3);
    let outline: Vec<(f64, f64)> = band
        .iter()
        .map(|p| (p.0, p.2))
        .chain(band.iter().rev().map(|p| (p.0, p.1)))
        .collect();
    chart
        .draw_series(std::iter::once(Polygon::new(outline, shade.filled())))?
        .label(panel.band_label.clone())
        .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], shade.filled()));
    if let Some(points) = nominal_points {
        let color = COLORS[1];
        chart
            .draw_series(LineSeries::new(points, color.stroke_width(2)))?
            .label("nominal")
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
    }
    draw_legend(&mut chart)
}

fn plot_error(path: &Path, e: &dyn std::fmt::Display) -> PlotError {
    PlotError {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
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
    let mut chart = time_chart(area, title, (t0, t1), (lo, hi))?;
    let columns = chart.plotting_area().dim_in_pixel().0;
    for (i, c) in curves.iter().enumerate() {
        let color = COLORS[i % COLORS.len()];
        chart
            .draw_series(LineSeries::new(
                per_pixel_column(&c.t, &c.y, t0, t1, columns),
                color.stroke_width(2),
            ))?
            .label(c.label.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
    }
    draw_legend(&mut chart)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    /// A million samples of a small sine with one +100 spike and one −50 spike, each a single
    /// sample: the decimated series and the per-pixel series keep both, and stay small.
    #[test]
    fn decimation_keeps_single_sample_spikes() {
        let n = 1_000_000u64;
        let (up, down) = (123_457u64, 876_543u64);
        let value = |k: u64| match k {
            k if k == up => 100.0,
            k if k == down => -50.0,
            k => (k as f64 * 1e-3).sin(),
        };
        let mut d = MinMaxDecimator::new(2, 2 * WIDTH as usize);
        for k in 0..n {
            let t = k as f64 * 1e-3;
            d.push(t, |j| if j == 0 { value(k) } else { -value(k) });
        }
        let (t, y) = d.points(0);
        assert!(t.len() <= 4 * WIDTH as usize, "{} points", t.len());
        assert!(
            t.windows(2).all(|w| w[0] < w[1]),
            "points out of time order"
        );
        let max = y.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let min = y.iter().copied().fold(f64::INFINITY, f64::min);
        assert_eq!((min, max), (-50.0, 100.0));
        let at = |v: f64| t[y.iter().position(|&x| x == v).unwrap()];
        assert_eq!(at(100.0), up as f64 * 1e-3);
        assert_eq!(at(-50.0), down as f64 * 1e-3);
        let (_, y1) = d.points(1);
        assert_eq!(y1.iter().copied().fold(f64::INFINITY, f64::min), -100.0);

        let (t0, t1) = d.time_range().unwrap();
        let px = per_pixel_column(&t, &y, t0, t1, 800);
        assert!(px.len() <= 2 * 800, "{} points", px.len());
        assert!(px.contains(&(up as f64 * 1e-3, 100.0)));
        assert!(px.contains(&(down as f64 * 1e-3, -50.0)));
        // Elsewhere the sine's own extremes are kept.
        assert!(px.iter().any(|&(_, v)| v > 0.999) && px.iter().any(|&(_, v)| v < -0.999));
    }

    /// Fewer samples than buckets: nothing is dropped.
    #[test]
    fn short_series_pass_unchanged() {
        let mut d = MinMaxDecimator::new(1, 16);
        for k in 0..10 {
            d.push(f64::from(k), |_| f64::from(k * k));
        }
        let (t, y) = d.points(0);
        assert_eq!(t, (0..10).map(f64::from).collect::<Vec<_>>());
        assert_eq!(y, (0..10).map(|k| f64::from(k * k)).collect::<Vec<_>>());
    }
}
