//! Paper 002 (optimal PI against Maione's FOPI on the 3D crane): Fig. 3 (disturbance only),
//! Figs. 5a–d (gain, delay, time-constant errors and gain with delay) and Fig. 9 (both axes,
//! reference 0.27 m, 30 % disturbance from 5 s), each on the paper's linear model and on the
//! MuJoCo crane with the PI and FOPI FMUs.

use std::path::Path;

use crate::design::p002::{TABLE1, TABLE3, TABLE4, implied_x_plant};
use control_math::Tf;
use control_math::approx::ApproxOptions;
use control_math::catalog::{Controller, integrator_lag};
use control_math::nyquist::nyquist_stability;
use control_math::response::{Signals, Structure, simulate};

use super::metrics::{
    BAND_SHARE, DisturbanceMetrics, band, crossing_frequency, disturbance_metrics,
};
use super::run::{Trace, run_scenario, set};
use super::{Check, Claim, ReproduceError, Verdict, agreement};
use cosim_outputs::plot::{Curve, plot_overlay};

/// The communication step of the crane scenarios, and of the linear simulation.
const H: f64 = 0.01;
/// The input disturbance of every experiment.
const DISTURBANCE: f64 = 0.3;

/// A sampled response: times and values.
type Series = (Vec<f64>, Vec<f64>);

/// One of the two controllers, on one axis.
struct Law {
    name: &'static str,
    scenario: &'static str,
    /// The controller's name in its scenario.
    component: &'static str,
    controller: Controller,
}

fn laws(axis: usize) -> [Law; 2] {
    [
        Law {
            name: "PI",
            scenario: "crane_pi.toml",
            component: "pi_x",
            controller: Controller::Pi {
                kp: TABLE3[axis][0],
                ki: TABLE3[axis][1],
            },
        },
        Law {
            name: "FOPI",
            scenario: "crane_fopi.toml",
            component: "fopi_x",
            controller: Controller::Fopi {
                kp: TABLE4[axis][0],
                ki: TABLE4[axis][1],
                alpha: 0.7,
            },
        },
    ]
}

/// A modelling error of Figs. 5a–d.
#[derive(Debug, Clone, Copy)]
struct Variant {
    gain: f64,
    time_constant: f64,
    delay: f64,
}

const NOMINAL: Variant = Variant {
    gain: 1.0,
    time_constant: 1.0,
    delay: 0.0,
};

impl Variant {
    fn label(self) -> String {
        let mut parts = Vec::new();
        if self.gain != 1.0 {
            parts.push(format!("K×{}", self.gain));
        }
        if self.time_constant != 1.0 {
            parts.push(format!("T×{}", self.time_constant));
        }
        if self.delay != 0.0 {
            parts.push(format!("delay {} s", self.delay));
        }
        if parts.is_empty() {
            "nominal".into()
        } else {
            parts.join(", ")
        }
    }
}

/// Which x-axis plant: Table 1's identification, or the plant the printed x-axis controllers
/// imply (control-math `implied_x_plant`, K ≈ 0.268, T ≈ 0.104 s), on which Fig. 4's margins
/// are the printed ones. The MuJoCo crane is calibrated to Table 1; its implied variant scales
/// the x drive's gain and sets its armature (`plant.gain_scale.ux`, `plant.armature.x`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum PlantChoice {
    Table1,
    Implied,
}

impl PlantChoice {
    fn label(self) -> &'static str {
        match self {
            Self::Table1 => "Table 1 plant",
            Self::Implied => "implied x plant",
        }
    }
}

/// Moved mass without the armature, and the calibrated armature, per axis (models/README.md):
/// the x drive moves the rail, the cart, the line and the payload; the y drive all but the rail.
const MOVED: [(f64, f64); 2] = [(2.2 + 1.155 + 1.01, 14.451), (1.155 + 1.01, 6.257)];

/// An experiment: what the reference and the disturbance do, and for how long.
#[derive(Debug, Clone, Copy)]
struct Experiment {
    plant: PlantChoice,
    axis: usize,
    /// Reference step (at 0.5 s, as the scenarios have it); 0 for disturbance only.
    reference: f64,
    disturbance_time: f64,
    stop: f64,
    /// Coulomb friction on the axis as a fraction of the drive's full-scale force (the paper's
    /// dead zone: a command below it does not move the cart); 0 in the paper's experiments.
    dead_zone: f64,
}

/// The crane drives' force per unit command, x and y (models/README.md, calibrated a_x, a_y)
/// [N]: the full-scale force a dead zone is a fraction of.
const DRIVE_GAIN: [f64; 2] = [30.7505, 26.0437];

/// The dead zone Fig. 9's investigation tries: 5 % of the command range.
const DEAD_ZONE: f64 = 0.05;

/// What one controller did in one variant.
struct Result2 {
    /// The exact linear loop has no closed-loop pole in the right half plane.
    linear_stable: Check,
    linear: Option<Series>,
    cosim: Option<Series>,
}

