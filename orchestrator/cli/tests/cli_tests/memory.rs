//! Peak memory of `cosim run` does not depend on the run's length: the NeuroArm scenario
//! (1 ms steps, 19 signals) over 20 s and over ten times longer peaks at about the same RSS.
//! (Holding every row in memory, as cosim did before streaming, costs about 0.3 MB per
//! simulated second here: 23 MB at 20 s, 660 MB at 2000 s.)
//!
//! The peak is the child's `ru_maxrss` from `wait4`. The long run's length is
//! `COSIM_RSS_STOP_TIME` (default 200 s); the measurement the README quotes is
//! `COSIM_RSS_STOP_TIME=2000 cargo nextest run --cargo-profile release -p cosim -E
//! 'test(peak_memory_does_not_grow_with_the_run)' --no-capture`.
//!
//! The same holds for `cosim sweep` over the number of runs: the plan streams from its design
//! and its file, results stream to disk, one folder per run, and the merge spills the metric
//! values to a file, holding one column at a time for the percentiles. The large sweep's size is
//! `COSIM_RSS_SWEEP_RUNS` (default 10 000, against 1 000); the README's figures are printed by
//! `cargo nextest run --cargo-profile release -p cosim -E
//! 'test(peak_memory_of_a_sweep_does_not_grow_with_its_runs)' --no-capture`.
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .and_then(Path::parent)
        .unwrap()
        .to_path_buf()
}

/// Runs the NeuroArm scenario for `stop_time` s; returns the child's peak RSS in KiB.
fn peak_rss_kib(stop_time: f64, out: &Path) -> i64 {
    let mut c = Command::new(env!("CARGO_BIN_EXE_cosim"));
    c.arg("run")
        .arg(repo().join("scenarios/neuroarm_pid.toml"))
        .args(["--no-telemetry", "--quiet", "--set"])
        .arg(format!("run.stop_time={stop_time:?}"))
        .arg("--out")
        .arg(out);
    peak_rss_of(c)
}

/// Runs the command; returns the child's peak RSS in KiB.
fn peak_rss_of(command: Command) -> i64 {
    reap(spawn(command))
}

fn spawn(mut command: Command) -> std::process::Child {
    command.stdout(Stdio::null()).spawn().unwrap()
}

/// Waits for the child; returns its peak RSS in KiB.
// The child is reaped by `wait4`, which std's `Child::wait` cannot replace: it gives the usage.
#[allow(clippy::zombie_processes)]
fn reap(child: std::process::Child) -> i64 {
    let pid = libc::pid_t::try_from(child.id()).unwrap();
    let mut status = 0;
    // SAFETY: an all-zero `rusage` is a valid value of the plain C struct.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: `pid` is our child, not yet waited for; the pointers are to live locals.
    let waited = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
    assert_eq!(waited, pid, "wait4: {}", std::io::Error::last_os_error());
    assert!(
        libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0,
        "cosim failed (status {status:#x})"
    );
    usage.ru_maxrss
}

