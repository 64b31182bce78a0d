"""Closed loops of plant FMUs and controller FMUs in third-party masters.

(a) A hand-written FMPy master (fmpy.fmi2.FMU2Slave) couples the plant FMU with the scenario's
    controller FMUs in exactly the call order of the orchestrator's engine and reproduces
    `cosim run`'s signals.csv: crane_pi (crane3d.fmu + pi.fmu) and neuroarm_pid_fast
    (neuroarm_torque.fmu + three pid.fmu + computed_torque.fmu).
(b) libcosim's own fixed-step master couples crane3d.fmu and pi.fmu with
    `connect_real_variables` and runs the crane_pi experiment to completion.

The engine's order (orchestrator/core/src/engine.rs, `Engine::from_system` and `Engine::run`):
- set-up: the plant is built and its initial joint positions set; each controller is
  instantiated, `fmi2SetupExperiment(0, stop_time)`, `fmi2EnterInitializationMode`, its scenario
  parameters set. Then, with the bus holding time 0, the references at 0 and the plant outputs at
  0 (every controller output and plant input still 0), each controller in scenario order gets its
  inputs and `fmi2ExitInitializationMode`.
- step k = 0 … N-1, t = k·h (a product, not a running sum): references at t and plant outputs at t
  onto the bus; each controller in scenario order: inputs from the bus (so a later controller
  sees the outputs an earlier one produced in this same step: the PIDs' u reach computed torque
  without delay), `fmi2DoStep(t, h)`, outputs onto the bus; each plant input = (0.0 + Σ outputs
  wired to it) + Σ disturbances at t (the crane_pi disturbance is added onto `plant.ux` from
  t = 5 s, so `plant.ux` in the CSV is `pi_x.u + 0.3` from there on); the row is recorded; the
  plant steps h with those inputs held.
- the last row (k = N) records t, references and plant outputs at N·h, while the controller
  outputs and plant inputs are still those of step N-1: nothing is stepped.
"""

from __future__ import annotations

import csv
import json
import re
import subprocess
import tomllib
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from conftest import ROOT, plant_fmu

SCENARIOS = ROOT / "scenarios"


# --- the scenario's signals -------------------------------------------------------------------

def waveform(spec: dict):
    """control-math/src/waveform.rs `Waveform::value` for the kinds the scenarios here use."""
    kind = spec["kind"]
    if kind == "constant":
        return lambda t: spec["value"]
    if kind == "step":
        time, initial, final = spec["time"], spec.get("initial", 0.0), spec["final"]
        return lambda t: final if t >= time else initial
    raise AssertionError(f"waveform kind {kind!r} is not mirrored by this test")


