//! Paper 003 (FO-PD against PD on the smart beam): Figs. 6 and 7 (the free response to a coil-2
//! hit, and the active suppression with each controller) and Fig. 8 (the same hit with a 2 g
//! mass near the free end), on the paper's linear model (eq. 15 with the eq. 16 controllers) and
//! on the MuJoCo beam with the `pd` and `fopd` FMUs at 1 ms (`scenarios/beam_*.toml`).
//!
//! Every co-simulated set-up runs twice, with the paper's sensor (the Hall sensor facing magnet
//! 2, which the identified G(s) describes) and with the collocated one at coil 1.

use std::path::Path;

use crate::design::p003::plant;
use control_math::Tf;
use control_math::approx::ApproxOptions;
use control_math::catalog::Controller;
use control_math::response::{Signals, Structure, simulate};

use super::metrics::{
    BAND_SHARE, DisturbanceMetrics, Settle, crossing_frequency as frequency,
    disturbance_metrics_with,
};
use super::modes::{Mode, modes};
use super::run::{Trace, run_scenario, set};
use super::{Check, Claim, ReproduceError, Verdict, agreement};
use cosim_outputs::plot::{Curve, plot_panels};
use cosim_scenario::overrides::Override;

/// The hit: coil 2, 10 V for 5 ms from 0.5 s (the scenarios').
const HIT: f64 = 0.5;
const PULSE: (f64, f64) = (10.0, 0.005);
const H: f64 = 0.001;
/// Coil 1's range: it can only attract (`models/beam.xml`'s ctrlrange) [V].
const COIL: (f64, f64) = (0.0, 10.0);
/// The finer communication step the PD's instability is rerun at [s].
const FINE_STEP: f64 = 1e-4;
/// The paper's settling claims: FO-PD within 0.2 s; the free beam beyond 6 s.
const FAST: f64 = 0.2;
const FREE_BEYOND: f64 = 6.0;
/// A response has settled when it stays within 2 % of its peak deviation (no floor: the Hall
/// voltages are small numbers) for the run's last half second.
const RULE: Settle = Settle {
    floor: 0.0,
    hold: 0.5,
};
/// The controlled runs' length: 1.5 s after the hit, so a response settling in up to 1 s is
/// seen holding for `RULE.hold`.
const STOP: f64 = 2.0;
/// The tip mass of Fig. 8, where the model's README puts it.
const TIP_MASS: (&str, f64, [f64; 3]) = ("seg6", 0.002, [0.02, 0.0, 0.0]);

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Law {
    Pd,
    Fopd,
}

impl Law {
    fn name(self) -> &'static str {
        match self {
            Self::Pd => "PD",
            Self::Fopd => "FO-PD",
        }
    }

    fn scenario(self) -> &'static str {
        match self {
            Self::Pd => "beam_pd.toml",
            Self::Fopd => "beam_fopd.toml",
        }
    }

    fn component(self) -> &'static str {
        match self {
            Self::Pd => "pd",
            Self::Fopd => "fopd",
        }
    }

    /// Eq. 16.
    fn controller(self) -> Controller {
        match self {
            Self::Pd => Controller::Pd {
                kp: 9727.8,
                td: 0.0177,
                tn: 8.7029e-4,
            },
            Self::Fopd => Controller::Fopd {
                kp: 465.9,
                kd: 1.65,
                mu: 0.728,
            },
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Sensor {
    /// `hall`: magnet 2, near the free end (the paper's identified G(s)).
    Tip,
    /// `hall1`: magnet 1, at coil 1.
    Collocated,
}

impl Sensor {
    fn signal(self) -> &'static str {
        match self {
            Self::Tip => "plant.hall",
            Self::Collocated => "plant.hall1",
        }
    }

    fn label(self) -> &'static str {
        match self {
            Self::Tip => "tip sensor (the paper's G)",
            Self::Collocated => "collocated sensor",
        }
    }
}

/// What one response did after the hit, measured from the rest before it.
#[derive(Debug, Clone, Copy)]
struct Hit {
    m: DisturbanceMetrics,
    /// Half-cycles of the deviation beyond the settling band, halved: oscillations until the
    /// vibration is cancelled.
    oscillations: f64,
    /// Where the signal rested before the hit [V].
    rest: f64,
}

/// The metrics of `y` after the hit: deviation from the value just before it, band 2 % of the
/// peak (no floor: the Hall voltages are small numbers).
fn hit_metrics(t: &[f64], y: &[f64]) -> Hit {
    let k = t.iter().position(|&ti| ti >= HIT - 1e-9).unwrap_or(0);
    let rest = y[k.saturating_sub(1)];
    let m = disturbance_metrics_with(t, y, rest, HIT, RULE);
    let band = RULE.band(m.peak);
    let end = HIT + m.recovery.unwrap_or(f64::INFINITY);
    let mut crossings = 0usize;
    let mut sign = 0.0;
    for (ti, v) in t.iter().zip(y) {
        if *ti < HIT || *ti > end {
            continue;
        }
        let d = v - rest;
        if d.abs() > band {
            if sign != 0.0 && d.signum() != sign {
                crossings += 1;
            }
            sign = d.signum();
        }
    }
    Hit {
        m,
        oscillations: crossings as f64 / 2.0,
        rest,
    }
}

