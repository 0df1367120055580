"""Each track formulation's own receptance at rail points, and its difference to the FE model's.

:func:`formulation_receptance` asks a formulation for its frequency response at the points
(:meth:`~turnout.track.base.TrackFormulation.frequency_response`: the modal models' modal
sums, the co-running track's tuned layers, the FE model's direct solve for ``fe``), in the form
of the FE receptance (:class:`~turnout.analysis.receptance.Receptance`); :func:`rms_db_difference`
measures how far two amplitude curves lie apart (the paper's Figs 5-6 in one number).

>>> from turnout.analysis.points import node_point                      # doctest: +SKIP
>>> point = node_point(model, "crossing", "z")                          # doctest: +SKIP
>>> modal = formulation_receptance(model, [point], f, "modal-complex")  # doctest: +SKIP
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from turnout.analysis.points import RailPoint
from turnout.analysis.receptance import Receptance
from turnout.errors import InputError
from turnout.fe.assembly import SystemMatrices
from turnout.fe.model import FEModel
from turnout.track.base import ContactPoints
from turnout.track.options import FormulationOptions
from turnout.track.registry import build_formulation, frequency_formulations, options_for

TUNING_HALF_WIDTH_M = 0.3
"""Co-running is tuned at each point and this far [m] either side of it (half a span)."""


def formulation_receptance(
    model: FEModel,
    points: Sequence[RailPoint],
    frequency_hz: NDArray[np.float64],
    formulation: str,
    options: FormulationOptions | Mapping[str, Any] | None = None,
    *,
    matrices: SystemMatrices | None = None,
) -> Receptance:
    """The receptance [m/N] between ``points`` from ``formulation``'s own frequency response,
    with its ``options`` (typed or by name: ``{"modal_cutoff_hz": 750}``); co-running is tuned
    at the points (and half a span either side) unless the options say where."""
    names = frequency_formulations()
    if formulation not in names:
        raise InputError("formulation", formulation, "one of " + ", ".join(names))
    if not points:
        raise InputError("points", list(points), "at least one rail point")
    at: dict[str, list[float]] = {}
    for p in points:
        at.setdefault(p.rail, []).extend(
            (p.x_m - TUNING_HALF_WIDTH_M, p.x_m, p.x_m + TUNING_HALF_WIDTH_M)
        )
    positions = {rail: np.unique(x) for rail, x in sorted(at.items())}
    typed = options_for(formulation, options).for_points().along(sorted(at), positions)
    track = build_formulation(formulation, model, 1e-5, typed, matrices=matrices)
    try:
        contact = ContactPoints(tuple(p.rail for p in points), np.array([p.x_m for p in points]))
        full = track.frequency_response(contact, np.asarray(frequency_hz, dtype=float))
    finally:
        track.close()
    rows = np.array([2 * i + (0 if p.direction == "y" else 1) for i, p in enumerate(points)])
    labels = tuple(p.label for p in points)
    return Receptance(
        frequency_hz=np.asarray(frequency_hz, dtype=float),
        values=full[:, rows][:, :, rows],
        response_labels=labels,
        load_labels=labels,
    )


def rms_db_difference(curve: NDArray[Any], reference: NDArray[Any]) -> float:
    """RMS over the frequencies of the difference of two receptance amplitudes [dB]:
    √mean((20 log₁₀ |curve| − 20 log₁₀ |reference|)²)."""
    a, b = np.abs(np.asarray(curve)), np.abs(np.asarray(reference))
    if a.shape != b.shape or a.size == 0:
        raise InputError("curve", a.shape, f"as many values as the reference ({b.shape})")
    return float(np.sqrt(np.mean((np.log10(a) - np.log10(b)) ** 2)) * 20.0)
