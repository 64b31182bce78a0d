//! Paper 001 (computed torque with a λ-tuned PID per joint on the NeuroArm): Figs. 5 and 6
//! (reference steps q0 = (0, 0, π/4) → qd = (1, 1, 1) rad for λ = 0.5 and λ = 0.1 with the link
//! masses +10, +20, +30 %, and the unit load on joint 1 from 10 s and 2 s), on the paper's
//! linear model (the double integrator q̈ = u + d the computed torque leaves, its gain 1/m when
//! every link is m times heavier than the controller's model) and on the torque-driven MuJoCo arm
//! (`scenarios/neuroarm_pid.toml`, `scenarios/neuroarm_pid_fast.toml`).

use std::path::Path;

use control_math::Tf;
use control_math::approx::ApproxOptions;
use control_math::design::lambda::lambda_tuning;
use control_math::metrics::step_info;
use control_math::response::{Response, Signals, Structure, simulate};
use nalgebra::{DMatrix, DVector};

use super::metrics::{BAND_SHARE, DisturbanceMetrics, Settle, disturbance_metrics_with};
use super::run::{Trace, run_scenario, set};
use super::{Check, Claim, ReproduceError, Verdict, agreement};
use cosim_outputs::plot::{Curve, plot_panels};

/// The link bodies paper 001 makes heavier (the wrist is welded to link 3: part of it).
const LINKS: [&str; 4] = ["link1", "link2", "link3", "wrist"];
const MASSES: [f64; 4] = [1.0, 1.1, 1.2, 1.3];
const Q0: [f64; 3] = [0.0, 0.0, std::f64::consts::FRAC_PI_4];
const QD: [f64; 3] = [1.0; 3];
const H: f64 = 0.001;
/// "Without overshoot": below 0.5 % of the step; "negligible overshoot": at most 2 %;
/// "practically the same": joint 1 within 2 % of its step of the nominal run at every instant;
/// "barely seen": the load's peak deviation at most 1 % of the 1 rad step (a few pixels of the
/// figure's 1 rad axis); settled: within 2 % of the step before the load and over the run's last second.
const NONE: f64 = 0.5;
const NEGLIGIBLE: f64 = 2.0;
const SAME: f64 = 0.02;
const BARELY: f64 = 0.01;
const BAND: f64 = 0.02;
/// The load's recovery: 2 % of its peak deviation, held over the run's last second.
const LOAD_RULE: Settle = Settle {
    floor: 0.0,
    hold: 1.0,
};

/// One of the two designs.
struct Design {
    lambda: f64,
    scenario: &'static str,
    /// The load step on joint 1 (the reference-step window ends there).
    load_time: f64,
    stop: f64,
    figure: &'static str,
}

const DESIGNS: [Design; 2] = [
    Design {
        lambda: 0.5,
        scenario: "neuroarm_pid.toml",
        load_time: 10.0,
        stop: 20.0,
        figure: "5",
    },
    Design {
        lambda: 0.1,
        scenario: "neuroarm_pid_fast.toml",
        load_time: 2.0,
        stop: 5.0,
        figure: "6",
    },
];

/// The linear loop on (1/m)/s²: the unit reference step and, with `load`, the unit load from
/// `load_time` (it acts on joint 1 only).
fn linear(d: &Design, m: f64, load: bool) -> Result<Response, ReproduceError> {
    let err = || ReproduceError::linear(format!("paper 001 λ = {} mass ×{m}", d.lambda));
    let p = lambda_tuning(d.lambda).map_err(err())?;
    let g = Tf::rational(&[1.0 / m], &[1.0, 0.0, 0.0]).map_err(err())?;
    simulate(
        &g,
        &Structure::FilteredPid {
            kp: p.kp,
            ki: p.ki,
            kd: p.kd,
            tf: p.tf,
        },
        Signals {
            reference: 1.0,
            // The scenario's load is 1 rad/s² on the nominal arm: m times less on the heavier.
            disturbance: if load { 1.0 } else { 0.0 },
            disturbance_time: d.load_time,
        },
        d.stop,
        H,
        &ApproxOptions::papers(),
    )
    .map_err(err())
}

