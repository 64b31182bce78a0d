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


def zoh_signal(h: float, **columns):
    """FMPy input table that holds column[k] on [k h, (k+1) h): a row before and after each jump."""
    import numpy as np

    n = len(next(iter(columns.values())))
    names = list(columns)
    rows = []
    for k in range(n):
        t = k * h
        if k > 0:
            rows.append((t, *[columns[c][k - 1] for c in names]))
        rows.append((t, *[columns[c][k] for c in names]))
    rows.append((n * h, *[columns[c][n - 1] for c in names]))
    return np.array(rows, dtype=[("time", float)] + [(c, float) for c in names])


def simulate_held(model_identifier: str, h: float, inputs: dict, output: list[str], start_values=None):
    """simulate_fmu with inputs held over each step; returns the result (rows at t = k h)."""
    n = len(next(iter(inputs.values())))
    result, messages = simulate(
        model_identifier,
        start_time=0.0,
        stop_time=n * h,
        step_size=h,
        output_interval=h,
        input=zoh_signal(h, **inputs),
        output=output,
        start_values=start_values or {},
    )
    assert not [m for m in messages if "rror" in m], messages
    return result


def zoh_reference(A, B, C, D, h: float, u, x0=None):
    """Outputs of the exact ZOH discretization (scipy) as an FMI CS master samples them.

    Row 0 is C x0 + D u0; row k+1 is C x_{k+1} + D u_k (the output after DoStep, before the
    next inputs are set).
    """
    import numpy as np
    from scipy.signal import cont2discrete

    A, B, C, D = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (A, B, C, D))
    Phi, Gamma, *_ = cont2discrete((A, B, C, D), h, method="zoh")
    u = np.atleast_2d(np.asarray(u, dtype=float))
    if u.shape[0] != B.shape[1]:
        u = u.T
    n = u.shape[1]
    x = np.zeros(A.shape[0]) if x0 is None else np.asarray(x0, dtype=float)
    out = [C @ x + D @ u[:, 0]]
    for k in range(n):
        x = Phi @ x + Gamma @ u[:, k]
        out.append(C @ x + D @ u[:, k])
    return np.array(out)[:, 0]


def assert_close(actual, expected, rtol: float, what: str = ""):
    import numpy as np

    actual, expected = np.asarray(actual), np.asarray(expected)
    scale = np.max(np.abs(expected))
    err = np.max(np.abs(actual - expected))
    assert err <= rtol * scale, f"{what}: max error {err:.3e} > {rtol:g} x {scale:.3e}"
    return err / scale


def random_steps(seed: int, n: int, scale: float = 1.0):
    import numpy as np

    return scale * np.random.default_rng(seed).normal(size=n)


def tf_to_ss_zpk(k, zeros, poles):
    """A state-space realization of k prod(s - z)/prod(s - p) via scipy (independent of the FMU's)."""
    from scipy.signal import zpk2ss

    return zpk2ss(zeros, poles, k)


def error_driven(A, B, C, D):
    """Maps a SISO law on e = r - y to inputs [r, y]."""
    import numpy as np

    B = np.asarray(B, dtype=float).reshape(-1, 1)
    D = float(np.asarray(D).ravel()[0])
    return np.asarray(A, dtype=float), np.hstack([B, -B]), np.atleast_2d(C), np.array([[D, -D]])
