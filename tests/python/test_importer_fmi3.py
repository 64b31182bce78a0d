"""FMI 3.0 Co-Simulation FMUs in `cosim run`, alone and next to FMI 2.0 ones in one system: the
description's fmiVersion decides which API drives each. Checked against FMPy's FMI 3 simulation
of the same FMU (`simulate_fmu`, `fmi3.FMU3Slave`): Float64, Float32, Int32, Boolean and
Enumeration outputs, a Float64 input, Float32 and Float64 parameters; `terminateSimulation` ends
the run cleanly with the FMU's reason; an early return nobody allowed fails the run naming it; a
clocked FMU is refused at load naming event mode.

The FMU is c_fmus/ramp3.c, built here against the FMI 3.0 headers FMPy ships; the FMI 2 FMU
beside it is c_fmus/ends_early.c (test_importer_fmu_ends.py)."""
from __future__ import annotations

import csv
import json
import subprocess
import textwrap

import pytest

import c_fmu
from test_importer_fmu_ends import DESCRIPTION as ENDS_EARLY

H = 0.1
STOP = 2.0
U = 0.5
GAIN = 2.5

DESCRIPTION = '''<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="ramp3" instantiationToken="{2b7c9e1a-4d3f-4a8b-9c6e-1f0a2b3c4d5e}"
    variableNamingConvention="flat">
  <CoSimulation modelIdentifier="ramp3" canHandleVariableCommunicationStepSize="true"
      canGetAndSetFMUState="true" canSerializeFMUState="true"/>
  <TypeDefinitions>
    <EnumerationType name="Mode"><Item name="a" value="1"/><Item name="b" value="2"/><Item name="c" value="3"/></EnumerationType>
  </TypeDefinitions>
  <DefaultExperiment startTime="0" stopTime="2" stepSize="0.1"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="u" valueReference="1" causality="input" start="0"/>
    <Float64 name="x" valueReference="2" causality="output" initial="exact" start="0"/>
    <Float32 name="gain" valueReference="3" causality="parameter" variability="fixed" start="1.5"/>
    <Float32 name="y" valueReference="4" causality="output" initial="exact" start="0"/>
    <Int32 name="count" valueReference="5" causality="output" variability="discrete" initial="exact" start="0"/>
    <Boolean name="even" valueReference="6" causality="output" variability="discrete" initial="exact" start="true"/>
    <Enumeration name="mode" declaredType="Mode" valueReference="7" causality="output" variability="discrete" initial="exact" start="1"/>
    <Float64 name="t_end" valueReference="8" causality="parameter" variability="fixed" start="100"/>
    <Boolean name="early" valueReference="9" causality="parameter" variability="fixed" start="false"/>
    <UInt64 name="rows" valueReference="10" causality="structuralParameter" variability="fixed" start="2"/>
    <Float64 name="w" valueReference="11" causality="input" start="0 0 0"><Dimension start="3"/></Float64>
    <Float64 name="k" valueReference="12" causality="parameter" variability="fixed" start="1 2"><Dimension valueReference="10"/></Float64>
    <Float64 name="z" valueReference="13" causality="output" initial="exact" start="0 0 0 0 0 0"><Dimension valueReference="10"/><Dimension start="3"/></Float64>
    <Int64 name="scale" valueReference="14" causality="parameter" variability="fixed" start="0"/>
    <Int64 name="big" valueReference="15" causality="output" variability="discrete" initial="exact" start="0"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="2" dependencies=""/>
    <Output valueReference="4" dependencies=""/>
    <Output valueReference="5" dependencies=""/>
    <Output valueReference="6" dependencies=""/>
    <Output valueReference="7" dependencies=""/>
    <Output valueReference="13" dependencies=""/>
    <Output valueReference="15" dependencies=""/>
  </ModelStructure>
</fmiModelDescription>
'''

OUTPUTS = ["x", "y", "count", "even", "mode"]
REASON = "t_end = 1 s reached: nothing to simulate beyond it"


@pytest.fixture(scope="module")
def fmu3(tmp_path_factory):
    return c_fmu.build("ramp3", DESCRIPTION, tmp_path_factory.mktemp("c_fmu") / "ramp3.fmu")