impl Result2 {
    fn series(&self, side: Side) -> Option<&Series> {
        match side {
            Side::Linear => self.linear.as_ref(),
            Side::Cosim => self.cosim.as_ref(),
        }
    }

    fn metrics(&self, e: &Experiment, side: Side) -> Option<DisturbanceMetrics> {
        let (t, y) = self.series(side)?;
        Some(disturbance_metrics(t, y, e.reference, e.disturbance_time))
    }

    /// Settled (and, on the linear model, stable: its curve is of the rational approximation).
    fn settles(&self, e: &Experiment, side: Side) -> Check {
        let settled = Check::any(self.metrics(e, side).map(|m| m.settled));
        match side {
            Side::Cosim => settled,
            Side::Linear => self.linear_stable.and(settled),
        }
    }
}

const AXES: [&str; 2] = ["x", "y"];

/// The linear loop: the paper's plant K/(s(Ts+1)) with the variant's errors, and whether the
/// exact loop is stable (argument principle); its response when it is.
fn linear(
    law: &Law,
    v: Variant,
    e: &Experiment,
) -> Result<(Check, Option<Series>), ReproduceError> {
    let lin = ReproduceError::linear(format!("paper 002 {} {}", law.name, v.label()));
    let g = plant_tf(v, e)?;
    let c = law.controller.tf().map_err(&lin)?;
    let nyquist = nyquist_stability(&c.clone().series(g.clone())).map_err(&lin)?;
    let stable = Check::count_is(nyquist.closed_loop_rhp_poles, 0);
    if !stable.holds() {
        return Ok((stable, None));
    }
    // The FOPI as the paper implements it (Oustaloup N = 4 on [0.1, 100] rad/s).
    let options = ApproxOptions {
        delay_order: 10,
        ..ApproxOptions::papers()
    };
    // The scenarios step the reference at 0.5 s; the linear model starts there.
    let t0 = if e.reference != 0.0 { 0.5 } else { 0.0 };
    let signals = Signals {
        reference: e.reference,
        disturbance: DISTURBANCE,
        disturbance_time: e.disturbance_time - t0,
    };
    let structure = Structure::ErrorFeedback { c, prefilter: None };
    match simulate(&g, &structure, signals, e.stop - t0, H, &options) {
        Ok(r) => {
            let mut t: Vec<f64> = vec![0.0];
            let mut y = vec![0.0];
            t.extend(r.t.iter().map(|ti| ti + t0));
            y.extend(r.y);
            Ok((stable, Some((t, y))))
        }
        // The exact loop is stable but its rational approximation is not: no curve.
        Err(control_math::Error::Unstable(_)) => Ok((stable, None)),
        Err(source) => Err(lin(source)),
    }
}

/// The linear plant K/(s(T s + 1)) of the experiment with the variant's errors and delay.
fn plant_tf(v: Variant, e: &Experiment) -> Result<Tf, ReproduceError> {
    let (k, t) = plant_kt(e)?;
    let g = integrator_lag(k * v.gain, t * v.time_constant);
    Ok(if v.delay > 0.0 {
        g.series(Tf::delay(v.delay).map_err(ReproduceError::linear("a delay"))?)
    } else {
        g
    })
}

/// The exact loop's phase margin [°] and gain crossover [rad/s] for `law` in `v`.
fn phase_margin(
    law: &Law,
    v: Variant,
    e: &Experiment,
) -> Result<(f64, Option<f64>), ReproduceError> {
    let lin = ReproduceError::linear(format!("paper 002 {} {} margins", law.name, v.label()));
    let l = law.controller.tf().map_err(&lin)?.series(plant_tf(v, e)?);
    let m =
        control_math::margins::margins(&l, control_math::margins::Band::default()).map_err(&lin)?;
    Ok((m.phase_margin_deg, m.gain_crossover))
}

/// Half the peak-to-peak of `y` over the last [`SWING_WINDOW`]: what is left of the payload's
/// swing [m].
fn residual_swing(t: &[f64], y: &[f64]) -> f64 {
    let end = t.last().copied().unwrap_or(0.0);
    let (lo, hi) = t
        .iter()
        .zip(y)
        .filter(|(ti, _)| **ti >= end - SWING_WINDOW)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), (_, v)| {
            (a.min(*v), b.max(*v))
        });
    0.5 * (hi - lo)
}

/// The linear plant's K and T.
fn plant_kt(e: &Experiment) -> Result<(f64, f64), ReproduceError> {
    match e.plant {
        PlantChoice::Table1 => Ok(TABLE1[e.axis]),
        PlantChoice::Implied => {
            implied_x_plant().map_err(ReproduceError::linear("the implied x plant"))
        }
    }
}

/// The co-simulation: the law's scenario with the experiment and the variant as overrides.
/// `None` when the variant needs a negative armature (a time constant below the moved mass's
/// own m/b, which no drive can have).
fn cosim(
    repo: &Path,
    law: &Law,
    v: Variant,
    e: &Experiment,
) -> Result<Option<Series>, ReproduceError> {
    Ok(cosim_trace(repo, law, v, e)?.map(|tr| tr.curve(0)))
}

