"""The `fo_lag` FMU (paper 000: eq. 1 with eq. 14 parameters, eq. 16 approximation, prefilter).

References: (1) the [4/4] Padé approximant about s0 = 2 rad/s computed here with
scipy.interpolate.pade, which reproduces the printed eq. (16), and scipy's exact ZOH of the
resulting loop; (2) the printed eq. (16) itself, to its printed precision; (3) the exact
fractional compensator's step response by numerical Laplace inversion (fixed Talbot), to show
where the approximation holds.
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import pade
from scipy.signal import zpk2ss

from test_fmu_common import assert_close, error_driven, random_steps, simulate_held, zoh_reference

KC, A, B, ALPHA = 6.6517, 0.0114243, 21.7816, 0.503186
EQ16 = (0.16926, [-37.27, -5.673, -1.434, -0.3108], [-12.88, -2.79, -0.7055, -0.1076])


def taylor(s0, m):
    """Taylor coefficients of Kc((a s+1)/(b s+1))^α about s0, via the series of its logarithm."""
    l = np.zeros(m + 1)
    l[0] = np.log(KC) + ALPHA * (np.log(1 + A * s0) - np.log(1 + B * s0))
    for k in range(1, m + 1):
        l[k] = ALPHA * (-1) ** (k + 1) * ((A / (1 + A * s0)) ** k - (B / (1 + B * s0)) ** k) / k
    e = np.zeros(m + 1)
    e[0] = np.exp(l[0])
    for k in range(1, m + 1):
        e[k] = sum(j * l[j] * e[k - j] for j in range(1, k + 1)) / k
    return e


def pade_about(s0=2.0, n=4):
    p, q = pade(taylor(s0, 2 * n), n)  # polynomials in (s - s0)

    def in_s(poly):
        out = np.zeros(1)
        for i, c in enumerate(poly.coeffs[::-1]):
            out = np.polyadd(out, float(c) * np.poly(np.full(i, s0)))  # c (s - s0)^i
        return out

    num, den = in_s(p), in_s(q)
    return num[0] / den[0], np.sort(np.roots(num).real), np.sort(np.roots(den).real)


def loop(k, zeros, poles, tau=0.5):
    """u = C(s)(F(s) r − y) with F = 1/(tau s + 1), states [x_f, x_c]."""
    Ac, Bc, Cc, Dc = zpk2ss(zeros, poles, k)
    nc = Ac.shape[0]
    Aa = np.zeros((nc + 1, nc + 1))
    Aa[0, 0] = -1 / tau
    Aa[1:, 0] = Bc[:, 0]
    Aa[1:, 1:] = Ac
    Ba = np.zeros((nc + 1, 2))
    Ba[0, 0] = 1 / tau
    Ba[1:, 1] = -Bc[:, 0]
    Ca = np.hstack([[[Dc[0, 0]]], Cc])
    Da = np.array([[0.0, -Dc[0, 0]]])
    return Aa, Ba, Ca, Da


def test_pade_about_two_is_the_printed_eq_16():
    k, z, p = pade_about()
    k16, z16, p16 = EQ16
    assert abs(k - k16) <= 0.5e-5
    np.testing.assert_allclose(z, sorted(z16), rtol=5e-4)
    np.testing.assert_allclose(p, sorted(p16), rtol=5e-4)


def test_matches_exact_zoh_with_prefilter():
    h, n = 1e-3, 3000
    r, y = random_steps(11, n), random_steps(12, n, 0.3)
    res = simulate_held("fo_lag", h, {"r": r, "y": y}, ["u"])
    k, z, p = pade_about()
    ref = zoh_reference(*loop(k, z, p), h, np.vstack([r, y]), x0=np.r_[y[0], np.zeros(4)])
    assert_close(res["u"], ref, 1e-9, "fo_lag vs scipy ZOH")
    # And against the printed eq. 16, whose coefficients carry 4-5 significant digits.
    ref16 = zoh_reference(*loop(*EQ16), h, np.vstack([r, y]), x0=np.r_[y[0], np.zeros(4)])
    assert_close(res["u"], ref16, 2e-3, "fo_lag vs printed eq. 16")


def test_without_prefilter_and_other_order():
    h, n = 1e-3, 1000
    r, y = random_steps(13, n), random_steps(14, n)
    res = simulate_held("fo_lag", h, {"r": r, "y": y}, ["u"], start_values={"tau_f": 0.0, "order": 3, "s0": 5.0})
    k, z, p = pade_about(5.0, 3)
    assert_close(res["u"], zoh_reference(*error_driven(*zpk2ss(z, p, k)), h, np.vstack([r, y])), 1e-9, "order 3")


def talbot_step(F, t, M=24):
    """Inverse Laplace transform of F(s)/s at t > 0 by the fixed Talbot method (Abate–Valkó)."""
    r = 2 * M / (5 * t)
    theta = np.arange(1, M) * np.pi / M
    s = r * theta * (1 / np.tan(theta) + 1j)
    sigma = theta + (theta / np.tan(theta) - 1) / np.tan(theta)
    total = 0.5 * np.exp(r * t) * (F(r) / r).real
    total += np.sum((np.exp(t * s) * F(s) / s * (1 + 1j * sigma)).real)
    return r / M * total


def test_step_response_tracks_the_fractional_compensator_where_the_approximation_holds():
    # Error step e = 1 (no prefilter). Measured: within 1.5 % of the exact fractional response for
    # 0.02 s <= t <= 5 s (within 0.03 % from 1 s on); outside, the approximant's high-frequency
    # gain (0.169 vs 0.149 V/rad) shows for t < 20 ms, and its DC gain (5.847 instead of
    # Kc = 6.6517 V/rad) for t >> b = 21.8 s.
    h, n = 1e-3, 5000
    res = simulate_held("fo_lag", h, {"r": np.ones(n), "y": np.zeros(n)}, ["u"], start_values={"tau_f": 0.0})
    C = lambda s: KC * ((A * s + 1) / (B * s + 1)) ** ALPHA  # noqa: E731
    ts = np.array([0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0])
    exact = np.array([talbot_step(C, t) for t in ts])
    got = np.interp(ts, res["time"], res["u"])
    rel = np.abs(got - exact) / np.abs(exact)
    assert rel.max() < 0.015, rel
    assert rel[ts >= 1.0].max() < 3e-4, rel


def max_errors(approx, exact, lo, hi, points=30001):
    """Largest |magnitude error| (dB) and |phase error| (deg) on a log grid over [lo, hi]."""
    w = np.logspace(np.log10(lo), np.log10(hi), points)
    ratio = approx(1j * w) / exact(1j * w)
    return np.abs(20 * np.log10(np.abs(ratio))).max(), np.abs(np.degrees(np.angle(ratio))).max()


def zpk_at(k, zeros, poles):
    return lambda s: k * np.prod([s - z for z in zeros], axis=0) / np.prod([s - p for p in poles], axis=0)


def test_frequency_error_of_eq_16_against_the_exact_compensator():
    # The numbers stated in controller-fmu/README.md (the Rust test
    # tests/controller_fmu/frequency.rs asserts the same for the state-space system the FMU steps).
    # numpy's complex power is the principal branch, as for C(jω) on the right half of the
    # arguments it takes here.
    exact = lambda s: KC * ((A * s + 1) / (B * s + 1)) ** ALPHA  # noqa: E731
    approx = zpk_at(*pade_about())
    for band, stated in {(0.1, 100.0): (0.386, 5.46), (0.3, 40.0): (0.376, 2.35), (1.0, 10.0): (0.0519, 0.193)}.items():
        got = max_errors(approx, exact, *band)
        np.testing.assert_allclose(got, stated, rtol=5e-3, err_msg=str(band))
    # The printed eq. 16 (4-5 digits) has the same errors to the stated precision.
    np.testing.assert_allclose(max_errors(zpk_at(*EQ16), exact, 0.1, 100.0), (0.386, 5.46), rtol=5e-3)
