"""Shared fixtures: repository paths and the built artifacts the tests check."""
import json
import math
import os
import pathlib
import socket
import time

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
FMU_DIR = ROOT / "target" / "fmu"


#: scripts/test.sh sets it: there every tool is installed, so a skipped test fails (the same
#: variable makes the Rust tests' missing-tool skips failures: tests/support/required_tools.rs).
REQUIRE_TOOLS = os.environ.get("COSIM_REQUIRE_TOOLS") == "1"


def _fail_skipped(report):
    if REQUIRE_TOOLS and report.skipped and not hasattr(report, "wasxfail"):
        reason = report.longrepr[2] if isinstance(report.longrepr, tuple) else report.longrepr
        report.outcome = "failed"
        report.longrepr = f"skipped while COSIM_REQUIRE_TOOLS=1 requires every check to run: {reason}"


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    _fail_skipped(outcome.get_result())


@pytest.hookimpl(hookwrapper=True)
def pytest_make_collect_report(collector):
    outcome = yield
    _fail_skipped(outcome.get_result())


#: The scenarios whose runs the recording checks read back (test_mcap.py, test_rerun.py): the crane
#: whole, NeuroArm for 2 s.
RECORDED_RUNS = [("crane_pi.toml", None), ("neuroarm_pid.toml", "2.0")]


def same_value(a: float, b: float) -> bool:
    """Equal, or both NaN (a recording keeps a NaN as it is)."""
    return a == b or (math.isnan(a) and math.isnan(b))


def built(path: pathlib.Path, how: str) -> pathlib.Path:
    if not path.exists():
        shown = path.relative_to(ROOT) if path.is_relative_to(ROOT) else path
        pytest.fail(f"{shown} is missing: run `{how}` first (scripts/test.sh does)")
    return path


@pytest.fixture(scope="session")
def root():
    return ROOT


def profile_dir() -> pathlib.Path:
    """Where the test command's cargo profile puts its binaries: target/release unless
    $COSIM_TEST_PROFILE says otherwise (scripts/test.sh builds everything in one profile)."""
    profile = os.environ.get("COSIM_TEST_PROFILE", "release")
    return target_dir() / ("debug" if profile == "dev" else profile)


def build_hint(args: str) -> str:
    profile = os.environ.get("COSIM_TEST_PROFILE", "release")
    return f"cargo build --profile {profile} {args}"


@pytest.fixture(scope="session")
def cosim_bin():
    """The `cosim` binary: $COSIM_BIN, else the one the test command's profile built."""
    env = os.environ.get("COSIM_BIN")
    path = pathlib.Path(env) if env else profile_dir() / "cosim"
    return built(path, build_hint("-p cosim --bin cosim"))


def example_bin(package: str, name: str) -> pathlib.Path:
    """An example the test command built (`cargo test --workspace` builds every example)."""
    return built(profile_dir() / "examples" / name, build_hint(f"-p {package} --example {name}"))


# Ports: the tests run in parallel (pytest-xdist), so each worker takes its ports from a range
# of its own, below Linux's ephemeral range (32768-60999, where the kernel and zenoh pick
# ports of their own), and checks that nothing else holds the one it takes.
_PORTS_PER_WORKER = 500
_next_port = [0]


def _worker_index() -> int:
    worker = os.environ.get("PYTEST_XDIST_WORKER", "gw0")  # "gw0", "gw1", ... or unset
    return int(worker[2:]) if worker.startswith("gw") and worker[2:].isdigit() else 0


def free_port() -> int:
    """A TCP port on 127.0.0.1 that no other test worker hands out and nothing listens on."""
    base = 20000 + _worker_index() * _PORTS_PER_WORKER
    for _ in range(_PORTS_PER_WORKER):
        port = base + _next_port[0] % _PORTS_PER_WORKER
        _next_port[0] += 1
        with socket.socket() as s:
            try:
                s.bind(("127.0.0.1", port))
            except OSError:
                continue
            return port
    raise RuntimeError(f"no free port in {base}..{base + _PORTS_PER_WORKER}")


#: The plant FMUs `cargo fmu` packages (plant-fmu's registry), by modelIdentifier.
PLANT_FMUS = ["crane3d", "neuroarm", "neuroarm_torque", "beam"]


def target_dir() -> pathlib.Path:
    env = os.environ.get("CARGO_TARGET_DIR")
    return pathlib.Path(env) if env else ROOT / "target"


def plant_fmu(model_identifier: str) -> pathlib.Path:
    """target/fmu/<id>.fmu of a plant (or controller) FMU; missing is a failure, not a skip."""
    return built(target_dir() / "fmu" / f"{model_identifier}.fmu", "cargo fmu")


@pytest.fixture(scope="session")
def replay_bin():
    """mujoco-plant's `replay` example (the native plant API stepped with inputs from a CSV)."""
    return example_bin("mujoco-plant", "replay")



class RunStatus:
    """A run's `cosim/<run>/status` samples, for checking its frames against its final status.

    The telemetry's promise, which holds however busy the machine: every frame a run published
    arrives, and a frame is missing only if the run counted it in its final status's
    `dropped_frames` (its publishing thread lagged by more than its queue; Zenoh itself puts with
    congestion control *block* and drops nothing)."""

    def __init__(self, session, run: str):
        self.samples = []
        self._sub = session.declare_subscriber(
            f"cosim/{run}/status", lambda s: self.samples.append(json.loads(s.payload.to_bytes())))

    def final(self):
        return next((s for s in self.samples if s["state"] != "running"), None)

    def wait(self, received, timeout: float = 10.0) -> None:
        """Waits until the final status is in and `received()` frames account for it."""
        deadline = time.time() + timeout
        while time.time() < deadline:
            end = self.final()
            if end is not None and received() >= end["rows"] - end["dropped_frames"]:
                return
            time.sleep(0.05)

    def undeclare(self) -> None:
        self._sub.undeclare()

    def assert_accounted(self, steps, n_rows: int) -> None:
        """Every published frame of the run's `n_rows` arrived, once."""
        end = self.final()
        assert end is not None, "no final status"
        assert end["rows"] == n_rows, end
        steps = list(steps)
        assert len(steps) == len(set(steps)), "a frame arrived twice"
        assert set(steps) <= set(range(n_rows)), f"frames outside the run's {n_rows} steps"
        assert len(steps) == n_rows - end["dropped_frames"], (
            f"received {len(steps)} of {n_rows} frames, the run counted "
            f"{end['dropped_frames']} dropped")


@pytest.fixture(scope="session")
def misbehaving_fmu(tmp_path_factory) -> pathlib.Path:
    """misbehave.fmu (misbehaving_fmus.py), built once per test session."""
    import misbehaving_fmus
    return misbehaving_fmus.build(tmp_path_factory.mktemp("misbehaving"))
