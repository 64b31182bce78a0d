//! Sweeps as plans: shards plus a merge give the local sweep's `sweep.csv`, a shard killed
//! part-way resumes without redoing a finished run, and bad plans, keys, merges and changed
//! scenarios are one-line errors naming the file and the fix.
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn cosim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cosim"))
        .args(args)
        .output()
        .unwrap()
}

fn ok(args: &[&str]) -> String {
    let o = cosim(args);
    assert!(
        o.status.success(),
        "cosim {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn fails(args: &[&str]) -> String {
    let o = cosim(args);
    assert!(!o.status.success(), "cosim {args:?} should fail");
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
    err
}

/// The crane under open-loop drive: cheap, and its response depends on the swept gain.
fn scenario(dir: &Path, stop_time: f64) -> PathBuf {
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/crane3d.xml");
    let path = dir.join("open_loop.toml");
    std::fs::write(
        &path,
        format!(
            "name = \"open_loop\"\n[run]\nstop_time = {stop_time:?}\nstep = 0.01\n[plant]\n\
             model = \"{}\"\n[[disturbance]]\ntarget = \"plant.ux\"\n\
             signal = {{ kind = \"constant\", value = 0.2 }}\n[[reference]]\nname = \"zero\"\n\
             signal = {{ kind = \"constant\", value = 0.0 }}\n[[metrics]]\nsignal = \"plant.x\"\n\
             reference = \"ref.zero\"\n",
            model.display()
        ),
    )
    .unwrap();
    path
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// sweep.csv without the `wall [s]` column (the last), the one that differs run to run.
fn table(csv: &Path) -> Vec<String> {
    std::fs::read_to_string(csv)
        .unwrap()
        .lines()
        .map(|l| l.rsplit_once(',').unwrap().0.to_string())
        .collect()
}

fn make_plan(dir: &Path, scenario: &Path, runs: usize) -> PathBuf {
    let plan = dir.join("plan.json");
    ok(&[
        "sweep",
        "plan",
        s(scenario),
        "--sample",
        "plant.gain_scale.ux=uniform(0.5,2)",
        "--sample",
        "plant.mass_scale.payload=normal(1,0.1)",
        "--runs",
        &runs.to_string(),
        "--seed",
        "7",
        "--lhs",
        "-o",
        s(&plan),
    ]);
    plan
}

#[test]
fn four_shards_and_a_merge_give_the_local_sweep() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario(dir.path(), 0.5);
    let plan = make_plan(dir.path(), &sc, 11);
    // The local sweep of the same design.
    let local = dir.path().join("local");
    ok(&[
        "sweep",
        s(&sc),
        "--sample",
        "plant.gain_scale.ux=uniform(0.5,2)",
        "--sample",
        "plant.mass_scale.payload=normal(1,0.1)",
        "--runs",
        "11",
        "--seed",
        "7",
        "--lhs",
        "--quiet",
        "--out",
        s(&local),
    ]);
    let mut shards = Vec::new();
    for i in 0..4 {
        let out = dir.path().join(format!("shard-{i}"));
        ok(&[
            "sweep",
            "run",
            s(&plan),
            "--shard",
            &format!("{i}/4"),
            "--jobs",
            "1",
            "--quiet",
            "--out",
            s(&out),
        ]);
        shards.push(out);
    }
    let merged = dir.path().join("merged");
    let mut args = vec!["sweep", "merge"];
    args.extend(shards.iter().map(|p| s(p)));
    args.extend(["-o", s(&merged), "--quiet"]);
    ok(&args);
    let rows = table(&merged.join("sweep.csv"));
    assert_eq!(rows.len(), 1 + 12, "header, nominal and 11 runs");
    assert_eq!(rows, table(&local.join("sweep.csv")));
    for f in ["summary.csv", "summary.md"] {
        assert_eq!(
            std::fs::read(merged.join(f)).unwrap(),
            std::fs::read(local.join(f)).unwrap(),
            "{f}"
        );
    }
    assert!(merged.join("envelope.svg").is_file());
    // Gain and response go together: the largest gain moves the rail furthest.
    let col = rows[0]
        .split(',')
        .position(|h| h == "plant.x final")
        .unwrap();
    let gain = |r: &str| r.split(',').nth(1).unwrap().parse::<f64>().unwrap();
    let x = |r: &str| r.split(',').nth(col).unwrap().parse::<f64>().unwrap();
    let runs: Vec<&String> = rows[2..].iter().collect();
    let hi = runs
        .iter()
        .max_by(|a, b| gain(a).total_cmp(&gain(b)))
        .unwrap();
    let lo = runs
        .iter()
        .min_by(|a, b| gain(a).total_cmp(&gain(b)))
        .unwrap();
    assert!(x(hi) > x(lo), "{hi} / {lo}");
}

/// SIGKILL a shard part-way; run it again: the finished runs are not redone (their
/// result.json, with its start time, is untouched) and the merge is the uninterrupted one.
#[test]
fn a_killed_shard_resumes_without_redoing_finished_runs() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario(dir.path(), 15.0);
    let plan = make_plan(dir.path(), &sc, 23);
    let out = dir.path().join("shard");
    let mut child = Command::new(env!("CARGO_BIN_EXE_cosim"))
        .args([
            "sweep",
            "run",
            s(&plan),
            "--jobs",
            "1",
            "--quiet",
            "--out",
            s(&out),
        ])
        .spawn()
        .unwrap();
    let results = |d: &Path| -> Vec<(PathBuf, Vec<u8>)> {
        let mut v: Vec<(PathBuf, Vec<u8>)> = std::fs::read_dir(d)
            .map(|e| {
                e.filter_map(Result::ok)
                    .map(|e| e.path().join("result.json"))
                    .filter(|p| p.is_file())
                    .map(|p| {
                        let b = std::fs::read(&p).unwrap();
                        (p, b)
                    })
                    .collect()
            })
            .unwrap_or_default();
        v.sort();
        v
    };
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    while results(&out).len() < 3 && std::time::Instant::now() < deadline {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let before = results(&out);
    eprintln!("killed after {} finished runs", before.len());
    assert!(
        before.len() >= 3 && before.len() < 24,
        "{} runs had finished when the shard was killed (want 3 to 23)",
        before.len()
    );
    let o = ok(&["sweep", "run", s(&plan), "--jobs", "2", "--out", s(&out)]);
    assert!(
        o.contains(&format!("({} done before, skipped", before.len())),
        "{o}"
    );
    let after = results(&out);
    assert_eq!(after.len(), 24);
    for (path, bytes) in &before {
        let now = after.iter().find(|(p, _)| p == path).unwrap();
        assert_eq!(&now.1, bytes, "{} was redone", path.display());
    }
    // The same as the plan run in one go.
    let fresh = dir.path().join("fresh");
    ok(&["sweep", "run", s(&plan), "--quiet", "--out", s(&fresh)]);
    let (m1, m2) = (dir.path().join("m1"), dir.path().join("m2"));
    ok(&["sweep", "merge", s(&out), "-o", s(&m1), "--quiet"]);
    ok(&["sweep", "merge", s(&fresh), "-o", s(&m2), "--quiet"]);
    assert_eq!(table(&m1.join("sweep.csv")), table(&m2.join("sweep.csv")));
}

#[test]
fn bad_plans_keys_merges_and_changed_scenarios_name_the_file_and_the_fix() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario(dir.path(), 0.2);
    let plan = make_plan(dir.path(), &sc, 3);

    // A key the scenario does not have: at planning time, with the scenario and the key.
    let err = fails(&[
        "sweep",
        "plan",
        s(&sc),
        "--sample",
        "plant.mass_scale.wagon=uniform(0.5,2)",
        "-o",
        s(&dir.path().join("p2.json")),
    ]);
    assert!(
        err.contains("open_loop.toml") && err.contains("wagon") && err.contains("cart"),
        "{err}"
    );

    // A damaged plan.
    let text = std::fs::read_to_string(&plan).unwrap();
    let corrupt = dir.path().join("corrupt.json");
    std::fs::write(&corrupt, &text[..text.len() / 2]).unwrap();
    let err = fails(&[
        "sweep",
        "run",
        s(&corrupt),
        "--out",
        s(&dir.path().join("x")),
    ]);
    assert!(
        err.contains("corrupt.json") && err.contains("cosim sweep plan"),
        "{err}"
    );
    let edited = dir.path().join("edited.json");
    std::fs::write(&edited, text.replacen("run-1", "run-9", 1)).unwrap();
    let err = fails(&[
        "sweep",
        "run",
        s(&edited),
        "--out",
        s(&dir.path().join("x")),
    ]);
    assert!(err.contains("edited or damaged"), "{err}");

    // A merge that lacks a shard names the runs and the shard.
    let shard0 = dir.path().join("s0");
    ok(&[
        "sweep",
        "run",
        s(&plan),
        "--shard",
        "0/2",
        "--quiet",
        "--out",
        s(&shard0),
    ]);
    let err = fails(&["sweep", "merge", s(&shard0), "-o", s(&dir.path().join("m"))]);
    assert!(
        err.contains("2 of 4 runs have no result")
            && err.contains("run-0")
            && err.contains("--shard 1/2"),
        "{err}"
    );
    // The same shard twice is a duplicate; another plan's shard is foreign.
    let copy = dir.path().join("s0-copy");
    ok(&[
        "sweep",
        "run",
        s(&plan),
        "--shard",
        "0/2",
        "--quiet",
        "--out",
        s(&copy),
    ]);
    let shard1 = dir.path().join("s1");
    ok(&[
        "sweep",
        "run",
        s(&plan),
        "--shard",
        "1/2",
        "--quiet",
        "--out",
        s(&shard1),
    ]);
    let err = fails(&[
        "sweep",
        "merge",
        s(&shard0),
        s(&shard1),
        s(&copy),
        "-o",
        s(&dir.path().join("m")),
    ]);
    assert!(err.contains("twice") && err.contains("s0-copy"), "{err}");
    let other = dir.path().join("other.json");
    ok(&[
        "sweep",
        "plan",
        s(&sc),
        "--set",
        "plant.gain_scale.ux=1,2",
        "-o",
        s(&other),
    ]);
    let foreign = dir.path().join("foreign");
    ok(&["sweep", "run", s(&other), "--quiet", "--out", s(&foreign)]);
    let err = fails(&[
        "sweep",
        "merge",
        s(&shard0),
        s(&shard1),
        s(&foreign),
        "-o",
        s(&dir.path().join("m")),
    ]);
    assert!(
        err.contains("another plan") && err.contains("foreign"),
        "{err}"
    );
    ok(&[
        "sweep",
        "merge",
        s(&shard0),
        s(&shard1),
        "-o",
        s(&dir.path().join("m")),
        "--quiet",
    ]);

    // The scenario changed since the plan.
    let edited_scenario = std::fs::read_to_string(&sc).unwrap().replace("0.2", "0.3");
    std::fs::write(&sc, edited_scenario).unwrap();
    let err = fails(&["sweep", "run", s(&plan), "--out", s(&dir.path().join("y"))]);
    assert!(
        err.contains("plan.json") && err.contains("open_loop.toml") && err.contains("has changed"),
        "{err}"
    );
}

/// An unstable run is a row with its reason; the sweep goes on and succeeds.
#[test]
fn an_unstable_run_is_a_result_not_the_end_of_the_sweep() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario(dir.path(), 1.0);
    let out = dir.path().join("sweep");
    ok(&[
        "sweep",
        s(&sc),
        "--set",
        "plant.gain_scale.ux=1,1e12,2",
        "--quiet",
        "--out",
        s(&out),
    ]);
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().collect();
    assert!(rows[1].contains(",finished,"), "{csv}");
    assert!(
        rows[2].contains(",unstable,") && rows[2].contains("mjWARN_BADQACC"),
        "{csv}"
    );
    assert!(rows[3].contains(",finished,"), "{csv}");
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(summary.contains("| unstable | 1 |"), "{summary}");
}
