"""Rail cross-sections along the turnout: parametric slices x → :class:`Profile` per rail body.

The paper gives no rail geometry in the switch and crossing panels, so every height and width
curve is a documented assumption in :class:`~turnout.design.sc_profiles.ScProfiles`;
:func:`sc_slices` turns a :class:`~turnout.design.turnout.TurnoutDesign` and those parameters
into ``{body name: [(x, profile), ...]}`` for every rail body of
:func:`turnout.model.turnout.turnout_rails`, along the design curves of
:mod:`turnout.contact.sc_curves`.

Frames
------
Every profile is in the side-local axes of :mod:`turnout.contact.profiles` for the route its
body belongs to (:data:`~turnout.design.sc_profiles.BODY_SIDES`): ``y`` [m] towards that route's
field side, measured from the body's centre line in the model
(:func:`turnout.model.turnout.route_lines`), ``z`` [m] down from the running level (the top of a
full-height 60E1 head). For a body on the RIGHT of its route the track lateral position is
``line(x) + y``; for one on the LEFT it is ``line(x) − y`` (the same profile data, mirrored, as
:mod:`turnout.contact.wheelset` mirrors a left wheel). On the diverging route ``x`` is the
through-route abscissa of the model and ``y`` is taken along the normal of the 760 m curve
(curvilinear coordinates; the two differ by cos θ ≤ 1.002 here). The base head is the Manchester
benchmark's UIC60 (= 60E1) rail un-inclined from 1:40, shifted so that its gauge point (14 mm
below the crown, EN 13848-1) lies at ``y = −rail_head_width/2`` (the model's gauge line) and its
crown at ``z = 0``; :attr:`~turnout.design.sc_profiles.ScProfiles.inclination` then tilts every
generated profile about that origin.

Bodies
------
* stock rails, closure rails, rails behind, extension rails: full 60E1 (two slices, the body
  ends; the stock rail undercut that receives the switch tip is not modelled);
* switch rails (machined 60E1A1): head planed on the side facing the stock rail (the field side
  of the switch rail's own route) to the width ``w(x) = min(w0 + d(x), full)`` at the gauge
  point, where ``d(x)`` is the lateral distance between the switch rail's gauge line and its
  stock rail's gauge line in the model (tangential switch, ≈ x²/2R); the running edge stays on
  the route's gauge line. The top lies ``Δ(x)`` below the running level (or lower where the
  narrow head is lower by itself), ``Δ`` falling from ``switch_toe_lowering`` at the toe to 0 at
  the ``x_h`` where ``w(x_h) = switch_full_height_width``; the head is lowered rigidly;
* crossing rail (the through route's right rail from the throat to the crossing heel): the V
  nose between the through gauge line (the rail's own gauge face) and the diverging route's left
  gauge line, width ``w_n(x) = y_DL,gauge(x) − gauge/2`` (the model's 760 m geometry: ≈ 1:16.3 at
  the crossing point), both flanks 60E1 gauge corners; top ``Δ_n(x)`` below the running level,
  from ``nose_tip_lowering`` at the nose tip to 0 where ``w_n = nose_full_height_width``. Where
  the nose is wider than a head the profile is the through leg's full 60E1 head. There is no
  running surface on this line between the throat and the nose tip: its slices start at the tip;
* wing rails: full 60E1, optionally raised by ``wing_rail_raise`` around the nose tip; their
  flare is the model's centre line (diverging gauge line + ``wing_flangeway``, the design's 40 mm);
* check rails: a rectangular guide head with a rounded working corner, its working face (towards
  the field side) at ``check_flangeway`` from the running rail's gauge line; only the back of a
  flange touches it.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from turnout.contact.profiles import Profile, inclined
from turnout.contact.sc_curves import (
    GAUGE_POINT_DEPTH,
    SIDE_SLOPE,
    NoseCurves,
    RailHead,
    SwitchCurves,
    design_head,
    nose_curves,
    nose_top,
    switch_curves,
    switch_top,
    wing_raise,
    wing_raise_breaks,
)
from turnout.design.sc_profiles import ScProfiles
from turnout.design.turnout import TurnoutDesign
from turnout.errors import InputError
from turnout.model.turnout import turnout_rails

Slices = list[tuple[float, Profile]]
FloatArray = NDArray[np.float64]

CHECK_FLOOR_WIDTH = 0.015
"""Width of flangeway floor modelled beside a check rail's working face [m]."""

CHECK_FLARE_STEP = 0.1
"""Slice spacing along the check rails' flared ends [m] (:func:`check_flangeways`)."""

FACE_STEP = 1.0e-5
"""Lateral run of a planed (vertical) face [m]: profiles need strictly increasing y."""