/// A co-simulation of `law` (or the free beam) with `sensor`, with or without the tip mass.
fn cosim(
    repo: &Path,
    law: Option<Law>,
    sensor: Sensor,
    tip_mass: bool,
    extra: Vec<Override>,
) -> Result<Trace, ReproduceError> {
    let mut o = extra;
    if law.is_some() {
        o.push(set("run.stop_time", STOP));
    }
    if let Some(law) = law {
        o.push(set(
            &format!("controller.{}.inputs.y", law.component()),
            sensor.signal(),
        ));
    }
    if tip_mass {
        let (body, mass, pos) = TIP_MASS;
        let mut entry = toml::map::Map::new();
        entry.insert("body".into(), body.into());
        entry.insert("mass".into(), mass.into());
        entry.insert(
            "pos".into(),
            toml::Value::Array(pos.iter().map(|&v| v.into()).collect()),
        );
        o.push(set(
            "plant.point_mass",
            toml::Value::Array(vec![toml::Value::Table(entry)]),
        ));
    }
    let scenario = law.map_or("beam_free.toml", Law::scenario);
    run_scenario(
        repo,
        scenario,
        &o,
        &["plant.hall", "plant.coil1", "plant.hall1"],
        &format!(
            "paper 003 {} ({}{})",
            law.map_or("free beam", Law::name),
            sensor.label(),
            if tip_mass {
                format!(", {} g tip mass", 1e3 * TIP_MASS.1)
            } else {
                String::new()
            }
        ),
    )
}

/// The linear loop's response to the hit (the pulse at the plant input: a step and its negative
/// 5 ms later), from `HIT` on; `law` None is the free beam. `wn_scale` scales the natural
/// frequency (the tip mass's effect), the static gain kept.
fn linear(
    law: Option<Law>,
    wn_scale: f64,
    stop: f64,
) -> Result<(Vec<f64>, Vec<f64>), ReproduceError> {
    let err = ReproduceError::linear(format!("paper 003 {}", law.map_or("free beam", Law::name)));
    let g = if wn_scale == 1.0 {
        plant().map_err(&err)?
    } else {
        let w2 = 9025.0 * wn_scale * wn_scale;
        Tf::rational(&[1.245 * wn_scale * wn_scale], &[1.0, 1.14 * wn_scale, w2]).map_err(&err)?
    };
    let c = match law {
        Some(l) => l.controller().tf().map_err(&err)?,
        None => Tf::gain(0.0),
    };
    // s^0.728 by Oustaloup over [1, 1e4] rad/s, 5 cells per decade: the band the FMU's
    // Grünwald–Letnikov sum covers at 1 ms with 1000 samples of memory, and beyond.
    let options = ApproxOptions {
        oustaloup_n: 20,
        w_l: 1.0,
        w_h: 1e4,
        ..ApproxOptions::accurate()
    };
    let r = simulate(
        &g,
        &Structure::ErrorFeedback { c, prefilter: None },
        Signals {
            reference: 0.0,
            disturbance: PULSE.0,
            disturbance_time: 0.0,
        },
        stop - HIT,
        H,
        &options,
    )
    .map_err(&err)?;
    let shift = (PULSE.1 / H).round() as usize;
    let t: Vec<f64> = r.t.iter().map(|ti| ti + HIT).collect();
    let y: Vec<f64> = (0..r.y.len())
        .map(|k| r.y[k] - if k >= shift { r.y[k - shift] } else { 0.0 })
        .collect();
    Ok((t, y))
}

fn describe(h: &Hit) -> String {
    match h.m.recovery {
        Some(r) if h.m.settled.holds() => format!(
            "settles in {:.3} s, {:.1} oscillations (peak {:.2e} V)",
            r, h.oscillations, h.m.peak
        ),
        _ => format!("does not settle (peak {:.2e} V)", h.m.peak),
    }
}

fn crop(c: &Curve, t0: f64, t1: f64) -> Curve {
    let (t, y): (Vec<f64>, Vec<f64>) =
        c.t.iter()
            .zip(&c.y)
            .filter(|(t, _)| **t >= t0 && **t <= t1)
            .map(|(a, b)| (*a, *b))
            .unzip();
    Curve {
        label: c.label.clone(),
        t,
        y,
    }
}

/// Curves of a co-simulated `hall` and a linear response, both as deviations from the rest
/// before the hit (the linear model's rest is 0), the linear one scaled to the co-simulation's
/// peak: the model's input is coil 1, the hit comes from coil 2, so only the shapes compare.
fn pair(label: &str, tr: &Trace, lin: &(Vec<f64>, Vec<f64>)) -> Vec<Curve> {
    let h = hit_metrics(&tr.t, &tr.columns[0]);
    let lin_peak = lin.1.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
    let scale = if lin_peak > 0.0 {
        h.m.peak / lin_peak
    } else {
        1.0
    };
    vec![
        Curve {
            label: format!("{label}, MuJoCo"),
            t: tr.t.clone(),
            y: tr.columns[0].iter().map(|v| v - h.rest).collect(),
        },
        Curve {
            label: format!("{label}, linear model (scaled to the same peak)"),
            t: lin.0.clone(),
            y: lin.1.iter().map(|v| v * scale).collect(),
        },
    ]
}

/// The controllers, PD first; the sensors, the paper's (tip) first.
const LAWS: [Law; 2] = [Law::Pd, Law::Fopd];
const SENSORS: [Sensor; 2] = [Sensor::Tip, Sensor::Collocated];

