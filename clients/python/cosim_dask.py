#!/usr/bin/env python3
"""Run a `cosim sweep plan` on a Dask cluster: one task per shard, merged locally.

`cosim sweep plan SCENARIO ... -o plan.json` writes a deterministic list of runs. This module
splits that plan into N shards, submits one Dask task per shard, each of which runs

    cosim sweep run PLAN --shard I/N --out OUT/shards/shard-I --jobs J --quiet [--summary-only]

in a subprocess on a worker and returns the result rows it read back from the shard's
result.json files, and finally runs `cosim sweep merge OUT/shards/shard-* -o OUT` on the client,
which writes OUT/sweep.csv, summary.csv, summary.md and envelope.svg. `cosim sweep run` skips
runs whose result.json exists, so calling `run_plan` again with the same plan, OUT and number of
tasks resumes an interrupted sweep.

Needs only `dask` and `distributed` (plus the standard library) on the client and the workers.

What every worker needs
-----------------------
The tasks run `cosim` on the workers, so each worker needs, at the same absolute paths as on
the client (a shared filesystem such as NFS on a cluster):

* the `cosim` binary (`--cosim PATH`, default `cosim` on the worker's PATH);
* the plan file and the scenario it names (the plan records the scenario's absolute path and
  its SHA-256, which `cosim sweep run` checks), and everything the scenario refers to: the
  controller FMUs (target/fmu/*.fmu) and the MuJoCo models (models/*.xml and their meshes).
  An exported SSP archive (`cosim export-ssp`) would carry the FMUs in one file, but
  `cosim sweep plan` reads TOML scenarios only, so a sweep needs them on the shared filesystem;
* the output folder OUT, writable: each task writes OUT/shards/shard-I/ and the client merges
  those folders afterwards.

This module itself need not be installed on the workers: `run_plan` ships its task function to
them by value (cloudpickle, which `distributed` uses anyway).

Usage
-----
On the cores of this machine (`dask.distributed.LocalCluster`)::

    from dask.distributed import Client, LocalCluster
    import cosim_dask

    with LocalCluster(n_workers=4, threads_per_worker=1) as cluster, Client(cluster) as client:
        out = cosim_dask.run_plan(client, "plan.json", "results/sweep", cosim="target/release/cosim")
    print(out / "sweep.csv")

On a SLURM cluster (`pip install dask-jobqueue`)::

    from dask_jobqueue import SLURMCluster
    cluster = SLURMCluster(cores=8, processes=1, memory="8GB", walltime="01:00:00")
    cluster.scale(jobs=10)                       # 10 nodes, one worker of 8 threads each
    client = Client(cluster)
    cosim_dask.run_plan(client, "/shared/plan.json", "/shared/out",
                        cosim="/shared/bin/cosim", jobs_per_task=8)

On Kubernetes (`pip install dask-kubernetes`; the worker image holds `cosim`, and a shared
volume is mounted at the same path in every pod)::

    from dask_kubernetes.operator import KubeCluster
    cluster = KubeCluster(name="cosim", image="registry.example/cosim-worker:latest", n_workers=8)
    cosim_dask.run_plan(Client(cluster), "/shared/plan.json", "/shared/out")

From the shell::

    cosim sweep plan scenarios/crane_pi.toml --sample plant.gain_scale.ux='uniform(0.5,2)' \\
        --runs 200 --seed 7 -o plan.json
    python clients/python/cosim_dask.py plan.json --out results/sweep --local 4
    python clients/python/cosim_dask.py plan.json --out /shared/out --scheduler tcp://head:8786

Besides the merged sweep, `run_plan` writes OUT/dask.json: per task, the worker (address, host,
pid), how many runs it ran, the time spent inside the task and the time `cosim` itself took; the
difference is the task's own overhead (starting the process, reading the results). The time Dask
takes to schedule and ship a task is not in it (see `wall_s` there for the whole Dask phase).
"""
from __future__ import annotations

import argparse
import json
import os
import pathlib
import socket
import subprocess
import sys
import time

__all__ = ["run_plan", "ShardError", "main"]


