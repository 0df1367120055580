"""The rail displacement per rail body figures: one line per run and body, on the caller's
axes, lateral drawn positive away from the track centreline."""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.figure import Figure

from turnout.errors import InputError
from turnout.plots.body_displacement import (
    bodies_within_reach,
    plot_body_displacement,
    plot_displacement_per_body,
)

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "results"))
from tiny_bodies import tiny_run


def test_one_line_per_run_and_body_on_the_callers_axes():
    runs = {"fe": tiny_run(), "corunning": tiny_run()}
    fig, ax = plt.subplots()
    try:
        returned = plot_body_displacement(runs, wheel="axle1_left", direction="y", ax=ax)
        assert returned is fig
        assert len(ax.lines) == 2 * 3  # two runs, three bodies
        switch = ax.lines[2].get_ydata()
        np.testing.assert_allclose(switch[2:], [0.4, 0.7, 0.4])  # mm, outwards
        labels = [t.get_text() for t in ax.get_legend().get_texts()]
        assert labels == ["front", "stock", "switch", "fe", "corunning"]
    finally:
        plt.close(fig)
    assert bodies_within_reach(runs, "axle1_left", (1.5, 3.0)) == [
        "straight_stock_rail", "curved_switch_rail",
    ]  # fmt: skip
    with pytest.raises(InputError, match="direction"):
        plot_body_displacement(runs, wheel="axle1_left", direction="x")


def test_a_run_without_bodies_draws_the_rail_under_the_wheel():
    old = tiny_run().drop_vars("rail_displacement_body")
    u = np.zeros((old.sizes["time"], 2, 2))
    u[:, 0, 0] = -0.3e-3
    old = old.assign(rail_displacement=(("time", "wheel", "direction"), u))
    figure = plot_body_displacement({"old": old}, wheel="axle1_left", direction="y")
    (line,) = figure.axes[0].lines
    np.testing.assert_allclose(line.get_ydata(), 0.3)  # the left wheel: −y is outwards


def test_the_panel_figure_has_both_wheels_and_directions():
    figure = plot_displacement_per_body({"fe": tiny_run()}, xlim=(-1.0, 3.0))
    assert isinstance(figure, Figure) and len(figure.axes) == 4
    left_vertical = figure.axes[0]
    assert len(left_vertical.lines) == 3 and left_vertical.yaxis_inverted()  # z down
    assert len(figure.axes[1].lines) == 1  # the right wheel: its front rail
