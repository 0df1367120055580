"""Co-running tuning error along a route: point and transfer terms of the section's receptance."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from turnout.plots._common import figure_of
from turnout.track.corunning_section_tuning import SectionError

SLOT_NAMES = ("left 1", "left 2", "right 1", "right 2")
"""The section's rail slots: two per wheel (the wheel's first and second rail body)."""


def plot_section_tuning(
    error: SectionError,
    *,
    fig: Figure | None = None,
    title: str | None = None,
    coupled_above: float = 0.2,
) -> Figure:
    """The co-running section's tuning error along the route (left wheel's x [m]): per
    direction (columns y, z), the RMS amplitude error of each slot's point receptance [dB]
    (top) and the RMS error of the transfer terms between slots as a fraction of the point
    receptances (bottom), drawn for the pairs whose FE transfer ratio at the band's lowest
    frequency exceeds ``coupled_above`` (stock–switch, wing–nose, left–right laterally), with
    that FE ratio dotted. On ``fig`` (else a new one); returns the figure."""
    figure = figure_of(fig, (11.0, 6.0))
    axes = figure.subplots(2, 2, sharex=True, squeeze=False)
    x = error.x
    for d, name in enumerate(("lateral", "vertical")):
        top, bottom = axes[0, d], axes[1, d]
        for s in range(4):
            values = error.point_rms_db[:, d, s]
            if np.any(np.isfinite(values)):
                top.plot(x, values, lw=1.0, label=SLOT_NAMES[s])
        top.set_ylabel("point term RMS error [dB]")
        top.set_title(f"{name}: point receptance over {error.band_hz[0]:g}–{error.band_hz[1]:g} Hz")
        for s in range(4):
            for t in range(s + 1, 4):
                coupling = error.transfer_fe[:, d, s, t]
                if not np.any(coupling > coupled_above):
                    continue
                line = bottom.plot(
                    x, 100 * error.transfer_rms[:, d, s, t], lw=1.0,
                    label=f"{SLOT_NAMES[s]} – {SLOT_NAMES[t]}",
                )[0]  # fmt: skip
                bottom.plot(x, 100 * coupling, ls=":", lw=0.8, color=line.get_color())
        bottom.set_ylabel("transfer term RMS error [% of point]")
        bottom.set_xlabel("position of the wheelset x [m]")
        bottom.set_title(f"{name}: transfer terms (dotted: FE transfer ratio at the lowest f)")
        for ax in (top, bottom):
            ax.grid(True, alpha=0.3)
            ax.set_ylim(bottom=0.0)
            if ax.get_legend_handles_labels()[0]:
                ax.legend(fontsize="x-small", ncol=2)
    figure.suptitle(title or "co-running section: tuning error against the FE model")
    return figure