/// A co-simulation: every link `m` times heavier; optionally without gravity (in the plant and in
/// the computed torque's model).
fn cosim(repo: &Path, d: &Design, m: f64, gravity: bool) -> Result<Trace, ReproduceError> {
    cosim_with(repo, d, m, gravity, Vec::new())
}

/// [`cosim`] with further overrides.
fn cosim_with(
    repo: &Path,
    d: &Design,
    m: f64,
    gravity: bool,
    mut o: Vec<cosim_scenario::overrides::Override>,
) -> Result<Trace, ReproduceError> {
    if m != 1.0 {
        o.extend(
            LINKS
                .iter()
                .map(|l| set(&format!("plant.mass_scale.{l}"), m)),
        );
    }
    if !gravity {
        o.push(set("plant.gravity", false));
        o.push(set("controller.ct.parameters.g", 0.0));
    }
    run_scenario(
        repo,
        d.scenario,
        &o,
        &["plant.q1", "plant.q2", "plant.q3"],
        &format!("paper 001 λ = {}, links ×{m}, gravity {gravity}", d.lambda),
    )
}

/// The reference step's metrics of joint `j` (window up to the load).
#[derive(Debug, Clone, Copy)]
struct StepMetrics {
    overshoot: f64,
    settling: f64,
    /// Within 2 % of the step before the load (the settling time precedes it) and over the run's
    /// last second.
    settled: Check,
}

fn step_metrics(t: &[f64], y: &[f64], j: usize, d: &Design) -> StepMetrics {
    let n = t
        .iter()
        .position(|&ti| ti >= d.load_time)
        .unwrap_or(t.len());
    let step = QD[j] - Q0[j];
    let rel: Vec<f64> = y[..n].iter().map(|v| v - Q0[j]).collect();
    let info = step_info(&t[..n], &rel, step, BAND).ok();
    let end = t.last().copied().unwrap_or(0.0);
    let settling = info.map_or(f64::NAN, |i| i.settling_time);
    StepMetrics {
        overshoot: info.map_or(f64::NAN, |i| i.overshoot),
        settling,
        settled: Check::below(settling, d.load_time).and(Check::all(
            t.iter()
                .zip(y)
                .filter(|(ti, _)| **ti >= end - 1.0)
                .map(|(_, v)| Check::within(*v, QD[j], BAND * step.abs())),
        )),
    }
}

/// Every run of one design: per mass, the co-simulation's and the linear model's metrics.
struct Runs {
    cosim: Vec<(f64, Trace, [StepMetrics; 3])>,
    linear: Vec<(f64, Response, StepMetrics)>,
    /// The linear loop without the load: joints 2 and 3.
    unloaded: Vec<Response>,
}

fn runs(repo: &Path, d: &Design) -> Result<Runs, ReproduceError> {
    let mut cosim_runs = Vec::new();
    let mut linear_runs = Vec::new();
    let mut unloaded = Vec::new();
    for &m in &MASSES {
        cosim_runs.push(cosim_run(repo, d, m, true)?);
        unloaded.push(linear(d, m, false)?);
        let r = linear(d, m, true)?;
        // The linear loop is the same for every joint; joint 1's step (0 → 1 rad) is its own.
        let metrics = step_metrics(&r.t, &r.y, 0, d);
        linear_runs.push((m, r, metrics));
    }
    Ok(Runs {
        cosim: cosim_runs,
        linear: linear_runs,
        unloaded,
    })
}

fn figure(
    figures: &Path,
    d: &Design,
    runs: &Runs,
    file: &str,
    title: &str,
) -> Result<(), ReproduceError> {
    let panels: Vec<(String, Vec<Curve>)> = (0..3)
        .map(|j| {
            let mut curves = Vec::new();
            for (m, tr, _) in &runs.cosim {
                curves.push(Curve {
                    label: format!("links ×{m}, MuJoCo"),
                    t: tr.t.clone(),
                    y: tr.columns[j].clone(),
                });
            }
            for ((m, loaded, _), unloaded) in runs.linear.iter().zip(&runs.unloaded) {
                let r = if j == 0 { loaded } else { unloaded };
                // The linear loop's unit step, mapped onto joint j's step.
                curves.push(Curve {
                    label: format!("links ×{m}, linear model"),
                    t: r.t.clone(),
                    y: r.y.iter().map(|v| Q0[j] + v * (QD[j] - Q0[j])).collect(),
                });
            }
            (
                format!(
                    "Paper 001 {title}, λ = {}: q{} [rad] against time [s]",
                    d.lambda,
                    j + 1
                ),
                curves,
            )
        })
        .collect();
    plot_panels(&panels, &figures.join(file))?;
    Ok(())
}

