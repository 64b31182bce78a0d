//! NeuroArm models against paper 000's motor model and against rigid-body mechanics.
// Test helpers outside #[test] functions panic on failure by design.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use crate::common;

use common::{fit_integrator_lag, model, rel};
use mujoco_plant::{Disturbance, Perturbation, Plant};

/// Paper 000, eq. 13: voltage -> motor angle of the RE 36.
const K_EQ13: f64 = 22.515;
const T_EQ13: f64 = 0.0056409;

/// A deterministic pseudo-random binary voltage (±amp, switching on a 16-bit LFSR every 8 ms):
/// rich from ~1 Hz to ~60 Hz around the motor corner 1/(2πT) = 28 Hz, zero mean so the joints
/// stay near where they started.
fn prbs(n: usize, amp: f64, seed: u16) -> Vec<f64> {
    let mut lfsr = seed.max(1);
    let mut level = amp;
    (0..n)
        .map(|k| {
            if k % 8 == 0 {
                let bit = (lfsr ^ (lfsr >> 2) ^ (lfsr >> 3) ^ (lfsr >> 5)) & 1;
                lfsr = (lfsr >> 1) | (bit << 15);
                level = if lfsr & 1 == 1 { amp } else { -amp };
            }
            level
        })
        .collect()
}

/// Drives all three motors with independent PRBS voltages and fits K/(s(Ts+1)) to each motor
/// angle. Returns [(K, T); 3].
fn identify(builder: mujoco_plant::PlantBuilder) -> Vec<(f64, f64)> {
    let mut arm = builder.build().unwrap();
    let n = 1000;
    let inputs: Vec<Vec<f64>> = (0..3)
        .map(|j| prbs(n, 6.0, 0xACE1 + 977 * j as u16))
        .collect();
    let outs: Vec<usize> = (1..=3)
        .map(|j| arm.output_index(&format!("theta_m{j}")).unwrap())
        .collect();
    let sample =
        |arm: &Plant| -> Vec<f64> { outs.iter().map(|&o| arm.output_values()[o]).collect() };
    let mut y: Vec<Vec<f64>> = sample(&arm).into_iter().map(|v| vec![v]).collect();
    for k in 0..n {
        for (j, input) in inputs.iter().enumerate() {
            arm.set_input(j, input[k]);
        }
        arm.step().unwrap();
        for (record, v) in y.iter_mut().zip(sample(&arm)) {
            record.push(v);
        }
    }
    (0..3)
        .map(|j| fit_integrator_lag(&inputs[j], &y[j], arm.comm_step()))
        .collect()
}

const LINKS: [&str; 4] = ["link1", "link2", "link3", "wrist"];

/// With gravity off and the links' inertia scaled to nothing, each joint is the bare motor:
/// the identification returns eq. 13 within 1 % (RK4 at 1 ms is exact to ~1e-5 here; 1 % is the
/// paper's 5-digit rounding plus the data sheet's km/ke inconsistency, km = 44.5 mN·m/A against
/// 1/ke = 44.41 mV·s/rad, which enters T). With the link inertia the time constant grows as
/// rigid-body mechanics predicts (printed). With gravity on, the open-loop arm falls (the
/// shoulder's holding torque is ~1.15 V worth of motor torque), so no open-loop K/(s(Ts+1))
/// fit is meaningful there; gravity is a load disturbance for the position loop.
#[test]
fn voltage_to_motor_angle_identifies_as_eq13() {
    let mut bare = Plant::builder(model("neuroarm.xml")).perturb(Perturbation::NoGravity);
    for link in LINKS {
        bare = bare.scale_body_mass(link, 1e-9);
    }
    for (j, (k, t)) in identify(bare).into_iter().enumerate() {
        println!(
            "bare motor {}: K = {k:.4} (eq. 13: {K_EQ13}), T = {:.4} ms (eq. 13: {:.4})",
            j + 1,
            t * 1e3,
            T_EQ13 * 1e3
        );
        assert!(rel(k, K_EQ13) < 0.01, "K = {k}");
        assert!(rel(t, T_EQ13) < 0.01, "T = {t}");
    }
    // Link inertia on, gravity off: the load inertia adds to the reflected rotor inertia
    // N² jm = 0.344908 kg·m², so T grows to T (N² jm + M_jj) / (N² jm), K stays 1/ke.
    let reflected = 230.0f64.powi(2) * 6.52e-6;
    let arm = Plant::builder(model("neuroarm.xml"))
        .perturb(Perturbation::NoGravity)
        .build()
        .unwrap();
    let m0 = arm.mass_matrix();
    let linked = Plant::builder(model("neuroarm.xml")).perturb(Perturbation::NoGravity);
    for (j, (k, t)) in identify(linked).into_iter().enumerate() {
        let predicted = T_EQ13 * m0[4 * j] / reflected;
        println!(
            "with link inertia, motor {}: K = {k:.4} ({:+.2} %), T = {:.4} ms ({:+.1} % vs eq. 13; rigid-load prediction {:.4} ms)",
            j + 1,
            (k / K_EQ13 - 1.0) * 100.0,
            t * 1e3,
            (t / T_EQ13 - 1.0) * 100.0,
            predicted * 1e3
        );
        assert!(rel(k, K_EQ13) < 0.01, "K = {k}");
        // 5 %: the coupling between shoulder and elbow (M23) and the configuration drift during
        // the record make the load inertia differ from the diagonal at q = 0.
        assert!(rel(t, predicted) < 0.05, "T = {t} vs {predicted}");
    }
}

