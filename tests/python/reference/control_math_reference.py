"""Reference numbers for control-math/tests/control_math/*.rs, computed with python-control / scipy.

Run: .venv/bin/python tests/python/reference/control_math_reference.py
The printed values are pasted (with this file named) into the Rust tests.
"""
import numpy as np
import control as ct
from scipy.interpolate import pade
from scipy.special import binom

np.set_printoptions(precision=15)

# 1. Margins of rational loops (python-control stability_margins, 'poly' method).
loops = {
    "pi_crane_y": ct.tf([0.3176 * 31.45, 0.3176 * 28.0], [0.1066, 1, 0, 0]),
    "third_order": ct.tf([50.0], [1, 6, 11, 6]),  # K/((s+1)(s+2)(s+3)), K = 50: GM finite
    "lambda_pid": ct.tf([3, 4, 2], [0.125, 1, 0, 0, 0]),
}
for name, L in loops.items():
    gm, pm, sm, wpc, wgc, wms = ct.stability_margins(L)
    w = np.logspace(-4, 4, 400001)
    S = 1 / (1 + L(1j * w))
    print(f"{name}: gm={gm!r} pm={pm!r} wpc={wpc!r} wgc={wgc!r} ms={np.abs(S).max()!r}")

# 2. Step response and step_info of a closed loop (exact state-space solution in python-control).
G = ct.tf([1.0], [1, 0.8, 1.0])
t = np.linspace(0, 20, 20001)
_, y = ct.step_response(G, t)
info = ct.step_info(y, t, yfinal=1.0)
print("step y(1), y(5), y(10):", y[1000], y[5000], y[10000])
print("step_info:", {k: info[k] for k in ("RiseTime", "SettlingTime", "Overshoot", "Peak", "PeakTime")})

# 3. Paper 000 eq. 16 method: [4/4] Padé of (z/z0)^alpha, z = (as+1)/(bs+1), z0 = z(2).
Kc, a, b, al = 6.6517, 0.0114243, 21.7816, 0.503186
p, q = pade([binom(al, k) for k in range(9)], 4)
z0 = (2 * a + 1) / (2 * b + 1)
to_s = lambda x: ((1 + x) * z0 - 1) / (a - (1 + x) * z0 * b)
print("eq16 zeros:", np.sort(-to_s(np.roots(p.coeffs)).real))
print("eq16 poles:", np.sort(-to_s(np.roots(q.coeffs)).real))

# 4. Delay Padé (python-control ct.pade) at w = 3 rad/s, tau = 0.2, n = 5.
num, den = ct.pade(0.2, 5)
H = ct.tf(num, den)
print("pade delay H(3j):", H(3j))
