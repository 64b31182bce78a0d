//! Paper 000 (fractional-order lag compensator on the NeuroArm): Figs. 8 and 9 (the three
//! joints' reference steps and control signals with the eq. 16 compensator, with and without
//! the prefilter F(s) = 1/(0.5 s + 1)) and the iso-damping claim (overshoot independent of the
//! process gain), on the paper's linear motor model (eq. 13) and on the voltage-driven MuJoCo arm
//! with the `fo_lag` FMUs (`scenarios/neuroarm_folag.toml`).

use std::path::Path;

use crate::design::p000::eq16;
use control_math::Tf;
use control_math::approx::ApproxOptions;
use control_math::catalog::integrator_lag;
use control_math::metrics::step_info;
use control_math::response::{Response, Signals, Structure, simulate};

use super::run::{Trace, run_scenario, set};
use super::{Check, Claim, ReproduceError, Verdict, agreement};
use cosim_outputs::plot::{Curve, plot_panels};

const SCENARIO: &str = "neuroarm_folag.toml";
/// Eq. 13: K [rad/(V·s)] and T [s] of the RE 36 motor alone.
const K: f64 = 22.515;
const T: f64 = 0.0056409;
/// The gear and the rotor inertia of paper 000 (section 4 and the RE 36 data sheet): the
/// reflected rotor inertia N² jm the motor's T belongs to.
const GEAR: f64 = 230.0;
const ROTOR: f64 = 6.52e-6;
/// The scenario's motor-shaft step (a 0.25 rad joint step).
const STEP: f64 = 57.5;
/// The iso-damping runs' step (0.125 rad): at gain ×2 the 0.25 rad step would saturate the
/// voltage, and the claim is about the linear loop.
const ISO_STEP: f64 = 28.75;
const STOP: f64 = 3.0;
/// The `fo_lag` FMU's default voltage range (±24 V, an assumption: the paper gives none).
const LIMIT: f64 = 24.0;
const H: f64 = 0.001;
/// The iso-damping experiment's process-gain factors.
const GAINS: [f64; 3] = [0.5, 1.0, 2.0];
/// The overshoot the paper prints for the compensator alone (sec. 4, before Fig. 8: "constant,
/// but large overshoot of 30%") [%].
const PRINTED_OVERSHOOT: f64 = 30.0;
/// The gain crossover the design specifies (sec. 3.1, "gain crossover frequency ω_gc = 10 rad/s") [rad/s].
const PRINTED_WGC: f64 = 10.0;
/// "≈ 30 %" holds within ±5 percentage points; "no overshoot" below 0.5 %; "the same
/// overshoot" when the overshoots over `GAINS` spread by at most 5 percentage points.
const ABOUT: f64 = 5.0;
const NONE: f64 = 0.5;
const SAME: f64 = 5.0;

/// The linear loop's step response (motor-shaft angle, control voltage) on K·gain/(s(T s + 1)).
fn linear(gain: f64, t: f64, prefilter: bool) -> Result<Response, ReproduceError> {
    let err = || ReproduceError::linear("paper 000 linear loop");
    let c = Tf::Zpk(eq16(2.0).map_err(err())?);
    let f = prefilter
        .then(|| Tf::rational(&[1.0], &[0.5, 1.0]))
        .transpose()
        .map_err(err())?;
    simulate(
        &integrator_lag(K * gain, t),
        &Structure::ErrorFeedback { c, prefilter: f },
        Signals {
            reference: STEP,
            disturbance: 0.0,
            disturbance_time: STOP,
        },
        STOP,
        H,
        &ApproxOptions::papers(),
    )
    .map_err(err())
}

fn overshoot(t: &[f64], y: &[f64], step: f64) -> f64 {
    step_info(t, y, step, 0.02).map_or(f64::NAN, |s| s.overshoot)
}