fn list(v: impl IntoIterator<Item = String>) -> String {
    v.into_iter().collect::<Vec<_>>().join(" / ")
}

fn per_mass(runs: &Runs, f: impl Fn(&[StepMetrics; 3]) -> String) -> String {
    list(runs.cosim.iter().map(|(m, _, s)| format!("×{m}: {}", f(s))))
}

fn overshoots(s: &[StepMetrics; 3]) -> String {
    list(s.iter().map(|m| {
        if m.settled.holds() {
            format!("{:.1} %", m.overshoot)
        } else {
            "does not settle".into()
        }
    }))
}

/// The uncompensated gravity of links `m` times heavier than the computed torque's model, at
/// qd, as the joint accelerations it causes: (m − 1)/m · M̂⁻¹ ĝ(qd) [rad/s²].
fn gravity_mismatch(repo: &Path, m: f64) -> Result<[f64; 3], ReproduceError> {
    let fail = |message: String| ReproduceError::Run {
        what: "paper 001 the arm's gravity at qd".into(),
        message,
    };
    let mut plant = mujoco_plant::Plant::builder(repo.join("models/neuroarm_torque.xml"))
        .build()
        .map_err(|e| fail(e.to_string()))?;
    for (j, q) in QD.iter().enumerate() {
        plant
            .set_joint_position(&format!("q{}", j + 1), *q)
            .map_err(|e| fail(e.to_string()))?;
    }
    let n = 3;
    let mass = DMatrix::from_row_slice(n, n, &plant.mass_matrix()[..n * n]);
    let g = DVector::from_column_slice(&plant.bias_forces()[..n]);
    let a = mass
        .lu()
        .solve(&g)
        .ok_or_else(|| fail("singular mass matrix".into()))?;
    Ok([0, 1, 2].map(|j| (m - 1.0) / m * a[j].abs()))
}

/// Every claim of paper 001, its figures written into `figures`.
pub fn claims(repo: &Path, figures: &Path) -> Result<Vec<Claim>, ReproduceError> {
    let slow = runs(repo, &DESIGNS[0])?;
    let fast = runs(repo, &DESIGNS[1])?;
    for (d, r) in DESIGNS.iter().zip([&slow, &fast]) {
        figure(
            figures,
            d,
            r,
            &format!("001_fig{}.svg", d.figure),
            &format!(
                "Fig. {} (links {}, unit load on joint 1 from {} s)",
                d.figure,
                mass_percent(&MASSES),
                d.load_time
            ),
        )?;
    }
    let flat = without_gravity(repo, figures, &slow)?;
    let gravity = GravityCause::new(&flat, &slow, gravity_mismatch(repo, GRAVITY_CASE)?)?;
    let mut out = vec![
        fig5_nominal(&slow),
        fig5_masses(&slow, &gravity),
        fig5_joint1(repo, &slow, &flat)?,
    ];
    for (d, r) in DESIGNS.iter().zip([&slow, &fast]) {
        out.push(unit_load(d, r, &gravity));
    }
    out.push(fig6_settling(&slow, &fast));
    out.push(fig6_masses(repo, &fast)?);
    Ok(out)
}

/// One co-simulation of design `d` with links `m` times heavier, with its step metrics per joint.
fn cosim_run(
    repo: &Path,
    d: &Design,
    m: f64,
    gravity: bool,
) -> Result<(f64, Trace, [StepMetrics; 3]), ReproduceError> {
    let tr = cosim(repo, d, m, gravity)?;
    let s = [0, 1, 2].map(|j| step_metrics(&tr.t, &tr.columns[j], j, d));
    Ok((m, tr, s))
}

