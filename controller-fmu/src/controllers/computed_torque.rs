//! Computed-torque (feedback-linearizing) inner loop, paper 001 eq. (10):
//! `Q = A_N(q)·v + C_N(q, q̇)·q̇ − Q_N^g` for the NeuroArm's first three joints, with the
//! *nominal* model given as FMU parameters (the plant may differ: paper 001 scales the link masses
//! by 1.1/1.2/1.3 and the controller must not know).
//!
//! The right-hand side is exactly the inverse dynamics of the nominal model at (q, q̇, q̈ = v), so
//! it is evaluated with the recursive Newton–Euler algorithm: O(n), no matrix inversion, and no
//! hand-derived Christoffel symbols to get wrong. Tests check the result against the paper's own
//! construction: A(q) symmetric positive definite, C·q̇ equal to the Christoffel form (eq. 7) of
//! the finite-differenced A, gravity equal to the gradient of the potential energy, and the
//! closed-form planar two-link inertia matrix.
//!
//! Kinematics, as in the project's MuJoCo model `models/neuroarm_links.xml` (z up, gravity −z):
//! - joint 1: base yaw about the vertical z axis; link 1 contributes only its inertia `I1` about z;
//! - joint 2: shoulder pitch about the yawed frame's −y axis, at height `h0` (no dynamic effect);
//! - joint 3: elbow pitch about −y, at distance `L2` along the upper arm.
//!
//! At q = 0 the upper arm and forearm point horizontally along the yawed frame's +x; positive
//! q2, q3 lift them. Links 2 and 3 have their centre of mass on the link axis at `lc2`, `lc3`
//! from their joint, a principal inertia `I2t`/`I3t` about transverse axes through it and
//! `I2a`/`I3a` about the link axis. The defaults are that model's nominal links (assumptions
//! documented in `models/README.md`: no public NeuroArm link data exists): upper arm 0.25 m,
//! 1.2 kg; forearm 0.22 m, 0.8 kg with the rigid wrist and gripper 0.12 m, 0.5 kg lumped into
//! one link 3 (m3 = 1.3 kg, lc3 = 0.1753846 m, I3t = 0.0127190 kg·m², I3a = 0.00026 kg·m²);
//! turntable yaw inertia 0.001875 kg·m².

use std::borrow::Cow;
use std::sync::OnceLock;

use fmi2_export::ModelError;

use crate::controller::{Controller, ControllerInfo, Factory, GENERATION_TOOL};
use crate::variables::Variable;

const Q: usize = 0; // q1..q3 at 0, 1, 2
const QD: usize = 3; // qdot1..3 at 3, 4, 5
const V: usize = 6; // v1..3 at 6, 7, 8
const TAU: usize = 9; // tau1..3 at 9, 10, 11
const G: usize = 12;
const I1: usize = 13;
const H0: usize = 14;
const L2: usize = 15;
const M2: usize = 16;
const LC2: usize = 17;
const I2T: usize = 18;
const I2A: usize = 19;
const M3: usize = 20;
const LC3: usize = 21;
const I3T: usize = 22;
const I3A: usize = 23;

const fn nonneg(v: Variable) -> Variable {
    v.range(Some(0.0), None)
}

