"""`cosim design` / `cosim analyze` against python-control and numpy, computed here at test time.

Every reference is independent of control-math: python-control's polynomial margins for rational
loops, and for fractional loops the exact frequency response (1j*w)**alpha evaluated by numpy with
crossings refined by scipy's brentq. Tolerances: crossings are roots on both sides (1e-7 relative);
peaks are refined by us and taken on a dense grid here (1e-5 relative).
"""
import json
import subprocess

import control as ct
import numpy as np
import pytest
from scipy.optimize import brentq

W = np.logspace(-4, 5, 900001)


def cosim(cosim_bin, *args, ok=True):
    p = subprocess.run([str(cosim_bin), *args], capture_output=True, text=True, timeout=300)
    if ok:
        assert p.returncode == 0, p.stderr
        return json.loads(p.stdout)
    return p


def margins_fr(f):
    """PM (deg), wgc, GM (abs), wpc of a loop given as a frequency-response function."""
    mag = np.abs(f(W)) - 1
    i = np.where(np.diff(np.sign(mag)))[0]
    wgc = [brentq(lambda w: abs(f(np.array([w]))[0]) - 1, W[k], W[k + 1], xtol=1e-14) for k in i]
    pm = [np.remainder(np.angle(f(np.array([w]))[0], deg=True), 360) - 180 for w in wgc]
    im = np.imag(f(W))
    j = [k for k in np.where(np.diff(np.sign(im)))[0] if np.real(f(W[k:k + 1]))[0] < 0]
    wpc = [brentq(lambda w: np.imag(f(np.array([w]))[0]), W[k], W[k + 1], xtol=1e-14) for k in j]
    return pm, wgc, [1 / abs(f(np.array([w]))[0]) for w in wpc], wpc


def same_crossovers(ours, pm, wgc):
    """Our crossover list equals the reference one, and our reported PM is the smallest |PM|."""
    assert len(ours["gain_crossovers"]) == len(wgc), (ours["gain_crossovers"], wgc)
    for a, b in zip(sorted(ours["gain_crossovers"]), sorted(wgc)):
        assert abs(a - b) < 1e-7 * b
    k = int(np.argmin(np.abs(pm)))
    assert abs(ours["phase_margin_deg"] - pm[k]) < 1e-6 and abs(ours["gain_crossover"] - wgc[k]) < 1e-7 * wgc[k]


def test_pd_design_meets_its_spec_per_python_control(cosim_bin, tmp_path):
    out = cosim(cosim_bin, "design", "pd", "--plant", "beam", "--wcg", "250", "--pm", "65", "--json", "--out-dir", str(tmp_path))
    p = out["parameters"]
    L = ct.tf([p["kp"] * p["Td"], p["kp"]], [p["TN"], 1]) * ct.tf([1.245], [1, 1.14, 9025])
    gm, pm, sm, wpc, wgc, wms = ct.stability_margins(L)
    assert abs(wgc - 250) < 1e-6 and abs(pm - 65) < 1e-6
    a = out["achieved"]["margins"]
    assert abs(a["phase_margin_deg"] - pm) < 1e-7 * pm and abs(a["gain_crossover"] - wgc) < 1e-7 * wgc
    # flat phase: central difference of the unwrapped python-control phase
    h = 1e-3
    ph = np.unwrap(np.angle(L(1j * np.array([250 - h, 250 + h]))))
    assert abs((ph[1] - ph[0]) / (2 * h)) < 1e-8
    assert (tmp_path / "pd_bode.svg").read_text().startswith("<svg")


def test_fopd_design_exact_fractional_response(cosim_bin, tmp_path):
    out = cosim(cosim_bin, "design", "fopd", "--json", "--out-dir", str(tmp_path))
    p = out["parameters"]
    f = lambda w: p["kp"] * (1 + p["kd"] * (1j * w) ** p["mu"]) * 1.245 / ((1j * w) ** 2 + 1.14j * w + 9025)
    pm, wgc, _, _ = margins_fr(f)
    # the beam's resonance gives a second crossover below it; the specified one is at 250 rad/s
    k = int(np.argmin(np.abs(np.array(wgc) - 250)))
    assert abs(wgc[k] - 250) < 1e-6 and abs(pm[k] - 65) < 1e-6
    same_crossovers(out["achieved"]["margins"], pm, wgc)