/// Reference inertia and gravity of the nominal torque model, written from the link table of
/// models/README.md (independent of MuJoCo). Lengths l2 = 0.25, l3 = 0.22; centres c2 = 0.125,
/// c3 = 0.11, wrist centre 0.06 past the forearm end; transverse inertias about the centres.
struct Nominal;
impl Nominal {
    const M: [f64; 3] = [1.2, 0.8, 0.5]; // upper arm, forearm, wrist+gripper
    const I_T: [f64; 3] = [0.00625, 0.0032267, 0.0006]; // transverse (pitch and yaw)
    const I_A: [f64; 3] = [0.00024, 0.00016, 0.0001]; // axial
    const I1_ZZ: f64 = 0.001875; // turntable
    const L2: f64 = 0.25;
    const C: [f64; 3] = [0.125, 0.11, 0.22 + 0.06]; // centre distance from own joint (wrist from elbow)

    /// Pitch block of M(q) (q1 does not enter it).
    fn pitch_block(q3: f64) -> [[f64; 2]; 2] {
        let [m2, m3, m4] = Self::M;
        let [i2, i3, i4] = Self::I_T;
        let [c2, c3, c4] = Self::C;
        let l2 = Self::L2;
        let cos = q3.cos();
        let m33 = i3 + i4 + m3 * c3 * c3 + m4 * c4 * c4;
        let m23 = m33 + (m3 * c3 + m4 * c4) * l2 * cos;
        let m22 =
            i2 + m2 * c2 * c2 + (m3 + m4) * l2 * l2 + 2.0 * (m3 * c3 + m4 * c4) * l2 * cos + m33;
        [[m22, m23], [m23, m33]]
    }

    /// M11: yaw inertia about the base axis.
    fn m11(q2: f64, q3: f64) -> f64 {
        let [m2, m3, m4] = Self::M;
        let [c2, c3, c4] = Self::C;
        let l2 = Self::L2;
        // Horizontal reach of each centre, and each rod's inertia about the vertical axis.
        let r2 = c2 * q2.cos();
        let r3 = l2 * q2.cos() + c3 * (q2 + q3).cos();
        let r4 = l2 * q2.cos() + c4 * (q2 + q3).cos();
        // A rod elevated by `angle`: the vertical axis lies in the plane of its axis and its
        // transverse z axis, so its inertia about it is I_t cos² + I_axial sin².
        let rod = |k: usize, angle: f64| {
            Self::I_T[k] * angle.cos().powi(2) + Self::I_A[k] * angle.sin().powi(2)
        };
        Self::I1_ZZ
            + rod(0, q2)
            + m2 * r2 * r2
            + rod(1, q2 + q3)
            + m3 * r3 * r3
            + rod(2, q2 + q3)
            + m4 * r4 * r4
    }

    /// Holding torques against gravity (= qfrc_bias at zero velocity).
    fn gravity(q2: f64, q3: f64) -> [f64; 3] {
        let [m2, m3, m4] = Self::M;
        let [c2, c3, c4] = Self::C;
        let g = 9.81;
        let g3 = g * (m3 * c3 + m4 * c4) * (q2 + q3).cos();
        let g2 = g * (m2 * c2 + (m3 + m4) * Self::L2) * q2.cos() + g3;
        [0.0, g2, g3]
    }
}

