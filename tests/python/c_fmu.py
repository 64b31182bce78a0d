"""FMI 2.0 and FMI 3.0 Co-Simulation FMUs written in C for the tests (tests/python/c_fmus/),
compiled here against the headers FMPy ships (`fmpy/c-code`, the standard's own), so no
third-party source is committed: the model description comes from the test, the binary from the
C file. The description's fmiVersion decides the binaries folder (linux64 or x86_64-linux)."""
from __future__ import annotations

import json
import pathlib
import shutil
import subprocess
import sys
import tempfile
import textwrap
import zipfile

import fmpy
import numpy
import pytest

C_FMUS = pathlib.Path(__file__).resolve().parent / "c_fmus"


def build(source: str, model_description: str, out: pathlib.Path) -> pathlib.Path:
    """`out` (an .fmu) from `c_fmus/<source>.c` and the XML; the model identifier is `source`."""
    compiler = shutil.which("cc") or shutil.which("gcc")
    if compiler is None:
        pytest.fail("building the C test FMUs needs a C compiler (cc or gcc) on PATH")
    headers = pathlib.Path(fmpy.__file__).parent / "c-code"
    binary = out.with_suffix(".so")
    subprocess.run([compiler, "-shared", "-fPIC", "-O1", "-Wall", "-Werror", "-Wno-unused-parameter",
                    "-I", str(headers), "-o", str(binary), str(C_FMUS / f"{source}.c")],
                   check=True, capture_output=True, text=True)
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("modelDescription.xml", model_description)
        platform = "x86_64-linux" if 'fmiVersion="3.0"' in model_description else "linux64"
        zf.write(binary, f"binaries/{platform}/{source}.so")
    return out


def fmpy_simulate(fmu: pathlib.Path, **kwargs):
    """FMPy's `simulate_fmu(fmu, **kwargs)`, run in a fresh interpreter.

    In a pytest worker that had already run many FMUs, FMPy's run of a C test FMU died of SIGBUS
    inside the FMU's fmi2DoStep (twice in the whole suite, never with the test alone); a fresh
    process keeps the reference independent of what the worker loaded before, and a crash there
    fails the test with FMPy's own output instead of taking the worker down."""
    out = pathlib.Path(tempfile.mkdtemp(prefix=f"{fmu.stem}-fmpy-", dir=fmu.parent)) / "ref.npy"
    program = ("import json, sys, numpy; from fmpy import simulate_fmu; "
               "numpy.save(sys.argv[3], simulate_fmu(sys.argv[1], **json.loads(sys.argv[2])))")
    subprocess.run([sys.executable, "-c", program, str(fmu), json.dumps(kwargs), str(out)],
                   check=True, capture_output=True, text=True, timeout=120)
    return numpy.load(out)


def cosim_run(cosim_bin, folder: pathlib.Path, scenario: str) -> subprocess.CompletedProcess:
    """`cosim run` of `scenario` (TOML, dedented) in `folder`, results in `folder/out`."""
    (folder / "s.toml").write_text(textwrap.dedent(scenario))
    return subprocess.run([str(cosim_bin), "run", "s.toml", "--no-telemetry", "--out", "out"],
                          cwd=folder, capture_output=True, text=True, timeout=120)