# ------------------------------------------------------------------ profiles
def _finish(
    y: FloatArray,
    z: FloatArray,
    name: str,
    params: ScProfiles,
    faces: tuple[float | None, float | None] = (None, None),
) -> Profile:
    """The profile, inclined, with a planed face down to ``faces`` [z] at either end.

    A face is added after the tilt, vertical in the track frame, so that it stays a function
    of y whatever the inclination."""
    profile = Profile(y, z, name, "rail")
    if params.inclination != 0.0:
        profile = inclined(profile, params.inclination)
    y, z = np.asarray(profile.y), np.asarray(profile.z)
    left, right = faces
    if left is not None:
        y = np.concatenate([[y[0] - FACE_STEP], y])
        z = np.concatenate([[z[0] + left], z])
    if right is not None:
        y = np.concatenate([y, [y[-1] + FACE_STEP]])
        z = np.concatenate([z, [z[-1] + right]])
    return Profile(y, z, name, "rail")


def full_profile(head: RailHead, name: str, params: ScProfiles, raise_: float = 0.0) -> Profile:
    """The full 60E1 head, raised by ``raise_`` [m]."""
    return _finish(head.y, head.z - raise_, name, params)


def switch_profile(
    head: RailHead, width: float, top: float, name: str, params: ScProfiles
) -> Profile:
    """The switch rail head planed on its field side to ``width`` with its top at ``top``.

    The planed face leans 1:20 like the stock rail's gauge face it fits against (and like the
    head's own side, so that the full width is the unmachined head) and passes ``width`` from
    the gauge point at the gauge point depth."""
    if width >= head.width - 1e-12:
        return _finish(head.y, head.z + top, name, params)
    y_cut = head.gauge_point + width

    def outside(y: FloatArray, z: FloatArray) -> FloatArray:
        return y - (y_cut + SIDE_SLOPE * (z - GAUGE_POINT_DEPTH))

    excess = outside(head.y, head.z)
    k = int(np.argmax(excess > 0.0))  # first point beyond the face (the crown side is inside)
    s = excess[k - 1] / (excess[k - 1] - excess[k])
    y_top = head.y[k - 1] + s * (head.y[k] - head.y[k - 1])
    z_top = head.z[k - 1] + s * (head.z[k] - head.z[k - 1])
    y_bottom = y_cut + SIDE_SLOPE * (head.depth - GAUGE_POINT_DEPTH)
    y = np.concatenate([head.y[:k], [y_top, y_bottom]])
    z = np.concatenate([head.z[:k], [z_top, head.depth]])
    shift = top - float(z.min())
    return _finish(y, z + shift, name, params)


def nose_profile(head: RailHead, width: float, top: float, name: str, params: ScProfiles):
    """The V nose: the head's gauge side and its mirror ``width`` apart, top at ``top``."""
    if width >= head.width - 1e-12:
        return _finish(head.y, head.z + top, name, params)
    c = head.gauge_point + 0.5 * width  # the nose's mid-line: the two flanks are mirror images
    gauge = head.y[head.y < c - 1e-9]
    y = np.concatenate([gauge, [c], (2.0 * c - gauge)[::-1]])
    z = head.gauge_side(np.minimum(y, 2.0 * c - y))
    shift = top - float(z.min())
    return _finish(y, z + shift, name, params)


def check_profile(
    head: RailHead, name: str, params: ScProfiles, flangeway: float | None = None
) -> Profile:
    """Rectangular guide head, working face at ``flangeway`` (default ``check_flangeway``)
    inside the gauge line."""
    face = head.gauge_point - (params.check_flangeway if flangeway is None else flangeway)
    back = face - params.check_rail_head_width
    r = params.check_corner_radius
    depth = head.depth
    top = -params.check_rail_raise
    angle = np.linspace(0.5 * np.pi, 0.0, 12)[1:-1]  # the rounded working corner
    corner_y = face - r + r * np.cos(angle)
    corner_z = top + r - r * np.sin(angle)
    # beyond the working face the flangeway floor (at the head's depth), so that a flange
    # back pressed against the face is a valley of the vertical gap, not the profile's end
    floor_y = face + FACE_STEP + np.array([0.0, CHECK_FLOOR_WIDTH])
    y = np.concatenate([[back, face - r], corner_y, [face], floor_y])
    z = np.concatenate([[top, top], corner_z, [top + r], [depth, depth]])
    return _finish(y, z, name, params, (depth, None))


def check_flangeways(start: float, end: float, params: ScProfiles) -> list[tuple[float, float]]:
    """(x, flangeway) [m] of the check rail slices: the flared ends open the flangeway by
    ``check_flare_opening``, linearly over ``check_flare_length``, sliced every
    ``CHECK_FLARE_STEP`` (the contact blends the tables of neighbouring slices, so a face that
    moves sideways needs slices close enough that one step moves it ≤ 2 mm)."""
    length = min(params.check_flare_length, 0.5 * (end - start))
    n = max(math.ceil(length / CHECK_FLARE_STEP), 1)
    ramp = np.linspace(0.0, length, n + 1)
    opening = params.check_flare_opening * (1.0 - ramp / length)
    x = np.concatenate([start + ramp, (end - ramp)[::-1]])
    w = params.check_flangeway + np.concatenate([opening, opening[::-1]])
    keep = np.concatenate([[True], np.diff(x) > 1e-9])
    return [(float(a), float(b)) for a, b in zip(x[keep], w[keep], strict=True)]


