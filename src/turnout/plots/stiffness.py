"""Track stiffness figure: point stiffness of a rail along the track."""

from __future__ import annotations

import numpy as np
import xarray as xr
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from turnout.analysis.static import TrackStiffness
from turnout.plots._common import axes_of
from turnout.results.netcdf import stiffness_from_dataset


def plot_stiffness(
    data: TrackStiffness | xr.Dataset, *, ax: Axes | None = None, title: str | None = None
) -> Figure:
    """Point stiffness [MN/m] against position along the track [m], on ``ax`` (else a new
    figure); returns the figure."""
    ts = stiffness_from_dataset(data) if isinstance(data, xr.Dataset) else data
    figure, axes = axes_of(ax, (8.0, 3.5))
    axes.plot(
        ts.position_m,
        np.asarray(ts.stiffness_N_per_m) / 1e6,
        marker=".",
        label=f"{ts.rail} ({ts.direction})" if ts.rail else None,
    )
    axes.set_xlabel("position along the track x [m]")
    direction = {"z": "vertical", "y": "lateral"}.get(ts.direction, ts.direction)
    axes.set_ylabel(f"{direction} point stiffness [MN/m]".strip())
    axes.set_ylim(bottom=0.0)
    axes.grid(True, alpha=0.3)
    if ts.rail:
        axes.legend(fontsize="small")
    axes.set_title(title or "track stiffness along the rail")
    return figure
