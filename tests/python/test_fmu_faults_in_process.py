"""An FMU that misbehaves in fmi2DoStep at t = 1 s, hosted in-process (`host = "local"`, the
default), run by `cosim run` as a one-FMU TOML system (misbehaving_fmus.py):

- a crash (segfault, abort, exit) takes cosim down with it, but signals.csv is a valid CSV of the
  rows flushed before it: the writer writes at least every 100 ms of wall time, so with the FMU
  waiting `delay` = 1 s before its fault every row before t = 1 s is in the file;
- a hang ends on SIGTERM a few seconds later (the watchdog, 2 s after the signal), with every row
  before t = 1 s in signals.csv and run.json saying `interrupted` and why; a second signal ends
  the process at once;
- a hang without a signal ends after --call-timeout, run.json saying `fmu-hung` and naming the
  component, the call, the time and the option;
- a full disk (ENOSPC: signals.csv is /dev/full) ends the run with the error and the fix;
- a file-size limit (`ulimit -f`, what an unprivileged test can set; a small tmpfs needs mount
  rights) ends the run cleanly with signals.csv whole up to its last row (cosim ignores
  SIGXFSZ, so the write fails with EFBIG, handled as a full disk's ENOSPC is);
- a run that would not fit on the disk is refused before it starts."""
from __future__ import annotations

import csv
import json
import resource
import signal
import subprocess
import time
from pathlib import Path

import pytest

from misbehaving_fmus import FAULTS

H = 0.01
#: Rows before the step from t = 1 s: t = 0, 0.01, ..., 0.99.
ROWS_BEFORE_THE_FAULT = 100


def scenario(tmp_path: Path, fmu: Path, fault: str, *, stop_time=2.0, delay=0.0,
             hosting: str = "") -> Path:
    """The one-FMU system; `hosting` adds keys to its [[fmu]] table (host, call_timeout, …)."""
    path = tmp_path / "misbehave.toml"
    path.write_text(f"""
name = "misbehave"
[run]
stop_time = {stop_time}
step = {H}
[[fmu]]
name = "bad"
path = "{fmu}"
parameters = {{ fault = {FAULTS[fault]}, delay = {delay} }}
{hosting}
""")
    return path


