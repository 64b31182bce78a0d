"""Shared helpers for the controller FMU tests (no tests of its own).

The FMUs are built by `cargo fmu` before the Python suite runs; a missing FMU is a failure with
the command to run, not a skip, so a CI run can never pass without testing them.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import fmpy
import pytest

ROOT = Path(__file__).resolve().parents[2]
VENV_BIN = Path(sys.executable).parent
XSD = Path(fmpy.__file__).parent / "schema" / "fmi2" / "fmi2ModelDescription.xsd"

#: Every controller FMU the project ships (modelIdentifier).
ALL_FMUS = ["pid", "computed_torque", "fo_lag", "pi", "fopi", "pd", "fopd"]


def fmu_dir() -> Path:
    target = os.environ.get("CARGO_TARGET_DIR")
    return (Path(target) if target else ROOT / "target") / "fmu"


def fmu_path(model_identifier: str) -> Path:
    path = fmu_dir() / f"{model_identifier}.fmu"
    if not path.is_file():
        pytest.fail(f"{path} does not exist: build the FMUs first with `cargo fmu` (in {ROOT})")
    return path


def model_description_xml(model_identifier: str) -> bytes:
    with zipfile.ZipFile(fmu_path(model_identifier)) as zf:
        return zf.read("modelDescription.xml")


def tool(name: str) -> str:
    path = VENV_BIN / name
    if path.exists():
        return str(path)
    found = shutil.which(name)
    if not found:
        pytest.fail(f"`{name}` not found: run scripts/setup-python.sh (or scripts/setup-system.sh)")
    return found


def run(cmd: list[str], **kw) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120, **kw)


def simulate(model_identifier: str, **kw):
    """fmpy.simulate_fmu with FMPy's own call-sequence validation on; errors raise."""
    messages: list[str] = []

    def logger(*args):
        messages.append(" ".join(str(a) for a in args))

    kw.setdefault("validate", True)
    result = fmpy.simulate_fmu(str(fmu_path(model_identifier)), logger=logger, **kw)
    return result, messages
