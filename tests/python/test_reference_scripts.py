"""The scripts under tests/python/reference/, run as tests: each is an independent computation
(python-control, scipy, numpy) whose results other parts of the project rely on.

- control_math_reference.py: the reference numbers control-math's Rust test compares with
  (control-math/tests/control_math/reference.json) are what python-control and scipy give now.
- p002_fopi_gain_margin.py, p002_pi_objectives.py: the findings docs/reproduction.md quotes from
  them (paper 002, Fig. 4 gain margin; Table 3 y row) still hold.
"""
from __future__ import annotations

import json
import math

import pytest

from reference import control_math_reference, p002_fopi_gain_margin, p002_pi_objectives


def same(fresh, committed, path="", rel=1e-12):
    """Recursively equal; numbers to `rel` relative (the same pinned libraries give the same
    numbers; only the platform's LAPACK in np.roots may move the last bits)."""
    if isinstance(fresh, dict):
        assert set(fresh) == set(committed), (path, sorted(fresh), sorted(committed))
        for k in fresh:
            same(fresh[k], committed[k], f"{path}.{k}", rel)
    elif isinstance(fresh, (list, tuple)):
        assert len(fresh) == len(committed), path
        for i, (a, b) in enumerate(zip(fresh, committed)):
            same(a, b, f"{path}[{i}]", rel)
    elif isinstance(fresh, float) or isinstance(committed, float):
        assert committed is not None and math.isclose(fresh, committed, rel_tol=rel, abs_tol=0), \
            f"{path}: python-control/scipy give {fresh!r}, reference.json holds {committed!r}"
    else:
        assert fresh == committed, (path, fresh, committed)


def test_control_math_reference_json_is_what_python_control_gives():
    committed = json.loads(control_math_reference.JSON.read_text())
    same(control_math_reference.compute(), committed)


def test_no_hypothesis_gives_the_printed_fopi_gain_margin():
    """Paper 002 prints 73.3 dB. Quoted: exact loops 46.2–77.5 dB; the approximations no
    crossing, or 85–91 dB; none within the printed precision (±0.05 dB) of 73.3."""
    exact = [g for v in p002_fopi_gain_margin.exact().values() for g in v["gm_db"]]
    assert round(min(exact), 1) == 46.2 and round(max(exact), 1) == 77.5, exact
    approx = [g for a in p002_fopi_gain_margin.approximated() for _, g in a["gms"]]
    # Quoted in whole dB.
    assert approx and (round(min(approx)), round(max(approx))) == (85, 91), approx
    assert all(abs(g - 73.3) > 0.05 for g in exact + approx)


def test_the_printed_y_pi_is_not_the_reference_iae_optimum():
    """Quoted: the printed PI (K_p 31.45, K_i 28) has a reference-step IAE of 0.255; a grid
    search under Table 2's limits finds 0.236 at K_p 38, K_i 10."""
    printed = p002_pi_objectives.figures(31.45, 28)
    assert round(printed["iae_ref"], 3) == 0.255, printed
    iae, kp, ki = p002_pi_objectives.reference_iae_optimum()
    assert (round(iae, 3), kp, ki) == (0.236, 38.0, 10.0)
    assert iae < printed["iae_ref"]
    # The search's fast modal step response is python-control's (exact solutions both: they
    # differ by rounding only).
    t = p002_pi_objectives.SEARCH_T
    for gains in ((kp, ki), (31.45, 28)):
        assert p002_pi_objectives.reference_iae_modal(*gains, t) == \
            pytest.approx(p002_pi_objectives.reference_iae(*gains, t), rel=1e-9)


def test_the_printed_y_pi_load_iae_matches_control_math():
    """The report's "printed PI's IAE on this plant is 0.0357" is control-math's number;
    python-control's unit load step on the same loop agrees at the printed precision."""
    assert round(p002_pi_objectives.figures(31.45, 28)["iae_load"], 4) == pytest.approx(0.0357, abs=1e-12)
