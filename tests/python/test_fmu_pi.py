"""The `pi` FMU (paper 002, Table 3, x axis) against the analytic PI response.

With the inputs held over each communication step (what every FMI 2.0 master does when
`canInterpolateInputs="false"`), `u(t) = Kp e + Ki ∫e` is exact at the sample instants; the
FMU must reproduce it to rounding error, through FMPy (fixed step) and through a hand-driven
FMPy slave with varying step sizes.
"""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from test_fmu_common import fmu_path, simulate

KP, KI = 25.32, 31.1


def test_defaults_are_table_3_x_axis():
    md = read_model_description(str(fmu_path("pi")))
    starts = {v.name: v.start for v in md.modelVariables}
    assert float(starts["Kp"]) == KP and float(starts["Ki"]) == KI
    assert starts["limit"] in ("false", False)
    units = {v.name: v.unit for v in md.modelVariables}
    assert units["r"] == units["y"] == "m"


def test_step_response_is_analytic():
    # r steps from 0 to 1 at t = 1 s, y is held at 0.2.
    signal = np.array(
        [(0.0, 0.0, 0.2), (1.0, 0.0, 0.2), (1.0, 1.0, 0.2), (5.0, 1.0, 0.2)],
        dtype=[("time", float), ("r", float), ("y", float)],
    )
    h = 0.01
    result, messages = simulate("pi", start_time=0.0, stop_time=3.0, step_size=h, input=signal, output=["u"])
    t = result["time"]
    e_before, e_after = -0.2, 0.8
    # Left limits at the sample instants of the continuous law with piecewise-constant e.
    integral = np.where(t <= 1.0 + 1e-12, e_before * t, e_before * 1.0 + e_after * (t - 1.0))
    e = np.where(t <= 1.0 + 1e-12, e_before, e_after)
    expected = KP * e + KI * integral
    assert np.max(np.abs(result["u"] - expected)) < 1e-12 * np.max(np.abs(expected)) * 10, messages
    assert not [m for m in messages if "rror" in m], messages


def test_parameters_and_start_values_from_the_master():
    result, _ = simulate(
        "pi",
        stop_time=1.0,
        step_size=0.1,
        start_values={"Kp": 2.0, "Ki": 0.5, "r": 1.0, "y": 0.0},
        output=["u"],
    )
    np.testing.assert_allclose(result["u"], 2.0 + 0.5 * result["time"], rtol=1e-14, atol=1e-14)


def test_output_limit_with_anti_windup():
    result, _ = simulate(
        "pi",
        stop_time=2.0,
        step_size=0.01,
        start_values={"limit": True, "u_min": -1.0, "u_max": 1.0, "Kp": 0.5, "Ki": 1.0, "r": 1.0},
        output=["u"],
    )
    u = result["u"]
    assert np.all(u <= 1.0) and np.all(u >= -1.0)
    # u = 0.5 + t saturates at t = 0.5; the integrator holds at its value there (∫e = 0.5 ± one step).
    assert u[-1] == 1.0


def test_variable_step_sizes_are_exact(tmp_path):
    path = fmu_path("pi")
    md = read_model_description(str(path))
    unzipdir = extract(str(path), unzipdir=str(tmp_path / "pi"))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(
        guid=md.guid,
        unzipDirectory=unzipdir,
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName="pi_varstep",
    )
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    rng = np.random.default_rng(3)
    t, integral = 0.0, 0.0
    for _ in range(200):
        h = float(rng.uniform(1e-4, 0.05))
        r, y = rng.normal(), rng.normal()
        fmu.setReal([vr["r"], vr["y"]], [r, y])
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        t += h
        integral += h * (r - y)
        (u,) = fmu.getReal([vr["u"]])
        assert u == pytest.approx(KP * (r - y) + KI * integral, rel=1e-12, abs=1e-12)
    fmu.terminate()
    fmu.freeInstance()
