"""A coupled run as an xarray Dataset: wheel–rail forces, contact, rail and vehicle motion.

Dims: ``time`` (recorded steps), ``wheel`` (axle1_left, axle1_right, … axle4_right),
``contact`` (tread, flange: the two contact candidates of a wheel), ``creepage`` (xi_x, xi_y,
spin), ``direction`` (y, z) and ``dof`` (the vehicle's 35 dofs). Coordinates on time: the
leading axle's arc length ``x_front`` [m] along the route from the switch toe; per wheel its
arc length ``wheel_s`` and model abscissa ``wheel_x`` [m] (they differ on the diverging route's
curve) and the rail body carrying it. Units in each variable's ``units`` attribute, signs in
``description``.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any

import numpy as np
import xarray as xr

from turnout.simulation.case import Case
from turnout.simulation.engine import Record
from turnout.track.base import TrackDofs
from turnout.vehicle import dof_names

WHEELS = tuple(f"axle{a}_{side}" for a in range(1, 5) for side in ("left", "right"))


def simulation_dataset(
    record: Record, case: Case, axle_offsets: np.ndarray, extra: dict[str, Any] | None = None
) -> xr.Dataset:
    """The :class:`~turnout.simulation.engine.Record` of a run of ``case`` as a Dataset."""
    t = np.asarray(record.time_s, dtype=float)
    x_front = np.asarray(record.x_front_m, dtype=float)
    offsets = np.repeat(np.asarray(axle_offsets, dtype=float), 2)
    wheel_s = x_front[:, None] + offsets[None, :]
    names = list(record.names)

    def var(data: Any, dims: tuple[str, ...], units: str, description: str) -> xr.Variable:
        return xr.Variable(dims, np.asarray(data), {"units": units, "description": description})

    tw = ("time", "wheel")
    slot = (*tw, "body_slot")
    ds = xr.Dataset(
        {
            "Q": var(record.Q, tw, "N", "vertical wheel-rail force on the rail, + downwards"),
            "Y": var(record.Y, tw, "N", "lateral wheel-rail force on the rail, + outwards"),
            "normal_force": var(
                record.normal, (*tw, "contact"), "N", "normal force of each contact"
            ),
            "contact_y": var(
                record.contact_y, (*tw, "contact"), "m", "contact point, lateral, track axes"
            ),
            "creepages": var(
                record.creepage,
                (*tw, "contact", "creepage"),
                "1, 1, 1/m",
                "Kalker creepages of each contact (xi_x, xi_y, spin)",
            ),
            "rail_displacement": var(
                record.rail_u,
                (*tw, "direction"),
                "m",
                "rail displacement under the wheel (y right, z down)",
            ),
            "vehicle_q": var(
                record.q, ("time", "dof"), "m or rad", "vehicle displacements in track frames"
            ),
            "rail_body": var(
                record.body,
                tw,
                "1",
                "index into the attribute rail_bodies of the wheel's primary rail",
            ),
            "Q_body": var(record.pair_Q, slot, "N", "Q on each rail body touched, + downwards"),
            "Y_body": var(record.pair_Y, slot, "N", "Y on each rail body touched, + outwards"),
            "body": var(
                np.asarray(record.pair_body).reshape(-1, len(WHEELS), 2),
                slot,
                "1",
                "index into the attribute rail_bodies of each body within the wheel's reach "
                "(-1: none)",
            ),
            "rail_displacement_body": var(
                _per_body(record),
                (*slot, "direction"),
                "m",
                "displacement of each rail body within the wheel's reach at its x, touched or "
                "not (y right, z down; NaN where the slot is empty)",
            ),
        },
        coords={
            "time": ("time", t, {"units": "s"}),
            "x_front": ("time", x_front, {"units": "m", "description": "leading axle"}),
            "wheel": ("wheel", list(WHEELS)),
            "wheel_x": (tw, record.wheel_x, {"units": "m", "description": "model x of the wheel"}),
            "wheel_s": (tw, wheel_s, {"units": "m", "description": "arc length along the route"}),
            "contact": ("contact", ["tread", "flange"]),
            "creepage": ("creepage", ["xi_x", "xi_y", "spin"]),
            "direction": ("direction", ["y", "z"]),
            "body_slot": ("body_slot", ["primary", "second"]),
        },
    )
    ds = ds.assign_coords(dof=("dof", list(dof_names())))
    simulated = float(t[-1] - t[0]) if t.size > 1 else 0.0
    ds.attrs = {
        "case": json.dumps(case.to_dict(), sort_keys=True, default=str),
        "case_file": case.source,
        "formulation": case.formulation,
        "route": case.route,
        "speed_kmh": case.speed_kmh,
        "dt_s": case.dt_s,
        "rail_bodies": json.dumps(names),
        "cpu_s": record.cpu_s,
        "cpu_s_per_simulated_s": record.cpu_s / simulated if simulated > 0 else float("nan"),
        "steps": record.steps_done,
        "complete": int(record.complete),
        "stopped": record.stopped,  # why it ended early by itself ("" if it did not)
        "contact_iterations_per_step": record.contact_iterations / max(record.steps_done, 1),
        "steps_outside_contact_table": record.outside_table,
        **(extra or {}),
    }
    return ds


def dofs_attributes(dofs: TrackDofs) -> dict[str, Any]:
    """A run's track size as dataset attributes: ``track_dofs`` (in all), ``track_dofs_kind``,
    ``track_dofs_per_wheelset`` (0 for a stationary model) and ``track_dofs_text``."""
    return {
        "track_dofs": int(dofs.count),
        "track_dofs_kind": dofs.kind,
        "track_dofs_per_wheelset": int(dofs.per_wheelset or 0),
        "track_dofs_text": dofs.text(),
    }


def dofs_of(attrs: Mapping[str, Any]) -> TrackDofs | None:
    """The track size recorded in a run's ``attrs`` (:func:`dofs_attributes`), None in a file
    written before runs recorded it."""
    if "track_dofs" not in attrs or "track_dofs_kind" not in attrs:
        return None
    per_wheelset = int(attrs.get("track_dofs_per_wheelset", 0))
    return TrackDofs(int(attrs["track_dofs"]), str(attrs["track_dofs_kind"]), per_wheelset or None)


def _per_body(record: Record) -> np.ndarray:
    """(time, wheel, slot, direction) rail displacement of each slot's body, NaN where empty."""
    u = np.array(record.pair_u, dtype=float)
    empty = np.asarray(record.pair_body).reshape(u.shape[:3]) < 0
    u[empty] = np.nan
    return u
