"""clients/python/cosim_dask.py: a sweep plan run as Dask tasks on a LocalCluster of two worker
processes (Dask's own scheduler, serialization and workers: code no one here wrote) must merge
into the same sweep.csv, wall-time column aside, as the plan run by `cosim sweep run` alone."""
import csv
import json
import os
import subprocess
import sys

import pytest
from dask.distributed import Client, LocalCluster

from conftest import FMU_DIR, ROOT, built

sys.path.insert(0, str(ROOT / "clients" / "python"))
import cosim_dask  # noqa: E402

SAMPLES = 12
#: The plan's runs: `cosim sweep plan` puts the unmodified scenario first (id "nominal").
RUNS = 1 + SAMPLES


def cosim(cosim_bin, *args):
    p = subprocess.run([str(cosim_bin), *map(str, args)], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, f"cosim {' '.join(map(str, args))}: {p.stderr}"
    return p


def quick_crane(tmp_path):
    """scenarios/crane_pi.toml for 1 s, telemetry off, its model and FMU paths made absolute."""
    text = (ROOT / "scenarios" / "crane_pi.toml").read_text()
    for old, new in [("stop_time = 10.0", "stop_time = 1.0"), ("enabled = true", "enabled = false"),
                     ('"../', f'"{ROOT}/')]:
        assert old in text, old
        text = text.replace(old, new)
    path = tmp_path / "crane_quick.toml"
    path.write_text(text)
    return path


def sweep_table(path):
    """sweep.csv without its `wall [s]` timing column (the one column that differs run to run)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    keep = [i for i, h in enumerate(rows[0]) if h != "wall [s]"]
    assert len(keep) == len(rows[0]) - 1, f"no single 'wall [s]' column in {rows[0]}"
    return [[r[i] for i in keep] for r in rows]


@pytest.fixture(scope="module")
def plan(tmp_path_factory, cosim_bin):
    built(FMU_DIR / "pi.fmu", "cargo fmu")
    tmp = tmp_path_factory.mktemp("plan")
    path = tmp / "plan.json"
    cosim(cosim_bin, "sweep", "plan", quick_crane(tmp), "--sample", "plant.gain_scale.ux=uniform(0.5,2)",
          "--runs", SAMPLES, "--seed", 7, "-o", path)
    ids = [r["id"] for r in json.loads(path.read_text())["runs"]]
    assert ids == ["nominal"] + [f"run-{k}" for k in range(SAMPLES)]
    return path


@pytest.fixture(scope="module")
def client():
    with LocalCluster(n_workers=2, processes=True, threads_per_worker=1, host="127.0.0.1",
                      dashboard_address=None) as cluster, Client(cluster) as c:
        c.wait_for_workers(2, timeout=60)
        yield c


def test_dask_sweep_matches_the_local_sweep(plan, client, cosim_bin, tmp_path):
    cosim(cosim_bin, "sweep", "run", plan, "--out", tmp_path / "local", "--quiet")
    cosim(cosim_bin, "sweep", "merge", tmp_path / "local", "-o", tmp_path / "local_merged")
    local = sweep_table(tmp_path / "local_merged" / "sweep.csv")
    assert len(local) == 1 + RUNS and local[0][:2] == ["run", "plant.gain_scale.ux"]

    out = cosim_dask.run_plan(client, plan, tmp_path / "dask", cosim=str(cosim_bin))
    assert out == (tmp_path / "dask").resolve()
    assert sweep_table(out / "sweep.csv") == local
    for name in ["summary.csv", "summary.md", "envelope.svg"]:
        assert (out / name).is_file(), name

    # The default split (runs capped at 4x the 2 worker threads) ran in both worker processes.
    report = json.loads((out / "dask.json").read_text())
    assert report["tasks"] == 8 and sum(t["runs"] for t in report["per_task"]) == RUNS
    assert sorted(t["shard"] for t in report["per_task"]) == list(range(8))
    workers = set(client.run(os.getpid).values())
    assert len(workers) == 2 and os.getpid() not in workers
    assert {t["pid"] for t in report["per_task"]} == workers, "the tasks did not use both workers"
    assert report["failed"] == 0
    assert all(t["cosim_s"] <= t["task_s"] for t in report["per_task"])

    # Resuming: the same call again finds every result.json and reruns nothing.
    before = {p: p.stat().st_mtime_ns for p in (out / "shards").glob("shard-*/*/result.json")}
    assert len(before) == RUNS
    cosim_dask.run_plan(client, plan, out, cosim=str(cosim_bin))
    assert {p: p.stat().st_mtime_ns for p in before} == before
    assert sweep_table(out / "sweep.csv") == local


def test_a_failing_shard_raises_with_its_stderr(plan, client, tmp_path):
    fake = tmp_path / "cosim"
    fake.write_text("#!/bin/sh\necho 'cosim: the plan is broken' >&2\nexit 2\n")
    fake.chmod(0o755)
    with pytest.raises(cosim_dask.ShardError, match="exited with 2:\ncosim: the plan is broken"):
        cosim_dask.run_plan(client, plan, tmp_path / "out", cosim=str(fake), tasks=2)
