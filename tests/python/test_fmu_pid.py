"""The `pid` FMU (paper 001, eq. 13 with the noise filter, λ = 0.5 gains of eq. 25).

Reference: the paper's law written as a state-space model here (states q_f and ∫(q_d − q_f)),
discretized by scipy's exact ZOH, driven by random piecewise-constant r and y.
"""

from __future__ import annotations

import numpy as np
from fmpy import read_model_description

from test_fmu_common import assert_close, fmu_path, random_steps, simulate_held, zoh_reference

KP, KI, KD, TF = 4.0, 2.0, 3.0, 0.125


def law(kp=KP, ki=KI, kd=KD, tf=TF):
    # q_f' = (q − q_f)/Tf;  z' = q_d − q_f;  u = −kp q_f − kd q_f' + ki z.
    A = [[-1 / tf, 0.0], [-1.0, 0.0]]
    B = [[0.0, 1 / tf], [1.0, 0.0]]
    C = [[-kp + kd / tf, ki]]
    D = [[0.0, -kd / tf]]
    return A, B, C, D


def test_defaults_are_eq_25_with_lambda_half():
    lam = 0.5
    starts = {v.name: float(v.start) for v in read_model_description(str(fmu_path("pid"))).modelVariables if v.start is not None and v.type == "Real"}
    assert starts["kd"] == 3 / (2 * lam) and starts["kp"] == 1 / lam**2
    assert starts["ki"] == 1 / (4 * lam**3) and starts["Tf"] == lam / 4


def test_matches_exact_zoh_of_eq_13():
    h, n = 1e-3, 2000
    r = random_steps(1, n)
    y = random_steps(2, n, 0.5)
    res = simulate_held("pid", h, {"r": r, "y": y}, ["u"])
    ref = zoh_reference(*law(), h, np.vstack([r, y]), x0=[y[0], 0.0])
    assert_close(res["u"], ref, 1e-9, "pid vs scipy ZOH")


def test_variable_gains_and_coarse_step():
    h, n = 0.05, 200
    r = random_steps(3, n)
    y = random_steps(4, n)
    gains = {"kp": 100.0, "ki": 250.0, "kd": 15.0, "Tf": 0.025}  # λ = 0.1, paper 001 section IV
    res = simulate_held("pid", h, {"r": r, "y": y}, ["u"], start_values=gains)
    ref = zoh_reference(*law(100.0, 250.0, 15.0, 0.025), h, np.vstack([r, y]), x0=[y[0], 0.0])
    assert_close(res["u"], ref, 1e-9, "pid λ = 0.1")


def test_double_integrator_reference_response_has_no_overshoot():
    # The paper's claim for eq. 13 on G = 1/s²: closed loop without overshoot. Simulate the loop
    # with the FMU in it (exact double integrator between samples, 1 ms).
    import fmpy
    from fmpy.fmi2 import FMU2Slave

    path = fmu_path("pid")
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzip = fmpy.extract(str(path))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier="pid", instanceName="loop")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.setReal([vr["r"], vr["y"]], [1.0, 0.0])
    fmu.exitInitializationMode()
    h, q, qd, t, peak = 1e-3, 0.0, 0.0, 0.0, 0.0
    for _ in range(20000):
        (u,) = fmu.getReal([vr["u"]])
        q, qd = q + qd * h + 0.5 * u * h * h, qd + u * h
        t += h
        fmu.doStep(t - h, h)
        fmu.setReal([vr["y"]], [q])
        peak = max(peak, q)
    fmu.terminate()
    fmu.freeInstance()
    assert abs(q - 1.0) < 1e-3
    assert peak < 1.0 + 1e-3, f"overshoot {100 * (peak - 1):.3f} %"
