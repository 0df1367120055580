"""Points on a model's rails: where an analysis loads the track and reads its response.

A :class:`RailPoint` is a rail body, a position x along the track [m] and a direction (``z``
vertical, positive downwards, or ``y`` lateral); :func:`node_point` finds the point of a rail
node (by id or by name: the paper's reference nodes ``switch`` and ``crossing``),
:func:`rail_point` reads one from ``RAIL:X`` text, and :func:`reference_points` gives the points
the standard analyses use (the model's named nodes, else above a sleeper and at mid-span at
mid-length).

>>> import turnout
>>> turnout.node_point(turnout.load_model("turnout"), "crossing", "z").label
'crossing_rail:47.1:z'
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from turnout.analysis.receptance import Receptance, receptance
from turnout.analysis.static import support_and_midspan_positions
from turnout.errors import InputError
from turnout.fe.assembly import SystemMatrices, assemble
from turnout.fe.interpolation import PointMap, point_map, rail_positions
from turnout.fe.model import FEModel
from turnout.validation import require_choice

DIRECTIONS = ("z", "y")
"""Load and response directions: z vertical (positive downwards), y lateral."""
DEFAULT_RAILS = ("left_rail", "straight_stock_rail")
"""Rails an analysis uses when none is given, in order of preference (plain line, turnout)."""
AT_FORMAT = "RAIL:X with X the position along the track in m, e.g. left_rail:30"


@dataclass(frozen=True)
class RailPoint:
    """A point on a rail: body name, position x along the track [m] and direction (y or z)."""

    rail: str
    x_m: float
    direction: str

    def __post_init__(self) -> None:
        require_choice("direction", self.direction, DIRECTIONS)

    @property
    def label(self) -> str:
        return f"{self.rail}:{self.x_m:g}:{self.direction}"

    def mapping(self, model: FEModel) -> PointMap:
        """The point's Hermite load and response map on ``model``."""
        return point_map(model, self.rail, self.x_m, self.direction)

    def as_dict(self) -> dict[str, Any]:
        # mesh coordinates carry rounding noise (15.299999999999999): nanometres suffice
        return {"rail": self.rail, "x_m": round(self.x_m, 9), "direction": self.direction}


def rail_point(model: FEModel, text: str, direction: str, parameter: str = "at") -> RailPoint:
    """``RAIL:X`` → a point, checked against the model (rail exists, X lies on it)."""
    rail, sep, position = text.partition(":")
    if not sep or not rail.strip() or not position.strip():
        raise InputError(parameter, text, AT_FORMAT)
    try:
        x = float(position)
    except ValueError:
        raise InputError(parameter, text, AT_FORMAT) from None
    if not math.isfinite(x):
        raise InputError(parameter, text, AT_FORMAT)
    point = RailPoint(rail.strip(), x, direction)
    point.mapping(model)  # raises for an unknown rail or a position off the rail
    return point


def node_point(
    model: FEModel, node: str | int, direction: str, parameter: str = "node"
) -> RailPoint:
    """The rail point at node ``node`` (id or name); the node must belong to a rail body.

    >>> import turnout
    >>> turnout.node_point(turnout.load_model("turnout"), 21000013, "z")   # the "switch" node
    RailPoint(rail='straight_stock_rail', x_m=7.5, direction='z')
    """
    row = model.node_row(str(node))
    for body in model.bodies.values():
        if body.kind == "rail" and np.any(body.nodes == row):
            return RailPoint(body.name, float(model.coords[row, 0]), direction)
    rails = ", ".join(model.rail_names)
    raise InputError(parameter, node, f"a node of a rail body ({rails})")


def collect_points(
    model: FEModel, at: Sequence[str], nodes: Sequence[str | int], direction: str
) -> list[RailPoint]:
    """Points from ``RAIL:X`` texts and node names or ids, in that order, all distinct."""
    points = [rail_point(model, text, direction, "at") for text in at]
    points += [node_point(model, node, direction, "node") for node in nodes]
    labels = [p.label for p in points]
    for label in labels:
        if labels.count(label) > 1:
            raise InputError("points", label, "distinct points (this one is given twice)")
    return points