/// [`cosim`] with the axis position and the payload's swing angle on it (β for x, α for y).
fn cosim_trace(
    repo: &Path,
    law: &Law,
    v: Variant,
    e: &Experiment,
) -> Result<Option<Trace>, ReproduceError> {
    let what = format!(
        "paper 002 {} {} ({} axis)",
        law.name,
        v.label(),
        AXES[e.axis]
    );
    let axis = AXES[e.axis];
    let c = law.component;
    let mut o = vec![
        set("run.stop_time", e.stop),
        set("reference.x.signal.final", e.reference),
        set("disturbance.0.signal.time", e.disturbance_time),
        set("disturbance.0.signal.final", DISTURBANCE),
    ];
    if axis == "y" {
        let (kp, ki) = match &law.controller {
            Controller::Pi { kp, ki } | Controller::Fopi { kp, ki, .. } => (*kp, *ki),
            _ => (0.0, 0.0),
        };
        o.extend([
            set(&format!("controller.{c}.inputs.y"), "plant.y"),
            set(&format!("controller.{c}.outputs.u"), "plant.uy"),
            set(&format!("controller.{c}.parameters.Kp"), kp),
            set(&format!("controller.{c}.parameters.Ki"), ki),
            set("disturbance.0.target", "plant.uy"),
            set("metrics.0.signal", "plant.y"),
        ]);
    }
    // The plant's K and T relative to Table 1's: the drive gain scales K; the armature scales
    // the moved inertia, so T, by the rigid relation T = (m + armature)/b (the identification
    // fit then returns T within 3 %: mujoco-plant's `joint_armature_sets_the_drive_time_constant`).
    let (k, t) = plant_kt(e)?;
    let (k0, t0) = TABLE1[e.axis];
    let gain = v.gain * k / k0;
    let inertia = v.time_constant * t / t0;
    if gain != 1.0 {
        o.push(set(&format!("plant.gain_scale.u{axis}"), gain));
    }
    if inertia != 1.0 {
        let (m, a) = MOVED[e.axis];
        let armature = inertia * (m + a) - m;
        if armature < 0.0 {
            return Ok(None);
        }
        o.push(set(&format!("plant.armature.{axis}"), armature));
    }
    if e.dead_zone > 0.0 {
        o.push(set(
            &format!("plant.friction.{axis}"),
            e.dead_zone * DRIVE_GAIN[e.axis],
        ));
    }
    if v.delay > 0.0 {
        let steps = (v.delay / H).round() as i64;
        o.push(set(&format!("plant.input_delay.u{axis}"), steps));
    }
    let swing = ["plant.beta", "plant.alpha"][e.axis];
    let trace = run_scenario(
        repo,
        law.scenario,
        &o,
        &[&format!("plant.{axis}"), swing],
        &what,
    )?;
    Ok(Some(trace))
}

/// Both laws in one variant of an experiment.
fn run_both(repo: &Path, v: Variant, e: &Experiment) -> Result<[Result2; 2], ReproduceError> {
    let one = |law: &Law| -> Result<Result2, ReproduceError> {
        let (linear_stable, lin) = linear(law, v, e)?;
        let cosim = cosim(repo, law, v, e)?;
        Ok(Result2 {
            linear_stable,
            linear: lin,
            cosim,
        })
    };
    let [pi, fopi] = laws(e.axis);
    Ok([one(&pi)?, one(&fopi)?])
}

fn mm(x: f64) -> String {
    format!("{:.1} mm", 1e3 * x)
}

/// A response in the report; `stable` is the exact linear loop's stability (none for a
/// co-simulation, whose stability shows in its response).
fn describe(m: Option<DisturbanceMetrics>, stable: Option<Check>) -> String {
    match m {
        _ if stable.is_some_and(|s| !s.holds()) => "unstable".into(),
        None => "no response".into(),
        Some(m) if !m.settled.holds() => format!("does not settle (peak {})", mm(m.peak)),
        Some(m) => format!(
            "peak {}, recovery {}, IAE {:.4} m·s",
            mm(m.peak),
            m.recovery
                .map_or_else(|| "–".into(), |r| format!("{r:.2} s")),
            m.iae
        ),
    }
}

/// Per variant: "PI …; FOPI …", for the linear model or the co-simulation.
fn table(variants: &[(Variant, [Result2; 2])], e: &Experiment, linear: bool) -> String {
    variants
        .iter()
        .map(|(v, r)| {
            let each: Vec<String> = ["PI", "FOPI"]
                .iter()
                .zip(r)
                .map(|(n, r)| {
                    let d = if linear {
                        describe(r.metrics(e, Side::Linear), Some(r.linear_stable))
                    } else if r.cosim.is_none() {
                        "not run (T below the moved mass's own m/b: a negative armature)".into()
                    } else {
                        describe(r.metrics(e, Side::Cosim), None)
                    };
                    format!("{n} {d}")
                })
                .collect();
            if variants.len() == 1 {
                each.join("; ")
            } else {
                format!("{}: {}", v.label(), each.join("; "))
            }
        })
        .collect::<Vec<_>>()
        .join(" — ")
}

