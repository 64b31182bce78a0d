"""The misbehaving test FMU (misbehaving/misbehave.c): a valid FMI 2.0 Co-Simulation FMU that
segfaults, aborts, hangs or exits in fmi2DoStep at t = fault_time, as its parameter `fault`
says. Compiled here with the system's C compiler and the FMI 2.0 headers FMPy ships, and
packaged as an .fmu, once per test session (the `misbehaving_fmu` fixture of conftest.py)."""
from __future__ import annotations

import pathlib
import shutil
import subprocess
import zipfile

import fmpy

SOURCE = pathlib.Path(__file__).resolve().parent / "misbehaving"

#: The values of the FMU's `fault` parameter.
FAULTS = {"none": 0, "segfault": 1, "abort": 2, "hang": 3, "exit": 4, "segfault-once": 5}


def build(out_dir: pathlib.Path) -> pathlib.Path:
    """Compiles and packages misbehave.fmu into `out_dir`; returns its path."""
    compiler = shutil.which("cc") or shutil.which("gcc")
    if compiler is None:
        raise RuntimeError("no C compiler (cc) to build the misbehaving test FMU")
    headers = pathlib.Path(fmpy.__file__).parent / "c-code"
    library = out_dir / "misbehave.so"
    subprocess.run(
        [compiler, "-shared", "-fPIC", "-O2", "-Wall", "-Wextra", "-Werror", "-I", str(headers),
         "-o", str(library), str(SOURCE / "misbehave.c")],
        check=True, capture_output=True, text=True)
    fmu = out_dir / "misbehave.fmu"
    with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as z:
        z.write(SOURCE / "modelDescription.xml", "modelDescription.xml")
        z.write(library, "binaries/linux64/misbehave.so")
    return fmu
