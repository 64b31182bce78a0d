"""Every FMU of the project as an FMI 3.0 Co-Simulation archive (`cargo fmu --fmi 3`, into
target/fmu/fmi3/), checked by third-party tools and against the FMI 2.0 archive of the same
model, which carries the same shared library.

- FMPy's validator and fmu-manipulation-toolbox's FMI 3 checks are clean;
- the capability flags read back through FMPy as declared (the FMI 3 schema accepts misspelled
  attributes, so validation alone would not catch one);
- the library exports exactly the 75 functions `fmi3Functions.h` declares, beside the fmi2 set;
- FMPy's `simulate_fmu` gives bit-identical outputs through both APIs, with a step input and a
  perturbed parameter;
- an FMU state got, serialized, restored and rerun repeats the run exactly, and
  `simulate_fmu(fmu_state=...)` continues from serialized bytes;
- the FMI 2 descriptions stay byte-identical to the ones before FMI 3 existed (hashes below).
"""
from __future__ import annotations

import hashlib
import re
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

from conftest import PLANT_FMUS, built, target_dir
from test_fmu_common import ALL_FMUS, run, tool

FMI3_FMUS = ALL_FMUS + ["waveform", "sum"] + PLANT_FMUS

#: SHA-256 of each FMI 2 modelDescription.xml as the FMI 2-only exporter wrote it: adding FMI 3
#: must not change a byte. Update an entry only with a deliberate change to that description.
FMI2_DESCRIPTIONS = {
    "beam": "7a46530daf9fa4583edf2fd6b4b0f25f4b808a6ee3cec51842a13dc3dadc63d7",
    "computed_torque": "3fe7f9ec080e7b006e220ecd2a2e568d9628c1914d1b90b4f839475065e537d6",
    "crane3d": "a3b9a5d65150552b5ca3a37c5b15d133f2e11597c18ab3991ed32a81a255c76c",
    "fo_lag": "888f69b486e385dd14f59e8f5b76baa34bff683b4f3bdb13dc1882b8b4d5e532",
    "fopd": "bd77f21334b0e4118991911d3caab61bc19741abcec8db98854263ca71eaf808",
    "fopi": "77e6b274b824b775a3de83bac1050b352c6d6f668e3e4b5ba35dac5ebe0617be",
    "neuroarm": "212bb02b28840af1a19057213b497909e824e7a29f7a7d0207e346085cf7999c",
    "neuroarm_torque": "65dd4af3046cdb7e5c4af24e089a7970f84eea6c244e6eab4f1806f82ffa7115",
    "pd": "8b9a24adbc528efe403ce9b1f32d48ea4c7d66086085498071f0f9e870573d85",
    "pi": "0316691dab8eee420c56791cf4c6fa10d41b3414922863298eeb4ff80d95d2a3",
    "pid": "b25ae8757462aef4a7ac84925d71b7b6e8102dfda196d3d8abb76b2b4bd17a70",
    "sum": "416522860e1f09386e8958a090b26e409e80b2a5ce729944fcb5ecbb7c283417",
    "waveform": "fdad3bcda8baa84e99e4cec66ec1d5faaf904de5dab646d47f251601e9035235",
}



def mujoco_timestep(fmu: str) -> float | None:
    """`<option timestep>` of a plant's model file in the archive's resources (None for a
    controller, which has no model file)."""
    with zipfile.ZipFile(fmi3(fmu)) as zf:
        files = [n for n in zf.namelist() if n == f"resources/{fmu}.xml"]
        if not files:
            return None
        found = re.search(r'<option[^>]*\btimestep="([^"]+)"', zf.read(files[0]).decode())
    assert found, f"{fmu}: no <option timestep> in its model file"
    return float(found.group(1))


def fmi3(fmu: str) -> Path:
    return built(target_dir() / "fmu" / "fmi3" / f"{fmu}.fmu", "cargo fmu --fmi 3")


