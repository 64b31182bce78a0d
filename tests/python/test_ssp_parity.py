"""`cosim run system.ssp --algorithm jacobi` against libcosim on the same archive.

Each scenario is exported with `cosim export-ssp`, run in libcosimpy (`from_ssp_file`, the
base step of its osp:FixedStepAlgorithm annotation) and in `cosim run`. The plant's outputs
must agree to 1e-9 after every communication step (in practice they are the same doubles: the
same FMU binaries, the same inputs, libcosim's integer-nanosecond time points and its
initialization; see orchestrator/core/src/engine.rs, "Jacobi").
"""

from __future__ import annotations

import csv
import subprocess
from pathlib import Path

import numpy as np
import pytest

from conftest import ROOT, plant_fmu

CASES = {
    # scenario: (export overrides, step [ns], stop [ns], probes)
    "crane_pi": ([], 10_000_000, 10_000_000_000, ["plant.x", "pi_x.u"]),
    "neuroarm_pid_fast": (["--set", "run.stop_time=3"], 1_000_000, 3_000_000_000,
                          ["plant.q1", "plant.q2", "plant.q3", "ct.tau1"]),
}
FMUS = {"crane_pi": ["crane3d", "pi", "waveform", "sum"],
        "neuroarm_pid_fast": ["neuroarm_torque", "pid", "computed_torque", "waveform"]}


def libcosim_run(ssp: Path, steps: int, stop_ns: int, probes: list[str]) -> dict[str, np.ndarray]:
    """The probes after each of steps 1 … N."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.WARNING)
    execution = CosimExecution.from_ssp_file(str(ssp))
    slaves = {s.name.decode(): s.index for s in execution.slave_infos()}
    series = CosimObserver.create_time_series(buffer_size=steps + 10)
    assert execution.add_observer(observer=series)
    refs = {}
    for probe in probes:
        slave, var = probe.split(".")
        (v,) = [v for v in execution.slave_variables(slaves[slave]) if v.name.decode() == var]
        refs[probe] = (slaves[slave], v.reference)
        series.start_time_series(slaves[slave], value_reference=v.reference,
                                 variable_type=CosimVariableType.REAL)
    assert execution.simulate_until(target_time=stop_ns)
    out = {}
    for probe, (slave, vr) in refs.items():
        _, numbers, values = series.time_series_real_samples(slave, vr, from_step=1,
                                                             sample_count=steps)
        assert list(numbers) == list(range(1, steps + 1))
        out[probe] = np.array(values)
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


@pytest.mark.parametrize("scenario", sorted(CASES))
def test_cosim_jacobi_matches_libcosim_at_every_step(scenario, cosim_bin, tmp_path):
    for fmu in FMUS[scenario]:
        plant_fmu(fmu)
    overrides, h_ns, stop_ns, probes = CASES[scenario]
    steps = stop_ns // h_ns
    ssp = tmp_path / f"{scenario}.ssp"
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
        err = float(np.max(np.abs(ours[probe][1:] - lib[probe])))
        print(f"{scenario} {probe}: max |cosim - libcosim| = {err:.3g}")
        assert err <= 1e-9, (probe, err)
