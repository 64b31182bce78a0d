#!/usr/bin/env python3
"""One run of crane3d.fmu under pi.fmu in CoFmuPy, for scripts/bench-python.py, which runs this
file with the interpreter of CoFmuPy's own venv (`cofmupy==1.0.0` pins an FMPy of its own).

    python bench-cofmupy-run.py '{"pi": ..., "crane": ..., "Kp": ..., "Ki": ..., "step": ...,
                                  "stop": ..., "method": "gauss_seidel", "reference": {"0": 0, ...}}'

Prints one JSON line: the time column, `crane.x` and `pi_x.u` after each step, and the wall
time of the stepping loop [s] (CoFmuPy's `Coordinator.do_step`, one call per step)."""

from __future__ import annotations

import contextlib
import io
import json
import sys
import time

from cofmupy import Coordinator


def main() -> int:
    args = json.loads(sys.argv[1])
    config = {
        "cosim_method": args["method"],
        "fmus": [
            # Real parameters only: CoFmuPy 1.0.0 cannot set a Boolean one unpatched (`limit`
            # keeps the FMU's start value, as on the other side).
            {"id": "pi_x", "path": args["pi"],
             "initialization": {"Kp": args["Kp"], "Ki": args["Ki"]}},
            {"id": "crane", "path": args["crane"]},
        ],
        "connections": [
            {"source": {"type": "fmu", "id": "crane", "variable": "x"},
             "target": [{"type": "fmu", "id": "pi_x", "variable": "y"}]},
            {"source": {"type": "fmu", "id": "pi_x", "variable": "u"},
             "target": [{"type": "fmu", "id": "crane", "variable": "ux"}]},
            {"source": {"type": "literal", "values": args["reference"],
                        "interpolation": "previous"},
             "target": [{"type": "fmu", "id": "pi_x", "variable": "r"}]},
        ],
    }
    coordinator = Coordinator()
    with contextlib.redirect_stdout(io.StringIO()):  # it prints its set-up
        coordinator.start(conf_path=config)
    # Its Gauss–Seidel order within the crane–PI loop is Python's set order (it changes with
    # PYTHONHASHSEED): give it the engine's, the PI (direct feedthrough) before the crane.
    master = coordinator.master
    master.sequence_order = [
        sorted(group, key=lambda fmu: fmu != "pi_x") for group in master.sequence_order
    ]
    steps = round(args["stop"] / args["step"])
    started = time.perf_counter()
    for _ in range(steps):
        coordinator.do_step(args["step"])
    wall = time.perf_counter() - started
    results = coordinator.get_results()
    print(json.dumps({
        "time": list(results["time"]),
        "crane.x": list(results[("crane", "x")]),
        "pi_x.u": list(results[("pi_x", "u")]),
        "wall_s": wall,
    }))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