# ------------------------------------------------------------------ slices
def select_positions(x: FloatArray, curves: FloatArray, tolerance: float) -> FloatArray:
    """The fewest points of ``x`` (ends kept) between which every row of ``curves`` [k, n] is
    reproduced by linear interpolation within ``tolerance`` at every point of ``x``."""
    n = x.size
    keep = [0]
    i = 0
    while i < n - 1:
        j = i + 1
        while j + 1 < n:
            k = j + 1
            s = (x[i + 1 : k] - x[i]) / (x[k] - x[i])
            line = curves[:, [i]] + s * (curves[:, [k]] - curves[:, [i]])
            if np.max(np.abs(line - curves[:, i + 1 : k])) > tolerance:
                break
            j = k
        keep.append(j)
        i = j
    return x[keep]


def _grid(start: float, end: float, breaks: list[float], step: float = 0.005) -> FloatArray:
    n = max(math.ceil((end - start) / step), 1)
    inner = np.array([b for b in breaks if start < b < end], dtype=float)
    return np.unique(np.concatenate([np.linspace(start, end, n + 1), inner]))


def _transition_slices(
    start: float,
    end: float,
    stop: float,
    breaks: list[float],
    functions: list[Callable[[FloatArray], FloatArray]],
    make: Callable[[float], Profile],
    tolerance: float,
) -> Slices:
    """Slices over a transition from ``start`` to ``stop`` (constant after), up to ``end``."""
    stop = min(stop, end)
    x = _grid(start, stop, breaks)
    values = np.vstack([f(x) for f in functions])
    positions = list(select_positions(x, values, tolerance))
    if end > stop + 1e-9:
        positions.append(end)
    return [(float(p), make(float(p))) for p in positions]


def sc_slices(design: TurnoutDesign, params: ScProfiles | None = None) -> dict[str, Slices]:
    """Cross-sections along every rail body of the turnout model, in x order.

    Returns ``{body name: [(x, profile), ...]}`` with x in the model's abscissa [m], profiles in
    the side-local axes of the body's route (:data:`~turnout.design.sc_profiles.BODY_SIDES`,
    module docstring), dense enough that linear interpolation between adjacent slices
    reproduces the design curves (heights and widths) within ``params.tolerance``.
    """
    params = params or ScProfiles()
    head = design_head(design)
    bodies = {body.name: (float(body.x[0]), float(body.x[-1])) for body in turnout_rails(design)}
    result: dict[str, Slices] = {}

    def label(name: str, x: float) -> str:
        return f"{name} x={x:.4f}"

    for name, (start, end) in bodies.items():
        if name in ("straight_switch_rail", "curved_switch_rail"):
            sw = switch_curves(design, params, name)

            def make_switch(x: float, name: str = name, sw: SwitchCurves = sw) -> Profile:
                width = float(sw.width(np.array(x)))
                top = float(switch_top(head, sw, np.array(x)))
                return switch_profile(head, width, top, label(name, x), params)

            result[name] = _transition_slices(
                start,
                end,
                max(sw.x_width, sw.x_height),
                [sw.x_width, sw.x_height],
                [sw.width, functools.partial(switch_top, head, sw)],
                make_switch,
                params.tolerance,
            )
        elif name == "crossing_rail":
            nose = nose_curves(design, params)

            def make_nose(x: float, nose: NoseCurves = nose) -> Profile:
                width = float(nose.width(np.array(x)))
                top = float(nose_top(head, nose, np.array(x)))
                return nose_profile(head, width, top, label("crossing_rail", x), params)

            result[name] = _transition_slices(
                max(start, nose.x_tip),
                end,
                max(nose.x_width, nose.x_height),
                [nose.x_width, nose.x_height, nose.x_tip + nose.chamfer_length],
                [nose.width, functools.partial(nose_top, head, nose)],
                make_nose,
                params.tolerance,
            )
        elif name in ("through_wing_rail", "diverging_wing_rail") and params.wing_rail_raise > 0:
            raise_ = wing_raise(design, params)

            def make_wing(x: float, name: str = name, f=raise_) -> Profile:
                return full_profile(head, label(name, x), params, float(f(np.array(x))))

            first = nose_curves(design, params).x_tip - params.wing_raise_ramp
            if first < start - 1e-9:
                raise InputError(
                    "wing_raise_ramp",
                    params.wing_raise_ramp,
                    f"a ramp that starts after the throat ({start:.3f} m)",
                )
            slices = _transition_slices(
                start,
                end,
                end,
                wing_raise_breaks(design, params),
                [raise_],
                make_wing,
                params.tolerance,
            )
            result[name] = slices
        elif name in ("through_check_rail", "diverging_check_rail"):
            result[name] = [
                (x, check_profile(head, label(name, x), params, w))
                for x, w in check_flangeways(start, end, params)
            ]
        else:
            result[name] = [(x, full_profile(head, label(name, x), params)) for x in (start, end)]
    return result
