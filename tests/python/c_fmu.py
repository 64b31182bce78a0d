"""FMI 2.0 and FMI 3.0 Co-Simulation FMUs written in C for the tests (tests/python/c_fmus/),
compiled here against the headers FMPy ships (`fmpy/c-code`, the standard's own), so no
third-party source is committed: the model description comes from the test, the binary from the
C file. The description's fmiVersion decides the binaries folder (linux64 or x86_64-linux)."""
from __future__ import annotations

import pathlib
import shutil
import subprocess
import tempfile
import textwrap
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
        platform = "x86_64-linux" if 'fmiVersion="3.0"' in model_description else "linux64"
        zf.write(binary, f"binaries/{platform}/{source}.so")
    return out


def fmpy_simulate(fmu: pathlib.Path, **kwargs):
    """FMPy's `simulate_fmu` of `fmu`, unpacked into a folder that outlives the test session.

    By itself FMPy unpacks into a temporary folder and deletes it afterwards. glibc's dlopen knows
    a loaded library by its file's device and inode, and the Rust FMUs' libraries are never
    unloaded (their thread-local destructors pin them): an FMU unpacked later onto a reused inode
    would get such a library's code instead of its own, and crash the worker (seen: SIGBUS)."""
    from fmpy import extract, simulate_fmu

    unzipdir = pathlib.Path(tempfile.mkdtemp(prefix=f"{fmu.stem}-fmpy-", dir=fmu.parent))
    return simulate_fmu(extract(str(fmu), unzipdir=str(unzipdir)), **kwargs)


def cosim_run(cosim_bin, folder: pathlib.Path, scenario: str) -> subprocess.CompletedProcess:
    """`cosim run` of `scenario` (TOML, dedented) in `folder`, results in `folder/out`."""
    (folder / "s.toml").write_text(textwrap.dedent(scenario))
    return subprocess.run([str(cosim_bin), "run", "s.toml", "--no-telemetry", "--out", "out"],
                          cwd=folder, capture_output=True, text=True, timeout=120)
