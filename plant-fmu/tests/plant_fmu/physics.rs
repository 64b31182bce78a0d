//! The plant FMUs compute the same physics as the native plants (`mujoco_plant::Plant`), bit
//! for bit: nominal, perturbed through the parameters, and with variable communication steps.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use crate::common;

use common::*;
use fmi2_export::variables::Kind;
use mujoco_plant::{Disturbance, Perturbation, Plant};
use plant_fmu::fmi2::*;

/// Communication steps per comparison.
const STEPS: usize = 200;

/// Steps the FMU and the native plant side by side with the same inputs, `substeps(k)` MuJoCo
/// steps in step k, and asserts every output equal bit for bit, initial outputs included.
fn compare(id: &str, fmu: &Fmu, plant: &mut Plant, seed: u64, substeps: impl Fn(usize) -> usize) {
    let y0 = fmu.outputs();
    assert_bits(
        &y0,
        plant.output_values(),
        &format!("{id}: initial outputs"),
    );
    let dt = plant.timestep();
    let mut inputs = Inputs::new(id, seed);
    for k in 0..STEPS {
        let u = inputs.next();
        assert_eq!(fmu.set_inputs(&u), FMI2_OK);
        for (i, &x) in u.iter().enumerate() {
            plant.set_input(i, x);
        }
        let n = substeps(k);
        fmu.step_ok(n as f64 * dt);
        plant.step_substeps(n).unwrap();
        assert_bits(
            &fmu.outputs(),
            plant.output_values(),
            &format!("{id}: outputs after step {k} ({n} substeps)"),
        );
    }
    // Guard against two plants that both stand still.
    let moved = fmu
        .outputs()
        .iter()
        .zip(&y0)
        .any(|(a, b)| (a - b).abs() > 1e-6);
    assert!(moved, "{id}: the input sequence does not move the plant");
}

#[test]
fn nominal_fmus_step_like_the_native_plants() {
    for id in IDS {
        let fmu = Fmu::new(id);
        fmu.init();
        let mut plant = native(id, |b| b);
        let substeps = plant.substeps();
        assert_eq!(
            plant.comm_step(),
            info(id).default_step,
            "{id}: DefaultExperiment stepSize"
        );
        compare(id, &fmu, &mut plant, 1, |_| substeps);
    }
}

/// One perturbed case: FMU parameters, and the same perturbations for the native builder and
/// the native initial state.
struct Case {
    id: &'static str,
    parameters: &'static [(&'static str, f64)],
    build: fn(mujoco_plant::PlantBuilder) -> mujoco_plant::PlantBuilder,
    initial: fn(&mut Plant),
}

const CASES: [Case; 4] = [
    Case {
        id: "crane3d",
        parameters: &[
            ("mass_scale.payload", 1.3),
            ("gain_scale.ux", 2.0),
            ("input_delay.ux", 3.0),
            ("initial_position.alpha", std::f64::consts::FRAC_PI_2 + 0.1),
            ("initial_velocity.beta", 0.2),
            ("friction.x", 5.0),
        ],
        build: |b| {
            b.scale_body_mass("payload", 1.3)
                .scale_actuator_gain("ux", 2.0)
                .input_delay("ux", 3)
                .perturb(Perturbation::JointFriction {
                    joint: "x".into(),
                    value: 5.0,
                })
        },
        initial: |p| {
            p.set_joint_position("alpha", std::f64::consts::FRAC_PI_2 + 0.1)
                .unwrap();
            p.set_joint_velocity("beta", 0.2).unwrap();
        },
    },
    Case {
        id: "neuroarm",
        parameters: &[
            ("mass_scale.link2", 1.3),
            ("gain_scale.u3", 0.5),
            ("input_delay.u1", 2.0),
            ("initial_position.q2", 0.3),
        ],
        build: |b| {
            b.scale_body_mass("link2", 1.3)
                .scale_actuator_gain("u3", 0.5)
                .input_delay("u1", 2)
        },
        initial: |p| p.set_joint_position("q2", 0.3).unwrap(),
    },
    Case {
        id: "neuroarm_torque",
        parameters: &[
            ("gravity", 0.0),
            ("friction.q1", 0.05),
            ("initial_velocity.q3", 0.5),
            // Paper 001's load disturbance, within the 200 steps compared.
            ("load.q1", 0.02),
            ("load_time.q1", 0.05),
        ],
        build: |b| {
            b.perturb(Perturbation::JointFriction {
                joint: "q1".into(),
                value: 0.05,
            })
            .perturb(Perturbation::NoGravity)
            .disturbance(Disturbance::joint_step("q1", 0.05, 0.02))
        },
        initial: |p| p.set_joint_velocity("q3", 0.5).unwrap(),
    },
    Case {
        id: "beam",
        parameters: &[
            ("mass_scale.magnet2", 1.5),
            ("gain_scale.coil1", 0.8),
            ("input_delay.coil2", 1.0),
            ("initial_position.h1", 0.01),
        ],
        build: |b| {
            b.scale_body_mass("magnet2", 1.5)
                .scale_actuator_gain("coil1", 0.8)
                .input_delay("coil2", 1)
        },
        initial: |p| p.set_joint_position("h1", 0.01).unwrap(),
    },
];

