"""Co-running track as UoB built it: one shared-sleeper section per wheelset, tuned along the route.

The section (:mod:`turnout.track.corunning_section`) carries every rail body the wheelset can
touch on one sleeper and its ballast, 14 dofs (10 where each wheel has one rail body), tuned
to the FE receptance matrix along the route (:mod:`turnout.track.corunning_section_tuning`).
The loop's contact points come four per wheelset (two per wheel: :data:`~turnout.track.base.
POINTS_PER_WHEELSET`), point ``4a + s`` on slot ``s`` of wheelset ``a``'s section; the section's
abscissa is the x of its left wheel (point ``4a``). Time integration: the generalised-α family
of :mod:`turnout.track.integrators` with the vehicle's step, parameters frozen at the
end-of-step position, one Cholesky factorisation of the 14 × 14 effective matrix per section
and step. The compliance between the points of a wheelset is full (they share the sleeper);
wheelsets are independent, as in the paper.
"""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

import numba
import numpy as np
from numpy.typing import NDArray

from turnout.atomic import read_npz
from turnout.errors import InputError
from turnout.fe.assembly import SystemMatrices
from turnout.fe.model import FEModel
from turnout.track import corunning_section as cs
from turnout.track import kernels
from turnout.track.base import (
    KERNEL_IMPLICIT,
    KERNEL_OFF_RAIL,
    POINTS_PER_WHEELSET,
    ContactPoints,
    FloatArray,
    RailState,
    TrackFormulation,
    advance_kernel,
    predict_kernel,
    register_kernel,
)
from turnout.track.corunning_section import N_DOFS, N_ROW, N_SLOTS, SectionSlots
from turnout.track.corunning_section_tuning import SectionTable, cached_section_tuning
from turnout.track.integrators import GeneralizedAlpha
from turnout.validation import require_positive

assert POINTS_PER_WHEELSET == N_SLOTS


