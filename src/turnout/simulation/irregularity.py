"""Vertical rail irregularities along the track: rail-top height change and its slope.

The coupled loop evaluates them compiled (:func:`rail_irregularity` on the rows of
:func:`irregularity_rows`); :func:`vertical_irregularity` is the same function for arrays.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numba
import numpy as np
from numpy.typing import NDArray

from turnout.simulation.case import IRREGULARITY_KINDS, Irregularity

SIDES = ("left", "right")
COSINE_DIP, DIPPED_JOINT = (IRREGULARITY_KINDS.index(k) for k in ("cosine-dip", "dipped-joint"))
RAILS = ("both", *SIDES)


def irregularity_rows(irregularities: Sequence[Irregularity]) -> NDArray[np.float64]:
    """(n, 5) rows (kind, position [m], half length [m], depth [m], rail: 0 both, 1 left,
    2 right) of the irregularities, as :func:`rail_irregularity` takes them."""
    rows = [
        (IRREGULARITY_KINDS.index(i.kind), i.position_m, 0.5 * i.length_m, i.depth_m,
         RAILS.index(i.rail))
        for i in irregularities
    ]  # fmt: skip
    return np.array(rows, dtype=float).reshape(-1, 5)


@numba.njit(cache=True, nogil=True)
def rail_irregularity(rows, x, side):
    """(z [m], dz/dx) of the rail top at ``x`` [m] on ``side`` (0 left, 1 right), summed over
    ``rows``: z positive downwards (a dip lowers the rail top).

    ``cosine-dip``: (depth/2)(1 − cos 2π(x − x₀)/L) over L from x₀ = position − L/2;
    ``dipped-joint``: a V of two straight ramps, each L/2 long, meeting at the position."""
    z = 0.0
    slope = 0.0
    for i in range(rows.shape[0]):
        rail = int(rows[i, 4])
        if rail != 0 and rail != side + 1:
            continue
        s = x - rows[i, 1]
        half = rows[i, 2]
        if abs(s) >= half:
            continue
        depth = rows[i, 3]
        if int(rows[i, 0]) == COSINE_DIP:
            phase = math.pi * (s + half) / half
            z += 0.5 * depth * (1.0 - math.cos(phase))
            slope += math.pi * depth / (2.0 * half) * math.sin(phase)
        elif s != 0.0:  # dipped joint: straight ramps down to the joint and up again
            z += depth * (1.0 - abs(s) / half)
            slope -= math.copysign(depth / half, s)
        else:
            z += depth
    return z, slope


def vertical_irregularity(
    irregularities: Sequence[Irregularity], x: NDArray[np.float64], side: int
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(z, dz/dx) of the rail top at ``x`` [m] on ``side`` (0 left, 1 right)
    (:func:`rail_irregularity` for arrays)."""
    rows = irregularity_rows(irregularities)
    x = np.asarray(x, dtype=float)
    out = [rail_irregularity(rows, float(v), side) for v in x.ravel()]
    z = np.array([o[0] for o in out]).reshape(x.shape)
    slope = np.array([o[1] for o in out]).reshape(x.shape)
    return z, slope