/// What one co-simulation varies.
#[derive(Debug, Clone, Copy)]
struct Setup {
    prefilter: bool,
    /// Factor on every drive's gain.
    gain: f64,
    /// Motor-shaft step [rad].
    step: f64,
    gravity: bool,
}

const NOMINAL: Setup = Setup {
    prefilter: true,
    gain: 1.0,
    step: STEP,
    gravity: true,
};
const FREE: Setup = Setup {
    prefilter: false,
    ..NOMINAL
};
const ISO: Setup = Setup {
    step: ISO_STEP,
    ..FREE
};

/// One co-simulation: all three joints.
fn cosim(repo: &Path, setup: Setup) -> Result<Trace, ReproduceError> {
    let Setup {
        prefilter,
        gain,
        step,
        gravity,
    } = setup;
    let mut o = Vec::new();
    if !gravity {
        o.push(set("plant.gravity", false));
    }
    for j in 1..=3 {
        if step != STEP {
            o.push(set(&format!("reference.qm{j}.signal.final"), step));
        }
        if !prefilter {
            o.push(set(&format!("controller.folag{j}.parameters.tau_f"), 0.0));
        }
        if gain != 1.0 {
            o.push(set(&format!("plant.gain_scale.u{j}"), gain));
        }
    }
    let what = format!("paper 000 {setup:?}");
    run_scenario(
        repo,
        SCENARIO,
        &o,
        &[
            "plant.theta_m1",
            "plant.theta_m2",
            "plant.theta_m3",
            "plant.u1",
            "plant.u2",
            "plant.u3",
        ],
        &what,
    )
}

/// The motor time constant each joint has on the MuJoCo arm at q = 0: T scaled by the load's
/// share of the inertia the motor turns, (N² jm + M_jj)/(N² jm), M from MuJoCo (with armature).
fn loaded_time_constants(repo: &Path) -> Result<[f64; 3], ReproduceError> {
    let path = repo.join("models/neuroarm.xml");
    let plant = mujoco_plant::Plant::builder(&path)
        .build()
        .map_err(|e| ReproduceError::Run {
            what: "paper 000 the arm's inertia".into(),
            message: e.to_string(),
        })?;
    let m = plant.mass_matrix();
    let n = (m.len() as f64).sqrt() as usize;
    let mut out = [T; 3];
    for (j, t) in out.iter_mut().enumerate() {
        // M_jj includes the reflected rotor inertia N² jm (the actuator's armature).
        *t = T * m[j * n + j] / (GEAR * GEAR * ROTOR);
    }
    Ok(out)
}

/// How long column `k` of `tr` sits at the voltage limit [s].
fn saturated_time(tr: &Trace, k: usize) -> f64 {
    let at = tr.columns[k]
        .iter()
        .filter(|u| u.abs() >= LIMIT - 1e-9)
        .count();
    at as f64 * H
}

/// The runs' voltage peak, and a warning when a run saturates (the claims are about the linear
/// loop: a saturated run, whose anti-windup cuts the overshoot, would not test them).
fn saturation(runs: &[&Trace]) -> String {
    let peak = runs
        .iter()
        .flat_map(|tr| tr.columns[3..6].iter().flatten())
        .fold(0.0, |m: f64, u| m.max(u.abs()));
    let longest = runs
        .iter()
        .flat_map(|tr| (3..6).map(|k| saturated_time(tr, k)))
        .fold(0.0, f64::max);
    if longest > 0.0 {
        format!(
            " The voltage saturates at ±{LIMIT} V (for up to {longest:.3} s): the runs are not \
             in the linear regime the claim is about."
        )
    } else {
        format!(" Peak voltage {peak:.1} V, within the drive's ±{LIMIT} V (no saturation).")
    }
}

/// The gains of [`GAINS`] as "×0.5, ×1, ×2", joined by `sep`.
fn gains_text(sep: &str) -> String {
    GAINS
        .iter()
        .map(|g| format!("×{g}"))
        .collect::<Vec<_>>()
        .join(sep)
}