fn figure(
    figures: &Path,
    file: &str,
    title: &str,
    variants: &[(Variant, [Result2; 2])],
    law: usize,
    axis: usize,
) -> Result<(), ReproduceError> {
    let name = ["PI", "FOPI"][law];
    let mut curves = Vec::new();
    for (v, r) in variants {
        let r = &r[law];
        let label = if variants.len() == 1 {
            name.to_string()
        } else {
            format!("{name} {}", v.label())
        };
        if let Some((t, y)) = &r.cosim {
            curves.push(Curve {
                label: format!("{label}, MuJoCo"),
                t: t.clone(),
                y: y.clone(),
            });
        }
        if let Some((t, y)) = &r.linear {
            curves.push(Curve {
                label: format!("{label}, linear model"),
                t: t.clone(),
                y: y.clone(),
            });
        }
    }
    plot_overlay(
        &curves,
        &format!("{title}: {} axis position [m] against time [s]", AXES[axis]),
        &figures.join(file),
    )?;
    Ok(())
}

/// Which model a judgement looks at.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Side {
    Linear,
    Cosim,
}

type Runs = [(Variant, [Result2; 2])];

/// One of the disturbance figures (Figs. 3 and 5a–d): its variants, the claim, and how the
/// claim is judged on one side.
struct DisturbanceFigure {
    id: &'static str,
    title: &'static str,
    statement: &'static str,
    /// What the judge checks, said of the figure's variants.
    basis: fn(&[Variant]) -> String,
    variants: Vec<Variant>,
    judge: fn(&Runs, &Experiment, Side) -> Check,
}

fn vary(f: impl Fn(f64) -> Variant, values: &[f64]) -> Vec<Variant> {
    values.iter().map(|&x| f(x)).collect()
}

/// Fig. 3: the PI's peak and recovery both smaller.
fn pi_faster(r: &Runs, e: &Experiment, side: Side) -> Check {
    let (p, f) = (r[0].1[0].metrics(e, side), r[0].1[1].metrics(e, side));
    let recovery = |m: &DisturbanceMetrics| m.recovery.unwrap_or(f64::INFINITY);
    Check::any(
        p.zip(f).map(|(p, f)| {
            Check::below(p.peak, f.peak).and(Check::below(recovery(&p), recovery(&f)))
        }),
    )
}

/// Fig. 5a: every run settles.
fn all_settle(r: &Runs, e: &Experiment, side: Side) -> Check {
    Check::all(
        r.iter()
            .flat_map(|(_, r)| r.iter().map(|r| r.settles(e, side))),
    )
}

/// Fig. 5b: PI settles at the first two delays, not the third; FOPI at all.
fn pi_fails_beyond_0_1(r: &Runs, e: &Experiment, side: Side) -> Check {
    r[0].1[0]
        .settles(e, side)
        .and(r[1].1[0].settles(e, side))
        .and(!r[2].1[0].settles(e, side))
        .and(Check::all(r.iter().map(|(_, r)| r[1].settles(e, side))))
}

/// Fig. 5c: every run settles and the PI's IAE is the smaller in each.
fn pi_better(r: &Runs, e: &Experiment, side: Side) -> Check {
    all_settle(r, e, side).and(Check::all(r.iter().map(|(_, r)| {
        Check::any(
            r[0].metrics(e, side)
                .zip(r[1].metrics(e, side))
                .map(|(p, f)| Check::below(p.iae, f.iae)),
        )
    })))
}

/// Fig. 5d: the FOPI settles in each, and the PI does not or has the larger IAE.
fn fopi_better(r: &Runs, e: &Experiment, side: Side) -> Check {
    Check::all(r.iter().map(|(_, r)| {
        let smaller_iae = Check::any(
            r[0].metrics(e, side)
                .zip(r[1].metrics(e, side))
                .map(|(p, f)| Check::below(f.iae, p.iae)),
        );
        r[1].settles(e, side)
            .and((!r[0].settles(e, side)).or(smaller_iae))
    }))
}