class ShardError(RuntimeError):
    """`cosim sweep run` of one shard exited non-zero; the message holds its stderr."""


def _run_shard(cosim, plan, shard_dir, index, count, run_ids, jobs, summary_only):
    """The Dask task: runs shard `index`/`count` of the plan and returns its result rows.

    Returns {"rows": [result.json of each run of the shard, in plan order], "task": {...timing
    and where it ran}}.
    """
    started = time.perf_counter()
    cmd = [cosim, "sweep", "run", plan, "--shard", f"{index}/{count}", "--out", shard_dir,
           "--jobs", str(jobs), "--quiet"]
    if summary_only:
        cmd.append("--summary-only")
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, stdin=subprocess.DEVNULL)
    except OSError as e:
        raise ShardError(f"shard {index}/{count} on {socket.gethostname()}: cannot start "
                         f"{cosim!r}: {e}") from None
    cosim_s = time.perf_counter() - started
    if proc.returncode != 0:
        raise ShardError(
            f"shard {index}/{count} on {socket.gethostname()}: `{' '.join(cmd)}` exited with "
            f"{proc.returncode}:\n{proc.stderr.strip() or '(no stderr)'}")
    rows = []
    for run_id in run_ids:
        path = pathlib.Path(shard_dir, run_id, "result.json")
        try:
            rows.append(json.loads(path.read_text()))
        except (OSError, ValueError) as e:
            raise ShardError(f"shard {index}/{count}: `{' '.join(cmd)}` exited 0 but {path} "
                             f"cannot be read: {e}") from None
    try:
        from distributed import get_worker
        worker = get_worker().address
    except (ImportError, ValueError):
        worker = None
    task = {"shard": index, "runs": len(run_ids), "worker": worker, "host": socket.gethostname(),
            "pid": os.getpid(), "cosim_s": cosim_s, "task_s": time.perf_counter() - started}
    return {"rows": rows, "task": task}


def _absolute_program(cosim: str) -> str:
    """A path given with a directory part is made absolute (workers may have another cwd);
    a bare name is left to each worker's PATH."""
    if os.sep in cosim or (os.altsep and os.altsep in cosim):
        return str(pathlib.Path(cosim).resolve())
    return cosim


def _worker_threads(client) -> int:
    workers = client.scheduler_info().get("workers", {})
    return sum(w.get("nthreads", 1) for w in workers.values())


def run_plan(client, plan_path, out_dir, *, cosim="cosim", tasks=None, jobs_per_task=1,
             summary_only=False) -> pathlib.Path:
    """Runs the plan at `plan_path` on the Dask `client`'s workers and merges it into `out_dir`.

    `tasks`: how many shards (one Dask task each); default the number of runs, capped at 4x the
    cluster's worker threads, at least 1. `jobs_per_task`: `cosim sweep run --jobs` inside each
    task (give a worker that many threads' worth of cores). `summary_only`: keep only each
    run's result.json and run.json (`--summary-only`). Raises ShardError when a shard's `cosim` exits
    non-zero, and RuntimeError when the merge does. Returns `out_dir` (a Path), which then holds
    sweep.csv, summary.csv, summary.md, envelope.svg, dask.json and shards/.
    """
    import cloudpickle  # a dependency of distributed: ships _run_shard to workers by value

    plan = pathlib.Path(plan_path).resolve()
    out = pathlib.Path(out_dir).resolve()
    cosim = _absolute_program(cosim)
    run_ids = [r["id"] for r in json.loads(plan.read_text())["runs"]]
    if tasks is None:
        tasks = min(len(run_ids), 4 * max(1, _worker_threads(client)))
    tasks = max(1, min(int(tasks), len(run_ids) or 1))

    shards = out / "shards"
    shards.mkdir(parents=True, exist_ok=True)
    # Resuming with another split would put a run in two shard folders: refuse that up front.
    split = shards / "split.json"
    want = {"plan": str(plan), "tasks": tasks}
    if split.exists() and json.loads(split.read_text()) != want:
        raise RuntimeError(f"{shards} holds shards of another split ({split.read_text().strip()}); "
                           f"run with the same plan and tasks to resume, or remove it")
    split.write_text(json.dumps(want) + "\n")

    module = sys.modules[__name__]
    if module.__name__ not in cloudpickle.list_registry_pickle_by_value():
        cloudpickle.register_pickle_by_value(module)
    dirs = [shards / f"shard-{i}" for i in range(tasks)]
    started = time.perf_counter()
    futures = [
        client.submit(_run_shard, cosim, str(plan), str(dirs[i]), i, tasks,
                      run_ids[i::tasks], max(1, int(jobs_per_task)), summary_only, pure=False)
        for i in range(tasks)
    ]
    results = client.gather(futures)
    wall_s = time.perf_counter() - started

    proc = subprocess.run([cosim, "sweep", "merge", *map(str, dirs), "-o", str(out), "--quiet"],
                          capture_output=True, text=True, stdin=subprocess.DEVNULL)
    if proc.returncode != 0:
        raise RuntimeError(f"`cosim sweep merge` exited with {proc.returncode}:\n"
                           f"{proc.stderr.strip() or '(no stderr)'}")
    report = {
        "plan": str(plan), "runs": len(run_ids), "tasks": tasks, "wall_s": wall_s,
        "failed": sum(1 for r in results for row in r["rows"] if _failed(row)),
        "task_overhead_s": _mean([r["task"]["task_s"] - r["task"]["cosim_s"] for r in results]),
        "per_task": [r["task"] for r in results],
    }
    (out / "dask.json").write_text(json.dumps(report, indent=2) + "\n")
    return out


