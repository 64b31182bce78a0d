#!/usr/bin/env python3
"""The Python package `cosim` against an FMPy loop, in one command on this machine: µs per
communication step on pi.fmu alone (constant inputs) and on crane_pi (the PI FMU on the MuJoCo
crane), for FMPy's `setReal` + `doStep` + `getReal` loop (pi.fmu only: FMPy has no native
plant), `Simulation.step()` called from Python once per step, and `Simulation.run()`; then
crane3d.fmu under pi.fmu (crane_pi_plant_fmu's loop, both FMUs, Gauss–Seidel) in CoFmuPy 1.0.0
beside `step()` and `run()`; then a crane sweep of --runs runs in runs/s on 1 and on 2 threads,
with `reuse="library"`, `"instance"` and `"none"`, beside `cosim sweep` of the same plan.
Every way's outputs are checked equal before anything is timed (CoFmuPy's trajectories too, to
the bit); the ways are interleaved (each repeat times every way once) and each figure is the
median of --repeat repeats. CoFmuPy pins an FMPy of its own, so it gets its own venv
(--cofmupy-venv, made with `pip install cofmupy==1.0.0` when missing).

    .venv/bin/python scripts/bench-python.py                  # after scripts/setup-python.sh
    .venv/bin/python scripts/bench-python.py --repeat 1 --runs 8 --steps 1000   # a quick look

On a shared or busy machine the figures say little: run it on an otherwise idle one.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import statistics
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

import cosim

ROOT = Path(__file__).resolve().parents[1]
FMUS = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target")) / "fmu"
PI = FMUS / "pi.fmu"
CRANE_FMU = FMUS / "crane3d.fmu"
CRANE_PI = ROOT / "scenarios" / "crane_pi.toml"
COSIM = Path(os.environ.get("COSIM_BIN", Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
                            / "release" / "cosim"))
H = 0.01
#: crane_pi's PI gains (`limit` stays at the FMU's start value: CoFmuPy sets no Boolean).
KP, KI = 25.32, 31.1


def pi_scenario(folder: Path, steps: int) -> Path:
    path = folder / "pi_alone.toml"
    path.write_text(textwrap.dedent(f"""\
        name = "pi_alone"
        [run]
        stop_time = {steps * H}
        step = {H}
        [[fmu]]
        name = "pi"
        path = "{PI}"
        parameters = {{ Kp = 2.0, Ki = 1.5 }}
        """))
    return path


def fmpy_pi(unzipped: str, steps: int) -> tuple[float, np.ndarray]:
    md = read_model_description(str(PI))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="pi")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0, stopTime=steps * H)
    fmu.enterInitializationMode()
    fmu.setReal([vr["Kp"], vr["Ki"]], [2.0, 1.5])
    fmu.exitInitializationMode()
    inputs, out = [vr["r"], vr["y"]], [vr["u"]]
    u = np.empty(steps)
    started = time.perf_counter()
    for k in range(steps):
        fmu.setReal(inputs, [1.0, 0.25])
        fmu.doStep(currentCommunicationPoint=k * H, communicationStepSize=H)
        u[k] = fmu.getReal(out)[0]
    wall = time.perf_counter() - started
    fmu.terminate()
    fmu.freeInstance()
    return wall, u


def by_step(system: cosim.System, steps: int, inputs: dict[str, float], signal: str):
    sim = system.instantiate()
    for name, value in inputs.items():
        sim.set(name, value)
    started = time.perf_counter()
    for _ in range(steps):
        sim.step()
    wall = time.perf_counter() - started
    values = sim.result()[signal]
    sim.close()
    return wall, values


def by_run(system: cosim.System, inputs: dict[str, float], signal: str):
    sim = system.instantiate()
    for name, value in inputs.items():
        sim.set(name, value)
    started = time.perf_counter()
    result = sim.run()
    wall = time.perf_counter() - started
    sim.close()
    return wall, result[signal]


def cofmupy_python(venv: Path) -> Path:
    """The interpreter of CoFmuPy's venv, made with `pip install cofmupy==1.0.0` if missing."""
    python = venv / "bin" / "python"
    if not python.exists():
        subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
        subprocess.run([str(python), "-m", "pip", "install", "--quiet", "cofmupy==1.0.0"],
                       check=True)
    return python