/// The investigation of Fig. 5: its co-simulations rerun without gravity (plant and computed
/// torque's model), beside the same linear runs, and drawn as `001_fig5_without_gravity.svg`;
/// what the causes of the λ = 0.5 claims quote.
fn without_gravity(repo: &Path, figures: &Path, slow: &Runs) -> Result<Runs, ReproduceError> {
    let flat = Runs {
        cosim: MASSES
            .iter()
            .map(|&m| cosim_run(repo, &DESIGNS[0], m, false))
            .collect::<Result<_, ReproduceError>>()?,
        linear: slow
            .linear
            .iter()
            .map(|(m, r, s)| (*m, r.clone(), *s))
            .collect(),
        unloaded: slow.unloaded.clone(),
    };
    figure(
        figures,
        &DESIGNS[0],
        &flat,
        "001_fig5_without_gravity.svg",
        &format!(
            "Fig. {} without gravity (plant and computed torque)",
            DESIGNS[0].figure
        ),
    )?;
    Ok(flat)
}

/// What the λ = 0.5 claims that fail on our arm name as their cause: the runs without gravity and
/// the gravity the computed torque leaves uncompensated with links [`GRAVITY_CASE`] times
/// heavier, against the linear loop's response to the unit load.
struct GravityCause<'a> {
    flat: &'a Runs,
    /// |joint acceleration| the uncompensated gravity causes at qd, links ×[`GRAVITY_CASE`].
    mismatch: [f64; 3],
    /// The λ = 0.5 design's integral gain.
    ki: f64,
    /// The linear loop's peak deviation after the unit load, nominal links [rad].
    unit_peak: f64,
}

/// The heavier links whose uncompensated gravity the λ = 0.5 cause quotes (the smallest
/// variation of the figure).
const GRAVITY_CASE: f64 = MASSES[1];

/// The load the scenarios put on joint 1 [rad/s² on the nominal arm], the linear model's
/// `disturbance`.
const UNIT_LOAD: f64 = 1.0;

impl GravityCause<'_> {
    fn new<'a>(
        flat: &'a Runs,
        slow: &Runs,
        mismatch: [f64; 3],
    ) -> Result<GravityCause<'a>, ReproduceError> {
        let d = &DESIGNS[0];
        let p = lambda_tuning(d.lambda).map_err(ReproduceError::linear("paper 001 λ-tuning"))?;
        let (_, r, _) = &slow.linear[0];
        let unit_peak = disturbance_metrics_with(&r.t, &r.y, 1.0, d.load_time, LOAD_RULE).peak;
        Ok(GravityCause {
            flat,
            mismatch,
            ki: p.ki,
            unit_peak,
        })
    }

    /// The cause's text, `what` naming what the runs without gravity show.
    fn text(&self, what: &str) -> String {
        let lambda = DESIGNS[0].lambda;
        let settle = all_joints(self.flat, &|s| s.settled);
        let ratio = self.mismatch.iter().copied().fold(0.0, f64::max) / UNIT_LOAD;
        let finding = if settle.holds() {
            "every run settles without gravity: gravity is the cause"
        } else {
            "runs still fail to settle without gravity: gravity is not the only cause"
        };
        format!(
            " Rerun without gravity (plant and computed torque's model), {what}: {}; {finding}. \
             The arm's link data are our assumption (no public NeuroArm data, models/README.md): \
             with links {:.0} % heavier than the computed torque believes, the gravity it leaves \
             uncompensated accelerates the joints at qd by {} rad/s² (joints 1 / 2 / 3), {ratio:.0} \
             times the unit load, and the λ = {lambda} PID (k_i = {:.3}) answers the unit load \
             with a peak of {:.2} rad on the linear model, so a load {ratio:.0} times larger \
             moves it by about {:.2} rad. The paper's arm, with its own links, is not ours; the \
             figure cannot be checked on the real data.",
            per_mass(self.flat, overshoots),
            100.0 * (GRAVITY_CASE - 1.0),
            list(self.mismatch.iter().map(|a| format!("{a:.1}"))),
            self.ki,
            self.unit_peak,
            ratio * self.unit_peak
        )
    }
}

/// Whether `f` holds for every joint of every co-simulation of `r`.
fn all_joints(r: &Runs, f: &dyn Fn(&StepMetrics) -> Check) -> Check {
    Check::all(r.cosim.iter().flat_map(|(_, _, s)| s.iter().map(f)))
}

