//! The Inteco 3D crane model against paper 002 and against pendulum physics.
// Test helpers outside #[test] functions panic on failure by design.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use crate::common;

use common::{fit_integrator_lag, model, paper002_input, rel, zero_crossing_frequency};
use mujoco_plant::Plant;

/// Table 1 of paper 002: (K, T) per axis, identified on the laboratory crane.
const TABLE1_X: (f64, f64) = (0.3075, 0.1906);
const TABLE1_Y: (f64, f64) = (0.3176, 0.1066);

/// Runs the paper's identification experiment on one axis and fits K/(s(Ts+1)).
fn identify(axis: &str, duration: f64) -> (f64, f64) {
    let mut crane = Plant::builder(model("crane3d.xml"))
        .comm_step(0.01)
        .build()
        .expect("crane model loads");
    let u_idx = crane.input_index(&format!("u{axis}")).unwrap();
    let y_idx = crane.output_index(axis).unwrap();
    let h = crane.comm_step();
    let n = (duration / h).round() as usize;
    let u: Vec<f64> = (0..n).map(|k| paper002_input(k as f64 * h)).collect();
    let mut y = vec![crane.output_values()[y_idx]];
    for &uk in &u {
        crane.set_input(u_idx, uk);
        crane.step().unwrap();
        y.push(crane.output_values()[y_idx]);
    }
    fit_integrator_lag(&u, &y, h)
}

/// The paper's experiment on the model returns Table 1 within 2 %.
///
/// Tolerance: the drives were calibrated (models/calibrate_crane.py) on a 20 s record at 10 ms
/// to hit Table 1 to 1e-4; the paper states neither the record length nor the sampling, and the
/// swinging payload makes the fitted (K, T) depend slightly on both. 2 % covers a 30 s record
/// as well (checked below), and is below the paper's own model/plant mismatch (Fig. 8).
#[test]
fn identification_returns_table1() {
    for (axis, (k_ref, t_ref)) in [("x", TABLE1_X), ("y", TABLE1_Y)] {
        for duration in [20.0, 30.0] {
            let (k, t) = identify(axis, duration);
            println!(
                "{axis} axis, {duration} s: K = {k:.5} (paper {k_ref}), T = {t:.5} (paper {t_ref})"
            );
            assert!(rel(k, k_ref) < 0.02, "{axis}: K = {k} vs {k_ref}");
            assert!(rel(t, t_ref) < 0.02, "{axis}: T = {t} vs {t_ref}");
        }
    }
}

/// Parameters of the swing written independently of the MJCF (models/README.md): the moving
/// masses per axis including the calibrated armature, and the pendulum's first moment S = Σ m d
/// and inertia I about the pivot (payload 1 kg cylinder r 26 mm h 60 mm, centre 0.53 m below
/// the pivot; line 10 g, centre at 0.25 m, I_c 2e-4).
const S_PEND: f64 = 1.0 * 0.53 + 0.01 * 0.25;
const I_PEND: f64 = 1.0 * 0.53 * 0.53 + 4.69e-4 + 0.01 * 0.25 * 0.25 + 2e-4;
const PENDULUM_MASS: f64 = 1.01;
const G: f64 = 9.81;

/// Damped frequency (Hz) of the swing coupled to a cart of mass `m_axis` (everything that moves
/// with the axis, pendulum included) and drive friction `b`: the linearized equations
///   M ẍ + S θ̈ + b ẋ = 0,   S ẍ + I θ̈ + S g θ = 0
/// give (M I − S²) s³ + b I s² + M S g s + b S g = 0; its complex pair is the swing.
fn coupled_swing_hz(m_axis: f64, b: f64) -> f64 {
    let c3 = m_axis * I_PEND - S_PEND * S_PEND;
    let (a2, a1, a0) = (
        b * I_PEND / c3,
        m_axis * S_PEND * G / c3,
        b * S_PEND * G / c3,
    );
    // The real root is negative: Newton from 0 (the cubic is increasing there).
    let p = |s: f64| ((s + a2) * s + a1) * s + a0;
    let dp = |s: f64| (3.0 * s + 2.0 * a2) * s + a1;
    let mut r = 0.0;
    for _ in 0..100 {
        r -= p(r) / dp(r);
    }
    // Deflate: s³ + a2 s² + a1 s + a0 = (s − r)(s² + q1 s + q0).
    let q1 = a2 + r;
    let q0 = a1 + r * q1;
    (q0 - q1 * q1 / 4.0).sqrt() / (2.0 * std::f64::consts::PI)
}

