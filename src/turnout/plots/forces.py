"""Wheel–rail forces and rail displacement of coupled runs against the wheel's position (the
paper's Figs 8–10, 13–15; per rail body: :mod:`turnout.plots.body_forces`)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import xarray as xr
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from turnout.errors import InputError
from turnout.plots._common import axes_of, figure_of, within
from turnout.plots._scale import Curve, apply_robust_limits

VARIABLES = {"Q": "Q", "Y": "Y (+ outwards)"}
"""The wheel–rail forces :func:`plot_wheel_force` draws, with their axis names."""


def plot_wheel_rail_forces(
    runs: Mapping[str, xr.Dataset] | xr.Dataset,
    *,
    fig: Figure | None = None,
    axle: int = 1,
    title: str = "",
    xlim: tuple[float, float] | None = None,
) -> Figure:
    """Q (top) and Y (bottom) [kN] of both wheels of ``axle`` (1 = leading) against the wheel
    position [m]; one line per run (a mapping label → dataset) or per wheel (one dataset);
    ``xlim`` [m] restricts the drawn stretch (a panel of the turnout). Draws on ``fig`` (else a
    new figure); returns the figure."""
    if isinstance(runs, xr.Dataset):
        runs = {str(runs.attrs.get("formulation", "run")): runs}
    figure = figure_of(fig, (8.5, 6.5))
    q_axes, y_axes = figure.subplots(2, 1, sharex=True)
    for label, ds in runs.items():
        for side, style in (("left", "--"), ("right", "-")):
            wheel = f"axle{axle}_{side}"
            x, keep = within(ds["wheel_x"].sel(wheel=wheel).values, xlim)
            name = f"{label} {side}" if len(runs) > 1 else f"{side} wheel"
            q = 1e-3 * ds["Q"].sel(wheel=wheel).values[keep]
            q_axes.plot(x, q, style, lw=1.0, label=name)
            y_axes.plot(x, 1e-3 * ds["Y"].sel(wheel=wheel).values[keep], style, lw=1.0)
    q_axes.set_ylabel("Q, vertical force on the rail [kN]")
    y_axes.set_ylabel("Y, lateral force on the rail [kN]\n(+ outwards)")
    y_axes.set_xlabel("x of the wheels from the switch toe [m]")
    q_axes.legend(fontsize=7, ncol=2)
    for axes in (q_axes, y_axes):
        axes.grid(alpha=0.3)
    q_axes.set_title(title or f"wheel–rail forces, axle {axle}")
    if xlim is not None:
        q_axes.set_xlim(*xlim)
    return figure


def plot_rail_displacement(
    runs: Mapping[str, xr.Dataset],
    *,
    fig: Figure | None = None,
    axle: int = 1,
    title: str = "",
    xlim: tuple[float, float] | None = None,
) -> Figure:
    """Vertical (top) and lateral (bottom) rail displacement [mm] under both wheels of
    ``axle`` against position, one line per run (the paper's Figs 10, 13, 14), on ``fig``
    (else a new figure); returns the figure."""
    figure = figure_of(fig, (8.5, 6.5))
    vertical, lateral = figure.subplots(2, 1, sharex=True)
    for i, (label, ds) in enumerate(runs.items()):
        for side, style in (("left", "--"), ("right", "-")):
            wheel = f"axle{axle}_{side}"
            x, keep = within(ds["wheel_x"].sel(wheel=wheel).values, xlim)
            u = ds["rail_displacement"].sel(wheel=wheel)
            uz = 1e3 * u.sel(direction="z").values[keep]
            line: dict[str, Any] = {"color": f"C{i % 10}", "lw": 1.0}
            vertical.plot(x, uz, style, label=f"{label} {side}", **line)
            lateral.plot(x, 1e3 * u.sel(direction="y").values[keep], style, **line)
    vertical.set_ylabel("vertical rail displacement [mm]\n(z down)")
    lateral.set_ylabel("lateral rail displacement [mm]\n(y right)")
    lateral.set_xlabel("x of the wheels from the switch toe [m]")
    vertical.invert_yaxis()
    vertical.legend(fontsize=7, ncol=2)
    for axes in (vertical, lateral):
        axes.grid(alpha=0.3)
    vertical.set_title(title or f"rail displacement under axle {axle}")
    if xlim is not None:
        vertical.set_xlim(*xlim)
    return figure


def plot_wheel_force(
    runs: Mapping[str, xr.Dataset] | xr.Dataset,
    *,
    wheel: str,
    ax: Axes | None = None,
    variable: str = "Q",
    title: str = "",
    xlim: tuple[float, float] | None = None,
    reference: tuple[str, xr.Dataset] | None = None,
) -> Figure:
    """Q (or Y: ``variable``) [kN] of one ``wheel`` against its model x [m], one line per run
    (label → dataset, or one dataset; the paper's Fig 15: one per modal cut-off), and a
    ``reference`` run (label, dataset) in thin black; ``xlim`` [m] restricts the drawn stretch;
    a rare spike is left off the axes and named in a note. Draws on ``ax`` (else a new
    figure); returns the figure."""
    if isinstance(runs, xr.Dataset):
        runs = {str(runs.attrs.get("formulation", "run")): runs}
    if variable not in VARIABLES:
        raise InputError("variable", variable, "'Q' (vertical) or 'Y' (lateral)")
    figure, axes = axes_of(ax, (8.5, 4.5))
    drawn = [*runs.items(), *([reference] if reference is not None else [])]
    curves: list[Curve] = []
    for i, (label, ds) in enumerate(drawn):
        if wheel not in ds["wheel"].values:
            wheels = ", ".join(str(w) for w in ds["wheel"].values)
            raise InputError("wheel", wheel, f"one of {wheels}")
        x, keep = within(ds["wheel_x"].sel(wheel=wheel).values, xlim)
        q = 1e-3 * ds[variable].sel(wheel=wheel).values[keep]
        is_reference = reference is not None and i == len(drawn) - 1
        line: dict[str, Any] = (
            {"color": "k", "lw": 0.7} if is_reference else {"color": f"C{i % 10}", "lw": 1.0}
        )
        axes.plot(x, q, "-", label=label, **line)
        curves.append((label, x, q))
    apply_robust_limits([(axes, curves)], "kN")
    axes.set_ylabel(f"{VARIABLES[variable]} of {wheel.replace('_', ' ')} wheel [kN]")
    axes.set_xlabel("x of the wheel from the switch toe [m]")
    axes.legend(fontsize=7, ncol=2)
    axes.grid(alpha=0.3)
    axes.set_title(title or f"{variable} of {wheel}")
    if xlim is not None:
        axes.set_xlim(*xlim)
    return figure