/// The running child's `THP_enabled` (1 while the kernel may give it transparent huge pages),
/// once it reads 0 or after 2 s.
fn thp_enabled_of(child: &std::process::Child) -> Option<u32> {
    let status = format!("/proc/{}/status", child.id());
    let mut seen = None;
    for _ in 0..200 {
        seen = std::fs::read_to_string(&status).ok().and_then(|s| {
            s.lines()
                .find_map(|l| l.strip_prefix("THP_enabled:"))
                .and_then(|v| v.trim().parse().ok())
        });
        if seen == Some(0) {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    seen
}

#[test]
fn peak_memory_does_not_grow_with_the_run() {
    for id in ["pid", "computed_torque"] {
        let fmu = repo().join("target/fmu").join(format!("{id}.fmu"));
        assert!(fmu.is_file(), "{} missing: run `cargo fmu`", fmu.display());
    }
    let long: f64 = std::env::var("COSIM_RSS_STOP_TIME")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(200.0);
    let dir = tempfile::tempdir().unwrap();
    let short_kib = peak_rss_kib(20.0, &dir.path().join("short"));
    let long_kib = peak_rss_kib(long, &dir.path().join("long"));
    let rows = std::fs::read(dir.path().join("long/signals.csv"))
        .unwrap()
        .iter()
        .filter(|&&c| c == b'\n')
        .count();
    assert_eq!(
        rows,
        2 + (long * 1000.0).round() as usize,
        "the header and the rows t = 0, 1 ms, …, stop time"
    );
    println!(
        "peak RSS of `cosim run scenarios/neuroarm_pid.toml`: {:.1} MB at 20 s, {:.1} MB at {long} s",
        short_kib as f64 / 1024.0,
        long_kib as f64 / 1024.0
    );
    // A behavioural bound: 1.5 × the short run's peak plus 4 MB of slack. Ten times the rows
    // in memory would be some 60 MB more.
    assert!(
        (long_kib as f64) < 1.5 * short_kib as f64 + 4096.0,
        "peak RSS {long_kib} KiB at {long} s vs {short_kib} KiB at 20 s"
    );
}

/// Peak RSS of a `cosim sweep` of `runs` short crane runs (each 5 communication steps), and
/// whether the kernel could give the sweep transparent huge pages ([`thp_enabled_of`]).
fn sweep_peak_rss_kib(runs: usize, dir: &Path) -> (i64, Option<u32>) {
    let mut c = Command::new(env!("CARGO_BIN_EXE_cosim"));
    c.arg("sweep")
        .arg(repo().join("scenarios/crane_pi.toml"))
        .args(["--set", "run.stop_time=0.05", "--sample"])
        .arg("plant.gain_scale.ux=uniform(0.5,2)")
        .args([
            "--runs",
            &runs.to_string(),
            "--summary-only",
            "--quiet",
            "--out",
        ])
        .arg(dir);
    let child = spawn(c);
    let thp = thp_enabled_of(&child);
    (reap(child), thp)
}

/// The small sweep's runs; the large one has 10 000 (the size; about 40 s of a debug
/// build on two cores), or `COSIM_RSS_SWEEP_RUNS`.
const FEW: usize = 1000;

#[test]
fn peak_memory_of_a_sweep_does_not_grow_with_its_runs() {
    let many: usize = std::env::var("COSIM_RSS_SWEEP_RUNS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(10_000);
    let dir = tempfile::tempdir().unwrap();
    let (few_kib, few_thp) = sweep_peak_rss_kib(FEW, &dir.path().join("few"));
    let (many_kib, _) = sweep_peak_rss_kib(many, &dir.path().join("many"));
    // What keeps the peak flat on kernels whose huge pages are `always` (below), checked on
    // every kernel: where it is `madvise`, the peak stays flat without it.
    assert_eq!(
        few_thp,
        Some(0),
        "`cosim sweep` leaves transparent huge pages on for itself \
         (allocator::prepare_for_many_runs)"
    );
    let rows = std::fs::read_to_string(dir.path().join("many/sweep.csv"))
        .unwrap()
        .lines()
        .filter(|l| l.contains(",finished,"))
        .count();
    assert_eq!(rows, many + 1, "every run and the nominal one finished");
    // The kernel's huge-page policy decides how much of a fragmented heap is resident (see
    // `cosim_study::allocator`): named, so that a failure says which machine it was.
    let thp = std::fs::read_to_string("/sys/kernel/mm/transparent_hugepage/enabled")
        .unwrap_or_else(|_| "unknown".into());
    println!(
        "peak RSS of `cosim sweep` (crane_pi, 0.05 s runs): {:.1} MB at {FEW} runs, {:.1} MB at \
         {many} runs (transparent huge pages: {})",
        few_kib as f64 / 1024.0,
        many_kib as f64 / 1024.0,
        thp.trim()
    );
    // Nothing is held per run but, for the percentiles, one column of 8-byte values: measured
    // with the release build, 18.1 MB at 1 000 runs and 18.5 MB at 10 000 (2026-12-15), 17.7 and
    // 17.5 MB (2026-12-22, THP `madvise`). Holding the plan and
    // the merge's values in memory, as the sweep did before, grew by 0.7 kB per run (24.8 MB at
    // 10 000), so 9 000 more runs would add some 6 MB: three times what this bound allows (which
    // leaves room for the 0.5 MB this test measures in a debug build, 26.3 vs 26.8 MB, and the
    // 0.3 to 0.6 MB the allocator's peak varies by between processes). With huge pages `always`
    // and no `allocator::prepare_for_many_runs`, the heap's holes grow resident with the sweep's
    // length: 45.0 MB at 1 000 runs, 50.3 MB at 10 000 (73 MB seen on another machine).
    assert!(
        many_kib < few_kib + 2048,
        "peak RSS {many_kib} KiB at {many} runs vs {few_kib} KiB at {FEW}"
    );
}
