"""Whether the rails carry the vehicle: before the run, at its static start, and while it runs.

A run whose rails do not carry the vehicle's weight is not a result: a wheel profile given as
the rail, a vehicle flying off a ramp or derailing. Three checks, each saying why:

* before the model is built (:func:`check_curving`): the uncompensated lateral acceleration
  a_q = V²κ − g sin φ over the stretch the wheels reach, as a cant deficiency I = a_q b / g
  (b the cant base), at most :data:`MAX_CANT_DEFICIENCY_M`, EN 13803's limit for tilting
  trains (conventional ones: about 0.15 m). The 760 m curve without cant at 160 km/h is
  2.60 m/s² (0.397 m): beyond any train's limit, refused naming the speed that fits;
* at the static start (:func:`check_start`): the wheels' Q sum to the static wheel loads
  (the weight, with the cant's and the curve's share normal to the track plane) within
  :data:`START_TOLERANCE`;
* while it runs (:class:`WeightWatch`): over any :data:`WINDOW_S` the rails' vertical impulse
  ∫ΣQ dt differs from the static loads' by less than the vehicle's mass times
  :data:`VELOCITY_CHANGE_M_S`, i.e. the mean ΣQ over 0.5 s within 5 % of the weight.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from turnout.errors import InputError, TurnoutError
from turnout.simulation.loop import Recording
from turnout.vehicle import TrackGeometry, VehicleModel, static_equilibrium
from turnout.vehicle.track_geometry import KAPPA, ROLL

FloatArray = NDArray[np.float64]

MAX_CANT_DEFICIENCY_M = 0.30
"""The largest cant deficiency a run takes [m over the cant base]: EN 13803's limit for
tilting trains (1.96 m/s² uncompensated over 1.5 m); conventional trains are allowed about
0.15 m (0.98 m/s²)."""
CONVENTIONAL_CANT_DEFICIENCY_M = 0.15
"""EN 13803's limit for conventional trains, named where a start fails in a curve."""
START_TOLERANCE = 0.01
"""How closely the wheels' Q at the static start sum to the static wheel loads (relative)."""
WINDOW_S = 0.5
"""The window over which the run's rails must carry the vehicle on average [s]: over it the
wheelsets' P2 oscillations and the body's bounce (~1 Hz) leave only the change of their
vertical momentum, which is bounded, while a lasting shortfall adds up."""
VELOCITY_CHANGE_M_S = 0.25
"""The change of the whole vehicle's mean vertical velocity [m/s] the rails' missing (or
excess) impulse over a window may amount to. A vehicle on its rails cannot reach it: its
wheels would leave them by centimetres while the rails deflect by millimetres. A body
bouncing 10 mm at 1 Hz accounts for 0.09 m/s; measured, the dipped joint at 160 km/h for
0.009 m/s (cases/dipped-joint-160.toml) and the crossing nose for 0.012 m/s (through-160,
fe). A vehicle in free flight reaches it in 25 ms, one
whose rails carry half its weight in 51 ms."""


class WeightNotCarriedError(TurnoutError, RuntimeError):
    """The static start's wheel loads do not carry the vehicle's weight."""


def uncompensated_acceleration(vehicle: VehicleModel, x: FloatArray) -> FloatArray:
    """a_q = V²κ − g sin φ [m/s²] at route positions ``x`` [m], towards the outside of the
    curve (> 0: cant deficiency; < 0: cant excess; 0 on tangent track)."""
    state = vehicle.tables.evaluate(np.asarray(x, dtype=float))
    kappa, roll = state[..., KAPPA], state[..., ROLL]
    a = vehicle.speed**2 * kappa - vehicle.params.gravity * np.sin(roll)
    return np.asarray(np.sign(kappa) * a)


def _cant_base(vehicle: VehicleModel) -> float:
    geometry = vehicle.geometry
    return geometry.cant_base if isinstance(geometry, TrackGeometry) else 1.5


def _curve(vehicle: VehicleModel) -> tuple[str, float]:
    """The curve as words, and its cant [m] (NaN where the geometry is only tables)."""
    geometry = vehicle.geometry
    if isinstance(geometry, TrackGeometry) and math.isfinite(geometry.radius):
        words = f"the {abs(geometry.radius):g} m curve with {1e3 * geometry.cant:g} mm cant"
        return words, geometry.cant
    return "the route", math.nan


def check_curving(vehicle: VehicleModel, reach: tuple[float, float], speed_kmh: float) -> None:
    """The cant deficiency (and excess) wherever the wheels reach within ``reach`` [m of
    route] at most :data:`MAX_CANT_DEFICIENCY_M`: an :class:`InputError` naming the speed,
    or for a cant excess the cant, and the speed that fits."""
    starts = vehicle.tables.starts
    x = np.concatenate([reach, starts[(starts > reach[0]) & (starts < reach[1])]])
    a_q = uncompensated_acceleration(vehicle, x)  # linear between the breakpoints
    worst = int(np.argmax(np.abs(a_q)))
    g, base = vehicle.params.gravity, _cant_base(vehicle)
    limit = MAX_CANT_DEFICIENCY_M * g / base
    if abs(a_q[worst]) <= limit:
        return
    kind = "deficiency" if a_q[worst] > 0.0 else "excess"
    words, cant = _curve(vehicle)
    state = vehicle.tables.evaluate(np.array([x[worst]]))[0]
    kappa, lift = abs(state[KAPPA]), g * math.sin(abs(state[ROLL]))
    allowed = (
        f"a cant {kind} ≤ {MAX_CANT_DEFICIENCY_M:g} m (uncompensated lateral acceleration "
        f"≤ {limit:.2f} m/s², EN 13803's limit for tilting trains; conventional ones about "
        f"{CONVENTIONAL_CANT_DEFICIENCY_M:g} m): on {words} at {speed_kmh:g} km/h it is "
        f"{abs(a_q[worst]) * base / g:.3f} m ({abs(a_q[worst]):.2f} m/s²) at {x[worst]:.1f} m"
    )
    if kind == "deficiency":
        fits = 3.6 * math.sqrt((limit + lift) / kappa)
        raise InputError("run.speed_kmh", speed_kmh, f"{allowed}; ≤ {fits:.0f} km/h fits")
    fits = 3.6 * math.sqrt((lift - limit) / kappa)
    raise InputError("track.geometry.cant", cant, f"{allowed}; ≥ {fits:.0f} km/h fits")


