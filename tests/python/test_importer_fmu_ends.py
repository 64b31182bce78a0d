"""An FMU that ends the simulation as FMI 2.0 lets it (§4.2.3: fmi2DoStep returns fmi2Discard, and
fmi2GetBooleanStatus(fmi2Terminated) is then fmi2True) ends the run there: `cosim run` exits 0 with
the outcome `terminated`, the FMU's logged reason in run.json and on stderr, and the rows up to
that time; FMPy ends the same FMU at the same time with the same values. A Discard that does not
end the simulation stays an error that says why.

The FMU is c_fmus/ends_early.c, built here against the FMI 2.0 headers FMPy ships."""
from __future__ import annotations

import csv
import json
import subprocess

import pytest

import c_fmu

H = 0.1
STOP = 5.0
T_END = 3.0
U = 0.5

DESCRIPTION = f'''<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="ends_early" guid="{{5f0e6a52-8d3c-4b7e-9a51-3c2d1e0f4a10}}"
    variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="ends_early" canHandleVariableCommunicationStepSize="true"/>
  <DefaultExperiment startTime="0" stopTime="{STOP}" stepSize="{H}"/>
  <ModelVariables>
    <ScalarVariable name="t_end" valueReference="0" causality="parameter" variability="fixed"><Real start="{T_END}"/></ScalarVariable>
    <ScalarVariable name="u" valueReference="1" causality="input"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="x" valueReference="2" causality="output" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="t" valueReference="3" causality="output" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="terminates" valueReference="0" causality="parameter" variability="fixed"><Boolean start="true"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="3" dependencies=""/><Unknown index="4" dependencies=""/></Outputs>
  </ModelStructure>
</fmiModelDescription>
'''

REASON = "t_end = 3 s reached: nothing to simulate beyond it"


@pytest.fixture(scope="module")
def fmu(tmp_path_factory):
    return c_fmu.build("ends_early", DESCRIPTION, tmp_path_factory.mktemp("c_fmu") / "ends_early.fmu")


def run(cosim_bin, tmp_path, fmu, parameters: str = "{}") -> subprocess.CompletedProcess:
    return c_fmu.cosim_run(cosim_bin, tmp_path, f'''
        name = "ends"
        [run]
        stop_time = {STOP}
        step = {H}
        [[reference]]
        name = "u"
        unit = "1"
        signal = {{ kind = "constant", value = {U} }}
        [[fmu]]
        name = "ends"
        path = "{fmu}"
        parameters = {parameters}
        [[connection]]
        from = "ref.u"
        to = "ends.u"
    ''')


def rows(path):
    with open(path, newline="") as f:
        return [{k.split(" [")[0]: float(v) for k, v in r.items()} for r in csv.DictReader(f)]


def test_the_fmu_ends_the_run_at_its_time_with_its_reason(cosim_bin, tmp_path, fmu):
    proc = run(cosim_bin, tmp_path, fmu)
    assert proc.returncode == 0, proc.stderr
    assert "warning" not in proc.stderr, proc.stderr
    note = f"terminated by the FMU 'ends' at t = 3 s: {REASON}"
    assert f"cosim: the run was {note}; what ran is in out" in proc.stderr, proc.stderr
    assert "3 s simulated" in proc.stdout, proc.stdout
    outcome = json.loads((tmp_path / "out" / "run.json").read_text())["outcome"]
    assert outcome["state"] == "terminated" and outcome["error"] is None, outcome
    assert outcome["note"] == note
    assert outcome["terminated_by"] == {"component": "ends", "time": T_END, "reason": REASON,
                                        "last_successful_time": T_END}
    got = rows(tmp_path / "out" / "signals.csv")
    # Points 0 … 3 s: the step from 3 s was the FMU's last, discarded; nothing after it.
    assert outcome["rows"] == len(got) == round(T_END / H) + 1
    assert got[-1]["time"] == T_END


def test_fmpy_ends_the_same_fmu_at_the_same_time_with_the_same_rows(cosim_bin, tmp_path, fmu):
    proc = run(cosim_bin, tmp_path, fmu)
    assert proc.returncode == 0, proc.stderr
    got = rows(tmp_path / "out" / "signals.csv")
    ref = c_fmu.fmpy_simulate(fmu, stop_time=STOP, output_interval=H, start_values={"u": U},
                       output=["x", "t"])
    # FMPy samples the FMU once more at fmi2LastSuccessfulTime (3 s) after the Discard, then
    # stops: its last two rows are both at 3 s, with the same values.
    assert list(ref["time"][-2:]) == [T_END, T_END]
    assert list(ref[-1]) == list(ref[-2])
    ref = ref[:-1]
    assert len(ref) == len(got)
    for k, (a, b) in enumerate(zip(got, ref)):
        # The two masters round the communication step differently in the last bit (FMPy: the
        # difference of two points; cosim: k·h), and x integrates the step it is given.
        assert a["time"] == b["time"], k
        assert (a["ends.x"], a["ends.t"]) == pytest.approx((b["x"], b["t"]), rel=1e-12), k
    # x' = u: the FMU integrated the input up to where it ended.
    assert got[-1]["ends.x"] == pytest.approx(U * T_END, rel=1e-12)


def test_a_discard_that_does_not_end_the_simulation_fails_the_run_saying_why(cosim_bin, tmp_path,
                                                                             fmu):
    proc = run(cosim_bin, tmp_path, fmu, "{ terminates = false }")
    assert proc.returncode != 0
    assert "returned fmi2Discard for the step from t = 3 s by 0.1 s" in proc.stderr, proc.stderr
    assert "fmi2GetBooleanStatus(fmi2Terminated) is fmi2False" in proc.stderr, proc.stderr
    assert f"[logStatusDiscard] {REASON}" in proc.stderr, proc.stderr
    outcome = json.loads((tmp_path / "out" / "run.json").read_text())["outcome"]
    assert outcome["state"] == "failed" and "fmi2Discard" in outcome["error"], outcome
    assert "terminated_by" not in outcome and "note" not in outcome