class WheelsetCoRunning(TrackFormulation):
    """UoB's co-running track: a shared-sleeper section under each wheelset (module doc).

    Args:
        model: the FE model to tune to (not needed with ``table``).
        dt: time step [s].
        slots: what the section carries along the route (the coupled simulation makes it from
            the route's rail bodies within reach); not needed with ``table``.
        table: a tuned :class:`SectionTable` or the path of one saved with :meth:`save`.
        scheme: the integrator (default Newmark's average acceleration).
        fmin_hz, fmax_hz, n_frequencies: the tuning band.
        zones: the paper's variant, parameters constant per zone (:func:`~turnout.track.
            corunning_section_tuning.tune_section`).
    """

    name = "corunning"
    _step: tuple[ContactPoints, FloatArray, FloatArray] | None

    def __init__(
        self,
        model: FEModel | None = None,
        dt: float = 1e-5,
        *,
        slots: SectionSlots | None = None,
        table: SectionTable | str | Path | None = None,
        scheme: GeneralizedAlpha | None = None,
        fmin_hz: float = 20.0,
        fmax_hz: float = 2000.0,
        n_frequencies: int = 60,
        zones: bool = False,
        matrices: SystemMatrices | None = None,
    ) -> None:
        super().__init__(require_positive("dt", dt))
        if isinstance(table, str | Path):
            table = _read_table(table)
        if table is None:
            if model is None or slots is None:
                raise InputError(
                    "slots", None, "the route's section slots and an FE model to tune to, or a "
                    "tuned section table (the coupled simulation gives the slots)",
                )  # fmt: skip
            table = cached_section_tuning(
                model, slots, matrices=matrices, fmin_hz=fmin_hz, fmax_hz=fmax_hz,
                n_frequencies=n_frequencies, zones=zones,
            )  # fmt: skip
        if model is not None and table.model_name and table.model_name != model.name:
            raise InputError("table", table.model_name, f"a table tuned to model {model.name!r}")
        self.model = model
        self.table = table
        self.scheme = scheme or GeneralizedAlpha.newmark()
        s = self.scheme
        mck = s.coefficients(dt)
        self._coefficients = np.array([dt, s.beta, s.gamma, s.alpha_m, s.alpha_f, *mck])
        self._positions = np.ascontiguousarray(table.slots.x, dtype=float)
        self._rows = np.ascontiguousarray(table.rows, dtype=float)
        self._carried = table.carried()
        self._kernel: SectionKernel | None = None
        self._start(0)

    def save(self, path: str | Path) -> Path:
        """Write the tuned section table to an ``.npz`` file (the ``table`` argument reads it)."""
        from turnout.atomic import atomic_output

        target = Path(path)
        with atomic_output(target) as temporary, open(temporary, "wb") as handle:
            np.savez_compressed(handle, **self.table.to_arrays())  # type: ignore[arg-type]
        return target

    # -- size -----------------------------------------------------------------------------------
    @property
    def dofs_per_wheelset(self) -> int:
        return cs.n_dofs_of(self._rows[0])

    @property
    def n_points(self) -> int:
        return int(self.u.shape[0]) * N_SLOTS

    # -- contract -------------------------------------------------------------------------------
    def static(self, points: ContactPoints, forces: FloatArray) -> None:
        F = self._forces(points, forces, restart=True)
        M, C, K = (np.empty((N_DOFS, N_DOFS)) for _ in range(3))
        for a in range(self.u.shape[0]):
            row = self._row(points, a)
            self.p[a] = row
            cs.assemble(row, M, C, K)
            load = np.zeros(N_DOFS)
            load[cs.RAIL_Y : cs.RAIL_Y + N_SLOTS] = F[4 * a : 4 * a + 4, 0]
            load[cs.RAIL_Z : cs.RAIL_Z + N_SLOTS] = F[4 * a : 4 * a + 4, 1]
            self.u[a] = np.linalg.solve(K, load)
            self.f[a] = load[: 2 * N_SLOTS]
        self.v[:] = 0.0
        self.a[:] = 0.0  # equilibrium: M a = f − C v − K u = 0
        self.time = 0.0
        self._step = None

    def state(self, points: ContactPoints) -> RailState:
        self._check(points)
        u = np.empty((len(points), 2))
        v = np.empty((len(points), 2))
        section_outputs(self.u, self.v, self.p, u, v)
        return RailState(u, v)

    def predict(self, points: ContactPoints) -> FloatArray:
        return self._predicted(points)[1].copy()

    def compliance(self, points: ContactPoints) -> FloatArray:
        return self._predicted(points)[2].copy()

    def advance(self, points: ContactPoints, forces: FloatArray) -> None:
        self._predicted(points)
        F = self._forces(points, forces)
        n = len(points)
        active = np.ones(n, dtype=bool)
        body = np.zeros(n, dtype=np.int64)
        advance_kernel(
            self.kernel(n), body, points.x, active, F, np.empty((n, 2)), np.empty((n, 2))
        )
        self.time += self.dt
        self._step = None

    def frequency_response(
        self, points: ContactPoints, frequency_hz: FloatArray
    ) -> NDArray[np.complex128]:
        """(n_f, 2n, 2n) the sections' receptance between the points (four per wheelset;
        zero between wheelsets), at the rows of the sections' abscissae."""
        n = self._sections_of(points)
        omega = 2.0 * np.pi * np.atleast_1d(np.asarray(frequency_hz, dtype=float))
        out = np.zeros((omega.size, 2 * len(points), 2 * len(points)), dtype=complex)
        for a in range(n):
            H = cs.receptance_matrix(self._row(points, a), omega)  # (f, 8, 8): y₀…y₃, z₀…z₃
            for s in range(N_SLOTS):
                for t in range(N_SLOTS):
                    for d in range(2):
                        for e in range(2):
                            i, j = 2 * (4 * a + s) + d, 2 * (4 * a + t) + e
                            out[:, i, j] = H[:, 4 * d + s, 4 * e + t]
        return out

    def carried_bodies(self, x_left: FloatArray) -> list[list[str]]:
        """The body each slot's rail stands for at the positions ``x_left`` [m] (the nearest
        tuning position's, :meth:`SectionTable.carried`): the switch rail ahead of its toe."""
        x = np.asarray(x_left, dtype=float)
        s = self._positions
        i = np.clip(np.searchsorted(s, x), 1, s.size - 1)
        nearest = np.where(np.abs(x - s[i - 1]) <= np.abs(s[i] - x), i - 1, i)
        carried = self._carried[nearest]
        names = self.table.slots.names
        return [[names[b] if b >= 0 else "" for b in row] for row in carried]

    def channels(self) -> dict[str, FloatArray]:
        """Sleeper motion under each wheelset [m, rad]: ``sleeper_displacement`` (sections, 3)
        columns (y, z, roll). An equivalent system tuned to the rail receptance: the paper's
        caveat applies, it has no direct physical interpretation below the rail."""
        return {"sleeper_displacement": self.u[:, cs.SLEEPER_Y : cs.SLEEPER_ROLL + 1].copy()}

    # -- internals ------------------------------------------------------------------------------
    def _sections_of(self, points: ContactPoints) -> int:
        if len(points) == 0 or len(points) % N_SLOTS:
            raise InputError(
                "number of contact points", len(points),
                f"a multiple of {N_SLOTS}: two per wheel, wheel by wheel (left, right) of each "
                "wheelset, as the coupled loop gives them",
            )  # fmt: skip
        return len(points) // N_SLOTS

    def _row(self, points: ContactPoints, a: int) -> FloatArray:
        return self.table.row_at(float(points.x[N_SLOTS * a]))

    def _start(self, n_sections: int) -> None:
        self.u = np.zeros((n_sections, N_DOFS))
        self.v = np.zeros((n_sections, N_DOFS))
        self.a = np.zeros((n_sections, N_DOFS))
        self.f = np.zeros((n_sections, 2 * N_SLOTS))
        self.p = np.zeros((n_sections, N_ROW))
        if n_sections:
            self.p[:] = self._rows[0]
        self._started = n_sections > 0
        self._step = None

    def _check(self, points: ContactPoints) -> None:
        n = self._sections_of(points)
        if not self._started:
            self._start(n)
        elif n != self.u.shape[0]:
            raise InputError(
                "number of contact points", len(points),
                f"{self.n_points}, as when the co-running track started (call static() to "
                "start afresh)",
            )  # fmt: skip

    def _forces(
        self, points: ContactPoints, forces: FloatArray, restart: bool = False
    ) -> FloatArray:
        if restart:
            self._start(self._sections_of(points))
        else:
            self._check(points)
        F = np.asarray(forces, dtype=float)
        if F.shape != (len(points), 2):
            raise InputError("forces", F.shape, f"an ({len(points)}, 2) array: (y, z) per point")
        return F.copy()

    def _predicted(self, points: ContactPoints) -> tuple[ContactPoints, FloatArray, FloatArray]:
        if self._step is not None and self._step[0] is points:
            return self._step
        self._check(points)
        for a in range(self.u.shape[0]):
            self._row(points, a)  # raises, naming a section off its tuned range
        n = len(points)
        u, c = np.empty((n, 2)), np.empty((2 * n, 2 * n))
        status = predict_kernel(
            self.kernel(n), np.zeros(n, dtype=np.int64), points.x, np.ones(n, dtype=bool), u, c
        )
        assert status == KERNEL_IMPLICIT, status
        self._step = (points, u, c)
        return self._step

    # -- compiled step ---------------------------------------------------------------------------
    def kernel(self, n_points: int = 16) -> SectionKernel:
        n = n_points // N_SLOTS
        if not self._started:
            self._start(n)
        if n_points != self.n_points:
            raise InputError(
                "number of contact points", n_points, f"{self.n_points}, as at the static start"
            )
        k = self._kernel
        if k is None or k.u is not self.u:
            self._kernel = SectionKernel(
                self._positions, self._rows, self._coefficients, self.p, self.u, self.v,
                self.a, self.f, np.empty_like(self.u), np.empty((n, N_DOFS, 2 * N_SLOTS)),
                np.zeros(n, dtype=np.int64), np.empty((4, N_DOFS, N_DOFS)),
                np.empty((4, N_DOFS)),
            )  # fmt: skip
        return self._kernel  # type: ignore[return-value]