def test_lambda_design_ms_and_noise_gain(cosim_bin, tmp_path):
    out = cosim(cosim_bin, "design", "lambda", "--lambda", "0.5", "--json", "--out-dir", str(tmp_path))
    p = out["parameters"]
    assert (p["kd"], p["kp"], p["ki"], p["Tf"]) == (3.0, 4.0, 2.0, 0.125)
    C = ct.tf([p["kd"], p["kp"], p["ki"]], [p["Tf"], 1, 0])
    G = ct.tf([1], [1, 0, 0])
    S = 1 / (1 + C(1j * W) * G(1j * W))
    a = out["achieved"]
    assert abs(a["ms"]["value"] - np.abs(S).max()) < 1e-5 * a["ms"]["value"]
    # eq. 26 limit: |C/(1+CG)| at a frequency where it has converged
    mn = abs(C(1e7j) / (1 + C(1e7j) * G(1e7j)))
    assert abs(a["mn"] - mn) < 1e-6 * mn
    assert np.all(np.real(ct.poles(ct.feedback(C * G))) < 0) and a["stable"]


def test_analyze_pi_with_delay_and_gain_error(cosim_bin, tmp_path):
    out = cosim(cosim_bin, "analyze", "--controller", "pi:31.45,28", "--plant", "crane-y", "--delay", "0.05",
                "--gain", "4", "--json", "--bode", str(tmp_path / "b.svg"))
    C = ct.tf([31.45, 28], [1, 0])
    G = ct.tf([0.3176], [0.1066, 1, 0])
    nominal, delayed, gained = out["cases"]
    gm, pm, sm, wpc, wgc, wms = ct.stability_margins(C * G)
    r = nominal["report"]
    assert abs(r["margins"]["phase_margin_deg"] - pm) < 1e-7 * pm
    assert abs(r["margins"]["delay_margin"] - np.radians(pm) / wgc) < 1e-7
    L = C * G
    S = 1 / (1 + L(1j * W))
    assert abs(r["ms"]["value"] - np.abs(S).max()) < 1e-5
    assert abs(r["mp"]["value"] - np.abs(L(1j * W) * S).max()) < 1e-5
    q = np.abs(28 * G(1j * W) / (1j * W) * S).max()
    assert abs(r["q"]["value"] - q) < 1e-5
    # delay: same crossover, phase reduced by ω_gc·τ
    d = delayed["report"]["margins"]
    assert abs(d["gain_crossover"] - wgc) < 1e-7 * wgc
    assert abs(d["phase_margin_deg"] - (pm - np.degrees(wgc * 0.05))) < 1e-6
    # gain ×4
    gm4, pm4, _, _, wgc4, _ = ct.stability_margins(4 * L)
    assert abs(gained["report"]["margins"]["phase_margin_deg"] - pm4) < 1e-7 * pm4


def test_analyze_fopi_exact_and_oustaloup(cosim_bin, tmp_path):
    K, T, kp, ki, al = 0.26819, 0.1042, 6.0389, 11.9823, 0.7
    out = cosim(cosim_bin, "analyze", "--controller", f"fopi:{kp},{ki},{al}", "--plant", f"integrator-lag:{K},{T}",
                "--json", "--bode", str(tmp_path / "b.svg"))
    f = lambda w: (kp + ki * (1j * w) ** -al) * K / (1j * w * (T * 1j * w + 1))
    pm, wgc, gms, wpc = margins_fr(f)
    m = out["cases"][0]["report"]["margins"]
    assert abs(m["phase_margin_deg"] - pm[0]) < 1e-6 and abs(m["gain_crossover"] - wgc[0]) < 1e-7 * wgc[0]
    assert abs(m["gain_margin"] - gms[0]) < 1e-6 * gms[0]
    # Oustaloup N = 4 on [0.1, 100] (paper 002 eq. 6, k_f exact at the centre), built here
    r, a = 1000.0, -al  # s^a with a = -alpha
    g, e = r ** (a / 4), r ** ((1 - a) / 4)
    mu, zs, ps = 0.1 * np.sqrt(e), [], []
    for _ in range(4):
        zs.append(mu); ps.append(mu * g); mu = mu * g * e
    shape = lambda w: np.prod([(1 + 1j * w / z) / (1 + 1j * w / p) for z, p in zip(zs, ps)], axis=0)
    kf = np.sqrt(10.0) ** a / abs(shape(np.array([np.sqrt(10.0)]))[0])
    fo = lambda w: (kp + ki * kf * shape(w)) * K / (1j * w * (T * 1j * w + 1))
    out = cosim(cosim_bin, "analyze", "--controller", f"fopi:{kp},{ki},{al}", "--plant", f"integrator-lag:{K},{T}",
                "--oustaloup", "4,0.1,100", "--json", "--bode", str(tmp_path / "b.svg"))
    pm, wgc, _, _ = margins_fr(fo)
    same_crossovers(out["cases"][0]["report"]["margins"], pm, wgc)


