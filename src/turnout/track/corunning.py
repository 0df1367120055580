"""Co-running track (UoB's approach): a small lumped track travelling under each contact point.

The model
---------
Under every contact point (one wheel on one rail body) runs its own three-layer track, for the
lateral (y) and the vertical (z) direction separately: a rail mass m_r on the rail pad (k_p,
c_p) on a sleeper mass m_s on (k_b, c_b) on a ballast mass m_b on (k_g, c_g) to the ground, 3
masses × 2 directions = **6 dofs per contact point** (:mod:`turnout.track.corunning_model`).
The rail displacement at the point is the rail mass's displacement; the contact force acts on
the rail mass. The nine parameters per direction depend on the rail body and on the point's
position along the track: they come from a :class:`~turnout.track.corunning_tuning.TuningTable`
tuned automatically to the FE model (static stiffness exact, receptance fitted to 1 kHz) and are
interpolated linearly in x, so masses vary continuously along the track (Simpack, in the paper,
could only change them between simulation zones).

Equivalent of the paper's Figure 2 (19 dofs per wheelset): that model joins the two rails of a
wheelset, and the stock and switch rails, through shared sleeper and ballast bodies. Here each
wheel/rail-body pair has its own chain: 12 dofs for a wheelset on two rails, 18 where one wheel
is on two rail bodies. The chains are tuned to the FE *point* receptance of each rail body and
reproduce it to the stated error; what they leave out is the transfer receptance between the
rails through the sleepers. Measured on this package's FE models, as a fraction of the point
receptance: between the left and right rail ≤ 6 % vertically at every frequency, but about a
third laterally at 20 Hz (the sleeper slides as one body), 15–19 % at 100 Hz and ≤ 3 % from
200 Hz; between the straight stock rail and the closed curved switch rail beside it, 65–72 %
vertically at 20 Hz, ~50 % at 100 Hz, ~37 % at 200 Hz and ≤ 6 % from 500 Hz (they share the
sleepers). So independent chains over-estimate the relative motion of stock and switch rail
(the paper notes the opposite tendency for its shared-sleeper model) and miss the low-frequency
lateral coupling across the track; the point receptance under each wheel, which governs the
vertical wheel-rail forces at the crossing, is what they are tuned to.

Co-running points are identified by *index*: point i of every call is the same wheel/rail-body
pair, whose chain travels with it (its rail body may change, e.g. at a welded joint, which only
changes the parameters). Calling with a different number of points than the track was started
with raises :class:`InputError`; every point must lie within the tuned range of its rail.

Time integration: the generalised-α family of :mod:`turnout.track.integrators` (Newmark's
average acceleration by default) with the same step as the vehicle, on the 3 × 3 systems with
the parameters frozen at the end-of-step position of each point. The load-free prediction and
the compliance come from one batched 3 × 3 solve per step; the compliance is diagonal (points
and directions are uncoupled).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import NamedTuple

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from turnout.errors import InputError
from turnout.fe.assembly import SystemMatrices
from turnout.fe.model import FEModel
from turnout.track import kernels
from turnout.track.base import (
    KERNEL_IMPLICIT,
    KERNEL_OFF_RAIL,
    ContactPoints,
    FloatArray,
    RailState,
    TrackFormulation,
    advance_kernel,
    predict_kernel,
    register_kernel,
)
from turnout.track.corunning_model import (
    CB,
    CG,
    CP,
    KB,
    KG,
    KP,
    PARAMETERS,
    receptance_of,
)
from turnout.track.corunning_tuning import TuningTable, cached_tuning
from turnout.track.integrators import GeneralizedAlpha
from turnout.track.points import PointArrays, point_arrays
from turnout.validation import require_positive

DOFS_PER_POINT = 6
"""Rail, sleeper and ballast mass, lateral and vertical."""


class CoRunning(TrackFormulation):
    """Three-layer co-running track under each contact point, tuned to an FE model.

    Args:
        model: the FE model to tune to (not needed when ``table`` is given).
        dt: time step [s].
        table: a tuning table, or the path of one saved with :meth:`TuningTable.save`;
            default: tune ``model`` now with
            :func:`~turnout.track.corunning_tuning.cached_tuning` on ``rails`` (default every
            rail body) at ``positions`` over ``fmin_hz`` – ``fmax_hz``.
        scheme: the integrator (default Newmark's average acceleration).
    """

    name = "corunning"
    _step: tuple[ContactPoints, FloatArray, FloatArray] | None

    def __init__(
        self,
        model: FEModel | None = None,
        dt: float = 1e-5,
        *,
        table: TuningTable | str | Path | None = None,
        scheme: GeneralizedAlpha | None = None,
        rails: Sequence[str] | None = None,
        positions: Mapping[str, ArrayLike] | ArrayLike | None = None,
        fmin_hz: float = 20.0,
        fmax_hz: float = 1000.0,
        n_frequencies: int = 60,
        matrices: SystemMatrices | None = None,
    ) -> None:
        super().__init__(require_positive("dt", dt))
        if isinstance(table, str | Path):
            table = TuningTable.load(table)
        if table is None:
            if model is None:
                raise InputError("model", None, "an FE model to tune to, or a tuning table")
            table = cached_tuning(
                model,
                rails=rails,
                positions=positions,
                fmin_hz=fmin_hz,
                fmax_hz=fmax_hz,
                n_frequencies=n_frequencies,
                matrices=matrices,
            )
        if model is not None and table.model_name and table.model_name != model.name:
            raise InputError("table", table.model_name, f"a table tuned to model {model.name!r}")
        self.model = model
        self.table = table
        self.scheme = scheme or GeneralizedAlpha.newmark()
        self._mck = self.scheme.coefficients(dt)
        names = tuple(table.rails)
        self._rail_id = {name: i for i, name in enumerate(names)}
        tunings = [table.rails[name] for name in names]
        self._positions = np.concatenate([t.position_m for t in tunings]).astype(float)
        self._rows = np.ascontiguousarray(np.concatenate([t.parameters for t in tunings]))
        self._offsets = np.cumsum([0] + [t.position_m.size for t in tunings]).astype(np.int64)
        # the kernel's points name model rail bodies: their rows in the table (−1: not tuned)
        self._rail_names = tuple(model.rail_names) if model is not None else names
        self._table_row = np.array(
            [self._rail_id.get(name, -1) for name in self._rail_names], dtype=np.int64
        )
        s = self.scheme
        self._coefficients = np.array([dt, s.beta, s.gamma, s.alpha_m, s.alpha_f, *self._mck])
        self._kernel: CoRunningKernel | None = None
        self._start(0)

    @classmethod
    def from_table(
        cls, table: TuningTable, dt: float = 1e-5, *, scheme: GeneralizedAlpha | None = None
    ) -> CoRunning:
        return cls(None, dt, table=table, scheme=scheme)

    @property
    def n_points(self) -> int:
        return int(self.u.shape[0])

    @property
    def n_dofs(self) -> int:
        return DOFS_PER_POINT * self.n_points

    def parameters(self, points: ContactPoints) -> FloatArray:
        """(n, 2, 9) parameters of each point's chain (directions y, z; see PARAMETERS)."""
        try:
            rail = np.array([self._rail_id[name] for name in points.rails], dtype=np.int64)
        except KeyError:
            return self.table.parameters_at(points.rails, points.x)  # raises, naming the rail
        out = np.empty((len(points), 2, len(PARAMETERS)))
        off = kernels.interpolate_rows(
            rail, points.x, self._offsets, self._positions, self._rows, out
        )
        if off >= 0:
            return self.table.parameters_at(points.rails, points.x)  # raises, naming the range
        return out

    def receptance(self, points: ContactPoints, frequency_hz: ArrayLike) -> NDArray[np.complex128]:
        """(n, 2, f) the chains' own point receptance [m/N] at ``frequency_hz``."""
        omega = 2.0 * np.pi * np.atleast_1d(np.asarray(frequency_hz, dtype=float))
        return receptance_of(self.parameters(points), omega)

    def frequency_response(
        self, points: ContactPoints, frequency_hz: FloatArray
    ) -> NDArray[np.complex128]:
        """(n_f, 2n, 2n): the chains are independent, so only the point terms are non-zero."""
        point = self.receptance(points, frequency_hz)  # (n, 2, f)
        n = point.shape[0]
        out = np.zeros((point.shape[2], 2 * n, 2 * n), dtype=complex)
        index = np.arange(2 * n)
        out[:, index, index] = point.reshape(2 * n, -1).T
        return out

    # -- contract -------------------------------------------------------------------------------
    def static(self, points: ContactPoints, forces: FloatArray) -> None:
        F = self._forces(points, forces, restart=True)
        p = self.parameters(points)
        ground = 1.0 / p[..., KG]
        ballast = ground + 1.0 / p[..., KB]
        rail = ballast + 1.0 / p[..., KP]
        self.u = np.stack([F * rail, F * ballast, F * ground], axis=-1)
        self.v = np.zeros_like(self.u)
        self.a = np.zeros_like(self.u)  # equilibrium: M a = f − C v − K u = 0
        self._f = F
        self._p = p
        self.time = 0.0
        self._step = None

    def state(self, points: ContactPoints) -> RailState:
        self._check(points)
        return RailState(self.u[..., 0].copy(), self.v[..., 0].copy())

    def predict(self, points: ContactPoints) -> FloatArray:
        return self._predicted(points)[1].copy()

    def compliance(self, points: ContactPoints) -> FloatArray:
        return self._predicted(points)[2].copy()

    def advance(self, points: ContactPoints, forces: FloatArray) -> None:
        self._predicted(points)
        F = self._forces(points, forces)
        n = len(points)
        advance_kernel(self.kernel(n), *self._arrays(points), F, np.empty((n, 2)), np.empty((n, 2)))
        self.time += self.dt
        self._step = None

    def channels(self) -> dict[str, FloatArray]:
        """Forces [N] and displacements [m] of the chains, (n, 2) each, columns (y, z).

        ``sleeper_force``: rail pad force on the sleeper mass (the rail seat load);
        ``ballast_force``: force from the sleeper mass into the ballast mass; ``ground_force``:
        force from the ballast mass into the ground. These belong to an equivalent system
        tuned to the rail receptance: the paper's caveat applies, they have no direct physical
        interpretation below the rail.
        """
        p, u, v = self._p, self.u, self.v
        return {
            "sleeper_force": p[..., KP] * (u[..., 0] - u[..., 1])
            + p[..., CP] * (v[..., 0] - v[..., 1]),
            "ballast_force": p[..., KB] * (u[..., 1] - u[..., 2])
            + p[..., CB] * (v[..., 1] - v[..., 2]),
            "ground_force": p[..., KG] * u[..., 2] + p[..., CG] * v[..., 2],
            "sleeper_displacement": u[..., 1].copy(),
            "ballast_displacement": u[..., 2].copy(),
        }

    # -- internals ------------------------------------------------------------------------------
    def _start(self, n: int) -> None:
        self.u = np.zeros((n, 2, 3))
        self.v = np.zeros((n, 2, 3))
        self.a = np.zeros((n, 2, 3))
        self._f = np.zeros((n, 2))
        self._p = np.zeros((n, 2, len(PARAMETERS)))
        self._started = n > 0
        self._step = None

    def _check(self, points: ContactPoints) -> None:
        if not self._started:
            self._start(len(points))  # from rest, without a static start
        elif len(points) != self.n_points:
            raise InputError(
                "number of contact points",
                len(points),
                f"{self.n_points}, as when the co-running track started: point i is always "
                "the same wheel/rail-body pair (call static() to start afresh)",
            )

    def _forces(
        self, points: ContactPoints, forces: FloatArray, restart: bool = False
    ) -> FloatArray:
        if restart:
            self._start(len(points))
        else:
            self._check(points)
        F = np.asarray(forces, dtype=float)
        if F.shape != (len(points), 2):
            raise InputError("forces", F.shape, f"an ({len(points)}, 2) array: (y, z) per point")
        return F.copy()

    def _arrays(self, points: ContactPoints) -> PointArrays:
        return point_arrays(self._rail_names, points)

    def _predicted(self, points: ContactPoints) -> tuple[ContactPoints, FloatArray, FloatArray]:
        """(points, prediction (n, 2), compliance (2n, 2n)), made once per step."""
        if self._step is not None and self._step[0] is points:
            return self._step
        self._check(points)
        self.parameters(points)  # raises, naming a point off its rail's tuned range
        n = len(points)
        u, c = np.empty((n, 2)), np.empty((2 * n, 2 * n))
        status = predict_kernel(self.kernel(n), *self._arrays(points), u, c)
        assert status == KERNEL_IMPLICIT, status
        self._step = (points, u, c)
        return self._step

    # -- compiled step ---------------------------------------------------------------------------
    def kernel(self, n_points: int = 16) -> CoRunningKernel:
        if not self._started:
            self._start(n_points)
        if n_points != self.n_points:
            raise InputError(
                "number of contact points", n_points, f"{self.n_points}, as at the static start"
            )
        k = self._kernel
        if k is None or k.u is not self.u:
            self._kernel = CoRunningKernel(
                self._positions, self._rows, self._offsets, self._table_row, self._coefficients,
                self._p, self.u, self.v, self.a, self._f, np.empty_like(self.u),
                np.empty_like(self.u), np.zeros(self.n_points, dtype=np.int64),
            )  # fmt: skip
        return self._kernel  # type: ignore[return-value]


class CoRunningKernel(NamedTuple):
    """The compiled step's state of :class:`CoRunning`: the tuning table (``positions``,
    ``rows`` (…, 2, 9), per-rail ``offsets``), ``table_row`` (model rail body → table rail,
    −1: not tuned), ``scheme`` (dt, β, γ, αm, αf, m, c, k), the chains' parameters ``p`` and
    states (n, 2, ...), the step's load-free and unit-force responses, scratch."""

    positions: FloatArray
    rows: FloatArray
    offsets: NDArray[np.int64]
    table_row: NDArray[np.int64]
    scheme: FloatArray
    p: FloatArray
    u: FloatArray
    v: FloatArray
    a: FloatArray
    f: FloatArray
    free: FloatArray
    unit: FloatArray
    rail: NDArray[np.int64]


@numba.njit(cache=True, nogil=True)
def corunning_predict(k, body, x, active, u, c):
    """The compiled contract's prediction (:mod:`turnout.track.base`): every chain, active or
    not (a chain travels with its pair)."""
    for i in range(body.size):
        k.rail[i] = k.table_row[body[i]]
        if k.rail[i] < 0:
            return KERNEL_OFF_RAIL
    if kernels.interpolate_rows(k.rail, x, k.offsets, k.positions, k.rows, k.p) >= 0:
        return KERNEL_OFF_RAIL
    s = k.scheme
    kernels.corunning_prepare(
        k.p, k.u, k.v, k.a, k.f, s[0], s[1], s[2], s[3], s[4], s[5], s[6], s[7], k.free, k.unit
    )
    c[:] = 0.0
    for i in range(body.size):
        for d in range(2):
            u[i, d] = k.free[i, d, 0]
            c[2 * i + d, 2 * i + d] = k.unit[i, d, 0]
    return KERNEL_IMPLICIT


@numba.njit(cache=True, nogil=True)
def corunning_advance(k, body, x, active, forces, u, v):
    """The compiled contract's step of the chains (after :func:`corunning_predict`)."""
    n = body.size
    u_new = k.free  # the end-of-step displacements, over the load-free ones
    for i in range(n):
        for d in range(2):
            for j in range(3):
                u_new[i, d, j] += k.unit[i, d, j] * forces[i, d]
            k.f[i, d] = forces[i, d]
    s = k.scheme
    kernels.generalized_alpha_finish(
        k.u.reshape(-1), k.v.reshape(-1), k.a.reshape(-1), u_new.reshape(-1), s[0], s[1], s[2]
    )
    for i in range(n):
        for d in range(2):
            u[i, d] = k.u[i, d, 0]
            v[i, d] = k.v[i, d, 0]
    return 0


register_kernel(CoRunningKernel, corunning_predict, corunning_advance)
