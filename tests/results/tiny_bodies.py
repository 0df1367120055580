"""A tiny run with per-body rail displacements (imported by the tests of the results and the
plots)."""

from __future__ import annotations

import json

import numpy as np
import xarray as xr

NAMES = ["front_left_rail", "straight_stock_rail", "curved_switch_rail", "front_right_rail"]
FRONT_L, STOCK, SWITCH, FRONT_R = range(4)


def tiny_run() -> xr.Dataset:
    """Five samples; the left wheel on its front rail, then the stock rail (slot 0) with the
    switch rail (slot 1) from the third sample; the right wheel on its front rail throughout.
    Displacements (y right, z down) in mm: the stock rail −0.1 lateral (outwards on the
    left), the switch rail −0.4 (further outwards) and −0.7 at the fourth sample."""
    n = 5
    wheels = ["axle1_left", "axle1_right"]
    body = np.full((n, 2, 2), -1)
    body[:, 0, 0] = [FRONT_L, STOCK, STOCK, STOCK, STOCK]
    body[2:, 0, 1] = SWITCH
    body[:, 1, 0] = FRONT_R
    u = np.full((n, 2, 2, 2), np.nan)
    u[:, :, 0, :] = [-0.1e-3, 1.0e-3]
    u[2:, 0, 1, :] = [-0.4e-3, 1.2e-3]
    u[3, 0, 1, 0] = -0.7e-3
    u[:, 1, 0, :] = [0.2e-3, 0.9e-3]
    x = np.linspace(-1.0, 3.0, n)
    tw, slot = ("time", "wheel"), ("time", "wheel", "body_slot")
    return xr.Dataset(
        {
            "body": (slot, body),
            "rail_displacement_body": ((*slot, "direction"), u),
        },
        coords={
            "time": np.arange(n) * 1e-3,
            "wheel": wheels,
            "wheel_x": (tw, np.stack([x, x], axis=1)),
            "body_slot": ["primary", "second"],
            "direction": ["y", "z"],
        },
        attrs={"rail_bodies": json.dumps(NAMES)},
    )