def fmi2(fmu: str) -> Path:
    return built(target_dir() / "fmu" / f"{fmu}.fmu", "cargo fmu")


@pytest.mark.parametrize("fmu", FMI3_FMUS)
def test_fmpy_validate(fmu):
    assert validate_fmu(str(fmi3(fmu))) == []


@pytest.mark.parametrize("fmu", FMI3_FMUS)
def test_fmutool_check(fmu):
    out = run([tool("fmutool"), "-input", str(fmi3(fmu)), "-check"])
    text = out.stdout + out.stderr
    assert out.returncode == 0, text
    assert "seems to be compliant with FMI-3.0" in text, text
    assert "No semantic error" in text, text
    assert not re.search(r"^(ERROR|WARNING)", text, re.M), text


@pytest.mark.parametrize("fmu", FMI3_FMUS)
def test_flags_read_back_as_declared(fmu):
    md = read_model_description(str(fmi3(fmu)))
    assert md.fmiVersion == "3.0"
    cs = md.coSimulation
    assert md.modelExchange is None and md.scheduledExecution is None
    assert cs.modelIdentifier == fmu
    assert cs.canGetAndSetFMUstate is True
    assert cs.canSerializeFMUstate is True
    assert cs.hasEventMode is False
    assert cs.canHandleVariableCommunicationStepSize == read_model_description(
        str(fmi2(fmu))).coSimulation.canHandleVariableCommunicationStepSize
    fixed = cs.fixedInternalStepSize
    assert (None if fixed is None else float(fixed)) == mujoco_timestep(fmu)
    assert (fixed is not None) == (fmu in PLANT_FMUS)
    independent = [v for v in md.modelVariables if v.causality == "independent"]
    assert len(independent) == 1 and independent[0].type == "Float64"


@pytest.mark.parametrize("fmu", FMI3_FMUS)
def test_fmi2_description_is_unchanged(fmu):
    with zipfile.ZipFile(fmi2(fmu)) as zf:
        digest = hashlib.sha256(zf.read("modelDescription.xml")).hexdigest()
    assert digest == FMI2_DESCRIPTIONS[fmu]


def header_functions() -> set[str]:
    header = Path(fmpy.__file__).parent / "c-code" / "fmi3Functions.h"
    return set(re.findall(r"^#define (fmi3\w+)\s+fmi3FullName", header.read_text(), re.M))


@pytest.mark.parametrize("fmu", ["pi", "crane3d"])
def test_one_library_exports_both_symbol_sets(fmu, tmp_path):
    with zipfile.ZipFile(fmi3(fmu)) as zf3, zipfile.ZipFile(fmi2(fmu)) as zf2:
        so = zf3.read(f"binaries/x86_64-linux/{fmu}.so")
        assert so == zf2.read(f"binaries/linux64/{fmu}.so")
    path = tmp_path / f"{fmu}.so"
    path.write_bytes(so)
    nm = run(["nm", "-D", "--defined-only", str(path)])
    exported = set(re.findall(r" T (fmi3\w+)", nm.stdout))
    expected = header_functions()
    assert len(expected) == 75
    assert exported == expected
    assert len(set(re.findall(r" T (fmi2\w+)", nm.stdout))) == 44


def scenario(fmu: str):
    """simulate_fmu arguments for a run of `fmu`: its default step, a step of every Real input
    at 30 % of the run (input k to 0.5 / (k + 1), so that no difference of two cancels), and
    its first Float64 parameter moved by 5 %."""
    md = read_model_description(str(fmi3(fmu)))
    h = float(md.defaultExperiment.stepSize)
    default_stop = float(md.defaultExperiment.stopTime)
    stop = 1.0 if fmu in PLANT_FMUS else round(min(default_stop, 200 * h), 12)
    inputs = [v.name for v in md.modelVariables if v.causality == "input" and v.type == "Float64"]
    args = dict(start_time=0.0, stop_time=stop, step_size=h, output_interval=h)
    if inputs:
        t1 = 0.3 * stop
        after = [0.5 / (k + 1) for k in range(len(inputs))]
        rows = [(0.0, *[0.0] * len(inputs)), (t1, *[0.0] * len(inputs)),
                (t1, *after), (stop, *after)]
        args["input"] = np.array(rows, dtype=[("time", float)] + [(n, float) for n in inputs])
    for v in md.modelVariables:
        if v.causality == "parameter" and v.type == "Float64" and v.start is not None:
            x = float(v.start)
            value = x * 1.05 if x != 0 else 0.05
            if (v.min is None or value >= float(v.min)) and (v.max is None or value <= float(v.max)):
                args["start_values"] = {v.name: value}
                break
    return args


