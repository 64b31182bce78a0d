"""FMI 2.0 Co-Simulation FMUs written in C for the tests (tests/python/c_fmus/), compiled here
against the FMI 2.0 headers FMPy ships (`fmpy/c-code`, the standard's own), so no third-party
source is committed: the model description comes from the test, the binary from the C file."""
from __future__ import annotations

import pathlib
import shutil
import subprocess
import zipfile

import fmpy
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
        zf.write(binary, f"binaries/linux64/{source}.so")
    return out
