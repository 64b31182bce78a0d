//! Recording that survives interruptions: `cosim run` streams `signals.csv` while it runs;
//! SIGINT and SIGTERM stop it at the next communication point with the CSV, the metrics of what
//! ran and `run.json` (state `interrupted`) written and exit status 130 or 143; after a SIGKILL
//! the CSV is valid up to the last flushed row. The runs are paced (`--realtime 1`) with a stop
//! time no run reaches (1e300 s, past the output-size check: `--no-size-check`), so only the
//! signal ends them.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .and_then(Path::parent)
        .unwrap()
        .to_path_buf()
}

fn fmu_built(id: &str) {
    let fmu = repo().join("target/fmu").join(format!("{id}.fmu"));
    assert!(fmu.is_file(), "{} missing: run `cargo fmu`", fmu.display());
}

/// `cosim run SCENARIO` paced at real time, forever, into `out`.
fn spawn_endless(scenario: &str, out: &Path) -> Child {
    Command::new(env!("CARGO_BIN_EXE_cosim"))
        .arg("run")
        .arg(repo().join("scenarios").join(scenario))
        .args(["--no-telemetry", "--quiet", "--realtime", "1"])
        .args(["--stop-time", "1e300", "--no-size-check", "--out"])
        .arg(out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Complete lines of the file (a last line without its newline is not counted).
fn complete_lines(path: &Path) -> usize {
    std::fs::read(path)
        .map(|b| b.iter().filter(|&&c| c == b'\n').count())
        .unwrap_or(0)
}

/// Waits until the CSV holds `rows` data rows: the run is going and streaming.
fn wait_for_rows(child: &mut Child, csv: &Path, rows: usize) {
    let deadline = Instant::now() + Duration::from_secs(60);
    while complete_lines(csv) < 1 + rows {
        if let Some(status) = child.try_wait().unwrap() {
            panic!(
                "cosim ended early ({status}) with {} lines",
                complete_lines(csv)
            );
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            panic!("no {rows} rows in {} after 60 s", csv.display());
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn send(signal: &str, child: &Child) {
    let ok = Command::new("kill")
        .args(["-s", signal, &child.id().to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok, "kill -s {signal} failed");
}

fn wait_at_most(child: &mut Child, limit: Duration) -> ExitStatus {
    let deadline = Instant::now() + limit;
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            panic!("cosim did not stop within {limit:?} of the signal");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Reads the CSV strictly: the header's columns, then every line complete (the file ends with
/// a newline), with as many fields as the header, each a number.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(
        text.ends_with('\n'),
        "the last line of {} is cut",
        path.display()
    );
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let rows: Vec<Vec<f64>> = lines
        .enumerate()
        .map(|(i, line)| {
            let row: Vec<f64> = line
                .split(',')
                .map(|v| {
                    v.parse()
                        .unwrap_or_else(|e| panic!("line {}: {v:?}: {e}", i + 2))
                })
                .collect();
            assert_eq!(row.len(), header.len(), "line {}: {line}", i + 2);
            row
        })
        .collect();
    (header, rows)
}

fn read_json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The header as `run.json` describes the signals.
fn header_of(run: &serde_json::Value) -> Vec<String> {
    run["signals"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| {
            format!(
                "{} [{}]",
                s["name"].as_str().unwrap(),
                s["unit"].as_str().unwrap()
            )
        })
        .collect()
}

fn interrupted_run_writes_its_results(signal: &str, status: i32) {
    fmu_built("pi");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let csv = out.join("signals.csv");
    let mut child = spawn_endless("crane_pi.toml", &out);
    // 10 ms steps at real time: 100 rows is a second of the run, already on disk.
    wait_for_rows(&mut child, &csv, 100);
    send(signal, &child);
    let exit = wait_at_most(&mut child, Duration::from_secs(30));
    let mut stderr = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut stderr).unwrap();
    assert_eq!(exit.code(), Some(status), "{exit}: {stderr}");
    assert!(
        stderr.contains(&format!("interrupted by {signal}")),
        "{stderr}"
    );

    let run = read_json(&out.join("run.json"));
    let (header, rows) = read_csv(&csv);
    assert_eq!(header, header_of(&run));
    assert!(rows.len() > 100, "{} rows", rows.len());
    let outcome = &run["outcome"];
    assert_eq!(outcome["state"], "interrupted", "{outcome}");
    assert_eq!(outcome["signal"], signal, "{outcome}");
    assert_eq!(outcome["rows"], rows.len(), "{outcome}");
    // The rows are the communication points 0, h, 2h, … up to where it stopped.
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(row[0], k as f64 * 0.01, "row {k}");
    }
    // The metrics of what ran: the measured signal's final value is the last row's.
    let metrics = run["metrics"].as_array().unwrap();
    assert_eq!(metrics.len(), 1, "{metrics:?}");
    let x = header.iter().position(|h| h == "plant.x [m]").unwrap();
    assert_eq!(metrics[0]["signal"], "plant.x");
    // (serde_json's default float parsing may be an ulp off.)
    let (final_value, last_x) = (
        metrics[0]["final_value"].as_f64().unwrap(),
        rows.last().unwrap()[x],
    );
    assert!(
        (final_value - last_x).abs() <= 4.0 * f64::EPSILON * last_x.abs(),
        "final value {final_value}, last row {last_x}"
    );
    assert!(metrics[0]["iae"].as_f64().unwrap() > 0.0);
    assert!(std::fs::metadata(out.join("plot.svg")).unwrap().len() > 1000);
}

#[test]
fn sigint_stops_the_run_with_its_results_and_status_130() {
    interrupted_run_writes_its_results("SIGINT", 130);
}

#[test]
fn sigterm_stops_the_run_with_its_results_and_status_143() {
    interrupted_run_writes_its_results("SIGTERM", 143);
}

/// SIGKILL cannot be handled: what was flushed before it must be a valid CSV. NeuroArm at 1 ms
/// steps writes several blocks before the kill.
#[test]
fn sigkill_leaves_a_valid_csv_up_to_the_last_flushed_row() {
    for id in ["pid", "computed_torque"] {
        fmu_built(id);
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let csv = out.join("signals.csv");
    let mut child = spawn_endless("neuroarm_pid.toml", &out);
    wait_for_rows(&mut child, &csv, 1200);
    child.kill().unwrap();
    let exit = child.wait().unwrap();
    assert_eq!(exit.code(), None, "killed by a signal: {exit}");

    // run.json was written when the run started; it still says so.
    let run = read_json(&out.join("run.json"));
    assert_eq!(run["outcome"]["state"], "running");
    let (header, rows) = read_csv(&csv);
    assert_eq!(header, header_of(&run));
    assert!(rows.len() >= 1200, "{} rows", rows.len());
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(row[0], k as f64 * 0.001, "row {k}");
    }
}

/// A stop time that is not a number is refused, naming the key.
#[test]
fn non_finite_stop_time_is_refused_naming_the_key() {
    let scenario = repo().join("scenarios/crane_pi.toml");
    for args in [["--stop-time", "inf"], ["--set", "run.stop_time=nan"]] {
        let out = Command::new(env!("CARGO_BIN_EXE_cosim"))
            .arg("run")
            .arg(&scenario)
            .args(["--no-telemetry", "--quiet", "--out", "/nonexistent/never"])
            .args(args)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(
            stderr.starts_with("cosim: error: ") && stderr.contains("run.stop_time"),
            "{args:?}: {stderr}"
        );
    }
}