class SectionKernel(NamedTuple):
    """The compiled step's state of :class:`WheelsetCoRunning`: the tuned ``positions`` and
    ``rows``, ``scheme`` (dt, β, γ, αm, αf, m, c, k), per section its row ``p``, state ``u``,
    ``v``, ``a`` (14 dofs), rail forces ``f`` (8), the step's load-free response ``free`` and
    unit responses ``unit`` (14, 8), the last interval of each section, scratch matrices
    (M, C, K, A) and vectors, so the step allocates nothing."""

    positions: FloatArray
    rows: FloatArray
    scheme: FloatArray
    p: FloatArray
    u: FloatArray
    v: FloatArray
    a: FloatArray
    f: FloatArray
    free: FloatArray
    unit: FloatArray
    interval: NDArray[np.int64]
    work: FloatArray
    vectors: FloatArray


@numba.njit(cache=True, nogil=True)
def _row_at(k, a, x):
    """Interpolate the row of section ``a`` at ``x`` into k.p[a]; False off the table."""
    pos = k.positions
    last = pos.size - 1
    if x < pos[0] - 1e-9 or x > pos[last] + 1e-9:
        return False
    i = k.interval[a]
    if not (0 <= i < last and pos[i] <= x < pos[i + 1]):
        i = min(max(np.searchsorted(pos, x, side="right") - 1, 0), last - 1)
        k.interval[a] = i
    t = min(max((x - pos[i]) / (pos[i + 1] - pos[i]), 0.0), 1.0)
    for j in range(k.rows.shape[1]):
        k.p[a, j] = (1.0 - t) * k.rows[i, j] + t * k.rows[i + 1, j]
    return True


