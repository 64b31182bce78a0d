"""Same physics as the native plant: each plant FMU, driven by FMPy's `simulate_fmu` with a
deterministic input sequence, returns the native plant API's trajectory bit for bit; and the
crane FMU identifies as paper 002's Table 1 with the procedure of
mujoco-plant/tests/mujoco_plant/crane.rs.

The native trajectory comes from mujoco-plant's `replay` example, which steps `Plant` with the
same input values read from a CSV (Python's `repr` and Rust's `f64` parser round-trip exactly).

How FMPy applies the inputs (fmpy/simulation.py, FMPy 0.3.32, simulateCS and Input): the
communication points are `start_time + n * output_interval` and before each `fmi2DoStep` from
time t it calls `Input.apply(t)`, which interpolates the table linearly. With one table row per
communication point, at exactly the same float times (`k * h`), `searchsorted` lands on row k
and the interpolation weights are exactly 0 and 1, so `0 * v[k-1] + 1 * v[k]` is `v[k]` to the
bit (no duplicate times, so no event branch). Hence row k of the table is held over the step
from t_k to t_{k+1}, which is what the native replay does with its row k. The test does not rely
on this reading alone: it records the FMU's input variables too (read after each step, they are
the values held during that step) and compares them with the native inputs bit for bit.
`output_interval` must be given: without it FMPy takes the default experiment's step and
doubles it until there are at most 1000 steps.
"""

from __future__ import annotations

import csv
import math
import subprocess

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu

from conftest import ROOT, plant_fmu

#: Paper 002, Table 1: (K, T) of K/(s(Ts+1)) per axis, as in
#: mujoco-plant/tests/mujoco_plant/crane.rs.
TABLE1 = {"x": (0.3075, 0.1906), "y": (0.3176, 0.1066)}
#: crane.rs's tolerance on K and T (relative), with its reasoning there.
TABLE1_TOLERANCE = 0.02


def paper002_input(t):
    """Paper 002's identification input (crane.rs `paper002_input`)."""
    return 0.2 * np.sin(np.pi * t + 0.23) + 0.3 * np.sin(0.2 * np.pi * t)


def sines(centre: float, half_range: float):
    """The `trajectory` example's excitation: input i is c + 0.8 r sin(2 pi (0.7 + 0.9 i) t + i)."""
    return lambda i, t: centre + 0.8 * half_range * np.sin(2 * np.pi * (0.7 + 0.9 * i) * t + i)


#: plant -> (communication steps, input i at times t). Ranges from the models' ctrlrange:
#: neuroarm +-24 V, beam 0..10 V; neuroarm_torque has none (the example's r = 1 N m).
CASES = {
    # 20 s at 10 ms as crane.rs; both drives get the identification input, the lift stays at 0.
    "crane3d": (2000, lambda i, t: paper002_input(t) if i < 2 else 0.0 * t),
    "neuroarm": (1000, sines(0.0, 24.0)),
    "neuroarm_torque": (1000, sines(0.0, 1.0)),
    "beam": (1000, sines(5.0, 5.0)),
}


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], np.array([[float(v) for v in r] for r in rows[1:]])


def fmu_and_native(fmu, replay_bin, tmp_path):
    """(header, native rows, FMU rows in the native columns, inputs) for CASES[fmu]."""
    steps, excitation = CASES[fmu]
    path = plant_fmu(fmu)
    md = read_model_description(str(path))
    h = float(md.defaultExperiment.stepSize)
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    t = np.arange(steps) * h  # the same float values as FMPy's communication points k * h
    u = {name: np.asarray(excitation(i, t), dtype=float) for i, name in enumerate(inputs)}

    table = tmp_path / "inputs.csv"
    with table.open("w") as f:
        f.write(",".join(inputs) + "\n")
        for k in range(steps):
            f.write(",".join(repr(float(u[n][k])) for n in inputs) + "\n")
    out = tmp_path / "native.csv"
    subprocess.run([str(replay_bin), str(ROOT / "models" / f"{fmu}.xml"), str(table), str(out)],
                   check=True, timeout=120)
    header, native = read_csv(out)
    assert header == ["time"] + inputs + outputs
    assert native.shape == (steps + 1, 1 + len(inputs) + len(outputs))

    signal = np.zeros(steps, dtype=[("time", float)] + [(n, float) for n in inputs])
    signal["time"] = t
    for n in inputs:
        signal[n] = u[n]
    messages = []
    result = simulate_fmu(str(path), start_time=0.0, stop_time=steps * h, output_interval=h,
                          input=signal, output=inputs + outputs, validate=True,
                          logger=lambda *a: messages.append(" ".join(map(str, a))))
    assert not [m for m in messages if "rror" in m], messages
    assert len(result) == steps + 1
    # FMPy's communication points are exactly the table's times (the premise of exact inputs).
    assert np.array_equal(result["time"][:-1], t)
    fmu_rows = np.column_stack([result["time"]] + [result[n] for n in inputs + outputs])
    return header, native, fmu_rows, u, h