/// The interface; position = value reference.
pub static VARIABLES: [Variable; 24] = [
    Variable::input("q1", 0, "rad", "Joint 1 (base yaw) angle"),
    Variable::input(
        "q2",
        1,
        "rad",
        "Joint 2 (shoulder pitch) angle, 0 = upper arm horizontal, + lifts",
    ),
    Variable::input(
        "q3",
        2,
        "rad",
        "Joint 3 (elbow pitch) angle, 0 = forearm in line with the upper arm",
    ),
    Variable::input("qdot1", 3, "rad/s", "Joint 1 velocity"),
    Variable::input("qdot2", 4, "rad/s", "Joint 2 velocity"),
    Variable::input("qdot3", 5, "rad/s", "Joint 3 velocity"),
    Variable::input(
        "v1",
        6,
        "rad/s2",
        "Joint 1 acceleration command (outer loop output, eq. 11)",
    ),
    Variable::input("v2", 7, "rad/s2", "Joint 2 acceleration command"),
    Variable::input("v3", 8, "rad/s2", "Joint 3 acceleration command"),
    Variable::output(
        "tau1",
        9,
        "N.m",
        "Joint 1 torque Q = A_N v + C_N qdot - Q_N^g (eq. 10)",
    ),
    Variable::output("tau2", 10, "N.m", "Joint 2 torque"),
    Variable::output("tau3", 11, "N.m", "Joint 3 torque"),
    nonneg(Variable::tunable(
        "g",
        G as u32,
        9.81,
        "m/s2",
        "Gravitational acceleration of the nominal model",
    )),
    nonneg(Variable::tunable(
        "I1",
        I1 as u32,
        0.001875,
        "kg.m2",
        "Link 1 inertia about the yaw axis (assumed)",
    )),
    Variable::tunable(
        "h0",
        H0 as u32,
        0.34,
        "m",
        "Shoulder axis height above the base (no effect on the dynamics)",
    ),
    nonneg(Variable::tunable(
        "L2",
        L2 as u32,
        0.25,
        "m",
        "Upper arm length, shoulder to elbow (assumed)",
    )),
    nonneg(Variable::tunable(
        "m2",
        M2 as u32,
        1.2,
        "kg",
        "Upper arm mass (assumed)",
    )),
    Variable::tunable(
        "lc2",
        LC2 as u32,
        0.125,
        "m",
        "Upper arm centre of mass from the shoulder axis",
    ),
    nonneg(Variable::tunable(
        "I2t",
        I2T as u32,
        0.00625,
        "kg.m2",
        "Upper arm inertia about a transverse axis through its centre of mass",
    )),
    nonneg(Variable::tunable(
        "I2a",
        I2A as u32,
        0.00024,
        "kg.m2",
        "Upper arm inertia about its own axis",
    )),
    nonneg(Variable::tunable(
        "m3",
        M3 as u32,
        1.3,
        "kg",
        "Forearm + wrist + gripper mass (assumed)",
    )),
    Variable::tunable(
        "lc3",
        LC3 as u32,
        0.1753846153846154,
        "m",
        "Forearm centre of mass from the elbow axis",
    ),
    nonneg(Variable::tunable(
        "I3t",
        I3T as u32,
        0.012719007692307695,
        "kg.m2",
        "Forearm inertia about a transverse axis through its centre of mass",
    )),
    nonneg(Variable::tunable(
        "I3a",
        I3A as u32,
        0.00026,
        "kg.m2",
        "Forearm inertia about its own axis",
    )),
];

/// Every torque depends on every joint input.
const ALL_INPUTS: [u32; 9] = [0, 1, 2, 3, 4, 5, 6, 7, 8];

/// Registry entry.
pub static INFO: ControllerInfo = ControllerInfo {
    model_identifier: Cow::Borrowed("computed_torque"),
    description: Cow::Borrowed(
        "Computed-torque inner loop Q = A_N(q) v + C_N(q, qdot) qdot - Q_N^g for a 3-joint NeuroArm nominal model (Mandic et al., Robust PID control for robot manipulators, eq. 10)",
    ),
    generation_tool: GENERATION_TOOL,
    variables: Cow::Borrowed(&VARIABLES),
    feedthrough: &[&ALL_INPUTS, &ALL_INPUTS, &ALL_INPUTS],
    default_step: 0.001,
    default_stop: 20.0,
    variable_step: true,
    new: Factory::Fn(|| Box::new(ComputedTorque::default())),
    guid_cache: OnceLock::new(),
    token_cache: OnceLock::new(),
    fixed_internal_step: None,
};

type V3 = [f64; 3];

fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn scale(k: f64, a: V3) -> V3 {
    [k * a[0], k * a[1], k * a[2]]
}
fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// A 3 × 3 rotation as rows.
type M3 = [V3; 3];

