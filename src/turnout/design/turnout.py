"""The 60E1-760-1:15 turnout design: the parameters of the paper's common FE model.

Every item is a parameter; defaults reproduce the paper's model (Appendix, Figures 1 and A1–A3,
Tables A1–A3). Where the paper gives no number (switch rail taper, crossing and wing rail
lengths, flangeway, sleeper overhang) the default is a documented assumption, listed with
each field, so that a user can replace it with design data.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from turnout.design.sections import (
    BeamSection,
    RailPad,
    check_rail_mounting,
    rail_60e1,
)
from turnout.design.track_base import TrackDesign
from turnout.errors import InputError
from turnout.validation import (
    require_non_negative,
    require_positive,
    set_validated,
)


def switch_rail_60e1a1() -> BeamSection:
    """60E1A1 switch rail at full section (Table A1: 73 kg/m, I11 7.4e-6, I22 17.3e-6 m⁴).

    Assumed: A = 93.0 cm² (73 kg/m at 7850 kg/m³), J = 2.5e-6 m⁴, steel E = 210 GPa, ν = 0.3.
    """
    return BeamSection(
        name="60E1A1",
        mass_per_length=73.0,
        area=73.0 / 7850.0,
        second_moment_vertical_axis=7.4e-6,
        second_moment_horizontal_axis=17.3e-6,
        torsion_constant=2.5e-6,
        youngs_modulus=210e9,
        poissons_ratio=0.3,
    )


@dataclass(frozen=True, kw_only=True)
class SwitchRailTaper:
    """Switch rail section along the switch, as factors on the full 60E1A1 section.

    ``position`` [m from the switch toe] with factors on mass (and area), on I11 and on I22,
    linearly interpolated between the points and held beyond the last one. The paper's Figure
    A2 gives the curve without numbers: the defaults assume the machined toe keeps 60 % of the
    mass, 35 % of I11 and 50 % of I22 and grows linearly to the full section at 10.5 m, constant
    from there to 21 m (the paper's description). Replace with design data where known.
    """

    position: tuple[float, ...] = (0.0, 10.5, 21.0)
    mass_factor: tuple[float, ...] = (0.60, 1.0, 1.0)
    i11_factor: tuple[float, ...] = (0.35, 1.0, 1.0)
    i22_factor: tuple[float, ...] = (0.50, 1.0, 1.0)

    def __post_init__(self) -> None:
        n = len(self.position)
        for name in ("mass_factor", "i11_factor", "i22_factor"):
            values = getattr(self, name)
            if len(values) != n:
                raise InputError(
                    f"switch_rail_taper.{name}", values, f"{n} values, one per position"
                )
            for value in values:
                require_positive(f"switch_rail_taper.{name}", value)
        if n < 1 or np.any(np.diff(self.position) <= 0):
            raise InputError("switch_rail_taper.position", self.position, "increasing positions")

    def section_at(self, full: BeamSection, x: float) -> BeamSection:
        """The switch rail section at ``x`` [m from the toe], factors rounded to 3 digits."""

        def factor(values: tuple[float, ...]) -> float:
            return round(float(np.interp(x, self.position, values)), 3)

        mass, i11, i22 = factor(self.mass_factor), factor(self.i11_factor), factor(self.i22_factor)
        return BeamSection(
            name=f"{full.name}_m{mass:.3f}_a{i11:.3f}_b{i22:.3f}",
            mass_per_length=full.mass_per_length * mass,
            area=full.area * mass,
            second_moment_vertical_axis=full.second_moment_vertical_axis * i11,
            second_moment_horizontal_axis=full.second_moment_horizontal_axis * i22,
            torsion_constant=full.torsion_constant * min(i11, i22),
            youngs_modulus=full.youngs_modulus,
            poissons_ratio=full.poissons_ratio,
            shear_factor=full.shear_factor,
        )


@dataclass(frozen=True, kw_only=True)
class TurnoutDesign(TrackDesign):
    """A standard right-hand turnout with constant curvature and tangential entry.

    Coordinates: x along the through route from the switch toe (the switch entry), y lateral,
    positive towards the diverging side (right in the facing direction), z down. The through
    route is straight; the diverging route's centre line is the circle of ``radius`` tangent to
    the through route at x = 0.

    Sections, fastenings, ballast and meshing are those of
    :class:`~turnout.design.track_base.TrackDesign`; the crossing point is that of the gauge
    lines. Attributes of the turnout itself:

    Attributes:
        radius: diverging route radius [m] (760).
        turnout_length: from the switch toe to the turnout end [m] (62 m without extensions),
            rounded to whole sleeper spans.
        extension_front / extension_behind: plain-line track added before the toe and after the
            turnout end (through route) [m]; 25 m in front is the SDITT and modal set-up, 47 m
            the co-simulation's.
        sleeper_spacing [m], rail_elements_per_span, sleeper_element_length [m]: as plain line.
        sleeper_overhang: sleeper length beyond the outermost rail centre line it carries [m];
            the default 0.5465 m makes a plain-line sleeper 2.6 m long. Every sleeper is as long
            as the rails above it need (the paper does not list the lengths).
        min_seat_distance: rail seats on a sleeper closer than this share one sleeper node [m]
            (closed switch rails next to their stock rails).
        switch_rail_length: toe to heel [m]; closure rails (60E1) follow up to the crossing.
        wing_flangeway: flangeway between the crossing nose and the wing rails [m] (assumed).
        nose_offset: from the theoretical crossing point to the nose tip [m] (assumed); the
            crossing rail body itself runs from the throat, welded to the straight closure rail
            there, to the crossing heel.
        crossing_length: nose tip to the crossing heel [m] (assumed).
        wing_length_after_nose: how far the wing rails run past the nose tip [m] (assumed).
        check_rail_before / check_rail_after: check rail extent around the crossing point [m].
        switch_node_position: x of the named node ``switch`` on the straight stock rail [m].
        crossing_node_position: x of the named node ``crossing`` on the crossing rail [m].
        window: (start, end) of model x [m], rounded to whole sleeper spans: only this stretch
            of the layout (turnout and extensions) is modelled, every rail body cut at its ends
            and the sleepers outside left out, so the rails end half a span beyond the last
            sleeper as at the model's ends; a named node outside it is not defined. None (the
            default): the whole layout. A short model of one panel with the rails, sleepers and
            rail sections it has in the whole turnout, for checks whose modes must take seconds
            (``tests/simulation/test_formulation_agreement.py``).
    """

    radius: float = 760.0
    turnout_length: float = 62.0
    extension_front: float = 25.0
    extension_behind: float = 0.0
    sleeper_overhang: float = 0.5465
    min_seat_distance: float = 0.04
    switch_rail_length: float = 21.0
    wing_flangeway: float = 0.04
    nose_offset: float = 0.2
    crossing_length: float = 5.0
    wing_length_after_nose: float = 2.5
    check_rail_before: float = 4.0
    check_rail_after: float = 3.0
    switch_node_position: float = 7.5
    crossing_node_position: float = 47.1
    window: tuple[float, float] | None = None
    switch_rail: BeamSection = field(default_factory=switch_rail_60e1a1)
    switch_rail_taper: SwitchRailTaper = field(default_factory=SwitchRailTaper)
    crossing_rail: BeamSection = field(default_factory=lambda: rail_60e1().scaled("crossing", 3.0))
    check_rail: BeamSection = field(default_factory=lambda: rail_60e1().scaled("check", 1.0))
    check_rail_mounting: RailPad = field(default_factory=check_rail_mounting)

    def __post_init__(self) -> None:
        super().__post_init__()
        self._require_positive(
            "radius",
            "turnout_length",
            "sleeper_overhang",
            "min_seat_distance",
            "switch_rail_length",
            "wing_flangeway",
            "crossing_length",
            "wing_length_after_nose",
            "check_rail_before",
            "check_rail_after",
        )
        for name in ("extension_front", "extension_behind", "nose_offset"):
            set_validated(self, name, require_non_negative(name, getattr(self, name)))
        lengths = ("turnout_length", "extension_front", "extension_behind")
        # a turnout panel carries up to eight rails on sleepers about twice as long as plain
        # line's
        self._require_size(
            lengths,
            sum(getattr(self, name) for name in lengths),
            8,
            2.0 * (self.gauge + self.rail_head_width + 2.0 * self.sleeper_overhang),
        )
        if self.rail_elements_per_span % 2:
            raise InputError(
                "rail_elements_per_span", self.rail_elements_per_span, "an even number"
            )
        if self.radius < 50.0 * self.track_centre_offset:
            raise InputError("radius", self.radius, "a radius much larger than the gauge")
        if not self.switch_rail_length < self.knuckle_position:
            raise InputError(
                "switch_rail_length",
                self.switch_rail_length,
                f"shorter than the distance to the crossing throat ({self.knuckle_position:.2f} m)",
            )
        if self.window is not None:
            set_validated(self, "window", self._checked_window(self.window))
        end = self.crossing_point + self.nose_offset + self.crossing_length
        if end >= self.length:
            raise InputError(
                "turnout_length", self.turnout_length, f"longer than the crossing end {end:.2f} m"
            )

    def _checked_window(self, window: object) -> tuple[float, float]:
        allowed = "(start, end) of model x [m], start < end, at least one sleeper span apart"
        if isinstance(window, str) or not isinstance(window, tuple | list) or len(window) != 2:
            raise InputError("window", window, allowed)
        try:
            start, end = (float(v) for v in window)
        except (TypeError, ValueError):
            raise InputError("window", window, allowed) from None
        s = self.sleeper_spacing
        start, end = s * round(start / s), s * round(end / s)
        if not (np.isfinite(start) and np.isfinite(end)) or end - start < s - 1e-9:
            raise InputError("window", window, allowed)
        return start, end

    @property
    def n_sleepers(self) -> int:
        """Sleepers of the turnout proper (the extensions add their own)."""
        return round(self.turnout_length / self.sleeper_spacing)

    @property
    def length(self) -> float:
        """Turnout length rounded to whole sleeper spans [m]."""
        return self.n_sleepers * self.sleeper_spacing

    @property
    def crossing_point(self) -> float:
        """x of the theoretical crossing point, where the gauge lines meet [m]."""
        return float(np.sqrt(2.0 * self.radius * self.gauge + 0.0))

    @property
    def crossing_angle(self) -> float:
        """Geometric crossing angle at the theoretical crossing point [rad] (about 1:16.3)."""
        return float(np.arcsin(self.crossing_point / (self.radius + 0.5 * self.gauge)))

    @property
    def knuckle_position(self) -> float:
        """x of the crossing throat where the wing rails leave the closure rails [m].

        There the diverging inner rail's centre line lies one head width plus one flangeway
        inside the through route's rail.
        """
        e = self.track_centre_offset
        target = e - self.rail_head_width - self.wing_flangeway
        return float(np.sqrt((self.radius + e) ** 2 - (self.radius - target) ** 2))