fn disturbance_figures() -> Vec<DisturbanceFigure> {
    vec![
        DisturbanceFigure {
            id: "3",
            title: "Fig. 3 (disturbance 0.3 from 3 s)",
            statement: "Disturbance 0.3 from 3 s: the optimal PI eliminates it faster and with a smaller overshoot than the FOPI",
            basis: |_| "the PI's peak deviation and recovery time both smaller".into(),
            variants: vec![NOMINAL],
            judge: pi_faster,
        },
        DisturbanceFigure {
            id: "5a",
            title: "Fig. 5a (gain ×2, ×4, ×8)",
            statement: "Gain ×2, ×4, ×8: both controllers keep the loop stable and eliminate the disturbance",
            basis: |_| "every run settles".into(),
            variants: vary(|g| Variant { gain: g, ..NOMINAL }, &[2.0, 4.0, 8.0]),
            judge: all_settle,
        },
        DisturbanceFigure {
            id: "5b",
            title: "Fig. 5b (delay 0.05, 0.1, 0.2 s)",
            statement: "Delay 0.05, 0.1, 0.2 s: the optimal PI tolerates 0.1 s and is unstable beyond it; the FOPI stays stable at all three",
            basis: |v| {
                format!(
                    "the PI settles at {} and {} s and not at {} s; the FOPI settles at all three",
                    v[0].delay, v[1].delay, v[2].delay
                )
            },
            variants: vary(
                |d| Variant {
                    delay: d,
                    ..NOMINAL
                },
                &[0.05, 0.1, 0.2],
            ),
            judge: pi_fails_beyond_0_1,
        },
        DisturbanceFigure {
            id: "5c",
            title: "Fig. 5c (time constant ×0.3, ×1.5, ×4)",
            statement: "Time constant ×0.3, ×1.5, ×4: both controllers are robust, the optimal PI performs better",
            basis: |_| "every run settles and the PI's IAE is the smaller in each".into(),
            variants: vary(
                |c| Variant {
                    time_constant: c,
                    ..NOMINAL
                },
                &[0.3, 1.5, 4.0],
            ),
            judge: pi_better,
        },
        DisturbanceFigure {
            id: "5d",
            title: "Fig. 5d (gain ×2 with delay 0.05, 0.1, 0.25 s)",
            statement: "Gain ×2 with delay 0.05, 0.1, 0.25 s: the FOPI performs better than the optimal PI (it is the more robust)",
            basis: |_| {
                "in every run the FOPI settles, and the PI does not or has the larger IAE".into()
            },
            variants: vary(
                |d| Variant {
                    gain: 2.0,
                    delay: d,
                    ..NOMINAL
                },
                &[0.05, 0.1, 0.25],
            ),
            judge: fopi_better,
        },
    ]
}

/// The disturbance experiments' time: the paper's disturbance at 3 s, and 17 s after it, long
/// enough for the FOPI's fractional integral (its error decays as a power of time, not
/// exponentially) to be judged.
const DISTURBANCE_STOP: f64 = 20.0;

fn slug(plant: PlantChoice) -> &'static str {
    match plant {
        PlantChoice::Table1 => "table1",
        PlantChoice::Implied => "implied",
    }
}

/// What the investigation of the differences found, computed (not typed in): the causes the
/// report gives.
struct Findings {
    /// Per axis: the FOPI's DC gain as implemented and the error d/C(0) it leaves [m].
    fopi_dc: [(f64, f64); 2],
    /// Fig. 3's co-simulated PI run (Table 1 plant): the residual swing of x (half its
    /// peak-to-peak over the last [`SWING_WINDOW`]) [m], that run's settling band [m], and the
    /// payload's swing frequency (mean crossings of β after the disturbance) [Hz].
    swing: (f64, f64, f64),
    /// The PI's delay margin on Table 1's plant and on the implied plant [s].
    pi_delay_margin: (f64, f64),
}

/// The window over which [`residual_swing`] measures what is left of the swing [s].
const SWING_WINDOW: f64 = 2.0;

/// The PI's delay margin the paper prints (sec. 4, Fig. 4: "delay margin is 0.138(s)") [s], and
/// its printed precision.
const PRINTED_PI_DELAY_MARGIN: (f64, f64) = (0.138, 0.0005);

/// The rational approximation of the FOPI as the paper implements it, in words.
fn oustaloup_text() -> String {
    let o = ApproxOptions::papers();
    format!(
        "Oustaloup N = {} on [{}, {}] rad/s",
        o.oustaloup_n, o.w_l, o.w_h
    )
}

/// The FOPI's fractional order.
fn fopi_order() -> f64 {
    match laws(0)[1].controller {
        Controller::Fopi { alpha, .. } => alpha,
        _ => f64::NAN,
    }
}

fn findings(repo: &Path) -> Result<Findings, ReproduceError> {
    let lin = ReproduceError::linear;
    let options = ApproxOptions::papers();
    let mut fopi_dc = [(0.0, 0.0); 2];
    for (axis, slot) in fopi_dc.iter_mut().enumerate() {
        let c = laws(axis)[1].controller.tf().map_err(lin("the FOPI"))?;
        let approx = control_math::approx::rationalize(&c, &options).map_err(lin("the FOPI"))?;
        // The rational approximation is finite at DC; 1e-9 rad/s is DC to many digits.
        let dc = approx.freq(1e-9).norm();
        *slot = (dc, DISTURBANCE / dc);
    }
    let e = Experiment {
        plant: PlantChoice::Table1,
        axis: 0,
        reference: 0.0,
        disturbance_time: 3.0,
        stop: DISTURBANCE_STOP,
        dead_zone: 0.0,
    };
    let [pi, _] = laws(0);
    let swing = match cosim_trace(repo, &pi, NOMINAL, &e)? {
        Some(tr) => {
            let m = disturbance_metrics(&tr.t, &tr.columns[0], 0.0, e.disturbance_time);
            (
                residual_swing(&tr.t, &tr.columns[0]),
                band(m.peak),
                crossing_frequency(&tr.t, &tr.columns[1], e.disturbance_time),
            )
        }
        None => (f64::NAN, f64::NAN, f64::NAN),
    };
    let mut dm = [0.0; 2];
    for (slot, plant) in dm
        .iter_mut()
        .zip([PlantChoice::Table1, PlantChoice::Implied])
    {
        let (k, t) = plant_kt(&Experiment { plant, ..e })?;
        let l = pi
            .controller
            .tf()
            .map_err(lin("the PI"))?
            .series(integrator_lag(k, t));
        *slot = control_math::margins::margins(&l, control_math::margins::Band::default())
            .map_err(lin("the PI loop"))?
            .delay_margin;
    }
    Ok(Findings {
        fopi_dc,
        swing,
        pi_delay_margin: (dm[0], dm[1]),
    })
}