def cofmupy_run(python: Path, stop: float) -> tuple[float, dict[str, np.ndarray]]:
    """crane3d.fmu under pi.fmu in CoFmuPy (Gauss–Seidel, the PI first, as the engine orders
    them), reference 0 → 0.27 m at 0.5 s. Not Jacobi: CoFmuPy steps by h where libcosim's
    Jacobi, which cosim's follows, steps by t_{k+1} − t_k of an integer-nanosecond clock (an
    ulp apart)."""
    args = {"pi": str(PI), "crane": str(CRANE_FMU), "Kp": KP, "Ki": KI, "step": H,
            "stop": stop, "method": "gauss_seidel", "reference": {"0": 0.0, "0.5": 0.27}}
    out = subprocess.run([str(python), str(ROOT / "scripts" / "bench-cofmupy-run.py"),
                          json.dumps(args)], check=True, capture_output=True, text=True)
    data = json.loads(out.stdout.splitlines()[-1])
    return data["wall_s"], {k: np.asarray(v) for k, v in data.items() if k != "wall_s"}


def crane_and_pi_fmus(stop: float) -> cosim.System:
    """The same system in cosim: both FMUs, the same reference, Gauss–Seidel."""
    system = cosim.System(step=H, stop_time=stop, algorithm="gauss-seidel", name="crane_pi_fmus")
    system.add_fmu("pi_x", PI, parameters={"Kp": KP, "Ki": KI})
    system.add_fmu("crane", CRANE_FMU)
    system.add_source("ref", {"x": {"kind": "step", "time": 0.5, "initial": 0.0, "final": 0.27}})
    system.connect("ref.x", "pi_x.r")
    system.connect("crane.x", "pi_x.y")
    system.connect("pi_x.u", "crane.ux")
    return system


def cli_sweep(grid: dict[str, list], jobs: int, out: Path) -> tuple[float, list[dict[str, str]]]:
    """`cosim sweep` of the same grid: its wall time and sweep.csv."""
    (key, values), = grid.items()
    started = time.perf_counter()
    subprocess.run([str(COSIM), "sweep", str(CRANE_PI), "--set",
                    f"{key}={','.join(repr(float(v)) for v in values)}", "--jobs", str(jobs),
                    "-q", "--summary-only", "--out", str(out)], check=True)
    wall = time.perf_counter() - started
    with (out / "sweep.csv").open(newline="") as f:
        return wall, list(csv.DictReader(f))