def assert_bitwise_equal(header, native, fmu_rows, what):
    # Time: MuJoCo accumulates its timestep (the native column), FMPy multiplies (k h).
    assert np.allclose(fmu_rows[:, 0], native[:, 0], rtol=1e-12, atol=1e-12)
    for j, name in enumerate(header[1:], start=1):
        a, b = fmu_rows[:, j], native[:, j]
        # Row 0 of the input columns: the native replay writes 0 (nothing applied yet), FMPy
        # reads the value it set during initialization (the first input).
        rows = slice(1, None) if j <= what else slice(None)
        same = a[rows].view(np.uint64) == b[rows].view(np.uint64)
        if not same.all():
            k = int(np.argmin(same)) + (1 if j <= what else 0)
            pytest.fail(f"{name}: first difference at row {k} (t = {native[k, 0]}): "
                        f"FMU {a[k]!r} vs native {b[k]!r}")


@pytest.mark.parametrize("fmu", list(CASES))
def test_fmu_steps_bit_for_bit_like_the_native_plant(fmu, replay_bin, tmp_path):
    header, native, fmu_rows, u, h = fmu_and_native(fmu, replay_bin, tmp_path)
    n_inputs = len(u)
    assert_bitwise_equal(header, native, fmu_rows, n_inputs)
    # The excitation moved the plant (a frozen plant would match trivially).
    assert np.ptp(native[:, 1 + n_inputs:], axis=0).max() > 1e-3


# --- paper 002's identification on the FMU ----------------------------------------------------
# The least-squares fit of mujoco-plant/tests/mujoco_plant/common/mod.rs, line for line:
# output-error Gauss-Newton with a finite-difference Jacobian and step halving, started from the
# equation-error estimate.

def integrator_lag_response(k, t, u, h):
    """Exact zero-order-hold response of K/(s(Ts+1)) from rest: len(u) + 1 samples from 0."""
    e = math.exp(-h / t)
    pos = vel = 0.0
    out = [0.0]
    for uk in u:
        v_ss = k * uk
        pos += v_ss * h + (vel - v_ss) * t * (1.0 - e)
        vel = v_ss + (vel - v_ss) * e
        out.append(pos)
    return out


def equation_error_start(u, y, h):
    """Integrating T y'' + y' = K u once: y = K int(u) - T y', linear in (K, T)."""
    s11 = s12 = s22 = r1 = r2 = 0.0
    integral = 0.0
    for i in range(1, len(u)):
        integral += u[i - 1] * h
        v = (y[i + 1] - y[i - 1]) / (2.0 * h)
        p1, p2 = integral, -v
        s11 += p1 * p1
        s12 += p1 * p2
        s22 += p2 * p2
        r1 += p1 * y[i]
        r2 += p2 * y[i]
    det = s11 * s22 - s12 * s12
    return (s22 * r1 - s12 * r2) / det, max((s11 * r2 - s12 * r1) / det, 1e-3)


def fit_integrator_lag(u, y, h):
    """Least-squares (K, T) of K/(s(Ts+1)) to the position record y (y[0] at the start, u[k]
    held over sample interval k)."""
    u = [float(v) for v in u]
    assert len(y) == len(u) + 1
    y = [float(v) - float(y[0]) for v in y]
    k, t = equation_error_start(u, y, h)

    def cost(k, t):
        return sum((a - b) ** 2 for a, b in zip(integrator_lag_response(k, t, u, h), y))

    def dot(a, b):
        return sum(p * q for p, q in zip(a, b))

    c = cost(k, t)
    for _ in range(100):
        base = integrator_lag_response(k, t, u, h)
        dk, dt = 1e-7 * max(abs(k), 1e-6), 1e-7 * max(abs(t), 1e-6)
        jk = [(a - b) / dk for a, b in zip(integrator_lag_response(k + dk, t, u, h), base)]
        jt = [(a - b) / dt for a, b in zip(integrator_lag_response(k, t + dt, u, h), base)]
        r = [a - b for a, b in zip(y, base)]
        a11, a12, a22 = dot(jk, jk), dot(jk, jt), dot(jt, jt)
        b1, b2 = dot(jk, r), dot(jt, r)
        det = a11 * a22 - a12 * a12
        sk, st = (a22 * b1 - a12 * b2) / det, (a11 * b2 - a12 * b1) / det
        lam = 1.0  # step halving keeps Gauss-Newton monotone
        while True:
            nk, nt = k + lam * sk, max(t + lam * st, 1e-6)
            nc = cost(nk, nt)
            if nc <= c or lam < 1e-6:
                converged = abs((nk - k) / k) < 1e-12 and abs((nt - t) / t) < 1e-12
                k, t, c = nk, nt, nc
                if converged:
                    return k, t
                break
            lam *= 0.5
    return k, t


def test_crane_fmu_identifies_as_table1(replay_bin, tmp_path):
    """Paper 002's experiment (Sect. 5.1) through FMPy: the 20 s identification input on both
    drives, K/(s(Ts+1)) fitted to each axis' position as crane.rs does, within its 2 %."""
    header, native, fmu_rows, u, h = fmu_and_native("crane3d", replay_bin, tmp_path)
    for axis, (k_ref, t_ref) in TABLE1.items():
        y = fmu_rows[:, header.index(axis)]
        k, t = fit_integrator_lag(u[f"u{axis}"], y, h)
        assert abs(k / k_ref - 1) < TABLE1_TOLERANCE, f"{axis}: K = {k} vs Table 1 {k_ref}"
        assert abs(t / t_ref - 1) < TABLE1_TOLERANCE, f"{axis}: T = {t} vs Table 1 {t_ref}"
