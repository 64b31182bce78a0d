"""Paper 002, Fig. 4 FOPI gain margin (printed 73.3 dB): the hypotheses tried, with numpy alone
(independent of control-math).

- `exact()`: the exact FOPI of the x and y rows of Table 4 on the Table 1 x and y plants and on
  the implied x plant: every gain margin (one per −180° crossing), the phase margin, the delay
  margin.
- `approximated()`: Oustaloup approximations of s^-0.7 (eq. 6, and the 2N+1-pole variant of the
  paper's ref. [16]) for N = 4..6 on several bands, on the implied x plant: the (frequency, gain
  margin) of every −180° crossing, none where the phase never crosses.

None gives 73.3 dB; docs/reproduction.md quotes the ranges, and
tests/python/test_reference_scripts.py checks them.
Run: .venv/bin/python tests/python/reference/p002_fopi_gain_margin.py
"""
from __future__ import annotations

import numpy as np

ALPHA = 0.7
#: Table 4 rows: (K_p, K_i).
ROWS = {"x": (6.0389, 11.9823), "y": (4.9848, 9.7343)}
#: Plants K/(s (T s + 1)): Table 1 x and y, and the x plant the printed x-axis controllers imply.
PLANTS = {"x1": (0.3075, 0.1906), "y1": (0.3176, 0.1066), "imp": (0.26819, 0.1042)}
#: Bands [ω_l, ω_h] of the approximations tried.
BANDS = [(0.1, 100), (0.01, 100), (0.1, 1000), (0.01, 1000), (0.001, 1000)]


def crossings(ws: np.ndarray, L: np.ndarray):
    """(gain margins in dB with their frequencies, phase margin in degrees, its frequency)."""
    ph = np.unwrap(np.angle(L))
    i = np.where(np.diff(np.sign(ph + np.pi)))[0]
    j = np.argmin(abs(np.log(abs(L))))
    gms = [(float(ws[k]), float(20 * np.log10(1 / abs(L[k])))) for k in i]
    return gms, float(180 + np.degrees(ph[j])), float(ws[j])


def exact() -> dict[tuple[str, str], dict]:
    ws = np.logspace(-3, 6, 900001)
    s = 1j * ws
    out = {}
    for r, (kp, ki) in ROWS.items():
        for p, (k, t) in PLANTS.items():
            gms, pm, wgc = crossings(ws, (kp + ki * s ** -ALPHA) * k / (s * (t * s + 1)))
            out[(r, p)] = {"gm_db": [g for _, g in gms], "pm": pm, "dm": np.radians(pm) / wgc}
    return out


def oustaloup(a, n, wl, wh):
    """Eq. 6: N zero-pole pairs, unit gain at the band's centre frequency scaled to ω^a."""
    r = wh / wl
    g, e = r ** (a / n), r ** ((1 - a) / n)
    mu, z, p = wl * np.sqrt(e), [], []
    for _ in range(n):
        z.append(mu)
        p.append(mu * g)
        mu = mu * g * e

    def shape(w):
        return np.prod([(1 + 1j * w / zz) / (1 + 1j * w / pp) for zz, pp in zip(z, p)], axis=0)

    wc = np.sqrt(wl * wh)
    kf = wc ** a / abs(shape(np.array([wc])))[0]
    return lambda w: kf * shape(w)


def chen(a, n, wl, wh):
    """The 2N+1-pole variant (ref. [16])."""
    mu = wh / wl
    k = np.arange(-n, n + 1)
    zeros = wl * mu ** ((k + n + 0.5 - 0.5 * a) / (2 * n + 1))
    poles = wl * mu ** ((k + n + 0.5 + 0.5 * a) / (2 * n + 1))
    return lambda w: wh ** a * np.prod([(1j * w + z) / (1j * w + p) for z, p in zip(zeros, poles)], axis=0)


def approximated() -> list[dict]:
    k, t = PLANTS["imp"]
    kp, ki = ROWS["x"]
    ws = np.logspace(-4, 7, 1100001)
    s = 1j * ws
    out = []
    for name, method in (("eq6", oustaloup), ("chen", chen)):
        for n in (4, 5, 6):
            for wl, wh in BANDS:
                fr = method(-ALPHA, n, wl, wh)
                gms, pm, _ = crossings(ws, (kp + ki * fr(ws)) * k / (s * (t * s + 1)))
                out.append({"method": name, "n": n, "band": (wl, wh), "gms": gms, "pm": pm})
    return out


if __name__ == "__main__":
    for (r, p), v in exact().items():
        print(r, p, [round(g, 2) for g in v["gm_db"]], round(v["pm"], 2), round(v["dm"], 4))
    for a in approximated():
        if a["gms"]:
            print(a["method"], a["n"], *a["band"], [(round(w, 1), round(g, 2)) for w, g in a["gms"]],
                  round(a["pm"], 2))
