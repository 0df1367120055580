"""The modal damping ratio against frequency (the paper's Figure 4)."""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from turnout.plots._common import axes_of
from turnout.track.damping import ModalDampingLaw


def plot_damping_law(
    law: ModalDampingLaw,
    *,
    ax: Axes | None = None,
    fmax_hz: float = 2000.0,
    modes_hz: np.ndarray | None = None,
) -> Figure:
    """ζ(f) on a logarithmic ζ axis, with the retained modes' ratios as dots if given, on
    ``ax`` (else a new figure); returns the figure."""
    figure, axes = axes_of(ax, (6.0, 3.5))
    f = np.linspace(1.0, fmax_hz, 800)
    axes.semilogy(f, law(f), lw=1.5, label="damping law")
    if modes_hz is not None:
        modes_hz = np.asarray(modes_hz)
        axes.semilogy(modes_hz, law(modes_hz), ".", ms=2, label="modes")
        axes.legend()
    axes.set_xlabel("frequency [Hz]")
    axes.set_ylabel("modal damping ratio ζ [-]")
    axes.set_xlim(0.0, fmax_hz)
    axes.grid(alpha=0.3, which="both")
    axes.set_title("modal damping law (the paper's Figure 4)")
    return figure
