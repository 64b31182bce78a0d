//! `cosim watch` follows a `cosim run` over Zenoh on loopback, from its metadata to "finished".
#![allow(clippy::unwrap_used)]

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Command, Stdio};

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

#[test]
fn watch_prints_selected_signals_until_the_run_finishes() {
    let dir = tempfile::tempdir().unwrap();
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/crane3d.xml");
    let scenario = dir.path().join("w.toml");
    std::fs::write(
        &scenario,
        format!(
            "name = \"watched\"\n[run]\nstop_time = 2.0\nstep = 0.01\n[plant]\nmodel = \"{}\"\n\
             [[disturbance]]\ntarget = \"plant.ux\"\nsignal = {{ kind = \"constant\", value = 0.5 }}\n",
            model.display()
        ),
    )
    .unwrap();
    let port = free_port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    // The watcher listens; the run connects to it and waits for the subscriber.
    let mut watch = Command::new(env!("CARGO_BIN_EXE_cosim"))
        .args([
            "watch",
            "watched",
            "--listen",
            &endpoint,
            "--signals",
            "plant.x,plant.ux",
            "--every",
            "50",
            "--timeout",
            "30",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let run = Command::new(env!("CARGO_BIN_EXE_cosim"))
        .args([
            "run",
            scenario.to_str().unwrap(),
            "--quiet",
            "--out",
            dir.path().join("out").to_str().unwrap(),
        ])
        .args([
            "--listen",
            "tcp/127.0.0.1:0",
            "--connect",
            &endpoint,
            "--wait-for-subscriber",
            "20",
            "--realtime",
            "4",
        ])
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let status = watch.wait().unwrap();
    let stdout: Vec<String> = BufReader::new(watch.stdout.take().unwrap())
        .lines()
        .map(Result::unwrap)
        .collect();
    let stderr: String = BufReader::new(watch.stderr.take().unwrap())
        .lines()
        .map(Result::unwrap)
        .collect::<Vec<_>>()
        .join("\n");
    assert!(status.success(), "watch failed: {stderr}");
    assert_eq!(
        stdout[0].split_whitespace().collect::<Vec<_>>(),
        ["time", "[s]", "plant.x", "[m]", "plant.ux", "[1]"]
    );
    assert!(stderr.contains("is finished"), "{stderr}");
    // Frames every 50 steps of a 200-step run: rows at steps 0, 50, 100, 150, 200, most of
    // them seen (the first ones may pass before the metadata arrives).
    let rows: Vec<Vec<f64>> = stdout[1..]
        .iter()
        .map(|l| l.split_whitespace().map(|v| v.parse().unwrap()).collect())
        .collect();
    assert!(rows.len() >= 3, "{stdout:?}");
    let last = rows.last().unwrap();
    assert!(
        (last[0] - 2.0).abs() < 1e-9 && (last[2] - 0.5).abs() < 1e-12,
        "{last:?}"
    );
    assert!(
        last[1] > 0.01,
        "a constant 0.5 PWM input moves the rail: x = {}",
        last[1]
    );
}
