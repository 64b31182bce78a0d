"""Type stubs of the native module (hand-written; `python -m mypy.stubtest cosim._native`
checks them against the module)."""

import os
from collections.abc import Mapping, Sequence
from types import TracebackType
from typing import Any, final

from ._result import Result

@final
class System:
    """A system to simulate: its components, connections and experiment."""

    def __new__(
        cls,
        step: float,
        stop_time: float,
        start_time: float = 0.0,
        algorithm: str = "gauss-seidel",
        name: str = "system",
    ) -> System: ...
    @property
    def name(self) -> str: ...
    @property
    def stop_time(self) -> float: ...
    @property
    def start_time(self) -> float: ...
    @property
    def step(self) -> float: ...
    @property
    def algorithm(self) -> str: ...
    @property
    def components(self) -> list[str]: ...
    @property
    def connections(self) -> list[tuple[str, str]]: ...
    def add_fmu(
        self,
        name: str,
        path: str | os.PathLike[str],
        *,
        parameters: Mapping[str, float | int | bool] | None = None,
        step_multiple: int = 1,
    ) -> None: ...
    def add_plant(self, name: str, model: str | os.PathLike[str], **perturbations: Any) -> None: ...
    def add_source(
        self,
        name: str,
        signals: Mapping[str, Mapping[str, Any]],
        *,
        units: Mapping[str, str] | None = None,
    ) -> None: ...
    def connect(
        self, src: str, dst: str, *, factor: float | None = None, offset: float | None = None
    ) -> None: ...
    def disturb(self, target: str, signal: Mapping[str, Any]) -> None: ...
    def set_parameters(self, values: Mapping[str, float | int | bool]) -> None: ...
    def export_ssp(self, path: str | os.PathLike[str]) -> None: ...
    def copy(self) -> System: ...
    def instantiate(
        self,
        *,
        record: str | list[str] | None = ...,
        every: int = 1,
        telemetry: None = None,
        debug_logging: bool = False,
    ) -> Simulation: ...

@final
class Simulation:
    """A running instance of a system, stepped from Python."""

    @property
    def time(self) -> float: ...
    @property
    def step_index(self) -> int: ...
    @property
    def stop_time(self) -> float: ...
    @property
    def signals(self) -> list[str]: ...
    @property
    def stepping_order(self) -> list[str]: ...
    def step(self, n: int = 1) -> float: ...
    def run(self, until: float | None = None) -> Result: ...
    def get(self, name: str) -> float: ...
    def set(self, name: str, value: float) -> None: ...
    def override(self, name: str, value: float) -> None: ...
    def release(self, name: str) -> None: ...
    def snapshot(self) -> Snapshot: ...
    def restore(self, snapshot: Snapshot) -> None: ...
    def reset(self) -> None: ...
    def result(self) -> Result: ...
    def close(self) -> None: ...
    def __enter__(self) -> Simulation: ...
    def __exit__(
        self,
        *_exc: type[BaseException] | BaseException | TracebackType | None,
    ) -> bool: ...

@final
class Snapshot:
    """A whole system's state at one communication point."""

    @property
    def point(self) -> int: ...
    @property
    def time(self) -> float | None: ...
    def __bytes__(self) -> bytes: ...
    @staticmethod
    def from_bytes(data: bytes) -> Snapshot: ...

def load(
    path: str | os.PathLike[str],
    *,
    set: dict[str, Any] | None = None,
    stop_time: float | None = None,
    step: float | None = None,
    algorithm: str | None = None,
) -> System: ...

def sweep(
    system: System,
    *,
    grid: Mapping[str, Sequence[Any]] | None = None,
    sample: Mapping[str, str] | None = None,
    n: int | None = None,
    seed: int = 0,
    lhs: bool = False,
    jobs: int | None = None,
    reuse: str = "library",
    record: bool = False,
) -> tuple[list[str], list[dict[str, Any]]]: ...

def run_scenario(
    path: str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
    *,
    set: dict[str, Any] | None = None,
    mcap: bool = True,
) -> dict[str, Any]: ...