def test_optimal_pi_meets_constraints_per_python_control(cosim_bin, tmp_path):
    out = cosim(cosim_bin, "design", "optimal-pi", "--plant", "crane-y", "--particles", "10", "--iterations", "15",
                "--json", "--out-dir", str(tmp_path))
    p = out["parameters"]
    C = ct.tf([p["Kp"], p["Ki"]], [1, 0])
    G = ct.tf([0.3176], [0.1066, 1, 0])
    S = 1 / (1 + C(1j * W) * G(1j * W))
    ms = np.abs(S).max()
    mp = np.abs(C(1j * W) * G(1j * W) * S).max()
    q = np.abs(p["Ki"] * G(1j * W) / (1j * W) * S).max()
    assert q <= 1.01 + 1e-6 and 1.4 - 1e-6 <= ms <= 1.6 + 1e-6 and 1.2 - 1e-6 <= mp <= 1.4 + 1e-6
    # IAE of the unit load step, python-control's exact step response on a fine grid
    t = np.linspace(0, 20, 200001)
    _, y = ct.step_response(ct.feedback(G, C), t)
    iae = np.trapezoid(np.abs(y), t)
    assert abs(out["details"]["iae"] - iae) < 1e-4 * iae


@pytest.mark.parametrize("args,msg", [
    (["design", "fo-lag"], "no finite minimiser"),
    (["design", "fopi", "--plant", "crane-y", "--pm", "80"], "no solution"),
    (["design", "pd", "--plant", "beam", "--wcg", "10", "--pm", "65"], "no solution"),
    (["design", "optimal-pi", "--ms", "0.5,0.9", "--particles", "4", "--iterations", "3"], "constraint not met"),
    (["design", "lambda", "--lambda=-1"], "λ must be"),
    (["analyze", "--controller", "pi:1", "--plant", "crane-x"], "takes 2 numbers"),
])
def test_solver_failures_exit_nonzero_with_reason(cosim_bin, args, msg, tmp_path):
    p = cosim(cosim_bin, *args, "--out-dir" if args[0] == "design" else "--json", *( [str(tmp_path)] if args[0] == "design" else []), ok=False)
    assert p.returncode != 0 and msg in p.stderr, p.stderr


def test_design_help_has_an_example_per_method(cosim_bin):
    h = subprocess.run([str(cosim_bin), "design", "--help"], capture_output=True, text=True).stdout
    for m in ("lambda", "fo-lag", "fopi", "optimal-pi", "fopd", "pd"):
        assert f"cosim design {m} " in h, m


def test_maione_fopi_meets_its_phase_margin_exactly(cosim_bin, tmp_path):
    out = cosim(cosim_bin, "design", "fopi", "--plant", "crane-y", "--alpha", "0.7", "--pm", "43", "--json",
                "--out-dir", str(tmp_path))
    p = out["parameters"]
    K, T = 0.3176, 0.1066
    f = lambda w: (p["Kp"] + p["Ki"] * (1j * w) ** -p["alpha"]) * K / (1j * w * (T * 1j * w + 1))
    pm, wgc, _, _ = margins_fr(f)
    assert abs(pm[0] - 43) < 1e-6
    assert abs(wgc[0] - out["details"]["wgc"]) < 1e-7 * wgc[0]
    # paper 002 Table 4, y row, at its printed precision
    assert abs(p["Kp"] - 4.9848) < 5e-5 and abs(p["Ki"] - 9.7343) < 5e-5


def test_design_packages_the_controller_as_fmu(cosim_bin, tmp_path):
    import zipfile
    out = cosim(cosim_bin, "design", "fopi", "--plant", "crane-y", "--pm", "43", "--json",
                "--out-dir", str(tmp_path), "--fmu", str(tmp_path / "fmu"))
    with zipfile.ZipFile(out["fmu"]) as z:
        md = z.read("modelDescription.xml").decode()
        starts = z.read("resources/start_values.txt").decode()
    kp = out["parameters"]["Kp"]
    assert f"Kp = {kp!r}" in starts or f"Kp = {kp}" in starts, starts
    assert 'modelIdentifier="fopi"' in md


