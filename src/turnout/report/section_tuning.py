"""The co-running section's tuning error in the report: per route, the figure of
:func:`~turnout.plots.section_tuning.plot_section_tuning` and one line per direction of
:meth:`~turnout.track.corunning_section_tuning.SectionError.summary`, over the tuning band
(20 Hz–2 kHz) and over 20 Hz–1 kHz (the issue's band).

The table comes from the cache: the run's own tuning (:data:`TUNING_OPTIONS`, the run's
defaults) is found there after a co-running run; otherwise it is tuned again (~35 s on the
turnout). A table that cannot be had is warned about and skipped: the report goes on.
"""

from __future__ import annotations

import html
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from turnout.plots._common import save_png
from turnout.plots.section_tuning import plot_section_tuning
from turnout.simulation.case import Case
from turnout.track.corunning_section_tuning import SectionError, SectionTable

TUNING_OPTIONS: Mapping[str, Any] = {
    "fmin_hz": 20.0, "fmax_hz": 2000.0, "n_frequencies": 60, "zones": False,
}  # fmt: skip
"""The options of :func:`~turnout.track.corunning_section_tuning.cached_section_tuning` a
co-running run tunes with by default (so its cached table is found)."""
NARROW_BAND_HZ = (20.0, 1000.0)
"""The band of the issue's fit-error report [Hz]."""


@dataclass(frozen=True)
class SectionTuning:
    """A route's tuning error over the table's band (``error``) and over
    :data:`NARROW_BAND_HZ` (``narrow``)."""

    error: SectionError
    narrow: SectionError


def section_table(case: Case) -> SectionTable:
    """The tuned section table of ``case``'s co-running run (from the cache where tuned)."""
    from turnout.model import load_model
    from turnout.simulation.run import section_slots
    from turnout.track.corunning_section_tuning import cached_section_tuning

    model = load_model(case.model, case.model_set)
    return cached_section_tuning(model, section_slots(case), **TUNING_OPTIONS)


def section_tunings(cases: Mapping[str, Case]) -> dict[str, SectionTuning]:
    """Route → :class:`SectionTuning` of each co-running run's case (route → case); a route
    whose table cannot be had (any error) is warned about and left out."""
    out = {}
    for route, case in cases.items():
        try:
            table = section_table(case)
            out[route] = SectionTuning(table.error(), table.error(band_hz=NARROW_BAND_HZ))
        except Exception as error:
            warnings.warn(
                f"co-running tuning error of the {route} route left out of the report: "
                f"{type(error).__name__}: {error}",
                RuntimeWarning,
                stacklevel=2,
            )
    return out


def tuning_figure(route: str, tuning: SectionTuning, out: Path) -> tuple[str, str]:
    """The tuning error figure of ``route`` over the table's band, written as
    ``<route>_corunning_tuning.png``."""
    lo, hi = tuning.error.band_hz
    caption = (
        f"{route} route: co-running section's tuning error against the FE receptance matrix, "
        f"point and transfer terms, {lo:g}–{hi:g} Hz"
    )
    figure = plot_section_tuning(tuning.error, title=caption)
    name = f"{route}_corunning_tuning.png"
    save_png(figure, out / name)
    return caption, name


def tuning_html(tunings: Mapping[str, SectionTuning]) -> str:
    """Per route and band, one line per direction of :meth:`SectionError.summary`."""
    if not tunings:
        return ""
    items = []
    for route, tuning in tunings.items():
        for error in (tuning.error, tuning.narrow):
            lo, hi = error.band_hz
            for line in error.summary().splitlines():
                items.append(f"<li>{html.escape(f'{route}, {lo:g}–{hi:g} Hz, {line}')}</li>")
    return (
        "<h3>Co-running section: tuning error against the FE model</h3>\n"
        "<p>Point terms: RMS over the band of the amplitude error of each slot's point "
        "receptance; transfer terms: RMS error of the transfer receptances between slots "
        "relative to the point receptances; static: the section's static point compliance "
        "against the FE one.</p>\n<ul>\n" + "\n".join(items) + "\n</ul>"
    )
