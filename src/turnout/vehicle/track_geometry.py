"""Horizontal alignment and cant of the route the vehicle follows (the track-following frame).

Coordinates: x along the route (arc length, direction of travel), y lateral positive to the
RIGHT, z vertical positive DOWNWARDS (right-handed; the FE track's axes). Curvature κ > 0 turns
the route to the right (towards +y, centre of the curve on the right); the heading ψ_t(x) =
∫κ dx is the route's yaw (positive nose-right). Cant rolls the track frame about the centre
line at rail-top level by φ_t: positive φ_t lowers the right rail, so a right-hand curve with
its outer (left) rail raised has φ_t > 0. Cant heights are over ``cant_base`` (1.5 m):
sin φ_t = cant / cant_base.

Curvature and cant angle are piecewise linear in x (clothoid transitions with linear cant
ramps; with the angle linear, the cant height is within 0.06 % of linear for 100 mm); the
heading is then piecewise quadratic and its integral Ψ(x) = ∫ψ_t dx piecewise cubic, all
evaluated exactly.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from turnout.errors import InputError
from turnout.validation import require_non_negative, require_positive, set_validated

FloatArray = NDArray[np.float64]

# columns of TrackTables.coef and of track_state's result
KAPPA, DKAPPA, HEADING, HEADING_INTEGRAL, ROLL, DROLL = range(6)


@dataclass(frozen=True)
class TrackGeometry:
    """Tangent → transition → circular curve → transition → tangent.

    Attributes:
        tangent_length: x where the entry transition starts [m]; tangent before it.
        transition_length: length of each transition [m]; curvature and cant vary linearly
            over it. 0 gives a curvature step (allowed only without cant).
        radius: curve radius [m]; > 0 curves to the right (+y), < 0 to the left, ``inf``
            (default) is tangent track everywhere.
        cant: superelevation [m] over ``cant_base``, > 0 raises the outer rail.
        curve_length: length of the circular curve [m]; ``inf`` (default): no exit.
        cant_base: distance of the rails' contact points for the cant [m].
    """

    tangent_length: float = 0.0
    transition_length: float = 0.0
    radius: float = math.inf
    cant: float = 0.0
    curve_length: float = math.inf
    cant_base: float = 1.5

    def __post_init__(self) -> None:
        for name in ("tangent_length", "cant"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, numbers.Real):
                raise InputError(name, value, "a finite number")
            if not math.isfinite(value):
                raise InputError(name, value, "a finite number")
            set_validated(self, name, float(value))
        set_validated(
            self,
            "transition_length",
            require_non_negative("transition_length", self.transition_length),
        )
        set_validated(self, "cant_base", require_positive("cant_base", self.cant_base))
        length = self.curve_length
        if isinstance(length, bool) or not isinstance(length, numbers.Real) or not length > 0:
            raise InputError("curve_length", length, "> 0 m (inf: the curve does not end)")
        set_validated(self, "curve_length", float(length))
        radius = self.radius
        if isinstance(radius, bool) or not isinstance(radius, numbers.Real) or radius == 0:
            raise InputError("radius", radius, "a non-zero number (inf for tangent track)")
        if math.isnan(radius) or abs(radius) < 10.0:
            raise InputError("radius", radius, "|radius| >= 10 m (small-angle frame)")
        set_validated(self, "radius", float(radius))
        if abs(self.cant) >= self.cant_base:
            raise InputError("cant", self.cant, f"|cant| < cant_base = {self.cant_base} m")
        if self.cant != 0.0 and math.isinf(self.radius):
            raise InputError("cant", self.cant, "0 on tangent track (no curve to cant)")
        if self.cant != 0.0 and self.transition_length == 0.0:
            raise InputError("transition_length", 0.0, "> 0 m where there is cant (no cant step)")

    @classmethod
    def tangent(cls) -> TrackGeometry:
        """Straight, level track."""
        return cls()

    @property
    def curvature_value(self) -> float:
        """Curvature of the circular curve, 1/radius [1/m] (0 for tangent track)."""
        return 0.0 if math.isinf(self.radius) else 1.0 / self.radius

    @property
    def cant_angle_value(self) -> float:
        """Roll angle φ_t of the track frame in the circular curve [rad]."""
        return math.copysign(math.asin(self.cant / self.cant_base), self.curvature_value)

    def nodes(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Breakpoints (x [m], κ [1/m], φ_t [rad]) of the piecewise-linear alignment.

        Coincident x values mark a step (zero-length transition).
        """
        kappa, roll = self.curvature_value, self.cant_angle_value
        x0 = self.tangent_length
        x1 = x0 + self.transition_length
        xs, ks, rs = [x0, x1], [0.0, kappa], [0.0, roll]
        if math.isfinite(self.curve_length) and kappa != 0.0:
            x2 = x1 + self.curve_length
            xs += [x2, x2 + self.transition_length]
            ks += [kappa, 0.0]
            rs += [roll, 0.0]
        return np.array(xs), np.array(ks), np.array(rs)

    def tables(self) -> TrackTables:
        """The compiled form used by the vehicle kernels."""
        return TrackTables.from_nodes(*self.nodes())

    def curvature(self, x: ArrayLike) -> FloatArray:
        """κ(x) [1/m], vectorised."""
        return self.tables().evaluate(x)[..., KAPPA]

    def cant_angle(self, x: ArrayLike) -> FloatArray:
        """Track-frame roll φ_t(x) [rad], vectorised."""
        return self.tables().evaluate(x)[..., ROLL]

    def cant_height(self, x: ArrayLike) -> FloatArray:
        """Cant height [m] (outer rail above inner, over ``cant_base``), vectorised, >= 0 normal."""
        roll = self.cant_angle(x)
        return np.sign(self.curvature_value) * self.cant_base * np.sin(roll)

    def heading(self, x: ArrayLike) -> FloatArray:
        """Route heading ψ_t(x) = ∫κ dx [rad] (0 before the first transition), vectorised."""
        return self.tables().evaluate(x)[..., HEADING]


