"""Rail displacement of each rail body under the leading wheelset against position (the
paper's Figs 10, 13, 14): one colour per formulation, one line style per rail body (stock and
switch rail, wing rail and nose, each where it is within the wheel's reach), lateral positive
away from the track centreline, so the switch rail's displacement relative to the stock rail
can be read (:mod:`turnout.results.body_displacement`)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import xarray as xr
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from turnout.errors import InputError
from turnout.plots._common import axes_of, figure_of, within
from turnout.plots.body_forces import STYLES, short_body_names
from turnout.results.body_displacement import (
    displacement_per_body,
    has_body_displacement,
    outward_sign,
)

AXIS_NAMES = {
    "z": "vertical rail displacement [mm]\n(+ down)",
    "y": "lateral rail displacement [mm]\n(+ away from the track centreline)",
}


def bodies_within_reach(
    runs: Mapping[str, xr.Dataset], wheel: str, xlim: tuple[float, float] | None = None
) -> list[str]:
    """The rail bodies within reach of ``wheel`` inside ``xlim`` [m] in any of ``runs``, in the
    order met."""
    names: dict[str, None] = {}
    for ds in runs.values():
        _, keep = within(ds["wheel_x"].sel(wheel=wheel).values, xlim)
        for name, curve in displacement_per_body(ds, wheel, "z").items():
            if np.isfinite(curve[keep]).any():
                names[name] = None
    return list(names)


def plot_body_displacement(
    runs: Mapping[str, xr.Dataset] | xr.Dataset,
    *,
    wheel: str,
    direction: str = "z",
    ax: Axes | None = None,
    xlim: tuple[float, float] | None = None,
    title: str = "",
    legend: bool = True,
) -> Figure:
    """The displacement [mm] in ``direction`` (``z`` vertical, + down; ``y`` lateral, + away
    from the track centreline) of each rail body within reach of ``wheel`` against its model
    x [m]: one colour per run (label → dataset, or one dataset), one line style per body. A
    run that did not record the bodies' displacements draws the rail under the wheel, thin.
    ``xlim`` [m] restricts the drawn stretch. Draws on ``ax`` (else a new figure); returns the
    figure."""
    if isinstance(runs, xr.Dataset):
        runs = {str(runs.attrs.get("formulation", "run")): runs}
    if direction not in AXIS_NAMES:
        raise InputError("direction", direction, "'y' (lateral) or 'z' (vertical)")
    figure, axes = axes_of(ax, (8.5, 4.0))
    bodies = bodies_within_reach(runs, wheel, xlim)
    styles = {name: STYLES[i % len(STYLES)] for i, name in enumerate(bodies)}
    short = short_body_names(bodies)
    for i, ds in enumerate(runs.values()):
        colour = f"C{i % 10}"
        x, keep = within(ds["wheel_x"].sel(wheel=wheel).values, xlim)
        if not has_body_displacement(ds):
            u = ds["rail_displacement"].sel(wheel=wheel, direction=direction).values[keep]
            sign = outward_sign(wheel) if direction == "y" else 1.0
            axes.plot(x, 1e3 * sign * u, "-", color=colour, lw=0.6, alpha=0.6)
            continue
        for name, curve in displacement_per_body(ds, wheel, direction).items():
            if name in styles:
                axes.plot(x, 1e3 * curve[keep], linestyle=styles[name], color=colour, lw=1.1)
    if direction == "z":
        axes.invert_yaxis()
    axes.set_ylabel(AXIS_NAMES[direction])
    axes.set_xlabel("x of the wheel from the switch toe [m]")
    axes.grid(alpha=0.3)
    if legend:
        handles = [
            Line2D([], [], color="k", linestyle=styles[name], lw=1.1, label=short[name])
            for name in bodies
        ]
        handles += [
            Line2D([], [], color=f"C{i % 10}", lw=2, label=label) for i, label in enumerate(runs)
        ]
        axes.legend(handles=handles, fontsize=7, ncol=2)
    axes.set_title(title or f"rail displacement under {wheel.replace('_', ' ')} wheel")
    if xlim is not None:
        axes.set_xlim(*xlim)
    return figure


def plot_displacement_per_body(
    runs: Mapping[str, xr.Dataset],
    *,
    fig: Figure | None = None,
    axle: int = 1,
    title: str = "",
    xlim: tuple[float, float] | None = None,
) -> Figure:
    """Vertical (top) and lateral (bottom) displacement [mm] of each rail body under the left
    (left column) and right wheel of ``axle`` (1 = leading) against the wheel's model x [m]
    (:func:`plot_body_displacement` in each panel): one colour per run (named in the figure's
    legend), one line style per body (named in its wheel's column). Draws on ``fig`` (else a
    new figure); returns the figure."""
    figure = figure_of(fig, (11.0, 7.5))
    axes = figure.subplots(2, 2, sharex=True)
    for column, side in enumerate(("left", "right")):
        wheel = f"axle{axle}_{side}"
        for row, direction in enumerate(("z", "y")):
            panel: Any = axes[row, column]
            plot_body_displacement(
                runs, wheel=wheel, direction=direction, ax=panel, xlim=xlim,
                title=f"{wheel.replace('_', ' ')} wheel" if row == 0 else " ", legend=False,
            )  # fmt: skip
            if row == 0:
                panel.set_xlabel("")
        bodies = bodies_within_reach(runs, wheel, xlim)
        short = short_body_names(bodies)
        if bodies:
            handles = [
                Line2D([], [], color="k", linestyle=STYLES[i % len(STYLES)], lw=1.1,
                       label=short[name])
                for i, name in enumerate(bodies)
            ]  # fmt: skip
            axes[0, column].legend(handles=handles, loc="upper right", fontsize=7)
    handles = [
        Line2D([], [], color=f"C{i % 10}", lw=2, label=label) for i, label in enumerate(runs)
    ]
    figure.legend(
        handles=handles, loc="outside lower center", ncol=min(len(handles), 8), fontsize=8
    )
    figure.suptitle(title or f"rail displacement per rail body, axle {axle}")
    return figure
