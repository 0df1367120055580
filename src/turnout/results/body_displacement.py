"""Rail displacement of each rail body under a wheel, from a run's dataset (the paper's Figs
10, 13, 14), and the switch rail's displacement relative to the stock rail.

A run records, per wheel and body slot, the displacement of the slot's body at the wheel's x
(``rail_displacement_body``: every body within the wheel's reach, touched or not; NaN where
the slot is empty). A slot follows a running line, so its body changes along the track; the
curves here are grouped by the body's name, whatever slot carried it. Lateral displacements
are given positive *away from the track centreline* (σ·u_y: σ = −1 for a left wheel, +1 for
a right one), vertical ones positive downwards, all in m.

The switch rail lies on the gauge side of its stock rail, so the switch rail moving outwards
more than the stock rail (a positive relative lateral displacement, switch − stock) closes the
gap between them: where that exceeds the gap the rails interpenetrate (the paper finds 1 mm on
the diverging route, possible with individual fastenings of both rails).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import xarray as xr

from turnout.errors import InputError

DIRECTIONS = ("y", "z")
VARIABLE = "rail_displacement_body"


def outward_sign(wheel: str) -> float:
    """σ of ``wheel`` (``axle1_left`` … ): −1 on the left, +1 on the right."""
    if wheel.endswith("_left"):
        return -1.0
    if wheel.endswith("_right"):
        return 1.0
    raise InputError("wheel", wheel, "a wheel name ending in _left or _right")


def has_body_displacement(ds: xr.Dataset) -> bool:
    """Whether the run recorded the displacement of each body (runs since issue 12)."""
    return VARIABLE in ds and "body" in ds and "rail_bodies" in ds.attrs


def displacement_per_body(ds: xr.Dataset, wheel: str, direction: str) -> dict[str, np.ndarray]:
    """Per rail body within reach of ``wheel``: its displacement [m] in ``direction`` (``y``:
    positive away from the track centreline; ``z``: down) at every recorded time, NaN where
    the body is not within reach; bodies in the order they are first met. Empty for a run
    that did not record it."""
    if direction not in DIRECTIONS:
        raise InputError("direction", direction, "'y' (lateral) or 'z' (vertical)")
    if not has_body_displacement(ds):
        return {}
    names = json.loads(ds.attrs["rail_bodies"])
    body = ds["body"].sel(wheel=wheel).transpose("time", "body_slot").values
    u = ds[VARIABLE].sel(wheel=wheel, direction=direction).transpose("time", "body_slot").values
    if direction == "y":
        u = outward_sign(wheel) * u
    present = np.unique(body[body >= 0])
    first = {int(i): int(np.argmax((body == i).any(axis=1))) for i in present}
    out = {}
    for index in sorted(first, key=lambda i: (first[i], i)):
        on = body == index
        curve = np.where(on, u, 0.0).sum(axis=1)  # a body holds one slot at a time
        curve[~on.any(axis=1)] = np.nan
        out[names[index]] = curve
    return out


@dataclass(frozen=True)
class RelativeDisplacement:
    """The switch rail's displacement relative to its stock rail under one wheel, where both
    are within its reach (m, switch − stock; lateral positive away from the centreline).

    Attributes:
        wheel, switch_rail, stock_rail: the wheel and the two bodies.
        max_lateral_m: the largest relative lateral displacement (> 0: the switch rail moves
            outwards, towards the stock rail, more than the stock rail does).
        max_lateral_x_m: the wheel's model x there [m].
        max_abs_lateral_m, max_abs_vertical_m: the largest magnitudes.
        x_range_m: the stretch [m] of model x where both bodies are within reach.
    """

    wheel: str
    switch_rail: str
    stock_rail: str
    max_lateral_m: float
    max_lateral_x_m: float
    max_abs_lateral_m: float
    max_abs_vertical_m: float
    x_range_m: tuple[float, float]

    def to_dict(self) -> dict[str, Any]:
        out = asdict(self)
        out["x_range_m"] = list(self.x_range_m)
        return out


def switch_stock_displacement(
    ds: xr.Dataset, wheel: str, span: tuple[float, float] | None = None
) -> RelativeDisplacement | None:
    """The switch rail relative to the stock rail under ``wheel`` (within ``span`` [m] of its
    model x where given), over the samples where both are within reach; None where they never
    are together (or the run did not record the bodies' displacements)."""
    lateral = displacement_per_body(ds, wheel, "y")
    vertical = displacement_per_body(ds, wheel, "z")
    switch = [n for n in lateral if "switch" in n]
    stock = [n for n in lateral if "stock" in n]
    x = ds["wheel_x"].sel(wheel=wheel).values
    inside = np.ones(x.size, bool) if span is None else (x >= span[0]) & (x <= span[1])
    best: RelativeDisplacement | None = None
    for a in switch:
        for b in stock:
            dy, dz = lateral[a] - lateral[b], vertical[a] - vertical[b]
            both = inside & np.isfinite(dy) & np.isfinite(dz)
            if not both.any():
                continue
            k = np.flatnonzero(both)[int(np.argmax(dy[both]))]
            found = RelativeDisplacement(
                wheel, a, b, float(dy[k]), float(x[k]),
                float(np.abs(dy[both]).max()), float(np.abs(dz[both]).max()),
                (float(x[both].min()), float(x[both].max())),
            )  # fmt: skip
            if best is None or found.x_range_m[1] - found.x_range_m[0] > (
                best.x_range_m[1] - best.x_range_m[0]
            ):
                best = found
    return best