/// Fig. 5, nominal links: the reference step without overshoot on every joint (below [`NONE`]).
fn fig5_nominal(slow: &Runs) -> Claim {
    let nominal = &slow.cosim[0].2;
    let co = Check::all(
        nominal
            .iter()
            .map(|s| s.settled.and(Check::below(s.overshoot, NONE))),
    );
    let lin = Check::below(slow.linear[0].2.overshoot, NONE);
    Claim {
        paper: "001",
        figure: format!(
            "Fig. {} (λ = {}), nominal",
            DESIGNS[0].figure, DESIGNS[0].lambda
        ),
        statement: "Step responses are without overshoot for the nominal case".into(),
        linear: format!("{:.2} %", slow.linear[0].2.overshoot),
        cosim: format!("joints 1 / 2 / 3: {}", overshoots(nominal)),
        verdict: Verdict::judge(Some(co)),
        cause: agreement(
            Some(lin),
            Some(co),
            &format!("every joint's overshoot below {NONE} %"),
        ),
    }
}

/// Fig. 5, links +10/20/30 %: stability preserved under the mass variations (every run settles);
/// where it does not on our arm, the runs without gravity say why.
fn fig5_masses(slow: &Runs, gravity: &GravityCause) -> Claim {
    let co = all_joints(slow, &|s| s.settled);
    let lin = Check::all(slow.linear.iter().map(|(_, _, s)| s.settled));
    let mut cause = agreement(
        Some(lin),
        Some(co),
        &format!(
            "every run (links {}) settles within {} % of its step before the load and over the last second",
            heavier(", "),
            100.0 * BAND
        ),
    );
    if !co.holds() {
        cause += &gravity.text("joints 1 / 2 / 3 overshoot");
    }
    Claim {
        paper: "001",
        figure: format!(
            "Fig. {} (λ = {}), links {}",
            DESIGNS[0].figure,
            DESIGNS[0].lambda,
            mass_percent(&MASSES[1..])
        ),
        statement: "Joints 2 and 3 deteriorate as the masses deviate (overshoot grows, settling slightly longer), but stability is preserved".into(),
        linear: per_mass_linear(slow),
        cosim: per_mass(slow, overshoots),
        verdict: Verdict::judge(Some(co)),
        cause,
    }
}

/// The largest deviation of `a` from `b` (sampled at `t`) before `until`.
fn max_deviation(t: &[f64], a: &[f64], b: &[f64], until: f64) -> f64 {
    t.iter()
        .zip(a)
        .zip(b)
        .filter(|((t, _), _)| **t < until)
        .map(|((_, a), b)| (a - b).abs())
        .fold(0.0, f64::max)
}

/// Per heavier mass, q1's largest deviation from the nominal co-simulation before the load.
fn q1_deviation(r: &Runs, d: &Design) -> Vec<f64> {
    let (_, nominal, _) = &r.cosim[0];
    r.cosim[1..]
        .iter()
        .map(|(_, tr, _)| max_deviation(&tr.t, &tr.columns[0], &nominal.columns[0], d.load_time))
        .collect()
}

