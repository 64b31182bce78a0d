"""Every controller FMU against the third-party FMI 2.0 checkers.

FMPy's validator, the FMI 2.0 XSD via xmllint, fmu-manipulation-toolbox's checks, libcosim's
strict loader, and the package rules (paths, binary dependencies).
"""

from __future__ import annotations

import re
import subprocess
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from test_fmu_common import ALL_FMUS, XSD, fmu_path, model_description_xml, run, simulate, tool


@pytest.mark.parametrize("fmu", ALL_FMUS)
def test_fmpy_validate(fmu):
    assert validate_fmu(str(fmu_path(fmu))) == []
    cli = run([tool("fmpy"), "validate", str(fmu_path(fmu))])
    assert cli.returncode == 0, cli.stdout + cli.stderr
    assert "No problems found" in cli.stdout


@pytest.mark.parametrize("fmu", ALL_FMUS)
def test_xmllint_against_fmi2_xsd(fmu, tmp_path):
    assert XSD.is_file(), f"FMPy's FMI 2.0 schema not found at {XSD}"
    xml = tmp_path / "modelDescription.xml"
    xml.write_bytes(model_description_xml(fmu))
    out = run([tool("xmllint"), "--noout", "--schema", str(XSD), str(xml)])
    assert out.returncode == 0, out.stderr
    assert "validates" in out.stderr


@pytest.mark.parametrize("fmu", ALL_FMUS)
def test_fmutool_check(fmu):
    out = run([tool("fmutool"), "-input", str(fmu_path(fmu)), "-check"])
    text = out.stdout + out.stderr
    assert out.returncode == 0, text
    assert "seems to be compliant with FMI-2.0" in text, text
    assert "No semantic error" in text, text
    assert not re.search(r"^(ERROR|WARNING)", text, re.M), text


@pytest.mark.parametrize("fmu", ALL_FMUS)
def test_package_layout_and_binary(fmu, tmp_path):
    with zipfile.ZipFile(fmu_path(fmu)) as zf:
        names = zf.namelist()
        assert "modelDescription.xml" in names
        assert f"binaries/linux64/{fmu}.so" in names
        assert all("\\" not in n for n in names)
        so = tmp_path / f"{fmu}.so"
        so.write_bytes(zf.read(f"binaries/linux64/{fmu}.so"))
    md = read_model_description(str(fmu_path(fmu)))
    assert md.coSimulation.modelIdentifier == fmu
    assert md.modelExchange is None
    ldd = run(["ldd", str(so)])
    libs = {line.split()[0] for line in ldd.stdout.splitlines() if line.strip()}
    allowed = re.compile(r"^(linux-vdso\.so\.1|/lib64/ld-linux-x86-64\.so\.2|lib(c|m|gcc_s)\.so\.\d+)$")
    assert all(allowed.match(lib) for lib in libs), ldd.stdout
    nm = run(["nm", "-D", "--defined-only", str(so)])
    exported = set(re.findall(r" T (fmi2\w+)", nm.stdout))
    assert {"fmi2Instantiate", "fmi2DoStep", "fmi2GetReal", "fmi2SerializeFMUstate", "fmi2GetDerivatives"} <= exported
    assert len(exported) == 44, sorted(exported)


#: libcosim's base step for the run below, and the steps run.
LIBCOSIM_STEP_NS, LIBCOSIM_STEPS = 1_000_000, 200
#: Parameters for an FMU without inputs whose defaults keep its output at 0 for 0.2 s (the
#: waveform's default step comes at 1 s): a 5 Hz sine from 0.05 s.
PARAMETERS = {"waveform": {"kind": 3, "time": 0.05, "frequency": 5.0}}


