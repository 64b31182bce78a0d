"""The `pd` FMU (paper 003, eq. 16) against scipy's exact ZOH of kp (Td s + 1)/(TN s + 1)."""

from __future__ import annotations

import numpy as np
from scipy.signal import tf2ss

from test_fmu_common import assert_close, error_driven, random_steps, simulate_held, zoh_reference

KP, TD, TN = 9727.8, 0.0177, 8.7029e-4


def test_matches_exact_zoh_of_eq_16():
    h, n = 1e-3, 1000
    r = np.zeros(n)
    y = random_steps(5, n, 1e-3)
    res = simulate_held("pd", h, {"r": r, "y": y}, ["u"])
    A, B, C, D = error_driven(*tf2ss([KP * TD, KP], [TN, 1.0]))
    ref = zoh_reference(A, B, C, D, h, np.vstack([r, y]))
    assert_close(res["u"], ref, 1e-9, "pd vs scipy ZOH")


def test_bias_and_attract_only_limit():
    h, n = 1e-3, 300
    y = random_steps(6, n, 1e-3)
    res = simulate_held("pd", h, {"r": np.zeros(n), "y": y}, ["u"], start_values={"u_bias": 2.0, "limit": True})
    A, B, C, D = error_driven(*tf2ss([KP * TD, KP], [TN, 1.0]))
    ref = np.clip(2.0 + zoh_reference(A, B, C, D, h, np.vstack([np.zeros(n), y])), 0.0, 10.0)
    assert_close(res["u"], ref, 1e-9, "biased, clipped pd")
    assert res["u"].min() >= 0.0
