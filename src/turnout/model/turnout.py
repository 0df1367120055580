"""Turnout generator: the paper's common FE model of a 60E1-760-1:15 turnout (Figure A1).

Rail bodies (code, name, centre line, extent; TL/TR the through route's left/right rail line,
DL/DR the diverging route's, e = (gauge + head width)/2 their offset from the route centre line):

| code | body                         | line                   | from → to                       |
|------|------------------------------|------------------------|---------------------------------|
| 11/12| ``front_left/right_rail``    | TL / TR                | −extension_front → 0            |
| 21   | ``straight_stock_rail``      | TL                     | toe → turnout end               |
| 22   | ``curved_stock_rail``        | DR                     | toe → turnout end               |
| 23   | ``straight_switch_rail``     | TR (closed)            | toe → heel                      |
| 24   | ``curved_switch_rail``       | DL (closed)            | toe → heel                      |
| 25   | ``crossing_rail``            | TR (as the paper)      | throat → crossing heel          |
| 26   | ``straight_closure_rail``    | TR                     | heel → throat                   |
| 27   | ``curved_closure_rail``      | DL                     | heel → throat                   |
| 28   | ``through_wing_rail``        | DL + head + flangeway  | throat → past the nose          |
| 29   | ``diverging_wing_rail``      | TR − head − flangeway  | throat → past the nose          |
| 30   | ``through_check_rail``       | TL (overlapping)       | around the crossing point       |
| 31   | ``diverging_check_rail``     | DR (overlapping)       | around the crossing point       |
| 32   | ``through_rail_behind``      | TR                     | crossing heel → turnout end     |
| 33   | ``diverging_rail_behind``    | DL                     | crossing heel → turnout end     |
| 13/14| ``rear_left/right_rail``     | TL / TR                | turnout end → + extension_behind|

Sleepers (codes 1000 + k in the turnout, 2000 + k in front, 3000 + k behind) are perpendicular
to the through route and carry every rail above them. Body ends are placed on the rail node grid
(sleeper spacing / elements per span) nearest their design position.

A design ``window`` models one stretch of x only (:func:`crop_to_window`): every body cut at
its ends, the bodies and sleepers outside it left out; ids and sections stay those of the whole
layout.

Node ids: body code × 10⁶ + index. On turnout rails the index of a node above sleeper k is k,
so that the paper's reference nodes keep their numbers (21000013 on the straight stock rail at
sleeper 13, 7.5 m from the toe; 25000079 on the crossing rail at sleeper 79); a node j grid
steps after the seat of sleeper k has index 100000 + 100 k + j. Extension rails count 1, 2, …
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from turnout.design.turnout import TurnoutDesign
from turnout.errors import InputError
from turnout.fe.model import FEModel
from turnout.model.bodies import NODE_ID_FACTOR
from turnout.model.builder import ModelBuilder
from turnout.model.track import RailBody, SleeperRow, SleeperRule, build_track

Line = Callable[[NDArray[np.float64]], NDArray[np.float64]]

TURNOUT_SLEEPER_BASE, FRONT_SLEEPER_BASE, REAR_SLEEPER_BASE = 1000, 2000, 3000


def route_lines(design: TurnoutDesign) -> dict[str, Line]:
    """Centre lines y(x) of the four running rails, the two wing rails, as functions."""
    R, e = design.radius, design.track_centre_offset
    offset = design.rail_head_width + design.wing_flangeway

    def diverging(radius: float) -> Line:
        return lambda x: R - np.sqrt(radius**2 - np.asarray(x) ** 2)

    def constant(y: float) -> Line:
        return lambda x: np.full_like(np.asarray(x, dtype=float), y)

    dl = diverging(R + e)
    return {
        "TL": constant(-e),
        "TR": constant(e),
        "DL": dl,
        "DR": diverging(R - e),
        "wing_through": lambda x: dl(x) + offset,
        "wing_diverging": constant(e - offset),
    }


class _Grid:
    """The rail node grid: x = i h with h = spacing / elements per span; seats at odd half-spans."""

    def __init__(self, design: TurnoutDesign) -> None:
        self.per_span = design.rail_elements_per_span
        self.h = design.sleeper_spacing / self.per_span

    def index(self, x: float) -> int:
        return round(x / self.h)

    def points(self, start: float, end: float) -> NDArray[np.float64]:
        return self.h * np.arange(self.index(start), self.index(end) + 1, dtype=np.float64)

    def seat_ids(self, code: int, x: NDArray[np.float64]) -> NDArray[np.int64]:
        g = np.rint(x / self.h).astype(np.int64) - self.per_span // 2
        sleeper, step = np.divmod(g, self.per_span)
        sleeper = sleeper + 1  # sleeper k sits at grid index per_span/2 + per_span (k - 1)
        index = np.where(step == 0, sleeper, 100_000 + 100 * np.maximum(sleeper, 0) + step)
        index = np.where((step != 0) & (sleeper < 0), 100_000 + step, index)
        return code * NODE_ID_FACTOR + index


def turnout_rails(design: TurnoutDesign) -> list[RailBody]:
    """The rail bodies of the layout, in an order where every joined body follows its parent."""
    grid = _Grid(design)
    lines = route_lines(design)
    L = design.length
    x_heel = design.switch_rail_length
    x_throat = design.knuckle_position
    x_nose = design.crossing_point + design.nose_offset
    x_crossing_end = x_nose + design.crossing_length
    x_wing_end = x_nose + design.wing_length_after_nose
    x_check = (
        design.crossing_point - design.check_rail_before,
        design.crossing_point + design.check_rail_after,
    )
    rails: list[RailBody] = []

    def add(
        name,
        code,
        line,
        start,
        end,
        *,
        section=None,
        pad=None,
        kind="rail_pad",
        joined_to=None,
        running=False,
    ):
        x = grid.points(start, end)
        ids = None if running else grid.seat_ids(code, x)
        sections = design.rail if section is None else section
        if callable(sections):
            sections = [sections(0.5 * (a + b)) for a, b in itertools.pairwise(x)]
        rails.append(
            RailBody(
                name=name,
                code=code,
                x=x,
                y=lines[line](x),
                sections=sections,
                pad=design.rail_pad if pad is None else pad,
                pad_kind=kind,
                ids=ids,
                joined_to=joined_to,
            )
        )

    def switch_section(x: float):
        return design.switch_rail_taper.section_at(design.switch_rail, x)

    front_length, rear_length = extension_lengths(design)
    front = front_length > 0
    if front:
        add("front_left_rail", 11, "TL", -front_length, 0.0, running=True)
        add("front_right_rail", 12, "TR", -front_length, 0.0, running=True)
    add("straight_stock_rail", 21, "TL", 0.0, L, joined_to="front_left_rail" if front else None)
    add("curved_stock_rail", 22, "DR", 0.0, L, joined_to="front_right_rail" if front else None)
    add("straight_switch_rail", 23, "TR", 0.0, x_heel, section=switch_section)
    add("curved_switch_rail", 24, "DL", 0.0, x_heel, section=switch_section)
    add("straight_closure_rail", 26, "TR", x_heel, x_throat, joined_to="straight_switch_rail")
    add("curved_closure_rail", 27, "DL", x_heel, x_throat, joined_to="curved_switch_rail")
    add(
        "through_wing_rail",
        28,
        "wing_through",
        x_throat,
        x_wing_end,
        joined_to="straight_closure_rail",
    )
    add(
        "diverging_wing_rail",
        29,
        "wing_diverging",
        x_throat,
        x_wing_end,
        joined_to="curved_closure_rail",
    )
    # the crossing (a monobloc casting in a 1:15 turnout) starts at the throat, where the wing
    # rails leave the closure rails, so that the nose region lies inside the body, as the
    # paper's crossing node "in the middle of the crossing rail" requires
    add(
        "crossing_rail",
        25,
        "TR",
        x_throat,
        x_crossing_end,
        section=design.crossing_rail,
        joined_to="straight_closure_rail",
    )
    for name, code, line in (("through_check_rail", 30, "TL"), ("diverging_check_rail", 31, "DR")):
        add(
            name,
            code,
            line,
            *x_check,
            section=design.check_rail,
            pad=design.check_rail_mounting,
            kind="check_rail_mounting",
        )
    add("through_rail_behind", 32, "TR", x_crossing_end, L, joined_to="crossing_rail")
    add("diverging_rail_behind", 33, "DL", x_crossing_end, L)
    if rear_length > 0:
        end = L + rear_length
        add("rear_left_rail", 13, "TL", L, end, joined_to="straight_stock_rail", running=True)
        add("rear_right_rail", 14, "TR", L, end, joined_to="through_rail_behind", running=True)
    return rails


def extension_lengths(design: TurnoutDesign) -> tuple[float, float]:
    """Front and rear plain-line extensions rounded to whole sleeper spans [m]."""
    s = design.sleeper_spacing
    return s * round(design.extension_front / s), s * round(design.extension_behind / s)


def turnout_sleepers(design: TurnoutDesign) -> SleeperRow:
    """Sleepers of the turnout and of its plain-line extensions, in x order."""
    s = design.sleeper_spacing
    n_front = round(design.extension_front / s)
    n_rear = round(design.extension_behind / s)
    x = [
        -s * (0.5 + np.arange(n_front))[::-1],
        s * (0.5 + np.arange(design.n_sleepers)),
        design.length + s * (0.5 + np.arange(n_rear)),
    ]
    codes = (
        [FRONT_SLEEPER_BASE + k for k in range(n_front, 0, -1)]
        + [TURNOUT_SLEEPER_BASE + k for k in range(1, design.n_sleepers + 1)]
        + [REAR_SLEEPER_BASE + k for k in range(1, n_rear + 1)]
    )
    names = (
        [f"front_sleeper_{k:04d}" for k in range(n_front, 0, -1)]
        + [f"sleeper_{k:04d}" for k in range(1, design.n_sleepers + 1)]
        + [f"rear_sleeper_{k:04d}" for k in range(1, n_rear + 1)]
    )
    return SleeperRow(x=np.concatenate(x), codes=codes, names=names)


def build_turnout(design: TurnoutDesign | None = None) -> FEModel:
    """The common FE turnout model (with its plain-line extensions)."""
    design = design or TurnoutDesign()
    rule = SleeperRule(
        section=design.sleeper,
        element_length=design.sleeper_element_length,
        overhang=design.sleeper_overhang,
        min_seat_distance=design.min_seat_distance,
        ballast=design.ballast,
    )
    builder = ModelBuilder("turnout", design.element_formulation, design.lumped_mass)
    rails, sleepers = turnout_rails(design), turnout_sleepers(design)
    if design.window is not None:
        rails, sleepers = crop_to_window(rails, sleepers, design.window)
    model = build_track(builder, rails, sleepers, rule, design.end_treatment)
    return dataclasses.replace(model, named_nodes=_named_nodes(design, model))


def crop_to_window(
    rails: list[RailBody], sleepers: SleeperRow, window: tuple[float, float]
) -> tuple[list[RailBody], SleeperRow]:
    """The rail bodies and sleepers of ``window`` = (start, end) of x [m]: each body's nodes in
    it (a body with fewer than two left out), its elements' sections and node ids kept, and the
    sleepers strictly inside it. A body stays welded to its parent only where both keep the
    joint node; its other joints lie outside the window. Raises InputError where no sleeper is
    left."""
    start, end = window
    tol = 1e-9
    out: list[RailBody] = []
    last_x: dict[str, float] = {}
    for rail in rails:
        keep = (rail.x >= start - tol) & (rail.x <= end + tol)
        if np.count_nonzero(keep) < 2:
            continue
        x = rail.x[keep]
        sections = rail.sections
        if isinstance(sections, list):
            sections = [sec for sec, k in zip(sections, keep[:-1] & keep[1:], strict=True) if k]
        joined = rail.joined_to
        if joined is not None and not (keep[0] and abs(last_x.get(joined, np.nan) - x[0]) < tol):
            joined = None
        out.append(
            dataclasses.replace(
                rail,
                x=x,
                y=rail.y[keep],
                sections=sections,
                ids=None if rail.ids is None else rail.ids[keep],
                joined_to=joined,
            )
        )
        last_x[rail.name] = float(x[-1])
    inside = (sleepers.x > start + tol) & (sleepers.x < end - tol)
    if not inside.any():
        raise InputError("window", window, "a stretch of the layout holding at least one sleeper")
    kept = SleeperRow(
        x=sleepers.x[inside],
        codes=[c for c, k in zip(sleepers.codes, inside, strict=True) if k],
        names=[n for n, k in zip(sleepers.names, inside, strict=True) if k],
    )
    return out, kept


def _named_nodes(design: TurnoutDesign, model: FEModel) -> dict[str, int]:
    """The reference nodes: the rail node nearest each named position, which must lie on the
    rail (a design whose crossing moved, e.g. by another radius, needs its own position); a
    position outside the design's ``window`` names no node."""
    h = design.sleeper_spacing / design.rail_elements_per_span
    named = {}
    for name, parameter, rail, x in (
        ("switch", "switch_node_position", "straight_stock_rail", design.switch_node_position),
        ("crossing", "crossing_node_position", "crossing_rail", design.crossing_node_position),
    ):
        if design.window is not None and not design.window[0] <= x <= design.window[1]:
            continue
        nodes = model.rail(rail).nodes
        xs = model.coords[nodes, 0]
        nearest = int(np.argmin(np.abs(xs - x)))
        if abs(xs[nearest] - x) > 0.5 * h + 1e-9:
            raise InputError(
                parameter, x, f"a position on the {rail}, {xs[0]:.2f} m to {xs[-1]:.2f} m"
            )
        named[name] = int(model.node_ids[nodes[nearest]])
    return named