/// A linear response: time and the deviation from the rest.
type Linear = (Vec<f64>, Vec<f64>);

/// Every run of paper 003: the free beam (without and with the tip mass), each law with each
/// sensor (`cosim[law][sensor][tip mass]`) and the linear loops (`lin[law][tip mass]`).
struct Runs {
    free: Trace,
    /// Mode 1 of the free beam without and with the tip mass [Hz].
    f0: f64,
    f1: f64,
    lin_free: Linear,
    cosim: Vec<Vec<[Trace; 2]>>,
    lin: Vec<[Linear; 2]>,
    /// The nominal MuJoCo beam's bending modes, lowest first ([`modes`]).
    modes: Vec<Mode>,
    /// The bias the controllers work around (the scenarios' `u_bias`) [V].
    bias: f64,
}

impl Runs {
    /// The hit's metrics of co-simulation `[law][sensor][mass]`.
    fn hit(&self, l: usize, s: usize, mass: usize) -> Hit {
        hit(&self.cosim[l][s][mass])
    }

    /// The hit's metrics of linear loop `[law][mass]`.
    fn lin_hit(&self, l: usize, mass: usize) -> Hit {
        hit_metrics(&self.lin[l][mass].0, &self.lin[l][mass].1)
    }
}

/// The hit's metrics of a co-simulation (on the tip sensor's signal).
fn hit(tr: &Trace) -> Hit {
    hit_metrics(&tr.t, &tr.columns[0])
}

/// Every claim of paper 003, its figures written into `figures`.
pub fn claims(repo: &Path, figures: &Path) -> Result<Vec<Claim>, ReproduceError> {
    let runs = experiments(repo)?;
    figs_6_7(figures, &runs)?;
    fig8(figures, &runs)?;
    Ok(vec![
        free_response(&runs),
        fopd_settles(&runs)?,
        pd_against_fopd(repo, &runs)?,
        tip_mass(&runs),
    ])
}

/// Runs every experiment: the free beam, then each law with each sensor without and with the tip
/// mass, then the linear loops (the tip mass's as the free beam's ratio of mode-1 frequencies).
fn experiments(repo: &Path) -> Result<Runs, ReproduceError> {
    let free = cosim(repo, None, Sensor::Tip, false, Vec::new())?;
    let free_tip = cosim(repo, None, Sensor::Tip, true, Vec::new())?;
    let free_end = free.t.last().copied().unwrap_or(8.0);
    let f0 = frequency(&free.t, &free.columns[0], HIT + 0.5);
    let f1 = frequency(&free_tip.t, &free_tip.columns[0], HIT + 0.5);
    let lin_free = linear(None, 1.0, free_end)?;
    let mut cosim_runs: Vec<Vec<[Trace; 2]>> = Vec::new();
    for law in LAWS {
        let mut per_sensor = Vec::new();
        for sensor in SENSORS {
            per_sensor.push([
                cosim(repo, Some(law), sensor, false, Vec::new())?,
                cosim(repo, Some(law), sensor, true, Vec::new())?,
            ]);
        }
        cosim_runs.push(per_sensor);
    }
    let lin = LAWS
        .iter()
        .map(|&l| Ok([linear(Some(l), 1.0, STOP)?, linear(Some(l), f1 / f0, STOP)?]))
        .collect::<Result<_, ReproduceError>>()?;
    Ok(Runs {
        free,
        f0,
        f1,
        lin_free,
        cosim: cosim_runs,
        lin,
        modes: beam_modes(repo)?,
        bias: u_bias(repo, Law::Fopd)?,
    })
}

/// The bending modes of `models/beam.xml` at rest, from MuJoCo's linearisation ([`modes`]).
fn beam_modes(repo: &Path) -> Result<Vec<Mode>, ReproduceError> {
    let fail = |e: mujoco_plant::PlantError| ReproduceError::Run {
        what: "paper 003 the beam's modes".into(),
        message: e.to_string(),
    };
    let mut plant = mujoco_plant::Plant::builder(repo.join("models/beam.xml"))
        .build()
        .map_err(fail)?;
    modes(&mut plant).map_err(fail)
}

/// The bias `law`'s scenario sets (`parameters.u_bias` of its controller) [V].
fn u_bias(repo: &Path, law: Law) -> Result<f64, ReproduceError> {
    let path = repo.join("scenarios").join(law.scenario());
    let fail = |message: String| ReproduceError::Run {
        what: format!("paper 003 the bias of {}", path.display()),
        message,
    };
    let text = std::fs::read_to_string(&path).map_err(|e| fail(e.to_string()))?;
    let doc: toml::Table =
        toml::from_str(&text).map_err(|e: toml::de::Error| fail(e.to_string()))?;
    doc.get("controller")
        .and_then(toml::Value::as_array)
        .and_then(|cs| {
            cs.iter()
                .find(|c| c.get("name").and_then(toml::Value::as_str) == Some(law.component()))
        })
        .and_then(|c| c.get("parameters")?.get("u_bias")?.as_float())
        .ok_or_else(|| {
            fail(format!(
                "no controller '{}' with parameters.u_bias (a float)",
                law.component()
            ))
        })
}

