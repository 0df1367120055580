"""What every figure shares: an own Agg canvas and the atomic PNG save."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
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
