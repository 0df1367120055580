"""Driving-point receptance and static stiffness of many rail points of an FE model, fast.

The co-running tuning needs only the *point* receptance hᵀ A(ω)⁻¹ h of each tuning point (h its
Hermite load vector, A = K − ω² M + iω C), never the transfer terms. With the LDLᵀ
factorisation P A Pᵀ = L D Lᵀ of :mod:`turnout.fe.ldlt` (complex symmetric: transposes, no
conjugates) that is yᵀ D⁻¹ y with L y = P h. A load vector has at most four non-zeros, and the
non-zeros of y are the union of their elimination-tree paths to the root (Gilbert's theorem), a
few hundred of the ~20,000 dofs of a turnout: the forward solve restricted to that reach costs a
few microseconds per point, against milliseconds for the dense solve of one column. One
numeric factorisation per frequency is shared by every point, rail and direction.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numba
import numpy as np
from numpy.typing import NDArray

from turnout.errors import InputError
from turnout.fe.assembly import SystemMatrices
from turnout.fe.interpolation import PointMap
from turnout.fe.ldlt import LDLT
from turnout.fe.solvers import DynamicStiffness


@numba.njit(cache=True, nogil=True)
def _point_inverse(lp, Li, Lx, D, parent, rows, weights, out):  # pragma: no cover - compiled
    n = D.shape[0]
    y = np.zeros(n, dtype=Lx.dtype)
    mark = np.full(n, -1, dtype=np.int64)
    reach = np.empty(n, dtype=np.int64)
    for q in range(rows.shape[0]):
        count = 0
        for a in range(rows.shape[1]):
            i = rows[q, a]
            if i < 0:
                continue
            y[i] += weights[q, a]
            while i != -1 and mark[i] != q:
                mark[i] = q
                reach[count] = i
                count += 1
                i = parent[i]
        path = np.sort(reach[:count])  # ancestors have higher numbers: a topological order
        for j in path:
            yj = y[j]
            for p in range(lp[j], lp[j + 1]):
                y[Li[p]] -= Lx[p] * yj
        acc = y[0] * 0.0
        for j in path:
            acc += y[j] * y[j] / D[j]
            y[j] = 0.0
        out[q] = acc


def point_inverse(factor: LDLT, maps: PointMap) -> NDArray:
    """hᵢᵀ A⁻¹ hᵢ for every point i of ``maps`` (one row per point), A the factorised matrix."""
    symbolic = factor.symbolic
    inverse = np.empty(symbolic.n, dtype=np.int64)
    inverse[symbolic.perm] = np.arange(symbolic.n)
    rows = np.where(maps.dofs >= 0, inverse[np.maximum(maps.dofs, 0)], -1)
    out = np.empty(rows.shape[0], dtype=factor.D.dtype)
    _point_inverse(
        symbolic.lp,
        factor.Li,
        factor.Lx,
        factor.D,
        symbolic.parent,
        np.ascontiguousarray(rows),
        np.ascontiguousarray(maps.weights, dtype=float),
        out,
    )
    return out


def stack(maps: Sequence[PointMap]) -> PointMap:
    """One map holding the rows of several."""
    return PointMap(
        dofs=np.concatenate([m.dofs for m in maps]),
        weights=np.concatenate([m.weights for m in maps]),
    )


def point_receptances(
    matrices: SystemMatrices,
    maps: PointMap,
    frequency_hz: NDArray[np.float64],
    *,
    progress: Callable[[int, int], None] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.complex128]]:
    """Static stiffness (m,) [N/m] and point receptance (m, f) [m/N] of each row of ``maps``.

    The same numbers as :func:`turnout.analysis.static.stiffness_along` and the diagonal of
    :func:`turnout.analysis.receptance.receptance`, at one factorisation per frequency.
    """
    frequency_hz = np.atleast_1d(np.asarray(frequency_hz, dtype=float))
    if np.any(frequency_hz <= 0) or not np.all(np.isfinite(frequency_hz)):
        raise InputError("frequency_hz", frequency_hz.tolist(), "finite frequencies > 0 Hz")
    pencil = DynamicStiffness.of(matrices.K, matrices.M, matrices.C)
    static = pencil.static()
    if static.n_free:  # a point on a free motion has no static stiffness: an error, not 1e-8
        static.require_supported(maps.matrix(matrices.n_dofs).T)
    compliance = point_inverse(static.factor, maps).real
    values = np.empty((maps.dofs.shape[0], frequency_hz.size), dtype=complex)
    for i, f in enumerate(frequency_hz):
        values[:, i] = point_inverse(pencil.at_frequency(2.0 * np.pi * f), maps)
        if progress is not None:
            progress(i + 1, frequency_hz.size)
    return 1.0 / compliance, values