/// Figs. 6 (FO-PD) and 7 (PD): the free response, the active suppression on both sensors (the
/// linear model beside the tip sensor's) and a zoom on the hit.
fn figs_6_7(figures: &Path, runs: &Runs) -> Result<(), ReproduceError> {
    for (l, law) in LAWS.iter().enumerate() {
        let mut active = pair(
            &format!("{}, {}", law.name(), Sensor::Tip.label()),
            &runs.cosim[l][0][0],
            &runs.lin[l][0],
        );
        active.extend(
            pair(
                &format!("{}, {}", law.name(), Sensor::Collocated.label()),
                &runs.cosim[l][1][0],
                &runs.lin[l][0],
            )
            .into_iter()
            .take(1),
        );
        let zoom: Vec<Curve> = active
            .iter()
            .map(|c| crop(c, HIT - 0.02, HIT + 0.4))
            .collect();
        let fig = if *law == Law::Fopd { "6" } else { "7" };
        plot_panels(
            &[
                (
                    format!(
                        "Paper 003 Fig. {fig} (left): free response to the coil-2 hit: hall − rest [V] against time [s]"
                    ),
                    pair("free beam", &runs.free, &runs.lin_free),
                ),
                (
                    format!(
                        "Paper 003 Fig. {fig} (center): active suppression with the {}: hall − rest [V] against time [s]",
                        law.name()
                    ),
                    active,
                ),
                (
                    format!(
                        "Paper 003 Fig. {fig} (right): zoom, {} to {} s",
                        HIT - 0.02,
                        HIT + 0.4
                    ),
                    zoom,
                ),
            ],
            &figures.join(format!("003_fig{fig}.svg")),
        )?;
    }
    Ok(())
}

/// Fig. 8: the hit with and without the tip mass, both sensors, PD (left) and FO-PD (right).
fn fig8(figures: &Path, runs: &Runs) -> Result<(), ReproduceError> {
    let panels: Vec<(String, Vec<Curve>)> = LAWS
        .iter()
        .enumerate()
        .map(|(l, law)| {
            let mut curves = Vec::new();
            for (s, sensor) in SENSORS.iter().enumerate() {
                let tip = format!("{} g tip mass", 1e3 * TIP_MASS.1);
                for (m, label) in ["nominal", tip.as_str()].iter().enumerate() {
                    let tr = &runs.cosim[l][s][m];
                    let h = hit(tr);
                    curves.push(crop(
                        &Curve {
                            label: format!("{label}, {}, MuJoCo", sensor.label()),
                            t: tr.t.clone(),
                            y: tr.columns[0].iter().map(|v| v - h.rest).collect(),
                        },
                        HIT - 0.02,
                        HIT + 0.6,
                    ));
                }
            }
            (
                format!(
                    "Paper 003 Fig. 8, {}: hall − rest [V] against time [s]",
                    law.name()
                ),
                curves,
            )
        })
        .collect();
    plot_panels(&panels, &figures.join("003_fig8.svg"))?;
    Ok(())
}

/// Figs. 6–7 (left): the free beam takes longer than [`FREE_BEYOND`] to settle after the hit.
fn free_response(runs: &Runs) -> Claim {
    let (hf, hl) = (
        hit(&runs.free),
        hit_metrics(&runs.lin_free.0, &runs.lin_free.1),
    );
    let beyond = |h: &Hit| Check::above(h.m.recovery.unwrap_or(f64::INFINITY), FREE_BEYOND);
    Claim {
        paper: "003",
        figure: "Figs. 6–7 (left), free response".into(),
        statement: "The uncompensated beam's settling time after the hit is greater than 6 s"
            .into(),
        linear: recovery_text(&hl),
        cosim: format!("{} (mode 1 at {:.2} Hz)", recovery_text(&hf), runs.f0),
        verdict: Verdict::judge(Some(beyond(&hf))),
        cause: agreement(
            Some(beyond(&hl)),
            Some(beyond(&hf)),
            &format!(
                "the deviation from the rest returns within {:.0} % of its peak after more than {FREE_BEYOND} s",
                100.0 * BAND_SHARE
            ),
        ),
    }
}

/// Settled within [`FAST`] of the hit.
fn settles_fast(h: &Hit) -> Check {
    h.m.settled
        .and(Check::below(h.m.recovery.unwrap_or(f64::INFINITY), FAST))
}

/// A settling time for comparisons: infinite when the response does not settle.
fn settling(h: &Hit) -> f64 {
    match h.m.recovery {
        Some(r) if h.m.settled.holds() => r,
        _ => f64::INFINITY,
    }
}

/// The FO-PD loop's gain crossover on the paper's G(s) with the loop gain scaled by `gain` (the
/// sensor's share of the tip's motion) [rad/s].
fn fopd_crossover(gain: f64) -> Result<Option<f64>, ReproduceError> {
    let err = ReproduceError::linear("paper 003 the FO-PD's crossover");
    let l = Law::Fopd
        .controller()
        .tf()
        .map_err(&err)?
        .series(plant().map_err(&err)?)
        .series(Tf::gain(gain));
    Ok(
        control_math::margins::margins(&l, control_math::margins::Band::default())
            .map_err(&err)?
            .gain_crossover,
    )
}

fn rad_s(w: Option<f64>) -> String {
    w.map_or_else(|| "none".into(), |w| format!("{w:.0} rad/s"))
}