/// Values joined by " / " (one per joint or per gain).
fn slashed(v: impl IntoIterator<Item = String>) -> String {
    v.into_iter().collect::<Vec<_>>().join(" / ")
}

fn percents(v: &[f64]) -> String {
    slashed(v.iter().map(|x| format!("{x:.1} %")))
}

/// Each joint's overshoot in a co-simulation of motor-shaft step `step`.
fn overshoots(tr: &Trace, step: f64) -> Vec<f64> {
    (0..3)
        .map(|j| overshoot(&tr.t, &tr.columns[j], step))
        .collect()
}

/// Joint `j`'s angle q = q_m/N of a co-simulation.
fn joint(tr: &Trace, j: usize) -> Vec<f64> {
    tr.columns[j].iter().map(|v| v / GEAR).collect()
}

/// The largest minus the smallest value.
fn spread(v: &[f64]) -> f64 {
    v.iter().copied().fold(f64::NEG_INFINITY, f64::max)
        - v.iter().copied().fold(f64::INFINITY, f64::min)
}

/// Per joint, the spread of its overshoots over the runs (one vector of joints per run).
fn joint_spreads(os: &[Vec<f64>]) -> Vec<f64> {
    (0..3)
        .map(|j| spread(&os.iter().map(|os| os[j]).collect::<Vec<_>>()))
        .collect()
}

/// Every claim of paper 000, its figures written into `figures`.
pub fn claims(repo: &Path, figures: &Path) -> Result<Vec<Claim>, ReproduceError> {
    let loaded = loaded_time_constants(repo)?;
    let lin_free = linear(1.0, T, false)?;
    let lin_pf = linear(1.0, T, true)?;
    let free = cosim(repo, FREE)?;
    let pf = cosim(repo, NOMINAL)?;
    let os_loaded: Vec<f64> = loaded
        .iter()
        .map(|&t| linear(1.0, t, false).map(|r| overshoot(&r.t, &r.y, STEP)))
        .collect::<Result<_, _>>()?;
    figs_8_9(
        figures,
        [
            ("with F(s)", &pf, &lin_pf),
            ("without F(s)", &free, &lin_free),
        ],
    )?;
    Ok(vec![
        without_prefilter(&free, &lin_free, &loaded, &os_loaded),
        with_prefilter(&pf, &lin_pf),
        iso_damping(repo, figures)?,
    ])
}

/// Figs. 8 and 9: per joint, the joint angle (q = q_m/N) and the voltage of both set-ups
/// (labelled), co-simulation and linear model.
fn figs_8_9(figures: &Path, setups: [(&str, &Trace, &Response); 2]) -> Result<(), ReproduceError> {
    let mut fig8 = Vec::new();
    let mut fig9 = Vec::new();
    for j in 0..3 {
        let mut q = Vec::new();
        let mut u = Vec::new();
        for (label, tr, lin) in setups {
            q.push(Curve {
                label: format!("{label}, MuJoCo"),
                t: tr.t.clone(),
                y: joint(tr, j),
            });
            q.push(Curve {
                label: format!("{label}, linear model"),
                t: lin.t.clone(),
                y: lin.y.iter().map(|v| v / GEAR).collect(),
            });
            u.push(Curve {
                label: format!("{label}, MuJoCo"),
                t: tr.t.clone(),
                y: tr.columns[3 + j].clone(),
            });
            u.push(Curve {
                label: format!("{label}, linear model"),
                t: lin.t.clone(),
                y: lin.u.clone(),
            });
        }
        fig8.push((
            format!(
                "Paper 000 Fig. 8, joint {}: q{} [rad] against time [s] ({} rad step)",
                j + 1,
                j + 1,
                STEP / GEAR
            ),
            q,
        ));
        fig9.push((
            format!(
                "Paper 000 Fig. 9, joint {}: u{} [V] against time [s]",
                j + 1,
                j + 1
            ),
            u,
        ));
    }
    plot_panels(&fig8, &figures.join("000_fig8.svg"))?;
    plot_panels(&fig9, &figures.join("000_fig9.svg"))?;
    Ok(())
}

