//! Step-response metrics of a recorded signal against its reference, on top of control-math's
//! single implementation of the step-response definitions (python-control conventions).
//!
//! Definitions (python-control `step_info` conventions, relative to the step of size
//! Δ = r_final − y(t_step) that starts at `t_step`):
//! - overshoot: max(0, (peak − r_final)/Δ)·100 %, peak taken in the direction of the step;
//! - rise time: from the first crossing of y0 + 10 %·Δ to the first crossing of y0 + 90 %·Δ;
//! - settling time: from `t_step` to the first sample after which |y − r_final| ≤ 2 %·|Δ| holds
//!   until the end of the record (`None` if it never settles within the record);
//! - IAE = ∫|r − y|dt and ISE = ∫(r − y)²dt from `t_step` to the end, trapezoidal rule;
//! - steady-state error: r_final − y at the last sample;
//! - peak deviation: max |y − y(t_step)| from `t_step` on, and the deviation settling time: from
//!   `t_step` to the first sample after which |y − y(t_step)| ≤ 2 % of the peak deviation holds
//!   to the end. These judge disturbance rejection (a constant reference, a disturbance at
//!   `t_step`, the loop at rest before it), where the reference does not move and overshoot,
//!   rise and settling do not apply; a static offset the controller leaves (a PD's) does not
//!   count against it.

//!
//! A long run's signals are not held in memory: [`MetricsRecorder`] (an observer) spills the
//! measured signals (time, signal and reference of each `[[metrics]]` entry, as raw f64) to an
//! unnamed temporary file beside the results and computes the metrics in two streaming passes
//! over it when the run ends ([`StreamedStepMetrics`]), with the same floating-point operations
//! in the same order as [`step_metrics`], so the values are bit for bit the same.

use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::PathBuf;

use control_math::metrics;
use serde::Serialize;

use cosim_core::engine::Signal;
use cosim_core::observer::{Observer, Outcome, RecordingError};
use cosim_core::system::model::PortRef;
use cosim_scenario::{Scenario, Waveform};

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StepMetrics {
    pub signal: String,
    pub reference: String,
    pub unit: String,
    /// What the window judges: the reference step, or the disturbance (a `[[disturbance]]` or
    /// a plant load) that starts it.
    pub event: String,
    pub step_time: f64,
    /// Where the window ends: the next event (a disturbance or a load), `None` for the end of
    /// the record. A reference step's metrics stop where the next event begins.
    pub window_end: Option<f64>,
    pub final_reference: f64,
    pub final_value: f64,
    pub overshoot_percent: f64,
    pub rise_time: Option<f64>,
    pub settling_time: Option<f64>,
    pub iae: f64,
    pub ise: f64,
    pub steady_state_error: f64,
    pub peak_deviation: f64,
    pub deviation_settling_time: Option<f64>,
}

/// Computes the metrics; `t`, `y`, `r` have equal lengths ≥ 2 and `t` increases.
/// `reference_steps` is false for a regulation problem (a constant reference): then only the
/// integral errors and the deviation figures are computed.
pub fn step_metrics(
    t: &[f64],
    y: &[f64],
    r: &[f64],
    step_time: f64,
    reference_steps: bool,
) -> Option<StepMetrics> {
    let n = t.len();
    if n < 2 || y.len() != n || r.len() != n {
        return None;
    }
    // A step the record never reaches (a run stopped before it) has an empty window: no
    // integral, no deviation, no time figures.
    let reached = t.iter().position(|&ti| ti >= step_time);
    let k0 = reached.unwrap_or(n - 1);
    let y0 = y[k0];
    let r_final = r[n - 1];
    // The window from the step on, with its time measured from the step.
    let tw: Vec<f64> = t[k0..].iter().map(|ti| ti - step_time).collect();
    let ew: Vec<f64> = r[k0..]
        .iter()
        .zip(&y[k0..])
        .map(|(ri, yi)| ri - yi)
        .collect();
    let mut metrics = StepMetrics {
        signal: String::new(),
        reference: String::new(),
        unit: String::new(),
        event: String::new(),
        step_time,
        window_end: None,
        final_reference: r_final,
        final_value: y[n - 1],
        overshoot_percent: 0.0,
        rise_time: None,
        settling_time: None,
        iae: metrics::iae(&tw, &ew),
        ise: metrics::ise(&tw, &ew),
        steady_state_error: r_final - y[n - 1],
        peak_deviation: 0.0,
        deviation_settling_time: None,
    };
    if reached.is_none() {
        metrics.iae = 0.0;
        metrics.ise = 0.0;
        return Some(metrics);
    }
    let deviation = |k: usize| (y[k] - y0).abs();
    metrics.peak_deviation = (k0..n).map(deviation).fold(0.0, f64::max);
    metrics.deviation_settling_time = settle(t, k0, step_time, |k| {
        deviation(k) > 0.02 * metrics.peak_deviation
    });
    let delta = r_final - y0;
    if !reference_steps || delta == 0.0 || !delta.is_finite() {
        return Some(metrics);
    }
    // Rise, settling and overshoot of the response relative to where the step started:
    // control-math's python-control `step_info` on y − y(t_step) against Δ.
    let zw: Vec<f64> = y[k0..].iter().map(|yi| yi - y0).collect();
    if let Ok(info) = metrics::step_info(&tw, &zw, delta, 0.02) {
        let finite = |v: f64| v.is_finite().then_some(v);
        metrics.overshoot_percent = info.overshoot;
        metrics.rise_time = finite(info.rise_time);
        metrics.settling_time = finite(info.settling_time);
    }
    Some(metrics)
}