/// Fig. 6: the FO-PD settles within 0.2 s on the paper's sensor; the cause adds the collocated
/// sensor's result, the coil's saturation in the first 0.2 s and the offset of the rest.
fn fopd_settles(runs: &Runs) -> Result<Claim, ReproduceError> {
    let fo = &runs.cosim[1][0][0];
    let fo_tip = hit(fo);
    let fo_col = runs.hit(1, 1, 0);
    let lin = runs.lin_hit(1, 0);
    let mut cause = agreement(
        Some(settles_fast(&lin)),
        Some(settles_fast(&fo_tip)),
        &format!(
            "with the paper's sensor, the deviation from the rest is back within {:.0} % of its peak within {FAST} s of the hit and stays there",
            100.0 * BAND_SHARE
        ),
    );
    let ratio = static_ratio(fo);
    let slower = Check::above(settling(&fo_col), settling(&fo_tip));
    cause += &format!(
        " With the collocated sensor it {}: the sensor at coil 1 sees {ratio:.2} of the tip's \
         motion (the static ratio hall1/hall under the bias), so the designed loop gain drops by \
         that factor, and on the linear model the crossover with it, from {} to {}; {}.",
        describe(&fo_col),
        rad_s(fopd_crossover(1.0)?),
        rad_s(fopd_crossover(ratio)?),
        if slower.holds() {
            "it settles later than on the tip sensor"
        } else {
            "yet it does not settle later than on the tip sensor"
        }
    );
    let rings = Check::above(fo_tip.oscillations, lin.oscillations);
    let (low, high) = (saturated(fo, COIL.0), saturated(fo, COIL.1));
    cause += &format!(
        " The co-simulation {} ({:.1} oscillations against the linear model's {:.1}). Coil 1 can \
         only attract: in the first {FAST} s after the hit it sits at its {} V limit (it would \
         have to push) for {:.0} ms and at its {} V limit for {:.0} ms{}.",
        if rings.holds() {
            "rings more than the linear model"
        } else {
            "rings no more than the linear model"
        },
        fo_tip.oscillations,
        lin.oscillations,
        COIL.0,
        1e3 * low,
        COIL.1,
        1e3 * high,
        if Check::above(low + high, 0.0).holds() {
            "; the linear model's actuator pushes and pulls without limit"
        } else {
            ": it does not saturate"
        }
    );
    cause += &offset_text(fo, fo_tip.rest, runs.bias);
    Ok(Claim {
        paper: "003",
        figure: "Fig. 6, FO-PD".into(),
        statement: "With the FO-PD the closed loop settles in less than 200 ms".into(),
        linear: describe(&lin),
        cosim: format!("{}: {}", Sensor::Tip.label(), describe(&fo_tip)),
        verdict: Verdict::judge(Some(settles_fast(&fo_tip))),
        cause,
    })
}

/// The paper's linear loops compared: each design's crossover and phase margin on G(s), and the
/// PD's filter pole against its crossover.
fn linear_designs(lin_fo: &Hit, lin_pd: &Hit) -> Result<String, ReproduceError> {
    let err = ReproduceError::linear("paper 003 the designs' margins");
    let margins = |law: Law| -> Result<control_math::margins::Margins, ReproduceError> {
        let l = law
            .controller()
            .tf()
            .map_err(&err)?
            .series(plant().map_err(&err)?);
        control_math::margins::margins(&l, control_math::margins::Band::default()).map_err(&err)
    };
    let (pd, fo) = (margins(Law::Pd)?, margins(Law::Fopd)?);
    let pole = match Law::Pd.controller() {
        Controller::Pd { tn, .. } => 1.0 / tn,
        _ => f64::NAN,
    };
    let faster = Check::below(settling(lin_pd), settling(lin_fo));
    Ok(format!(
        " On G(s) of eq. 15 the PD of eq. 16 {} the FO-PD (PD: crossover {}, phase margin \
         {:.1}°, filter pole at {pole:.0} rad/s; FO-PD: crossover {}, phase margin {:.1}°){}",
        if faster.holds() {
            "settles faster than"
        } else {
            "does not settle faster than"
        },
        rad_s(pd.gain_crossover),
        pd.phase_margin_deg,
        rad_s(fo.gain_crossover),
        fo.phase_margin_deg,
        if faster.holds() {
            ": the paper's own linear model contradicts the claim, whose comparison is of its \
             experiments only."
        } else {
            "."
        }
    ))
}

/// Fig. 7 against Fig. 6: the PD settles later and with more oscillations than the FO-PD; the
/// cause notes where the paper's linear model disagrees, reruns an unsettled PD
/// ([`pd_instability`]) and adds the collocated sensor's results.
fn pd_against_fopd(repo: &Path, runs: &Runs) -> Result<Claim, ReproduceError> {
    let better = |fo: &Hit, pd: &Hit| {
        fo.m.settled
            .and(pd.m.settled)
            .and(Check::below(settling(fo), settling(pd)))
            .and(Check::below(fo.oscillations, pd.oscillations))
    };
    let (fo_tip, fo_col) = (runs.hit(1, 0, 0), runs.hit(1, 1, 0));
    let (pd_tip, pd_col) = (runs.hit(0, 0, 0), runs.hit(0, 1, 0));
    let (lin_fo, lin_pd) = (runs.lin_hit(1, 0), runs.lin_hit(0, 0));
    let lin_ok = better(&lin_fo, &lin_pd);
    let co = better(&fo_tip, &pd_tip);
    let mut cause = agreement(
        Some(lin_ok),
        Some(co),
        "both settle, and the PD takes longer with more oscillations (half the sign changes of the deviation beyond the band)",
    );
    if !lin_ok.holds() {
        cause += &linear_designs(&lin_fo, &lin_pd)?;
    }
    if !pd_tip.m.settled.holds() {
        cause += &pd_instability(repo, runs)?;
    }
    cause += &format!(
        " With the collocated sensor: FO-PD {}, PD {}.",
        describe(&fo_col),
        describe(&pd_col)
    );
    Ok(Claim {
        paper: "003",
        figure: "Fig. 7 against Fig. 6, PD".into(),
        statement: "The PD gives a greater settling time than the FO-PD and more oscillations until the vibration is cancelled".into(),
        linear: format!("PD {}; FO-PD {}", describe(&lin_pd), describe(&lin_fo)),
        cosim: format!("{}: PD {}; FO-PD {}", Sensor::Tip.label(), describe(&pd_tip), describe(&fo_tip)),
        verdict: Verdict::judge(Some(co)),
        cause,
    })
}

