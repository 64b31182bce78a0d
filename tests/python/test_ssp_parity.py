"""`cosim run system.ssp --algorithm jacobi` against libcosim on the same archive.

Each scenario is exported with `cosim export-ssp`, run in libcosimpy (`from_ssp_file`, the
base step of its osp:FixedStepAlgorithm annotation, each component's osp:StepSizeHint as its
decimation factor) and in `cosim run`. The probed outputs must be the same doubles, bit for bit,
after every communication step: the same FMU binaries get the same inputs at libcosim's
integer-nanosecond time points after its initialization (orchestrator/core/src/engine/mod.rs,
"Jacobi"), so any difference at all is a difference of the master. The cases include components
with a step multiple m (stepping every m base steps by m·h, outputs held in between): the PI of
crane_pi every 5 steps against the crane, and fmu_chain, whose PI steps at 10× the base step.
"""

from __future__ import annotations

import csv
import subprocess
from pathlib import Path

import numpy as np
import pytest

from conftest import ROOT, plant_fmu

CASES = {
    # case: (scenario, export overrides, step [ns], stop [ns], probes)
    "crane_pi": ("crane_pi", [], 10_000_000, 10_000_000_000, ["plant.x", "pi_x.u"]),
    "neuroarm_pid_fast": ("neuroarm_pid_fast", ["--set", "run.stop_time=3"], 1_000_000, 3_000_000_000,
                          ["plant.q1", "plant.q2", "plant.q3", "ct.tau1"]),
    # Step multiples: the crane's PI every 5th step; on the NeuroArm the computed torque every
    # 2nd step and the first joint's PID every 4th, the others at every step.
    "crane_pi_pi_every_5": ("crane_pi", ["--set", "controller.pi_x.step_multiple=5"], 10_000_000,
                            10_000_000_000, ["plant.x", "pi_x.u"]),
    "neuroarm_pid_fast_multiples": ("neuroarm_pid_fast", [
        "--set", "run.stop_time=3", "--set", "controller.ct.step_multiple=2",
        "--set", "controller.pid1.step_multiple=4"], 1_000_000, 3_000_000_000,
        ["plant.q1", "plant.q2", "ct.tau1", "pid1.u", "pid2.u"]),
}
FMUS = {"crane_pi": ["crane3d", "pi", "waveform", "sum"],
        "neuroarm_pid_fast": ["neuroarm_torque", "pid", "computed_torque", "waveform"]}
#: Per case, the components with a step multiple m ≠ 1: libcosim samples them every m-th step.
MULTIPLES = {"crane_pi_pi_every_5": {"pi_x": 5},
             "neuroarm_pid_fast_multiples": {"ct": 2, "pid1": 4}}


def libcosim_run(ssp: Path, steps: int, stop_ns: int, probes: list[str]) -> dict[str, np.ndarray]:
    """Each probe after each of steps 1 … N. libcosim samples a component when its step ends
    (every m-th step for a decimation factor m) and its outputs hold in between, so the value
    after step n is that of the last sample at or before n; before a decimated component's first
    step ends, it is the value after initialization, which libcosim's last-value observer still
    shows after the first base step."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.WARNING)
    execution = CosimExecution.from_ssp_file(str(ssp))
    slaves = {s.name.decode(): s.index for s in execution.slave_infos()}
    series = CosimObserver.create_time_series(buffer_size=steps + 10)
    last = CosimObserver.create_last_value()
    assert execution.add_observer(observer=series) and execution.add_observer(observer=last)
    refs = {}
    for probe in probes:
        slave, var = probe.split(".")
        (v,) = [v for v in execution.slave_variables(slaves[slave]) if v.name.decode() == var]
        refs[probe] = (slaves[slave], v.reference)
        series.start_time_series(slaves[slave], value_reference=v.reference,
                                 variable_type=CosimVariableType.REAL)
    assert execution.step(1)
    after_first = {p: last.last_real_values(slave, [vr])[0] for p, (slave, vr) in refs.items()}
    assert execution.simulate_until(target_time=stop_ns)
    out = {}
    for probe, (slave, vr) in refs.items():
        _, numbers, values = series.time_series_real_samples(slave, vr, from_step=1,
                                                             sample_count=steps)
        numbers, values = np.array(numbers), np.array(values)
        assert len(numbers) > 0 and numbers[-1] == steps, (probe, numbers)
        if numbers[0] > 1:  # held from initialization until its first step ends
            numbers, values = np.array([0, *numbers]), np.array([after_first[probe], *values])
        else:
            assert after_first[probe] == values[0], probe
        # The sample in effect after step n (1 … N): the last one taken at or before n.
        out[probe] = values[np.searchsorted(numbers, np.arange(1, steps + 1), side="right") - 1]
        out[f"{probe} samples"] = numbers[numbers > 0]
    return out


def cosim_run(cosim_bin: Path, ssp: Path, out: Path) -> dict[str, np.ndarray]:
    proc = subprocess.run([str(cosim_bin), "run", str(ssp), "--algorithm", "jacobi",
                           "--no-telemetry", "-q", "--out", str(out)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    with open(out / "signals.csv") as f:
        rows = csv.reader(f)
        names = [h.split(" [")[0] for h in next(rows)]
        data = np.array([[float(x) for x in row] for row in rows])
    return {name: data[:, i] for i, name in enumerate(names)}


def bits(x: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(x, dtype=np.float64).view(np.uint64)


@pytest.mark.parametrize("case", sorted(CASES))
def test_cosim_jacobi_matches_libcosim_at_every_step(case, cosim_bin, tmp_path):
    scenario, overrides, h_ns, stop_ns, probes = CASES[case]
    for fmu in FMUS[scenario]:
        plant_fmu(fmu)
    steps = stop_ns // h_ns
    ssp = tmp_path / f"{case}.ssp"
    proc = subprocess.run([str(cosim_bin), "export-ssp", str(ROOT / "scenarios" / f"{scenario}.toml"),
                           "-o", str(ssp), "-q", *overrides],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    lib = libcosim_run(ssp, steps, stop_ns, probes)
    ours = cosim_run(cosim_bin, ssp, tmp_path / "out")
    # Row k is t_k = k·h_ns/1e9; libcosim's sample n is after step n, at t_n.
    assert len(ours["time"]) == steps + 1
    assert np.array_equal(ours["time"][1:], np.arange(1, steps + 1) * h_ns / 1e9)
    for probe in probes:
        differ = np.flatnonzero(bits(ours[probe][1:]) != bits(lib[probe]))
        err = float(np.max(np.abs(ours[probe][1:] - lib[probe])))
        every = steps // len(lib[f"{probe} samples"])
        print(f"{case} {probe}: sampled by libcosim every {every} steps, {len(differ)} of "
              f"{steps} steps differ, max |cosim - libcosim| = {err:.3g}")
        assert len(differ) == 0, (probe, f"first after step {differ[0] + 1}", err)
        # The step multiple took effect in libcosim too: the component was sampled at the end of
        # each of its steps only.
        m = MULTIPLES.get(case, {}).get(probe.split(".")[0], 1)
        assert np.array_equal(lib[f"{probe} samples"], np.arange(m, steps + 1, m)), probe
