"""Receptance figure: amplitude and phase of point receptances against frequency (Figs 5–6)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import xarray as xr
from matplotlib.figure import Figure

from turnout.analysis.receptance import Receptance
from turnout.errors import InputError
from turnout.plots._common import figure_of
from turnout.results.netcdf import receptance_from_dataset

XSCALES = ("linear", "log")


def plot_receptance(
    data: xr.Dataset | Receptance,
    *,
    fig: Figure | None = None,
    title: str | None = None,
    points: Sequence[str] | None = None,
    xscale: str = "linear",
) -> Figure:
    """Two stacked axes, amplitude [m/N] (log) over phase [deg], against frequency [Hz].

    One line per point receptance (response = load) of ``points`` (labels; default all). The
    frequency axis runs linearly from 0 to the highest frequency as in the paper's Figs 5–6,
    or logarithmically with ``xscale="log"``. Draws on ``fig`` (else a new figure); returns
    the figure.
    """
    if xscale not in XSCALES:
        raise InputError("xscale", xscale, "'linear' or 'log'")
    rec = receptance_from_dataset(data) if isinstance(data, xr.Dataset) else data
    labels = [label for label in rec.load_labels if label in rec.response_labels]
    if points is not None:
        unknown = [p for p in points if p not in labels]
        if unknown:
            raise InputError("points", unknown[0], "one of " + ", ".join(labels))
        labels = list(points)
    f = rec.frequency_hz
    figure = figure_of(fig, (7.0, 6.0))
    amplitude_axes, phase_axes = figure.subplots(2, 1, sharex=True)
    phases = []
    for label in labels:
        value = rec.values[:, rec.response_labels.index(label), rec.load_labels.index(label)]
        phase = np.degrees(np.angle(value))
        phases.append(phase)
        amplitude_axes.plot(f, np.abs(value), label=label)
        phase_axes.plot(f, phase, label=label)
    amplitude_axes.set_yscale("log")
    amplitude_axes.set_ylabel("receptance amplitude [m/N]")
    amplitude_axes.grid(True, which="both", alpha=0.3)
    amplitude_axes.legend(fontsize="small")
    phase_axes.set_ylabel("phase [deg]")
    phase_axes.set_xlabel("frequency [Hz]")
    phase_axes.grid(True, alpha=0.3)
    lowest = min((float(p.min()) for p in phases), default=-180.0)
    highest = max((float(p.max()) for p in phases), default=0.0)
    if lowest >= -180.5 and highest <= 0.5:  # a passive point receptance lags by 0..180°
        phase_axes.set_ylim(-180.0, 0.0)
        phase_axes.set_yticks([-180, -135, -90, -45, 0])
    phase_axes.set_xscale(xscale)
    if xscale == "linear":
        phase_axes.set_xlim(0.0, float(f.max()))
    else:
        phase_axes.set_xlim(float(f.min()), float(f.max()))
    if title:
        amplitude_axes.set_title(title)
    return figure
