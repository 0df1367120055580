"""Rail cross-sections along the turnout: parametric slices x → :class:`Profile` per rail body.

The paper gives no rail geometry in the switch and crossing panels, so every height and width
curve is a documented assumption in :class:`ScProfiles`; :func:`sc_slices` turns a
:class:`~turnout.design.turnout.TurnoutDesign` and those parameters into ``{body name: [(x,
profile), ...]}`` for every rail body of :func:`turnout.model.turnout.turnout_rails`.

Frames
------
Every profile is in the side-local axes of :mod:`turnout.contact.profiles` for the route its body
belongs to (:data:`BODY_SIDES`): ``y`` [m] towards that route's field side, measured from the
body's centre line in the model (:func:`turnout.model.turnout.route_lines`), ``z`` [m] down from
the running level (the top of a full-height 60E1 head). For a body on the RIGHT of its route the
track lateral position is ``line(x) + y``; for one on the LEFT it is ``line(x) − y`` (the same
profile data, mirrored, as :mod:`turnout.contact.wheelset` mirrors a left wheel). On the
diverging route ``x`` is the through-route abscissa of the model and ``y`` is taken along the
normal of the 760 m curve (curvilinear coordinates; the two differ by cos θ ≤ 1.002 here).
The base head is the Manchester benchmark's UIC60 (= 60E1) rail un-inclined from 1:40, shifted
so that its gauge point (14 mm below the crown, EN 13848-1) lies at ``y = −rail_head_width/2``
(the model's gauge line) and its crown at ``z = 0``; :attr:`ScProfiles.inclination` then tilts
every generated profile about that origin.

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
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from turnout.contact.profiles import Profile, inclined, manchester_rail
from turnout.design.turnout import TurnoutDesign
from turnout.errors import InputError
from turnout.model.turnout import turnout_rails
from turnout.validation import require_choice, require_non_negative, require_positive

Slices = list[tuple[float, Profile]]
FloatArray = NDArray[np.float64]

GAUGE_POINT_DEPTH = 0.014
"""Gauge point below the crown [m] (EN 13848-1)."""

SIDE_SLOPE = 1.0 / 20.0
"""Lateral lean of the 60E1 head sides (1:20), given to the planed switch rail face."""

CHECK_FLOOR_WIDTH = 0.015
"""Width of flangeway floor modelled beside a check rail's working face [m]."""

CHECK_FLARE_STEP = 0.1
"""Slice spacing along the check rails' flared ends [m] (:func:`check_flangeways`)."""

FACE_STEP = 1.0e-5
"""Lateral run of a planed (vertical) face [m]: profiles need strictly increasing y."""

TRANSITIONS = ("cosine", "linear")

MAX_INCLINATION = 0.025
"""Largest rail inclination (1:40): the 60E1 head sides lean 1:20 and the bundled points carry
some noise, so a steeper tilt would make a side overhang (y not monotonic)."""

BODY_SIDES: dict[str, tuple[str, str]] = {
    "front_left_rail": ("through", "left"),
    "front_right_rail": ("through", "right"),
    "straight_stock_rail": ("through", "left"),
    "curved_stock_rail": ("diverging", "right"),
    "straight_switch_rail": ("through", "right"),
    "curved_switch_rail": ("diverging", "left"),
    "straight_closure_rail": ("through", "right"),
    "curved_closure_rail": ("diverging", "left"),
    "through_wing_rail": ("through", "right"),
    "diverging_wing_rail": ("diverging", "left"),
    "crossing_rail": ("through", "right"),
    "through_check_rail": ("through", "left"),
    "diverging_check_rail": ("diverging", "right"),
    "through_rail_behind": ("through", "right"),
    "diverging_rail_behind": ("diverging", "left"),
    "rear_left_rail": ("through", "left"),
    "rear_right_rail": ("through", "right"),
}
"""(route, side) of each rail body: the route whose side-local axes its profiles use."""