def libcosim_outputs(fmu: str, start: dict, outputs: list[int]) -> np.ndarray:
    """libcosim's fixed-step master on the FMU alone, with `start` values (value reference:
    value; the Real inputs are held at theirs): each output after steps 1 … N, one row per
    step."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    execution = CosimExecution.from_step_size(step_size=LIBCOSIM_STEP_NS)
    index = execution.add_local_slave(local_slave=CosimLocalSlave(fmu_path=str(fmu_path(fmu)),
                                                                  instance_name=f"{fmu}_0"))
    assert index >= 0
    series = CosimObserver.create_time_series(buffer_size=LIBCOSIM_STEPS + 10)
    assert execution.add_observer(observer=series)
    for vr in outputs:
        series.start_time_series(index, value_reference=vr, variable_type=CosimVariableType.REAL)
    for vr, value in start.items():
        if isinstance(value, int):
            assert execution.integer_initial_value(index, vr, value)
        else:
            assert execution.real_initial_value(index, vr, value)
    assert execution.simulate_until(target_time=LIBCOSIM_STEPS * LIBCOSIM_STEP_NS)
    columns = []
    for vr in outputs:
        _, numbers, values = series.time_series_real_samples(index, vr, from_step=1,
                                                             sample_count=LIBCOSIM_STEPS)
        assert list(numbers) == list(range(1, LIBCOSIM_STEPS + 1)), vr
        columns.append(values)
    return np.array(columns).T


@pytest.mark.parametrize("fmu", ALL_FMUS)
def test_libcosimpy_runs_it(fmu):
    """libcosim's strict loader and fixed-step master run the FMU, and its outputs after every
    step are FMPy's for the same FMU, the same held inputs (Real input i at 0.1·(i + 1), so that
    an error signal r − y is not 0) and the same 1 ms step: the same binary doing the same
    arithmetic. The masters hand it the same step in slightly different doubles: libcosim
    h = 1e6 ns / 1e9 at t_k = k·1e6 ns / 1e9, FMPy t_n = n·h and a step size t_{n+1} − t_n, which
    is h only to within an ulp of t (≤ 2.2e-16·t, so Δh/h ≤ 2.2e-16·t/h ≤ 4.4e-14 over 200
    steps). An output that integrates over the run can therefore differ by that relative amount,
    not more; the bound is 1e-12 of the output's scale, and what each FMU shows is printed (0 or
    a few ulps)."""
    md = read_model_description(str(fmu_path(fmu)))
    outputs = [v for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    inputs = [v for v in md.modelVariables if v.causality == "input" and v.type == "Real"]
    assert outputs, f"{fmu} has no Real output to compare"
    held = {v.name: 0.1 * (i + 1) for i, v in enumerate(inputs)} | PARAMETERS.get(fmu, {})
    by_name = {v.name: v for v in md.modelVariables}
    lib = libcosim_outputs(fmu, {by_name[k].valueReference: v for k, v in held.items()},
                           [v.valueReference for v in outputs])
    h = LIBCOSIM_STEP_NS / 1e9
    result, messages = simulate(fmu, start_time=0.0, stop_time=LIBCOSIM_STEPS * h, step_size=h,
                                output_interval=h, start_values=held,
                                output=[v.name for v in outputs])
    assert not [m for m in messages if "rror" in m], messages
    assert len(result) == LIBCOSIM_STEPS + 1
    for j, v in enumerate(outputs):
        fmpy, ours = np.asarray(result[v.name][1:], dtype=float), lib[:, j]
        assert np.all(np.isfinite(ours)), (v.name, ours)
        err = float(np.max(np.abs(ours - fmpy)))
        scale = max(float(np.max(np.abs(fmpy))), 1e-300)
        print(f"{fmu}.{v.name}: max |libcosim - FMPy| = {err:.3g} (scale {scale:.3g})")
        assert err <= 1e-12 * scale, (v.name, err, scale)
    # Not a comparison of two idle FMUs: some output is driven away from 0.
    assert np.any(lib != 0), f"{fmu}: every output stayed 0; the comparison would check nothing"