/// Time from `step_time` to the first sample after which `outside` is false to the end of the
/// record; `None` when the last sample is still outside.
fn settle(t: &[f64], k0: usize, step_time: f64, outside: impl Fn(usize) -> bool) -> Option<f64> {
    let n = t.len();
    match (k0..n).rev().find(|&k| outside(k)) {
        None => Some(t[k0] - step_time),
        Some(k) if k + 1 < n => Some(t[k + 1] - step_time),
        Some(_) => None,
    }
}

/// One `[[metrics]]` entry, resolved: which signal against which reference, from when, and
/// whether the reference steps (else it is a regulation problem; see [`step_metrics`]).
#[derive(Debug, Clone, PartialEq)]
pub struct MetricSpec {
    pub signal: String,
    pub reference: String,
    pub step_time: f64,
    pub reference_steps: bool,
    /// Samples at or after this time are not in the window (the next event), else the end.
    pub window_end: Option<f64>,
    /// `reference step`, or the disturbance's name.
    pub event: String,
}

impl MetricSpec {
    /// Whether a sample at time `t` is in the window (the samples before `step_time` count:
    /// they hold the value the step starts from).
    pub fn holds(&self, t: f64) -> bool {
        self.window_end.is_none_or(|end| t < end)
    }

    /// The `[[metrics]]` entry's own window (not a disturbance window opened by a later
    /// event).
    pub fn is_own_window(&self) -> bool {
        is_own_window(&self.event)
    }
}

impl StepMetrics {
    /// The name of this entry's columns in a sweep: the signal, and for a disturbance window
    /// opened by a later event, when it starts (`plant.q1 after 10 s`).
    pub fn label(&self) -> String {
        if is_own_window(&self.event) {
            self.signal.clone()
        } else {
            format!("{} after {} s", self.signal, self.step_time)
        }
    }
}

fn is_own_window(event: &str) -> bool {
    event == REFERENCE_STEP || event == REGULATION
}

/// The event of a reference step's window.
pub const REFERENCE_STEP: &str = "reference step";
/// The event of a regulation entry's window (a constant reference).
pub const REGULATION: &str = "regulation";

