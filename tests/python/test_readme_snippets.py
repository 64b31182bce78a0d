"""The Python snippets of README.md's "Using our plants in your simulator" run as printed.

Each fenced ```python block of that section is executed from the repository root (where its
relative `target/fmu/...` paths point) in a fresh interpreter of the test venv, and must print
the line it promises with a plausible value.
"""

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SECTION = "## Using our plants in your simulator"


def snippets(section=SECTION):
    text = (ROOT / "README.md").read_text()
    start = text.index(section)
    end = text.find("\n## ", start + len(section))
    return re.findall(r"```python\n(.*?)```", text[start:end], re.S)


def run(code):
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-3000:]
    return out.stdout


def test_the_section_has_both_snippets():
    codes = snippets()
    assert len(codes) == 2
    assert "simulate_fmu" in codes[0] and "CosimExecution" in codes[1]


def test_fmpy_snippet():
    out = run(snippets()[0])
    x = float(re.search(r"x\(2 s\) = (\S+) m", out).group(1))
    # Half PWM for 2 s: the rail has travelled some tens of centimetres (K = 0.31 m/s per unit).
    assert 0.1 < x < 0.4, out


def test_libcosimpy_snippet():
    out = run(snippets()[1])
    x = float(re.search(r"x\(10 s\) = (\S+) m", out).group(1))
    # The PI loop settles on the 0.27 m reference (paper 002's experiment without disturbance).
    assert x == pytest.approx(0.27, rel=0.02), out


def test_fmi3_snippet():
    """The FMI 3 section's FMPy snippet gives the FMI 2 snippet's result exactly (the same
    library through the other API)."""
    (code,) = snippets("## FMI 3.0 archives")
    out = run(code)
    assert "FMI 3.0, fixedInternalStepSize = 0.001 s" in out, out
    x3 = re.search(r"x\(2 s\) = (\S+) m", out).group(1)
    x2 = re.search(r"x\(2 s\) = (\S+) m", run(snippets()[0])).group(1)
    assert x3 == x2, out