impl Findings {
    /// The causes of a claim's failure: which laws failed to settle where.
    fn causes(&self, runs: &Runs, e: &Experiment, delays: bool) -> Result<String, ReproduceError> {
        let mut out = self.linear_margins(runs, e)?;
        let fopi_fails = |side| Check::any(runs.iter().map(|(_, r)| !r[1].settles(e, side)));
        if fopi_fails(Side::Linear).or(fopi_fails(Side::Cosim)).holds() {
            out += &self.fopi_offset(runs, e);
        }
        let pi_fails_cosim_only = Check::any(runs.iter().map(|(_, r)| {
            r[0].settles(e, Side::Linear)
                .and(!r[0].settles(e, Side::Cosim))
        }));
        if pi_fails_cosim_only.holds() {
            out += &self.pi_swing();
        }
        if delays && e.plant == PlantChoice::Table1 {
            out += &self.delay_margins(runs);
        }
        Ok(out)
    }

    /// A law the linear model does not settle, other than the FOPI's offset (explained by
    /// [`Self::fopi_offset`]): its exact loop's phase margin says why.
    fn linear_margins(&self, runs: &Runs, e: &Experiment) -> Result<String, ReproduceError> {
        let laws = laws(e.axis);
        let mut rings = Vec::new();
        for (v, r) in runs {
            for (i, law) in laws.iter().enumerate() {
                let offset_only = i == 1 && r[1].linear_stable.holds();
                if !r[i].settles(e, Side::Linear).holds() && !offset_only {
                    let (pm, wgc) = phase_margin(law, *v, e)?;
                    rings.push(format!(
                        "{} {}: phase margin {pm:.1}°{}",
                        law.name,
                        v.label(),
                        wgc.map_or_else(String::new, |w| format!(" at {w:.2} rad/s"))
                    ));
                }
            }
        }
        if rings.is_empty() {
            return Ok(String::new());
        }
        Ok(format!(
            " Cause (linear model): the exact loops' margins: {}; a negative margin is an \
             unstable loop, a small one rings longer than the run's {} s after the disturbance.",
            rings.join("; "),
            e.stop - e.disturbance_time
        ))
    }

    /// The FOPI's offset: its DC gain as implemented, the error it predicts, and where the runs
    /// end against it.
    fn fopi_offset(&self, runs: &Runs, e: &Experiment) -> String {
        let (dc, err) = self.fopi_dc[e.axis];
        let ends = |side| {
            list_mm(
                runs.iter()
                    .filter_map(|(_, r)| r[1].metrics(e, side).map(|m| m.final_error)),
            )
        };
        format!(
            " Cause (FOPI): as the paper implements it ({}) the FOPI has no integral action \
             below {} rad/s: its DC gain is C(0) = {dc:.1}, so a constant input disturbance of \
             {DISTURBANCE} leaves e = {DISTURBANCE}/C(0) = {} on the integrating plant (the exact \
             s^-{} would remove it, slowly); its runs end {} (linear model) and {} \
             (co-simulation) off target.",
            oustaloup_text(),
            ApproxOptions::papers().w_l,
            mm(err),
            fopi_order(),
            ends(Side::Linear),
            ends(Side::Cosim)
        )
    }

    /// The PI's failure on MuJoCo only: the payload's swing, measured.
    fn pi_swing(&self) -> String {
        let (swing, band, f) = self.swing;
        let beyond = Check::above(swing, band);
        format!(
            " Cause (PI on MuJoCo): the crane's payload swings at {f:.2} Hz (measured on β after \
             Fig. 3's disturbance) with no swing damping (none is published, none is modelled: \
             models/README.md), and the swing it couples into the cart keeps x moving by ±{} \
             over the run's last {SWING_WINDOW} s, {} the {:.0} % band ({}) the linear model \
             settles into; the paper's model has no pendulum.",
            mm(swing),
            if beyond.holds() {
                "more than"
            } else {
                "within"
            },
            100.0 * BAND_SHARE,
            mm(band)
        )
    }