def default_rail(model: FEModel) -> str:
    """``left_rail`` (plain line) or ``straight_stock_rail`` (turnout), else the first rail."""
    for name in DEFAULT_RAILS:
        if name in model.rail_names:
            return name
    return model.rail_names[0]


def mid_length_positions(model: FEModel, rail: str) -> tuple[float, float]:
    """(above the rail pad nearest mid-length, the mid-span nearest mid-length) on ``rail`` [m]."""
    positions = support_and_midspan_positions(model, rail)
    supports, spans = positions[0::2], positions[1::2]  # sorted: pad, mid-span, pad, ...
    s = rail_positions(model, model.rail(rail))
    middle = 0.5 * (s.min() + s.max())
    if spans.size == 0:
        raise InputError("rail", rail, "a rail on at least two rail pads")
    above = supports[np.argmin(np.abs(supports - middle))]
    between = spans[np.argmin(np.abs(spans - middle))]
    return float(above), float(between)


def reference_points(model: FEModel, direction: str) -> dict[str, RailPoint]:
    """The points of the standard analyses by name: the model's named nodes (the paper's
    reference nodes, Table 2), else ``above_sleeper`` and ``mid_span`` at mid-length of the
    default rail."""
    if model.named_nodes:
        return {name: node_point(model, name, direction) for name in model.named_nodes}
    rail = default_rail(model)
    above, between = mid_length_positions(model, rail)
    return {
        "above_sleeper": RailPoint(rail, above, direction),
        "mid_span": RailPoint(rail, between, direction),
    }


PointSpec = RailPoint | str | int
"""A point given as a :class:`RailPoint`, ``RAIL:X`` text, or a rail node's name or id."""


def resolve_point(model: FEModel, spec: PointSpec, direction: str = "z") -> RailPoint:
    """The :class:`RailPoint` of ``spec`` on ``model`` (``direction`` for text and nodes)."""
    if isinstance(spec, RailPoint):
        spec.mapping(model)  # on the model
        return spec
    if isinstance(spec, str) and ":" in spec:
        return rail_point(model, spec, direction)
    return node_point(model, spec, direction)


def receptance_at(
    model: FEModel,
    points: PointSpec | Sequence[PointSpec],
    frequency_hz: NDArray[np.float64],
    *,
    direction: str = "z",
    matrices: SystemMatrices | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> Receptance:
    """Point and transfer receptances [m/N] between rail ``points`` (node names or ids such as
    ``"crossing"``, ``RAIL:X`` texts, :class:`RailPoint`) of ``model`` in ``direction``, by the
    direct FE solve (:func:`turnout.analysis.receptance.receptance`); ``matrices`` the
    assembled model where at hand; ``progress(done, total)`` per frequency.

    >>> import turnout
    >>> model = turnout.load_model("plain-line", {"length": 30.0})
    >>> rec = turnout.receptance_at(model, "left_rail:15.3", turnout.frequency_grid(10, 2000, 50))
    >>> rec.load_labels
    ('left_rail:15.3:z',)
    >>> bool(1e-9 < abs(rec.point(0)[0]) < 1e-7)   # m/N at 10 Hz: a static 10–1000 MN/m
    True
    """
    many = isinstance(points, Sequence) and not isinstance(points, str)
    specs: Sequence[PointSpec] = points if many else [points]  # type: ignore[assignment,list-item]
    resolved = [resolve_point(model, spec, direction) for spec in specs]
    return receptance(
        matrices if matrices is not None else assemble(model),
        [p.mapping(model) for p in resolved],
        frequency_hz,
        labels=[p.label for p in resolved],
        progress=progress,
    )
