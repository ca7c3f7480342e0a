"""Plot helpers: every axis carries its unit (from the Result's port metadata)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["figure", "plot_series", "spectrum"]


def figure(nrows: int = 1, ncols: int = 1, **kw: Any) -> tuple[Any, Any]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    kw.setdefault("figsize", (9, 3.2 * nrows))
    kw.setdefault("constrained_layout", True)
    return plt.subplots(nrows, ncols, **kw)


def plot_series(result: Any, names: Sequence[str], path: Path, title: str = "", time_scale: float = 1.0,
                time_unit: str = "s") -> Path:
    """One panel per unit: all ``names`` sharing a unit go on the same axis."""
    by_unit: dict[str, list[str]] = {}
    for n in names:
        by_unit.setdefault(result.units.get(n, ""), []).append(n)
    fig, axes = figure(len(by_unit), 1, sharex=True, squeeze=False)
    for ax, (unit, group) in zip(axes[:, 0], by_unit.items()):
        for n in group:
            ax.plot(result.time * time_scale, result[n], label=n)
        ax.set_ylabel(f"[{unit or '-'}]")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    axes[-1, 0].set_xlabel(f"time [{time_unit}]")
    if title:
        axes[0, 0].set_title(title)
    fig.savefig(path, dpi=110)
    _close(fig)
    return Path(path)


def spectrum(t: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Single-sided amplitude spectrum (frequency in Hz, amplitude in y's unit)."""
    dt = float(t[1] - t[0])
    amp = np.abs(np.fft.rfft(y)) * 2.0 / len(y)
    return np.fft.rfftfreq(len(y), dt), amp


def _close(fig: Any) -> None:
    import matplotlib.pyplot as plt

    plt.close(fig)