def _failed(row) -> bool:
    """A result row whose outcome is not "finished" (unstable, fmu-failed, failed)."""
    return row.get("outcome") != "finished"


def _mean(xs):
    return sum(xs) / len(xs) if xs else 0.0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        description="Run a `cosim sweep plan` on a Dask cluster (one task per shard) and merge it.",
        epilog="Example: python clients/python/cosim_dask.py plan.json --out results/sweep --local 4")
    ap.add_argument("plan", help="the plan (from `cosim sweep plan ... -o plan.json`)")
    ap.add_argument("--out", required=True, help="output folder (shared with the workers)")
    where = ap.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="ADDR", help="a running scheduler, e.g. tcp://head:8786")
    where.add_argument("--local", metavar="N", type=int,
                       help="start a LocalCluster of N one-thread worker processes (default: the "
                            "number of cores, when --scheduler is not given)")
    ap.add_argument("--cosim", default="cosim", help="the cosim binary on the workers (default: cosim)")
    ap.add_argument("--tasks", type=int, help="number of shards/tasks (default: runs, at most 4x workers)")
    ap.add_argument("--jobs-per-task", type=int, default=1, help="cosim --jobs inside each task (default 1)")
    ap.add_argument("--summary-only", action="store_true", help="keep only each run's result.json and run.json")
    args = ap.parse_args(argv)

    from dask.distributed import Client, LocalCluster

    if args.scheduler:
        cluster, client = None, Client(args.scheduler)
    else:
        cluster = LocalCluster(n_workers=args.local or os.cpu_count() or 1, threads_per_worker=1,
                               processes=True, dashboard_address=None)
        client = Client(cluster)
    try:
        out = run_plan(client, args.plan, args.out, cosim=args.cosim, tasks=args.tasks,
                       jobs_per_task=args.jobs_per_task, summary_only=args.summary_only)
    except RuntimeError as e:  # ShardError included
        print(f"cosim_dask: {e}", file=sys.stderr)
        return 1
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    report = json.loads((out / "dask.json").read_text())
    workers = {(t["host"], t["pid"]) for t in report["per_task"]}
    print(f"{report['runs']} runs in {report['tasks']} tasks on {len(workers)} worker processes: "
          f"{report['wall_s']:.2f} s; overhead inside each task "
          f"{report['task_overhead_s'] * 1e3:.1f} ms on average; {report['failed']} failed")
    print(f"results: {out / 'sweep.csv'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
