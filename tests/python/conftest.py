"""Shared fixtures: repository paths and the built artifacts the tests check."""
import os
import pathlib
import socket

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
FMU_DIR = ROOT / "target" / "fmu"


def built(path: pathlib.Path, how: str) -> pathlib.Path:
    if not path.exists():
        shown = path.relative_to(ROOT) if path.is_relative_to(ROOT) else path
        pytest.fail(f"{shown} is missing: run `{how}` first (scripts/test.sh does)")
    return path


@pytest.fixture(scope="session")
def root():
    return ROOT


@pytest.fixture(scope="session")
def cosim_bin():
    """The `cosim` binary: $COSIM_BIN, else the debug build `cargo test` makes."""
    env = os.environ.get("COSIM_BIN")
    path = pathlib.Path(env) if env else ROOT / "target" / "debug" / "cosim"
    return built(path, "cargo build -p orchestrator")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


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
    """mujoco-plant's `replay` example (the native plant API stepped with inputs from a CSV), in
    the debug build `cargo test --workspace` makes of every example."""
    return built(target_dir() / "debug" / "examples" / "replay",
                 "cargo build -p mujoco-plant --example replay")