/// The change of settling time the tip mass makes, when both runs settle.
fn settling_change(a: &Hit, b: &Hit) -> Option<f64> {
    match (a.m.recovery, b.m.recovery) {
        (Some(x), Some(y)) if a.m.settled.and(b.m.settled).holds() => Some((y - x).abs()),
        _ => None,
    }
}

/// Fig. 8's robustness, on (without, with the tip mass) of each law: the FO-PD still settles
/// within [`FAST`] and its settling time changes no more than the PD's (a PD that stops settling
/// counts as the larger change, an FO-PD that does as a failure).
fn robust(fo: (&Hit, &Hit), pd: (&Hit, &Hit)) -> Check {
    let change = |h: (&Hit, &Hit)| settling_change(h.0, h.1).unwrap_or(f64::INFINITY);
    settles_fast(fo.1)
        .and(Check::below(change(fo), f64::INFINITY))
        .and(Check::at_most(change(fo), change(pd)))
}

/// Fig. 8: with the 2 g tip mass the FO-PD is the more robust ([`robust`]); the cause gives the
/// mode-1 shift and the collocated sensor's results.
fn tip_mass(runs: &Runs) -> Claim {
    let hits = |l: usize, s: usize| (runs.hit(l, s, 0), runs.hit(l, s, 1));
    let (fo_t, pd_t) = (hits(1, 0), hits(0, 0));
    let (fo_c, pd_c) = (hits(1, 1), hits(0, 1));
    let lin = |l: usize| (runs.lin_hit(l, 0), runs.lin_hit(l, 1));
    let (lin_fo, lin_pd) = (lin(1), lin(0));
    let lin_robust = robust((&lin_fo.0, &lin_fo.1), (&lin_pd.0, &lin_pd.1));
    let co = robust((&fo_t.0, &fo_t.1), (&pd_t.0, &pd_t.1));
    let grams = 1e3 * TIP_MASS.1;
    let mut cause = agreement(
        Some(lin_robust),
        Some(co),
        &format!(
            "with the {grams} g mass the FO-PD still settles within {FAST} s, and its settling time changes no more than the PD's (a PD that stops settling counts as the larger change)"
        ),
    );
    cause += &format!(
        " The {grams} g mass (at {} + {:?} m, as models/README.md) moves mode 1 from {:.2} to \
         {:.2} Hz in the co-simulation; the linear model takes the same ratio on ω_n, its static \
         gain kept. With the collocated sensor: FO-PD {} → {}; PD {} → {} ({}).",
        TIP_MASS.0,
        TIP_MASS.2,
        runs.f0,
        runs.f1,
        describe(&fo_c.0),
        describe(&fo_c.1),
        describe(&pd_c.0),
        describe(&pd_c.1),
        if robust((&fo_c.0, &fo_c.1), (&pd_c.0, &pd_c.1)).holds() {
            "the claim holds there"
        } else {
            "the claim does not hold there"
        }
    );
    Claim {
        paper: "003",
        figure: format!("Fig. 8, {grams} g tip mass"),
        statement: "With a 2 g mass near the free end the fractional order controller again has an outstanding performance (it is the more robust)".into(),
        linear: format!(
            "FO-PD {} → {}; PD {} → {}",
            describe(&lin_fo.0),
            describe(&lin_fo.1),
            describe(&lin_pd.0),
            describe(&lin_pd.1)
        ),
        cosim: format!(
            "{}: FO-PD {} → {}; PD {} → {}",
            Sensor::Tip.label(),
            describe(&fo_t.0),
            describe(&fo_t.1),
            describe(&pd_t.0),
            describe(&pd_t.1)
        ),
        verdict: Verdict::judge(Some(co)),
        cause,
    }
}

/// Whether coil 1's command `u` is at `level` (one of its limits).
fn at_limit(u: f64, level: f64) -> bool {
    Check::within(u, level, 1e-9).holds()
}

/// How long coil 1 sits at `level` (one of [`COIL`]'s limits) in the [`FAST`] after the hit [s].
fn saturated(tr: &Trace, level: f64) -> f64 {
    let n =
        tr.t.iter()
            .zip(&tr.columns[1])
            .filter(|(t, u)| **t >= HIT && **t < HIT + FAST && at_limit(**u, level))
            .count();
    n as f64 * H
}