/// Fig. 5, joint 1: its step response practically unchanged by the mass variations (within
/// [`SAME`] of the nominal run before the load); where the linear model already moves it, the
/// cause says why (the loop gain 1/m) and quotes the runs without gravity.
fn fig5_joint1(repo: &Path, slow: &Runs, flat: &Runs) -> Result<Claim, ReproduceError> {
    let d = &DESIGNS[0];
    let dev = q1_deviation(slow, d);
    let lin_dev: Vec<f64> = slow.linear[1..]
        .iter()
        .map(|(_, r, _)| max_deviation(&r.t, &r.y, &slow.linear[0].1.y, d.load_time))
        .collect();
    let co = Check::all(dev.iter().map(|&x| Check::at_most(x, SAME)));
    let lin = Check::all(lin_dev.iter().map(|&x| Check::at_most(x, SAME)));
    let step = QD[0] - Q0[0];
    let basis = format!(
        "q1 within {SAME} rad ({:.0} % of its step) of the nominal run before the load",
        100.0 * SAME / step
    );
    let mut cause = agreement(Some(lin), Some(co), &basis);
    if !lin.holds() {
        let inertia = MASSES[1..]
            .iter()
            .map(|&m| joint1_inertia_ratio(repo, m).map(|r| format!("×{r:.2}")))
            .collect::<Result<Vec<_>, _>>()?;
        cause += &format!(
            " Heavier links lower every joint's loop gain to 1/m (the computed torque scales v \
             by the nominal inertia): the λ = {} loop on (1/m)/s² alone moves joint 1 by the \
             amounts in the linear column, so the statement needs joint 1's inertia to change \
             much less than the links' masses. On our arm joint 1's inertia at qd (MuJoCo's \
             M₁₁) changes by {} with the links {}; without gravity q1 deviates by {} rad. The \
             paper does not say which inertias its variations change; a base inertia dominated \
             by parts it did not scale (turntable, motors) would keep joint 1 unchanged. Not \
             settled further.",
            d.lambda,
            list(inertia),
            heavier(" / "),
            list(q1_deviation(flat, d).iter().map(|x| format!("{x:.3}")))
        );
    }
    Ok(Claim {
        paper: "001",
        figure: format!("Fig. {} (λ = {}), joint 1", d.figure, d.lambda),
        statement:
            "The step response of the first joint remains practically the same with mass variations"
                .into(),
        linear: format!(
            "largest deviation from nominal (links {}): {} rad",
            heavier(" / "),
            list(lin_dev.iter().map(|x| format!("{x:.3}")))
        ),
        cosim: format!(
            "largest deviation of q1 from nominal: {} rad",
            list(dev.iter().map(|x| format!("{x:.3}")))
        ),
        verdict: Verdict::judge(Some(co)),
        cause,
    })
}

/// The heavier link masses of the figures, as "×1.1, ×1.2, ×1.3" joined by `sep`.
fn heavier(sep: &str) -> String {
    MASSES[1..]
        .iter()
        .map(|m| format!("×{m}"))
        .collect::<Vec<_>>()
        .join(sep)
}

/// Joint 1's inertia (M₁₁ of MuJoCo's mass matrix) at qd with every link `m` times heavier,
/// relative to the nominal arm's.
fn joint1_inertia_ratio(repo: &Path, m: f64) -> Result<f64, ReproduceError> {
    let m11 = |scale: f64| -> Result<f64, ReproduceError> {
        let fail = |message: String| ReproduceError::Run {
            what: "paper 001 joint 1's inertia at qd".into(),
            message,
        };
        let mut b = mujoco_plant::Plant::builder(repo.join("models/neuroarm_torque.xml"));
        for l in LINKS {
            b = b.scale_body_mass(l, scale);
        }
        let mut plant = b.build().map_err(|e| fail(e.to_string()))?;
        for (j, q) in QD.iter().enumerate() {
            plant
                .set_joint_position(&format!("q{}", j + 1), *q)
                .map_err(|e| fail(e.to_string()))?;
        }
        Ok(plant.mass_matrix()[0])
    };
    Ok(m11(m)? / m11(1.0)?)
}

/// A load response in the report: its peak and recovery, or that it does not settle.
fn describe_load(m: &DisturbanceMetrics) -> String {
    if m.settled.holds() {
        format!(
            "peak {:.4} rad, recovery {}",
            m.peak,
            m.recovery.map_or("–".into(), |r| format!("{r:.2} s"))
        )
    } else {
        format!("does not settle (peak {:.3} rad)", m.peak)
    }
}

