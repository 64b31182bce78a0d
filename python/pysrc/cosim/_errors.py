"""The exceptions of `cosim`: one tree under `CosimError`, raised by the native module with the
one-line message the `cosim` command prints (naming the file, key or component and the fix)."""

from __future__ import annotations


class CosimError(Exception):
    """Any error of a co-simulation: loading, wiring, an FMU, the plant, the run's state."""

    def __init__(self, message: str, **attributes: object) -> None:
        super().__init__(message)
        for key, value in attributes.items():
            setattr(self, key, value)

    def __str__(self) -> str:
        # KeyError's own __str__ would quote the message.
        return str(self.args[0]) if self.args else ""


class ScenarioError(CosimError, ValueError):
    """The scenario or SSP file (or an override, a parameter value) is not valid."""


class WiringError(CosimError, ValueError):
    """Connections that cannot be resolved: an unknown port, a type or unit mismatch, an
    algebraic loop, a `set` on a connected input."""


class FmuError(CosimError):
    """An FMU could not be loaded, or one of its calls failed."""

    component: str | None
    function: str | None
    status: str | None

    def __init__(
        self,
        message: str,
        component: str | None = None,
        function: str | None = None,
        status: str | None = None,
    ) -> None:
        super().__init__(message)
        self.component = component
        self.function = function
        self.status = status


class PlantError(CosimError):
    """The native MuJoCo plant could not be built or stepped."""


class UnstableError(PlantError):
    """The plant's simulation diverged (MuJoCo flagged it unstable)."""


class StateError(CosimError):
    """A call the simulation's state does not allow, or a snapshot that cannot be taken or
    restored."""


class UnknownVariableError(CosimError, KeyError):
    """A name that is no signal and no variable of a component."""


class BusyError(CosimError):
    """The simulation is in use by another thread."""


class FmuWarning(UserWarning):
    """Something about an FMU worth knowing that does not stop the run: an FMU instantiated
    fresh per run in a sweep because its `fmi2Reset` failed."""


__all__ = [
    "BusyError",
    "CosimError",
    "FmuError",
    "FmuWarning",
    "PlantError",
    "ScenarioError",
    "StateError",
    "UnknownVariableError",
    "UnstableError",
    "WiringError",
]
