"""Shared fixtures: repository paths and the built artifacts the tests check."""
import os
import pathlib
import socket

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
FMU_DIR = ROOT / "target" / "fmu"


def built(path: pathlib.Path, how: str) -> pathlib.Path:
    if not path.exists():
        pytest.fail(f"{path.relative_to(ROOT)} is missing: run `{how}` first (scripts/test.sh does)")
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
