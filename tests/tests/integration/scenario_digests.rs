//! The seven paper scenarios give bit-identical `signals.csv` files: same header, same rows,
//! same value formatting (shortest round trip). The SHA-256 digests below were taken from
//! `cosim run scenarios/<name>.toml --no-telemetry` before results were streamed to disk (when
//! the CSV was written from memory at the end); any change to the loop's arithmetic, the bus
//! layout or the number formatting shows here. (beam_fopd's digest was retaken when its
//! controller moved to the tip sensor, the one the paper's G(s) describes.) The runs go through `runner::execute`, the code
//! of `cosim run`, in parallel threads. Each run's streamed metrics (two passes over a spill
//! file) are also checked against `compute_metrics` on the same run held in memory.
#![allow(clippy::unwrap_used)]

use cosim_core::engine::{Engine, Recording};
use cosim_run::{RunOptions, compute_metrics, execute};
use cosim_scenario::Scenario;
use integration_tests::{built_fmu, repo_root};
use sha2::{Digest, Sha256};

const DIGESTS: [(&str, &str); 7] = [
    (
        "beam_fopd",
        "627d648669c6c0ae56ec5101cb63d3e0af5d76238c75e0f728f508a116bef01e",
    ),
    (
        "beam_free",
        "88d826fa3a1fb67fdfa19f20e5b4cf2529b821298aa33a0661fd86079edf32bf",
    ),
    (
        "beam_pd",
        "7270d0b84ecb7f105c0a5172d16094d3c42f8effd700e74dcc84eebe3d47abcf",
    ),
    (
        "crane_fopi",
        "a8488e7e1dba29b79b63205da0f844f822e253a94f39e31b04bcc626f08a684e",
    ),
    (
        "crane_pi",
        "ff32ff3bd1dcffc980465276eaeb463b472792b055376c03fc1cfb47084e6a5f",
    ),
    (
        "neuroarm_pid",
        "62c45e6569db7cce3d25f10c3b5bf1c40d95c46547ca93b5d3a95d993d879e8f",
    ),
    (
        "neuroarm_pid_fast",
        "8f3efb40059a9022353c6e34fa2b5f67bb69846ca434dff43f8f772e944bc475",
    ),
];

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// Runs one scenario as `cosim run` does; returns the digest of its CSV. Also checks its
/// streamed metrics against the in-memory computation.
fn run(name: &str) -> String {
    let mut scenario =
        Scenario::load(repo_root().join("scenarios").join(format!("{name}.toml"))).unwrap();
    scenario.telemetry.enabled = false;
    let dir = tempfile::tempdir().unwrap();
    let report = execute(&scenario, &RunOptions::new(dir.path())).unwrap();
    report.outcome.as_ref().unwrap();
    let digest = hex(&Sha256::digest(std::fs::read(&report.csv).unwrap()));

    let mut recording = Recording::default();
    Engine::from_system(&scenario.system(), false)
        .unwrap()
        .run(&mut [&mut recording])
        .unwrap();
    assert_eq!(report.rows as usize, recording.rows(), "{name}");
    assert_eq!(
        report.metrics,
        compute_metrics(&scenario, &recording),
        "{name}: streamed metrics differ from the in-memory ones"
    );
    digest
}

#[test]
fn paper_scenarios_give_bit_identical_csv() {
    for id in ["pi", "fopi", "pid", "computed_torque", "pd", "fopd"] {
        built_fmu(id);
    }
    let threads = std::thread::available_parallelism().map_or(2, |n| n.get());
    let next = std::sync::atomic::AtomicUsize::new(0);
    let got: Vec<std::sync::Mutex<Option<String>>> = DIGESTS
        .iter()
        .map(|_| std::sync::Mutex::new(None))
        .collect();
    std::thread::scope(|s| {
        for _ in 0..threads.min(DIGESTS.len()) {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some((name, _)) = DIGESTS.get(i) else {
                        break;
                    };
                    *got[i].lock().unwrap() = Some(run(name));
                }
            });
        }
    });
    let mismatches: Vec<String> = DIGESTS
        .iter()
        .zip(got)
        .filter_map(|((name, want), got)| {
            let got = got.into_inner().unwrap().unwrap();
            (got != *want).then(|| format!("{name}: {got} (expected {want})"))
        })
        .collect();
    assert!(
        mismatches.is_empty(),
        "signals.csv changed:\n{}",
        mismatches.join("\n")
    );
}
