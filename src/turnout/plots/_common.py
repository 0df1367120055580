"""What every figure shares: an own Agg canvas, the caller's axes or figure where given, and
the atomic PNG save."""

from __future__ import annotations

from pathlib import Path
from typing import Any, cast

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backend_bases import FigureCanvasBase
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from turnout.atomic import atomic_output

DPI = 150
"""Resolution of every PNG written [dots per inch]."""


def new_figure(figsize: tuple[float, float], **kwargs: Any) -> Figure:
    """A figure on its own Agg canvas: no pyplot state, the user's backend untouched."""
    kwargs.setdefault("layout", "constrained")
    figure = Figure(figsize=figsize, **kwargs)
    FigureCanvasAgg(figure)
    return figure


def _drawable(figure: Figure) -> Figure:
    """``figure`` with a canvas that renders (a bare ``Figure()`` gets an Agg canvas; a pyplot
    figure keeps its own)."""
    if type(figure.canvas) is FigureCanvasBase:
        FigureCanvasAgg(figure)
    return figure


def figure_of(fig: Figure | None, figsize: tuple[float, float]) -> Figure:
    """The caller's figure (drawn on as it is), or a new one of ``figsize`` [in]."""
    return new_figure(figsize) if fig is None else _drawable(fig)


def axes_of(ax: Axes | None, figsize: tuple[float, float]) -> tuple[Figure, Axes]:
    """The caller's axes and their figure, or a new figure of ``figsize`` [in] with one axes."""
    if ax is None:
        figure = new_figure(figsize)
        return figure, figure.subplots()
    return _drawable(cast(Figure, ax.figure.figure)), ax  # a sub-figure's root figure


def save_png(figure: Figure, path: str | Path, *, dpi: float = DPI) -> Path:
    """Write ``figure`` to ``path`` as PNG atomically and clear it (also on failure)."""
    target = Path(path)
    try:
        with atomic_output(target) as temporary:
            # the temporary name ends in .tmp, so the format cannot come from the suffix
            figure.savefig(temporary, format="png", dpi=dpi)
    finally:
        figure.clear()
    return target


def within(x: np.ndarray, xlim: tuple[float, float] | None) -> tuple[np.ndarray, np.ndarray]:
    """The positions inside ``xlim`` and their mask: the axes scale to the panel drawn."""
    keep = np.ones(x.shape, dtype=bool) if xlim is None else (x >= xlim[0]) & (x <= xlim[1])
    return x[keep], keep