def start(cosim_bin, toml: Path, out: Path, *extra, **kwargs) -> subprocess.Popen:
    return subprocess.Popen([str(cosim_bin), "run", str(toml), "--out", str(out), "--no-telemetry",
                             "--quiet", *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kwargs)


def csv_rows(path: Path) -> list[list[float]]:
    """The rows of a signals.csv, checked whole: it ends with a line end, every row has the
    header's columns, the times are the communication points 0, h, 2h, ... and the FMU's y is
    the time of its row (its output at the end of the step before)."""
    text = path.read_text()
    assert text.endswith("\n"), f"the last line is cut: {text[-80:]!r}"
    lines = list(csv.reader(text.splitlines()))
    assert lines[0] == ["time [s]", "bad.y [s]"]
    rows = [[float(v) for v in line] for line in lines[1:]]
    for k, (t, y) in enumerate(rows):
        assert t == pytest.approx(k * H, abs=1e-12)
        assert y == pytest.approx(t, abs=1e-12)
    return rows


def run_json(out: Path) -> dict:
    return json.loads((out / "run.json").read_text())


def test_without_a_fault_the_run_ends_normally(misbehaving_fmu, cosim_bin, tmp_path):
    out = tmp_path / "out"
    p = start(cosim_bin, scenario(tmp_path, misbehaving_fmu, "none"), out)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 0, err
    assert len(csv_rows(out / "signals.csv")) == 201
    assert run_json(out)["outcome"]["state"] == "finished"


@pytest.mark.parametrize("fault,status", [("segfault", -signal.SIGSEGV),
                                          ("abort", -signal.SIGABRT),
                                          ("exit", 3)])
def test_a_crash_leaves_a_valid_csv_of_the_rows_flushed_before_it(misbehaving_fmu, cosim_bin,
                                                                   tmp_path, fault, status):
    out = tmp_path / "out"
    p = start(cosim_bin, scenario(tmp_path, misbehaving_fmu, fault, delay=1.0), out)
    _, err = p.communicate(timeout=120)
    assert p.returncode == status, err
    # The 100 rows were pushed within milliseconds, then the FMU waited 1 s before its fault:
    # ten flush intervals, so every one of them reached the file (before: none did, the block
    # went to the writer only at 1024 rows or at the next row after 0.5 s).
    assert len(csv_rows(out / "signals.csv")) == ROWS_BEFORE_THE_FAULT
    # In-process, nothing is left to say how the run ended.
    assert run_json(out)["outcome"]["state"] == "running"


def wait_for_rows(path: Path, rows: int, p: subprocess.Popen) -> None:
    """Waits until `path` holds `rows` rows: the writer writes them while the loop is blocked."""
    deadline = time.monotonic() + 60
    while not path.exists() or path.read_text().count("\n") < 1 + rows:
        assert p.poll() is None, p.communicate()
        assert time.monotonic() < deadline, "the rows before the hang never reached the file"
        time.sleep(0.05)


def test_a_hang_ends_on_sigterm_with_complete_rows(misbehaving_fmu, cosim_bin, tmp_path):
    out = tmp_path / "out"
    p = start(cosim_bin, scenario(tmp_path, misbehaving_fmu, "hang"), out)
    try:
        wait_for_rows(out / "signals.csv", ROWS_BEFORE_THE_FAULT, p)
        assert run_json(out)["outcome"]["state"] == "running"
        sent = time.monotonic()
        p.send_signal(signal.SIGTERM)
        _, err = p.communicate(timeout=60)
        print(f"ended {time.monotonic() - sent:.2f} s after SIGTERM")
    finally:
        p.kill()
    assert p.returncode == 128 + signal.SIGTERM, err
    assert len(csv_rows(out / "signals.csv")) == ROWS_BEFORE_THE_FAULT
    outcome = run_json(out)["outcome"]
    assert outcome["state"] == "interrupted"
    assert outcome["signal"] == "SIGTERM"
    assert outcome["rows"] == ROWS_BEFORE_THE_FAULT
    for words in ["blocked", "stepping from t = 1 s", "100 rows up to t = 0.99 s"]:
        assert words in outcome["error"], outcome["error"]
    assert outcome["error"] in err


def test_a_second_signal_ends_a_blocked_run_at_once(misbehaving_fmu, cosim_bin, tmp_path):
    out = tmp_path / "out"
    p = start(cosim_bin, scenario(tmp_path, misbehaving_fmu, "hang"), out)
    try:
        wait_for_rows(out / "signals.csv", ROWS_BEFORE_THE_FAULT, p)
        p.send_signal(signal.SIGINT)
        # Two signals sent at once may arrive as one: the second goes once cosim said that the
        # first one arrived and the run is blocked.
        notice = p.stderr.readline()
        assert "SIGINT: the run has not stopped" in notice and "second signal" in notice, notice
        p.send_signal(signal.SIGINT)
        p.communicate(timeout=60)
    finally:
        p.kill()
    assert p.returncode == 128 + signal.SIGINT
    # Ended by the second signal, not by the watchdog 2 s after the first: run.json was not
    # rewritten, and the rows written are still whole.
    assert run_json(out)["outcome"]["state"] == "running"
    assert len(csv_rows(out / "signals.csv")) == ROWS_BEFORE_THE_FAULT


def test_a_hang_ends_after_the_call_timeout_naming_the_call(misbehaving_fmu, cosim_bin, tmp_path):
    out = tmp_path / "out"
    p = start(cosim_bin, scenario(tmp_path, misbehaving_fmu, "hang"), out, "--call-timeout", "1")
    try:
        _, err = p.communicate(timeout=120)
    finally:
        p.kill()
    assert p.returncode == 1, err
    assert len(csv_rows(out / "signals.csv")) == ROWS_BEFORE_THE_FAULT
    outcome = run_json(out)["outcome"]
    assert outcome["state"] == "fmu-hung"
    assert outcome["rows"] == ROWS_BEFORE_THE_FAULT
    assert "signal" not in outcome
    for words in ["component 'bad' (fmu, ", "misbehave.fmu", "hangs: fmi2DoStep",
                  "step from t = 1 s", "call timeout of 1 s", "--call-timeout",
                  "100 rows up to t = 0.99 s"]:
        assert words in outcome["error"], outcome["error"]
    assert outcome["error"] in err


def test_a_full_disk_ends_the_run_with_the_error_and_the_fix(misbehaving_fmu, cosim_bin, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    # Every write to /dev/full fails with ENOSPC, as on a disk that is full.
    (out / "signals.csv").symlink_to("/dev/full")
    p = start(cosim_bin, scenario(tmp_path, misbehaving_fmu, "none"), out)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 1, err
    outcome = run_json(out)["outcome"]
    assert outcome["state"] == "failed"
    for words in ["signals.csv", "No space left on device", "free space on that disk", "--out"]:
        assert words in outcome["error"], outcome["error"]
        assert words in err, err


LIMIT = 64 * 1024


def rust_float(x: float) -> str:
    """`x` as Rust's `{}` writes an f64 (shortest round trip, no `.0` on whole numbers)."""
    r = repr(x)
    return r[:-2] if r.endswith(".0") else r


def limit_file_size():
    resource.setrlimit(resource.RLIMIT_FSIZE, (LIMIT, LIMIT))


def test_a_file_size_limit_ends_the_run_cleanly_with_whole_rows(misbehaving_fmu, cosim_bin,
                                                                 tmp_path):
    out = tmp_path / "out"
    # 100 001 rows of about 25 bytes: far beyond the 64 KiB limit.
    toml = scenario(tmp_path, misbehaving_fmu, "none", stop_time=1000.0)
    # run.mcap grows about a quarter as fast: signals.csv meets the limit first.
    p = start(cosim_bin, toml, out, preexec_fn=limit_file_size)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 1, err
    csv_path = out / "signals.csv"
    rows = csv_rows(csv_path)
    assert 0 < len(rows) < 100_001
    assert csv_path.stat().st_size <= LIMIT
    outcome = run_json(out)["outcome"]
    assert outcome["state"] == "failed"
    message = outcome["error"]
    assert "File too large" in message and f"rows up to t = {rust_float(rows[-1][0])} s" in message, message
    assert "--out" in message and "signals.csv" in err


def test_a_run_that_would_not_fit_on_the_disk_is_refused(root, cosim_bin, tmp_path):
    out = tmp_path / "out"
    p = subprocess.run([str(cosim_bin), "run", str(root / "scenarios/crane_pi.toml"),
                        "--stop-time", "1e300", "--out", str(out), "--no-telemetry"],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 1
    for words in ["1.0e302 steps", "free", "--stop-time", "--no-size-check"]:
        assert words in p.stderr, p.stderr
    assert not (out / "signals.csv").exists()
