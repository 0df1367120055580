"""Assumed rail geometry of the switch and crossing panels: the parameters (:class:`ScProfiles`).

The paper gives no rail geometry in the switch and crossing panels, so every height and width
curve is a documented assumption in :class:`ScProfiles`. :func:`turnout.contact.sc_slices.sc_slices`
turns a :class:`~turnout.design.turnout.TurnoutDesign` and these parameters into the rail
cross-sections along every rail body (its module docstring describes the frames and the bodies),
from the design curves of :mod:`turnout.contact.sc_curves`. The parameters are design data and
live here; making profiles takes the contact stage's rail profiles, so it lives there.
"""

from __future__ import annotations

from dataclasses import dataclass

from turnout.errors import InputError
from turnout.validation import require_choice, require_non_negative, require_positive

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