/// Runs `case` against its native plant. With `during_init`, the parameters are set in
/// initialization mode after the outputs were read, i.e. after a nominal plant was built.
fn run_case(case: &Case, during_init: bool) {
    let id = case.id;
    let fmu = Fmu::new(id);
    if during_init {
        assert_eq!(fmu.setup(), FMI2_OK);
        assert_eq!(fmu.enter(), FMI2_OK);
        let nominal = fmu.outputs();
        assert_bits(&nominal, native(id, |b| b).output_values(), id);
    }
    for &(name, x) in case.parameters {
        assert_eq!(fmu.set(name, x), FMI2_OK, "{id}: {name} = {x}");
    }
    if during_init {
        assert_eq!(fmu.exit(), FMI2_OK, "{:?}", fmu.log.take());
    } else {
        fmu.init();
    }
    for &(name, x) in case.parameters {
        let back = match fmu.kind(name) {
            Kind::Real => fmu.get_real(name),
            Kind::Integer => f64::from(fmu.get_integer(name)),
            Kind::Boolean => f64::from(u8::from(fmu.get_boolean(name))),
        };
        assert_eq!(back, x, "{id}: {name} reads back");
    }
    let mut plant = native(id, case.build);
    (case.initial)(&mut plant);
    let substeps = plant.substeps();
    compare(id, &fmu, &mut plant, 2, |_| substeps);
}

#[test]
fn perturbed_fmus_step_like_the_perturbed_native_plants() {
    for case in &CASES {
        run_case(case, false);
    }
    // The perturbations matter: the perturbed crane does not follow the nominal one.
    let nominal = Fmu::new("crane3d");
    nominal.init();
    let perturbed = Fmu::new("crane3d");
    perturbed.set("input_delay.ux", 3.0);
    perturbed.init();
    let h = info("crane3d").default_step;
    let a = trajectory(&nominal, &mut Inputs::new("crane3d", 2), 10, h);
    let b = trajectory(&perturbed, &mut Inputs::new("crane3d", 2), 10, h);
    assert_ne!(a, b, "input_delay.ux has no effect");
}

#[test]
fn parameters_set_during_initialization_take_effect() {
    for case in &CASES {
        run_case(case, true);
    }
    // And a parameter set and then set back during initialization leaves the nominal plant.
    let fmu = Fmu::new("crane3d");
    assert_eq!(fmu.setup(), FMI2_OK);
    assert_eq!(fmu.enter(), FMI2_OK);
    for (name, x) in [("initial_velocity.x", 0.5), ("mass_scale.cart", 2.0)] {
        assert_eq!(fmu.set(name, x), FMI2_OK);
        fmu.outputs();
        assert_eq!(
            fmu.set(name, if name.starts_with("mass") { 1.0 } else { 0.0 }),
            FMI2_OK
        );
    }
    assert_eq!(fmu.exit(), FMI2_OK);
    let mut plant = native("crane3d", |b| b);
    let substeps = plant.substeps();
    compare("crane3d", &fmu, &mut plant, 6, |_| substeps);
}

#[test]
fn variable_communication_steps_match_native_substeps() {
    // 1, 3, 2 timesteps per communication step, in turn.
    let pattern = |k: usize| [1, 3, 2][k % 3];
    for id in IDS {
        let fmu = Fmu::new(id);
        fmu.init();
        let mut plant = native(id, |b| b);
        compare(id, &fmu, &mut plant, 3, pattern);
        let mut t = f64::NAN;
        let st =
            unsafe { plant_fmu::capi::fmi2GetRealStatus(fmu.c, FMI2_LAST_SUCCESSFUL_TIME, &mut t) };
        assert_eq!(st, FMI2_OK);
        assert!(
            (t - plant.time()).abs() < 1e-12,
            "{id}: time {t} vs {}",
            plant.time()
        );
    }
}

#[test]
fn variable_steps_follow_the_fixed_step_trajectory() {
    // With constant inputs, 1-3-2 timestep communication steps and one-timestep steps sample
    // the same zero-order-hold trajectory: equal (to rounding) wherever their times coincide.
    for id in IDS {
        let dt = native(id, |b| b).timestep();
        let u = Inputs::new(id, 4).next();
        let variable = Fmu::new(id);
        let fixed = Fmu::new(id);
        for f in [&variable, &fixed] {
            f.init();
            assert_eq!(f.set_inputs(&u), FMI2_OK);
        }
        for k in 0..60 {
            let n = [1, 3, 2][k % 3];
            variable.step_ok(n as f64 * dt);
            for _ in 0..n {
                fixed.step_ok(dt);
            }
            let (a, b) = (variable.outputs(), fixed.outputs());
            for (i, (x, y)) in a.iter().zip(&b).enumerate() {
                assert!(x.is_finite(), "{id}: output {i} = {x}");
                assert!(
                    (x - y).abs() <= 1e-9 * (1.0 + y.abs()),
                    "{id}: step {k}: output {i} is {x} with variable steps, {y} with fixed steps"
                );
            }
        }
        // And the DoStep of two timesteps is native step_substeps(2), bit for bit.
        let fmu = Fmu::new(id);
        fmu.init();
        let mut plant = native(id, |b| b);
        assert_eq!(fmu.set_inputs(&u), FMI2_OK);
        for (i, &x) in u.iter().enumerate() {
            plant.set_input(i, x);
        }
        for k in 0..20 {
            fmu.step_ok(2.0 * dt);
            plant.step_substeps(2).unwrap();
            assert_bits(
                &fmu.outputs(),
                plant.output_values(),
                &format!("{id}: h = 2 dt, step {k}"),
            );
        }
    }
}
