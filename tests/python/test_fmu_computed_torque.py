"""The `computed_torque` FMU (paper 001, eq. 10) against MuJoCo's inverse dynamics.

An MJCF with the FMU's nominal parameters (written here from the modelDescription's start
values) gives M(q) qacc + qfrc_bias = A v + C q̇ − Q^g through `mj_inverse`: an independent
implementation of the same rigid-body model. The project's plant model
`models/neuroarm_torque.xml` is then the reference itself: with the link data read from it (the
rigid wrist lumped into the forearm) the FMU must reproduce its inverse dynamics, and the FMU's
defaults must be that model's nominal links.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

import pytest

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
        <joint name="j2" type="hinge" axis="0 -1 0"/>
        <inertial pos="{p['lc2']} 0 0" mass="{p['m2']}" diaginertia="{p['I2a']} {p['I2t']} {p['I2t']}"/>
        <body name="link3" pos="{p['L2']} 0 0">
          <joint name="j3" type="hinge" axis="0 -1 0"/>
          <inertial pos="{p['lc3']} 0 0" mass="{p['m3']}" diaginertia="{p['I3a']} {p['I3t']} {p['I3t']}"/>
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


def compare(fmu, vr, model, data, joints, n=200, seed=21, rtol=1e-10):
    rng = np.random.default_rng(seed)
    ins = [f"{x}{i}" for x in ("q", "qdot", "v") for i in (1, 2, 3)]
    dofs = [model.jnt_dofadr[model.joint(j).id] for j in joints]
    worst = 0.0
    for _ in range(n):
        q, qd, v = rng.uniform(-3, 3, 3), rng.normal(0, 2, 3), rng.normal(0, 5, 3)
        fmu.setReal([vr[k] for k in ins], list(np.r_[q, qd, v]))
        tau = np.array(fmu.getReal([vr["tau1"], vr["tau2"], vr["tau3"]]))
        data.qpos[:] = 0
        data.qvel[:] = 0
        data.qacc[:] = 0
        data.qpos[dofs], data.qvel[dofs], data.qacc[dofs] = q, qd, v
        mujoco.mj_inverse(model, data)
        ref = data.qfrc_inverse[dofs]
        np.testing.assert_allclose(tau, ref, rtol=rtol, atol=1e-12 + rtol * np.abs(ref).max())
        worst = max(worst, np.max(np.abs(tau - ref)) / np.abs(ref).max())
    return worst


def test_torques_equal_mujoco_inverse_dynamics(tmp_path):
    md, p = starts()
    vr = {v.name: v.valueReference for v in md.modelVariables}
    model = mujoco.MjModel.from_xml_string(mjcf(p))
    fmu = slave(md, tmp_path)
    compare(fmu, vr, model, mujoco.MjData(model), ["j1", "j2", "j3"])
    fmu.terminate()
    fmu.freeInstance()


def lumped_links(model):
    """The FMU's parameters read off the project's MJCF, wrist and gripper lumped into link 3."""
    b = {name: model.body(name).id for name in ("link1", "link2", "link3", "wrist")}
    for name in ("link2", "link3", "wrist"):
        assert np.allclose(model.body_iquat[b[name]], [1, 0, 0, 0]), f"{name}: inertia axes must be the body axes"
        assert np.allclose(model.body_ipos[b[name]][1:], 0), f"{name}: centre of mass must lie on the link axis"
    m3, mw = model.body_mass[b["link3"]], model.body_mass[b["wrist"]]
    x3 = model.body_ipos[b["link3"]][0]
    xw = model.body_pos[b["wrist"]][0] + model.body_ipos[b["wrist"]][0]
    lc3 = (m3 * x3 + mw * xw) / (m3 + mw)
    i3t = model.body_inertia[b["link3"]][1] + m3 * (x3 - lc3) ** 2 + model.body_inertia[b["wrist"]][1] + mw * (xw - lc3) ** 2
    return {
        "g": -model.opt.gravity[2],
        "I1": model.body_inertia[b["link1"]][2],
        "h0": model.body_pos[b["link1"]][2] + model.body_pos[b["link2"]][2],
        "L2": model.body_pos[b["link3"]][0],
        "m2": model.body_mass[b["link2"]],
        "lc2": model.body_ipos[b["link2"]][0],
        "I2t": model.body_inertia[b["link2"]][1],
        "I2a": model.body_inertia[b["link2"]][0],
        "m3": m3 + mw,
        "lc3": lc3,
        "I3t": i3t,
        "I3a": model.body_inertia[b["link3"]][0] + model.body_inertia[b["wrist"]][0],
    }


def test_project_neuroarm_torque_model():
    path = ROOT / "models" / "neuroarm_torque.xml"
    assert path.exists(), f"{path} is missing"
    model = mujoco.MjModel.from_xml_path(str(Path(path)))
    # The model as shipped, contacts enabled: its geoms are visual only, so folded poses (the
    # random q below reach them) add no contact forces to the rigid-body law of eq. 10.
    assert not model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT
    assert not model.geom_contype.any() and not model.geom_conaffinity.any()
    data = mujoco.MjData(model)
    md, defaults = starts()
    vr = {v.name: v.valueReference for v in md.modelVariables}
    links = lumped_links(model)
    # The FMU's defaults are this model's nominal links.
    for name, value in links.items():
        assert defaults[name] == pytest.approx(value, rel=1e-12, abs=1e-15), name
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        fmu = slave(md, Path(tmp))
        fmu.setReal([vr[k] for k in links], list(links.values()))
        compare(fmu, vr, model, data, ["q1", "q2", "q3"], rtol=1e-9)
        fmu.terminate()
        fmu.freeInstance()
