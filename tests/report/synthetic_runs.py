"""Synthetic runs through the turnout: datasets shaped like `turnout run`'s, with known peaks
(imported by the tests beside it)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import xarray as xr

WHEELS = tuple(f"axle{a}_{side}" for a in range(1, 5) for side in ("left", "right"))
OFFSETS_M = np.repeat([0.0, -2.5, -19.0, -21.5], 2)
BODIES = [
    "crossing_rail", "curved_stock_rail", "straight_closure_rail", "straight_stock_rail",
    "through_check_rail", "through_wing_rail", "straight_switch_rail", "curved_switch_rail",
]  # fmt: skip
SWITCH_RAILS = {"through": ("curved_stock_rail", "straight_switch_rail"),
                "diverging": ("straight_stock_rail", "curved_switch_rail")}  # fmt: skip
"""(stock rail, switch rail) the wheel crossing the nose meets from the toe to 12.9 m."""
SWITCH_STOCK_END_M = 12.9
SPEED_M_S = 160 / 3.6
RATE_HZ = 10_000.0
STATIC_N = 60e3
SPIKE = {"x_m": 47.2, "amplitude_N": 200e3, "sigma_s": 0.2e-3}
"""A short impact (P1-type): filtered at 100 Hz it all but vanishes."""
BUMP = {"x_m": 48.5, "amplitude_N": 60e3, "sigma_s": 8e-3}
"""A slow rise (P2-type, ~20 Hz wide): it passes the 100 Hz filter nearly unchanged."""
SWITCH = {"x_m": 6.8, "amplitude_N": 25e3, "sigma_s": 4e-3}


def _pulse(t: np.ndarray, x_front: np.ndarray, pulse: dict[str, float], scale: float) -> np.ndarray:
    t0 = np.interp(pulse["x_m"], x_front, t)
    return scale * pulse["amplitude_N"] * np.exp(-0.5 * ((t - t0) / pulse["sigma_s"]) ** 2)


def synthetic_run(
    formulation: str = "fe",
    *,
    route: str = "through",
    start_m: float = -1.0,
    end_m: float = 56.0,
    spike: float = 1.0,
    bump: float = 1.0,
    per_body: bool = True,
    switch_rel_y_m: float = 0.5e-3,
) -> xr.Dataset:
    """A run of the leading axle from ``start_m`` to ``end_m`` (model x) at 160 km/h sampled at
    10 kHz: Q = static + ``spike`` × SPIKE + ``bump`` × BUMP (+ SWITCH) on the wheel crossing
    the nose, static elsewhere. The right wheel's body slots change bodies as in the real
    runs: slot 0 stock rail to 12.9 m (the switch rail in slot 1 from the toe, 0 m), then
    closure → wing (46.0 m) → nose (46.9 m); slot 1 empty but for the switch rail and the wing
    from 46.9 m to 47.3 m; slot 0 of the left wheel the stock rail, slot 1 the check rail
    (42.75 m to 49.65 m). Each body's displacement is the wheel's ``rail_displacement`` but
    the switch rail's: 1.5 times that vertically and ``switch_rel_y_m`` × Q / static load
    further outwards (away from the track centreline) than the stock rail."""
    t = np.arange(0.0, (end_m - start_m) / SPEED_M_S, 1.0 / RATE_HZ)
    x_front = start_m + SPEED_M_S * t
    wheel_x = x_front[:, None] + OFFSETS_M[None, :]
    crossing = {"through": 1, "diverging": 0}[route]
    q = np.full((t.size, len(WHEELS)), STATIC_N)
    q[:, crossing] += _pulse(t, x_front, SPIKE, spike) + _pulse(t, x_front, BUMP, bump)
    q[:, crossing] += _pulse(t, x_front, SWITCH, 1.0)
    y = 0.1 * q
    u = np.stack([1e-5 * q / STATIC_N, 1e-3 * q / STATIC_N], axis=-1)
    tw = ("time", "wheel")
    ds = xr.Dataset(
        {
            "Q": (tw, q, {"units": "N"}),
            "Y": (tw, y, {"units": "N"}),
            "rail_displacement": ((*tw, "direction"), u, {"units": "m"}),
        },
        coords={
            "time": ("time", t, {"units": "s"}),
            "x_front": ("time", x_front),
            "wheel": ("wheel", list(WHEELS)),
            "wheel_x": (tw, wheel_x),
            "wheel_s": (tw, wheel_x),
            "direction": ("direction", ["y", "z"]),
        },
        attrs={"formulation": formulation, "route": route, "speed_kmh": 160.0},
    )
    if per_body:
        ds = _with_bodies(ds, crossing, route, switch_rel_y_m)
    return ds


def _with_bodies(ds: xr.Dataset, crossing: int, route: str, rel_y_m: float) -> xr.Dataset:
    body = np.full((ds.sizes["time"], len(WHEELS), 2), -1)
    x = ds["wheel_x"].values[:, crossing]
    index = BODIES.index
    body[:, :, 0] = index("straight_stock_rail")
    body[:, crossing, 0] = np.select(
        [x < 46.0, x < 46.9], [index("straight_closure_rail"), index("through_wing_rail")],
        index("crossing_rail"),
    )  # fmt: skip
    stock, switch = SWITCH_RAILS[route]
    at_switch = (x >= 0.0) & (x < SWITCH_STOCK_END_M)
    body[at_switch, crossing, 0] = index(stock)
    body[at_switch, crossing, 1] = index(switch)
    body[(x >= 46.9) & (x < 47.3), crossing, 1] = index("through_wing_rail")
    x_other = ds["wheel_x"].values[:, 1 - crossing]
    body[(x_other >= 42.75) & (x_other < 49.65), 1 - crossing, 1] = index("through_check_rail")
    share = np.where(body[..., 1] >= 0, 0.5, 1.0)  # two bodies touched: half on each
    q, y = ds["Q"].values, ds["Y"].values
    q_body = np.stack([share * q, np.where(body[..., 1] >= 0, (1 - share) * q, 0.0)], axis=-1)
    y_body = np.stack([share * y, np.where(body[..., 1] >= 0, (1 - share) * y, 0.0)], axis=-1)
    u = np.repeat(ds["rail_displacement"].values[:, :, None, :], 2, axis=2)
    on_switch = body == index(switch)
    sigma = (-1.0, 1.0)[crossing]
    u[..., 1] = np.where(on_switch, 1.5 * u[..., 1], u[..., 1])
    u[..., 0] += np.where(on_switch, sigma * rel_y_m * q[..., None] / STATIC_N, 0.0)
    u[body < 0] = np.nan
    slot = ("time", "wheel", "body_slot")
    ds = ds.assign(Q_body=(slot, q_body), Y_body=(slot, y_body), body=(slot, body))
    ds = ds.assign(rail_displacement_body=((*slot, "direction"), u))
    ds = ds.assign_coords(body_slot=("body_slot", ["primary", "second"]))
    ds.attrs["rail_bodies"] = json.dumps(BODIES)
    return ds


def summary(
    ds: xr.Dataset, label: str, path: Path, cutoff_hz: float | None = None,
    static_correction: bool = False, cost: float = 10.0,
) -> dict:  # fmt: skip
    """Write ``ds`` to ``path`` and give the summary `run_task` would (``cost`` its CPU s
    per simulated s)."""
    ds.to_netcdf(path, engine="h5netcdf")
    return {
        "label": label, "route": ds.attrs["route"], "formulation": ds.attrs["formulation"],
        "cutoff_hz": cutoff_hz, "static_correction": static_correction, "output": str(path),
        "complete": True, "cpu_s": 12.5, "cpu_s_per_simulated_s": cost,
        "track_dofs": "1234 FE dofs", "wall_s": 13.0,
    }  # fmt: skip
