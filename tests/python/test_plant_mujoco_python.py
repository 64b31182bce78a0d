"""The Rust plant API and the Python `mujoco` package give the same trajectories.

The Rust side (mujoco-plant's `trajectory` example) steps each model through the plant API and
writes a CSV; this side loads the same MJCF file with mujoco==3.17.0, applies the same inputs
with plain mj_step calls (substeps per communication step, then mj_forward so sensors describe
the end of the step) and compares every output. Both sides run the same MuJoCo build, so the
match is expected to the last bit; 1e-12 (relative) is allowed for printing round-trips only.
"""
import csv
import math
import subprocess

import mujoco
import numpy as np
import pytest

from conftest import example_bin

MODELS = [("crane3d.xml", 400), ("neuroarm.xml", 600), ("neuroarm_torque.xml", 600), ("beam.xml", 300)]


def rust_trajectory(root, model, steps, tmp_path):
    out = tmp_path / f"{model}.csv"
    # The example the test command built (not `cargo run`: no build inside a test, and the
    # parallel workers do not queue on cargo's lock).
    subprocess.run(
        [str(example_bin("mujoco-plant", "trajectory")),
         str(root / "models" / model), str(steps), str(out)],
        cwd=root, check=True, timeout=600,
    )
    with out.open() as f:
        rows = list(csv.reader(f))
    return rows[0], np.array([[float(v) for v in r] for r in rows[1:]])


def excitation(m, k, h):
    """The example's documented input: centre + 0.8 half-range sin(2 pi (0.7 + 0.9 i) t + i)."""
    u = np.zeros(m.nu)
    t = k * h
    for i in range(m.nu):
        lo, hi = m.actuator_ctrlrange[i]
        c, r = ((lo + hi) / 2, (hi - lo) / 2) if m.actuator_ctrllimited[i] else (0.0, 1.0)
        u[i] = c + 0.8 * r * math.sin(2 * math.pi * (0.7 + 0.9 * i) * t + i)
    return u


@pytest.mark.parametrize("model,steps", MODELS)
def test_python_mujoco_replays_the_rust_trajectory(root, tmp_path, model, steps):
    header, rust = rust_trajectory(root, model, steps, tmp_path)
    m = mujoco.MjModel.from_xml_path(str(root / "models" / model))
    d = mujoco.MjData(m)
    comm = m.numeric("plant:comm_step").data[0]
    substeps = round(comm / m.opt.timestep)
    names = [m.sensor(i).name for i in range(m.nsensor)]
    assert header == ["time"] + [m.actuator(i).name for i in range(m.nu)] + names
    mujoco.mj_forward(m, d)
    rows = [np.concatenate([[d.time], np.zeros(m.nu), d.sensordata])]
    for k in range(steps):
        u = excitation(m, k, comm)
        d.ctrl[:] = u
        for _ in range(substeps):
            mujoco.mj_step(m, d)
        mujoco.mj_forward(m, d)
        rows.append(np.concatenate([[d.time], u, d.sensordata]))
    py = np.array(rows)
    assert py.shape == rust.shape
    err = np.abs(py - rust) / (1.0 + np.abs(py))
    worst = np.unravel_index(np.argmax(err), err.shape)
    assert err.max() <= 1e-12, f"{model}: column {header[worst[1]]} row {worst[0]}: {py[worst]} vs {rust[worst]}"
    # The excitation actually moved the plant (a frozen plant would match trivially).
    assert np.ptp(py[:, 1 + m.nu:], axis=0).max() > 1e-3
