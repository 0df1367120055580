"""FE inside the vehicle simulation (SDITT's approach): the full M, C, K, implicit stepping.

The effective matrix of the generalised-α family (:mod:`turnout.track.integrators`) is
factorised once per time step size. Each step costs one solve for the load-free prediction;
the contact forces' influence comes from columns of the inverse effective matrix, solved once
per rail dof the wheels reach and kept sparse (they decay within a few elements at the time
steps of vehicle–track simulation), so no second solve is needed after the contact has been
resolved. The whole step (right-hand side, solve, compliance, update) is compiled
(:func:`fe_predict`, :func:`fe_advance`: the formulation's kernel in the coupled loop, see
:mod:`turnout.track.base`); the Python contract calls the same functions.
"""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np
from numpy.typing import NDArray

from turnout.fe.assembly import SystemMatrices, assemble
from turnout.fe.model import FEModel
from turnout.fe.solvers import DynamicStiffness, factorize_stiffness
from turnout.track import kernels
from turnout.track.base import (
    KERNEL_IMPLICIT,
    ContactPoints,
    FloatArray,
    IntArray,
    RailState,
    TrackDofs,
    TrackFormulation,
    advance_kernel,
    predict_kernel,
    register_kernel,
)
from turnout.track.influence import InfluencePool, column_value, stretch_dofs
from turnout.track.integrators import GeneralizedAlpha
from turnout.track.loads import LoadMap, PointMapper, as_vector, interpolation_matrix
from turnout.track.points import PointArrays, point_arrays
from turnout.track.slots import Slots, make_slots, map_slots, slot_loads, slot_motion, slot_outputs
from turnout.validation import require_positive


class FEKernel(NamedTuple):
    """The compiled step's state of :class:`FEDirect` (views of its arrays).

    ``scheme`` holds (dt, β, γ, αm, αf, m, c) (effective matrix m M + c C + (1 − αf) K).
    Influence column of dof d: ``pool_idx``/``pool_val`` [col_start[d] : col_start[d] +
    col_len[d]], sorted rows (col_start −1: not made yet, :meth:`FEDirect.prepare`); the
    slots' block holds the inverse's entries between the slot dofs.
    """

    slots: Slots
    M: tuple[NDArray, NDArray, NDArray]
    C: tuple[NDArray, NDArray, NDArray]
    K: tuple[NDArray, NDArray, NDArray]
    ldlt: tuple[NDArray, NDArray, NDArray, NDArray, NDArray]
    scheme: FloatArray
    u: FloatArray
    v: FloatArray
    a: FloatArray
    f: FloatArray
    work: FloatArray
    u_free: FloatArray
    u_new: FloatArray
    col_start: IntArray
    col_len: IntArray
    pool_idx: IntArray
    pool_val: FloatArray


@numba.njit(cache=True, nogil=True)
def fe_predict(k, body, x, active, u, c):
    """The compiled contract's prediction (:mod:`turnout.track.base`) of :class:`FEDirect`."""
    sl = k.slots
    status = map_slots(sl, body, x, active, k.col_start)
    if status < 0:
        return status
    slots = sl.counts[1]
    if status == 1:  # the inverse between the new slots and every slot (symmetric)
        for s in range(slots):
            if sl.source[s] < 0:
                for t in range(slots):
                    value = column_value(
                        k.col_start, k.col_len, k.pool_idx, k.pool_val, sl.slot_dofs[t],
                        sl.slot_dofs[s],
                    )  # fmt: skip
                    sl.block[s, t] = value
                    sl.block[t, s] = value
    dt, beta, gamma = k.scheme[0], k.scheme[1], k.scheme[2]
    alpha_m, alpha_f, cm, cc = k.scheme[3], k.scheme[4], k.scheme[5], k.scheme[6]
    rhs = k.work[3]
    kernels.generalized_alpha_rhs(
        k.M, k.C, k.K, k.u, k.v, k.a, k.f, dt, beta, gamma, alpha_m, alpha_f, cm, cc,
        k.work[0], k.work[1], rhs,
    )  # fmt: skip
    perm, lp, Li, Lx, D = k.ldlt
    kernels.solve_ldlt_vector(perm, lp, Li, Lx, D, rhs, k.work[2], k.u_free)
    for s in range(slots):
        sl.prediction[s] = k.u_free[sl.slot_dofs[s]]
    slot_outputs(sl, u, c)
    return KERNEL_IMPLICIT