@dataclass(frozen=True, eq=False)
class TrackTables:
    """Segment coefficients of a piecewise-linear κ(x), φ_t(x).

    ``starts`` (n,) are the segment starts; ``coef`` (n + 1, 6) the values at the start of each
    segment (row 0: before ``starts[0]``, extrapolated from it) in the columns κ, κ', ψ_t, Ψ,
    φ_t, φ_t'; ``jumps`` (n, 2) the steps of κ and φ_t' at each start (they make the frame's
    angular velocity jump, which :meth:`VehicleModel.step` applies as a velocity jump).
    """

    starts: FloatArray
    coef: FloatArray
    jumps: FloatArray

    @classmethod
    def from_nodes(cls, x: ArrayLike, kappa: ArrayLike, roll: ArrayLike) -> TrackTables:
        """From breakpoints; ψ_t = Ψ = 0 at the first one, κ and φ_t constant outside."""
        xs, ks, rs = (np.asarray(v, dtype=float) for v in (x, kappa, roll))
        if xs.ndim != 1 or xs.size < 1 or not (xs.shape == ks.shape == rs.shape):
            raise InputError("track nodes", xs, "1-D x, curvature and roll of the same length")
        if np.any(np.diff(xs) < 0.0) or not np.all(np.isfinite(xs)):
            raise InputError("track nodes", xs, "finite, non-decreasing x")
        n = xs.size
        coef = np.zeros((n + 1, 6))
        coef[0, KAPPA], coef[0, ROLL] = ks[0], rs[0]
        jumps = np.zeros((n, 2))
        for k in range(n):
            length = xs[k + 1] - xs[k] if k + 1 < n else 0.0
            prev = coef[k]
            d = 0.0 if k == 0 else xs[k] - xs[k - 1]
            end = _advance(prev, d)  # state at xs[k] coming from the previous segment
            row = coef[k + 1]
            row[KAPPA], row[ROLL] = ks[k], rs[k]
            row[HEADING], row[HEADING_INTEGRAL] = end[HEADING], end[HEADING_INTEGRAL]
            if length > 0.0:
                row[DKAPPA] = (ks[k + 1] - ks[k]) / length
                row[DROLL] = (rs[k + 1] - rs[k]) / length
            if abs(rs[k] - end[ROLL]) > 1e-12:
                raise InputError("track nodes", rs, "a continuous cant (no step in roll)")
            jumps[k] = row[KAPPA] - end[KAPPA], row[DROLL] - end[DROLL]
        return cls(xs.copy(), coef, jumps)

    def evaluate(self, x: ArrayLike) -> FloatArray:
        """(..., 6) values κ, κ', ψ_t, Ψ, φ_t, φ_t' at ``x`` [m]."""
        xs = np.asarray(x, dtype=float)
        flat = xs.reshape(-1)
        out = np.empty((flat.size, 6))
        for i, xi in enumerate(flat):
            out[i] = track_state(self.starts, self.coef, float(xi))
        return out.reshape((*xs.shape, 6))


def _advance(row: FloatArray, d: float) -> FloatArray:
    out = np.empty(6)
    out[:] = track_state(np.array([0.0]), np.vstack([row, row]), d)
    return out


@numba.njit(cache=True, nogil=True)
def segment_index(starts, x):
    """Number of segment starts <= x (0: before the first), i.e. the row of ``coef``."""
    k = 0
    while k < starts.size and starts[k] <= x:
        k += 1
    return k


@numba.njit(cache=True, nogil=True)
def track_state(starts, coef, x):
    """(κ, κ', ψ_t, Ψ, φ_t, φ_t') at x [m] from the tables of :class:`TrackTables`."""
    k = segment_index(starts, x)
    d = x - starts[max(k - 1, 0)]
    kap, dkap, psi, big_psi, roll, droll = coef[k]
    return (
        kap + dkap * d,
        dkap,
        psi + kap * d + 0.5 * dkap * d * d,
        big_psi + psi * d + 0.5 * kap * d * d + dkap * d * d * d / 6.0,
        roll + droll * d,
        droll,
    )
