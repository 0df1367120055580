"""What every track design shares: rail and sleeper sections, fastenings, ballast, meshing."""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Self

from turnout.design.sections import Ballast, BeamSection, RailPad, rail_60e1, sleeper_concrete
from turnout.design.toml_io import load_dataclass
from turnout.errors import InputError
from turnout.validation import (
    require_bool,
    require_choice,
    require_positive,
    require_positive_int,
    set_validated,
)

MAX_MODEL_NODES = 1_000_000
"""The most nodes a generated model may have (6 million dofs, gigabytes per factorisation; the
turnout has 3,500): ``length = 1e9`` is refused here, not by a MemoryError while meshing."""

ELEMENT_FORMULATIONS = ("timoshenko", "b31", "euler")
END_TREATMENTS = ("free", "pinned", "clamped")


@dataclass(frozen=True, kw_only=True)
class TrackDesign:
    """Parameters common to the plain-line and turnout designs (the paper's Tables A1–A3).

    Attributes:
        sleeper_spacing: centre distance of sleepers [m].
        rail_elements_per_span: beam elements per sleeper span (4 gives 0.15 m elements).
        sleeper_element_length: target sleeper element length [m]; sleepers get nodes at their
            ends and under each rail and elements no longer than this in between.
        gauge: track gauge [m].
        rail_head_width: [m]; rail centre lines lie ``(gauge + rail_head_width) / 2`` either side
            of a route's centre line.
        rail, sleeper, rail_pad, ballast: sections and bushings (Tables A1 and A3).
        element_formulation: beam element, one of ``timoshenko`` (exact-stiffness Timoshenko,
            the default: its pinned-pinned frequency is within 0.5 % of the closed form with the
            paper's four elements per span), ``b31`` (Abaqus B31-type linear Timoshenko, as the
            reference deck; too stiff by ~5 % at four elements per span with a consistent mass)
            or ``euler`` (Euler–Bernoulli with rotary inertia, as SDITT).
        lumped_mass: lumped instead of consistent beam mass; ``b31`` with a lumped mass is what
            Abaqus/Standard uses by default for B31 (``LUMPED=YES``).
        end_treatment: rail ends at the model's ends ``free``, ``pinned`` (translations held)
            or ``clamped``.
    """

    sleeper_spacing: float = 0.6
    rail_elements_per_span: int = 4
    sleeper_element_length: float = 0.125
    gauge: float = 1.435
    rail_head_width: float = 0.072
    rail: BeamSection = field(default_factory=rail_60e1)
    sleeper: BeamSection = field(default_factory=sleeper_concrete)
    rail_pad: RailPad = field(default_factory=RailPad)
    ballast: Ballast = field(default_factory=Ballast)
    element_formulation: str = "timoshenko"
    lumped_mass: bool = False
    end_treatment: str = "free"

    def __post_init__(self) -> None:
        for name in ("sleeper_spacing", "sleeper_element_length", "gauge", "rail_head_width"):
            set_validated(self, name, require_positive(name, getattr(self, name)))
        require_positive_int("rail_elements_per_span", self.rail_elements_per_span)
        require_bool("lumped_mass", self.lumped_mass)
        require_choice("element_formulation", self.element_formulation, ELEMENT_FORMULATIONS)
        require_choice("end_treatment", self.end_treatment, END_TREATMENTS)

    def _require_positive(self, *names: str) -> None:
        """Validate and store the design's own positive parameters."""
        for name in names:
            set_validated(self, name, require_positive(name, getattr(self, name)))

    def _require_size(
        self, lengths: tuple[str, ...], track_length: float, rails: int, sleeper_length: float
    ) -> None:
        """Refuse a design whose model would exceed :data:`MAX_MODEL_NODES` (an estimate from
        ``track_length`` [m], the sum of the parameters ``lengths``, the number of ``rails`` and
        the sleepers' length [m]) before any array is made, naming the parameter furthest
        beyond its default in the direction of more nodes."""
        spans = track_length / self.sleeper_spacing
        per_span = (
            rails * self.rail_elements_per_span + sleeper_length / self.sleeper_element_length
        )
        nodes = spans * (per_span + 2.0)
        if nodes <= MAX_MODEL_NODES:
            return
        default = {f.name: f.default for f in fields(self) if isinstance(f.default, int | float)}
        growth = {name: getattr(self, name) / (default[name] or 1.0) for name in lengths}
        growth["rail_elements_per_span"] = self.rail_elements_per_span / 4.0
        for name in ("sleeper_spacing", "sleeper_element_length"):
            growth[name] = default[name] / getattr(self, name)
        parameter = max(growth, key=lambda name: growth[name])
        raise InputError(
            parameter, getattr(self, parameter),
            f"a model of at most {MAX_MODEL_NODES:,} nodes: this one would have about "
            f"{nodes:,.0f} ({spans:,.0f} sleeper spans of {self.sleeper_spacing:g} m, "
            f"{self.rail_elements_per_span} elements per span on each of {rails} rails, "
            f"sleeper elements of {self.sleeper_element_length:g} m)",
        )  # fmt: skip

    @property
    def track_centre_offset(self) -> float:
        """Rail centre line distance from its route's centre line [m]."""
        return 0.5 * (self.gauge + self.rail_head_width)

    @classmethod
    def from_toml(cls, path: str | Path) -> Self:
        """Load from a TOML file; unknown keys are an error naming the key and the file."""
        return load_dataclass(cls, path)