def assert_bit_identical(a, b):
    assert a.dtype.names == b.dtype.names
    for name in a.dtype.names:
        assert a[name].tobytes() == b[name].tobytes(), name


@pytest.mark.parametrize("fmu", FMI3_FMUS)
def test_fmi3_equals_fmi2_bit_for_bit(fmu):
    args = scenario(fmu)
    assert "start_values" in args, f"{fmu}: no parameter to perturb"
    two = simulate_fmu(str(fmi2(fmu)), validate=True, **args)
    three = simulate_fmu(str(fmi3(fmu)), validate=True, **args)
    assert len(two) == len(three) > 10
    assert_bit_identical(two, three)
    outputs = [n for n in two.dtype.names if n != "time"]
    # Not a constant: the step and the parameter reach the outputs.
    assert any(np.ptp(two[n]) > 0 for n in outputs), outputs


@pytest.mark.parametrize("fmu", ["pi", "crane3d"])
def test_state_serialized_restored_and_rerun(fmu, tmp_path):
    args = scenario(fmu)
    md = read_model_description(str(fmi3(fmu)))
    unzipped = fmpy.extract(str(fmi3(fmu)), str(tmp_path / "u"))
    slave = FMU3Slave(guid=md.guid, unzipDirectory=unzipped,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="s")
    slave.instantiate()
    inputs = [v.valueReference for v in md.modelVariables if v.causality == "input"]
    outputs = [v.valueReference for v in md.modelVariables if v.causality == "output"]
    h, n = args["step_size"], 20
    slave.enterInitializationMode(startTime=0.0)
    slave.exitInitializationMode()
    t = 0.0
    first_only = lambda x: [x] + [0.0] * (len(inputs) - 1)  # noqa: E731
    slave.setFloat64(inputs, first_only(0.5))
    for _ in range(n):
        slave.doStep(t, h)
        t += h

    def rerun(t):
        rows = []
        for _ in range(n):
            slave.setFloat64(inputs, first_only(0.25))
            slave.doStep(t, h)
            t += h
            rows.append(slave.getFloat64(outputs))
        return np.array(rows)

    state = slave.getFMUState()
    data = slave.serializeFMUState(state)
    slave.freeFMUState(state)
    first = rerun(t)
    restored = slave.deserializeFMUState(data)
    slave.setFMUState(restored)
    slave.freeFMUState(restored)
    again = rerun(t)
    assert first.tobytes() == again.tobytes()
    assert np.ptp(first) > 0
    slave.terminate()
    slave.freeInstance()

    # simulate_fmu continues from the bytes without initializing again.
    names = [v.name for v in md.modelVariables if v.causality == "input"]
    held = np.array([(t, *first_only(0.25)), (t + n * h, *first_only(0.25))],
                    dtype=[("time", float)] + [(name, float) for name in names])
    continued = simulate_fmu(str(fmi3(fmu)), fmu_state=data, start_time=t, stop_time=t + n * h,
                             step_size=h, output_interval=h, input=held,
                             output=[v.name for v in md.modelVariables if v.causality == "output"])
    names = [n for n in continued.dtype.names if n != "time"]
    rows = np.array([[continued[k][i] for k in names] for i in range(1, n + 1)])
    np.testing.assert_allclose(rows, first, rtol=1e-12, atol=1e-15)
