"""Static correction of modal truncation: the residual flexibility of the modes left out.

A modal model cut at ω_c keeps Σ_{k≤N} φ_k φ_kᵀ/(ω_k² − ω² + …) of the receptance and drops
the quasi-static flexibility of the modes above: at frequencies well below ω_c each dropped
mode responds as its static part φ_k φ_kᵀ/ω_k², and together they are the residual

    G_res(i, j) = h_iᵀ K⁻¹ h_j − Σ_{k≤N} h_iᵀφ_k φ_kᵀh_j / ω_k²

(the mode-acceleration idea, Craig & Kurdila ch. 14). The complex modes of the reduced
state space reproduce the retained modes' static flexibility exactly at ω = 0
(Σ_j ψ_j ψ_jᵀ/(−λ_j) = Ω⁻²), so the same residual serves ``modal-complex``: its modal part is
Re Σ_j w_j P_j P_jᵀ/(−λ_j) over the table P the step already reads.

In the step the residual adds G_res F to the rail displacement at the contact points and
G_res to the one-step compliance (quasi-static: no state of its own). K⁻¹'s entries between
the dofs under the points come from a pool of K⁻¹ columns at the rail dofs
(:class:`~turnout.track.influence.InfluencePool`, made per stretch as ``fe``'s); the modal
part is summed in the same pass over the modes that refreshes the slots' compliance block,
only for slots whose dof changed. Where K⁻¹'s entry was truncated (the points lie far apart)
the modal sum approximates the same negligible value and the residual is taken as zero.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numba
import numpy as np
from numpy.typing import NDArray

from turnout.fe.assembly import SystemMatrices
from turnout.fe.dofs import RY, RZ, UY, UZ
from turnout.fe.model import FEModel
from turnout.fe.solvers import factorize_stiffness
from turnout.track.base import KERNEL_NOT_PREPARED, ContactPoints, FloatArray, IntArray
from turnout.track.influence import InfluencePool, column_value, stretch_dofs
from turnout.track.loads import PointMapper, interpolation_matrix

STATIC_TRUNCATION = 1e-10
"""K⁻¹ entries below this fraction of a column's largest are dropped (the residual is ~1 % of
the static flexibility at a 2 kHz cut-off: 1e-10 keeps it to ~1e-8 of itself)."""


def rail_dofs(model: FEModel) -> NDArray[np.int64]:
    """Sorted active dofs of the rail nodes (the only ones a contact point touches)."""
    index = model.dofs.index
    dofs = [index[model.rail(r).nodes][:, [UY, UZ, RY, RZ]].ravel() for r in model.rail_names]
    all_dofs = np.unique(np.concatenate(dofs))
    return all_dofs[all_dofs >= 0].astype(np.int64)


class ResidualKernel(NamedTuple):
    """The static correction's part of a modal kernel state (``on`` [0] = 0: none; the
    arrays are then empty and the compiled step skips it).

    ``start``/``length``/``idx``/``val``: the K⁻¹ column pool; ``weights`` (k,) the modal
    table's static weights (1/ω² real, w_j/(−λ_j) complex); ``block`` (s, s) the residual
    between the slots' dofs, ``old_block`` scratch; ``forces`` (n, 2) the last step's point
    forces (for the rate of the residual displacement); ``dt`` (1,)."""

    on: IntArray
    start: IntArray
    length: IntArray
    idx: IntArray
    val: FloatArray
    weights: NDArray
    block: FloatArray
    old_block: FloatArray
    forces: FloatArray
    dt: FloatArray


class ResidualFlexibility:
    """The residual flexibility of a modal model's retained modes (module docstring).

    Args:
        model, matrices: the FE model and its assembled matrices (K is factorised once).
        table: (rows, k) the modal table the kernel reads (real shapes or complex P).
        row_of: (n_dofs,) the table's row of each dof (−1: none).
        weights: (k,) static weights of the table's columns: Re Σ_j T_sj w_j T_tj is the
            retained modes' static flexibility between dofs s and t.
        rails: the rail dofs (the pool's rows).
    """

    def __init__(
        self,
        model: FEModel,
        matrices: SystemMatrices,
        table: NDArray,
        row_of: IntArray,
        weights: NDArray,
        rails: IntArray,
    ) -> None:
        self.model = model
        self._factor = factorize_stiffness(matrices.K, model)
        self._table, self._row_of = table, row_of
        self.weights = np.ascontiguousarray(weights)
        self.pool = InfluencePool(
            matrices.n_dofs, self._factor.solve, rows=np.sort(rails), truncation=STATIC_TRUNCATION
        )
        self._mapper = PointMapper(model)
        self._scratch: tuple[FloatArray, FloatArray, FloatArray] | None = None

    def prepare(self, body: IntArray, x_min: FloatArray, x_max: FloatArray) -> None:
        """The K⁻¹ columns of every rail dof within the stretches."""
        self.pool.ensure(stretch_dofs(self._mapper.tables, body, x_min, x_max))

    def ensure_points(self, points: ContactPoints) -> None:
        """The K⁻¹ columns of the dofs under ``points``."""
        self.pool.ensure(self._mapper.map(points).dofs.ravel())

    def at(self, points: ContactPoints) -> FloatArray:
        """(2n, 2n) G_res between the points (rows y₀, z₀, y₁, …), by a direct solve: the
        independent check of what the kernel assembles from the pool."""
        H = interpolation_matrix(self.model, points)
        static = H @ self._factor.solve(H.T.toarray()).reshape(H.shape[1], -1)
        rows = self._row_of[H.indices]
        T = np.zeros((H.shape[0], self._table.shape[1]), dtype=self._table.dtype)
        for r in range(H.shape[0]):
            for q in range(H.indptr[r], H.indptr[r + 1]):
                T[r] += H.data[q] * self._table[rows[q]]
        modal = np.real((T * self.weights) @ T.T)
        out = np.asarray(static - modal)
        return 0.5 * (out + out.T)

    def kernel(self, n_points: int, dt: float, fresh: bool) -> ResidualKernel:
        """The kernel part for ``n_points`` points over the pool as it is now; the residual
        block and the last forces outlive a kernel remade for a grown pool (they follow the
        slots), and are new with new slots (``fresh``)."""
        s = 8 * n_points
        if fresh or self._scratch is None or self._scratch[2].shape[0] != n_points:
            self._scratch = (np.zeros((s, s)), np.zeros((s, s)), np.zeros((n_points, 2)))
        return ResidualKernel(
            np.ones(1, np.int64), *self.pool.arrays(), self.weights, *self._scratch,
            np.array([dt]),
        )  # fmt: skip

    def set_forces(self, forces: FloatArray) -> None:
        """The last forces (n, 2) at the points, as after a static start under them."""
        if self._scratch is not None and self._scratch[2].shape == np.shape(forces):
            self._scratch[2][:] = forces


def no_residual(dtype: np.dtype[Any] | type) -> ResidualKernel:
    """The kernel part of a formulation without the correction (same numba type)."""
    e = np.zeros(0, np.int64)
    return ResidualKernel(
        np.zeros(1, np.int64), e, e, e, np.zeros(0), np.zeros(0, dtype), np.zeros((0, 0)),
        np.zeros((0, 0)), np.zeros((0, 2)), np.zeros(1),
    )  # fmt: skip


@numba.njit(cache=True, nogil=True)
def residual_refresh(sl, mt, r):
    """After :func:`~turnout.track.slots.map_slots` changed the slots: the residual between
    them, kept entries moved to their new slots, the rows of new slots made (K⁻¹ from the
    pool minus the retained modes' static part, one pass over the modes). Returns 0 or
    :data:`KERNEL_NOT_PREPARED` (a dof whose K⁻¹ column is not in the pool)."""
    slots, old = sl.counts[1], sl.counts[3]
    for s in range(slots):
        if r.start[sl.slot_dofs[s]] < 0:
            return KERNEL_NOT_PREPARED
    r.old_block[:old, :old] = r.block[:old, :old]
    for s in range(slots):
        if sl.source[s] >= 0:
            for t in range(slots):
                if sl.source[t] >= 0:
                    r.block[s, t] = r.old_block[sl.source[s], sl.source[t]]
    k = mt.table.shape[1]
    columns = mt.columns[: k * slots].reshape((k, slots))
    row = sl.row
    for s in range(slots):
        if sl.source[s] >= 0:
            continue
        row[:slots] = 0.0
        for j in range(k):
            a = columns[j, s] * r.weights[j]
            for t in range(slots):
                row[t] += (a * columns[j, t]).real
        for t in range(slots):
            static = column_value(r.start, r.length, r.idx, r.val, sl.slot_dofs[t], sl.slot_dofs[s])
            value = static - row[t] if static != 0.0 else 0.0
            r.block[s, t] = value
            r.block[t, s] = value
    return 0


@numba.njit(cache=True, nogil=True)
def residual_compliance(sl, r, c):
    """Add the residual between the active points to their compliance ``c`` (2n, 2n)."""
    n = sl.counts[0]
    w = sl.point_weights
    for i in range(n):
        p = sl.selected[i]
        for d in range(2):
            for j in range(n):
                q = sl.selected[j]
                for e in range(2):
                    acc = 0.0
                    for m in range(4):
                        row = 8 * i + 4 * d + m
                        for m2 in range(4):
                            acc += w[i, d, m] * w[j, e, m2] * r.block[row, 8 * j + 4 * e + m2]
                    c[2 * p + d, 2 * q + e] += acc


@numba.njit(cache=True, nogil=True)
def residual_motion(sl, r, forces):
    """Add G_res F to the slots' displacement and G_res (F − F_prev)/Δt to their velocity
    (the quasi-static response follows the load), then keep ``forces`` as F_prev."""
    slots = sl.counts[1]
    n = sl.counts[0]
    change = sl.row
    for i in range(n):
        p = sl.selected[i]
        for d in range(2):
            for m in range(4):
                change[8 * i + 4 * d + m] = sl.point_weights[i, d, m] * (
                    forces[p, d] - r.forces[p, d]
                )
    rate = 1.0 / r.dt[0]
    for s in range(slots):
        du = 0.0
        dv = 0.0
        for t in range(slots):
            du += r.block[s, t] * sl.loads[t]
            dv += r.block[s, t] * change[t]
        sl.now_u[s] += du
        sl.now_v[s] += dv * rate
    r.forces[:] = forces
