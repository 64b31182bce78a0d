//! Perturbations, disturbances, input delay and state snapshots change the responses exactly
//! as the physics (or plain arithmetic) says.
// Test helpers outside #[test] functions panic on failure by design.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use crate::common;

use common::{fit_integrator_lag, model, paper002_input, rel, zero_crossing_frequency};
use mujoco_plant::{Disturbance, Perturbation, Plant, PlantBuilder, PlantError};

fn crane() -> PlantBuilder {
    Plant::builder(model("crane3d.xml")).comm_step(0.01)
}

/// Runs the crane with `ux = u(t)` and returns the x record (first sample at t = 0).
fn run_x(plant: &mut Plant, n: usize, u: impl Fn(f64) -> f64) -> (Vec<f64>, Vec<f64>) {
    let x = plant.output_index("x").unwrap();
    let h = plant.comm_step();
    let mut us = Vec::new();
    let mut y = vec![plant.output_values()[x]];
    for k in 0..n {
        let v = u(k as f64 * h);
        us.push(v);
        plant.set_input(0, v);
        plant.step().unwrap();
        y.push(plant.output_values()[x]);
    }
    (us, y)
}

/// Paper 002's gain errors: ×2 on the x drive doubles the identified K and leaves T alone
/// (0.5 %: the payload's share of the fit changes slightly with the swing amplitude). The
/// excitation is the paper's signal at 40 % so the doubled drive stays inside the ±0.4 m travel.
#[test]
fn actuator_gain_scaling_scales_k() {
    let u_id = |t: f64| 0.4 * paper002_input(t);
    let (u, y) = run_x(&mut crane().build().unwrap(), 2000, u_id);
    let (k1, t1) = fit_integrator_lag(&u, &y, 0.01);
    let (u, y) = run_x(
        &mut crane().scale_actuator_gain("ux", 2.0).build().unwrap(),
        2000,
        u_id,
    );
    let (k2, t2) = fit_integrator_lag(&u, &y, 0.01);
    println!("gain x2: K {k1:.5} -> {k2:.5}, T {t1:.5} -> {t2:.5}");
    assert!(rel(k2, 2.0 * k1) < 0.005 && rel(t2, t1) < 0.005);
}

/// A k-step input delay shifts the whole response by exactly k steps (the plant starts at rest
/// and is time-invariant, so the records agree to the bit).
#[test]
fn input_delay_shifts_the_response() {
    let (_, y0) = run_x(&mut crane().build().unwrap(), 300, paper002_input);
    let mut delayed = crane().input_delay("ux", 5).build().unwrap();
    assert_eq!(delayed.input_delays(), &[5, 0, 0]);
    let (_, y5) = run_x(&mut delayed, 300, paper002_input);
    assert!(y5[..6].iter().all(|&v| v == 0.0));
    assert_eq!(&y5[5..], &y0[..y0.len() - 5]);
    let err = crane().input_delay("uq", 1).build().unwrap_err();
    assert!(matches!(err, PlantError::UnknownInput { .. }));
}

/// Paper 002's input disturbance (0.3 of full command at t = 3 s) applied as a force on the x
/// joint equals adding 0.3 to the command (same generalized force; 1e-9 m covers the different
/// order of floating-point sums).
#[test]
fn joint_step_disturbance_equals_an_input_offset() {
    let a_x = 30.7505;
    let mut disturbed = crane()
        .disturbance(Disturbance::joint_step("x", 3.0, 0.3 * a_x))
        .build()
        .unwrap();
    let (_, y_d) = run_x(&mut disturbed, 600, |_| 0.1);
    let (_, y_u) = run_x(&mut crane().build().unwrap(), 600, |t| {
        if t >= 3.0 - 1e-9 { 0.4 } else { 0.1 }
    });
    for (a, b) in y_d.iter().zip(&y_u) {
        assert!((a - b).abs() < 1e-9, "{a} vs {b}");
    }
    assert_eq!(&y_d[..=300], &y_u[..=300]);
}

/// Doubling the payload mass moves the swing to the coupled cart-pendulum frequency computed
/// with the heavier payload (0.3 %, as the nominal swing test).
#[test]
fn payload_mass_changes_the_swing_as_the_pendulum_formula() {
    let mut heavy = crane().scale_body_mass("payload", 2.0).build().unwrap();
    heavy.set_joint_position("beta", 0.05).unwrap();
    let out = heavy.output_index("beta").unwrap();
    let y: Vec<f64> = (0..2000)
        .map(|_| {
            heavy.step().unwrap();
            heavy.output_values()[out]
        })
        .collect();
    let f = zero_crossing_frequency(&y, 0.0, 0.01);
    // Payload 2 kg (inertia ×2), line 10 g; x axis moves rail, cart, pendulum and armature.
    let s = 2.0 * 0.53 + 0.01 * 0.25;
    let i = 2.0 * (0.53f64.powi(2) + 4.69e-4) + 0.01 * 0.25f64.powi(2) + 2e-4;
    let m = 2.2 + 1.155 + 2.01 + 14.451;
    let (b, g) = (100.0, 9.81);
    let c3 = m * i - s * s;
    let (a2, a1, a0) = (b * i / c3, m * s * g / c3, b * s * g / c3);
    let mut r = 0.0;
    for _ in 0..100 {
        r -= (((r + a2) * r + a1) * r + a0) / ((3.0 * r + 2.0 * a2) * r + a1);
    }
    let q1 = a2 + r;
    let f_ref = (a1 + r * q1 - q1 * q1 / 4.0).sqrt() / (2.0 * std::f64::consts::PI);
    println!("2 kg payload: swing {f:.5} Hz, coupled formula {f_ref:.5} Hz");
    assert!(rel(f, f_ref) < 0.003);
}