@numba.njit(cache=True, nogil=True)
def fe_advance(k, body, x, active, forces, u, v):
    """The compiled contract's step (:mod:`turnout.track.base`) of :class:`FEDirect`, after
    :func:`fe_predict` at the same points."""
    sl = k.slots
    dt, beta, gamma, alpha_f = k.scheme[0], k.scheme[1], k.scheme[2], k.scheme[4]
    slot_loads(sl, forces)
    k.u_new[:] = k.u_free
    slots = sl.counts[1]
    for s in range(slots):
        coefficient = sl.loads[s]
        if coefficient == 0.0:
            continue
        dof = sl.slot_dofs[s]
        start = k.col_start[dof]
        for q in range(start, start + k.col_len[dof]):
            k.u_new[k.pool_idx[q]] += coefficient * k.pool_val[q]
    kernels.generalized_alpha_finish(k.u, k.v, k.a, k.u_new, dt, beta, gamma)
    if alpha_f != 0.0:
        k.f[:] = 0.0
        for s in range(slots):
            k.f[sl.slot_dofs[s]] += sl.loads[s]
    for s in range(slots):
        sl.now_u[s] = k.u[sl.slot_dofs[s]]
        sl.now_v[s] = k.v[sl.slot_dofs[s]]
    slot_motion(sl, u, v)
    return 0


register_kernel(FEKernel, fe_predict, fe_advance)


