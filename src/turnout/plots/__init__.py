"""Figures stage: one function per figure kind, each returning its matplotlib Figure.

A function draws on the axes (``ax=``) or the figure (``fig=``, for figures of several axes)
it is given, else on a new figure of its own Agg canvas (no pyplot state, no global backend
switch: they work headless). Writing a PNG is the caller's choice: :func:`save_png` writes one
atomically (and clears the figure).

>>> from turnout.plots import plot_stiffness, save_png  # doctest: +SKIP
>>> save_png(plot_stiffness(stiffness), "stiffness.png")  # doctest: +SKIP
"""

from turnout.plots._common import save_png
from turnout.plots.receptance import plot_receptance
from turnout.plots.stiffness import plot_stiffness

__all__ = ["plot_receptance", "plot_stiffness", "save_png"]
