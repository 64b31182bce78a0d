"""`cosim sweep` designs and summaries against scipy and numpy: the sampled values follow their
distributions (Kolmogorov–Smirnov), a Latin hypercube has one run per stratum, and summary.csv's
percentiles are numpy's of sweep.csv's columns, and the worst-runs table ranks sweep.csv's runs."""
import csv
import json
import subprocess

import numpy as np
import pytest
from scipy import stats

from conftest import ROOT

N = 400


def cosim(cosim_bin, *args):
    p = subprocess.run([str(cosim_bin), *map(str, args)], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, f"cosim {' '.join(map(str, args))}: {p.stderr}"
    return p


def open_loop(tmp_path):
    """The crane plant alone under a constant drive for 0.3 s: fast, and gain-dependent."""
    path = tmp_path / "open_loop.toml"
    path.write_text(f"""name = "open_loop"
[run]
stop_time = 0.3
step = 0.01
[plant]
model = "{ROOT / 'models' / 'crane3d.xml'}"
[[disturbance]]
target = "plant.ux"
signal = {{ kind = "constant", value = 0.2 }}
[[reference]]
name = "zero"
signal = {{ kind = "constant", value = 0.0 }}
[[metrics]]
signal = "plant.x"
reference = "ref.zero"
""")
    return path


def planned(cosim_bin, tmp_path, *design):
    path = tmp_path / "plan.json"
    cosim(cosim_bin, "sweep", "plan", open_loop(tmp_path), *design, "-o", path)
    plan = json.loads(path.read_text())
    runs = [r for r in plan["runs"] if r["id"] != "nominal"]
    return plan, runs


@pytest.mark.parametrize("spec,dist", [
    ("uniform(0.5,2)", stats.uniform(0.5, 1.5)),
    ("normal(1,0.1)", stats.norm(1, 0.1)),
    ("loguniform(1,8)", stats.loguniform(1, 8)),
])
def test_random_samples_follow_their_distribution(cosim_bin, tmp_path, spec, dist):
    _, runs = planned(cosim_bin, tmp_path, "--sample", f"plant.gain_scale.ux={spec}", "--runs", N,
                      "--seed", 11)
    x = np.array([r["overrides"]["plant.gain_scale.ux"] for r in runs])
    assert len(x) == N
    # A fixed seed makes this deterministic; p > 0.01 says the draws are not distinguishable
    # from the distribution at this sample size.
    assert stats.kstest(x, dist.cdf).pvalue > 0.01


def test_latin_hypercube_fills_every_stratum_and_randint_both_ends(cosim_bin, tmp_path):
    _, runs = planned(cosim_bin, tmp_path, "--sample", "plant.gain_scale.ux=normal(1,0.1)",
                      "--sample", "plant.mass_scale.payload=uniform(0.7,1.3)", "--runs", 50,
                      "--seed", 3, "--lhs")
    for key, dist in [("plant.gain_scale.ux", stats.norm(1, 0.1)),
                      ("plant.mass_scale.payload", stats.uniform(0.7, 0.6))]:
        u = dist.cdf([r["overrides"][key] for r in runs])
        assert sorted(np.floor(u * 50).astype(int)) == list(range(50)), key
    _, runs = planned(cosim_bin, tmp_path, "--sample", "plant.input_delay.ux=randint(0,5)",
                      "--runs", 200, "--seed", 1)
    counts = np.bincount([r["overrides"]["plant.input_delay.ux"] for r in runs], minlength=6)
    assert len(counts) == 6 and counts.min() > 15, counts
    assert stats.chisquare(counts).pvalue > 0.01


def test_summary_percentiles_are_numpys(cosim_bin, tmp_path):
    out = tmp_path / "sweep"
    cosim(cosim_bin, "sweep", open_loop(tmp_path), "--sample", "plant.gain_scale.ux=uniform(0.5,2)",
          "--runs", 40, "--seed", 5, "--summary-only", "--quiet", "--out", out)
    with open(out / "sweep.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 41 and all(r["outcome"] == "finished" for r in rows)
    with open(out / "summary.csv", newline="") as f:
        summary = {(r["metric"], r["field"]): r for r in csv.DictReader(f)}
    for field in ["final", "IAE", "peak deviation"]:
        x = np.array([float(r[f"plant.x {field}"]) for r in rows])
        s = summary[("plant.x", field)]
        want = np.percentile(x, [5, 50, 95])
        got = [float(s[k]) for k in ["p5", "p50", "p95"]]
        assert np.allclose(got, want, rtol=1e-12, atol=0), (field, got, want)
        assert float(s["min"]) == x.min() and float(s["max"]) == x.max()
        assert float(s["failure rate"]) == 0.0
    # The worst-runs table: the ten largest IAE / median IAE, largest first, with each run's
    # parameter (all runs finished, so none ranks first for not finishing).
    iae = {r["run"]: float(r["plant.x IAE"]) for r in rows}
    median = np.median(list(iae.values()))
    want = sorted(iae, key=lambda run: -iae[run])[:10]
    md = (out / "summary.md").read_text().split("## The worst runs", 1)[1]
    table = [line.split("|")[1:-1] for line in md.splitlines() if line.startswith("| run-")]
    assert [c[0].strip() for c in table] == want, md
    by_run = {r["run"]: r for r in rows}
    for run, params, ratio, _ in table:
        r = by_run[run.strip()]
        assert params.strip() == f"ux={r['plant.gain_scale.ux']}", (params, r)
        assert float(ratio) == pytest.approx(iae[run.strip()] / median, abs=0.005), run
    # The open-loop travel is linear in the drive's gain, to second order in the swing.
    g = np.array([float(r["plant.gain_scale.ux"] or 1.0) for r in rows])
    final = np.array([float(r["plant.x final"]) for r in rows])
    assert np.corrcoef(g, final)[0, 1] > 0.999