@dataclass(frozen=True, kw_only=True)
class ScProfiles:
    """Assumed rail geometry of the switch and crossing panels (the paper gives none).

    Lengths in metres. Every default is an assumption to be replaced by design drawings.

    Attributes:
        inclination: rail inclination applied to every profile (1:40 → 0.025), |value| <= 1/40.
            Default 0: vertical rails in the turnout (our choice for the paper's model; many
            designs instead incline the rails 1:40 or machine the inclination into the head).
        switch_toe_width: switch rail head width at the toe, at the gauge point (w0). Assumed
            6.35 mm, the "standard width of switch point" of 1/4 in (AREMA practice, e.g. the
            split-switch glossary at home.comcast.net/~daletherail); the model's tangential
            geometry puts the tip on the stock rail's gauge line, so this width stands for the
            stock rail undercut that hides the tip (not modelled).
        switch_toe_lowering: switch rail top below the stock rail top at the toe (h0). Assumed
            23 mm, in the 20–25 mm range used in modern 60E1 switches so that the tread keeps
            running on the stock rail; older practice planed the tip only 1/4–3/8 in (6–10 mm)
            below the stock rail ("Railway Track and Track Work", historic US text).
        switch_full_height_width: head width at which the switch rail reaches full height
            (x_h). Assumed 50 mm: load transfer from the stock rail completes where the switch
            rail head is about 50 mm wide (typical 60E1A1 design; AREMA planes the top up to
            about the head separation, i.e. the full 72 mm width).
        nose_tip_lowering: depth of the crossing nose's top planing below the running level at
            the nose tip (the design's tip is ≈ 12 mm wide with ``nose_offset`` 0.2 m), falling
            to 0 where the nose is ``nose_full_height_width`` wide. Assumed 5 mm and 50 mm,
            chosen so that the nose takes the wheel over from the wing rail while the wing rail
            still carries it, with a shallow kink. An S1002 wheel rolling on the flaring wing
            rail moves its contact towards its outer tread and descends ≈ 2.3 mm until the
            wing rail's gauge corner leaves the tread at a nose width of ≈ 30 mm; a nose still
            lower there drops the wheel onto it (20 mm at the tip, full height at 50 mm width:
            free flight and an 0.8 MN impact), and a steep planing (8 mm over 0.3 m) gives a
            40 mrad kink. With the defaults the centred wheel moves onto the nose ≈ 0.16 m
            behind the tip (a 22 mm wide nose) after a ≈ 2.4 mm descent, a kink of ≈ 10 mrad
            (``tests/simulation/test_rails.py``). The measured-design UK crossing
            (``uk_crossing.slcs``, 1:9.25) has its nose ~4.4 mm below the running level just
            behind the tip chamfer and ~2 mm at 30 mm width, with the wing rails raised 3.35 mm.
        nose_full_height_width: nose width at which the planing ends (see ``nose_tip_lowering``).
        nose_tip_chamfer: extra lowering of the nose at its tip [m], falling linearly to 0 over
            ``nose_tip_chamfer_length``, so that the fragile tip carries no wheel. Assumed 6 mm
            over 0.15 m (the UK crossing's tip lies 12.2 mm low and 4.4 mm within 25 mm, at
            1:9.25): a wheelset displaced 7 mm towards the nose's running side (the outer
            wheel's flange contact on the diverging route) then meets the nose rising at
            ≤ 40 mrad 0.11 m behind the tip; with 8 mm over 40 mm it struck the tip ramp
            (150 mrad) with 1.2 MN.
        transition: shape of the lowering curves between their ends, ``cosine`` (zero slope at
            both ends, the default) or ``linear`` (a constant top planing slope).
        wing_rail_raise: wing rail top above the running level over the transfer zone. Default
            0 (wing rails at the running level; the nose lowering alone makes the transfer).
            Some designs raise the wing rail or, equivalently, keep the nose ~6 mm below it
            (Indian broad-gauge practice); set e.g. 0.003–0.006 to model that.
        wing_raise_ramp: length of the cosine ramps of the wing rail raise, ending at the nose
            tip and starting where the nose reaches full height. Assumed 0.5 m.
        check_flangeway: from the running rail's gauge line to the check rail's working face.
            Assumed 42 mm = 1435 − 1393 mm, the usual nominal fixed-nose protection of European
            1435 mm turnouts (TSI INF, Regulation (EU) 1299/2014, limits it to ≤ 1395 mm and
            the free wheel passage at the check rail entry to ≥ 1380 mm).
        check_rail_head_width: lateral width of the guide head. Assumed 45 mm (of the order of a
            33C1 / UIC33 check rail head).
        check_rail_raise: check rail top above the running level. Default 0 (TSI INF allows an
            excess height up to 70 mm; many designs raise it 0–25 mm).
        check_corner_radius: radius of the check rail's working corner. Assumed 10 mm (the
            contact search samples profiles every 50 µm; the flange back, leaning 1:10
            (:func:`~turnout.contact.profiles.with_flange_back`), touches the corner 50 µm
            from its end at this radius, 25 µm at 5 mm).
        check_flare_opening / check_flare_length: the check rail's flared ends: the
            flangeway is wider by the opening at each end, closing linearly over the length.
            Assumed 30 mm over 1.5 m (a 1:50 flare), so that a flange back already beside the
            check rail is led in instead of striking its end (without a flare the diverging
            route's inner wheel met the check rail's end face with 4.4 MN).
        tolerance: largest deviation [m] of the design curves from their linear interpolation
            between slices; 0.05 mm, half of the 0.1 mm resolution asked of the slices.
    """

    inclination: float = 0.0
    switch_toe_width: float = 0.00635
    switch_toe_lowering: float = 0.023
    switch_full_height_width: float = 0.050
    nose_tip_lowering: float = 0.005
    nose_full_height_width: float = 0.050
    nose_tip_chamfer: float = 0.006
    nose_tip_chamfer_length: float = 0.15
    transition: str = "cosine"
    wing_rail_raise: float = 0.0
    wing_raise_ramp: float = 0.5
    check_flangeway: float = 0.042
    check_rail_head_width: float = 0.045
    check_rail_raise: float = 0.0
    check_corner_radius: float = 0.010
    check_flare_opening: float = 0.030
    check_flare_length: float = 1.5
    tolerance: float = 5.0e-5

    def __post_init__(self) -> None:
        for name in (
            "switch_toe_width",
            "switch_full_height_width",
            "nose_full_height_width",
            "wing_raise_ramp",
            "check_flangeway",
            "check_rail_head_width",
            "check_corner_radius",
            "check_flare_length",
            "tolerance",
        ):
            object.__setattr__(self, name, require_positive(name, getattr(self, name)))
        for name in (
            "switch_toe_lowering",
            "nose_tip_lowering",
            "nose_tip_chamfer",
            "nose_tip_chamfer_length",
            "wing_rail_raise",
            "check_rail_raise",
            "check_flare_opening",
        ):
            object.__setattr__(self, name, require_non_negative(name, getattr(self, name)))
        inclination = require_non_negative("inclination", abs(self.inclination))
        if inclination > MAX_INCLINATION:
            raise InputError(
                "inclination",
                self.inclination,
                f"|inclination| <= {MAX_INCLINATION} (the 60E1 head sides lean 1:20)",
            )
        object.__setattr__(self, "inclination", float(self.inclination))
        require_choice("transition", self.transition, TRANSITIONS)
        if self.switch_full_height_width <= self.switch_toe_width:
            raise InputError(
                "switch_full_height_width",
                self.switch_full_height_width,
                f"wider than switch_toe_width ({self.switch_toe_width})",
            )
        if self.check_corner_radius > 0.5 * self.check_rail_head_width:
            raise InputError(
                "check_corner_radius",
                self.check_corner_radius,
                "at most half the check_rail_head_width",
            )


# ------------------------------------------------------------------ base head
@dataclass(frozen=True)
class RailHead:
    """The vertical 60E1 head in the model's side-local frame (see the module docstring)."""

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


def _head(design: TurnoutDesign) -> RailHead:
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
    full = _head(design).width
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
    full = _head(design).width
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
    the side-local axes of the body's route (:data:`BODY_SIDES`, module docstring), dense enough
    that linear interpolation between adjacent slices reproduces the design curves (heights and
    widths) within ``params.tolerance``.
    """
    params = params or ScProfiles()
    head = _head(design)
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
