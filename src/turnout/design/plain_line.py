"""Plain-line (tangent, ballasted) track design: the paper's track type without the turnout."""

from __future__ import annotations

from dataclasses import dataclass

from turnout.design.track_base import ELEMENT_FORMULATIONS, END_TREATMENTS, TrackDesign
from turnout.errors import InputError

__all__ = ["ELEMENT_FORMULATIONS", "END_TREATMENTS", "PlainLineDesign"]


@dataclass(frozen=True, kw_only=True)
class PlainLineDesign(TrackDesign):
    """Two rails on discrete sleepers on ballast; defaults are the paper's Tables A1–A3.

    Sleepers sit at ``sleeper_spacing / 2 + k * sleeper_spacing`` from the model start, so both
    rail ends overhang the outermost sleepers by half a span. The shared parameters are those of
    :class:`~turnout.design.track_base.TrackDesign`.

    Attributes:
        length: track length [m]; rounded to a whole number of sleeper spans.
        sleeper_length: [m] (not in the paper: a parameter).
    """

    length: float = 60.0
    sleeper_length: float = 2.6

    def __post_init__(self) -> None:
        super().__post_init__()
        self._require_positive("length", "sleeper_length")
        self._require_size(("length",), self.length, 2, self.sleeper_length)
        if self.n_sleepers < 2:
            raise InputError("length", self.length, "at least two sleeper spans")
        if self.sleeper_length <= self.rail_centre_distance:
            raise InputError(
                "sleeper_length",
                self.sleeper_length,
                f"longer than the rail centre distance {self.rail_centre_distance:.3f} m",
            )

    @property
    def n_sleepers(self) -> int:
        """Number of sleepers (= number of spans)."""
        return max(round(self.length / self.sleeper_spacing), 0)

    @property
    def rail_centre_distance(self) -> float:
        """Distance between the two rail centre lines [m]."""
        return self.gauge + self.rail_head_width