/// For the computed-torque controller: MuJoCo's M(q) (`mj_fullM`) and `qfrc_bias` of
/// neuroarm_torque.xml at random configurations equal the nominal model written from the
/// README's link table (1e-9: both are exact rigid-body mechanics; only rounding differs).
/// Run with --nocapture to print them.
#[test]
fn torque_model_inertia_and_gravity_match_the_nominal_table() {
    let mut arm = Plant::builder(model("neuroarm_torque.xml"))
        .build()
        .unwrap();
    let mut seed = 12345u64;
    let mut uniform = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 * std::f64::consts::PI
            - std::f64::consts::PI
    };
    for _ in 0..20 {
        let q = [uniform(), uniform(), uniform()];
        for (j, &v) in q.iter().enumerate() {
            arm.set_joint_position(&format!("q{}", j + 1), v).unwrap();
        }
        let m = arm.mass_matrix();
        let bias = arm.bias_forces().to_vec();
        println!("q = {q:.4?}\n  M = {m:.6?}\n  qfrc_bias = {bias:.6?}");
        let p = Nominal::pitch_block(q[2]);
        assert!(
            (m[4] - p[0][0]).abs() < 1e-9
                && (m[5] - p[0][1]).abs() < 1e-9
                && (m[8] - p[1][1]).abs() < 1e-9,
            "{m:?} vs {p:?}"
        );
        assert!(
            (m[0] - Nominal::m11(q[1], q[2])).abs() < 1e-9,
            "M11 {} vs {}",
            m[0],
            Nominal::m11(q[1], q[2])
        );
        assert!((m[5] - m[7]).abs() < 1e-15);
        let g = Nominal::gravity(q[1], q[2]);
        for j in 0..3 {
            assert!((bias[j] - g[j]).abs() < 1e-9, "bias {bias:?} vs {g:?}");
        }
    }
}

/// Paper 001's unit load step on joint 1, arm stretched at q = 0 without gravity: the yaw
/// axis accelerates as 1 N·m / M11 (M11 = 0.27483 kg·m² from the link table), so after 0.1 s
/// q1 = ½ (1/M11) t² (Coriolis terms stay second order at these speeds).
#[test]
fn load_step_on_joint1_accelerates_as_newton_says() {
    let mut arm = Plant::builder(model("neuroarm_torque.xml"))
        .perturb(Perturbation::NoGravity)
        .disturbance(Disturbance::joint_step("q1", 0.05, 1.0))
        .build()
        .unwrap();
    let q1 = arm.output_index("q1").unwrap();
    for _ in 0..50 {
        arm.step().unwrap();
    }
    assert_eq!(arm.output_values()[q1], 0.0, "nothing before t = 0.05 s");
    for _ in 0..100 {
        arm.step().unwrap();
    }
    let m11 = Nominal::m11(0.0, 0.0);
    assert!(rel(m11, 0.27483) < 1e-4);
    let expected = 0.5 / m11 * 0.1f64.powi(2);
    assert!(
        rel(arm.output_values()[q1], expected) < 1e-6,
        "{} vs {expected}",
        arm.output_values()[q1]
    );
}

/// Paper 001's uncertain plant: links 1.1 / 1.2 / 1.3 x heavier scale the gravity torques
/// and M exactly as the masses say (the nominal file is untouched).
#[test]
fn mass_scaling_scales_gravity_torque() {
    let q = (0.3, 0.7);
    let bias = |factors: [f64; 3]| {
        let mut b = Plant::builder(model("neuroarm_torque.xml"));
        for (link, f) in ["link2", "link3", "wrist"].iter().zip(factors) {
            b = b.scale_body_mass(link, f);
        }
        let mut arm = b.build().unwrap();
        arm.set_joint_position("q2", q.0).unwrap();
        arm.set_joint_position("q3", q.1).unwrap();
        arm.bias_forces().to_vec()
    };
    let scaled = bias([1.1, 1.2, 1.3]);
    let [m2, m3, m4] = Nominal::M;
    let [c2, c3, c4] = Nominal::C;
    let g3 = 9.81 * (1.2 * m3 * c3 + 1.3 * m4 * c4) * (q.0 + q.1).cos();
    let g2 = 9.81 * (1.1 * m2 * c2 + (1.2 * m3 + 1.3 * m4) * Nominal::L2) * q.0.cos() + g3;
    assert!(
        (scaled[1] - g2).abs() < 1e-9 && (scaled[2] - g3).abs() < 1e-9,
        "{scaled:?}"
    );
    let nominal = bias([1.0, 1.0, 1.0]);
    assert!(scaled[1] > nominal[1] * 1.1);
}
