"""`cosim` built without Zenoh (`--no-default-features`, as scripts/demo.sh builds it).

scripts/test.sh builds it into target/lean/ (its own artifact folder, sharing the test build's
compiled dependencies). It must run a scenario to the same bytes as the whole command, with the
same help, say once that telemetry is off, and have `cosim watch` name the build that has it.
"""

import os
import pathlib
import subprocess

import pytest

from conftest import ROOT, built, target_dir

SCENARIO = ROOT / "scenarios" / "crane_pi.toml"


@pytest.fixture(scope="session")
def lean_bin() -> pathlib.Path:
    profile = os.environ.get("COSIM_TEST_PROFILE", "release")
    out = target_dir() / "lean" / ("debug" if profile == "dev" else profile) / "cosim"
    return built(
        out,
        f"CARGO_BUILD_BUILD_DIR=target CARGO_TARGET_DIR=target/lean cargo build --profile "
        f"{profile} -p cosim --bin cosim --no-default-features",
    )


def run(binary: pathlib.Path, out: pathlib.Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [binary, "run", SCENARIO, "--out", out, "--stop-time", "3"],
        capture_output=True, text=True, timeout=120, check=True)


def test_lean_run_equals_the_whole_commands(lean_bin, cosim_bin, tmp_path):
    lean = run(lean_bin, tmp_path / "lean")
    whole_cmd = [cosim_bin, "run", SCENARIO, "--out", tmp_path / "whole", "--stop-time", "3",
                 "--no-telemetry"]
    subprocess.run(whole_cmd, capture_output=True, text=True, timeout=120, check=True)
    assert (tmp_path / "lean" / "signals.csv").read_bytes() == \
        (tmp_path / "whole" / "signals.csv").read_bytes()
    # crane_pi.toml turns telemetry on: the lean run says, once, that it is off and how to get it.
    assert lean.stderr.count("telemetry is off") == 1, lean.stderr
    assert "cargo build --release -p cosim" in lean.stderr


def test_lean_help_equals_the_whole_commands(lean_bin, cosim_bin):
    for args in (["--help"], ["run", "--help"], ["watch", "--help"]):
        lean = subprocess.run([lean_bin, *args], capture_output=True, text=True, check=True)
        whole = subprocess.run([cosim_bin, *args], capture_output=True, text=True, check=True)
        assert lean.stdout == whole.stdout, args


def test_lean_watch_names_the_build_that_has_it(lean_bin):
    p = subprocess.run([lean_bin, "watch", "crane_pi", "--timeout", "1"],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 1
    assert "built without Zenoh" in p.stderr
    assert "cargo build --release -p cosim" in p.stderr
