"""`cosim.sweep`: the runs of a plan (the run ids and values of `cosim sweep plan` for the same
arguments) on all cores of this process, the GIL released while they run, and their table:
`sweep.csv`'s columns (`run`, the varied keys, `outcome`, `reason`, each metric's fields,
`wall [s]`) as a list of dicts, a pandas DataFrame, and each run's rows when recorded."""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any, Literal

from . import _native
from ._errors import FmuWarning
from ._result import Result, _optional

if TYPE_CHECKING:
    import pandas


class SweepResult:
    """The runs of a sweep in plan order: `keys` (the varied ones), `rows` (one dict per run,
    `sweep.csv`'s columns), `table` (the same as a DataFrame), `results[id]` (a run's
    `Result`, when recorded)."""

    def __init__(
        self,
        keys: Sequence[str],
        runs: Sequence[Mapping[str, Any]],
        record: Sequence[str] | None,
        notes: Sequence[str] = (),
    ) -> None:
        self.keys = list(keys)
        self.notes = list(notes)
        self.rows: list[dict[str, Any]] = []
        self.results: dict[str, Result] = {}
        for run in runs:
            # A run leaves a key at the scenario's value (the nominal run): None, as sweep.csv's
            # empty field.
            row: dict[str, Any] = {"run": run["id"]}
            row.update({k: run["overrides"].get(k) for k in self.keys})
            row["outcome"] = run["outcome"]
            row["reason"] = run["reason"] or ""
            row.update(run["metrics"])
            row["wall [s]"] = run["wall_s"]
            self.rows.append(row)
            if run["columns"] is not None:
                names, units, columns = run["columns"]
                self.results[run["id"]] = Result(names, units, columns, record)

    def __len__(self) -> int:
        return len(self.rows)

    def __repr__(self) -> str:
        finished = sum(r["outcome"] == "finished" for r in self.rows)
        return f"SweepResult({len(self.rows)} runs, {finished} finished)"

    @property
    def table(self) -> pandas.DataFrame:
        """The runs as a DataFrame, one row per run, `sweep.csv`'s columns."""
        pd = _optional("pandas", "cosim-engine[pandas]")
        return pd.DataFrame(self.rows)


def sweep(
    system: _native.System,
    *,
    grid: Mapping[str, Sequence[Any]] | None = None,
    sample: Mapping[str, str] | None = None,
    n: int | None = None,
    seed: int = 0,
    lhs: bool = False,
    jobs: int | None = None,
    reuse: Literal["library", "instance", "none"] = "library",
    record: Sequence[str] | None = None,
) -> SweepResult:
    """Runs a system loaded from a scenario file over a grid (`grid={"pi_x.Kp": [10, 20]}`:
    every combination), seeded random samples (`sample={"pi_x.Kp": "loguniform(10,40)"}`,
    `n` runs, `seed`, `lhs=True` for a Latin hypercube) or both, on `jobs` threads (default:
    every core). `reuse="library"` loads each FMU once and instantiates it fresh per run;
    `"none"` loads it anew per run. `record` (glob patterns) keeps those signals' rows of
    every run in `results`. `reuse="instance"` keeps the instances between runs and resets
    them through `fmi2Reset`; an FMU whose reset fails is instantiated fresh per run instead,
    with a `cosim.FmuWarning` and a line in `notes`."""
    keys, runs, notes = _native.sweep(
        system,
        grid=dict(grid) if grid is not None else None,
        sample=dict(sample) if sample is not None else None,
        n=n,
        seed=seed,
        lhs=lhs,
        jobs=jobs,
        reuse=reuse,
        record=record is not None,
    )
    for note in notes:
        warnings.warn(note, FmuWarning, stacklevel=2)
    return SweepResult(keys, runs, record, notes)
