"""Q and Y per rail body of the leading wheelset against position (the paper's Figs 8, 9, 11,
12): one colour per formulation, one line style per rail body, the wheel totals thin.

A wheel's contact with the rail bodies is recorded in two body slots, and a slot follows a
running line: its body changes along the track (front rail → stock rail) and either slot may be
empty. The curves are therefore grouped by the body's name, whatever slot carried it.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import xarray as xr
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from turnout.plots._common import figure_of, within
from turnout.plots._scale import Curve, apply_robust_limits

STYLES: tuple[Any, ...] = (
    "-", "--", ":", "-.", (0, (1, 1)), (0, (6, 2, 1, 2, 1, 2)), (0, (10, 3)), (0, (3, 3, 1, 3)),
)  # fmt: skip
"""Line styles given to the rail bodies under a wheel in the order they are met."""
KINDS = (
    ("check", "check"), ("wing", "wing"), ("crossing", "nose"), ("switch", "switch"),
    ("stock", "stock"), ("closure", "closure"), ("behind", "rail behind"), ("front", "front"),
)  # fmt: skip
"""(part of a body's name, short name): the first part found names the body."""


def forces_per_body(ds: xr.Dataset, wheel: str, variable: str = "Q") -> dict[str, np.ndarray]:
    """Per rail body name touched by ``wheel``: its ``variable`` (Q or Y) [N] at every time,
    NaN where the wheel does not touch that body; bodies in the order they are first touched.
    Empty for a run without per-body forces (a plain-line run)."""
    if f"{variable}_body" not in ds or "body" not in ds:
        return {}
    names = json.loads(ds.attrs["rail_bodies"])
    body = ds["body"].sel(wheel=wheel).transpose("time", "body_slot").values
    values = ds[f"{variable}_body"].sel(wheel=wheel).transpose("time", "body_slot").values
    touched = np.unique(body[body >= 0])
    first = {int(i): int(np.argmax((body == i).any(axis=1))) for i in touched}
    out = {}
    for index in sorted(first, key=lambda i: (first[i], i)):
        on = body == index
        curve = np.where(on, values, 0.0).sum(axis=1)
        curve[~on.any(axis=1)] = np.nan
        out[names[index]] = curve
    return out


def short_body_name(name: str) -> str:
    """A rail body's short name: "stock", "switch", "closure", "wing", "nose", "check", …"""
    for part, short in KINDS:
        if part in name:
            return short
    return _long_name(name)


def _long_name(name: str) -> str:
    stem = name.removesuffix("_rail").replace("_rail_", "_")
    return stem.replace("crossing", "nose").replace("_", " ")


def short_body_names(names: Sequence[str]) -> dict[str, str]:
    """Short names of ``names``, unique among them: where two share a short name both get the
    longer one ("straight stock", "curved stock")."""
    shorts = {name: short_body_name(name) for name in names}
    taken = [shorts[n] for n in names]
    return {n: (s if taken.count(s) == 1 else _long_name(n)) for n, s in shorts.items()}


def _bodies_drawn(
    runs: Mapping[str, xr.Dataset], wheel: str, xlim: tuple[float, float] | None
) -> list[str]:
    """The rail bodies ``wheel`` touches inside ``xlim`` in any of ``runs``, in order met."""
    names: dict[str, None] = {}
    for ds in runs.values():
        _, keep = within(ds["wheel_x"].sel(wheel=wheel).values, xlim)
        for name, curve in forces_per_body(ds, wheel).items():
            if np.isfinite(curve[keep]).any():
                names[name] = None
    return list(names)


def plot_forces_per_body(
    runs: Mapping[str, xr.Dataset],
    *,
    fig: Figure | None = None,
    axle: int = 1,
    title: str = "",
    xlim: tuple[float, float] | None = None,
) -> Figure:
    """Q (top) and Y (bottom) [kN] on each rail body under the left (left column) and right
    wheel of ``axle`` (1 = leading) against the wheel's model x [m]; one colour per run (label →
    dataset, named in the figure's legend), one line style per rail body (named in the legend
    of its wheel's column), the wheel's total thin and pale. ``xlim`` [m] restricts the drawn
    stretch (a panel of the turnout). Runs without per-body forces draw their totals only. A
    rare spike is left off the axes and named in a note (see
    :func:`turnout.plots._scale.robust_limits`). Draws on ``fig`` (else a new figure); returns
    the figure."""
    wheels = (f"axle{axle}_left", f"axle{axle}_right")
    bodies = [_bodies_drawn(runs, wheel, xlim) for wheel in wheels]
    short = short_body_names([b for names in bodies for b in dict.fromkeys(names)])
    figure = figure_of(fig, (11.0, 7.5))
    axes = figure.subplots(2, 2, sharex=True, sharey="row")
    colours = [f"C{i % 10}" for i in range(len(runs))]
    drawn: dict[tuple[int, int], list[Curve]] = {(r, c): [] for r in (0, 1) for c in (0, 1)}
    for column, wheel in enumerate(wheels):
        styles = {name: STYLES[i % len(STYLES)] for i, name in enumerate(bodies[column])}
        for colour, (label, ds) in zip(colours, runs.items(), strict=True):
            x = ds["wheel_x"].sel(wheel=wheel).values
            _, keep = within(x, xlim)
            for row, variable in enumerate(("Q", "Y")):
                per_body = forces_per_body(ds, wheel, variable)
                total = 1e-3 * ds[variable].sel(wheel=wheel).values[keep]
                thin = {"lw": 0.6, "alpha": 0.45} if per_body else {"lw": 1.0}
                axes[row, column].plot(x[keep], total, "-", color=colour, **thin)
                drawn[row, column].append((label, x[keep], total))
                for name in styles:
                    if name in per_body:
                        curve = 1e-3 * per_body[name][keep]
                        axes[row, column].plot(
                            x[keep], curve, linestyle=styles[name], color=colour, lw=1.1
                        )
                        drawn[row, column].append((label, x[keep], curve))
        if styles:
            handles = [
                Line2D([], [], color="k", linestyle=style, lw=1.1, label=short[name])
                for name, style in styles.items()
            ]
            handles.append(Line2D([], [], color="k", lw=0.6, alpha=0.45, label="wheel total"))
            axes[0, column].legend(handles=handles, loc="upper right", fontsize=7)
        axes[0, column].set_title(f"{wheel.replace('_', ' ')} wheel", fontsize=10)
        axes[1, column].set_xlabel("x of the wheel from the switch toe [m]")
        for row in (0, 1):
            axes[row, column].grid(alpha=0.3)
    for row in (0, 1):
        apply_robust_limits([(axes[row, c], drawn[row, c]) for c in (0, 1)], "kN")
    axes[0, 0].set_ylabel("Q, vertical force on the rail [kN]")
    axes[1, 0].set_ylabel("Y, lateral force on the rail [kN]\n(+ outwards)")
    if xlim is not None:
        axes[0, 0].set_xlim(*xlim)
    handles = [
        Line2D([], [], color=c, lw=2, label=label) for c, label in zip(colours, runs, strict=True)
    ]
    figure.legend(
        handles=handles, loc="outside lower center", ncol=min(len(handles), 8), fontsize=8
    )
    figure.suptitle(title or f"wheel–rail forces per rail body, axle {axle}")
    return figure
