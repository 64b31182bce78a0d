//! The library API under `cosim run`: a session stepped in pieces gives the rows of `cosim
//! run` (its `signals.csv`, to the bit); a restored snapshot reruns to the bit, in memory and
//! through bytes into a fresh engine; a system built in code is the TOML scenario's; values are
//! read and set by name; the FMU cache loads each file once.
#![allow(clippy::unwrap_used)]

use cosim_core::engine::{Engine, Recording};
use cosim_core::observer::Columns;
use cosim_core::system::model::System;
use cosim_core::{FmuCache, InstancePool, Session};
use cosim_run::{RunOptions, execute};
use cosim_scenario::{Scenario, SystemBuilder};
use integration_tests::{built_fmu, repo_root};

fn crane_pi() -> Scenario {
    built_fmu("pi");
    let mut s = Scenario::load(repo_root().join("scenarios/crane_pi.toml")).unwrap();
    s.telemetry.enabled = false;
    s
}

fn engine(system: &System) -> Engine {
    Engine::from_system(system, false).unwrap()
}

/// Every value of a run, bit for bit, row-major.
fn bits(rows: &Columns) -> Vec<Vec<u64>> {
    (0..rows.rows())
        .map(|i| rows.columns.iter().map(|c| c[i].to_bits()).collect())
        .collect()
}

fn stepped(system: &System, pieces: &[u64]) -> Columns {
    let mut session = Session::new(engine(system));
    session.record();
    for &n in pieces {
        session.step(n).unwrap();
    }
    session.advance_to(1e9).unwrap();
    assert!(session.at_stop());
    session.finish().unwrap();
    session.rows().unwrap().clone()
}

#[test]
fn a_stepped_session_gives_the_rows_of_cosim_run() {
    let scenario = crane_pi();
    let dir = tempfile::tempdir().unwrap();
    let report = execute(&scenario, &RunOptions::new(dir.path())).unwrap();
    report.outcome.as_ref().unwrap();
    let csv = std::fs::read_to_string(&report.csv).unwrap();
    let from_csv: Vec<Vec<u64>> = csv
        .lines()
        .skip(1)
        .map(|l| {
            l.split(',')
                .map(|v| v.parse::<f64>().unwrap().to_bits())
                .collect()
        })
        .collect();
    let rows = stepped(&scenario.system(), &[1, 7, 250, 3]);
    assert_eq!(rows.rows(), 1001);
    assert_eq!(
        bits(&rows),
        from_csv,
        "a stepped session differs from `cosim run`"
    );
    let names: Vec<String> = csv
        .lines()
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let signals: Vec<String> = rows
        .signals
        .iter()
        .map(|s| {
            if s.unit.is_empty() {
                s.name.clone()
            } else {
                format!("{} [{}]", s.name, s.unit)
            }
        })
        .collect();
    assert_eq!(signals, names);
}

#[test]
fn a_restored_snapshot_reruns_to_the_bit_in_memory_and_from_bytes() {
    let system = crane_pi().system();
    let straight = bits(&stepped(&system, &[]));

    let mut session = Session::new(engine(&system));
    session.record();
    session.step(600).unwrap(); // past the 5 s disturbance: integrator and swing in motion
    let snapshot = session.snapshot().unwrap();
    assert_eq!(snapshot.point(), 600);
    session.step(250).unwrap();
    session.restore(&snapshot).unwrap();
    assert_eq!(session.point(), 600);
    assert_eq!(
        session.rows().unwrap().rows(),
        600,
        "rows after the snapshot are dropped"
    );
    session.advance_to(10.0).unwrap();
    session.finish().unwrap();
    assert_eq!(
        bits(session.rows().unwrap()),
        straight,
        "restored run differs"
    );

    // Through bytes, into an engine that never ran: its rows from the snapshot's point on are
    // the straight run's.
    let bytes = snapshot.to_bytes().unwrap();
    let back = cosim_core::engine::snapshot::Snapshot::from_bytes(&bytes).unwrap();
    assert_eq!(back, snapshot);
    let mut fresh = Session::new(engine(&system));
    fresh.record();
    fresh.start().unwrap();
    fresh.restore(&back).unwrap();
    fresh.advance_to(10.0).unwrap();
    fresh.finish().unwrap();
    assert_eq!(bits(fresh.rows().unwrap())[..], straight[600..]);

    // Bytes of another system are refused with the reason.
    let other = SystemBuilder::new("other", 1.0, 0.01)
        .plant(repo_root().join("models/crane3d.xml"))
        .system()
        .unwrap();
    let mut s = Session::new(engine(&other));
    let e = s.restore(&back).unwrap_err().to_string();
    assert!(e.contains("another system"), "{e}");
    let mut truncated = bytes.clone();
    truncated.truncate(bytes.len() - 3);
    let e = cosim_core::engine::snapshot::Snapshot::from_bytes(&truncated).unwrap_err();
    assert!(e.to_string().contains("truncated"), "{e}");
}

#[test]
fn crane_pi_built_in_code_is_the_toml_scenario() {
    let toml = crane_pi();
    let built = cosim_examples::crane_pi().system().unwrap();
    let mut a = Recording::default();
    engine(&toml.system()).run(&mut [&mut a]).unwrap();
    let mut b = Recording::default();
    engine(&built).run(&mut [&mut b]).unwrap();
    assert_eq!(a.signals, b.signals);
    assert!(
        a.data
            .iter()
            .zip(&b.data)
            .all(|(p, q)| p.to_bits() == q.to_bits())
            && a.data.len() == b.data.len(),
        "the built system's rows differ from the TOML one's"
    );

    // The builder's checks are the scenario file's, with its messages.
    let e = SystemBuilder::new("bad name!", 1.0, 0.01)
        .build()
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("bad name! (built in code)") && e.contains("key 'name'"),
        "{e}"
    );
    let e = SystemBuilder::new("x", 1.0, 0.01)
        .parameter("nobody", "Kp", 1.0)
        .build()
        .unwrap_err()
        .to_string();
    assert!(e.contains("nobody.parameters.Kp"), "{e}");
}

