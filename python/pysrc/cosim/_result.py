"""A run's rows in memory: one numpy column per signal, with names and units, and their forms
for numpy (FMPy's structured dtype), pandas, Arrow and polars; and the step-response metrics of
the scenario's `[[metrics]]`, as `cosim run` writes them in run.json."""

from __future__ import annotations

import fnmatch
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    import pandas
    import polars
    import pyarrow


def _optional(module: str, extra: str) -> Any:
    try:
        return __import__(module)
    except ImportError as e:
        raise ImportError(
            f"{module} is not installed: fix: pip install '{extra}' (or pip install {module})"
        ) from e


class Result:
    """The recorded rows: `result["plant.x"]` is a column, `result.time` the time column."""

    def __init__(
        self,
        names: Sequence[str],
        units: Sequence[str],
        columns: Sequence[np.ndarray],
        record: Sequence[str] | None = ("*",),
        every: int = 1,
        metrics: Sequence[dict[str, Any]] | None = None,
    ) -> None:
        self._metrics = [dict(m) for m in metrics or ()]
        keep = [
            j
            for j, n in enumerate(names)
            if n == "time" or any(fnmatch.fnmatchcase(n, p) for p in (record or ()))
        ]
        if not columns:  # nothing was recorded
            keep = []
        self._names = [names[j] for j in keep]
        self._units = {names[j]: units[j] for j in keep}
        self._columns = {names[j]: columns[j][::every] for j in keep}
        for c in self._columns.values():
            c.flags.writeable = False

    @property
    def names(self) -> list[str]:
        """The signals, `time` first, in the bus's order."""
        return list(self._names)

    @property
    def units(self) -> dict[str, str]:
        """Each signal's unit (`""` where it has none)."""
        return dict(self._units)

    @property
    def metrics(self) -> list[dict[str, Any]]:
        """The step-response metrics of the scenario's `[[metrics]]` entries over every row
        the run made (`signal`, `reference`, `overshoot_percent`, `rise_time`, `iae`, …), the
        entries of run.json's `metrics`; empty without `[[metrics]]` (an SSP, a system built
        in code) or when nothing was recorded."""
        return [dict(m) for m in self._metrics]

    @property
    def time(self) -> np.ndarray:
        """The time of each row [s]."""
        return self["time"]

    def __len__(self) -> int:
        return len(self._columns["time"]) if self._columns else 0

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self._columns[name]
        except KeyError:
            from ._errors import UnknownVariableError

            raise UnknownVariableError(
                f"'{name}': no such recorded signal; signals: {', '.join(self._names)}"
            ) from None

    def __contains__(self, name: object) -> bool:
        return name in self._columns

    def __repr__(self) -> str:
        return f"Result({len(self)} rows, {len(self._names)} signals)"

    def to_numpy(self, structured: bool = False) -> np.ndarray:
        """A 2-D array (rows, signals) in the order of `names`; `structured=True` gives FMPy's
        form: one float64 field per signal, `time` first."""
        if structured:
            dtype = np.dtype([(n, np.float64) for n in self._names])
            out = np.empty(len(self), dtype=dtype)
            for n in self._names:
                out[n] = self._columns[n]
            return out
        if not self._names:
            return np.empty((0, 0))
        return np.column_stack([self._columns[n] for n in self._names])

    def to_pandas(self, index: str | None = "time") -> pandas.DataFrame:
        """A DataFrame indexed by `time` (or by row with `index=None`); the units are in
        `df.attrs["units"]`."""
        pd = _optional("pandas", "cosim-engine[pandas]")
        df = pd.DataFrame({n: self._columns[n] for n in self._names})
        if index is not None:
            df = df.set_index(index)
        df.attrs["units"] = dict(self._units)
        return df

    def to_arrow(self) -> pyarrow.Table:
        """An Arrow table; each field's unit is in its metadata (`b"unit"`)."""
        pa = _optional("pyarrow", "cosim-engine[arrow]")
        fields = [pa.field(n, pa.float64(), metadata={"unit": self._units[n]}) for n in self._names]
        return pa.table([self._columns[n] for n in self._names], schema=pa.schema(fields))


    def to_polars(self) -> polars.DataFrame:
        """A polars DataFrame, through Arrow (no copy where polars can share the buffers);
        each column's unit is in the Arrow field metadata of `to_arrow()`."""
        pl = _optional("polars", "cosim-engine[polars]")
        return pl.from_arrow(self.to_arrow())


class RunReport:
    """What `cosim.run_scenario` wrote: the paths of `signals.csv`, `run.json`, `plot.svg` and
    `run.mcap` (`None` without it), the metrics as `run.json` holds them, the rows recorded and
    the wall time of the run [s]."""

    def __init__(self, report: dict[str, Any]) -> None:
        import pathlib

        self.csv = pathlib.Path(report["csv"])
        self.run_json = pathlib.Path(report["run_json"])
        self.plot = pathlib.Path(report["plot"])
        self.mcap = pathlib.Path(report["mcap"]) if report["mcap"] is not None else None
        self.metrics: list[dict[str, Any]] = report["metrics"]
        self.rows: int = report["rows"]
        self.wall_s: float = report["wall_s"]

    def __repr__(self) -> str:
        return f"RunReport({self.rows} rows, {self.csv})"
