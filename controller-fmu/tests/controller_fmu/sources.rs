//! The signal sources through the C API: `waveform` outputs exactly
//! `control_math::waveform::Waveform::value` (the function the orchestrator's scenarios
//! evaluate) at the instance's time, bit for bit, for every kind and at the boundary instants;
//! `sum` is `ka·a + kb·b` with direct feedthrough.

use crate::common;

use common::Fmu;
use control_math::waveform::Waveform;
use controller_fmu::capi::*;
use controller_fmu::fmi2::*;

/// A parameter of the `waveform` FMU, in its own FMI type.
#[derive(Debug, Clone, Copy)]
enum P {
    Real(&'static str, f64),
    Integer(&'static str, i32),
    Boolean(&'static str, bool),
}

fn set(f: &Fmu, p: P) -> fmi2Status {
    unsafe {
        match p {
            P::Real(name, x) => f.set(name, x),
            P::Integer(name, x) => {
                let vr = f.vr(name);
                fmi2SetInteger(f.c, &vr, 1, &x)
            }
            P::Boolean(name, x) => {
                let vr = f.vr(name);
                let x = i32::from(x);
                fmi2SetBoolean(f.c, &vr, 1, &x)
            }
        }
    }
}

/// A `waveform` instance with `params`, initialized at `start`.
fn source(params: &[P], start: f64) -> Fmu {
    let f = Fmu::new("waveform");
    assert_eq!(f.setup(start, None), FMI2_OK);
    for &p in params {
        assert_eq!(set(&f, p), FMI2_OK, "{p:?}: {:?}", f.log.take());
    }
    assert_eq!(unsafe { fmi2EnterInitializationMode(f.c) }, FMI2_OK);
    assert_eq!(unsafe { fmi2ExitInitializationMode(f.c) }, FMI2_OK);
    f
}

fn prev(x: f64) -> f64 {
    x.next_down()
}

fn next(x: f64) -> f64 {
    x.next_up()
}

/// One waveform: the FMU's parameters, the same waveform as control-math's value, and the
/// instants where it jumps or bends (each is visited, with its neighbouring floats).
struct Case {
    params: Vec<P>,
    waveform: Waveform,
    boundaries: Vec<f64>,
}

fn cases() -> Vec<Case> {
    use P::*;
    let pulse = |time: f64, duration: f64| Case {
        params: vec![
            Integer("kind", 2),
            Real("time", time),
            Real("duration", duration),
            Real("amplitude", 2.5),
        ],
        waveform: Waveform::Pulse {
            time,
            duration,
            amplitude: 2.5,
        },
        // The end is where the waveform's own `time + duration` rounds to.
        boundaries: vec![time, time + duration],
    };
    let ramp = |slope: f64, limit: Option<f64>| Case {
        params: vec![
            Integer("kind", 4),
            Real("time", 0.2),
            Real("slope", slope),
            Boolean("limited", limit.is_some()),
            Real("final", limit.unwrap_or(123.0)),
        ],
        waveform: Waveform::Ramp {
            time: 0.2,
            slope,
            final_value: limit,
        },
        boundaries: vec![0.2, limit.map_or(0.7, |f| 0.2 + f / slope)],
    };
    vec![
        Case {
            params: vec![Integer("kind", 0), Real("value", 0.7)],
            waveform: Waveform::Constant { value: 0.7 },
            boundaries: vec![],
        },
        Case {
            params: vec![
                Integer("kind", 1),
                Real("time", 0.3),
                Real("initial", -0.2),
                Real("final", 1.3),
            ],
            waveform: Waveform::Step {
                time: 0.3,
                initial: -0.2,
                final_value: 1.3,
            },
            boundaries: vec![0.3],
        },
        // The declared defaults: a unit step at 1 s.
        Case {
            params: vec![],
            waveform: Waveform::Step {
                time: 1.0,
                initial: 0.0,
                final_value: 1.0,
            },
            boundaries: vec![1.0],
        },
        pulse(0.5, 0.25),
        pulse(0.1, 0.2), // 0.1 + 0.2 rounds to 0.30000000000000004
        Case {
            params: vec![
                Integer("kind", 3),
                Real("time", 0.25),
                Real("amplitude", 1.5),
                Real("frequency", 2.0),
                Real("phase", 0.3),
                Real("offset", 0.1),
            ],
            waveform: Waveform::Sine {
                time: 0.25,
                amplitude: 1.5,
                frequency: 2.0,
                phase: 0.3,
                offset: 0.1,
            },
            boundaries: vec![0.25],
        },
        ramp(3.0, Some(1.0)),
        ramp(-2.0, Some(-0.5)),
        ramp(0.7, None),
    ]
}

/// The communication points: a 0.01 s grid from `start` to 1.2 s (accumulated, as a master
/// adds its steps), plus every boundary instant and its two neighbouring floats.
fn grid(start: f64, boundaries: &[f64]) -> Vec<f64> {
    let mut points = Vec::new();
    let mut t = start;
    while t < 1.2 {
        t += 0.01;
        points.push(t);
    }
    for &b in boundaries {
        points.extend([prev(b), b, next(b)]);
    }
    points.retain(|&t| t > start);
    points.sort_by(f64::total_cmp);
    points.dedup();
    points
}

#[test]
fn waveform_is_control_math_value_bit_for_bit_at_every_communication_point() {
    for case in cases() {
        for start in [0.0, 0.05] {
            let f = source(&case.params, start);
            let what = format!("{:?} from {start}", case.waveform);
            // After initialization: the start time.
            assert_eq!(
                f.get("y").to_bits(),
                case.waveform.value(start).to_bits(),
                "{what}: y(start)"
            );
            let mut t = start;
            let mut visited = 0;
            for target in grid(start, &case.boundaries) {
                let h = target - t;
                assert_eq!(f.step(t, h), FMI2_OK, "{what}: {:?}", f.log.take());
                // The instance's time after DoStep(t, h) is t + h; the grid is built so that it
                // is the target itself (h = target - t is exact), so the boundaries are hit.
                assert_eq!(t + h, target, "{what}: the grid does not land on {target}");
                t += h;
                let (y, expected) = (f.get("y"), case.waveform.value(t));
                assert_eq!(y.to_bits(), expected.to_bits(), "{what}: y({t}) = {y}");
                visited += usize::from(case.boundaries.contains(&t));
            }
            assert_eq!(visited, case.boundaries.len(), "{what}");
        }
    }
}

#[test]
fn boundary_instants_are_closed_on_the_right() {
    use P::*;
    let at = |params: &[P], t: f64| {
        let f = source(params, 0.0);
        assert_eq!(f.step(0.0, t), FMI2_OK);
        f.get("y")
    };
    let step = [Integer("kind", 1), Real("time", 0.3), Real("final", 2.0)];
    assert_eq!((at(&step, prev(0.3)), at(&step, 0.3)), (0.0, 2.0));
    let pulse = [
        Integer("kind", 2),
        Real("time", 0.1),
        Real("duration", 0.2),
        Real("amplitude", 3.0),
    ];
    let end = 0.1 + 0.2;
    assert_eq!(
        (
            at(&pulse, prev(0.1)),
            at(&pulse, 0.1),
            at(&pulse, prev(end)),
            at(&pulse, end)
        ),
        (0.0, 3.0, 3.0, 0.0)
    );
    // 0.3 is one float before 0.1 + 0.2: still inside the pulse.
    assert_eq!(at(&pulse, 0.3), 3.0);
    let ramp = [
        Integer("kind", 4),
        Real("time", 0.5),
        Real("slope", 4.0),
        Boolean("limited", true),
        Real("final", 1.0),
    ];
    assert_eq!(
        (
            at(&ramp, 0.5),
            at(&ramp, 0.625),
            at(&ramp, 0.75),
            at(&ramp, 2.0)
        ),
        (0.0, 0.5, 1.0, 1.0)
    );
}

#[test]
fn time_is_the_masters_communication_point_plus_h() {
    // Ten steps of 0.1 accumulate to 0.9999999999999999, not 1: the step at 1 s has not
    // happened yet at the tenth communication point, exactly as `value(t)` of that sum says.
    let f = source(&[], 0.0);
    let mut t = 0.0;
    for _ in 0..10 {
        assert_eq!(f.step(t, 0.1), FMI2_OK);
        t += 0.1;
    }
    assert!(t < 1.0);
    assert_eq!(f.get("y"), 0.0);
    assert_eq!(f.step(t, 0.1), FMI2_OK);
    assert_eq!(f.get("y"), 1.0);
    // A currentCommunicationPoint that differs from the instance's time within the tolerance
    // is taken as the master passes it: the time after the step is that t plus h.
    let g = source(&[], 0.0);
    assert_eq!(g.step(0.0, 0.5), FMI2_OK);
    let (t, h) = (0.5 + 1e-12, 0.5 - 1e-12);
    assert_eq!(g.step(t, h), FMI2_OK);
    let unit_step = Waveform::Step {
        time: 1.0,
        initial: 0.0,
        final_value: 1.0,
    };
    assert_eq!(g.get("y").to_bits(), unit_step.value(t + h).to_bits());
}

#[test]
fn tunable_parameters_change_the_waveform_between_steps() {
    use P::*;
    let f = source(&[Integer("kind", 1), Real("time", 0.0)], 0.0);
    assert_eq!(f.get("y"), 1.0);
    assert_eq!(f.set("final", 0.27), FMI2_OK);
    assert_eq!(f.get("y"), 0.27);
    assert_eq!(f.step(0.0, 0.01), FMI2_OK);
    assert_eq!(f.get("y"), 0.27);
    // The kind is structural.
    assert_eq!(set(&f, Integer("kind", 3)), FMI2_ERROR);
    assert!(f.log.contains("fixed parameter"));
}

#[test]
fn kind_and_duration_outside_their_range_are_rejected() {
    let f = Fmu::new("waveform");
    assert_eq!(f.setup(0.0, None), FMI2_OK);
    assert_eq!(set(&f, P::Integer("kind", 5)), FMI2_ERROR);
    assert!(f.log.contains("above max"), "{:?}", f.log.take());
    let g = Fmu::new("waveform");
    assert_eq!(g.set("duration", -1.0), FMI2_ERROR);
    assert!(g.log.contains("below min"), "{:?}", g.log.take());
}

#[test]
fn sum_is_ka_a_plus_kb_b_with_direct_feedthrough() {
    let f = Fmu::new("sum");
    f.init();
    assert_eq!(f.get("y"), 0.0);
    let (a, b) = (0.1, 0.2);
    assert_eq!(f.set("a", a), FMI2_OK);
    assert_eq!(f.set("b", b), FMI2_OK);
    // Without a step: the output follows the inputs directly.
    assert_eq!(f.get("y").to_bits(), (a + b).to_bits());
    assert_eq!(f.set("ka", 2.0), FMI2_OK);
    assert_eq!(f.set("kb", -0.3), FMI2_OK);
    assert_eq!(f.get("y").to_bits(), (2.0 * a + -0.3 * b).to_bits());
    assert_eq!(f.step(0.0, 0.01), FMI2_OK);
    assert_eq!(f.get("y").to_bits(), (2.0 * a + -0.3 * b).to_bits());
    assert_eq!(f.set("b", 5.0), FMI2_OK);
    assert_eq!(f.get("y").to_bits(), (2.0 * a + -0.3 * 5.0_f64).to_bits());
}

/// A source feeding a sum, connected as a master would: a disturbance pulse onto a constant.
#[test]
fn waveform_into_sum_adds_a_disturbance() {
    use P::*;
    let w = source(
        &[
            Integer("kind", 2),
            Real("time", 0.5),
            Real("duration", 0.25),
            Real("amplitude", 0.3),
        ],
        0.0,
    );
    let s = Fmu::new("sum");
    s.init();
    assert_eq!(s.set("a", 1.0), FMI2_OK);
    let h = 0.125;
    let mut out = Vec::new();
    for k in 0..8 {
        let t = f64::from(k) * h;
        assert_eq!(s.set("b", w.get("y")), FMI2_OK);
        out.push(s.get("y"));
        assert_eq!(w.step(t, h), FMI2_OK);
        assert_eq!(s.step(t, h), FMI2_OK);
    }
    assert_eq!(out, [1.0, 1.0, 1.0, 1.0, 1.3, 1.3, 1.0, 1.0]);
}