/// Figs. 8–9 without the prefilter: the compensator alone overshoots by about 30 % (within
/// [`ABOUT`]). The difference to the linear model is the link inertia the motors also turn: the
/// cause quotes the loaded time constants and the linear model's overshoot on them.
fn without_prefilter(
    free: &Trace,
    lin_free: &Response,
    loaded: &[f64; 3],
    os_loaded: &[f64],
) -> Claim {
    let os_free = overshoots(free, STEP);
    let os_lin_free = overshoot(&lin_free.t, &lin_free.y, STEP);
    let about = |v: f64| Check::within(v, PRINTED_OVERSHOOT, ABOUT);
    let co = Check::all(os_free.iter().map(|&v| about(v)));
    let mut cause = agreement(
        Some(about(os_lin_free)),
        Some(co),
        &format!("every joint's overshoot within {PRINTED_OVERSHOOT} ± {ABOUT} %"),
    );
    cause += &saturation(&[free]);
    cause += &link_inertia(&os_free, os_lin_free, loaded, os_loaded);
    Claim {
        paper: "000",
        figure: "Figs. 8–9, without prefilter".into(),
        statement:
            "The compensator (eq. 16) alone gives a constant but large overshoot of about 30 %"
                .into(),
        linear: format!("{os_lin_free:.1} % (every joint: the paper's one motor model)"),
        cosim: format!("joints 1 / 2 / 3: {}", percents(&os_free)),
        verdict: Verdict::judge(Some(co)),
        cause,
    }
}

/// The link inertia's share of the difference to the linear model: each motor also turns its
/// link, which lengthens its time constant; the joints on which the linear model on the loaded
/// time constant comes closer to the co-simulation than the motor-only model are the ones the
/// inertia explains.
fn link_inertia(os_free: &[f64], os_lin_free: f64, loaded: &[f64; 3], os_loaded: &[f64]) -> String {
    let closer: Vec<usize> = (0..3)
        .filter(|&j| {
            Check::below(
                (os_loaded[j] - os_free[j]).abs(),
                (os_lin_free - os_free[j]).abs(),
            )
            .holds()
        })
        .collect();
    let joints = |v: &[usize]| slashed(v.iter().map(|j| (j + 1).to_string()));
    let rest: Vec<usize> = (0..3).filter(|j| !closer.contains(j)).collect();
    let verdict = match (closer.is_empty(), rest.is_empty()) {
        (true, _) => "on no joint is it closer to the co-simulation than the motor-only model: \
                      the link inertia does not explain the difference"
            .to_owned(),
        (false, true) => "closer to the co-simulation than the motor-only model on every joint: \
                          the difference is the link inertia"
            .to_owned(),
        (false, false) => format!(
            "closer to the co-simulation than the motor-only model on joint(s) {} (the link \
             inertia explains them), not on joint(s) {}",
            joints(&closer),
            joints(&rest)
        ),
    };
    format!(
        " Each motor also turns its link, which (at q = 0, MuJoCo's mass matrix) lengthens its \
         time constant from {:.2} ms to {} ms (joints 1 / 2 / 3); the linear model on those time \
         constants gives {}, {verdict}. The paper neglects the links for its high gear ratio \
         (sec. 2: \"This assumption is justified if actuators with high gear ratios are \
         used\"); the gear scales the links' inertia by 1/N², not away.",
        1e3 * T,
        slashed(loaded.iter().map(|t| format!("{:.2}", 1e3 * t))),
        percents(os_loaded)
    )
}

