//! The papers' scenarios in co-simulation (FMUs + MuJoCo through the engine): each one runs to
//! its end and shows the behaviour its paper describes, with numbers. These are system checks of
//! the parts together; the parts' own accuracy is tested in their crates.
#![allow(clippy::unwrap_used)]

use cosim_core::engine::{Engine, Recording};
use cosim_run::compute_metrics;
use cosim_scenario::Scenario;
use cosim_scenario::overrides::parse_override;
use integration_tests::{built_fmu, repo_root};

fn run(name: &str, overrides: &[&str]) -> (Scenario, Recording) {
    for id in ["pi", "fopi", "pid", "computed_torque", "pd", "fopd"] {
        built_fmu(id);
    }
    let overrides: Vec<_> = overrides
        .iter()
        .map(|o| parse_override(o).unwrap())
        .collect();
    let mut s = Scenario::load_with(repo_root().join("scenarios").join(name), &overrides).unwrap();
    s.telemetry.enabled = false;
    let mut engine = Engine::from_system(&s.system(), false).unwrap();
    let mut rec = Recording::default();
    engine.run(&mut [&mut rec]).unwrap();
    (s, rec)
}

/// Paper 001, λ = 0.1: every joint reaches qd = 1 rad with at most a few per cent of
/// overshoot, within 2 s, also with every link 30 % heavier than the controller's nominal model.
#[test]
fn neuroarm_computed_torque_pid_tracks_and_is_robust_to_heavier_links() {
    for overrides in [
        &[][..],
        &[
            "plant.mass_scale.link1=1.3",
            "plant.mass_scale.link2=1.3",
            "plant.mass_scale.link3=1.3",
        ][..],
    ] {
        let (s, rec) = run("neuroarm_pid_fast.toml", overrides);
        // The reference steps' windows (until the load step at 10 s).
        for m in compute_metrics(&s, &rec)
            .into_iter()
            .filter(|m| m.event == "reference step")
        {
            assert!(
                (m.final_value - 1.0).abs() < 1e-3,
                "{overrides:?}: {} ends at {}",
                m.signal,
                m.final_value
            );
            assert!(
                m.overshoot_percent < 5.0,
                "{overrides:?}: {} overshoots {} %",
                m.signal,
                m.overshoot_percent
            );
            assert!(
                m.settling_time.unwrap() < 2.0,
                "{overrides:?}: {} settles at {:?}",
                m.signal,
                m.settling_time
            );
        }
    }
}

/// Paper 001 (λ = 0.5, a unit load on joint 1 at 10 s): the reference step's metrics end where
/// the load begins, so its overshoot is the step's (none), and the load gets its own window.
#[test]
fn neuroarm_reference_step_and_load_have_their_own_windows() {
    let (s, rec) = run("neuroarm_pid.toml", &[]);
    let m = compute_metrics(&s, &rec);
    let q1 = |event: &str| {
        m.iter()
            .find(|m| m.signal == "plant.q1" && m.event.starts_with(event))
    };
    let step = q1("reference step").unwrap();
    assert_eq!(step.window_end, Some(10.0));
    assert!(step.overshoot_percent < 0.1, "{step:?}");
    let load = q1("plant.load[0]").unwrap();
    assert_eq!((load.step_time, load.window_end), (10.0, None));
    // The load swings q1 by about 0.23 rad and the PID's integral brings it back.
    assert!((0.1..0.5).contains(&load.peak_deviation), "{load:?}");
    assert!(load.deviation_settling_time.is_some(), "{load:?}");
}

/// Paper 003: the beam's free vibration after a coil-2 hit rings for more than 6 s; the PD and
/// the FO-PD bring it back within a fraction of that.
#[test]
fn beam_vibration_is_suppressed_by_pd_and_fopd() {
    let (s, rec) = run("beam_free.toml", &[]);
    let free = &compute_metrics(&s, &rec)[0];
    assert!(
        free.deviation_settling_time.unwrap() > 6.0,
        "free response settles at {:?}",
        free.deviation_settling_time
    );
    for name in ["beam_pd.toml", "beam_fopd.toml"] {
        let (s, rec) = run(name, &[]);
        let m = &compute_metrics(&s, &rec)[0];
        let settle = m.deviation_settling_time.unwrap();
        assert!(
            settle < 0.1 * free.deviation_settling_time.unwrap(),
            "{name}: settles at {settle} s"
        );
        let u = rec.column(&format!("{}.u", s.controllers[0].name)).unwrap();
        assert!(
            u.iter().all(|&v| (0.0..=10.0).contains(&v)),
            "{name}: the coil command leaves [0, 10] V"
        );
    }
}

/// Paper 002: both controllers bring the crane to the 0.27 m reference despite the input
/// disturbance; a doubled drive gain (Fig. 5a) leaves them stable.
#[test]
fn crane_pi_and_fopi_reach_the_reference_also_with_doubled_gain() {
    for name in ["crane_pi.toml", "crane_fopi.toml"] {
        for overrides in [&[][..], &["plant.gain_scale.ux=2"][..]] {
            let (_, rec) = run(name, overrides);
            let x = rec.column("plant.x").unwrap();
            let tail = &x[x.len() - 201..];
            let mean = tail.iter().sum::<f64>() / tail.len() as f64;
            assert!(
                (mean - 0.27).abs() < 0.03 * 0.27,
                "{name} {overrides:?}: x settles at {mean} m"
            );
        }
    }
}