/// Free swing at l = 0.5 m: ≈ 0.68 Hz as the Inteco crane, and equal to the linearized
/// cart-pendulum frequency (0.3 % tolerance: 0.05 rad amplitude lengthens the period by
/// θ²/16 ≈ 0.02 %, zero-crossing timing at 10 ms over 13 cycles is good to ~0.05 %; the rest
/// is the cart's finite friction model, which the linearization keeps exactly).
#[test]
fn free_swing_matches_pendulum_formula() {
    let pivot_fixed_hz = (S_PEND * G / I_PEND).sqrt() / (2.0 * std::f64::consts::PI);
    assert!(rel(pivot_fixed_hz, 0.68) < 0.01, "{pivot_fixed_hz}");
    // (axis, swing joint, angle at rest, moving mass with armature, friction b)
    let cases = [
        (
            "x",
            "beta",
            0.0,
            2.2 + 1.155 + PENDULUM_MASS + 14.451,
            100.0,
        ),
        (
            "y",
            "alpha",
            std::f64::consts::FRAC_PI_2,
            1.155 + PENDULUM_MASS + 6.257,
            82.0,
        ),
    ];
    for (axis, angle, rest, m_axis, b) in cases {
        let mut crane = Plant::builder(model("crane3d.xml"))
            .comm_step(0.01)
            .build()
            .unwrap();
        crane.set_joint_position(angle, rest + 0.05).unwrap();
        let out = crane.output_index(angle).unwrap();
        let mut y = Vec::new();
        for _ in 0..2000 {
            crane.step().unwrap();
            y.push(crane.output_values()[out]);
        }
        let f = zero_crossing_frequency(&y, rest, crane.comm_step());
        let f_ref = coupled_swing_hz(m_axis, b);
        println!(
            "{axis}/{angle}: f = {f:.5} Hz, coupled formula {f_ref:.5} Hz, fixed pivot {pivot_fixed_hz:.5} Hz"
        );
        assert!(rel(f, f_ref) < 0.003, "{angle}: {f} vs {f_ref}");
        assert!(rel(f, 0.68) < 0.03);
    }
}

/// The lift is held still at uz = 0 (the servo carries the payload's weight; only the swing's
/// centripetal load moves it, by far less than 0.1 mm) while the rail accelerates, and uz = 1
/// pays out line at 0.1 m/s.
#[test]
fn lift_holds_at_zero_and_moves_at_rated_speed() {
    let mut crane = Plant::builder(model("crane3d.xml")).build().unwrap();
    let l = crane.output_index("l").unwrap();
    assert!((crane.output_values()[l] - 0.5).abs() < 1e-12);
    crane.set_input(crane.input_index("ux").unwrap(), 1.0);
    for _ in 0..200 {
        crane.step().unwrap();
        assert!((crane.output_values()[l] - 0.5).abs() < 1e-4);
    }
    crane.set_input(crane.input_index("ux").unwrap(), 0.0);
    crane.set_input(crane.input_index("uz").unwrap(), 1.0);
    // The servo lags by kv/k = 20 ms: measure the speed after 0.5 s, once it has settled.
    for _ in 0..50 {
        crane.step().unwrap();
    }
    let l0 = crane.output_values()[l];
    for _ in 0..50 {
        crane.step().unwrap();
    }
    let speed = (crane.output_values()[l] - l0) / 0.5;
    assert!(rel(speed, 0.1) < 0.01, "line speed {speed}");
}

/// Commands beyond ±1 are clamped by MuJoCo's ctrlrange: u = 5 acts as u = 1.
#[test]
fn inputs_are_clamped_to_ctrlrange() {
    let run = |u: f64| {
        let mut crane = Plant::builder(model("crane3d.xml")).build().unwrap();
        crane.set_input(0, u);
        for _ in 0..50 {
            crane.step().unwrap();
        }
        crane.output_values().to_vec()
    };
    assert_eq!(run(5.0), run(1.0));
    assert_ne!(run(0.5), run(1.0));
}

/// Signals, units and the declared default communication step.
#[test]
fn crane_signals_and_units() {
    let crane = Plant::builder(model("crane3d.xml")).build().unwrap();
    let inputs: Vec<_> = crane
        .inputs()
        .iter()
        .map(|s| (s.name.as_str(), s.unit.as_str()))
        .collect();
    assert_eq!(inputs, [("ux", "1"), ("uy", "1"), ("uz", "1")]);
    let outputs: Vec<_> = crane
        .outputs()
        .iter()
        .map(|s| (s.name.as_str(), s.unit.as_str()))
        .collect();
    assert_eq!(
        &outputs[..7],
        [
            ("x", "m"),
            ("y", "m"),
            ("l", "m"),
            ("alpha", "rad"),
            ("beta", "rad"),
            ("xdot", "m/s"),
            ("ydot", "m/s")
        ]
    );
    assert!(crane.outputs().iter().all(|s| !s.description.is_empty()));
    assert_eq!(crane.substeps(), 10);
    assert!((crane.comm_step() - 0.01).abs() < 1e-15);
    // Inteco's alpha is pi/2 with the payload at rest.
    let alpha = crane.output_index("alpha").unwrap();
    assert!((crane.output_values()[alpha] - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
}
