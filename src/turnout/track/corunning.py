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

import numpy as np
from numpy.typing import ArrayLike, NDArray

from turnout.errors import InputError
from turnout.fe.assembly import SystemMatrices
from turnout.fe.model import FEModel
from turnout.track import kernels
from turnout.track.base import ContactPoints, FloatArray, RailState, TrackFormulation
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
    _step: tuple[ContactPoints, FloatArray, FloatArray, FloatArray] | None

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
        return self._prepare(points)[1][..., 0].copy()

    def compliance(self, points: ContactPoints) -> FloatArray:
        return np.diag(self._prepare(points)[2][..., 0].reshape(-1))

    def advance(self, points: ContactPoints, forces: FloatArray) -> None:
        p, u_free, influence = self._prepare(points)
        F = self._forces(points, forces)
        s = self.scheme
        u_new = u_free + influence * F[..., None]
        kernels.generalized_alpha_finish(
            self.u.reshape(-1),
            self.v.reshape(-1),
            self.a.reshape(-1),
            u_new.reshape(-1),
            self.dt,
            s.beta,
            s.gamma,
        )
        self._f, self._p = F, p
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

    def _prepare(self, points: ContactPoints) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(parameters, load-free end-of-step displacements, end-of-step displacements per unit
        rail force), all per point and direction; kept for the step."""
        if self._step is not None and self._step[0] is points:
            return self._step[1], self._step[2], self._step[3]
        self._check(points)
        p = self.parameters(points)
        s = self.scheme
        m, c, k = self._mck
        free = np.empty_like(self.u)
        unit = np.empty_like(self.u)
        kernels.corunning_prepare(
            p,
            self.u,
            self.v,
            self.a,
            self._f,
            self.dt,
            s.beta,
            s.gamma,
            s.alpha_m,
            s.alpha_f,
            m,
            c,
            k,
            free,
            unit,
        )
        self._step = (points, p, free, unit)
        return p, free, unit
