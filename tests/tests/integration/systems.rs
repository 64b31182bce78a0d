//! General systems: components and connections beyond today's plant + controllers. The crane
//! as its plant FMU reproduces the native plant bit for bit; a plant-free system of FMUs runs,
//! with a component at 10× the base step; Jacobi delays a feedthrough chain by one step against
//! Gauss–Seidel; unit mismatches and algebraic loops are errors that name the ports.
#![allow(clippy::unwrap_used)]

use cosim_core::engine::{Engine, Recording};
use cosim_scenario::{Algorithm, Scenario, Waveform};
use integration_tests::{built_fmu, repo_root};

fn record(scenario: &Scenario) -> Recording {
    let mut recording = Recording::default();
    Engine::from_system(&scenario.system(), false)
        .unwrap_or_else(|e| panic!("{e}"))
        .run(&mut [&mut recording])
        .unwrap();
    recording
}

fn load(name: &str) -> Scenario {
    Scenario::load(repo_root().join("scenarios").join(name)).unwrap()
}

/// A scenario in a temporary folder, `FMU(id)` replaced by the built FMU's path.
fn scenario_text(body: &str) -> (tempfile::TempDir, Result<Scenario, String>) {
    let mut text = body.to_string();
    for id in ["waveform", "sum", "pi"] {
        text = text.replace(&format!("FMU({id})"), &built_fmu(id).display().to_string());
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.toml");
    std::fs::write(&path, text).unwrap();
    let s = Scenario::load(&path).map_err(|e| e.to_string());
    (dir, s)
}

fn engine_error(body: &str) -> String {
    let (_dir, s) = scenario_text(body);
    Engine::from_system(&s.unwrap().system(), false)
        .unwrap_err()
        .to_string()
}

#[test]
fn crane_plant_fmu_gives_the_native_plants_signals_bit_for_bit() {
    built_fmu("crane3d");
    built_fmu("pi");
    let native = record(&load("crane_pi.toml"));
    let fmu = record(&load("crane_pi_plant_fmu.toml"));
    assert_eq!(native.rows(), fmu.rows());
    for (a, b) in [
        ("plant.x", "crane.x"),
        ("plant.alpha", "crane.alpha"),
        ("pi_x.u", "pi_x.u"),
        ("plant.ux", "crane.ux"),
    ] {
        let (a_col, b_col) = (native.column(a).unwrap(), fmu.column(b).unwrap());
        let same = a_col
            .iter()
            .zip(&b_col)
            .all(|(x, y)| x.to_bits() == y.to_bits());
        assert!(same, "{a} and {b} differ");
    }
}

#[test]
fn plant_free_system_runs_with_a_component_at_ten_times_the_step() {
    for id in ["pi", "waveform", "sum"] {
        built_fmu(id);
    }
    let s = load("fmu_chain.toml");
    let rec = record(&s);
    let names: Vec<&str> = rec.signals.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "time",
            "ref.x",
            "ref.measured",
            "pi.u",
            "feedforward.y",
            "mix.y"
        ]
    );
    let (t, u, ff, mix) = (
        rec.column("time").unwrap(),
        rec.column("pi.u").unwrap(),
        rec.column("feedforward.y").unwrap(),
        rec.column("mix.y").unwrap(),
    );
    assert_eq!(rec.rows(), 201);
    // The PI steps at rows 0, 10, 20, …: its output holds in between, and it changes.
    for k in 1..200 {
        if k % 10 != 0 {
            assert_eq!(
                u[k].to_bits(),
                u[k - 1].to_bits(),
                "pi.u changed at row {k}"
            );
        }
    }
    assert!(u[60] != u[50] && u[50] != u[40], "the PI integrates");
    // The waveform FMU's output at each row is the waveform at that row's time.
    let pulse = Waveform::Pulse {
        time: 0.5,
        duration: 0.2,
        amplitude: 0.5,
    };
    for k in 0..rec.rows() {
        assert_eq!(ff[k], pulse.value(t[k]), "row {k}");
    }
    // Gauss–Seidel: the sum sees the PI's output of the same step.
    for k in 0..200 {
        assert_eq!(mix[k], u[k] + ff[k], "row {k}");
    }
}

const CHAIN: &str = r#"
name = "chain"
[run]
stop_time = 0.5
step = 0.1
[[fmu]]
name = "w"
path = "FMU(waveform)"
parameters = { kind = 4, time = 0.0, slope = 1.0 }
[[fmu]]
name = "s1"
path = "FMU(sum)"
[[fmu]]
name = "s2"
path = "FMU(sum)"
[[connection]]
from = "s1.y"
to = "s2.a"
[[connection]]
from = "w.y"
to = "s1.a"
"#;

#[test]
fn jacobi_delays_a_feedthrough_chain_by_one_step() {
    let (_dir, s) = scenario_text(CHAIN);
    let mut s = s.unwrap();
    let gs = record(&s);
    s.run.algorithm = Algorithm::Jacobi;
    let jacobi = record(&s);
    let t = gs.column("time").unwrap();
    // The ramp w(t) = t. Gauss–Seidel: s1 then s2 in one step, both give w(t_k) (the last
    // row, where nothing steps, keeps the sums of the step before).
    let n = t.len() - 1;
    assert_eq!(gs.column("w.y").unwrap(), t);
    assert_eq!(gs.column("s2.y").unwrap()[..n], t[..n]);
    // Jacobi, as libcosim: s1 reads w at t_k (a value of the state at t_k), s2 reads s1 of
    // the step before, and every output is transferred (and recorded) when the step ends: the
    // row at t_k holds what the components produced in the step before, s1.y(t_k) = w(t_{k-1})
    // and s2.y(t_k) = s1.y(t_{k-1}).
    let tj = jacobi.column("time").unwrap();
    let (s1, s2) = (
        jacobi.column("s1.y").unwrap(),
        jacobi.column("s2.y").unwrap(),
    );
    assert_eq!((s1[0], s2[0]), (0.0, 0.0));
    for k in 1..tj.len() {
        assert_eq!(s1[k], tj[k - 1], "row {k}");
        assert_eq!(s2[k], s1[k - 1], "row {k}");
    }
}

#[test]
fn unit_mismatch_and_algebraic_loop_are_errors_naming_the_ports() {
    // The waveform's output is dimensionless, the PI's reference in m.
    let e = engine_error(&format!(
        "{CHAIN}[[fmu]]\nname = \"p\"\npath = \"FMU(pi)\"\n[[connection]]\nfrom = \"w.y\"\nto = \"p.r\"\n"
    ));
    assert!(
        e.contains("unit mismatch") && e.contains("w.y") && e.contains("p.r") && e.contains("'m'"),
        "{e}"
    );
    // Two sums feeding each other: y depends directly on a and b.
    let e = engine_error(&format!(
        "{CHAIN}[[connection]]\nfrom = \"s2.y\"\nto = \"s1.b\"\n"
    ));
    assert!(
        e.contains("algebraic loop") && e.contains("s1.y -> s2.a -> s2.y -> s1.b"),
        "{e}"
    );
    // A port that does not exist lists the ones that do.
    let e = engine_error(&format!(
        "{CHAIN}[[connection]]\nfrom = \"s2.z\"\nto = \"s1.b\"\n"
    ));
    assert!(
        e.contains("no output 'z'") && e.contains("(outputs: y)"),
        "{e}"
    );
}