def same_table(rows: list[dict], expected: list[dict[str, str]]) -> bool:
    """The Python sweep's rows against sweep.csv (every column but the wall time)."""
    def text(v):
        return "" if v is None else v if isinstance(v, str) else repr(float(v))
    return len(rows) == len(expected) and all(
        all(text(mine.get(c)) == (t if c in ("run", "outcome", "reason") or t == ""
                                  else repr(float(t)))
            for c, t in theirs.items() if c != "wall [s]")
        for mine, theirs in zip(rows, expected))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=100_000, help="steps of the pi.fmu runs")
    ap.add_argument("--runs", type=int, default=1000, help="runs of the crane sweep")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--cofmupy-venv", type=Path, default=ROOT / ".venv-cofmupy",
                    help="CoFmuPy's own venv (made when missing)")
    ap.add_argument("--cofmupy-stop", type=float, default=10.0,
                    help="stop time of the CoFmuPy comparison [s]")
    args = ap.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        tmp_path = Path(tmp)
        unzipped = extract(str(PI), unzipdir=str(tmp_path / "pi"))
        pi = cosim.load(pi_scenario(tmp_path, args.steps))
        crane = cosim.load(CRANE_PI)
        crane_steps = round(crane.stop_time / crane.step)
        pi_inputs = {"pi.r": 1.0, "pi.y": 0.25}
        ways = {
            ("pi.fmu", "FMPy setReal+doStep+getReal"): lambda: fmpy_pi(unzipped, args.steps),
            ("pi.fmu", "Simulation.step()"): lambda: by_step(pi, args.steps, pi_inputs, "pi.u"),
            ("pi.fmu", "Simulation.run()"): lambda: by_run(pi, pi_inputs, "pi.u"),
            ("crane_pi", "Simulation.step()"): lambda: by_step(crane, crane_steps, {}, "plant.x"),
            ("crane_pi", "Simulation.run()"): lambda: by_run(crane, {}, "plant.x"),
        }
        # CoFmuPy: the same trajectories first, to the bit. Its row k holds the outputs after
        # step k; ours holds the PI's output of step k at row k (Gauss–Seidel: the PI steps on
        # the crane's state of the same instant) and the crane's state after step k at k + 1.
        cofmupy = cofmupy_python(args.cofmupy_venv)
        fmus = crane_and_pi_fmus(args.cofmupy_stop)
        fmu_steps = round(args.cofmupy_stop / H)
        _, theirs = cofmupy_run(cofmupy, args.cofmupy_stop)
        for way, run in (("step", by_step), ("run", by_run)):
            for signal, rows in (("crane.x", slice(1, None)), ("pi_x.u", slice(None, -1))):
                f = (lambda: run(fmus, fmu_steps, {}, signal)) if way == "step" else (
                    lambda: run(fmus, {}, signal))
                ours = np.asarray(f()[1])[rows]
                assert np.array_equal(ours, theirs[signal]), (way, signal, float(
                    np.max(np.abs(ours - theirs[signal]))))
        ways[("crane+pi FMUs, Gauss-Seidel", "CoFmuPy 1.0.0 do_step")] = lambda: (
            cofmupy_run(cofmupy, args.cofmupy_stop)[0], None)
        ways[("crane+pi FMUs, Gauss-Seidel", "Simulation.step()")] = lambda: by_step(
            fmus, fmu_steps, {}, "crane.x")
        ways[("crane+pi FMUs, Gauss-Seidel", "Simulation.run()")] = lambda: by_run(
            fmus, {}, "crane.x")
        # Equal outputs first: FMPy's u of step k is row k; the last row repeats it.
        reference = {}
        for (case, way), f in ways.items():
            if case.startswith("crane+pi"):
                continue  # checked above
            values = np.asarray(f()[1])[: args.steps if case == "pi.fmu" else None]
            if case in reference:
                assert np.array_equal(values, reference[case]), (case, way)
            else:
                reference[case] = values
        grid = {"plant.gain_scale.ux": [float(v) for v in np.linspace(0.5, 2.0, args.runs)]}
        sweeps = {
            f"sweep jobs={jobs} reuse={reuse}": (jobs, reuse)
            for jobs in (1, 2) for reuse in ("library", "instance", "none")
        }
        tables = {
            name: [{k: v for k, v in r.items() if k != "wall [s]"}
                   for r in cosim.sweep(crane, grid=grid, jobs=jobs, reuse=reuse).rows]
            for name, (jobs, reuse) in sweeps.items()
        }
        assert all(t == next(iter(tables.values())) for t in tables.values()), "sweep tables"
        _, expected = cli_sweep(grid, 2, tmp_path / "cli-check")
        assert same_table(next(iter(tables.values())), expected), "sweep.csv"
        times: dict[str, list[float]] = {}
        for repeat in range(args.repeat):
            for (case, way), f in ways.items():
                steps = {"pi.fmu": args.steps, "crane_pi": crane_steps}.get(case, fmu_steps)
                times.setdefault(f"{case}: {way}", []).append(f()[0] / steps * 1e6)
            for jobs in (1, 2):
                wall, _ = cli_sweep(grid, jobs, tmp_path / f"cli-{repeat}-{jobs}")
                times.setdefault(f"sweep jobs={jobs} cosim sweep (CLI)", []).append(
                    args.runs / wall)
            for name, (jobs, reuse) in sweeps.items():
                started = time.perf_counter()
                cosim.sweep(crane, grid=grid, jobs=jobs, reuse=reuse)
                times.setdefault(name, []).append(args.runs / (time.perf_counter() - started))
        print(f"median of {args.repeat}; pi.fmu: {args.steps} steps, crane_pi: {crane_steps} "
              f"steps, crane+pi FMUs: {fmu_steps} steps, sweep: {args.runs} crane runs")
        print("| what | figure |\n|---|---|")
        for name, values in times.items():
            unit = "runs/s" if name.startswith("sweep") else "µs/step"
            print(f"| {name} | {statistics.median(values):.2f} {unit} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
