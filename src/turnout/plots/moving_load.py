"""Rail displacement under each wheel of a moving-load run, against the wheel's position."""

from __future__ import annotations

from matplotlib.figure import Figure

from turnout.plots._common import figure_of
from turnout.track.moving_load import MovingLoadRun


def plot_moving_load(run: MovingLoadRun, *, fig: Figure | None = None, title: str = "") -> Figure:
    """Vertical (top) and lateral (bottom) rail displacement [mm] under each wheel, on ``fig``
    (else a new figure); returns the figure."""
    figure = figure_of(fig, (8.0, 6.0))
    vertical, lateral = figure.subplots(2, 1, sharex=True)
    n_wheels = run.displacement_m.shape[1]
    for wheel in range(n_wheels):
        axle, side = divmod(wheel, 2)
        x = run.leading_x_m - run.axle_offsets_m[axle]
        label = f"axle {axle + 1} {'left' if side == 0 else 'right'}"
        style = "-" if side == 0 else "--"
        vertical.plot(x, 1e3 * run.displacement_m[:, wheel, 1], style, label=label, lw=1.0)
        lateral.plot(x, 1e3 * run.displacement_m[:, wheel, 0], style, lw=1.0)
    vertical.set_ylabel("vertical rail displacement [mm]\n(z down)")
    lateral.set_ylabel("lateral rail displacement [mm]")
    lateral.set_xlabel("wheel position along the track [m]")
    vertical.invert_yaxis()  # downward deflection drawn downwards
    vertical.legend(fontsize=7, ncol=2)
    for axes in (vertical, lateral):
        axes.grid(alpha=0.3)
    vertical.set_title(title or "rail displacement under the wheels")
    return figure
