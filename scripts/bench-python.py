#!/usr/bin/env python3
"""The Python package `cosim` against an FMPy loop, in one command on this machine: µs per
communication step on pi.fmu alone (constant inputs) and on crane_pi (the PI FMU on the MuJoCo
crane), for FMPy's `setReal` + `doStep` + `getReal` loop (pi.fmu only: FMPy has no native
plant), `Simulation.step()` called from Python once per step, and `Simulation.run()`; then a
crane sweep in runs/s on 1 and on 2 threads, with `reuse="library"` and `"none"`. Every way's
outputs are checked equal before anything is timed; the ways are interleaved (each repeat
times every way once) and each figure is the median of --repeat repeats.

    .venv/bin/python scripts/bench-python.py                  # after scripts/setup-python.sh
    .venv/bin/python scripts/bench-python.py --repeat 1 --runs 8 --steps 1000   # a quick look

On a shared or busy machine the figures say little: run it on an otherwise idle one.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import textwrap
import time
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

import cosim

ROOT = Path(__file__).resolve().parents[1]
PI = ROOT / "target" / "fmu" / "pi.fmu"
CRANE_PI = ROOT / "scenarios" / "crane_pi.toml"
H = 0.01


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


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=100_000, help="steps of the pi.fmu runs")
    ap.add_argument("--runs", type=int, default=121, help="runs of the crane sweep")
    ap.add_argument("--repeat", type=int, default=5)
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
        # Equal outputs first: FMPy's u of step k is row k; the last row repeats it.
        reference = {}
        for (case, way), f in ways.items():
            values = np.asarray(f()[1])[: args.steps if case == "pi.fmu" else None]
            if case in reference:
                assert np.array_equal(values, reference[case]), (case, way)
            else:
                reference[case] = values
        grid = {"plant.gain_scale.ux": list(np.linspace(0.5, 2.0, args.runs))}
        sweeps = {
            f"sweep jobs={jobs} reuse={reuse}": (jobs, reuse)
            for jobs in (1, 2) for reuse in ("library", "none")
        }
        tables = {
            name: [{k: v for k, v in r.items() if k != "wall [s]"}
                   for r in cosim.sweep(crane, grid=grid, jobs=jobs, reuse=reuse).rows]
            for name, (jobs, reuse) in sweeps.items()
        }
        assert all(t == next(iter(tables.values())) for t in tables.values()), "sweep tables"

        times: dict[str, list[float]] = {}
        for _ in range(args.repeat):
            for (case, way), f in ways.items():
                steps = args.steps if case == "pi.fmu" else crane_steps
                times.setdefault(f"{case}: {way}", []).append(f()[0] / steps * 1e6)
            for name, (jobs, reuse) in sweeps.items():
                started = time.perf_counter()
                cosim.sweep(crane, grid=grid, jobs=jobs, reuse=reuse)
                times.setdefault(name, []).append(args.runs / (time.perf_counter() - started))
        print(f"median of {args.repeat}; pi.fmu: {args.steps} steps, crane_pi: {crane_steps} "
              f"steps, sweep: {args.runs} crane runs")
        print("| what | figure |\n|---|---|")
        for name, values in times.items():
            unit = "runs/s" if name.startswith("sweep") else "µs/step"
            print(f"| {name} | {statistics.median(values):.2f} {unit} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
