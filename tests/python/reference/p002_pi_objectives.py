"""Paper 002, Table 3 y row: is the printed PI (K_p 31.45, K_i 28) optimal for either reading of
"IAE" under Table 2's limits (Q ≤ 1.01, 1.4 ≤ Ms ≤ 1.6, 1.2 ≤ Mp ≤ 1.4), with python-control
(independent of control-math)?

- `figures(kp, ki)`: Q, Ms, Mp, the IAE of a unit reference step and of a unit load step.
- `reference_iae_optimum()`: a grid search of the reference-step-IAE optimum under the limits.

docs/reproduction.md quotes both for the printed PI and the grid optimum, and
tests/python/test_reference_scripts.py checks them.
Run: .venv/bin/python tests/python/reference/p002_pi_objectives.py
"""
from __future__ import annotations

import control as ct
import numpy as np

#: The Table 1 y plant.
G = ct.tf([0.3176], [0.1066, 1, 0])
W = np.logspace(-3, 4, 70001)
G_JW = G(1j * W)
#: The grid of the search: K_p 15..45 by 0.5, K_i 10..45 by 0.5.
KP_GRID, KI_GRID = np.linspace(15, 45, 61), np.linspace(10, 45, 71)


def limits(kp: float, ki) -> tuple:
    """(Q, Ms, Mp) on the frequency grid; `ki` may be an array (one row of the grid)."""
    ki = np.atleast_1d(np.asarray(ki, dtype=float))[:, None]
    c = kp + ki / (1j * W)
    s = 1 / (1 + c * G_JW)
    return (abs(ki * G_JW / (1j * W) * s).max(axis=1), abs(s).max(axis=1),
            abs(c * G_JW * s).max(axis=1))


def admissible(q, ms, mp):
    return (q <= 1.01) & (1.4 <= ms) & (ms <= 1.6) & (1.2 <= mp) & (mp <= 1.4)


def reference_iae(kp: float, ki: float, t: np.ndarray) -> float:
    """IAE of a unit reference step, the response from python-control (exact state-space
    solution)."""
    _, y = ct.step_response(ct.feedback(ct.tf([kp, ki], [1, 0]) * G, 1), t)
    return float(np.trapezoid(abs(1 - y), t))


def reference_iae_modal(kp: float, ki: float, t: np.ndarray) -> float:
    """The same IAE from the closed loop's poles: T(s) = N/D has simple poles p_i, and the step
    response is y(t) = T(0) + Σ N(p_i) / (p_i D'(p_i)) e^{p_i t} (T(0) = 1 with integral
    action). Fast enough for the whole grid; checked against `reference_iae` by the test."""
    (k,), (a, b, _) = G.num[0][0], G.den[0][0]
    num = np.array([k * kp, k * ki])
    den = np.array([a, b, k * kp, k * ki])
    poles = np.roots(den)
    residues = np.polyval(num, poles) / (poles * np.polyval(np.polyder(den), poles))
    y = 1 + (residues[:, None] * np.exp(poles[:, None] * t)).sum(axis=0).real
    return float(np.trapezoid(abs(1 - y), t))


def figures(kp: float, ki: float) -> dict:
    q, ms, mp = (float(v[0]) for v in limits(kp, ki))
    t = np.linspace(0, 30, 300001)
    _, yd = ct.step_response(ct.feedback(G, ct.tf([kp, ki], [1, 0])), t)
    return {"q": q, "ms": ms, "mp": mp, "iae_ref": reference_iae(kp, ki, t),
            "iae_load": float(np.trapezoid(abs(yd), t))}


#: The horizon of the grid search's IAE: every admissible loop has settled by 10 s.
SEARCH_T = np.linspace(0, 10, 10001)


def reference_iae_optimum() -> tuple[float, float, float]:
    """(IAE, K_p, K_i) of the admissible grid point with the least reference-step IAE."""
    best = None
    for kp in KP_GRID:
        for ki in KI_GRID[admissible(*limits(kp, KI_GRID))]:
            v = reference_iae_modal(kp, ki, SEARCH_T)
            if best is None or v < best[0]:
                best = (v, float(kp), float(ki))
    return best


if __name__ == "__main__":
    print("printed", figures(31.45, 28))
    print("ours", figures(25.01, 34.99))
    print("ref-IAE optimum on grid", reference_iae_optimum())