    /// The PI's delay margins on both plants, against the figure's delays and the printed one.
    fn delay_margins(&self, runs: &Runs) -> String {
        let (table1, implied) = self.pi_delay_margin;
        let destabilising: Vec<String> = runs
            .iter()
            .map(|(v, _)| v.delay)
            .filter(|&d| Check::at_most(table1, d).holds())
            .map(|d| format!("{d} s"))
            .collect();
        let (printed, precision) = PRINTED_PI_DELAY_MARGIN;
        let matches = Check::within(implied, printed, precision);
        format!(
            " Cause (delays, Table 1 plant): the PI's delay margin on Table 1's x plant is \
             {table1:.3} s, so {} destabilise{} the linear loop; on the implied x plant it is \
             {implied:.3} s, against the paper's {printed} s (Fig. 4){}.",
            if destabilising.is_empty() {
                "none of the figure's delays".to_owned()
            } else {
                destabilising.join(", ")
            },
            if destabilising.len() == 1 { "s" } else { "" },
            if matches.holds() {
                ": Fig. 4 was computed on that plant (see docs/reproduction.md)"
            } else {
                ", which it does not match either"
            }
        )
    }
}

/// Lengths in mm joined by " / ".
fn list_mm(v: impl Iterator<Item = f64>) -> String {
    v.map(mm).collect::<Vec<_>>().join(" / ")
}

/// Every claim of paper 002, its figures written into `figures`.
pub fn claims(repo: &Path, figures: &Path) -> Result<Vec<Claim>, ReproduceError> {
    let mut out = Vec::new();
    let found = findings(repo)?;
    for plant in [PlantChoice::Table1, PlantChoice::Implied] {
        let e = Experiment {
            plant,
            axis: 0,
            reference: 0.0,
            disturbance_time: 3.0,
            stop: DISTURBANCE_STOP,
            dead_zone: 0.0,
        };
        for fig in disturbance_figures() {
            let runs: Vec<(Variant, [Result2; 2])> = fig
                .variants
                .iter()
                .map(|&v| Ok((v, run_both(repo, v, &e)?)))
                .collect::<Result<_, ReproduceError>>()?;
            for law in 0..2 {
                figure(
                    figures,
                    &format!(
                        "002_fig{}_{}_{}.svg",
                        fig.id,
                        slug(plant),
                        ["pi", "fopi"][law]
                    ),
                    &format!("Paper 002 {}, {}", fig.title, plant.label()),
                    &runs,
                    law,
                    0,
                )?;
            }
            let lin = (fig.judge)(&runs, &e, Side::Linear);
            let complete = runs
                .iter()
                .all(|(_, r)| r.iter().all(|r| r.cosim.is_some()));
            let co = complete.then(|| (fig.judge)(&runs, &e, Side::Cosim));
            out.push(Claim {
                paper: "002",
                figure: format!("Fig. {}, {}", fig.id, plant.label()),
                statement: fig.statement.into(),
                linear: table(&runs, &e, true),
                cosim: table(&runs, &e, false),
                verdict: Verdict::judge(co),
                cause: agreement(Some(lin), co, &(fig.basis)(&fig.variants))
                    + &found.causes(&runs, &e, fig.id == "5b" || fig.id == "5d")?,
            });
        }
    }
    for (plant, axis) in [
        (PlantChoice::Table1, 0),
        (PlantChoice::Implied, 0),
        (PlantChoice::Table1, 1),
    ] {
        out.push(fig9(repo, figures, plant, axis, &found)?);
    }
    Ok(out)
}

