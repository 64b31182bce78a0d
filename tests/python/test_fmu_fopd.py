"""The `fopd` FMU (paper 003, eq. 16: kp (1 + kd s^μ), 1 ms).

Grünwald–Letnikov (default): compared with the same sum evaluated here (exact to rounding) and
with the analytic D^μ of a step, t^-μ/Γ(1−μ) (first-order GL error, a stated bound).
Oustaloup (method 1): scipy's exact ZOH of the same rational controller.
"""

from __future__ import annotations

import numpy as np
from scipy.special import binom, gamma

from test_fmu_common import assert_close, error_driven, random_steps, simulate_held, tf_to_ss_zpk, zoh_reference
from test_fmu_fopi import oustaloup

KP, KD, MU = 465.9, 1.65, 0.728


def gl_reference(e, h, memory, mu=MU):
    """u at the sample instants as the FMU reports them.

    Row 0 (before the first step h is unknown): the proportional part only. Row k >= 1 is read
    after the k-th step, when the current sample (t_k) is still the held e_{k-1} and the history
    holds e_0 .. e_{k-1} at t_0 .. t_{k-1}; the signal is 0 before t_0.
    """
    w = np.array([(-1) ** j * binom(mu, j) for j in range(memory)])
    out = [KP * e[0]]
    for k in range(1, len(e) + 1):
        samples = np.concatenate([[e[k - 1]], e[:k][::-1]])[:memory]
        out.append(KP * (samples[0] + KD * h**-mu * np.dot(w[: len(samples)], samples)))
    return np.array(out)


def test_grunwald_letnikov_sum_is_exact():
    h, n = 1e-3, 600
    e = random_steps(15, n, 1e-3)
    res = simulate_held("fopd", h, {"r": e, "y": np.zeros(n)}, ["u"], start_values={"memory": 250})
    assert_close(res["u"], gl_reference(e, h, 250), 1e-9, "fopd GL sum")


def test_grunwald_letnikov_step_matches_the_analytic_fractional_derivative():
    # D^μ of a unit step is t^-μ/Γ(1−μ); GL at h = 1 ms has a first-order error: measured below
    # 0.5 % for t >= 20 ms within the 1 s memory (default 1000 samples).
    h, n = 1e-3, 900
    res = simulate_held("fopd", h, {"r": np.ones(n), "y": np.zeros(n)}, ["u"])
    t = res["time"]
    exact = KP * (1 + KD * t[1:] ** -MU / gamma(1 - MU))
    mask = t[1:] >= 0.02
    rel = np.abs(res["u"][1:][mask] - exact[mask]) / exact[mask]
    assert rel.max() < 0.005, rel.max()


def test_oustaloup_method_matches_exact_zoh():
    h, n = 1e-3, 1000
    r, y = random_steps(16, n, 1e-3), random_steps(17, n, 1e-3)
    res = simulate_held("fopd", h, {"r": r, "y": y}, ["u"], start_values={"method": 1})
    k, z, p = oustaloup(MU, 10.0, 1e4, 4)
    A, B, C, D = tf_to_ss_zpk(KP * KD * k, z, p)
    assert_close(res["u"], zoh_reference(*error_driven(A, B, C, D + KP), h, np.vstack([r, y])), 1e-9, "fopd Oustaloup")
