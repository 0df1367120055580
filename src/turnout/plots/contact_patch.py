"""The contact patch of one wheel: the Kik–Piotrowski outlines beside the Hertz ellipse."""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from turnout.contact.kik_piotrowski import KikPiotrowskiContact
from turnout.plots._common import axes_of


def plot_contact_patch(
    kp: KikPiotrowskiContact,
    hertz: tuple[float, float, float] | None = None,
    *,
    ax: Axes | None = None,
    title: str | None = None,
) -> Figure:
    """Outline x = ±x_l(y) [mm] of each Kik–Piotrowski patch (lateral y [mm] in the
    separation's frame), and the Hertz ellipse ``hertz`` = (a, b, y centre) [m] at the same load
    dashed; on ``ax`` (else a new figure); returns the figure."""
    figure, axes = axes_of(ax, (6.0, 4.5))
    for i, patch in enumerate(kp.patches):
        y = np.concatenate(([patch.y_left], patch.y, [patch.y_right])) * 1e3
        x = np.concatenate(([0.0], patch.x_l, [0.0])) * 1e3
        label = (
            f"Kik–Piotrowski {i + 1}: {patch.load / 1e3:.1f} kN, {patch.area * 1e6:.1f} mm², "
            f"p_max {patch.pmax / 1e6:.0f} MPa"
        )
        (line,) = axes.plot(y, x, label=label)
        axes.plot(y, -x, color=line.get_color())
    if hertz is not None:
        a, b, centre = hertz
        t = np.linspace(0.0, 2.0 * np.pi, 181)
        axes.plot(
            (centre + b * np.cos(t)) * 1e3, a * np.sin(t) * 1e3, "k--",
            label=f"Hertz: {np.pi * a * b * 1e6:.1f} mm²",
        )  # fmt: skip
    axes.set_aspect("equal", adjustable="datalim")
    axes.set_xlabel("lateral position on the rail y [mm]")
    axes.set_ylabel("longitudinal x [mm]")
    axes.grid(True, alpha=0.3)
    axes.legend(fontsize="small")
    axes.set_title(title or f"contact patch, approach {kp.approach * 1e6:.1f} µm")
    return figure


__all__ = ["plot_contact_patch"]