/// Fig. 9: reference 0.27 m, 30 % disturbance from 5 s.
fn fig9(
    repo: &Path,
    figures: &Path,
    plant: PlantChoice,
    axis: usize,
    found: &Findings,
) -> Result<Claim, ReproduceError> {
    let e = Experiment {
        plant,
        axis,
        reference: 0.27,
        disturbance_time: 5.0,
        stop: 10.0,
        dead_zone: 0.0,
    };
    let panel = ["a", "b"][axis];
    let runs = vec![(NOMINAL, run_both(repo, NOMINAL, &e)?)];
    for law in 0..2 {
        figure(
            figures,
            &format!(
                "002_fig9{panel}_{}_{}.svg",
                slug(plant),
                ["pi", "fopi"][law]
            ),
            &format!(
                "Paper 002 Fig. 9{panel} (reference {} m, disturbance {DISTURBANCE} from {} s), {}",
                e.reference,
                e.disturbance_time,
                plant.label()
            ),
            &runs,
            law,
            axis,
        )?;
    }
    let [pi, fopi] = &runs[0].1;
    // "A steady-state error": the FOPI ends outside the settling band while the PI is in it.
    let judge = |side: Side| {
        pi.metrics(&e, side)
            .zip(fopi.metrics(&e, side))
            .map(|(p, f)| {
                Check::at_most(p.final_error, band(f.peak))
                    .and(Check::above(f.final_error, band(f.peak)))
            })
    };
    let text = |side: Side| {
        let err = |r: &Result2| {
            r.metrics(&e, side)
                .map_or_else(|| "–".into(), |m| mm(m.final_error))
        };
        format!("error at {} s: PI {}, FOPI {}", e.stop, err(pi), err(fopi))
    };
    let (lin, co) = (judge(Side::Linear), judge(Side::Cosim));
    let mut cause = agreement(
        lin,
        co,
        &format!(
            "at {} s the PI is within the settling band and the FOPI outside it",
            e.stop
        ),
    );
    let (dc, err) = found.fopi_dc[axis];
    cause += &format!(
        " The FOPI's error: the paper blames the real drive's dead zone (a small voltage does not \
         start the motor); our models have none (linear drives, viscous friction only), yet the \
         FOPI ends off target too: as implemented ({}) its DC gain is C(0) = {dc:.1}, which \
         leaves {DISTURBANCE}/C(0) = {} against the disturbance, with or without a dead zone.",
        oustaloup_text(),
        mm(err)
    );
    let pi_off = Check::any(
        pi.metrics(&e, Side::Cosim)
            .map(|m| Check::above(m.final_error, band(m.peak))),
    );
    if !co.is_some_and(Check::holds) && pi_off.holds() {
        let swing = pi.cosim.as_ref().map_or(0.0, |(t, y)| residual_swing(t, y));
        cause += &format!(
            " The PI's error on MuJoCo is the payload's swing: the {} m move sets the undamped \
             pendulum swinging and the cart still oscillates by ±{} over the last {SWING_WINDOW} \
             s (±{} after Fig. 3's disturbance alone); the linear model has no pendulum.",
            e.reference,
            mm(swing),
            mm(found.swing.0)
        );
    }
    // The paper's explanation tried: the same experiment with a dead zone (Coulomb friction).
    let dz = Experiment {
        dead_zone: DEAD_ZONE,
        ..e
    };
    let [pi_law, fopi_law] = laws(axis);
    let (pi_dz, fopi_dz) = (
        cosim(repo, &pi_law, NOMINAL, &dz)?,
        cosim(repo, &fopi_law, NOMINAL, &dz)?,
    );
    let final_error = |r: &Option<Series>| {
        r.as_ref().map_or(f64::NAN, |(t, y)| {
            disturbance_metrics(t, y, e.reference, e.disturbance_time).final_error
        })
    };
    let mut curves = Vec::new();
    for (name, r) in [("PI", &pi_dz), ("FOPI", &fopi_dz)] {
        if let Some((t, y)) = r {
            curves.push(Curve {
                label: format!("{name}, MuJoCo with a {:.0} % dead zone", 100.0 * DEAD_ZONE),
                t: t.clone(),
                y: y.clone(),
            });
        }
    }
    plot_overlay(
        &curves,
        &format!(
            "Paper 002 Fig. 9{panel} with a {:.0} % dead zone, {}: {} axis position [m] against time [s]",
            100.0 * DEAD_ZONE,
            plant.label(),
            AXES[axis]
        ),
        &figures.join(format!("002_fig9{panel}_{}_dead_zone.svg", slug(plant))),
    )?;
    let (pi_err, pi_dz_err, fopi_dz_err) = (
        final_error(&pi.cosim),
        final_error(&pi_dz),
        final_error(&fopi_dz),
    );
    let fopi_band = fopi
        .metrics(&e, Side::Cosim)
        .map_or(f64::NAN, |m| band(m.peak));
    cause += &format!(
        " The dead zone tried (rerun with Coulomb friction of {:.0} % of the drive's full-scale \
         force, {:.2} N): errors at {} s PI {}, FOPI {}. {} {}",
        100.0 * DEAD_ZONE,
        DEAD_ZONE * DRIVE_GAIN[axis],
        e.stop,
        mm(pi_dz_err),
        mm(fopi_dz_err),
        if Check::below(pi_dz_err, pi_err).holds() {
            format!(
                "Friction damps the cart and with it the swing: the PI's error falls from {} \
                 towards the paper's clean rejection.",
                mm(pi_err)
            )
        } else {
            format!(
                "The PI's error does not fall (from {}): friction does not remove the swing.",
                mm(pi_err)
            )
        },
        if Check::above(fopi_dz_err, fopi_band).holds() {
            format!(
                "The FOPI stays outside its band ({}) either way: its offset is the DC gain's, \
                 not the dead zone's.",
                mm(fopi_band)
            )
        } else {
            format!(
                "With the dead zone the FOPI is within its band ({}).",
                mm(fopi_band)
            )
        }
    );
    Ok(Claim {
        paper: "002",
        figure: format!("Fig. 9{panel} ({} axis), {}", AXES[axis], plant.label()),
        statement: "Reference 0.27 m, 30 % disturbance from 5 s, on the real crane: the optimal PI rejects the disturbance, the FOPI is left with a steady-state error (the paper: the motor's voltage is then too small to start it)".into(),
        linear: text(Side::Linear),
        cosim: text(Side::Cosim),
        verdict: Verdict::judge(co),
        cause,
    })
}