fn recovery_text(h: &Hit) -> String {
    match h.m.recovery {
        Some(r) => format!(
            "back within {:.0} % of the peak after {r:.2} s",
            100.0 * BAND_SHARE
        ),
        None => format!("not back within {:.0} % by the end", 100.0 * BAND_SHARE),
    }
}

/// The index of the last sample before the hit.
fn before_hit(tr: &Trace) -> usize {
    tr.t.iter()
        .position(|&t| t >= HIT)
        .unwrap_or(0)
        .saturating_sub(1)
}

/// hall1/hall at the rest before the hit, where only the static bias force acts: how much of
/// the tip sensor's reading the collocated sensor sees for the same (first-mode) deflection.
fn static_ratio(tr: &Trace) -> f64 {
    let k = before_hit(tr);
    tr.columns[2][k] / tr.columns[0][k]
}

fn offset_text(tr: &Trace, rest: f64, bias: f64) -> String {
    let k = before_hit(tr);
    let coil = tr.columns[1][k];
    let end = tr.columns[0].last().copied().unwrap_or(f64::NAN);
    format!(
        " Off target: the beam rests at {rest:.2e} V before the hit and ends at {end:.2e} V, \
         with coil 1 at {coil:.2} V against the {bias} V bias the controllers work around (the \
         coil can only attract){}; the deviations above are from that rest, which the paper's \
         plots show as 0.",
        if Check::within(coil, bias, 1e-9).holds() {
            String::new()
        } else {
            format!(
                ": the {:.2} V the loop adds holds the beam against the bias's pull, and neither \
                 PD has integral action to remove the static error that takes",
                coil - bias
            )
        }
    )
}

/// An oscillation's growth over a window: its frequency, its exponential growth rate and how
/// much it grew.
#[derive(Debug, Clone, Copy)]
struct Growth {
    /// From the start of the record to the first sample at a coil limit [s].
    window: (f64, f64),
    hz: f64,
    /// σ of the least-squares fit of ln(amplitude) = ln A + σ t [1/s].
    rate: f64,
    /// The amplitude's last cycle over its first.
    factor: f64,
    /// Whole periods in the window (the fit needs at least 3).
    periods: usize,
}

impl Growth {
    /// Whether the window holds enough periods for the fit.
    fn measurable(&self) -> bool {
        self.rate.is_finite() && self.factor.is_finite()
    }

    /// "grows ×F at σ = R 1/s", or why the window cannot tell.
    fn text(&self) -> String {
        if self.measurable() {
            format!("grows ×{:.0} at σ = {:.0} 1/s", self.factor, self.rate)
        } else {
            format!(
                "cannot be measured: the window holds {} whole period{} (the fit needs \
                 {FIT_PERIODS})",
                self.periods,
                if self.periods == 1 { "" } else { "s" }
            )
        }
    }
}

/// How coil 1's oscillation grows from the start of `tr` until the coil first reaches one of
/// its limits: the loop is linear over that window. The oscillation is the command minus its
/// moving mean over one period of `hz_guess`; its amplitude is the largest |value| per period.
fn growth(tr: &Trace, hz_guess: f64) -> Growth {
    let u = &tr.columns[1];
    let h = tr.t.get(1).copied().unwrap_or(H) - tr.t.first().copied().unwrap_or(0.0);
    let first = u
        .iter()
        .position(|&v| at_limit(v, COIL.0) || at_limit(v, COIL.1))
        .unwrap_or(u.len());
    let period = ((1.0 / (hz_guess * h)).round() as usize).max(2);
    let end = first.min(u.len());
    let mean = |k: usize| {
        let (a, b) = (k.saturating_sub(period / 2), (k + period / 2 + 1).min(end));
        u[a..b].iter().sum::<f64>() / (b - a) as f64
    };
    let osc: Vec<f64> = (0..end).map(|k| u[k] - mean(k)).collect();
    let amp: Vec<(f64, f64)> = osc
        .chunks(period)
        .enumerate()
        .filter(|(_, c)| c.len() == period)
        .map(|(i, c)| {
            let mid = tr.t[i * period + period / 2];
            (mid, c.iter().fold(0.0, |m: f64, v| m.max(v.abs())))
        })
        .filter(|(_, a)| *a > 0.0)
        .collect();
    let window = (
        tr.t.first().copied().unwrap_or(0.0),
        tr.t.get(end.saturating_sub(1)).copied().unwrap_or(0.0),
    );
    let hz = frequency(&tr.t[..end], &osc, window.0);
    let rate = log_slope(&amp);
    let factor = match (amp.first(), amp.last()) {
        (Some(a), Some(b)) if amp.len() >= 2 => b.1 / a.1,
        _ => f64::NAN,
    };
    Growth {
        window,
        hz,
        rate,
        factor,
        periods: amp.len(),
    }
}

/// Periods a growth fit needs at least.
const FIT_PERIODS: usize = 3;

/// The slope σ of the least-squares line through (t, ln a) [1/s] (NaN with fewer than
/// [`FIT_PERIODS`] points).
fn log_slope(points: &[(f64, f64)]) -> f64 {
    if points.len() < FIT_PERIODS {
        return f64::NAN;
    }
    let n = points.len() as f64;
    let (st, sl) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), (t, v)| (a + t, b + v.ln()));
    let (mt, ml) = (st / n, sl / n);
    let (num, den) = points.iter().fold((0.0, 0.0), |(a, b), (t, v)| {
        (a + (t - mt) * (v.ln() - ml), b + (t - mt) * (t - mt))
    });
    num / den
}