/// Figs. 8–9 with the prefilter F(s): no overshoot on any joint (below [`NONE`]).
fn with_prefilter(pf: &Trace, lin_pf: &Response) -> Claim {
    let os_pf = overshoots(pf, STEP);
    let os_lin_pf = overshoot(&lin_pf.t, &lin_pf.y, STEP);
    let co = Check::all(os_pf.iter().map(|&v| Check::below(v, NONE)));
    Claim {
        paper: "000",
        figure: "Figs. 8–9, with prefilter F(s) = 1/(0.5 s + 1)".into(),
        statement:
            "With the prefilter the reference step responses of the three joints show no overshoot"
                .into(),
        linear: format!("{os_lin_pf:.2} %"),
        cosim: format!("joints 1 / 2 / 3: {}", percents(&os_pf)),
        verdict: Verdict::judge(Some(co)),
        cause: agreement(
            Some(Check::below(os_lin_pf, NONE)),
            Some(co),
            &format!("every joint's overshoot below {NONE} %"),
        ),
    }
}

/// The iso-damping runs without prefilter at every gain of [`GAINS`]: the linear model's
/// overshoot, each joint's in the co-simulation, and the co-simulations; drawn as
/// `000_isodamping.svg`.
type IsoRuns = (Vec<f64>, Vec<Vec<f64>>, Vec<Trace>);

fn iso_damping_runs(repo: &Path, figures: &Path) -> Result<IsoRuns, ReproduceError> {
    let mut lin_os = Vec::new();
    let mut co_os: Vec<Vec<f64>> = Vec::new();
    let mut runs = Vec::new();
    let mut panels: Vec<(String, Vec<Curve>)> = (1..=3)
        .map(|j| {
            (
                format!(
                    "Paper 000, iso-damping: joint {j} without prefilter, process gain {}, \
                     {} rad step: q{j} [rad] against time [s]",
                    gains_text(", "),
                    ISO_STEP / GEAR
                ),
                Vec::new(),
            )
        })
        .collect();
    for &g in &GAINS {
        let Response { t, y, .. } = linear(g, T, false)?;
        lin_os.push(overshoot(&t, &y, STEP));
        let tr = cosim(repo, Setup { gain: g, ..ISO })?;
        co_os.push(overshoots(&tr, ISO_STEP));
        for (j, (_, curves)) in panels.iter_mut().enumerate() {
            curves.push(Curve {
                label: format!("K×{g}, MuJoCo"),
                t: tr.t.clone(),
                y: joint(&tr, j),
            });
            curves.push(Curve {
                label: format!("K×{g}, linear model"),
                t: t.clone(),
                y: y.iter().map(|v| v * (ISO_STEP / STEP) / GEAR).collect(),
            });
        }
        runs.push(tr);
    }
    plot_panels(&panels, &figures.join("000_isodamping.svg"))?;
    Ok((lin_os, co_os, runs))
}

/// Iso-damping (sec. 4): the flat phase around ωgc keeps the overshoot without prefilter the same
/// under process-gain changes (spread at most [`SAME`] points per joint); the cause explains the
/// linear model's spread and, where the arm's is larger, reruns without gravity.
fn iso_damping(repo: &Path, figures: &Path) -> Result<Claim, ReproduceError> {
    let (lin_os, co_os, runs) = iso_damping_runs(repo, figures)?;
    let co_spread = joint_spreads(&co_os);
    let co = Check::all(co_spread.iter().map(|&s| Check::at_most(s, SAME)));
    let lin_ok = Check::at_most(spread(&lin_os), SAME);
    let mut cause = agreement(
        Some(lin_ok),
        Some(co),
        &format!(
            "the overshoots at gain {} spread by at most {SAME} percentage points on every joint",
            gains_text(", ")
        ),
    );
    if !lin_ok.holds() {
        cause += &iso_damping_margins()?;
    }
    cause += &saturation(&runs.iter().collect::<Vec<_>>());
    if !co.holds() {
        cause += &iso_damping_gravity(repo, &co_spread)?;
    }
    Ok(Claim {
        paper: "000",
        figure: "Iso-damping (sec. 4), without prefilter".into(),
        statement: "The flat phase around ωgc keeps the overshoot the same for wide variations of the process gain".into(),
        linear: format!("gain {}: {}", gains_text(" / "), percents(&lin_os)),
        cosim: format!(
            "joint 1, gain {}: {} (spread per joint {})",
            gains_text(" / "),
            percents(&co_os.iter().map(|os| os[0]).collect::<Vec<_>>()),
            slashed(co_spread.iter().map(|s| format!("{s:.1}")))
        ),
        verdict: Verdict::judge(Some(co)),
        cause,
    })
}