#[test]
fn values_are_read_set_and_held_by_name() {
    let system = crane_pi().system();
    let mut session = Session::new(engine(&system));
    session.record();
    session.step(100).unwrap();
    let x = session.get("plant.x").unwrap();
    let bus_x = session.engine().bus()[session
        .engine()
        .signals()
        .iter()
        .position(|s| s.name == "plant.x")
        .unwrap()];
    assert_eq!(x.to_bits(), bus_x.to_bits());
    // A parameter is read through the FMU.
    assert_eq!(session.get("pi_x.Kp").unwrap(), 25.32);
    // A connected input cannot be set, only held; held, the controller sees zero error.
    let e = session.set("pi_x.y", 0.0).unwrap_err().to_string();
    assert!(e.contains("fed by a connection"), "{e}");
    let r = session.get("ref.x").unwrap();
    session.override_input("pi_x.y", r).unwrap();
    session.step(1).unwrap();
    let u_held = session.get("pi_x.u").unwrap();
    session.step(1).unwrap();
    // With zero error the PI's output holds (its integrator does not move).
    assert_eq!(session.get("pi_x.u").unwrap(), u_held);
    session.release("pi_x.y").unwrap();
    let e = session.release("pi_x.y").unwrap_err().to_string();
    assert!(e.contains("not held"), "{e}");
    // Outputs and unknown names are refused with what there is.
    let e = session.set("plant.x", 1.0).unwrap_err().to_string();
    assert!(e.contains("only inputs and tunable parameters"), "{e}");
    let e = session.get("nowhere.y").unwrap_err().to_string();
    assert!(e.contains("plant.x") && e.contains("pi_x"), "{e}");
    session.finish().unwrap();
    assert!(session.step(1).is_err(), "a finished session steps no more");
}

/// One run of `system` from the pool's instances, which go back to it after the run.
fn pooled_run(system: &System, cache: &FmuCache, pool: &InstancePool) -> Vec<u64> {
    let mut r = Recording::default();
    let mut engine = Engine::from_system_reusing(system, cache, pool).unwrap();
    engine.run(&mut [&mut r]).unwrap();
    for (fmu, instance) in engine.into_fmu_instances() {
        pool.put(&fmu, instance);
    }
    r.data.iter().map(|v| v.to_bits()).collect()
}

#[test]
fn an_instance_reset_through_fmi2reset_reruns_to_the_bit_and_a_refused_fmu_runs_fresh() {
    let system = crane_pi().system();
    let (cache, pool) = (FmuCache::new(), InstancePool::new());
    let first = pooled_run(&system, &cache, &pool);
    assert_eq!(pool.idle(), 1, "the PI's instance waits for the next run");
    // The next runs take it (reset) and give it back: the same rows, to the bit.
    for _ in 0..2 {
        assert_eq!(pooled_run(&system, &cache, &pool), first);
        assert_eq!(pool.idle(), 1);
    }
    assert!(pool.fallbacks().is_empty(), "{:?}", pool.fallbacks());
    // An FMU refused (its reset failed once) is instantiated fresh: same rows, none kept, and
    // the pool names it.
    let pi = repo_root().join("target/fmu/pi.fmu");
    pool.refuse(&pi, "fmi2Reset failed (test)");
    assert_eq!(pool.idle(), 0);
    assert_eq!(pooled_run(&system, &cache, &pool), first);
    assert_eq!(pool.idle(), 0);
    let notes = pool.fallbacks();
    assert_eq!(notes.len(), 1);
    assert!(
        notes[0].contains("pi.fmu") && notes[0].contains("fmi2Reset failed"),
        "{notes:?}"
    );
}

#[test]
fn the_fmu_cache_loads_each_file_once_and_changes_nothing() {
    let system = crane_pi().system();
    let cache = FmuCache::new();
    let mut runs = Vec::new();
    for _ in 0..3 {
        let mut r = Recording::default();
        Engine::from_system_cached(&system, false, &cache)
            .unwrap()
            .run(&mut [&mut r])
            .unwrap();
        runs.push(r.data.iter().map(|v| v.to_bits()).collect::<Vec<_>>());
    }
    assert_eq!(cache.len(), 1);
    // One load: the cache hands out the FMU it holds (the scenario's spelling of the path,
    // `scenarios/../target/fmu/pi.fmu`, and this one are one file), not a fresh copy each time.
    let pi = repo_root().join("target/fmu/pi.fmu");
    assert!(std::sync::Arc::ptr_eq(
        &cache.get(&pi).unwrap(),
        &cache.get(&pi).unwrap()
    ));
    assert_eq!(
        cache.len(),
        1,
        "the two spellings of one path are one entry"
    );
    // A fresh cache loads its own.
    assert!(!std::sync::Arc::ptr_eq(
        &cache.get(&pi).unwrap(),
        &FmuCache::new().get(&pi).unwrap()
    ));
    let mut plain = Recording::default();
    engine(&system).run(&mut [&mut plain]).unwrap();
    let plain: Vec<u64> = plain.data.iter().map(|v| v.to_bits()).collect();
    assert!(runs.iter().all(|r| *r == plain));
}
