"""Calibrate the crane drives so that paper 002's identification experiment returns Table 1.

The experiment (paper 002, Sect. 5.1): drive one axis with
    u(t) = 0.2 sin(pi t + 0.23) + 0.3 sin(0.2 pi t)
and fit K/(s(Ts+1)) to the measured position by least squares. On the model the swinging payload
loads the drive, so the fitted K, T differ from the rigid-body values a/b and (m+armature)/b;
this script runs the same experiment on crane3d.xml and adjusts, per axis, the drive gain a
(gainprm) and the armature until the fit returns Table 1. The friction b stays at the published
Inteco value. It prints the values to write into crane3d.xml.

Run: .venv/bin/python models/calibrate_crane.py   (needs mujoco==3.17.0, numpy, scipy)
"""

from pathlib import Path

import mujoco
import numpy as np
from scipy.optimize import least_squares

HERE = Path(__file__).resolve().parent
TABLE1 = {"x": (0.3075, 0.1906), "y": (0.3176, 0.1066)}
DURATION = 20.0  # s: two periods of the slow input component
COMM_STEP = 0.01  # s: the model's default communication step (input held, output sampled)


def paper_input(t):
    return 0.2 * np.sin(np.pi * t + 0.23) + 0.3 * np.sin(0.2 * np.pi * t)


def run_experiment(model, axis):
    data = mujoco.MjData(model)
    act = model.actuator(f"u{axis}").id
    sens = model.sensor(axis)
    n = int(round(DURATION / COMM_STEP))
    sub = int(round(COMM_STEP / model.opt.timestep))
    u = paper_input(np.arange(n) * COMM_STEP)
    y = np.zeros(n + 1)
    mujoco.mj_forward(model, data)
    y[0] = data.sensordata[sens.adr[0]]
    for k in range(n):
        data.ctrl[act] = u[k]
        for _ in range(sub):
            mujoco.mj_step(model, data)
        mujoco.mj_forward(model, data)
        y[k + 1] = data.sensordata[sens.adr[0]]
    return u, y


def simulate_fopdt_integrator(k, t, u, h):
    """Exact ZOH response of K/(s(Ts+1)) from rest, sampled every h."""
    e = np.exp(-h / t)
    pos, vel = 0.0, 0.0
    out = [0.0]
    for uk in u:
        v_ss = k * uk
        pos = pos + v_ss * h + (vel - v_ss) * t * (1.0 - e)
        vel = v_ss + (vel - v_ss) * e
        out.append(pos)
    return np.array(out)


def fit(u, y, h):
    res = least_squares(
        lambda p: simulate_fopdt_integrator(p[0], p[1], u, h) - y,
        x0=[0.3, 0.15],
        bounds=([1e-6, 1e-4], [10.0, 10.0]),
        xtol=1e-14,
        ftol=1e-14,
    )
    return res.x


def main():
    model = mujoco.MjModel.from_xml_path(str(HERE / "crane3d.xml"))
    for axis, (k_target, t_target) in TABLE1.items():
        act = model.actuator(f"u{axis}").id
        dof = model.joint(axis).dofadr[0]
        b = -model.actuator_biasprm[act, 2]
        for it in range(20):
            u, y = run_experiment(model, axis)
            k, t = fit(u, y, COMM_STEP)
            print(f"{axis} iter {it}: a={model.actuator_gainprm[act, 0]:.5f} "
                  f"armature={model.dof_armature[dof]:.5f} -> K={k:.5f} T={t:.5f}")
            if abs(k / k_target - 1) < 1e-5 and abs(t / t_target - 1) < 1e-5:
                break
            model.actuator_gainprm[act, 0] *= k_target / k
            model.dof_armature[dof] += (t_target - t) * b
        print(f"{axis}: gainprm a = {model.actuator_gainprm[act, 0]:.4f}, "
              f"armature = {model.dof_armature[dof]:.4f}, b = {b}")


if __name__ == "__main__":
    main()