@pytest.fixture(scope="module")
def fmu2(tmp_path_factory):
    return c_fmu.build("ends_early", ENDS_EARLY, tmp_path_factory.mktemp("c_fmu") / "ends_early.fmu")


def run(cosim_bin, tmp_path, body: str) -> subprocess.CompletedProcess:
    return c_fmu.cosim_run(cosim_bin, tmp_path, textwrap.dedent(f'''
        name = "fmi3"
        [run]
        stop_time = {STOP}
        step = {H}
        [[reference]]
        name = "u"
        unit = "1"
        signal = {{ kind = "constant", value = {U} }}
    ''') + textwrap.dedent(body))


def three(fmu3, parameters: str) -> str:
    return f'''
        [[fmu]]
        name = "three"
        path = "{fmu3}"
        parameters = {parameters}
        [[connection]]
        from = "ref.u"
        to = "three.u"
    '''


def rows(path):
    with open(path, newline="") as f:
        return [{k.split(" [")[0]: float(v) for k, v in r.items()} for r in csv.DictReader(f)]


def fmpy_run(fmu3, **start):
    return c_fmu.fmpy_simulate(fmu3, stop_time=STOP, output_interval=H,
                        start_values={"u": U, "gain": GAIN, **start}, output=OUTPUTS)


def same_as_fmpy(got, ref, times=True):
    """The counts, flags and modes exactly; x and y (single precision) to their rounding: the
    two masters round the communication step differently in the last bit (FMPy: the difference
    of two points; cosim: k·h), and x integrates the step it is given."""
    for k, (a, b) in enumerate(zip(got, ref)):
        assert a["time"] == b["time"] or not times, k
        for name in ["count", "even", "mode"]:
            assert a[f"three.{name}"] == float(b[name]), (k, name)
        assert a["three.x"] == pytest.approx(float(b["x"]), rel=1e-12), k
        assert a["three.y"] == pytest.approx(float(b["y"]), rel=1e-6), k


def test_the_test_fmu_is_valid_fmi3(fmu3):
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(fmu3)) == []


def test_an_fmi3_fmu_runs_as_fmpy_runs_it(cosim_bin, tmp_path, fmu3):
    proc = run(cosim_bin, tmp_path, three(fmu3, f"{{ gain = {GAIN} }}"))
    assert proc.returncode == 0, proc.stderr
    assert "warning" not in proc.stderr, proc.stderr
    got = rows(tmp_path / "out" / "signals.csv")
    ref = fmpy_run(fmu3)
    assert len(got) == len(ref) == round(STOP / H) + 1
    same_as_fmpy(got, ref)
    assert [r["three.mode"] for r in got[:4]] == [1, 2, 3, 1]


def test_fmi3_and_fmi2_fmus_run_in_one_system(cosim_bin, tmp_path, fmu3, fmu2):
    proc = run(cosim_bin, tmp_path, three(fmu3, f"{{ gain = {GAIN} }}") + two(fmu2, "three.x"))
    assert proc.returncode == 0, proc.stderr
    got = rows(tmp_path / "out" / "signals.csv")
    same_as_fmpy(got, fmpy_run(fmu3))
    integrates(got, "three.x")


def two(fmu2, source: str) -> str:
    """The FMI 2 FMU `two`, integrating `source`."""
    return f'''
        [[fmu]]
        name = "two"
        path = "{fmu2}"
        parameters = {{ t_end = 100.0 }}
        [[connection]]
        from = "{source}"
        to = "two.u"
    '''


def integrates(got, source: str):
    """The FMI 2 FMU integrated `source`, fed at each communication point."""
    total = 0.0
    for k, r in enumerate(got):
        assert r["two.x"] == pytest.approx(total, rel=1e-12, abs=1e-15), k
        total += r[source] * H


