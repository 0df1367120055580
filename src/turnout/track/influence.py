"""A pool of sparse influence columns A⁻¹ e_d of one factorised matrix, made per rail stretch.

The compiled steps read entries of an inverse between the dofs under the contact points:
``fe`` the inverse effective matrix (its one-step compliance), the modal formulations' static
correction the inverse stiffness K⁻¹ (the residual flexibility of the truncated modes). The
points visit a few hundred rail dofs per block of steps, so the columns of those dofs are
solved when the loop announces the stretch (:meth:`InfluencePool.prepare`, 64 right-hand sides
per solve) and kept, truncated where they have decayed, in one flat pool the kernels index.
"""

from __future__ import annotations

from collections.abc import Callable

import numba
import numpy as np
from numpy.typing import NDArray

from turnout.track.loads import MapperTables

IntArray = NDArray[np.int64]
FloatArray = NDArray[np.float64]

TRUNCATION = 1e-14
"""Entries of an influence column below this fraction of its largest are dropped."""


@numba.njit(cache=True, nogil=True)
def column_value(col_start, col_len, pool_idx, pool_val, column, dof):
    """Entry ``dof`` of the influence column of dof ``column`` (0 outside its kept rows)."""
    start = col_start[column]
    rows = pool_idx[start : start + col_len[column]]
    at = np.searchsorted(rows, dof)
    if at < rows.size and rows[at] == dof:
        return pool_val[start + at]
    return 0.0


def stretch_dofs(
    tables: MapperTables, body: IntArray, x_min: FloatArray, x_max: FloatArray
) -> IntArray:
    """Every rail dof of the elements of rail bodies ``body`` within ``x_min`` … ``x_max``."""
    dofs = []
    for b, lo, hi in zip(body.tolist(), x_min.tolist(), x_max.tolist(), strict=True):
        s = tables.s[tables.offsets[b] : tables.offsets[b + 1]]
        first = max(int(np.searchsorted(s, lo, side="right")) - 1, 0)
        last = min(int(np.searchsorted(s, hi, side="left")), s.size - 1)
        nodes = np.arange(tables.offsets[b] + first, tables.offsets[b] + last + 1)
        dofs.append(tables.dofs[:, nodes].ravel())
    return np.concatenate(dofs) if dofs else np.zeros(0, np.int64)


class InfluencePool:
    """Columns ``scale`` A⁻¹ e_d, solved on demand and kept sparse.

    Args:
        n_dofs: the matrix's size.
        solve: A⁻¹ B for a dense (n_dofs, k) B (a factorisation's solve).
        scale: factor applied to every column.
        rows: the only rows kept (sorted dofs; None: all): the static correction reads its
            columns at rail dofs only, and K⁻¹ decays slowly elsewhere.
        truncation: entries below this fraction of a column's largest are dropped.

    Column of dof d: ``idx``/``val`` [start[d] : start[d] + length[d]], sorted rows
    (start −1: not made yet). The arrays are replaced when the pool grows: a kernel state
    holding them is remade then (``idx`` identity).
    """

    def __init__(
        self,
        n_dofs: int,
        solve: Callable[[FloatArray], FloatArray],
        *,
        scale: float = 1.0,
        rows: IntArray | None = None,
        truncation: float = TRUNCATION,
    ) -> None:
        self.n_dofs = n_dofs
        self._solve = solve
        self.scale = scale
        self.rows = None if rows is None else np.asarray(rows, dtype=np.int64)
        self.truncation = truncation
        self.start = np.full(n_dofs, -1, dtype=np.int64)
        self.length = np.zeros(n_dofs, dtype=np.int64)
        self.idx = np.zeros(0, dtype=np.int64)
        self.val = np.zeros(0)
        self.used = 0

    def arrays(self) -> tuple[IntArray, IntArray, IntArray, FloatArray]:
        """(start, length, idx, val): what a kernel state holds."""
        return self.start, self.length, self.idx, self.val

    def column(self, dof: int) -> tuple[IntArray, FloatArray]:
        """(rows, values) of the kept column of ``dof`` (solved if needed)."""
        self.ensure(np.array([dof]))
        start, length = int(self.start[dof]), int(self.length[dof])
        return self.idx[start : start + length], self.val[start : start + length]

    def ensure(self, dofs: IntArray) -> None:
        """Solve the columns of ``dofs`` not made yet and add them to the pool."""
        dofs = np.asarray(dofs, dtype=np.int64)
        missing = np.unique(dofs[self.start[dofs] < 0])
        if missing.size == 0:
            return
        n = self.n_dofs
        for chunk in np.array_split(missing, max(1, missing.size // 64)):
            E = np.zeros((n, chunk.size))
            E[chunk, np.arange(chunk.size)] = 1.0
            Z = self.scale * self._solve(E).reshape(n, chunk.size)
            if self.rows is not None:
                Z = Z[self.rows]
            for j, dof in enumerate(chunk.tolist()):
                column = Z[:, j]
                keep = np.flatnonzero(np.abs(column) > self.truncation * np.abs(column).max())
                rows = keep if self.rows is None else self.rows[keep]
                self._append(dof, rows, column[keep])

    def _append(self, dof: int, rows: IntArray, values: FloatArray) -> None:
        end = self.used + rows.size
        if end > self.idx.size:  # grow geometrically; kernel states are remade
            size = max(2 * self.idx.size, end, 1 << 16)
            self.idx = np.concatenate([self.idx[: self.used], np.zeros(size - self.used, np.int64)])
            self.val = np.concatenate([self.val[: self.used], np.zeros(size - self.used)])
        self.idx[self.used : end] = rows
        self.val[self.used : end] = values
        self.start[dof] = self.used
        self.length[dof] = rows.size
        self.used = end
