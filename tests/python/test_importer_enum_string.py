"""Enumeration and String ports of an FMI 2.0 FMU in `cosim run`. An Enumeration is an integer
signal: recorded, connectable to another Enumeration (or Integer) port, settable as a parameter,
with the values FMPy reads from the same FMU. A String port carries text, which the bus does
not: the run names it in a note as not recorded, and a connection to one is refused naming it
and the fix. Nothing is dropped without a word.

The FMU is c_fmus/labels.c, built here against the FMI 2.0 headers FMPy ships: `mode` cycles
1, 2, 3 from `start`, `echo` repeats the input `level` after each step, `label` is text."""
from __future__ import annotations

import csv
import subprocess
import textwrap

import pytest

import c_fmu

H = 0.1
STOP = 1.0
START = 1

DESCRIPTION = '''<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="labels" guid="{8c1d2e3f-4a5b-4c6d-9e7f-0a1b2c3d4e5f}"
    variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="labels" canHandleVariableCommunicationStepSize="true"/>
  <TypeDefinitions>
    <SimpleType name="Mode"><Enumeration><Item name="idle" value="1"/><Item name="run" value="2"/><Item name="stop" value="3"/></Enumeration></SimpleType>
    <SimpleType name="Offset"><Enumeration><Item name="none" value="0"/><Item name="one" value="1"/><Item name="two" value="2"/></Enumeration></SimpleType>
  </TypeDefinitions>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.1"/>
  <ModelVariables>
    <ScalarVariable name="count" variability="discrete" valueReference="0" causality="output"><Integer/></ScalarVariable>
    <ScalarVariable name="mode" variability="discrete" valueReference="1" causality="output"><Enumeration declaredType="Mode"/></ScalarVariable>
    <ScalarVariable name="level" variability="discrete" valueReference="2" causality="input"><Enumeration declaredType="Mode" start="1"/></ScalarVariable>
    <ScalarVariable name="echo" variability="discrete" valueReference="3" causality="output"><Enumeration declaredType="Mode"/></ScalarVariable>
    <ScalarVariable name="start" valueReference="4" causality="parameter" variability="fixed"><Enumeration declaredType="Offset" start="0"/></ScalarVariable>
    <ScalarVariable name="prefix" valueReference="0" causality="parameter" variability="fixed"><String start="step"/></ScalarVariable>
    <ScalarVariable name="label" variability="discrete" valueReference="1" causality="output"><String/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies=""/><Unknown index="2" dependencies=""/>
      <Unknown index="4" dependencies=""/><Unknown index="7" dependencies=""/>
    </Outputs>
  </ModelStructure>
</fmiModelDescription>
'''


@pytest.fixture(scope="module")
def fmu(tmp_path_factory):
    return c_fmu.build("labels", DESCRIPTION, tmp_path_factory.mktemp("c_fmu") / "labels.fmu")


def run(cosim_bin, tmp_path, fmu, extra: str = "") -> subprocess.CompletedProcess:
    """Two instances: a (start = START) drives b's Enumeration input with its Enumeration
    output."""
    return c_fmu.cosim_run(cosim_bin, tmp_path, textwrap.dedent(f'''
        name = "labels"
        [run]
        stop_time = {STOP}
        step = {H}
        [[fmu]]
        name = "a"
        path = "{fmu}"
        parameters = {{ start = {START} }}
        [[fmu]]
        name = "b"
        path = "{fmu}"
        [[connection]]
        from = "a.mode"
        to = "b.level"
    ''') + textwrap.dedent(extra))


def columns(path):
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        got = [{k.split(" [")[0]: float(v) for k, v in r.items()} for r in reader]
    return got


def test_enumerations_are_recorded_and_connected_as_fmpy_reads_them(cosim_bin, tmp_path, fmu):
    proc = run(cosim_bin, tmp_path, fmu)
    assert proc.returncode == 0, proc.stderr
    got = columns(tmp_path / "out" / "signals.csv")
    ref = c_fmu.fmpy_simulate(fmu, stop_time=STOP, output_interval=H, start_values={"start": START},
                       output=["count", "mode", "echo"])
    assert len(got) == len(ref) == round(STOP / H) + 1
    for k, (a, b) in enumerate(zip(got, ref)):
        assert (a["time"], a["a.count"], a["a.mode"], a["a.echo"]) == \
            (b["time"], b["count"], b["mode"], b["echo"]), k
    # The parameter took: a's cycle starts one item later than b's (start = 0).
    assert [r["a.mode"] for r in got[:3]] == [2, 3, 1]
    assert [r["b.mode"] for r in got[:3]] == [1, 2, 3]
    # b.level is fed a.mode at each point; b echoes it after its step.
    for k in range(1, len(got)):
        assert got[k]["b.echo"] == got[k - 1]["a.mode"], k


def test_string_ports_are_named_as_not_recorded(cosim_bin, tmp_path, fmu):
    proc = run(cosim_bin, tmp_path, fmu)
    assert proc.returncode == 0, proc.stderr
    assert ("cosim: note: String ports are not recorded (they carry text; inputs keep their start "
            "values): a.label, b.label") in proc.stderr, proc.stderr
    # a.level alone is unconnected (b.level is fed by a.mode): said as for any input.
    assert "unconnected inputs keep their start values: a.level" in proc.stderr, proc.stderr
    with open(tmp_path / "out" / "signals.csv", newline="") as f:
        header = next(csv.reader(f))
    assert not [h for h in header if "label" in h or "prefix" in h], header


def test_a_connection_to_a_string_port_is_refused_naming_it(cosim_bin, tmp_path, fmu):
    proc = run(cosim_bin, tmp_path, fmu, '''
        [[connection]]
        from = "a.label"
        to = "b.level"
    ''')
    assert proc.returncode != 0
    assert "'a.label' is a String port" in proc.stderr, proc.stderr
    assert "remove that connection" in proc.stderr, proc.stderr


def test_a_string_parameter_is_refused_naming_its_type(cosim_bin, tmp_path, fmu):
    proc = run(cosim_bin, tmp_path, fmu, '''
        [[fmu]]
        name = "c"
        path = "''' + str(fmu) + '''"
        parameters = { prefix = 3 }
    ''')
    assert proc.returncode != 0
    assert "parameters.prefix = 3" in proc.stderr and "'prefix' is a String parameter" in proc.stderr, \
        proc.stderr