def test_terminate_simulation_ends_the_run_at_its_time_with_its_reason(cosim_bin, tmp_path, fmu3):
    proc = run(cosim_bin, tmp_path, three(fmu3, f"{{ gain = {GAIN}, t_end = 1.0 }}"))
    assert proc.returncode == 0, proc.stderr
    note = f"terminated by the FMU 'three' at t = 1 s: {REASON}"
    assert f"cosim: the run was {note}" in proc.stderr, proc.stderr
    outcome = json.loads((tmp_path / "out" / "run.json").read_text())["outcome"]
    assert outcome["state"] == "terminated" and outcome["note"] == note, outcome
    got = rows(tmp_path / "out" / "signals.csv")
    assert outcome["rows"] == len(got) == 11 and got[-1]["time"] == 1.0
    ref = fmpy_run(fmu3, t_end=1.0)
    # FMPy records one more row after the terminating step, at t + h, with the values of t.
    assert len(ref) == len(got) + 1
    same_as_fmpy(got, ref[:-1])
    same_as_fmpy(got[-1:], ref[-1:], times=False)


def test_an_unallowed_early_return_fails_the_run_naming_it(cosim_bin, tmp_path, fmu3):
    proc = run(cosim_bin, tmp_path, three(fmu3, "{ t_end = 1.0, early = true }"))
    assert proc.returncode != 0
    assert "fmi3DoStep on instance 'three' from t = 1 s returned early at t = 1 s" in proc.stderr, \
        proc.stderr
    assert "earlyReturnAllowed = false" in proc.stderr, proc.stderr


def test_a_clocked_fmu_is_refused_naming_event_mode(cosim_bin, tmp_path):
    clocked = DESCRIPTION.replace(
        '<Float64 name="t_end"',
        '<Clock name="tick" valueReference="10" causality="input" variability="discrete" '
        'intervalVariability="triggered"/>\n    <Float64 name="t_end"')
    fmu = c_fmu.build("ramp3", clocked, tmp_path / "clocked.fmu")
    proc = run(cosim_bin, tmp_path, three(fmu, "{}"))
    assert proc.returncode != 0
    assert "variable 'tick' is or uses a clock" in proc.stderr, proc.stderr
    assert "event mode" in proc.stderr, proc.stderr


def test_array_elements_are_ports_as_fmpy_reads_the_arrays(cosim_bin, tmp_path, fmu3, fmu2):
    """w (input [3]) and k (parameter [rows], rows a structural parameter) are set element by
    element, z ([rows][3]) is recorded element by element, row-major and 1-based, and one
    element feeds the FMI 2 FMU."""
    proc = run(cosim_bin, tmp_path, f'''
        [[reference]]
        name = "w1"
        unit = "1"
        signal = {{ kind = "constant", value = 1.5 }}
        [[reference]]
        name = "w3"
        unit = "1"
        signal = {{ kind = "constant", value = -4.0 }}
        [[fmu]]
        name = "three"
        path = "{fmu3}"
        parameters = {{ "k[2]" = 10.0 }}
        [[connection]]
        from = "ref.w1"
        to = "three.w[1]"
        [[connection]]
        from = "ref.w3"
        to = "three.w[3]"
    ''' + two(fmu2, "three.z[2][3]"))
    assert proc.returncode == 0, proc.stderr
    got = rows(tmp_path / "out" / "signals.csv")
    ref = c_fmu.fmpy_simulate(fmu3, stop_time=STOP, output_interval=H,
                              start_values={"w": [1.5, 0.0, -4.0], "k": [1.0, 10.0]},
                              output=["z"])
    assert len(got) == len(ref)
    for k, (a, b) in enumerate(zip(got, ref)):
        for i in range(2):
            for j in range(3):
                assert a[f"three.z[{i + 1}][{j + 1}]"] == b["z"][i][j], (k, i, j)
    assert got[-1]["three.z[2][3]"] == -40.0 and got[-1]["three.z[1][1]"] == 1.5
    integrates(got, "three.z[2][3]")


def test_a_wide_integer_the_bus_cannot_carry_is_an_error_naming_it(cosim_bin, tmp_path, fmu3):
    """big = count * 2^30 (Int64) leaves the 32-bit Integer ports at the second step: the run
    stops naming the variable and its value, it does not record a changed number."""
    proc = run(cosim_bin, tmp_path, three(fmu3, f"{{ scale = {2 ** 30} }}"))
    assert proc.returncode != 0
    assert f"{2 ** 31} does not fit 'big' of instance 'three' (an FMI 3 Int64)" in proc.stderr, \
        proc.stderr