/// A design's statement about the unit load, the rule that judges a run and the rule's text:
/// for λ = 0.5 compensated (q1 settles again), for λ = 0.1 barely seen (peak at most
/// [`BARELY`]).
type LoadRule = (&'static str, fn(&DisturbanceMetrics) -> Check, String);

fn load_rule(d: &Design) -> LoadRule {
    if d.lambda == 0.5 {
        (
            "A unit load disturbance on joint 1 from t = 10 s is successfully compensated",
            |m| m.settled,
            format!(
                "q1 returns within {:.0} % of the load's peak deviation and stays there over the last second, in every run",
                100.0 * BAND_SHARE
            ),
        )
    } else {
        (
            "The unit load on joint 1 at t = 2 s is compensated so efficiently that it can barely be seen",
            |m| m.settled.and(Check::at_most(m.peak, BARELY)),
            format!(
                "q1 settles after the load and its peak deviation is at most {BARELY} rad ({:.0} % of the step), in every run",
                100.0 * BARELY / (QD[0] - Q0[0])
            ),
        )
    }
}

/// Figs. 5 and 6, the unit load on joint 1: compensated in every run ([`load_rule`]); for
/// λ = 0.5 a failure on our arm quotes the runs without gravity.
fn unit_load(d: &Design, r: &Runs, gravity: &GravityCause) -> Claim {
    let m: Vec<_> = r
        .cosim
        .iter()
        .map(|(_, tr, _)| {
            disturbance_metrics_with(&tr.t, &tr.columns[0], QD[0], d.load_time, LOAD_RULE)
        })
        .collect();
    let lm: Vec<_> = r
        .linear
        .iter()
        .map(|(_, rr, _)| disturbance_metrics_with(&rr.t, &rr.y, QD[0], d.load_time, LOAD_RULE))
        .collect();
    let (statement, judge, basis) = load_rule(d);
    let co = Check::all(m.iter().map(judge));
    let lin = Check::all(lm.iter().map(judge));
    let mut cause = agreement(Some(lin), Some(co), &basis);
    if !co.holds() && d.lambda == DESIGNS[0].lambda {
        cause += &gravity.text("before the load, joints 1 / 2 / 3 overshoot");
    }
    let masses = |ms: &mut dyn Iterator<Item = f64>, x: &[DisturbanceMetrics]| {
        list(
            ms.zip(x)
                .map(|(mm, x)| format!("×{mm}: {}", describe_load(x))),
        )
    };
    Claim {
        paper: "001",
        figure: format!("Fig. {} (λ = {}), unit load on joint 1", d.figure, d.lambda),
        statement: statement.into(),
        linear: masses(&mut r.linear.iter().map(|(mm, _, _)| *mm), &lm),
        cosim: masses(&mut r.cosim.iter().map(|(mm, _, _)| *mm), &m),
        verdict: Verdict::judge(Some(co)),
        cause,
    }
}

/// Fig. 6 against Fig. 5: with λ = 0.1 every joint's 2 % settling time (nominal links) shorter.
fn fig6_settling(slow: &Runs, fast: &Runs) -> Claim {
    let settle = |r: &Runs| r.cosim[0].2.map(|s| s.settling);
    let (s5, s6) = (settle(slow), settle(fast));
    let co = Check::all(s5.iter().zip(&s6).map(|(a, b)| Check::below(*b, *a)));
    let lin = Check::below(fast.linear[0].2.settling, slow.linear[0].2.settling);
    let (d5, d6) = (&DESIGNS[0], &DESIGNS[1]);
    let band = 100.0 * BAND;
    Claim {
        paper: "001",
        figure: format!(
            "Fig. {} (λ = {}) against Fig. {}",
            d6.figure, d6.lambda, d5.figure
        ),
        statement: "For λ = 0.1 the settling time of each joint is shorter".into(),
        linear: format!(
            "settling ({band} %) {:.3} s against {:.3} s",
            fast.linear[0].2.settling, slow.linear[0].2.settling
        ),
        cosim: format!(
            "settling ({band} %) joints 1 / 2 / 3: {} s against {} s",
            list(s6.iter().map(|s| format!("{s:.3}"))),
            list(s5.iter().map(|s| format!("{s:.3}")))
        ),
        verdict: Verdict::judge(Some(co)),
        cause: agreement(
            Some(lin),
            Some(co),
            &format!(
                "every joint's {band} % settling time, nominal links, shorter with λ = {}",
                d6.lambda
            ),
        ),
    }
}

/// Fig. 6, links +10/20/30 %: the overshoot negligible (at most [`NEGLIGIBLE`]) under the mass
/// variations; where it is not on our arm, [`fig6_cause`] reruns to find why.
fn fig6_masses(repo: &Path, fast: &Runs) -> Result<Claim, ReproduceError> {
    let co = all_joints(fast, &|s| {
        s.settled.and(Check::at_most(s.overshoot, NEGLIGIBLE))
    });
    let lin = Check::all(
        fast.linear
            .iter()
            .map(|(_, _, s)| Check::at_most(s.overshoot, NEGLIGIBLE)),
    );
    let mut cause = agreement(
        Some(lin),
        Some(co),
        &format!(
            "every joint's overshoot at most {NEGLIGIBLE} %, links ×{} to ×{}",
            MASSES[0],
            MASSES[MASSES.len() - 1]
        ),
    );
    if !co.holds() {
        cause += &fig6_cause(repo)?;
    }
    let d = &DESIGNS[1];
    Ok(Claim {
        paper: "001",
        figure: format!(
            "Fig. {} (λ = {}), links {}",
            d.figure,
            d.lambda,
            mass_percent(&MASSES[1..])
        ),
        statement:
            "Mass variations do not affect the overshoot, which can practically be neglected".into(),
        linear: per_mass_linear(fast),
        cosim: per_mass(fast, overshoots),
        verdict: Verdict::judge(Some(co)),
        cause,
    })
}

/// Why Fig. 6's overshoot grows on our arm, found by rerunning λ = 0.1: without gravity, the
/// gravity mismatch with the heaviest links, and joint 3 alone (joints 1 and 2 held at 0)
/// without gravity, what the uncompensated Coriolis and centrifugal torques leave.
fn fig6_cause(repo: &Path) -> Result<String, ReproduceError> {
    let d = &DESIGNS[1];
    let heaviest = MASSES[MASSES.len() - 1];
    let flat: Vec<[StepMetrics; 3]> = MASSES
        .iter()
        .map(|&m| cosim_run(repo, d, m, false).map(|(_, _, s)| s))
        .collect::<Result<_, ReproduceError>>()?;
    let mismatch = gravity_mismatch(repo, heaviest)?;
    // Joint 3 alone (joints 1 and 2 held at their start), without gravity, heaviest links.
    let alone = cosim_with(
        repo,
        d,
        heaviest,
        false,
        vec![
            set("reference.q1.signal.final", Q0[0]),
            set("reference.q2.signal.final", Q0[1]),
        ],
    )?;
    let alone = step_metrics(&alone.t, &alone.columns[2], 2, d);
    let negligible = |s: &StepMetrics| s.settled.and(Check::at_most(s.overshoot, NEGLIGIBLE));
    let flat_ok = Check::all(flat.iter().flat_map(|s| s.iter().map(negligible)));
    let joint3_flat = &flat[flat.len() - 1][2];
    let mut out = format!(
        " Rerun without gravity (plant and computed torque's model), the overshoots are {}{}; \
         the gravity the computed torque leaves uncompensated with links {:.0} % heavier \
         accelerates the joints at qd by {} rad/s² (joints 1 / 2 / 3).",
        list(
            MASSES
                .iter()
                .zip(&flat)
                .map(|(m, s)| format!("×{m}: {}", overshoots(s)))
        ),
        if flat_ok.holds() {
            ", all negligible: gravity is the cause"
        } else {
            ", not all negligible: gravity is not the only cause"
        },
        100.0 * (heaviest - 1.0),
        list(mismatch.iter().map(|a| format!("{a:.1}"))),
    );
    let coupling = negligible(&alone).and(!negligible(joint3_flat));
    out += &format!(
        " With joints 1 and 2 held still (links ×{heaviest}, no gravity), joint 3 overshoots \
         by {:.1} % against {:.1} % when all three move{}",
        alone.overshoot,
        joint3_flat.overshoot,
        if coupling.holds() {
            ": what remains without gravity is the coupling, the share (1 − 1/m) of the \
             Coriolis and centrifugal torques the computed torque leaves uncompensated."
        } else {
            ": the coupling of the other joints does not explain what remains."
        }
    );
    out += &format!(
        " Joint 3's step is only {:.3} rad (from {:.3} rad), so a small deviation is a large \
         share of it.",
        QD[2] - Q0[2],
        Q0[2]
    );
    Ok(out)
}

/// Mass factors as "+10/20/30 %".
fn mass_percent(masses: &[f64]) -> String {
    let each: Vec<String> = masses
        .iter()
        .map(|m| format!("{:.0}", 100.0 * (m - 1.0)))
        .collect();
    format!("+{} %", each.join("/"))
}

fn per_mass_linear(r: &Runs) -> String {
    list(r.linear.iter().map(|(m, _, s)| {
        if s.settled.holds() {
            format!(
                "×{m}: overshoot {:.1} %, settling {:.2} s",
                s.overshoot, s.settling
            )
        } else {
            format!("×{m}: does not settle")
        }
    }))
}