class Slave:
    """One FMU instance through FMPy's low-level FMI 2.0 CS API."""

    def __init__(self, fmu: Path, name: str, unzipped: dict):
        self.md = read_model_description(str(fmu))
        if fmu not in unzipped:
            unzipped[fmu] = extract(str(fmu))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=unzipped[fmu],
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName=name)
        self.fmu.instantiate()

    def names(self, causality: str) -> list[str]:
        return [v.name for v in self.md.modelVariables
                if v.causality == causality and v.type == "Real"]

    def vrs(self, names) -> list[int]:
        return [self.vars[n].valueReference for n in names]

    def set_parameter(self, name: str, value):
        v = self.vars[name]
        assert v.causality == "parameter", name
        if v.type == "Real":
            self.fmu.setReal([v.valueReference], [float(value)])
        elif v.type == "Integer":
            self.fmu.setInteger([v.valueReference], [int(value)])
        elif v.type == "Boolean":
            assert isinstance(value, bool), (name, value)
            self.fmu.setBoolean([v.valueReference], [value])
        else:
            raise AssertionError(f"{name}: {v.type}")

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def run_like_the_engine(scenario: dict, base: Path, before_step=None) -> dict[str, np.ndarray]:
    """The engine's loop over FMUs only: the plant is its plant FMU. Returns signal -> column.
    `before_step(k, slaves)`, if given, runs before step k with the instances by name (a set
    mid-run, as `cosim.Simulation.set` makes it)."""
    h, stop = scenario["run"]["step"], scenario["run"]["stop_time"]
    steps = round(stop / h)
    plant_section = dict(scenario["plant"])
    model = Path(plant_section.pop("model"))
    # Perturbations map onto the plant FMU's parameters, and so do joint step loads
    # (`load.<joint>` from `load_time.<joint>` on); other loads (impulses, body forces) are
    # not parameters of the plant FMUs, so a scenario with them cannot be mirrored.
    starts = {}
    for group in ("initial_position", "initial_velocity", "mass_scale", "gain_scale",
                  "input_delay"):
        for key, value in plant_section.pop(group, {}).items():
            starts[f"{group}.{key}"] = value
    for load in plant_section.pop("load", []):
        assert load["kind"] == "joint_step", f"load this test cannot mirror: {load}"
        starts[f"load.{load['joint']}"] = load["value"]
        starts[f"load_time.{load['joint']}"] = load["time"]
    assert not plant_section, f"plant keys this test cannot mirror: {sorted(plant_section)}"

    unzipped: dict = {}
    slaves = []
    try:
        # The plant FMU: its start values before fmi2ExitInitializationMode, as `build_plant`
        # builds the plant (with its initial positions) before anything else.
        plant = Slave(plant_fmu(model.stem), "plant", unzipped)
        slaves.append(plant)
        plant.fmu.setupExperiment(startTime=0.0, stopTime=stop)
        plant.fmu.enterInitializationMode()
        for name, value in starts.items():
            plant.set_parameter(name, value)
        plant.fmu.exitInitializationMode()
        plant_outputs, plant_inputs = plant.names("output"), plant.names("input")
        plant_out_vrs, plant_in_vrs = plant.vrs(plant_outputs), plant.vrs(plant_inputs)

        references = [(f"ref.{r['name']}", waveform(r["signal"])) for r in scenario["reference"]]
        signals = ["time"] + [n for n, _ in references] + [f"plant.{n}" for n in plant_outputs]
        controllers = []
        for c in scenario["controller"]:
            s = Slave((base / c["fmu"]).resolve(), c["name"], unzipped)
            slaves.append(s)
            s.fmu.setupExperiment(startTime=0.0, stopTime=stop)
            s.fmu.enterInitializationMode()
            for name, value in c.get("parameters", {}).items():
                s.set_parameter(name, value)
            outs = s.names("output")
            signals += [f"{c['name']}.{n}" for n in outs]
            ins = list(c.get("inputs", {}))
            controllers.append((s, s.vrs(ins), [c["inputs"][n] for n in ins], s.vrs(outs),
                                [f"{c['name']}.{n}" for n in outs]))
        signals += [f"plant.{n}" for n in plant_inputs]
        # plant input -> the controller outputs wired to it, and the disturbances added onto it.
        sources = {n: [] for n in plant_inputs}
        for c in scenario["controller"]:
            for var, target in c.get("outputs", {}).items():
                sources[target.removeprefix("plant.")].append(f"{c['name']}.{var}")
        disturbances = {n: [] for n in plant_inputs}
        for d in scenario.get("disturbance", []):
            disturbances[d["target"].removeprefix("plant.")].append(waveform(d["signal"]))

        bus = dict.fromkeys(signals, 0.0)
        rows = []

        def sample_sources(t):
            bus["time"] = t
            for name, w in references:
                bus[name] = w(t)
            for name, v in zip(plant_outputs, plant.fmu.getReal(plant_out_vrs)):
                bus[f"plant.{name}"] = v

        sample_sources(0.0)
        for s, in_vrs, in_sources, _, _ in controllers:
            s.fmu.setReal(in_vrs, [bus[src] for src in in_sources])
            s.fmu.exitInitializationMode()

        by_name = {c["name"]: s for c, (s, *_) in zip(scenario["controller"], controllers)}
        by_name["plant"] = plant
        for k in range(steps + 1):
            t = k * h
            if before_step is not None:
                before_step(k, by_name)
            sample_sources(t)
            last = k == steps
            if not last:
                for s, in_vrs, in_sources, out_vrs, out_names in controllers:
                    s.fmu.setReal(in_vrs, [bus[src] for src in in_sources])
                    s.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
                    bus.update(zip(out_names, s.fmu.getReal(out_vrs)))
                u = []
                for name in plant_inputs:
                    value = 0.0
                    for src in sources[name]:
                        value += bus[src]
                    d = -0.0  # Rust's f64 `sum()` starts from -0.0
                    for w in disturbances[name]:
                        d += w(t)
                    bus[f"plant.{name}"] = value + d
                    u.append(value + d)
                plant.fmu.setReal(plant_in_vrs, u)
            rows.append([bus[n] for n in signals])
            if not last:
                plant.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
    finally:
        for s in reversed(slaves):
            s.close()
    data = np.array(rows)
    return {n: data[:, j] for j, n in enumerate(signals)}


