#!/usr/bin/env python3
"""Sweep throughput, in one command on this machine: the same plan run by `cosim sweep run`
with --jobs 1 and --jobs 2 (runs per second, and the speed-up of two cores over one), and by
clients/python/cosim_dask.py on a LocalCluster of two one-thread worker processes against
`cosim sweep run --jobs 2` (Dask's overhead per run). The runs are interleaved (each repeat
runs every way once) and each figure is the median of --repeat repeats.

    .venv/bin/python scripts/bench-sweep.py                 # target/release/cosim, crane_pi
    .venv/bin/python scripts/bench-sweep.py --runs 40 --repeat 1

The plan: scenarios/crane_pi.toml (10 s, 1000 communication steps, a PI FMU against the MuJoCo
crane) with the x drive's gain uniform in [0.5, 2], --summary-only. Each run loads its FMU and
compiles its MJCF, as a run on a cluster does.
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "clients" / "python"))


def timed(cmd: list[str]) -> float:
    started = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - started


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cosim", default=str(ROOT / "target" / "release" / "cosim"))
    ap.add_argument("--runs", type=int, default=120)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    from dask.distributed import Client, LocalCluster
    import cosim_dask

    work = Path(tempfile.mkdtemp(prefix="bench-sweep-"))
    try:
        plan = work / "plan.json"
        subprocess.run([args.cosim, "sweep", "plan", str(ROOT / "scenarios" / "crane_pi.toml"),
                        "--sample", "plant.gain_scale.ux=uniform(0.5,2)", "--runs", str(args.runs),
                        "--seed", "1", "-o", str(plan)], check=True, stdout=subprocess.DEVNULL)
        runs = args.runs + 1  # and the nominal run
        times: dict[str, list[float]] = {"jobs 1": [], "jobs 2": [], "dask 2 workers": []}
        for r in range(args.repeat):
            for jobs in (1, 2):
                out = work / f"j{jobs}-{r}"
                times[f"jobs {jobs}"].append(timed([
                    args.cosim, "sweep", "run", str(plan), "--jobs", str(jobs), "--quiet",
                    "--summary-only", "--out", str(out)]))
                shutil.rmtree(out)
            # The cluster lives only for its own measurement (its idle processes would take
            # CPU from the others); starting it is not timed, as on a cluster it is up already.
            with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                              host="127.0.0.1", dashboard_address=None) as cluster, \
                    Client(cluster) as client:
                out = work / f"dask-{r}"
                started = time.perf_counter()
                cosim_dask.run_plan(client, plan, out, cosim=args.cosim, summary_only=True)
                times["dask 2 workers"].append(time.perf_counter() - started)
                shutil.rmtree(out)
        med = {k: statistics.median(v) for k, v in times.items()}
        print(f"{runs} crane_pi runs (10 s each), median of {args.repeat}; cosim: {args.cosim}")
        print(f"{'executor':<16} {'wall [s]':>9} {'runs/s':>8}")
        for k, t in med.items():
            print(f"{k:<16} {t:9.2f} {runs / t:8.1f}")
        print(f"speed-up of 2 cores over 1 (cosim sweep run --jobs 2 / --jobs 1): "
              f"{med['jobs 1'] / med['jobs 2']:.2f}x")
        print(f"Dask overhead against cosim sweep run --jobs 2, merge included: "
              f"{(med['dask 2 workers'] - med['jobs 2']) / runs * 1e3:.1f} ms per run")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