fn mat_vec(m: &M3, v: V3) -> V3 {
    [dot(m[0], v), dot(m[1], v), dot(m[2], v)]
}
fn mat_mul(a: &M3, b: &M3) -> M3 {
    let mut out = [[0.0; 3]; 3];
    for (i, row) in out.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    out
}
fn rot_z(t: f64) -> M3 {
    let (s, c) = t.sin_cos();
    [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
}
fn rot_y(t: f64) -> M3 {
    let (s, c) = t.sin_cos();
    [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]
}

/// The nominal model's parameters.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Arm {
    /// Gravitational acceleration (m/s²).
    pub g: f64,
    /// Link 1 yaw inertia.
    pub i1: f64,
    /// Shoulder height.
    pub h0: f64,
    /// Upper arm length.
    pub l2: f64,
    /// Link masses (links 2, 3).
    pub m: [f64; 2],
    /// Centre-of-mass distances (links 2, 3).
    pub lc: [f64; 2],
    /// Transverse inertias about the centre of mass (links 2, 3).
    pub it: [f64; 2],
    /// Axial inertias (links 2, 3).
    pub ia: [f64; 2],
}

impl Arm {
    /// Reads the parameters from a value array.
    pub fn from_values(v: &[f64]) -> Self {
        Arm {
            g: v[G],
            i1: v[I1],
            h0: v[H0],
            l2: v[L2],
            m: [v[M2], v[M3]],
            lc: [v[LC2], v[LC3]],
            it: [v[I2T], v[I3T]],
            ia: [v[I2A], v[I3A]],
        }
    }

    /// Inverse dynamics by recursive Newton–Euler: the joint torques that produce accelerations
    /// `qdd` at (q, qd), gravity included, i.e. `A(q) qdd + C(q, qd) qd − Q^g(q)`.
    pub fn inverse_dynamics(&self, q: V3, qd: V3, qdd: V3) -> V3 {
        // World-frame orientations and joint axes.
        let r1 = rot_z(q[0]);
        // Joints 2 and 3 turn about −y: a rotation about +y by −q.
        let r2 = mat_mul(&r1, &rot_y(-q[1]));
        let r3 = mat_mul(&r2, &rot_y(-q[2]));
        let z1 = [0.0, 0.0, 1.0];
        let y_axis = mat_vec(&r1, [0.0, -1.0, 0.0]); // joints 2 and 3 share this axis
        let axes = [z1, y_axis, y_axis];
        // Angular velocity / acceleration of each link.
        let mut w = [[0.0; 3]; 3];
        let mut dw = [[0.0; 3]; 3];
        let mut w_prev = [0.0; 3];
        let mut dw_prev = [0.0; 3];
        for i in 0..3 {
            let spin = scale(qd[i], axes[i]);
            w[i] = add(w_prev, spin);
            dw[i] = add(add(dw_prev, scale(qdd[i], axes[i])), cross(w_prev, spin));
            w_prev = w[i];
            dw_prev = dw[i];
        }
        // Joint origins: joint 2 at (0, 0, h0), joint 3 at L2 along the upper arm.
        let o2 = [0.0, 0.0, self.h0];
        let d23 = mat_vec(&r2, [self.l2, 0.0, 0.0]);
        // Linear acceleration of joint origins; the base "accelerates" upwards at g.
        let a1 = [0.0, 0.0, self.g];
        let a2 = a1; // o2 lies on the yaw axis: no tangential or centripetal term
        let a3 = add(add(a2, cross(dw[1], d23)), cross(w[1], cross(w[1], d23)));
        // Centres of mass of links 2 and 3 relative to their joints.
        let rots = [r2, r3];
        let origin_acc = [a2, a3];
        let mut force = [[0.0; 3]; 2];
        let mut moment = [[0.0; 3]; 2];
        let mut com = [[0.0; 3]; 2];
        for k in 0..2 {
            let i = k + 1;
            let c = mat_vec(&rots[k], [self.lc[k], 0.0, 0.0]);
            com[k] = c;
            let ac = add(
                add(origin_acc[k], cross(dw[i], c)),
                cross(w[i], cross(w[i], c)),
            );
            force[k] = scale(self.m[k], ac);
            // Inertia in the world frame, R diag(it, it, ia) Rᵀ x; the columns of R are the link axes.
            let inertia = |x: V3| {
                let col = |j: usize| [rots[k][0][j], rots[k][1][j], rots[k][2][j]];
                let lx = [dot(col(0), x), dot(col(1), x), dot(col(2), x)];
                let scaled = [self.ia[k] * lx[0], self.it[k] * lx[1], self.it[k] * lx[2]];
                add(
                    add(scale(scaled[0], col(0)), scale(scaled[1], col(1))),
                    scale(scaled[2], col(2)),
                )
            };
            moment[k] = add(inertia(dw[i]), cross(w[i], inertia(w[i])));
        }
        // Backward recursion: moments about each joint origin.
        let f3 = force[1];
        let n3 = add(moment[1], cross(com[1], force[1]));
        let f2 = add(force[0], f3);
        let n2 = add(
            add(add(moment[0], cross(com[0], force[0])), n3),
            cross(d23, f3),
        );
        // Link 1: only rotation about z with inertia i1; it carries link 2 at o2 on its axis.
        let n1 = add(
            add(scale(self.i1, dw[0]), cross(w[0], scale(self.i1, w[0]))),
            add(n2, cross(o2, f2)),
        );
        [dot(n1, axes[0]), dot(n2, axes[1]), dot(n3, axes[2])]
    }
}