/// Coulomb friction (the motor dead zone of paper 002) holds the rail against a drive force
/// below it and lets a larger one through, reduced by the friction force.
#[test]
fn joint_friction_gives_a_dead_zone() {
    let friction = Perturbation::JointFriction {
        joint: "x".into(),
        value: 5.0,
    };
    let (_, y) = run_x(
        &mut crane().perturb(friction.clone()).build().unwrap(),
        100,
        |_| 0.1,
    );
    println!("3.1 N against 5 N friction: x after 1 s = {:.3e} m", y[100]);
    assert!(y[100].abs() < 1e-3, "{}", y[100]);
    // u = 0.5 → a u = 15.4 N; net 10.4 N: steady speed (a u − F) / b = 0.104 m/s.
    let mut p = crane().perturb(friction).build().unwrap();
    run_x(&mut p, 300, |_| 0.5);
    let v = p.output_values()[p.output_index("xdot").unwrap()];
    assert!(rel(v, (0.5 * 30.7505 - 5.0) / 100.0) < 0.02, "{v}");
}

/// The x drive's armature sets the identified time constant: scaling the moved inertia
/// (rail, cart, line and payload, 4.365 kg, plus the armature) by c scales the T of paper 002's
/// identification experiment by about c, K unchanged (the swinging payload loads the drive, so
/// the fit is not exactly the rigid (m + armature)/b: within 3 % here).
#[test]
fn joint_armature_sets_the_drive_time_constant() {
    let m = 2.2 + 1.155 + 1.01;
    for c in [0.5, 2.0] {
        let armature = c * (m + 14.451) - m;
        let mut p = crane().joint_armature("x", armature).build().unwrap();
        let (u, y) = run_x(&mut p, 2000, paper002_input);
        let (k, t) = fit_integrator_lag(&u, &y, p.comm_step());
        println!(
            "armature {armature:.3} kg: K = {k:.4}, T = {t:.4} s (T×{:.3})",
            t / 0.1906
        );
        assert!(rel(k, 0.3075) < 0.02, "K = {k}");
        assert!(rel(t, c * 0.1906) < 0.03, "T = {t} for c = {c}");
    }
    let bad = crane()
        .joint_armature("x", -1.0)
        .build()
        .unwrap_err()
        .to_string();
    assert!(
        bad.contains("armature") && bad.contains("non-negative"),
        "{bad}"
    );
}

/// A snapshot restores everything: the continuation is bit-identical, also with a delay line
/// in flight.
#[test]
fn save_and_restore_state_continue_identically() {
    let mut p = crane().input_delay_all(3).build().unwrap();
    run_x(&mut p, 100, paper002_input);
    let snapshot = p.save_state();
    let (_, first) = run_x(&mut p, 100, |t| paper002_input(t + 1.0));
    p.restore_state(&snapshot).unwrap();
    assert!((p.time() - 1.0).abs() < 1e-12);
    let (_, second) = run_x(&mut p, 100, |t| paper002_input(t + 1.0));
    assert_eq!(first, second);
    let mut other = Plant::builder(model("beam.xml")).build().unwrap();
    assert!(matches!(
        other.restore_state(&snapshot),
        Err(PlantError::StateMismatch { .. })
    ));
}

#[test]
fn unknown_names_in_perturbations_and_disturbances_are_errors() {
    let msg = crane()
        .scale_body_mass("trolley", 2.0)
        .build()
        .unwrap_err()
        .to_string();
    assert!(msg.contains("trolley") && msg.contains("payload"), "{msg}");
    let msg = crane()
        .add_point_mass("trolley", 0.1, [0.0; 3])
        .build()
        .unwrap_err()
        .to_string();
    assert!(msg.contains("trolley") && msg.contains("cart"), "{msg}");
    let msg = crane()
        .scale_actuator_gain("uw", 2.0)
        .build()
        .unwrap_err()
        .to_string();
    assert!(msg.contains("uw") && msg.contains("ux"), "{msg}");
    let msg = crane()
        .disturbance(Disturbance::joint_step("theta", 1.0, 1.0))
        .build()
        .unwrap_err()
        .to_string();
    assert!(msg.contains("theta") && msg.contains("beta"), "{msg}");
    let msg = crane()
        .scale_body_mass("payload", -1.0)
        .build()
        .unwrap_err()
        .to_string();
    assert!(msg.contains("-1"), "{msg}");
}