@numba.njit(cache=True, nogil=True)
def _prepare_section(k, a, active):
    """The load-free end-of-step state k.free[a] and unit responses k.unit[a] (generalised-α)
    to the loads of the slots that are on the section and active: no other column is read
    (:func:`section_predict`, :func:`section_advance`), so none is solved for."""
    s = k.scheme
    dt, beta, gamma, alpha_m, alpha_f, cm, cc, ck = s[0], s[1], s[2], s[3], s[4], s[5], s[6], s[7]
    M, C, K, A = k.work[0], k.work[1], k.work[2], k.work[3]
    x1, x2, col = k.vectors[0], k.vectors[1], k.vectors[2]
    cs.assemble_into(k.p[a], M, C, K, k.vectors[3])
    h = dt * dt * (0.5 - beta)
    g = dt * (1.0 - gamma)
    u, v, acc = k.u[a], k.v[a], k.a[a]
    for i in range(N_DOFS):
        ut = u[i] + dt * v[i] + h * acc[i]
        vt = v[i] + g * acc[i]
        x1[i] = cm * ut - alpha_m * acc[i]
        x2[i] = cc * ut - (1.0 - alpha_f) * vt - alpha_f * v[i]
    rhs = k.free[a]
    for i in range(N_DOFS):
        t = 0.0
        for j in range(N_DOFS):
            t += M[i, j] * x1[j] + C[i, j] * x2[j] - alpha_f * K[i, j] * u[j]
            A[i, j] = cm * M[i, j] + cc * C[i, j] + ck * K[i, j]
        rhs[i] = t
    for r in range(2 * N_SLOTS):
        rhs[r] += alpha_f * k.f[a, r]
    cs.cholesky_in_place(A)
    cs.cholesky_solve(A, rhs)
    for r in range(2 * N_SLOTS):
        slot = r % N_SLOTS
        if not (active[N_SLOTS * a + slot] and cs.slot_on(k.p[a], slot)):
            continue
        col[:] = 0.0
        col[r] = 1.0 - alpha_f
        cs.cholesky_solve(A, col)
        for i in range(N_DOFS):
            k.unit[a, i, r] = col[i]