/// Run-time state: only the parameters (the law is static).
#[derive(Debug, Clone, Default)]
pub struct ComputedTorque {
    arm: Arm,
}

impl Controller for ComputedTorque {
    fn configure(&mut self, v: &mut [f64]) -> Result<(), ModelError> {
        self.arm = Arm::from_values(v);
        Ok(())
    }

    fn initialize(&mut self, _v: &[f64]) {}

    fn outputs(&self, v: &mut [f64]) {
        let q = [v[Q], v[Q + 1], v[Q + 2]];
        let qd = [v[QD], v[QD + 1], v[QD + 2]];
        let dd = [v[V], v[V + 1], v[V + 2]];
        let tau = self.arm.inverse_dynamics(q, qd, dd);
        v[TAU..TAU + 3].copy_from_slice(&tau);
    }

    fn step(&mut self, _v: &[f64], _h: f64) -> Result<(), ModelError> {
        Ok(())
    }

    fn state(&self) -> Vec<f64> {
        Vec::new()
    }

    fn set_state(&mut self, s: &[f64]) -> Result<(), ModelError> {
        fmi2_export::model::restore_no_state("computed_torque", s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn arm() -> Arm {
        let v: Vec<f64> = VARIABLES.iter().map(|v| v.start.unwrap_or(0.0)).collect();
        Arm::from_values(&v)
    }

    fn inertia(arm: &Arm, q: V3) -> [[f64; 3]; 3] {
        let g0 = Arm { g: 0.0, ..*arm };
        let mut a = [[0.0; 3]; 3];
        for j in 0..3 {
            let mut e = [0.0; 3];
            e[j] = 1.0;
            let col = g0.inverse_dynamics(q, [0.0; 3], e);
            for i in 0..3 {
                a[i][j] = col[i];
            }
        }
        a
    }

    /// Potential energy, from forward kinematics written independently of the RNEA.
    fn potential(arm: &Arm, q: V3) -> f64 {
        // q = 0 horizontal, positive angles lift.
        let z2 = arm.h0 + arm.lc[0] * q[1].sin();
        let z3 = arm.h0 + arm.l2 * q[1].sin() + arm.lc[1] * (q[1] + q[2]).sin();
        arm.g * (arm.m[0] * z2 + arm.m[1] * z3)
    }

    const QS: [V3; 4] = [
        [0.0, 0.0, 0.785],
        [0.3, -1.1, 0.4],
        [2.0, 0.7, -1.9],
        [-1.0, 1.5, 2.5],
    ];

    #[test]
    fn inertia_matrix_is_symmetric_positive_definite_and_planar_closed_form() {
        let arm = arm();
        for q in QS {
            let a = inertia(&arm, q);
            for i in 0..3 {
                for j in 0..3 {
                    assert!((a[i][j] - a[j][i]).abs() < 1e-14, "{a:?}");
                }
            }
            // Leading minors > 0.
            let m2 = a[0][0] * a[1][1] - a[0][1] * a[1][0];
            let det = a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
                - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
                + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
            assert!(a[0][0] > 0.0 && m2 > 0.0 && det > 0.0);
            // Joints 2-3 form a planar two-link arm (textbook closed form, e.g. Spong & Vidyasagar).
            let (m2, m3, l2, lc2, lc3, i2, i3) = (
                arm.m[0], arm.m[1], arm.l2, arm.lc[0], arm.lc[1], arm.it[0], arm.it[1],
            );
            let c3 = q[2].cos();
            let a22 = i2 + i3 + m2 * lc2 * lc2 + m3 * (l2 * l2 + lc3 * lc3 + 2.0 * l2 * lc3 * c3);
            let a23 = i3 + m3 * (lc3 * lc3 + l2 * lc3 * c3);
            let a33 = i3 + m3 * lc3 * lc3;
            assert!(
                (a[1][1] - a22).abs() < 1e-13
                    && (a[1][2] - a23).abs() < 1e-13
                    && (a[2][2] - a33).abs() < 1e-13
            );
            // The planar joints do not couple to the yaw joint through inertia.
            assert!(a[0][1].abs() < 1e-14 && a[0][2].abs() < 1e-14);
        }
    }

    #[test]
    fn gravity_is_the_gradient_of_the_potential() {
        let arm = arm();
        for q in QS {
            let g = arm.inverse_dynamics(q, [0.0; 3], [0.0; 3]);
            for j in 0..3 {
                let h = 1e-6;
                let (mut qp, mut qm) = (q, q);
                qp[j] += h;
                qm[j] -= h;
                let grad = (potential(&arm, qp) - potential(&arm, qm)) / (2.0 * h);
                assert!((g[j] - grad).abs() < 1e-7, "joint {j}: {} vs {grad}", g[j]);
            }
        }
    }

    #[test]
    fn coriolis_matches_christoffel_symbols_of_the_inertia_matrix() {
        // Paper 001 eqs. (3) and (7): (C q̇)_γ = Σ_αβ Γ_αβ,γ q̇^α q̇^β with
        // Γ_αβ,γ = ½(∂a_βγ/∂q^α + ∂a_γα/∂q^β − ∂a_αβ/∂q^γ).
        let arm = arm();
        let qd = [0.7, -1.3, 2.1];
        for q in QS {
            let h = 1e-6;
            let da: Vec<[[f64; 3]; 3]> = (0..3)
                .map(|k| {
                    let (mut qp, mut qm) = (q, q);
                    qp[k] += h;
                    qm[k] -= h;
                    let (ap, am) = (inertia(&arm, qp), inertia(&arm, qm));
                    let mut d = [[0.0; 3]; 3];
                    for i in 0..3 {
                        for j in 0..3 {
                            d[i][j] = (ap[i][j] - am[i][j]) / (2.0 * h);
                        }
                    }
                    d
                })
                .collect();
            let rnea = arm.inverse_dynamics(q, qd, [0.0; 3]);
            let grav = arm.inverse_dynamics(q, [0.0; 3], [0.0; 3]);
            for c in 0..3 {
                let mut want = 0.0;
                for a in 0..3 {
                    for b in 0..3 {
                        let gamma = 0.5 * (da[a][b][c] + da[b][c][a] - da[c][a][b]);
                        want += gamma * qd[a] * qd[b];
                    }
                }
                assert!(
                    (rnea[c] - grav[c] - want).abs() < 1e-7,
                    "gamma {c}: {} vs {want}",
                    rnea[c] - grav[c]
                );
            }
        }
    }
}
