"""The 60E1 head and the design curves of the switch and crossing rails of the turnout.

The curves are functions of the abscissa x [m] of the turnout model, from a
:class:`~turnout.design.turnout.TurnoutDesign` and the assumed :class:`ScProfiles`: the switch
rail's head width and top lowering (:class:`SwitchCurves`), the crossing nose's width and top
lowering (:class:`NoseCurves`) and the wing rails' raise (:func:`wing_raise`). The profiles made
from them, and the frames they are drawn in, are :mod:`turnout.contact.sc_slices`'.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from turnout.contact.profiles import inclined, manchester_rail
from turnout.design.sc_profiles import ScProfiles
from turnout.design.turnout import TurnoutDesign
from turnout.errors import InputError
from turnout.validation import require_choice

FloatArray = NDArray[np.float64]

GAUGE_POINT_DEPTH = 0.014
"""Gauge point below the crown [m] (EN 13848-1)."""

SIDE_SLOPE = 1.0 / 20.0
"""Lateral lean of the 60E1 head sides (1:20), given to the planed switch rail face."""


# ------------------------------------------------------------------ base head
@dataclass(frozen=True)
class RailHead:
    """The vertical 60E1 head in the model's side-local frame (:mod:`turnout.contact.sc_slices`)."""

    y: FloatArray
    z: FloatArray
    crown: float
    gauge_point: float
    field_point: float

    @property
    def width(self) -> float:
        """Head width at the gauge point depth [m]."""
        return self.field_point - self.gauge_point

    @property
    def depth(self) -> float:
        """Deepest point of the head profile [m]."""
        return float(self.z.max())

    def gauge_side(self, y: FloatArray | float) -> FloatArray:
        """z of the gauge-side half, extended flat at the crown level beyond the crown."""
        return np.interp(np.minimum(y, self.crown), self.y, self.z)


@functools.cache
def _manchester_head() -> tuple[FloatArray, FloatArray]:
    profile = inclined(manchester_rail(), -1.0 / 40.0)
    return np.asarray(profile.y), np.asarray(profile.z - profile.z.min())


@functools.cache
def rail_head(half_width: float = 0.036) -> RailHead:
    """The vertical 60E1 head with its gauge point at ``y = −half_width``, crown at ``z = 0``."""
    y, z = _manchester_head()
    i = int(np.argmin(z))
    gauge = float(np.interp(GAUGE_POINT_DEPTH, z[: i + 1][::-1], y[: i + 1][::-1]))
    field = float(np.interp(GAUGE_POINT_DEPTH, z[i:], y[i:]))
    shift = -half_width - gauge
    y = y + shift
    for array in (y, z):
        array.flags.writeable = False
    return RailHead(y, z, float(y[i]), gauge + shift, field + shift)


def design_head(design: TurnoutDesign) -> RailHead:
    """The head of ``design``'s rails: gauge point on the model's gauge line (half the head width
    from the rail's centre line)."""
    return rail_head(round(0.5 * design.rail_head_width, 12))


# ------------------------------------------------------------------ design curves
def _ramp(s: FloatArray, transition: str) -> FloatArray:
    """1 at s <= 0 falling to 0 at s >= 1."""
    s = np.clip(s, 0.0, 1.0)
    if transition == "linear":
        return 1.0 - s
    return 0.5 * (1.0 + np.cos(np.pi * s))


def _offset(radius: float, x: FloatArray) -> FloatArray:
    """Lateral offset of a circle of ``radius`` from its tangent at x = 0."""
    return radius - np.sqrt(radius**2 - np.asarray(x) ** 2)


def _offset_inverse(radius: float, d: float) -> float:
    return math.sqrt(radius**2 - (radius - d) ** 2)


@dataclass(frozen=True)
class SwitchCurves:
    """Design curves of one switch rail: head width w(x) and top lowering Δ(x) [m]."""

    radius: float
    toe_width: float
    full_width: float
    toe_lowering: float
    x_height: float
    transition: str

    @property
    def x_width(self) -> float:
        """Where the head reaches its full width [m from the toe]."""
        return _offset_inverse(self.radius, self.full_width - self.toe_width)

    def width(self, x: FloatArray) -> FloatArray:
        return np.minimum(self.toe_width + _offset(self.radius, x), self.full_width)

    def lowering(self, x: FloatArray) -> FloatArray:
        return self.toe_lowering * _ramp(np.asarray(x) / self.x_height, self.transition)