def test_a_truncated_description_names_the_element_and_line(cosim_bin, tmp_path):
    cut = DESCRIPTION[:DESCRIPTION.index('<Float64 name="t_end"')]
    fmu = c_fmu.build("ramp3", cut, tmp_path / "cut.fmu")
    proc = run(cosim_bin, tmp_path, three(fmu, "{}"))
    assert proc.returncode != 0
    line = cut.count("\n") + 1
    assert f"not well-formed XML at line {line}" in proc.stderr, proc.stderr
    assert "inside <ModelVariables> opened at line 10" in proc.stderr, proc.stderr


def test_a_mismatched_description_names_the_element_and_line(cosim_bin, tmp_path):
    # The Float32 gain closed as a Float64.
    bad = DESCRIPTION.replace('start="1.5"/>', 'start="1.5"></Float64>', 1)
    fmu = c_fmu.build("ramp3", bad, tmp_path / "bad.fmu")
    proc = run(cosim_bin, tmp_path, three(fmu, "{}"))
    assert proc.returncode != 0
    line = bad[:bad.index("</Float64>")].count("\n") + 1
    assert f"not well-formed XML at line {line}" in proc.stderr, proc.stderr
    assert "expected 'Float32' tag, not 'Float64'" in proc.stderr, proc.stderr
    assert f"inside <Float32> opened at line {line}" in proc.stderr, proc.stderr


def test_unknown_vendor_attributes_are_warnings(cosim_bin, tmp_path):
    odd = DESCRIPTION.replace('<Float64 name="x"', '<Float64 vendor:tag="7" name="x"').replace(
        '<fmiModelDescription ', '<fmiModelDescription xmlns:vendor="urn:v" ')
    odd = odd.replace('<Float64 name="u"', '<Float64 acmeHint="1" name="u"')
    fmu = c_fmu.build("ramp3", odd, tmp_path / "odd.fmu")
    proc = run(cosim_bin, tmp_path, three(fmu, f"{{ gain = {GAIN} }}"))
    assert proc.returncode == 0, proc.stderr
    assert "warning" in proc.stderr and "'acmeHint' is not FMI 3.0 (on 'u')" in proc.stderr, \
        proc.stderr
    same_as_fmpy(rows(tmp_path / "out" / "signals.csv"), fmpy_run(fmu3_of(tmp_path)))


def fmu3_of(tmp_path):
    return c_fmu.build("ramp3", DESCRIPTION, tmp_path / "ramp3.fmu")


def test_a_snapshot_of_an_fmi3_fmu_restores_bitwise_and_in_a_fresh_instance(fmu3):
    """fmi3GetFMUState/SetFMUState and the serialization behind the whole-system snapshot:
    run on, restore, rerun gives the same rows to the bit; the serialized snapshot restored in
    a fresh instance gives them again."""
    import numpy as np

    import cosim

    system = cosim.System(step=H, stop_time=STOP)
    system.add_fmu("three", fmu3, parameters={"gain": GAIN, "k[2]": 10.0})
    sim = system.instantiate()
    sim.set("three.u", U)
    sim.set("three.w[2]", 3.0)
    sim.run(until=1.0)
    s = sim.snapshot()
    a = sim.run().to_numpy()
    sim.restore(s)
    b = sim.run().to_numpy()
    assert np.array_equal(a, b)
    data = bytes(s)
    sim.close()
    fresh = system.instantiate()
    fresh.restore(cosim.Snapshot.from_bytes(data))
    c = fresh.run().to_numpy()
    fresh.close()
    assert c.shape[0] == round((STOP - 1.0) / H) + 1
    assert np.array_equal(c, a[-c.shape[0]:])
    # The state carried the array: z[2][2] = k[2]·w[2].
    assert a[-1][list(sim.signals).index("three.z[2][2]")] == 30.0