/// The scenario's events: every disturbance that changes at a time (a step that steps, a
/// pulse, ramp or sine that is not zero; not a constant) and every plant load, as (time,
/// name), in time order.
pub fn events(scenario: &Scenario) -> Vec<(f64, String)> {
    let mut out: Vec<(f64, String)> = Vec::new();
    for (i, d) in scenario.disturbances.iter().enumerate() {
        if d.signal.changes() {
            out.push((
                d.signal.start_time(),
                format!("disturbance[{i}] on {}", d.target),
            ));
        }
    }
    if let Some(p) = &scenario.plant {
        for (i, load) in p.load.iter().enumerate() {
            out.push((
                load.time(),
                format!("plant.load[{i}] ({})", load.describe()),
            ));
        }
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out
}

/// The scenario's `[[metrics]]`, cut at the scenario's events: each entry's window runs from
/// its step time (`from`, else the reference's start time) to the first event after it, and
/// every later event opens a disturbance window of its own on the same signal (peak
/// deviation, recovery, IAE) up to the event after it. The entries' own windows come first, in
/// their order, then the disturbance windows.
pub fn metric_specs(scenario: &Scenario) -> Vec<MetricSpec> {
    let system = scenario.system();
    let events = events(scenario);
    let next_after = |t: f64| events.iter().map(|e| e.0).find(|&e| e > t);
    let mut own = Vec::new();
    let mut later = Vec::new();
    for m in &scenario.metrics {
        let reference = PortRef::parse(&m.reference)
            .and_then(|port| system.source_signal(&port))
            .map(|s| s.signal);
        let reference_steps = reference.is_some_and(|w| !matches!(w, Waveform::Constant { .. }));
        let step_time = m
            .from
            .unwrap_or_else(|| reference.map(|w| w.start_time()).unwrap_or(0.0));
        own.push(MetricSpec {
            signal: m.signal.clone(),
            reference: m.reference.clone(),
            step_time,
            reference_steps,
            window_end: next_after(step_time),
            event: if reference_steps {
                REFERENCE_STEP.to_string()
            } else {
                REGULATION.to_string()
            },
        });
        let mut last = f64::NEG_INFINITY;
        for (t, name) in events.iter().filter(|e| e.0 > step_time) {
            if *t == last {
                continue; // two events at once share one window
            }
            last = *t;
            later.push(MetricSpec {
                signal: m.signal.clone(),
                reference: m.reference.clone(),
                step_time: *t,
                reference_steps: false,
                window_end: next_after(*t),
                event: name.clone(),
            });
        }
    }
    own.extend(later);
    own
}

/// [`step_metrics`] in two streaming passes over the samples, in constant memory: feed every
/// sample `(t, y, r)` in order to [`first_pass`](Self::first_pass), then the same samples again
/// to [`second_pass`](Self::second_pass), then take [`result`](Self::result). The first pass
/// finds the step's sample, the final values and the peak deviation; the second, which knows
/// them, the integrals, the crossings and the settling times.
#[derive(Debug, Clone)]
pub struct StreamedStepMetrics {
    step_time: f64,
    reference_steps: bool,
    // First pass.
    n: u64,
    k0: Option<u64>,
    y_at_k0: f64,
    y_first: f64,
    peak_from_k0: f64,
    peak_from_first: f64,
    last_y: f64,
    last_r: f64,
    // Second pass.
    second: Option<Second>,
}

#[derive(Debug, Clone)]
struct Second {
    k: u64,
    k0: u64,
    y0: f64,
    peak: f64,
    delta: f64,
    sgn: f64,
    /// Rise, settling and overshoot apply (the reference steps by a finite, non-zero Δ).
    steps: bool,
    prev: Option<(f64, f64, f64)>,
    iae: f64,
    ise: f64,
    deviation: Settle,
    rise_lo: Option<f64>,
    rise_hi: Option<f64>,
    settling: Settle,
    y_os: f64,
}

/// The first sample after which a condition holds to the end of the record: the time of the
/// first sample if it always held, `None` if the last sample is outside.
#[derive(Debug, Clone, Copy)]
struct Settle {
    time: Option<f64>,
    outside: bool,
    seen: bool,
}

impl Settle {
    fn new() -> Self {
        Self {
            time: None,
            outside: false,
            seen: false,
        }
    }

    fn push(&mut self, time: f64, outside: bool) {
        if outside {
            self.time = None;
            self.outside = true;
        } else if self.outside || !self.seen {
            self.time = Some(time);
            self.outside = false;
        }
        self.seen = true;
    }
}

impl StreamedStepMetrics {
    pub fn new(step_time: f64, reference_steps: bool) -> Self {
        Self {
            step_time,
            reference_steps,
            n: 0,
            k0: None,
            y_at_k0: 0.0,
            y_first: 0.0,
            peak_from_k0: 0.0,
            peak_from_first: 0.0,
            last_y: 0.0,
            last_r: 0.0,
            second: None,
        }
    }

    /// Whether a sample at or after the step time was seen (a window that opens after the
    /// record ends has none).
    pub fn reached_step(&self) -> bool {
        self.k0.is_some()
    }

    pub fn first_pass(&mut self, t: f64, y: f64, r: f64) {
        if self.n == 0 {
            self.y_first = y;
        }
        if self.k0.is_none() && t >= self.step_time {
            self.k0 = Some(self.n);
            self.y_at_k0 = y;
        }
        if self.k0.is_some() {
            self.peak_from_k0 = self.peak_from_k0.max((y - self.y_at_k0).abs());
        }
        self.peak_from_first = self.peak_from_first.max((y - self.y_first).abs());
        self.last_y = y;
        self.last_r = r;
        self.n += 1;
    }

    fn begin_second(&self) -> Second {
        // No sample at or after the step time: `result` reports an empty window.
        let (k0, y0, peak) = match self.k0 {
            Some(k0) => (k0, self.y_at_k0, self.peak_from_k0),
            None => (0, self.y_first, self.peak_from_first),
        };
        let delta = self.last_r - y0;
        Second {
            k: 0,
            k0,
            y0,
            peak,
            delta,
            sgn: delta.signum(),
            steps: self.reference_steps && delta != 0.0 && delta.is_finite(),
            prev: None,
            iae: std::iter::empty::<f64>().sum(),
            ise: std::iter::empty::<f64>().sum(),
            deviation: Settle::new(),
            rise_lo: None,
            rise_hi: None,
            settling: Settle::new(),
            y_os: f64::NEG_INFINITY,
        }
    }

    pub fn second_pass(&mut self, t: f64, y: f64, r: f64) {
        if self.second.is_none() {
            self.second = Some(self.begin_second());
        }
        let Some(s) = self.second.as_mut() else {
            return;
        };
        let k = s.k;
        s.k += 1;
        if k < s.k0 {
            return;
        }
        // The window from the step on, time measured from the step (as `step_metrics`).
        let tw = t - self.step_time;
        let e = r - y;
        let (ae, e2) = (e.abs(), e * e);
        if let Some((tp, aep, e2p)) = s.prev {
            s.iae += 0.5 * (tw - tp) * (aep + ae);
            s.ise += 0.5 * (tw - tp) * (e2p + e2);
        }
        s.prev = Some((tw, ae, e2));
        s.deviation.push(tw, (y - s.y0).abs() > 0.02 * s.peak);
        if s.steps {
            // control-math's `step_info` on z = y − y0 against Δ, band 2 %.
            let z = y - s.y0;
            let (delta, sgn) = (s.delta, s.sgn);
            if s.rise_lo.is_none() && sgn * (z - 0.1 * delta) >= 0.0 {
                s.rise_lo = Some(tw);
            }
            if s.rise_hi.is_none() && sgn * (z - 0.9 * delta) >= 0.0 {
                s.rise_hi = Some(tw);
            }
            s.settling.push(tw, (z / delta - 1.0).abs() >= 0.02);
            s.y_os = s.y_os.max(sgn * z);
        }
    }

    /// The metrics, as [`step_metrics`] gives them for the same samples (`None` for fewer than
    /// two samples).
    pub fn result(&self) -> Option<StepMetrics> {
        if self.n < 2 {
            return None;
        }
        let fresh;
        let s = match &self.second {
            Some(s) => s,
            None => {
                fresh = self.begin_second();
                &fresh
            }
        };
        let r_final = self.last_r;
        let mut m = StepMetrics {
            signal: String::new(),
            reference: String::new(),
            unit: String::new(),
            event: String::new(),
            step_time: self.step_time,
            window_end: None,
            final_reference: r_final,
            final_value: self.last_y,
            overshoot_percent: 0.0,
            rise_time: None,
            settling_time: None,
            iae: s.iae,
            ise: s.ise,
            steady_state_error: r_final - self.last_y,
            peak_deviation: s.peak,
            deviation_settling_time: s.deviation.time,
        };
        if !self.reached_step() {
            // As `step_metrics`: a step after the record has an empty window.
            m.iae = 0.0;
            m.ise = 0.0;
            m.peak_deviation = 0.0;
            m.deviation_settling_time = None;
            return Some(m);
        }
        if s.steps {
            m.rise_time = match (s.rise_lo, s.rise_hi) {
                (Some(lo), Some(hi)) => Some(hi - lo).filter(|v| v.is_finite()),
                _ => None,
            };
            m.settling_time = s.settling.time.filter(|v| v.is_finite());
            let dy = s.y_os.abs() - s.delta.abs();
            m.overshoot_percent = if dy > 0.0 {
                (100.0 * dy / s.delta).abs()
            } else {
                0.0
            };
        }
        Some(m)
    }
}

/// Computes the metrics of the scenario's `[[metrics]]` entries at the end of a run, holding
/// only a row buffer in memory: an [`Observer`] that spills time, signal and reference of each
/// entry to an unnamed temporary file in `spill_dir` and makes two passes over it at `finish`.
/// Entries whose signals the run does not have are left out.
#[derive(Debug)]
pub struct MetricsRecorder {
    specs: Vec<MetricSpec>,
    spill_dir: PathBuf,
    time: usize,
    active: Vec<(usize, usize, usize)>,
    units: Vec<String>,
    spill: Option<BufWriter<File>>,
    row: Vec<u8>,
    results: Vec<StepMetrics>,
}

impl MetricsRecorder {
    pub fn new(specs: Vec<MetricSpec>, spill_dir: impl Into<PathBuf>) -> Self {
        Self {
            specs,
            spill_dir: spill_dir.into(),
            time: 0,
            active: Vec::new(),
            units: Vec::new(),
            spill: None,
            row: Vec::new(),
            results: Vec::new(),
        }
    }

    /// The metrics, after `finish`.
    pub fn metrics(&self) -> &[StepMetrics] {
        &self.results
    }

    fn compute(&mut self, spill: BufWriter<File>) -> Result<(), RecordingError> {
        let what = || format!("metrics spill file in '{}'", self.spill_dir.display());
        let mut file = spill
            .into_inner()
            .map_err(|e| RecordingError::io(what(), e.into_error()))?;
        let width = 1 + 2 * self.active.len();
        let mut acc: Vec<StreamedStepMetrics> = self
            .active
            .iter()
            .map(|&(i, _, _)| {
                StreamedStepMetrics::new(self.specs[i].step_time, self.specs[i].reference_steps)
            })
            .collect();
        let windows: Vec<&MetricSpec> = self
            .active
            .iter()
            .map(|&(i, _, _)| &self.specs[i])
            .collect();
        for pass in 0..2 {
            file.rewind().map_err(|e| RecordingError::io(what(), e))?;
            crate::spill::each_record(&mut file, width, |row| {
                for (j, a) in acc.iter_mut().enumerate() {
                    let (t, y, r) = (row[0], row[1 + 2 * j], row[2 + 2 * j]);
                    if !windows[j].holds(t) {
                        continue;
                    }
                    if pass == 0 {
                        a.first_pass(t, y, r);
                    } else {
                        a.second_pass(t, y, r);
                    }
                }
            })
            .map_err(|e| RecordingError::io(what(), e))?;
        }
        self.results = acc
            .iter()
            .zip(&self.active)
            .zip(&self.units)
            .filter_map(|((a, &(i, _, _)), unit)| {
                let spec = &self.specs[i];
                if !spec.is_own_window() && !a.reached_step() {
                    return None; // a disturbance after the record's end
                }
                let mut m = a.result()?;
                m.signal = spec.signal.clone();
                m.reference = spec.reference.clone();
                m.event = spec.event.clone();
                m.window_end = spec.window_end;
                m.unit = unit.clone();
                Some(m)
            })
            .collect();
        Ok(())
    }
}

impl Observer for MetricsRecorder {
    fn start(&mut self, signals: &[Signal]) -> Result<(), RecordingError> {
        let index = |name: &str| signals.iter().position(|s| s.name == name);
        self.active.clear();
        self.units.clear();
        self.results.clear();
        let Some(time) = index("time") else {
            return Ok(());
        };
        self.time = time;
        for (i, spec) in self.specs.iter().enumerate() {
            if let (Some(y), Some(r)) = (index(&spec.signal), index(&spec.reference)) {
                self.active.push((i, y, r));
                self.units.push(signals[y].unit.clone());
            }
        }
        if !self.active.is_empty() {
            let file = tempfile::tempfile_in(&self.spill_dir).map_err(|e| {
                RecordingError::io(
                    format!(
                        "cannot create a metrics spill file in '{}'",
                        self.spill_dir.display()
                    ),
                    e,
                )
            })?;
            self.spill = Some(BufWriter::with_capacity(1 << 16, file));
        }
        Ok(())
    }

    fn step(&mut self, _step: u64, values: &[f64]) -> Result<(), RecordingError> {
        let Some(spill) = &mut self.spill else {
            return Ok(());
        };
        self.row.clear();
        self.row.extend_from_slice(&values[self.time].to_le_bytes());
        for &(_, y, r) in &self.active {
            self.row.extend_from_slice(&values[y].to_le_bytes());
            self.row.extend_from_slice(&values[r].to_le_bytes());
        }
        spill.write_all(&self.row).map_err(|e| {
            RecordingError::io(
                format!(
                    "writing the metrics spill file in '{}'",
                    self.spill_dir.display()
                ),
                e,
            )
        })
    }

    fn finish(&mut self, _outcome: &Outcome) -> Result<(), RecordingError> {
        match self.spill.take() {
            Some(spill) => self.compute(spill),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The streamed metrics equal `step_metrics` bit for bit.
    fn assert_streamed_equal(t: &[f64], y: &[f64], r: &[f64], step_time: f64, steps: bool) {
        let mut s = StreamedStepMetrics::new(step_time, steps);
        for ((&ti, &yi), &ri) in t.iter().zip(y).zip(r) {
            s.first_pass(ti, yi, ri);
        }
        for ((&ti, &yi), &ri) in t.iter().zip(y).zip(r) {
            s.second_pass(ti, yi, ri);
        }
        let bits = |m: Option<StepMetrics>| {
            m.map(|m| {
                let o = |v: Option<f64>| v.map(f64::to_bits);
                (
                    [
                        m.step_time,
                        m.final_reference,
                        m.final_value,
                        m.overshoot_percent,
                    ]
                    .map(f64::to_bits),
                    [m.iae, m.ise, m.steady_state_error, m.peak_deviation].map(f64::to_bits),
                    [
                        o(m.rise_time),
                        o(m.settling_time),
                        o(m.deviation_settling_time),
                    ],
                )
            })
        };
        assert_eq!(
            bits(s.result()),
            bits(step_metrics(t, y, r, step_time, steps)),
            "step_time {step_time}, steps {steps}"
        );
    }

    #[test]
    fn streamed_metrics_are_bit_identical_to_step_metrics() {
        let t: Vec<f64> = (0..=5000).map(|k| k as f64 * 0.002).collect();
        let responses: Vec<Vec<f64>> = vec![
            // Underdamped step at 0.5 s, a disturbance at 6 s, a flat start, a non-settling sine.
            t.iter()
                .map(|&ti| {
                    let x = (ti - 0.5).max(0.0);
                    let d = if ti > 6.0 {
                        0.05 * (-(ti - 6.0)).exp()
                    } else {
                        0.0
                    };
                    0.27 * (1.0 - (-1.2 * x).exp() * (4.0 * x).cos()) + d
                })
                .collect(),
            t.iter().map(|&ti| 0.5 * (3.0 * ti).sin()).collect(),
            t.iter()
                .map(|&ti| if ti < 2.0 { 0.0 } else { -1.0 + 1e-3 * ti })
                .collect(),
            vec![0.0; t.len()],
        ];
        let references = [
            t.iter()
                .map(|&ti| if ti < 0.5 { 0.0 } else { 0.27 })
                .collect::<Vec<_>>(),
            vec![1.0; t.len()],
            vec![-1.0; t.len()],
            vec![0.0; t.len()],
        ];
        for y in &responses {
            for r in &references {
                for step_time in [0.0, 0.5, 6.0, 9.999, 20.0] {
                    for steps in [true, false] {
                        assert_streamed_equal(&t, y, r, step_time, steps);
                    }
                }
            }
        }
        assert_streamed_equal(&t[..1], &responses[0][..1], &references[0][..1], 0.0, true);
        assert_streamed_equal(&t[..2], &responses[0][..2], &references[0][..2], 0.0, true);
    }

    /// First-order lag y = 1 − e^(−t/τ): rise time τ·ln 9, settling τ·ln 50, IAE = τ, no overshoot.
    #[test]
    fn first_order_lag_matches_analytic_values() {
        let tau = 0.5;
        let dt = 1e-4;
        let t: Vec<f64> = (0..=100_000).map(|k| k as f64 * dt).collect();
        let y: Vec<f64> = t.iter().map(|&ti| 1.0 - (-ti / tau).exp()).collect();
        let r = vec![1.0; t.len()];
        let m = step_metrics(&t, &y, &r, 0.0, true).unwrap();
        assert!((m.rise_time.unwrap() - tau * 9f64.ln()).abs() < 2.0 * dt);
        assert!((m.settling_time.unwrap() - tau * 50f64.ln()).abs() < 2.0 * dt);
        assert!((m.iae - tau).abs() < 1e-6);
        assert!((m.ise - tau / 2.0).abs() < 1e-6);
        assert_eq!(m.overshoot_percent, 0.0);
    }

    /// Second-order underdamped: overshoot = exp(−πζ/√(1−ζ²)).
    #[test]
    fn underdamped_overshoot_matches_formula() {
        let (zeta, wn) = (0.3f64, 2.0f64);
        let wd = wn * (1.0 - zeta * zeta).sqrt();
        let t: Vec<f64> = (0..=200_000).map(|k| k as f64 * 1e-4).collect();
        let y: Vec<f64> = t
            .iter()
            .map(|&ti| {
                1.0 - (-zeta * wn * ti).exp() * ((wd * ti).cos() + zeta * wn / wd * (wd * ti).sin())
            })
            .collect();
        let m = step_metrics(&t, &y, &vec![1.0; t.len()], 0.0, true).unwrap();
        let expected = 100.0 * (-std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt()).exp();
        assert!(
            (m.overshoot_percent - expected).abs() < 1e-3,
            "{} vs {expected}",
            m.overshoot_percent
        );
    }

    /// A decaying oscillation after a disturbance at t = 1 s: y = A·e^(−σx)·sin(ωx), x = t − 1,
    /// whose peak is at x* = atan(ω/σ)/ω.
    #[test]
    fn a_step_after_the_record_has_an_empty_window() {
        let t: Vec<f64> = (0..50).map(|k| f64::from(k) * 1e-3).collect();
        let y = vec![0.3; t.len()];
        let r = vec![0.0; t.len()];
        let m = step_metrics(&t, &y, &r, 0.5, true).unwrap();
        assert_eq!(m.deviation_settling_time, None);
        assert_eq!((m.settling_time, m.rise_time), (None, None));
        assert_eq!((m.iae, m.ise, m.peak_deviation), (0.0, 0.0, 0.0));
    }

    #[test]
    fn disturbance_peak_and_deviation_settling() {
        let (a, sigma, w) = (0.5, 2.0, 20.0);
        let t: Vec<f64> = (0..=60_000).map(|k| k as f64 * 1e-4).collect();
        let y: Vec<f64> = t
            .iter()
            .map(|&ti| {
                let x = (ti - 1.0).max(0.0);
                a * (-sigma * x).exp() * (w * x).sin()
            })
            .collect();
        let m = step_metrics(&t, &y, &vec![0.0; t.len()], 1.0, false).unwrap();
        let x_peak = (w / sigma).atan() / w;
        let peak = a * (-sigma * x_peak).exp() * (w * x_peak).sin();
        assert!(
            (m.peak_deviation - peak).abs() < 1e-6,
            "{} vs {peak}",
            m.peak_deviation
        );
        // The envelope falls to 2 % of the peak at ln(A/(0.02·peak))/σ; the last excursion
        // beyond the band is at most one half-period earlier.
        let settle = m.deviation_settling_time.unwrap();
        let envelope = (a / (0.02 * peak)).ln() / sigma;
        assert!(
            settle <= envelope + 1e-3 && settle > envelope - std::f64::consts::PI / w,
            "{settle} vs {envelope}"
        );
        assert_eq!((m.rise_time, m.overshoot_percent), (None, 0.0));
    }

    #[test]
    fn never_settling_is_none() {
        let t: Vec<f64> = (0..100).map(|k| k as f64 * 0.1).collect();
        let y: Vec<f64> = t.iter().map(|&ti| 0.5 * ti.sin()).collect();
        let m = step_metrics(&t, &y, &vec![1.0; t.len()], 0.0, true).unwrap();
        assert_eq!(m.settling_time, None);
    }
}