/// The mode nearest to `hz`, with its number (1 the lowest).
fn nearest_mode(modes: &[Mode], hz: f64) -> Option<(usize, Mode)> {
    modes
        .iter()
        .copied()
        .enumerate()
        .min_by(|a, b| (a.1.hz - hz).abs().total_cmp(&(b.1.hz - hz).abs()))
        .map(|(i, m)| (i + 1, m))
}

/// An oscillation grows exponentially while the loop is linear: it grows by at least a factor
/// 10 (a decade, far beyond the cycle-to-cycle scatter of a sampled peak) with a positive fitted
/// rate before the coil first reaches a limit.
const GROWTH: f64 = 10.0;

fn grows(g: &Growth) -> Check {
    Check::above(g.rate, 0.0).and(Check::at_most(GROWTH, g.factor))
}

/// The PD on the tip sensor: what the unsettled run does, measured: the frequency it
/// oscillates at against the beam's modes, whether the oscillation grows exponentially while the
/// coil is within its limits (a linear instability, not a saturation cycle), and whether it
/// does the same at a finer communication step (not the sampling).
fn pd_instability(repo: &Path, runs: &Runs) -> Result<String, ReproduceError> {
    let pd_tip = &runs.cosim[0][0][0];
    let cycle = frequency(&pd_tip.t, &pd_tip.columns[0], HIT + 0.5);
    let before = {
        let pre: Vec<f64> = pd_tip
            .t
            .iter()
            .zip(&pd_tip.columns[1])
            .filter(|(t, _)| **t > HIT - 0.2 && **t < HIT)
            .map(|(_, u)| *u)
            .collect();
        (
            pre.iter().fold(f64::INFINITY, |a: f64, b| a.min(*b)),
            pre.iter().fold(f64::NEG_INFINITY, |a: f64, b| a.max(*b)),
        )
    };
    let fine = cosim(
        repo,
        Some(Law::Pd),
        Sensor::Tip,
        false,
        vec![set("run.step", FINE_STEP)],
    )?;
    let fine_settles = hit(&fine).m.settled;
    let (g, g_fine) = (growth(pd_tip, cycle), growth(&fine, cycle));
    let nearest = nearest_mode(&runs.modes, cycle);
    let mode_text = |m: &Option<(usize, Mode)>| {
        m.map_or_else(
            || "no mode".into(),
            |(n, m)| format!("mode {n} ({:.1} Hz, ζ = {:.3})", m.hz, m.zeta),
        )
    };
    let window_text = |g: &Growth| {
        if g.measurable() {
            format!("it oscillates at {:.0} Hz and {}", g.hz, g.text())
        } else {
            format!("its growth {}", g.text())
        }
    };
    let mut out = format!(
        " Rerun and measured (PD on the tip sensor): the loop oscillates at {cycle:.0} Hz after \
         the hit, nearest to our beam's {} (MuJoCo's modes at rest: {}), with coil 1 swinging \
         over {:.2}–{:.2} V already before it. From the start of the run until coil 1 first \
         reaches a limit ({:.3}–{:.3} s) {}; at a {} ms communication step {}, and it {} after \
         the hit.",
        mode_text(&nearest),
        runs.modes
            .iter()
            .take(3)
            .map(|m| format!("{:.1} Hz", m.hz))
            .collect::<Vec<_>>()
            .join(", "),
        before.0,
        before.1,
        g.window.0,
        g.window.1,
        window_text(&g),
        1e3 * FINE_STEP,
        window_text(&g_fine),
        if fine_settles.holds() {
            "settles"
        } else {
            "does not settle"
        }
    );
    let mode2 = nearest.is_some_and(|(n, _)| n == 2);
    let linear = grows(&g);
    let not_sampling = grows(&g_fine).and(!fine_settles);
    let order = plant()
        .and_then(|g| g.to_polys())
        .map_or(0, |(_, den)| den.len().saturating_sub(1));
    if linear.and(not_sampling).holds() && mode2 {
        out += &format!(
            " So it is a linear instability of mode 2, not the saturation (it grows while the \
             coil is within its limits) or the sampling (it grows at the finer step too). The \
             paper's G(s) (eq. 15) is of order {order}, one mode: neither its design nor our \
             linear model sees mode 2. Which property of the real beam keeps its PD stable (more \
             damping of mode 2 than our stiffness-proportional ζ = {:.3}, the coil's inductance \
             filtering the drive, or mode 2's shape at the sensors) is not found: the paper \
             gives no data on mode 2 or the coil.",
            nearest.map_or(f64::NAN, |(_, m)| m.zeta)
        );
    } else {
        let mut not = Vec::new();
        if !mode2 {
            not.push("the oscillation is not nearest to mode 2");
        }
        if !g.measurable() {
            not.push(
                "whether it grows while the coil is within its limits cannot be measured \
                 (coil 1 reaches a limit within the first periods)",
            );
        } else if !linear.holds() {
            not.push("it does not grow exponentially while the coil is within its limits");
        }
        if g_fine.measurable() && !not_sampling.holds() {
            not.push("at the finer step it does not grow, or it settles");
        }
        out += &format!(" The cause is not established: {}.", not.join("; "));
    }
    Ok(out)
}
