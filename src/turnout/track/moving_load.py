"""Prescribed moving loads on a track formulation: the wheels of a vehicle without its dynamics.

Each wheel is a constant vertical force moving at constant speed along the rail bodies of a
route; the rail displacement under every wheel is recorded. This is how the formulations are
compared before a vehicle is coupled to them, and how their cost per step is measured.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from turnout.errors import InputError
from turnout.fe.assembly import SystemMatrices
from turnout.fe.model import FEModel
from turnout.track.base import ContactPoints, TrackFormulation

MANCHESTER_AXLES_M = (0.0, 2.56, 19.0, 21.56)
"""Axle positions behind the leading axle [m]: 2.56 m wheelbase, 19 m bogie centres."""

# Through route of the turnout, facing move: (from x [m], rail) for each side. The right wheel
# passes from the stock rail to the switch rail where the switch rail carries the wheel (the
# contact geometry decides that in a coupled run; 5 m is a typical transfer for this switch).
THROUGH_ROUTE: tuple[tuple[tuple[float | str, str], ...], ...] = (
    ((-np.inf, "front_left_rail"), (0.0, "straight_stock_rail")),
    (
        (-np.inf, "front_right_rail"),
        (0.0, "curved_stock_rail"),
        (5.0, "straight_switch_rail"),
        (21.0, "straight_closure_rail"),
        ("throat", "crossing_rail"),
        ("crossing_end", "through_rail_behind"),
    ),
)


@dataclass(frozen=True)
class Route:
    """For each side (left, right) the rail body carrying the wheel from each x on."""

    sides: tuple[tuple[tuple[float, str], ...], tuple[tuple[float, str], ...]]

    def rails_at(self, side: int, x: NDArray[np.float64]) -> list[str]:
        starts = np.array([s for s, _ in self.sides[side]])
        names = [n for _, n in self.sides[side]]
        return [names[i] for i in np.searchsorted(starts, x, side="right") - 1]

    @property
    def rails(self) -> list[str]:
        return sorted({name for side in self.sides for _, name in side})


def route_for(model: FEModel) -> Route:
    """The straight route of ``model``: plain line left/right rails, or the turnout's through
    route (positions of the throat and the crossing end taken from the model's rails)."""
    names = set(model.rail_names)
    if {"left_rail", "right_rail"} <= names:
        return Route((((-np.inf, "left_rail"),), ((-np.inf, "right_rail"),)))
    if "crossing_rail" not in names:
        raise InputError("model", model.name, "a plain line or a turnout model")
    crossing = model.coords[model.rail("crossing_rail").nodes, 0]
    named = {"throat": float(crossing[0]), "crossing_end": float(crossing[-1])}

    def side(entries: tuple[tuple[float | str, str], ...]) -> tuple[tuple[float, str], ...]:
        present = [(named.get(x, x) if isinstance(x, str) else x, n) for x, n in entries
                   if n in names]  # fmt: skip
        present[0] = (-np.inf, present[0][1])  # the first body carries the wheel from the start
        return tuple((float(x), n) for x, n in present)

    return Route((side(THROUGH_ROUTE[0]), side(THROUGH_ROUTE[1])))


@dataclass(frozen=True)
class MovingLoadRun:
    """Rail displacement under each wheel [m], (n_t, n_wheels, 2) columns (y, z), wheels
    ordered (axle 1 left, axle 1 right, axle 2 left, …), at ``time_s`` with the leading axle at
    ``leading_x_m``; ``cpu_s`` the CPU time of the stepping."""

    time_s: NDArray[np.float64]
    leading_x_m: NDArray[np.float64]
    axle_offsets_m: NDArray[np.float64]
    displacement_m: NDArray[np.float64]
    rails: list[list[str]]
    cpu_s: float

    @property
    def cpu_s_per_simulated_s(self) -> float:
        simulated = float(self.time_s[-1] - self.time_s[0]) if self.time_s.size > 1 else 0.0
        return self.cpu_s / simulated if simulated > 0 else float("nan")


def moving_load_bytes(steps: int, n_axles: int) -> int:
    """Memory [bytes] a :func:`run_moving_loads` of ``steps`` steps with ``n_axles`` axles
    holds at its end: per step and wheel the (y, z) displacement twice (the list of steps,
    then the array) and the rail's name in a list, per step an array's and a list's overhead
    and the time and position (measured with tracemalloc: 553 bytes a step for 4 axles)."""
    n_wheels = 2 * n_axles
    return (steps + 1) * (230 + 40 * n_wheels)


def run_moving_loads(
    track: TrackFormulation,
    route: Route,
    *,
    start_x_m: float,
    speed_m_per_s: float,
    wheel_load_N: float,
    steps: int,
    axles: Sequence[float] = MANCHESTER_AXLES_M,
    progress: Callable[[int, int], None] | None = None,
) -> MovingLoadRun:
    """Step ``track`` ``steps`` times under the wheels moving from ``start_x_m``."""
    offsets = np.asarray(axles, dtype=float)
    forces = np.tile([0.0, wheel_load_N], (2 * offsets.size, 1))

    def points_at(step: int) -> ContactPoints:
        x = start_x_m + speed_m_per_s * track.dt * step - offsets
        left, right = route.rails_at(0, x), route.rails_at(1, x)
        rails = tuple(name for pair in zip(left, right, strict=True) for name in pair)
        return ContactPoints(rails, np.repeat(x, 2))

    points = points_at(0)
    track.static(points, forces)
    displacement = [track.state(points).displacement]
    rails = [list(points.rails)]
    cpu = time.process_time()
    for step in range(1, steps + 1):
        points = points_at(step)
        track.predict(points)
        if track.implicit:
            track.compliance(points)
        track.advance(points, forces)
        displacement.append(track.state(points).displacement)
        rails.append(list(points.rails))
        if progress is not None:
            progress(step, steps)
    cpu = time.process_time() - cpu
    t = track.dt * np.arange(steps + 1, dtype=np.float64)
    return MovingLoadRun(
        time_s=t,
        leading_x_m=np.asarray(start_x_m + speed_m_per_s * t, dtype=np.float64),
        axle_offsets_m=offsets,
        displacement_m=np.array(displacement),
        rails=rails,
        cpu_s=cpu,
    )


def moving_load_track(
    name: str,
    model: FEModel,
    dt: float,
    route: Route,
    options: Mapping[str, Any] | None = None,
    *,
    matrices: SystemMatrices | None = None,
) -> TrackFormulation:
    """The formulation ``name`` of ``model`` for moving loads along ``route``: co-running
    tuned along the route's rails, the co-simulation inline (one process: its CPU time is this
    process's own), unless ``options`` (option name → value) say otherwise."""
    from turnout.track.registry import build_formulation, options_for

    defaults = {"placement": "inline"} if name == "cosim" else {}
    typed = options_for(name, {**defaults, **(options or {})}).for_points().along(route.rails)
    return build_formulation(name, model, dt, typed, matrices=matrices)
