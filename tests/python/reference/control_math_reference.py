"""Reference numbers for control-math/tests/control_math/reference.rs, computed with python-control
and scipy (the versions pinned in tests/python/requirements.txt).

`compute()` returns them; control-math/tests/control_math/reference.json holds them for the Rust
test, and tests/python/test_reference_scripts.py recomputes them and fails if the file is not
what python-control and scipy give. After a change of the pinned versions, regenerate the file:

    .venv/bin/python tests/python/reference/control_math_reference.py --write
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import control as ct
import numpy as np
import scipy
from scipy.interpolate import pade
from scipy.special import binom

JSON = Path(__file__).resolve().parents[3] / "control-math" / "tests" / "control_math" / "reference.json"

#: Rational loops for the margins: (name, numerator, denominator), coefficients highest power first.
LOOPS = [
    ("pi_crane_y", [0.3176 * 31.45, 0.3176 * 28.0], [0.1066, 1.0, 0.0, 0.0]),
    ("third_order", [50.0], [1.0, 6.0, 11.0, 6.0]),  # K/((s+1)(s+2)(s+3)), K = 50: GM finite
    ("lambda_pid", [3.0, 4.0, 2.0], [0.125, 1.0, 0.0, 0.0, 0.0]),
]


def finite(x: float) -> float | None:
    """JSON has no inf or NaN: an infinite gain margin or an absent crossing is null."""
    return float(x) if np.isfinite(x) else None


def margins() -> list[dict]:
    """python-control's stability_margins ('poly' method) and Ms on a dense grid."""
    out = []
    for name, num, den in LOOPS:
        L = ct.tf(num, den)
        gm, pm, _, wpc, wgc, _ = ct.stability_margins(L)
        w = np.logspace(-4, 4, 400001)
        ms = np.abs(1 / (1 + L(1j * w))).max()
        out.append({"name": name, "num": num, "den": den, "gm": finite(gm), "pm": float(pm),
                    "wpc": finite(wpc), "wgc": float(wgc), "ms": float(ms)})
    return out


def step() -> dict:
    """Step response (python-control's exact state-space solution) and step_info of
    G = 1/(s² + 0.8 s + 1) on a 1 ms grid over 20 s."""
    G = ct.tf([1.0], [1.0, 0.8, 1.0])
    t = np.linspace(0, 20, 20001)
    _, y = ct.step_response(G, t)
    info = ct.step_info(y, t, yfinal=1.0)
    return {"samples": [[k, float(y[k])] for k in (1000, 5000, 10000)],
            "rise_time": float(info["RiseTime"]), "settling_time": float(info["SettlingTime"]),
            "overshoot": float(info["Overshoot"]), "peak_time": float(info["PeakTime"])}


def eq16() -> dict:
    """Paper 000 eq. 16 method: [4/4] Padé (scipy) of (z/z0)^α, z = (a s + 1)/(b s + 1),
    z0 = z(2); the zeros and poles as positive numbers (-s), sorted."""
    kc, a, b, al, n = 6.6517, 0.0114243, 21.7816, 0.503186, 4
    p, q = pade([binom(al, k) for k in range(2 * n + 1)], n)
    z0 = (2 * a + 1) / (2 * b + 1)

    def to_s(x):
        return ((1 + x) * z0 - 1) / (a - (1 + x) * z0 * b)

    return {"kc": kc, "a": a, "b": b, "alpha": al, "order": n, "s0": 2.0,
            "zeros": sorted(float(v) for v in -to_s(np.roots(p.coeffs)).real),
            "poles": sorted(float(v) for v in -to_s(np.roots(q.coeffs)).real)}


def delay_pade() -> dict:
    """python-control's Padé of a 0.2 s delay, order 5, at ω = 3 rad/s."""
    num, den = ct.pade(0.2, 5)
    h = ct.tf(num, den)(3j)
    return {"tau": 0.2, "order": 5, "w": 3.0, "re": float(h.real), "im": float(h.imag)}


def compute() -> dict:
    return {"source": f"tests/python/reference/control_math_reference.py (python-control "
                      f"{ct.__version__}, scipy {scipy.__version__})",
            "margins": margins(), "step": step(), "eq16": eq16(), "delay_pade": delay_pade()}


if __name__ == "__main__":
    text = json.dumps(compute(), indent=1) + "\n"
    if sys.argv[1:] == ["--write"]:
        JSON.write_text(text)
        print(f"wrote {JSON}")
    else:
        print(text, end="")