class FEDirect(TrackFormulation):
    """The FE track model integrated monolithically with the vehicle."""

    name = "fe"

    def __init__(
        self,
        model: FEModel,
        dt: float = 1e-5,
        *,
        scheme: GeneralizedAlpha | None = None,
        matrices: SystemMatrices | None = None,
    ) -> None:
        super().__init__(require_positive("dt", dt))
        self.model = model
        self.matrices = matrices or assemble(model)
        self.scheme = scheme or GeneralizedAlpha.newmark()
        m, c, k = self.scheme.coefficients(dt)
        pencil = DynamicStiffness.of(self.matrices.K, self.matrices.M, self.matrices.C)
        factor = pencil.combination(k, m, c)
        self._solve = factor.solve
        self._ldlt = (
            kernels.unsigned(factor.symbolic.perm),
            kernels.unsigned(factor.symbolic.lp),
            kernels.unsigned(factor.Li),
            factor.Lx,
            factor.D,
        )
        self._csr = tuple(
            kernels.csr_triple(A) for A in (self.matrices.M, self.matrices.C, self.matrices.K)
        )
        s = self.scheme
        self._coefficients = np.array([dt, s.beta, s.gamma, s.alpha_m, s.alpha_f, m, c])
        self._mapper = PointMapper(model)
        n = self.matrices.n_dofs
        self.u = np.zeros(n)
        self.v = np.zeros(n)
        self.a = np.zeros(n)
        self._f = np.zeros(n)  # load vector at the current time (used when αf ≠ 0)
        self._work = np.zeros((4, n))
        self._u_free = np.zeros(n)
        self._u_new = np.zeros(n)
        self._pool = InfluencePool(n, factor.solve, scale=1.0 - self.scheme.alpha_f)
        self._kernel: FEKernel | None = None
        self._step: tuple[ContactPoints, FloatArray, FloatArray] | None = None

    # -- contract -------------------------------------------------------------------------------
    def dofs(self, n_wheelsets: int) -> TrackDofs:
        """The FE model's dofs (Table 3)."""
        return TrackDofs(int(self.matrices.n_dofs), "FE dofs")

    def static(self, points: ContactPoints, forces: FloatArray) -> None:
        self._f[:] = self.load_map(points).scatter(as_vector(forces))
        self.u[:] = factorize_stiffness(self.matrices.K, self.model).solve(self._f)
        self.v[:] = 0.0
        self.a[:] = 0.0  # equilibrium: M a = f − C v − K u = 0
        self.time = 0.0
        self._step = None

    def state(self, points: ContactPoints) -> RailState:
        H = self.load_map(points)
        return RailState(H.gather(self.u).reshape(-1, 2), H.gather(self.v).reshape(-1, 2))

    def predict(self, points: ContactPoints) -> FloatArray:
        return self._predicted(points)[1].copy()

    def compliance(self, points: ContactPoints) -> FloatArray:
        return self._predicted(points)[2].copy()

    def advance(self, points: ContactPoints, forces: FloatArray) -> None:
        self._predicted(points)
        arrays = self._arrays(points)
        F = np.ascontiguousarray(np.asarray(forces, dtype=float).reshape(-1, 2))
        n = len(points)
        advance_kernel(self.kernel(n), *arrays, F, np.empty((n, 2)), np.empty((n, 2)))
        self.time += self.dt
        self._step = None

    def frequency_response(
        self, points: ContactPoints, frequency_hz: FloatArray
    ) -> NDArray[np.complex128]:
        """The direct FE receptance H (K − ω²M + iωC)⁻¹ Hᵀ between the points."""
        H = interpolation_matrix(self.model, points)
        pencil = DynamicStiffness.of(self.matrices.K, self.matrices.M, self.matrices.C)
        loads = H.T.toarray()
        return np.stack(
            [
                H @ pencil.at_frequency(2.0 * np.pi * f).solve(loads)
                for f in np.atleast_1d(np.asarray(frequency_hz, dtype=float))
            ]
        )

    def advance_known(self, H: LoadMap, forces: FloatArray) -> None:
        """Integrate one step under forces known before the step (one solve).

        ``H`` is the points' :class:`~turnout.track.loads.LoadMap`. Explicit couplings such as
        a co-simulation know the forces of the step in advance: A u_n+1 = b_n + (1 − αf) Hᵀ
        F_n+1 then takes one solve instead of the prediction plus one per contact dof, for the
        same end-of-step field.
        """
        F = as_vector(forces)
        s = self.scheme
        rhs = self._work[3]
        M, C, K = self._csr
        kernels.generalized_alpha_rhs(
            M, C, K, self.u, self.v, self.a, self._f, self.dt, s.beta, s.gamma, s.alpha_m,
            s.alpha_f, self._coefficients[5], self._coefficients[6], self._work[0],
            self._work[1], rhs,
        )  # fmt: skip
        H.scatter_into(rhs, F, 1.0 - s.alpha_f)
        kernels.solve_ldlt_vector(*self._ldlt, rhs, self._work[2], self._u_new)
        kernels.generalized_alpha_finish(
            self.u, self.v, self.a, self._u_new, self.dt, s.beta, s.gamma
        )
        if s.alpha_f != 0.0:
            self._f[:] = H.scatter(F)
        self.time += self.dt
        self._step = None

    def load_map(self, points: ContactPoints) -> LoadMap:
        """The compact interpolation of ``points`` on this model (see :meth:`advance_known`)."""
        return self._mapper.map(points)

    def influence_column(self, dof: int) -> tuple[IntArray, FloatArray]:
        """(rows, values) of the kept column of (1 − αf) A⁻¹ for ``dof``."""
        return self._pool.column(dof)

    # -- compiled step ---------------------------------------------------------------------------
    def kernel(self, n_points: int = 16) -> FEKernel:
        k = self._kernel
        if k is not None and k.slots.selected.size >= n_points and k.pool_idx is self._pool.idx:
            return k
        slots = k.slots if k is not None and k.slots.selected.size >= n_points else None
        M, C, K = self._csr
        self._kernel = FEKernel(
            slots or make_slots(self._mapper.tables, n_points), M, C, K, self._ldlt,
            self._coefficients, self.u, self.v, self.a, self._f, self._work, self._u_free,
            self._u_new, *self._pool.arrays(),
        )  # fmt: skip
        return self._kernel

    def prepare(self, body: IntArray, x_min: FloatArray, x_max: FloatArray) -> None:
        """Influence columns of every rail dof of the elements within the stretches."""
        self._pool.ensure(stretch_dofs(self._mapper.tables, body, x_min, x_max))

    # -- internals ------------------------------------------------------------------------------
    def _arrays(self, points: ContactPoints) -> PointArrays:
        return point_arrays(self.model.rail_names, points)

    def _predicted(self, points: ContactPoints) -> tuple[ContactPoints, FloatArray, FloatArray]:
        """(points, prediction (n, 2), compliance (2n, 2n)), made once per step."""
        if self._step is None or self._step[0] is not points:
            self._ensure_columns(self.load_map(points).dofs.ravel())
            n = len(points)
            u, c = np.empty((n, 2)), np.empty((2 * n, 2 * n))
            status = predict_kernel(self.kernel(n), *self._arrays(points), u, c)
            assert status == KERNEL_IMPLICIT, status  # the points were mapped and prepared
            self._step = (points, u, c)
        return self._step

    def _ensure_columns(self, dofs: IntArray) -> None:
        """Solve the influence columns of ``dofs`` not made yet and add them to the pool."""
        self._pool.ensure(dofs)
