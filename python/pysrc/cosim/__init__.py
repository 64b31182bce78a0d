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
    "System",
    "UnknownVariableError",
    "UnstableError",
    "WiringError",
    "load",
]
