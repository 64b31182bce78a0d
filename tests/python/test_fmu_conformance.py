"""Every controller FMU against the third-party FMI 2.0 checkers.

FMPy's validator, the FMI 2.0 XSD via xmllint, fmu-manipulation-toolbox's checks, libcosim's
strict loader, and the package rules (paths, binary dependencies).
"""

from __future__ import annotations

import re
import subprocess
import zipfile

import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from test_fmu_common import ALL_FMUS, XSD, fmu_path, model_description_xml, run, tool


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


@pytest.mark.parametrize("fmu", ALL_FMUS)
def test_libcosimpy_runs_it(fmu):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    md = read_model_description(str(fmu_path(fmu)))
    outputs = [v for v in md.modelVariables if v.causality == "output"]
    step_ns = 1_000_000
    execution = CosimExecution.from_step_size(step_size=step_ns)
    slave = CosimLocalSlave(fmu_path=str(fmu_path(fmu)), instance_name=f"{fmu}_0")
    index = execution.add_local_slave(local_slave=slave)
    assert index >= 0
    observer = CosimObserver.create_last_value()
    assert execution.add_observer(observer=observer)
    for v in md.modelVariables:
        if v.causality == "input" and v.type == "Real":
            assert execution.real_initial_value(index, v.valueReference, 0.1)
    assert execution.simulate_until(target_time=200 * step_ns)
    values = observer.last_real_values(index, [v.valueReference for v in outputs])
    assert len(values) == len(outputs)
    assert all(value == value and abs(value) < 1e12 for value in values), values
