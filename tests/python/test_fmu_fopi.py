"""The `fopi` FMU (paper 002, eq. 5, Table 4 x axis, Oustaloup N = 4 on [0.1, 100] rad/s).

Two references: scipy's exact ZOH of Kp + Ki·ORA(s^-α) built here from eq. (6) (the
discretization must be exact, 1e-9), and the true fractional PI's step response
Kp + Ki t^α / Γ(1 + α) (the approximation's error, a stated bound).
"""

from __future__ import annotations

import numpy as np
from fmpy import read_model_description
from scipy.special import gamma

from test_fmu_common import assert_close, error_driven, fmu_path, random_steps, simulate_held, tf_to_ss_zpk, zoh_reference

KP, KI, ALPHA = 6.0389, 11.9823, 0.7


def oustaloup(alpha, wl, wh, n):
    """Eq. (6) for s^|α|, inverted for α < 0, gain exact in magnitude at sqrt(wl wh)."""
    a = abs(alpha)
    g, e = (wh / wl) ** (a / n), (wh / wl) ** ((1 - a) / n)
    mu, zeros, poles = wl * np.sqrt(e), [], []
    for _ in range(n):
        nu = mu * g
        zeros.append(-mu)
        poles.append(-nu)
        mu = nu * e
    if alpha < 0:
        zeros, poles = poles, zeros
    wc = np.sqrt(wl * wh)
    s = 1j * wc
    k = wc**alpha / abs(np.prod([s - z for z in zeros]) / np.prod([s - p for p in poles]))
    return k, np.array(zeros), np.array(poles)


def law(kp=KP, ki=KI, alpha=ALPHA, n=4, wl=0.1, wh=100.0):
    k, z, p = oustaloup(-alpha, wl, wh, n)
    A, B, C, D = tf_to_ss_zpk(ki * k, z, p)
    return error_driven(A, B, C, D + kp)


def test_defaults_are_table_4_and_ti_is_calculated(tmp_path):
    md = read_model_description(str(fmu_path("fopi")))
    starts = {v.name: v.start for v in md.modelVariables}
    assert float(starts["Kp"]) == KP and float(starts["Ki"]) == KI and float(starts["alpha"]) == ALPHA
    assert int(starts["N"]) == 4 and float(starts["w_low"]) == 0.1 and float(starts["w_high"]) == 100.0
    res = simulate_held("fopi", 0.01, {"r": np.ones(2), "y": np.zeros(2)}, ["Ti"])
    assert res["Ti"][-1] == (KP / KI) ** (1 / ALPHA)


def test_matches_exact_zoh_of_the_oustaloup_controller():
    h, n = 0.01, 1000
    r, y = random_steps(7, n), random_steps(8, n)
    res = simulate_held("fopi", h, {"r": r, "y": y}, ["u"])
    assert_close(res["u"], zoh_reference(*law(), h, np.vstack([r, y])), 1e-9, "fopi vs scipy ZOH")


def test_other_order_and_band():
    h, n = 0.005, 400
    r, y = random_steps(9, n), random_steps(10, n)
    sv = {"N": 7, "w_low": 0.01, "w_high": 1000.0, "alpha": 0.4}
    res = simulate_held("fopi", h, {"r": r, "y": y}, ["u"], start_values=sv)
    assert_close(res["u"], zoh_reference(*law(alpha=0.4, n=7, wl=0.01, wh=1000.0), h, np.vstack([r, y])), 1e-9, "fopi N = 7")


def test_step_response_is_within_four_percent_of_the_true_fractional_pi():
    # Measured bound of the N = 4, [0.1, 100] rad/s approximation in the time domain: within 4 %
    # of Kp + Ki t^α/Γ(1+α) for 0.02 s <= t <= 1 s (1/ωh·2 to about 1/(10 ωl)); it drifts to
    # -15 % by 5 s because the approximated integrator has a finite DC gain.
    h, n = 0.01, 100
    res = simulate_held("fopi", h, {"r": np.ones(n), "y": np.zeros(n)}, ["u"])
    t = res["time"]
    exact = KP + KI * t**ALPHA / gamma(1 + ALPHA)
    band = (t >= 0.02) & (t <= 1.0)
    rel = np.abs(res["u"][band] - exact[band]) / exact[band]
    assert rel.max() < 0.04, rel.max()


def test_frequency_error_of_oustaloup_inside_its_band():
    # The numbers stated in controller-fmu/README.md (asserted for the FMU's own state-space
    # system in controller-fmu/tests/controller_fmu/frequency.rs): s^-α and the whole law
    # Kp + Ki s^-α.
    from test_fmu_fo_lag import max_errors, zpk_at

    k, z, p = oustaloup(-ALPHA, 0.1, 100.0, 4)
    op = zpk_at(k, z, p)
    stated = {
        (0.1, 100.0): ((1.88, 31.7), (1.41, 30.1)),
        (0.5, 20.0): ((0.115, 7.94), (0.209, 6.64)),
        (1.0, 10.0): ((0.0512, 3.99), (0.164, 2.82)),
    }
    for band, (op_err, law_err) in stated.items():
        np.testing.assert_allclose(max_errors(op, lambda s: s**-ALPHA, *band), op_err, rtol=5e-3, err_msg=str(band))
        got = max_errors(lambda s: KP + KI * op(s), lambda s: KP + KI * s**-ALPHA, *band)
        np.testing.assert_allclose(got, law_err, rtol=5e-3, err_msg=str(band))