def test_analyze_step_metrics_match_python_control_step_info(cosim_bin, tmp_path):
    out = cosim(cosim_bin, "analyze", "--controller", "pi:31.45,28", "--plant", "crane-y", "--step", "--json",
                "--bode", str(tmp_path / "b.svg"))
    st = out["cases"][0]["step"]
    C = ct.tf([31.45, 28], [1, 0])
    G = ct.tf([0.3176], [0.1066, 1, 0])
    t = np.linspace(0, st["t_end"], 20001)  # the same sample grid
    _, y = ct.step_response(ct.feedback(C * G), t)
    info = ct.step_info(y, t, yfinal=1.0)
    # identical definitions on identical samples of the exact solution: equal up to sample timing
    assert abs(st["reference"]["rise_time"] - info["RiseTime"]) < 1e-9
    assert abs(st["reference"]["settling_time"] - info["SettlingTime"]) < 1e-9
    assert abs(st["reference"]["overshoot"] - info["Overshoot"]) < 1e-6
    assert abs(st["iae"] - np.trapezoid(np.abs(1 - y), t)) < 1e-9
    _, yd = ct.step_response(ct.feedback(G, C), t)
    assert abs(st["load_iae"] - np.trapezoid(np.abs(yd), t)) < 1e-9
    # eq. 13 structure of paper 001: y/r = (λs/4 + 1)/(λs + 1)^4, IAE = 4λ − λ/4 exactly; load
    # response λ³(λs + 4)/(λs + 1)^4 ≥ 0, so its IAE is its integral 4λ³
    out = cosim(cosim_bin, "analyze", "--controller", "pid:4,2,3,0.125", "--plant", "double-integrator", "--step",
                "--json", "--bode", str(tmp_path / "b.svg"))
    st = out["cases"][0]["step"]
    assert st["reference"]["overshoot"] < 1e-9 and abs(st["iae"] - 1.875) < 1e-4
    assert abs(st["load_iae"] - 0.5) < 1e-4


def oustaloup(alpha, wb, wh, n):
    """Oustaloup's approximation of s**alpha on [wb, wh] with 2n+1 zeros and poles."""
    k = np.arange(-n, n + 1)
    wz = wb * (wh / wb) ** ((k + n + 0.5 * (1 - alpha)) / (2 * n + 1))
    wp = wb * (wh / wb) ** ((k + n + 0.5 * (1 + alpha)) / (2 * n + 1))
    return ct.zpk(-wz, -wp, wh ** alpha)


def rhp_closed_loop_poles(L):
    return int(np.sum(np.real(ct.poles(ct.feedback(ct.ss(L)))) > 0))


@pytest.mark.parametrize("design,controller,plant,band", [
    (["fopi", "--plant", "crane-y", "--alpha", "0.7", "--pm", "43"], "fopi", "crane-y", (1e-3, 1e5)),
    (["fopd", "--plant", "beam", "--wcg", "250", "--pm", "65"], "fopd", "beam", (0.25, 2.5e5)),
])
def test_fractional_verdicts_agree_with_python_control_on_oustaloup_approximations(
        cosim_bin, tmp_path, design, controller, plant, band):
    """Paper 002 Table 4's FOPI and paper 003 eq. 16's FO-PD are stable (an eigenvalue test on a
    70-cell approximation once called them unstable). Our verdict comes from the Nyquist criterion
    on the exact loop; python-control's closed-loop poles of Oustaloup approximations (order 10,
    band two decades past every crossover) must agree with it at 0.9x and 1.1x of our exact gain
    and delay margins, the delay as a 10th-order Pade approximant."""
    out = cosim(cosim_bin, "design", *design, "--json", "--out-dir", str(tmp_path))
    p, a = out["controller"], out["achieved"]
    assert a["stable"] and a["unstable_poles"] == 0
    if controller == "fopi":
        spec = f"fopi:{p['kp']},{p['ki']},{p['alpha']}"
        C = p["kp"] + p["ki"] * oustaloup(-p["alpha"], *band, 10)
        G = ct.tf([0.3176], [0.1066, 1, 0])
    else:
        spec = f"fopd:{p['kp']},{p['kd']},{p['mu']}"
        C = p["kp"] * (1 + p["kd"] * oustaloup(p["mu"], *band, 10))
        G = ct.tf([1.245], [1, 1.14, 9025])
    assert rhp_closed_loop_poles(C * G) == 0
    gm, dm = a["margins"]["gain_margin"], a["delay_margin"]
    cases = []
    if gm is not None:  # an infinite gain margin is null in JSON
        cases += [(0.9 * gm, 0.0), (1.1 * gm, 0.0)]
    cases += [(1.0, 0.9 * dm), (1.0, 1.1 * dm)]
    for gain, delay in cases:
        run = cosim(cosim_bin, "analyze", "--controller", spec, "--plant", plant, "--gain", str(gain),
                    "--delay", str(delay), "--json")["cases"]
        r = next(c["report"] for c in run if c["gain"] == gain and c["delay"] == delay)
        L = C * G * gain
        if delay > 0:
            L = L * ct.tf(*ct.pade(delay, 10))
        reference = rhp_closed_loop_poles(L)
        assert r["stable"] == (reference == 0), (gain, delay, r["unstable_poles"], reference)
        # An unstable loop has no delay margin (null in JSON).
        assert (r["delay_margin"] is None) == (not r["stable"])
