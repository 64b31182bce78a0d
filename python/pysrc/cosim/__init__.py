"""cosim: load or build a co-simulation of FMI 2.0 FMUs and native MuJoCo plants, step it from
Python, set and get by name, snapshot it, and get its rows as numpy, pandas or Arrow data.

    import cosim
    sim = cosim.load("scenarios/crane_pi.toml").instantiate()
    result = sim.run()
    x = result["plant.x"]
"""

from ._errors import (
    BusyError,
    CosimError,
    FmuError,
    PlantError,
    ScenarioError,
    StateError,
    UnknownVariableError,
    UnstableError,
    WiringError,
)
from ._native import Simulation, Snapshot, System, load
from ._result import Result
from ._sweep import SweepResult, sweep


def simulate(
    system: System,
    *,
    stop_time: float | None = None,
    parameters: dict[str, float | int | bool] | None = None,
    record: str | list[str] | None = "*",
) -> Result:
    """Runs a system once, start to stop (FMPy's `simulate_fmu` in one call): `parameters`
    are FMU start values by name (`{"pi_x.Kp": 30.0}`), `stop_time` replaces the system's."""
    if parameters or stop_time is not None:
        system = system.copy()
        if parameters:
            system.set_parameters(parameters)
    with system.instantiate(record=record) as sim:
        return sim.run(until=stop_time)

__all__ = [
    "BusyError",
    "CosimError",
    "FmuError",
    "PlantError",
    "Result",
    "ScenarioError",
    "Simulation",
    "Snapshot",
    "StateError",
    "SweepResult",
    "System",
    "UnknownVariableError",
    "UnstableError",
    "WiringError",
    "load",
    "simulate",
    "sweep",
]
