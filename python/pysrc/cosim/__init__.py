"""cosim: load or build a co-simulation of FMI 2.0 FMUs and native MuJoCo plants, step it from
Python, set and get by name, snapshot it, and get its rows as numpy, pandas or Arrow data.

    import cosim
    sim = cosim.load("scenarios/crane_pi.toml").instantiate()
    result = sim.run()
    x = result["plant.x"]
"""

import os
from typing import Any

from . import _native
from ._errors import (
    BusyError,
    CosimError,
    FmuError,
    FmuWarning,
    PlantError,
    ScenarioError,
    StateError,
    UnknownVariableError,
    UnstableError,
    WiringError,
)
from ._native import Simulation, Snapshot, System, Variable, load, read_model_description
from ._result import Result, RunReport
from ._sweep import SweepResult, sweep


def simulate(
    system: System,
    *,
    stop_time: float | None = None,
    parameters: dict[str, float | int | bool] | None = None,
    record: str | list[str] | None = "*",
) -> Result:
    """Runs a system once, start to stop (FMPy's `simulate_fmu` in one call): `parameters`
    are FMU start values by name (`{"pi_x.Kp": 30.0}`); `stop_time` ends the run before the
    system's stop time."""
    if parameters or stop_time is not None:
        system = system.copy()
        if parameters:
            system.set_parameters(parameters)
    with system.instantiate(record=record) as sim:
        return sim.run(until=stop_time)


def run_scenario(
    path: str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
    *,
    set: dict[str, Any] | None = None,
    mcap: bool = True,
) -> RunReport:
    """`cosim run PATH --no-telemetry --out OUT_DIR` in this process (`--set` as `set`,
    `mcap=False` as `--no-mcap`): the same results folder, and a report of it."""
    return RunReport(_native.run_scenario(path, out_dir, set=set, mcap=mcap))

__all__ = [
    "BusyError",
    "CosimError",
    "FmuError",
    "FmuWarning",
    "PlantError",
    "Result",
    "RunReport",
    "ScenarioError",
    "Simulation",
    "Snapshot",
    "StateError",
    "SweepResult",
    "System",
    "UnknownVariableError",
    "UnstableError",
    "Variable",
    "WiringError",
    "load",
    "read_model_description",
    "run_scenario",
    "simulate",
    "sweep",
]
