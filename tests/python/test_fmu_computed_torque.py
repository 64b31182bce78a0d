"""The `computed_torque` FMU (paper 001, eq. 10) against MuJoCo's inverse dynamics.

An MJCF with the FMU's nominal parameters (written here from the modelDescription's start
values) gives M(q) qacc + qfrc_bias = A v + C q̇ − Q^g through `mj_inverse`: an independent
implementation of the same rigid-body model. When the project's NeuroArm torque model exists,
its structure is checked too.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from test_fmu_common import ROOT, fmu_path


def starts():
    md = read_model_description(str(fmu_path("computed_torque")))
    return md, {v.name: float(v.start) for v in md.modelVariables if v.start is not None}


def mjcf(p):
    return f"""
<mujoco>
  <option gravity="0 0 -{p['g']}"/>
  <worldbody>
    <body name="link1">
      <joint name="j1" type="hinge" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="1" diaginertia="{p['I1']} {p['I1']} {p['I1']}"/>
      <body name="link2" pos="0 0 {p['h0']}">
        <joint name="j2" type="hinge" axis="0 1 0"/>
        <inertial pos="0 0 {p['lc2']}" mass="{p['m2']}" diaginertia="{p['I2t']} {p['I2t']} {p['I2a']}"/>
        <body name="link3" pos="0 0 {p['L2']}">
          <joint name="j3" type="hinge" axis="0 1 0"/>
          <inertial pos="0 0 {p['lc3']}" mass="{p['m3']}" diaginertia="{p['I3t']} {p['I3t']} {p['I3a']}"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>"""


def slave(md, tmp_path, name="ct"):
    unzip = extract(str(fmu_path("computed_torque")), unzipdir=str(tmp_path / name))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier="computed_torque", instanceName=name)
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    return fmu


def test_torques_equal_mujoco_inverse_dynamics(tmp_path):
    md, p = starts()
    vr = {v.name: v.valueReference for v in md.modelVariables}
    model = mujoco.MjModel.from_xml_string(mjcf(p))
    data = mujoco.MjData(model)
    fmu = slave(md, tmp_path)
    rng = np.random.default_rng(21)
    ins = [f"{x}{i}" for x in ("q", "qdot", "v") for i in (1, 2, 3)]
    for _ in range(200):
        q, qd, v = rng.uniform(-3, 3, 3), rng.normal(0, 2, 3), rng.normal(0, 5, 3)
        fmu.setReal([vr[n] for n in ins], list(np.r_[q, qd, v]))
        tau = np.array(fmu.getReal([vr["tau1"], vr["tau2"], vr["tau3"]]))
        data.qpos[:], data.qvel[:], data.qacc[:] = q, qd, v
        mujoco.mj_inverse(model, data)
        np.testing.assert_allclose(tau, data.qfrc_inverse, rtol=1e-10, atol=1e-12)
    fmu.terminate()
    fmu.freeInstance()


def test_project_neuroarm_torque_model_if_present():
    path = ROOT / "models" / "neuroarm_torque.xml"
    if not path.exists():
        return  # the plant model is added separately; this check activates with it
    model = mujoco.MjModel.from_xml_path(str(Path(path)))
    assert model.nv >= 3, "the NeuroArm torque model must have at least the three positioning joints"