def cosim_run(cosim_bin, scenario: Path, out: Path, *extra) -> dict[str, np.ndarray]:
    proc = subprocess.run([str(cosim_bin), "run", str(scenario), "--no-telemetry", "--quiet",
                           "--out", str(out), *extra], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    with (out / "signals.csv").open(newline="") as f:
        rows = list(csv.reader(f))
    names = [re.sub(r" \[.*\]$", "", h) for h in rows[0]]
    data = np.array([[float(v) for v in r] for r in rows[1:]])
    return {n: data[:, j] for j, n in enumerate(names)}


def assert_reproduces(ours: dict, theirs: dict, tol: float = 1e-12):
    # Every column of signals.csv is produced here, in the same order.
    assert list(ours) == list(theirs)
    for name in theirs:
        a, b = ours[name], theirs[name]
        assert a.shape == b.shape, name
        err = np.abs(a - b) / np.maximum(1.0, np.abs(b))
        k = int(np.argmax(err))
        assert err[k] <= tol, f"{name}: row {k}: FMPy loop {a[k]!r} vs cosim {b[k]!r}"


def test_fmpy_loop_reproduces_cosim_crane_pi(cosim_bin, tmp_path):
    path = SCENARIOS / "crane_pi.toml"
    scenario = tomllib.loads(path.read_text())
    theirs = cosim_run(cosim_bin, path, tmp_path / "run")
    ours = run_like_the_engine(scenario, path.parent)
    assert_reproduces(ours, theirs)
    # The run is the experiment: the disturbance is on the plant input, and x reaches 0.27 m.
    t, ux, u = ours["time"], ours["plant.ux"], ours["pi_x.u"]
    on = (t >= 5.0) & (t < t[-1])
    assert np.all(ux[on] == u[on] + 0.3) and np.all(ux[t < 5.0] == u[t < 5.0])
    assert abs(ours["plant.x"][-1] - 0.27) < 0.03 * 0.27


def absolute_copy(path: Path, tmp_path: Path) -> Path:
    """A copy of the scenario with its relative paths made absolute (so --out can be anywhere)."""
    text = path.read_text().replace('"../', f'"{path.parent}/../')
    copy = tmp_path / path.name
    copy.write_text(text)
    return copy


def test_fmpy_loop_reproduces_cosim_neuroarm_pid_fast(cosim_bin, tmp_path):
    """neuroarm_pid_fast, first 3 s: computed torque + three λ-PIDs on neuroarm_torque.fmu.

    Everything is as in the file: q3(0) = π/4 through the FMU's `initial_position.q3`, the PID
    parameters as start values, the references, λ = 0.1, and the load step on joint 1 at 2 s,
    which the plant FMU applies as the native plant does (a joint force, MuJoCo's
    qfrc_applied) through its `load.q1` / `load_time.q1` parameters. 3 s (3000 steps of 1 ms)
    cover the step response and the load's rejection.
    """
    copy = absolute_copy(SCENARIOS / "neuroarm_pid_fast.toml", tmp_path)
    scenario = tomllib.loads(copy.read_text())
    assert scenario["plant"]["load"][0]["time"] < 3.0
    scenario["run"]["stop_time"] = 3.0
    theirs = cosim_run(cosim_bin, copy, tmp_path / "run", "--stop-time", "3")
    ours = run_like_the_engine(scenario, copy.parent)
    assert_reproduces(ours, theirs)
    assert ours["plant.q3"][0] == pytest.approx(np.pi / 4, abs=1e-15)
    t = ours["time"]
    for j in (1, 2, 3):
        settled = ours[f"plant.q{j}"][(t > 1.5) & (t < 2.0)]
        assert np.all(abs(settled - 1.0) < 0.05), f"q{j} does not approach qd = 1 rad"
    # The load moves joint 1 away from the reference, and the loop pulls it back.
    q1 = ours["plant.q1"]
    assert np.max(abs(q1[t > 2.0] - 1.0)) > np.max(abs(q1[(t > 1.5) & (t < 2.0)] - 1.0))


# --- (b) libcosim's master --------------------------------------------------------------------

def test_libcosimpy_runs_crane_pi(tmp_path):
    """crane3d.fmu + pi.fmu coupled by libcosim's fixed-step algorithm, the crane_pi experiment
    with the disturbance: pi.r steps to 0.27 m at 0.5 s (an `override` scenario event) and the
    0.3 input disturbance from 5 s is a `bias` event on the crane's ux input, which libcosim
    adds onto the value the connection delivers. libcosim steps the slaves Jacobi-like (all from
    the same instant, outputs exchanged after the step), so ux lags pi.u by one step, unlike
    the engine; the loop still settles on the reference."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.WARNING)
    scenario = tomllib.loads((SCENARIOS / "crane_pi.toml").read_text())
    (pi_section,) = scenario["controller"]
    (reference,) = scenario["reference"]
    (disturbance,) = scenario["disturbance"]
    h, stop = scenario["run"]["step"], scenario["run"]["stop_time"]
    crane, pi = plant_fmu("crane3d"), plant_fmu("pi")
    vr = {
        "crane": {v.name: v.valueReference for v in read_model_description(str(crane)).modelVariables},
        "pi": {v.name: v.valueReference for v in read_model_description(str(pi)).modelVariables},
    }
    step_ns = round(h * 1e9)
    execution = CosimExecution.from_step_size(step_size=step_ns)
    c = execution.add_local_slave(CosimLocalSlave(fmu_path=str(crane), instance_name="crane"))
    p = execution.add_local_slave(CosimLocalSlave(fmu_path=str(pi), instance_name="pi_x"))
    assert c >= 0 and p >= 0
    assert execution.connect_real_variables(p, vr["pi"]["u"], c, vr["crane"]["ux"]) == 0
    assert execution.connect_real_variables(c, vr["crane"]["x"], p, vr["pi"]["y"]) == 0
    for name, value in pi_section["parameters"].items():
        if isinstance(value, bool):
            assert execution.boolean_initial_value(p, vr["pi"][name], value)
        else:
            assert execution.real_initial_value(p, vr["pi"][name], float(value))
    r = reference["signal"]
    d = disturbance["signal"]
    assert r["kind"] == d["kind"] == "step" and disturbance["target"] == "plant.ux"
    events = {
        "description": "crane_pi: reference step and input disturbance",
        "events": [
            {"time": r["time"], "model": "pi_x", "variable": "r", "action": "override",
             "value": r["final"]},
            {"time": d["time"], "model": "crane", "variable": "ux", "action": "bias",
             "value": d["final"]},
        ],
        "end": stop,
    }
    events_file = tmp_path / "crane_pi.json"
    events_file.write_text(json.dumps(events))
    manager = CosimManipulator.create_scenario_manager()
    assert execution.add_manipulator(manipulator=manager)
    assert execution.load_scenario(manager, str(events_file))
    last = CosimObserver.create_last_value()
    series = CosimObserver.create_time_series()
    assert execution.add_observer(observer=last) and execution.add_observer(observer=series)
    for slave, name in [(c, "ux"), (p, "u"), (p, "r")]:
        series.start_time_series(slave, value_reference=vr["crane" if slave == c else "pi"][name],
                                 variable_type=CosimVariableType.REAL)
    steps = round(stop / h)
    assert execution.simulate_until(target_time=steps * step_ns)
    assert execution.status().current_time == steps * step_ns

    (x_final,) = last.last_real_values(c, [vr["crane"]["x"]])
    assert abs(x_final - reference["signal"]["final"]) < 0.02 * reference["signal"]["final"], x_final

    # The events acted: samples of steps 1 … N (libcosimpy drops samples of step number 0).
    def samples(slave, name):
        times, numbers, values = series.time_series_real_samples(
            slave, vr["crane" if slave == c else "pi"][name], from_step=1, sample_count=steps)
        assert list(numbers) == list(range(1, steps + 1))
        return np.array(times) * 1e-9, np.array(values)

    t, ux = samples(c, "ux")
    _, u = samples(p, "u")
    _, ref = samples(p, "r")
    assert np.all(ref[t < r["time"] - h / 2] == 0.0) and np.all(ref[t > r["time"] + 1.5 * h] == r["final"])
    # ux is pi.u of the step before (Jacobi), plus the bias from the disturbance time on.
    lag = ux[1:] - u[:-1]
    before, after = t[1:] < d["time"] - h / 2, t[1:] > d["time"] + 1.5 * h
    assert np.all(np.abs(lag[before]) < 1e-12), lag[before]
    assert np.all(np.abs(lag[after] - d["final"]) < 1e-12), lag[after]
