"""Forces per rail body: grouped by the body's name whatever slot carried it; the figures."""

from __future__ import annotations

import json

import matplotlib.image
import matplotlib.pyplot as plt
import numpy as np
import pytest
import xarray as xr
from matplotlib.figure import Figure

from turnout.errors import InputError
from turnout.plots import save_png
from turnout.plots._scale import off_scale, robust_limits
from turnout.plots.body_forces import (
    _bodies_drawn,
    forces_per_body,
    plot_forces_per_body,
    short_body_name,
    short_body_names,
)
from turnout.plots.forces import plot_wheel_force

NAMES = ["crossing_rail", "front_right_rail", "through_wing_rail"]
NOSE, FRONT, WING = 0, 1, 2


def tiny_run(n: int = 6) -> xr.Dataset:
    """Six steps of the right wheel: slot 0 front → wing → nose, slot 1 empty but the wing
    (steps 3, 4); the left wheel on the front rail only."""
    wheels = ["axle1_left", "axle1_right"]
    body = np.full((n, 2, 2), -1)
    body[:, 0, 0] = FRONT
    body[:, 1, 0] = [FRONT, FRONT, WING, NOSE, NOSE, NOSE]
    body[:, 1, 1] = [-1, -1, -1, WING, WING, -1]
    q_body = np.zeros((n, 2, 2))
    q_body[:, :, 0] = 10.0 * np.arange(1, n + 1)[:, None]
    q_body[:, 1, 1] = [0, 0, 0, 5.0, 7.0, 0]
    x = np.linspace(46.0, 47.0, n)
    return xr.Dataset(
        {
            "Q": (("time", "wheel"), q_body.sum(axis=2)),
            "Y": (("time", "wheel"), 0.1 * q_body.sum(axis=2)),
            "Q_body": (("time", "wheel", "body_slot"), q_body),
            "Y_body": (("time", "wheel", "body_slot"), 0.1 * q_body),
            "body": (("time", "wheel", "body_slot"), body),
        },
        coords={
            "time": np.arange(n) * 1e-3,
            "wheel": wheels,
            "wheel_x": (("time", "wheel"), np.stack([x, x], axis=1)),
        },
        attrs={"rail_bodies": json.dumps(NAMES)},
    )


def test_forces_are_grouped_by_body_name_not_slot():
    per_body = forces_per_body(tiny_run(), "axle1_right")
    assert list(per_body) == ["front_right_rail", "through_wing_rail", "crossing_rail"]
    nan = np.nan
    # the wing: slot 0 at step 2, then slot 1 at steps 3 and 4 (one curve)
    np.testing.assert_array_equal(per_body["through_wing_rail"], [nan, nan, 30, 5, 7, nan])
    np.testing.assert_array_equal(per_body["front_right_rail"], [10, 20, nan, nan, nan, nan])
    np.testing.assert_array_equal(per_body["crossing_rail"], [nan, nan, nan, 40, 50, 60])
    y = forces_per_body(tiny_run(), "axle1_right", "Y")
    np.testing.assert_allclose(y["through_wing_rail"], [nan, nan, 3, 0.5, 0.7, nan])
    assert list(forces_per_body(tiny_run(), "axle1_left")) == ["front_right_rail"]
    assert forces_per_body(tiny_run().drop_vars(["Q_body", "body"]), "axle1_right") == {}


def test_short_body_names():
    assert [short_body_name(n) for n in NAMES] == ["nose", "front", "wing"]
    assert short_body_name("diverging_check_rail") == "check"
    assert short_body_name("straight_switch_rail") == "switch"
    assert short_body_name("through_rail_behind") == "rail behind"
    assert short_body_name("odd_piece") == "odd piece"
    names = ["straight_stock_rail", "curved_stock_rail", "curved_switch_rail"]
    assert short_body_names(names) == {
        "straight_stock_rail": "straight stock", "curved_stock_rail": "curved stock",
        "curved_switch_rail": "switch",
    }  # fmt: skip


def test_robust_limits_leave_off_a_spike_only():
    bulk = 50 + 10 * np.sin(np.linspace(0, 20, 5000))
    assert robust_limits([bulk]) is None
    assert robust_limits([np.r_[bulk, 3 * bulk[:50]]]) is None  # a peak that lasts stays
    spiky = bulk.copy()
    spiky[100] = 900.0
    bottom, top = robust_limits([spiky])
    assert 60 < top < 100 and bottom < 40
    x = np.arange(spiky.size) * 0.01
    assert off_scale([("fe", x, spiky)], (bottom, top), "kN") == ["↑ fe: 900 kN at x = 1.00 m"]
    assert robust_limits([np.full(3, np.nan)]) is None


def test_the_figures_are_written_and_closed(tmp_path):
    open_before = plt.get_fignums()
    runs = {"fe": tiny_run(), "plain": tiny_run().drop_vars(["Q_body", "Y_body", "body"])}
    figure = plot_forces_per_body(runs, xlim=(46.0, 47.0), title="t")
    path = save_png(figure, tmp_path / "f.png")
    assert matplotlib.image.imread(path).shape[:2] == (1125, 1650)
    figure = plot_wheel_force(runs, wheel="axle1_right", reference=("ref", tiny_run()))
    path = save_png(figure, tmp_path / "q.png")
    assert matplotlib.image.imread(path).shape[:2] == (675, 1275)
    assert plt.get_fignums() == open_before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.png", "q.png"]


def test_the_force_figures_draw_on_the_axes_or_figure_given():
    figure = Figure()
    axes = figure.subplots(1, 2)
    assert plot_wheel_force(tiny_run(), wheel="axle1_right", ax=axes[1], variable="Y") is figure
    assert axes[1].get_lines() and not axes[0].get_lines()
    assert axes[1].get_ylabel().startswith("Y")
    other = Figure()
    assert plot_forces_per_body({"fe": tiny_run()}, fig=other) is other
    assert len(other.axes) == 4
    with pytest.raises(InputError, match="wheel"):
        plot_wheel_force(tiny_run(), wheel="axle9_left")
    with pytest.raises(InputError, match="variable"):
        plot_wheel_force(tiny_run(), wheel="axle1_left", variable="N")


@pytest.mark.parametrize("wheel", ["axle1_left", "axle1_right"])
def test_a_body_never_touched_in_the_window_is_not_drawn(tmp_path, wheel):
    # only x in [46.0, 46.3] m: both wheels are on the front rail there
    assert _bodies_drawn({"fe": tiny_run()}, wheel, (46.0, 46.3)) == ["front_right_rail"]