def check_start(vehicle: VehicleModel, x_front: float, Q: FloatArray, loads: FloatArray) -> None:
    """The wheels' ``Q`` (n_wheels,) at the static start sum to the static ``loads`` within
    :data:`START_TOLERANCE`; else a :class:`WeightNotCarriedError` saying how much they carry,
    on which side, and the likely reason (the curve's cant deficiency, or the contact)."""
    carried, wanted = float(np.sum(Q)), float(np.sum(loads))
    if abs(carried - wanted) <= START_TOLERANCE * wanted:
        return
    left, right = float(np.sum(Q[0::2])), float(np.sum(Q[1::2]))
    x = x_front + vehicle.axle_offsets
    a_q = uncompensated_acceleration(vehicle, x)
    worst = int(np.argmax(np.abs(a_q)))
    g, base = vehicle.params.gravity, _cant_base(vehicle)
    deficiency = a_q[worst] * base / g
    if abs(deficiency) > CONVENTIONAL_CANT_DEFICIENCY_M:
        why = (
            f"on {_curve(vehicle)[0]} the uncompensated lateral acceleration is "
            f"{a_q[worst]:.2f} m/s² (cant deficiency {deficiency:.3f} m, where EN 13803 allows "
            f"about {CONVENTIONAL_CANT_DEFICIENCY_M:g} m): lower run.speed_kmh or add cant"
        )
    else:
        why = (
            "the wheels do not sit on the rails: check contact.wheel_profile, "
            "contact.rail_profile and contact.rail_inclination"
        )
    raise WeightNotCarriedError(
        f"the static start at {x_front:g} m carries {carried / 1e3:.1f} kN of the vehicle's "
        f"{wanted / 1e3:.1f} kN (left wheels {left / 1e3:.1f} kN, right {right / 1e3:.1f} kN; "
        f"within {100 * START_TOLERANCE:g} % needed): {why}"
    )


class WeightWatch:
    """Watches a run's record for rails that stop carrying the vehicle (:data:`WINDOW_S`,
    :data:`VELOCITY_CHANGE_M_S`). ``x_range`` [m] the leading axle's start and end: the static
    loads, which vary with the cant and the curve, are taken at 1 m intervals over it."""

    def __init__(self, vehicle: VehicleModel, x_range: tuple[float, float]) -> None:
        n = min(max(2, math.ceil(x_range[1] - x_range[0]) + 1), 401)
        self._x = np.linspace(x_range[0], x_range[1], n)
        self._loads = np.array([static_equilibrium(vehicle, x).total_wheel_load for x in self._x])
        self._limit = vehicle.params.total_mass * VELOCITY_CHANGE_M_S
        self._checked = 1  # rows before this one were checked (row 0: the static start)

    def check(self, rec: Recording) -> str:
        """'' while the rails carry the vehicle over every window up to the last recorded
        row, else why not (where, how much); each row is checked once."""
        n = int(rec.filled[0])
        if n <= self._checked:
            return ""
        t = rec.time_s[:n]
        first = max(int(np.searchsorted(t, t[self._checked] - WINDOW_S, side="left")) - 1, 0)
        t = t[first:]
        carried = _integral(t, rec.Q[first:n].sum(axis=1))
        wanted = _integral(t, np.interp(rec.x_front_m[first:n], self._x, self._loads))
        ends = np.arange(self._checked - first, t.size)
        starts = np.searchsorted(t, t[ends] - WINDOW_S, side="left")
        change = (carried[ends] - carried[starts]) - (wanted[ends] - wanted[starts])
        self._checked = n
        bad = np.flatnonzero(np.abs(change) > self._limit)
        if bad.size == 0:
            return ""
        k = int(bad[0])
        end, start = int(ends[k]), int(starts[k])
        span = float(t[end] - t[start])
        mean, expected = ((a[end] - a[start]) / span for a in (carried, wanted))
        return (
            f"the rails stopped carrying the vehicle: over the {1e3 * span:.0f} ms up to "
            f"{rec.x_front_m[first + end]:.2f} m they carried {mean / 1e3:.0f} kN on average "
            f"where its static loads are {expected / 1e3:.0f} kN (a vertical impulse "
            f"{'short' if change[k] < 0 else 'in excess'} by {abs(change[k]) / 1e3:.1f} kN s, "
            f"more than its mass × {VELOCITY_CHANGE_M_S:g} m/s: it flies or derails)"
        )


def _integral(t: FloatArray, f: FloatArray) -> FloatArray:
    """∫f dt from t[0] to each t (trapezoidal)."""
    return np.concatenate([[0.0], np.cumsum(0.5 * (f[1:] + f[:-1]) * np.diff(t))])


__all__ = [
    "WeightNotCarriedError",
    "WeightWatch",
    "check_curving",
    "check_start",
    "uncompensated_acceleration",
]