/// Why the linear model's overshoot spreads: the loop's gain crossover and phase margin at each
/// gain of [`GAINS`] (the phase of eq. 16 is flat around the designed crossover only).
fn iso_damping_margins() -> Result<String, ReproduceError> {
    let err = || ReproduceError::linear("paper 000 iso-damping margins");
    let c = Tf::Zpk(eq16(2.0).map_err(err())?);
    let each = GAINS
        .iter()
        .map(|&g| {
            let l = c.clone().series(integrator_lag(K * g, T));
            let m = control_math::margins::margins(&l, control_math::margins::Band::default())
                .map_err(err())?;
            Ok(format!(
                "×{g}: crossover {}, phase margin {:.1}°",
                m.gain_crossover
                    .map_or_else(|| "none".into(), |w| format!("{w:.2} rad/s")),
                m.phase_margin_deg
            ))
        })
        .collect::<Result<Vec<_>, ReproduceError>>()?;
    Ok(format!(
        " The linear loop's margins (the design's crossover is ω_gc = {PRINTED_WGC} rad/s): {}; \
         the phase of eq. 16 is flat around ω_gc only, so where the gain moves the crossover the \
         phase margin, and the overshoot with it, changes.",
        slashed(each)
    ))
}

/// Why the arm's overshoot spreads more than the threshold, found by rerunning the iso-damping
/// runs without gravity (the paper's decoupled linear motors have none): the joints beyond the
/// threshold with gravity that come within it without are the ones gravity explains.
fn iso_damping_gravity(repo: &Path, with_gravity: &[f64]) -> Result<String, ReproduceError> {
    let flat: Vec<Vec<f64>> = GAINS
        .iter()
        .map(|&g| {
            cosim(
                repo,
                Setup {
                    gain: g,
                    gravity: false,
                    ..ISO
                },
            )
            .map(|tr| overshoots(&tr, ISO_STEP))
        })
        .collect::<Result<_, _>>()?;
    let spreads = joint_spreads(&flat);
    let beyond = |v: &[f64], j: usize| !Check::at_most(v[j], SAME).holds();
    let failing: Vec<usize> = (0..3).filter(|&j| beyond(with_gravity, j)).collect();
    let (explained, left): (Vec<usize>, Vec<usize>) =
        failing.iter().partition(|&&j| !beyond(&spreads, j));
    let joints = |v: &[usize]| slashed(v.iter().map(|j| (j + 1).to_string()));
    let mut out = format!(
        " Rerun without gravity (the paper's decoupled linear motors have none), the spreads \
         are {} points (joints 1 / 2 / 3).",
        slashed(spreads.iter().map(|s| format!("{s:.1}")))
    );
    if !explained.is_empty() {
        out += &format!(
            " Gravity is the cause on joint(s) {}: they come within the threshold without it. \
             The compensator has no integrator (its DC gain is finite), so a gravity load \
             leaves an offset that grows as the process gain falls, which moves the overshoot.",
            joints(&explained)
        );
    }
    if !left.is_empty() {
        out += &format!(
            " Joint(s) {} stay beyond the threshold without gravity: gravity does not explain \
             them, and the cause is not found.",
            joints(&left)
        );
    }
    if explained.is_empty() && left.is_empty() {
        out += " No joint is beyond the threshold.";
    }
    if Check::all(spreads.iter().map(|&s| Check::at_most(s, SAME))).holds() {
        out += " Without gravity the flat-phase property holds on the arm itself.";
    }
    Ok(out)
}
