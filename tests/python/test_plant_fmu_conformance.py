"""Every plant FMU against the third-party FMI 2.0 checkers, and self-contained.

FMPy's validator (API and CLI), fmu-manipulation-toolbox's checks, the FMI 2.0 XSD via xmllint,
libcosim's loader (a short run whose outputs must equal FMPy's), and the package rule that makes
a plant FMU portable: unzipped into an empty folder, its binary resolves MuJoCo to the copy
inside the FMU and everything else to system libraries, and it loads and simulates from there in
a fresh process without LD_LIBRARY_PATH.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from conftest import PLANT_FMUS, ROOT, plant_fmu
from test_fmu_common import XSD, run, tool

MUJOCO_LIBRARY = "libmujoco.so.3.17.0"


def variables(fmu: str, causality: str):
    md = read_model_description(str(plant_fmu(fmu)))
    return [v for v in md.modelVariables if v.causality == causality]


@pytest.mark.parametrize("fmu", PLANT_FMUS)
def test_fmpy_validate(fmu):
    assert validate_fmu(str(plant_fmu(fmu))) == []
    cli = run([tool("fmpy"), "validate", str(plant_fmu(fmu))])
    assert cli.returncode == 0, cli.stdout + cli.stderr
    assert "No problems found" in cli.stdout, cli.stdout


@pytest.mark.parametrize("fmu", PLANT_FMUS)
def test_fmutool_check(fmu):
    out = run([tool("fmutool"), "-input", str(plant_fmu(fmu)), "-check"])
    text = out.stdout + out.stderr
    assert out.returncode == 0, text
    assert "seems to be compliant with FMI-2.0" in text, text
    assert "No semantic error" in text, text
    assert not re.search(r"^(ERROR|WARNING)", text, re.M), text


@pytest.mark.parametrize("fmu", PLANT_FMUS)
def test_xmllint_against_fmi2_xsd(fmu, tmp_path):
    assert XSD.is_file(), f"FMPy's FMI 2.0 schema not found at {XSD}"
    xml = tmp_path / "modelDescription.xml"
    with zipfile.ZipFile(plant_fmu(fmu)) as zf:
        xml.write_bytes(zf.read("modelDescription.xml"))
    out = run([tool("xmllint"), "--noout", "--schema", str(XSD), str(xml)])
    assert out.returncode == 0, out.stderr
    assert "validates" in out.stderr


@pytest.mark.parametrize("fmu", PLANT_FMUS)
def test_libcosimpy_runs_it(fmu):
    """libcosim alone steps the FMU 50 communication steps with every input at half its range's
    scale; the outputs it reads are finite, have moved, and are exactly FMPy's for the same
    inputs (two independent masters, one FMU: any master-dependent behaviour would show)."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.WARNING)
    path = str(plant_fmu(fmu))
    md = read_model_description(path)
    h = float(md.defaultExperiment.stepSize)
    inputs, outputs = variables(fmu, "input"), variables(fmu, "output")
    n, u = 50, 0.5
    step_ns = round(h * 1e9)
    execution = CosimExecution.from_step_size(step_size=step_ns)
    index = execution.add_local_slave(local_slave=CosimLocalSlave(fmu_path=path, instance_name=fmu))
    assert index >= 0
    observer = CosimObserver.create_last_value()
    assert execution.add_observer(observer=observer)
    for v in inputs:
        assert execution.real_initial_value(index, v.valueReference, u)
    assert execution.simulate_until(target_time=n * step_ns)
    cosim = np.array(observer.last_real_values(index, [v.valueReference for v in outputs]))
    assert len(cosim) == len(outputs) and np.all(np.isfinite(cosim)), cosim

    table = np.array([(0.0, *[u] * len(inputs)), (n * h, *[u] * len(inputs))],
                     dtype=[("time", float)] + [(v.name, float) for v in inputs])
    result = simulate_fmu(path, stop_time=n * h, output_interval=h, input=table,
                          output=[v.name for v in outputs])
    assert len(result) == n + 1
    initial = np.array([result[v.name][0] for v in outputs])
    final = np.array([result[v.name][-1] for v in outputs])
    assert np.max(np.abs(final - initial)) > 1e-6, "the inputs did not move the plant"
    assert np.array_equal(cosim, final), dict(zip([v.name for v in outputs], cosim - final))


