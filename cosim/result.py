"""Recorded results of a run: time grid, port histories, units, metadata."""

from __future__ import annotations

import csv
import fnmatch
import json
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["Result"]

_META_KEY = "__meta__"
_TIME_KEY = "__time__"


class Result(Mapping[str, np.ndarray]):
    """Histories of recorded ports, keyed ``"component.port"``.

    ``result.time`` is the time grid (s), ``result["a.y"]`` the history (first axis is
    time; array ports keep their shape after it), ``result.units[name]`` and
    ``result.descriptions[name]`` the port metadata, ``result.metadata`` the run's set-up
    (step size, scheme, parameters, package versions, status).  A run that failed or was
    interrupted still yields a Result: ``metadata["status"]`` says which, and the data
    hold every point recorded before it stopped.
    """

    def __init__(
        self,
        time: np.ndarray,
        data: dict[str, np.ndarray],
        units: dict[str, str] | None = None,
        descriptions: dict[str, str] | None = None,
        metadata: dict[str, Any] | None = None,
    ):
        self.time = np.asarray(time, dtype=float)
        self._data = dict(data)
        self.units = dict(units or {})
        self.descriptions = dict(descriptions or {})
        self.metadata = dict(metadata or {})
        for name, values in self._data.items():
            if len(values) != len(self.time):
                raise ValueError(f"Result: {name!r} has {len(values)} rows for {len(self.time)} time points")

    # Mapping interface
    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self._data[name]
        except KeyError:
            import difflib

            close = difflib.get_close_matches(name, self._data, n=3)
            hint = f"; did you mean {', '.join(close)}?" if close else ""
            raise KeyError(f"{name!r} was not recorded{hint}") from None

    def __iter__(self) -> Iterator[str]:
        return iter(self._data)

    def __len__(self) -> int:
        return len(self._data)

    def __repr__(self) -> str:
        status = self.metadata.get("status", "?")
        return f"<Result {len(self._data)} series x {len(self.time)} points, status={status}>"

    @property
    def status(self) -> str:
        return str(self.metadata.get("status", "unknown"))

    def select(self, pattern: str) -> list[str]:
        """Names matching a glob pattern, e.g. ``"pile.*"``."""
        return [n for n in self._data if fnmatch.fnmatchcase(n, pattern)]

    def label(self, name: str) -> str:
        """``name [unit]`` for plot axes."""
        unit = self.units.get(name, "")
        return f"{name} [{unit or '-'}]"

    # ------------------------------------------------------------------ export
    def to_csv(self, path: str | Path) -> Path:
        """Write scalars (arrays flattened to ``name[i]`` columns) with a units row."""
        path = Path(path)
        cols: list[tuple[str, str, np.ndarray]] = [("time", "s", self.time)]
        for name, values in self._data.items():
            unit = self.units.get(name, "")
            if values.ndim == 1:
                cols.append((name, unit, values))
            else:
                flat = values.reshape(len(values), -1)
                for j, idx in enumerate(np.ndindex(*values.shape[1:])):
                    cols.append((f"{name}[{','.join(map(str, idx))}]", unit, flat[:, j]))
        with path.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow([c[0] for c in cols])
            w.writerow([c[1] for c in cols])
            # Real as repr(float) (round-trips exactly), Integer and Boolean as whole numbers
            fmt = [int if c[2].dtype.kind in "biu" else float for c in cols]
            for i in range(len(self.time)):
                w.writerow([repr(f(c[2][i])) for f, c in zip(fmt, cols)])
        return path

    def to_dataframe(self) -> Any:
        """A pandas DataFrame of the scalar series indexed by time (requires pandas)."""
        try:
            import pandas as pd
        except ImportError as exc:  # pragma: no cover - depends on environment
            raise ImportError("Result.to_dataframe needs pandas: pip install pandas") from exc
        scalars = {n: v for n, v in self._data.items() if v.ndim == 1}
        df = pd.DataFrame(scalars, index=pd.Index(self.time, name="time [s]"))
        df.attrs["units"] = {n: self.units.get(n, "") for n in scalars}
        return df

    def save(self, path: str | Path) -> Path:
        """Save to one compressed ``.npz`` file, lossless (float64 bits kept, metadata as JSON)."""
        path = Path(path)
        meta = {
            "units": self.units,
            "descriptions": self.descriptions,
            "metadata": self.metadata,
            "names": list(self._data),
        }
        arrays = {f"d{i}": v for i, v in enumerate(self._data.values())}
        arrays[_TIME_KEY] = self.time
        arrays[_META_KEY] = np.array(json.dumps(meta, default=_json_default))
        with path.open("wb") as fh:
            np.savez_compressed(fh, **arrays)
        return path

    @classmethod
    def load(cls, path: str | Path) -> "Result":
        with np.load(Path(path), allow_pickle=False) as npz:
            meta = json.loads(str(npz[_META_KEY]))
            data = {name: npz[f"d{i}"] for i, name in enumerate(meta["names"])}
            time = npz[_TIME_KEY]
        return cls(time, data, meta["units"], meta["descriptions"], meta["metadata"])


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    return repr(obj)