@dataclass(frozen=True)
class NoseCurves:
    """Design curves of the crossing nose: width w_n(x) and top lowering Δ_n(x) [m]."""

    radius: float  # of the diverging route's left gauge line
    centre: float  # y of the circle's centre
    gauge_line: float  # y of the through route's right gauge line
    x_tip: float
    x_height: float
    tip_lowering: float
    full_width: float
    transition: str
    chamfer: float = 0.0  # extra lowering at the tip [m], falling linearly to 0 …
    chamfer_length: float = 0.0  # … over this length behind the tip [m]

    @property
    def x_width(self) -> float:
        """Where the nose is as wide as a rail head [m]."""
        return math.sqrt(self.radius**2 - (self.centre - self.gauge_line - self.full_width) ** 2)

    def width(self, x: FloatArray) -> FloatArray:
        y = self.centre - np.sqrt(self.radius**2 - np.asarray(x) ** 2)
        return np.clip(y - self.gauge_line, 0.0, self.full_width)

    def lowering(self, x: FloatArray) -> FloatArray:
        behind = np.asarray(x) - self.x_tip
        planing = self.tip_lowering * _ramp(behind / (self.x_height - self.x_tip), self.transition)
        if self.chamfer_length <= 0.0:
            return planing
        return planing + self.chamfer * np.clip(1.0 - behind / self.chamfer_length, 0.0, 1.0)


def switch_curves(design: TurnoutDesign, params: ScProfiles, body: str) -> SwitchCurves:
    """The design curves of ``straight_switch_rail`` or ``curved_switch_rail``."""
    require_choice("body", body, ("straight_switch_rail", "curved_switch_rail"))
    half = 0.5 * design.gauge
    # the straight switch rail lies against the curved stock rail (gauge line radius R − g/2),
    # the curved one (gauge line radius R + g/2) against the straight stock rail
    radius = design.radius - half if body == "straight_switch_rail" else design.radius + half
    full = design_head(design).width
    if params.switch_full_height_width > full:
        raise InputError(
            "switch_full_height_width", params.switch_full_height_width, f"<= {full:.4f} m"
        )
    x_h = _offset_inverse(radius, params.switch_full_height_width - params.switch_toe_width)
    return SwitchCurves(
        radius,
        params.switch_toe_width,
        full,
        params.switch_toe_lowering,
        x_h,
        params.transition,
    )


def nose_curves(design: TurnoutDesign, params: ScProfiles) -> NoseCurves:
    """The design curves of the crossing nose."""
    half = 0.5 * design.gauge
    radius = design.radius + half
    full = design_head(design).width
    x_tip = design.crossing_point + design.nose_offset
    curves = NoseCurves(
        radius, design.radius, half, x_tip, x_tip, params.nose_tip_lowering, full, "linear"
    )
    tip_width = float(curves.width(np.array(x_tip)))
    if not tip_width < params.nose_full_height_width <= full:
        raise InputError(
            "nose_full_height_width",
            params.nose_full_height_width,
            f"wider than the nose tip ({tip_width:.4f} m) and <= {full:.4f} m",
        )
    x_h = math.sqrt(radius**2 - (design.radius - half - params.nose_full_height_width) ** 2)
    return NoseCurves(
        radius,
        design.radius,
        half,
        x_tip,
        x_h,
        params.nose_tip_lowering,
        full,
        params.transition,
        params.nose_tip_chamfer,
        params.nose_tip_chamfer_length,
    )


def _natural_top(head: RailHead, y_top: FloatArray) -> FloatArray:
    """Top depth of a head whose highest remaining point is at ``y_top`` on the gauge side."""
    return head.gauge_side(y_top)


def _switch_natural_top(head: RailHead, width: FloatArray) -> FloatArray:
    """Top depth of the head planed to ``width`` (before lowering), the face leaning 1:20."""
    y = head.y[head.y <= head.crown]
    z = head.z[head.y <= head.crown]
    # where the gauge side meets the face: y = gauge point + w + (z − 14 mm)/20
    w_meet = y - head.gauge_point - SIDE_SLOPE * (z - GAUGE_POINT_DEPTH)  # increasing in y
    return np.interp(width, w_meet, z)


def switch_top(head: RailHead, curves: SwitchCurves, x: FloatArray) -> FloatArray:
    """z of the switch rail top: max(Δ(x), the machined head's own top) [m]."""
    w = curves.width(x)
    return np.maximum(curves.lowering(x), _switch_natural_top(head, w))


def nose_top(head: RailHead, curves: NoseCurves, x: FloatArray) -> FloatArray:
    """z of the nose top: max(Δ_n(x), the meeting gauge corners' own top) [m]."""
    w = curves.width(x)
    return np.maximum(curves.lowering(x), _natural_top(head, head.gauge_point + 0.5 * w))


def wing_raise_breaks(design: TurnoutDesign, params: ScProfiles) -> list[float]:
    """Ends of the wing rail raise ramps [m]."""
    nose = nose_curves(design, params)
    ramp = params.wing_raise_ramp
    return [nose.x_tip - ramp, nose.x_tip, nose.x_height, nose.x_height + ramp]


def wing_raise(design: TurnoutDesign, params: ScProfiles) -> Callable[[FloatArray], FloatArray]:
    """The wing rail raise r(x) [m]: cosine ramps up to the nose tip, down after full height."""
    a, b, c, d = wing_raise_breaks(design, params)
    r = params.wing_rail_raise

    def raise_(x: FloatArray) -> FloatArray:
        x = np.asarray(x, dtype=float)
        up = 1.0 - _ramp((x - a) / (b - a), "cosine")
        down = _ramp((x - c) / (d - c), "cosine")
        return r * np.where(x < b, up, down)

    return raise_
