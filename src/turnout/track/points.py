"""Contact points as the arrays the compiled kernels take (:mod:`turnout.track.base`)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from turnout.errors import InputError
from turnout.track.base import ContactPoints


class PointArrays(NamedTuple):
    """``body`` (n,) rail body index, ``x`` (n,) [m], ``active`` (n,) of a set of points."""

    body: NDArray[np.int64]
    x: NDArray[np.float64]
    active: NDArray[np.bool_]


def point_arrays(rail_names: Sequence[str], points: ContactPoints) -> PointArrays:
    """``points`` as arrays, every point active; ``rail_names`` gives the body indices."""
    index = {name: i for i, name in enumerate(rail_names)}
    try:
        body = np.array([index[name] for name in points.rails], dtype=np.int64)
    except KeyError:
        bad = next(r for r in points.rails if r not in index)
        raise InputError("rail body", bad, "one of " + ", ".join(rail_names)) from None
    x = np.ascontiguousarray(points.x, dtype=float)
    return PointArrays(body, x, np.ones(x.size, dtype=bool))
