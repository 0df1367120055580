"""The displacement of each rail body under a wheel, grouped by body whatever slot carried it,
lateral positive away from the track centreline; the switch rail relative to the stock rail."""

from __future__ import annotations

import numpy as np
import pytest
from tiny_bodies import tiny_run

from turnout.errors import InputError
from turnout.results.body_displacement import (
    displacement_per_body,
    has_body_displacement,
    outward_sign,
    switch_stock_displacement,
)


def test_each_body_its_own_curve_lateral_positive_outwards():
    ds = tiny_run()
    lateral = displacement_per_body(ds, "axle1_left", "y")
    assert list(lateral) == ["front_left_rail", "straight_stock_rail", "curved_switch_rail"]
    np.testing.assert_allclose(lateral["front_left_rail"], [0.1e-3, *[np.nan] * 4])
    np.testing.assert_allclose(lateral["straight_stock_rail"], [np.nan, *[0.1e-3] * 4])
    np.testing.assert_allclose(
        lateral["curved_switch_rail"], [np.nan, np.nan, 0.4e-3, 0.7e-3, 0.4e-3]
    )
    # the right wheel: y right is already away from the centreline
    right = displacement_per_body(ds, "axle1_right", "y")
    np.testing.assert_allclose(right["front_right_rail"], 0.2e-3)
    vertical = displacement_per_body(ds, "axle1_left", "z")
    np.testing.assert_allclose(vertical["curved_switch_rail"][2:], 1.2e-3)
    assert outward_sign("axle3_left") == -1.0 and outward_sign("axle3_right") == 1.0
    with pytest.raises(InputError, match="direction"):
        displacement_per_body(ds, "axle1_left", "x")


def test_switch_rail_relative_to_the_stock_rail():
    ds = tiny_run()
    found = switch_stock_displacement(ds, "axle1_left")
    assert found is not None
    assert (found.switch_rail, found.stock_rail) == ("curved_switch_rail", "straight_stock_rail")
    assert found.max_lateral_m == pytest.approx(0.6e-3)  # outwards, towards the stock rail
    assert found.max_lateral_x_m == pytest.approx(2.0)
    assert found.max_abs_vertical_m == pytest.approx(0.2e-3)
    assert found.x_range_m == pytest.approx((1.0, 3.0))
    assert found.to_dict()["x_range_m"] == pytest.approx([1.0, 3.0])
    # within a span that leaves out the fourth sample
    assert switch_stock_displacement(ds, "axle1_left", (0.0, 1.5)).max_lateral_m == (
        pytest.approx(0.3e-3)
    )
    assert switch_stock_displacement(ds, "axle1_right") is None  # no switch rail there


def test_a_run_without_the_bodies_displacements_has_none():
    ds = tiny_run().drop_vars("rail_displacement_body")
    assert not has_body_displacement(ds)
    assert displacement_per_body(ds, "axle1_left", "z") == {}
    assert switch_stock_displacement(ds, "axle1_left") is None