def ldd_resolutions(so: Path) -> list[tuple[str, str]]:
    """(library, where ldd resolved it) for every line of `ldd so`, run without LD_LIBRARY_PATH."""
    env = {k: v for k, v in os.environ.items() if k != "LD_LIBRARY_PATH"}
    out = subprocess.run(["ldd", str(so)], capture_output=True, text=True, env=env, timeout=60)
    assert out.returncode == 0, out.stdout + out.stderr
    rows = []
    for line in out.stdout.splitlines():
        line = line.strip()
        if not line:
            continue
        if "=>" in line:
            name, where = (s.strip() for s in line.split("=>", 1))
            rows.append((name, where.split(" (")[0].strip()))
        else:  # linux-vdso.so.1 (0x...) or /lib64/ld-linux-x86-64.so.2 (0x...)
            name = line.split(" (")[0].strip()
            rows.append((name, name))
    return rows


# A fresh interpreter: simulates the unzipped FMU and reports where libmujoco was mapped from.
SIMULATE_FROM_FOLDER = r"""
import json, sys
import numpy as np
from fmpy import read_model_description, simulate_fmu
unzipped = sys.argv[1]
md = read_model_description(unzipped)
h = float(md.defaultExperiment.stepSize)
inputs = [v.name for v in md.modelVariables if v.causality == "input"]
outputs = [v.name for v in md.modelVariables if v.causality == "output"]
u = np.array([(0.0, *[0.5] * len(inputs)), (20 * h, *[0.5] * len(inputs))],
             dtype=[("time", float)] + [(n, float) for n in inputs])
maps = set()
def mapped(time, recorder):  # while the FMU is loaded (simulate_fmu unloads it at the end)
    maps.update(l.split()[-1] for l in open("/proc/self/maps") if "libmujoco" in l)
    return True
result = simulate_fmu(unzipped, stop_time=20 * h, output_interval=h, input=u, output=outputs,
                      step_finished=mapped)
print(json.dumps({"rows": len(result), "final": [float(result[n][-1]) for n in outputs],
                  "first": [float(result[n][0]) for n in outputs], "mujoco": sorted(maps)}))
"""


@pytest.mark.parametrize("fmu", PLANT_FMUS)
def test_self_contained_in_an_empty_folder(fmu, tmp_path):
    """Copied and unzipped into an empty folder, the binary needs nothing but the bundled
    libmujoco and system libraries, and runs from there (another cwd, no LD_LIBRARY_PATH)."""
    folder = tmp_path / "empty"
    folder.mkdir()
    copy = folder / f"{fmu}.fmu"
    shutil.copy(plant_fmu(fmu), copy)
    with zipfile.ZipFile(copy) as zf:
        names = zf.namelist()
        assert f"binaries/linux64/{fmu}.so" in names
        assert f"binaries/linux64/{MUJOCO_LIBRARY}" in names
        assert any(n.startswith("resources/") and n.endswith(".xml") for n in names), names
        zf.extractall(folder)
    bindir = (folder / "binaries" / "linux64").resolve()
    so = bindir / f"{fmu}.so"
    resolved = ldd_resolutions(so)
    text = "\n".join(f"{n} => {w}" for n, w in resolved)
    assert resolved, "ldd printed nothing"
    assert not any("not found" in w for _, w in resolved), text
    assert not any(str(ROOT) in w or ".deps" in w for _, w in resolved), text
    seen_mujoco = False
    for name, where in resolved:
        if name == "linux-vdso.so.1":
            continue
        if "libmujoco" in name:
            assert Path(where).resolve() == bindir / MUJOCO_LIBRARY, text
            seen_mujoco = True
            continue
        assert where.startswith(("/lib/", "/lib64/", "/usr/lib/", "/usr/lib64/")), text
    assert seen_mujoco, f"{fmu}.so does not link libmujoco?\n{text}"

    # Load and simulate the unzipped copy in a fresh interpreter (so no libmujoco is already
    # mapped, e.g. the Python mujoco package's), from another empty working directory.
    elsewhere = tmp_path / "cwd"
    elsewhere.mkdir()
    env = {k: v for k, v in os.environ.items() if k != "LD_LIBRARY_PATH"}
    out = subprocess.run([sys.executable, "-c", SIMULATE_FROM_FOLDER, str(folder)], cwd=elsewhere,
                         env=env, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    report = json.loads(out.stdout.strip().splitlines()[-1])
    assert report["rows"] == 21
    assert all(np.isfinite(report["final"])) and report["final"] != report["first"], report
    assert [Path(p).resolve() for p in report["mujoco"]] == [bindir / MUJOCO_LIBRARY], report