@numba.njit(cache=True, nogil=True)
def _partner(p, a, s):
    """The slot whose rail an off slot reports: the wheel's other one."""
    return s if cs.slot_on(p[a], s) else s ^ 1


@numba.njit(cache=True, nogil=True)
def section_outputs(u_state, v_state, p, u, v):
    """Rail displacement and velocity (n, 2) at the points from the sections' states."""
    for a in range(u_state.shape[0]):
        for s in range(N_SLOTS):
            q = _partner(p, a, s)
            for d in range(2):
                u[4 * a + s, d] = u_state[a, 4 * d + q]
                v[4 * a + s, d] = v_state[a, 4 * d + q]


@numba.njit(cache=True, nogil=True)
def section_predict(k, body, x, active, u, c):
    """The compiled contract's prediction (:mod:`turnout.track.base`) of every section."""
    c[:] = 0.0
    for a in range(k.u.shape[0]):
        if not _row_at(k, a, x[N_SLOTS * a]):
            return KERNEL_OFF_RAIL
        _prepare_section(k, a, active)
        for s in range(N_SLOTS):
            q = _partner(k.p, a, s)
            i = N_SLOTS * a + s
            for d in range(2):
                u[i, d] = k.free[a, 4 * d + q]
            if not active[i] or q != s:
                continue
            for t in range(N_SLOTS):
                j = N_SLOTS * a + t
                if not active[j] or not cs.slot_on(k.p[a], t):
                    continue
                for d in range(2):
                    for e in range(2):
                        c[2 * i + d, 2 * j + e] = k.unit[a, 4 * d + s, 4 * e + t]
    return KERNEL_IMPLICIT


@numba.njit(cache=True, nogil=True)
def section_advance(k, body, x, active, forces, u, v):
    """The compiled contract's step of every section (after :func:`section_predict`)."""
    for a in range(k.u.shape[0]):
        new = k.free[a]  # the end-of-step displacements, over the load-free ones
        for s in range(N_SLOTS):
            on = cs.slot_on(k.p[a], s)
            for d in range(2):
                r = 4 * d + s
                F = forces[N_SLOTS * a + s, d] if (on and active[N_SLOTS * a + s]) else 0.0
                k.f[a, r] = F
                if F != 0.0:
                    for i in range(N_DOFS):
                        new[i] += k.unit[a, i, r] * F
    s_ = k.scheme
    kernels.generalized_alpha_finish(
        k.u.reshape(-1), k.v.reshape(-1), k.a.reshape(-1), k.free.reshape(-1), s_[0], s_[1], s_[2]
    )
    section_outputs(k.u, k.v, k.p, u, v)
    return 0


register_kernel(SectionKernel, section_predict, section_advance)


def _read_table(path: str | Path) -> SectionTable:
    """The section table :meth:`WheelsetCoRunning.save` wrote; a missing, damaged or foreign
    file is an :class:`InputError` naming it."""
    what = "a section table written by WheelsetCoRunning.save"
    try:
        return SectionTable.from_arrays(read_npz("table", path, what))
    except InputError:
        raise
    except (KeyError, IndexError, TypeError, ValueError) as error:
        raise InputError("table", str(path), f"{what} ({error!r})") from None
