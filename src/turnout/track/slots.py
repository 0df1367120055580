"""The dofs under the contact points (*slots*) and what the compiled steps keep per slot.

A set of n active contact points touches 2n × 4 dofs (two directions, Hermite weights on the
two nodes of the loaded element): slot 8i + 4d + m is dof m of direction d of active point i.
At vehicle speeds a point stays on one rail element for hundreds of steps, so the step's
one-step compliance between the slots (``block``: a block of the inverse effective matrix for
``fe``, Re Σ_j φ_j(s) w_j φ_j(t) over the modes for the modal formulations) is kept, and
refreshed only for the slots whose dof changed; a slot whose dof another slot held before (a
point moving onto the next element keeps one node) takes that slot's data (``source``).

:class:`Slots` and :func:`map_slots`, :func:`slot_outputs`, :func:`slot_loads`,
:func:`slot_motion` serve every FE-based kernel; :class:`ModalTable` and :func:`refresh_modal`
add the modal table's rows at the slots (``columns`` (k, s), one pass per step).
"""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np
from numpy.typing import NDArray

from turnout.track import kernels
from turnout.track.base import KERNEL_NOT_PREPARED, KERNEL_OFF_RAIL
from turnout.track.loads import MapperTables, map_point


class Slots(NamedTuple):
    """Slot state of a compiled kernel (module docstring).

    ``counts`` = (active points, slots, 1 if ``prediction`` holds the load-free prediction at
    the slots, the slots before the last change); per slot its dof, the values a kernel reads
    or writes there (``prediction``, ``now_u``, ``now_v``, ``loads``), and ``source`` the slot
    it took its data from in the last refresh (−1: new); ``previous``, ``old_block`` and
    ``row`` are scratch for a refresh.
    """

    mapper: MapperTables
    selected: NDArray[np.int64]
    point_dofs: NDArray[np.int64]
    point_weights: NDArray[np.float64]
    slot_dofs: NDArray[np.int64]
    block: NDArray[np.float64]
    counts: NDArray[np.int64]
    prediction: NDArray[np.float64]
    now_u: NDArray[np.float64]
    now_v: NDArray[np.float64]
    loads: NDArray[np.float64]
    source: NDArray[np.int64]
    previous: NDArray[np.int64]
    old_block: NDArray[np.float64]
    row: NDArray[np.float64]


class ModalTable(NamedTuple):
    """A modal table at the slots: ``table`` (rows, k) real or complex, ``row_of`` (n_dofs,)
    the row of each FE dof (−1: none), ``pair_weights`` (k,) the w_j of the block,
    ``columns`` the table's rows at the s current slots, packed as a (k, s) array in the
    first k·s entries (:func:`slot_columns`: a step's pass over them streams one contiguous
    block; a (k, s_max) array with s < s_max columns in use costs up to twice as much),
    ``old_columns`` scratch of the same size."""

    table: NDArray
    row_of: NDArray[np.int64]
    pair_weights: NDArray
    columns: NDArray
    old_columns: NDArray


def make_slots(mapper: MapperTables, n_points: int) -> Slots:
    """Empty slots for up to ``n_points`` active points."""
    s = 8 * n_points
    return Slots(
        mapper, np.zeros(n_points, np.int64), np.zeros((n_points, 2, 4), np.int64),
        np.zeros((n_points, 2, 4)), np.full(s, -1, np.int64), np.zeros((s, s)),
        np.zeros(4, np.int64), np.zeros(s), np.zeros(s), np.zeros(s), np.zeros(s),
        np.full(s, -1, np.int64), np.full(s, -1, np.int64), np.zeros((s, s)), np.zeros(s),
    )  # fmt: skip


def make_modal_table(
    table: NDArray, row_of: NDArray[np.int64], pair_weights: NDArray, n_points: int
) -> ModalTable:
    """The modal table's slot columns for up to ``n_points`` active points."""
    size = table.shape[1] * 8 * n_points
    return ModalTable(
        table, row_of, np.ascontiguousarray(pair_weights),
        np.zeros(size, dtype=table.dtype), np.zeros(size, dtype=table.dtype),
    )  # fmt: skip


@numba.njit(cache=True, nogil=True)
def map_slots(sl, body, x, active, available):
    """Map the active points and make their slots; ``available`` (n_dofs,) is ≥ 0 for the
    dofs the kernel has data for. Returns 1 if a slot changed (then ``source`` says where
    each slot's data come from, the kept entries of ``block`` are in place and the
    prediction is marked invalid), 0 if not, or a negative kernel error."""
    n = 0
    for p in range(active.size):
        if active[p]:
            if not map_point(sl.mapper, body[p], x[p], sl.point_dofs[n], sl.point_weights[n]):
                return KERNEL_OFF_RAIL
            sl.selected[n] = p
            n += 1
    slots = 8 * n
    old = sl.counts[1]
    changed = slots != old
    if not changed:
        for i in range(n):
            for d in range(2):
                for m in range(4):
                    if sl.slot_dofs[8 * i + 4 * d + m] != sl.point_dofs[i, d, m]:
                        changed = True
    sl.counts[0] = n
    if not changed:
        return 0
    for s in range(old):
        sl.previous[s] = sl.slot_dofs[s]
    sl.old_block[:old, :old] = sl.block[:old, :old]
    for i in range(n):
        for d in range(2):
            for m in range(4):
                s = 8 * i + 4 * d + m
                dof = sl.point_dofs[i, d, m]
                if available[dof] < 0:
                    return KERNEL_NOT_PREPARED
                sl.slot_dofs[s] = dof
                sl.source[s] = -1
                for t in range(old):
                    if sl.previous[t] == dof:
                        sl.source[s] = t
                        break
    for s in range(slots):  # kept slots keep their block entries
        if sl.source[s] >= 0:
            for t in range(slots):
                if sl.source[t] >= 0:
                    sl.block[s, t] = sl.old_block[sl.source[s], sl.source[t]]
    sl.counts[1] = slots
    sl.counts[2] = 0
    sl.counts[3] = old
    return 1


@numba.njit(cache=True, nogil=True)
def slot_columns(mt, slots):
    """The (k, slots) view of the packed columns."""
    k = mt.table.shape[1]
    return mt.columns[: k * slots].reshape((k, slots))


@numba.njit(cache=True, nogil=True)
def refresh_modal(sl, mt):
    """After :func:`map_slots` changed the slots: the table's columns at them, and the block
    rows of the new slots, Re Σ_j columns[j, s] w_j columns[j, t] (one pass over the modes)."""
    slots, old = sl.counts[1], sl.counts[3]
    k = mt.table.shape[1]
    columns = slot_columns(mt, slots)
    if slots == old:  # in place: the columns that move, saved before their place is reused
        saved = mt.old_columns[: k * slots].reshape((k, slots))
        for s in range(slots):
            t = sl.source[s]
            if t >= 0 and t != s:
                for j in range(k):
                    saved[j, s] = columns[j, t]
        for s in range(slots):
            t = sl.source[s]
            if t < 0:
                row = mt.row_of[sl.slot_dofs[s]]
                for j in range(k):
                    columns[j, s] = mt.table[row, j]
            elif t != s:
                for j in range(k):
                    columns[j, s] = saved[j, s]
    else:  # another number of slots: repacked from a copy of the old layout
        mt.old_columns[: k * old] = mt.columns[: k * old]
        before = mt.old_columns[: k * old].reshape((k, old))
        for j in range(k):
            for s in range(slots):
                t = sl.source[s]
                columns[j, s] = before[j, t] if t >= 0 else mt.table[mt.row_of[sl.slot_dofs[s]], j]
    row = sl.row
    for s in range(slots):
        if sl.source[s] >= 0:
            continue
        row[:slots] = 0.0
        for j in range(k):
            a = columns[j, s] * mt.pair_weights[j]
            for t in range(slots):
                row[t] += (a * columns[j, t]).real
        for t in range(slots):
            sl.block[s, t] = row[t]
            sl.block[t, s] = row[t]


@numba.njit(cache=True, nogil=True)
def slot_outputs(sl, u, c):
    """The prediction at the points ``u`` (n, 2) and the compliance ``c`` (2n, 2n) from the
    slots' prediction and block (zero at inactive points)."""
    u[:] = 0.0
    c[:] = 0.0
    n = sl.counts[0]
    w = sl.point_weights
    for i in range(n):
        p = sl.selected[i]
        for d in range(2):
            acc = 0.0
            for m in range(4):
                acc += w[i, d, m] * sl.prediction[8 * i + 4 * d + m]
            u[p, d] = acc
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
                            acc += w[i, d, m] * w[j, e, m2] * sl.block[row, 8 * j + 4 * e + m2]
                    c[2 * p + d, 2 * q + e] = acc


@numba.njit(cache=True, nogil=True)
def slot_loads(sl, forces):
    """The slots' loads (Hermite weights × the point forces (n, 2)) into ``sl.loads``."""
    for i in range(sl.counts[0]):
        p = sl.selected[i]
        for d in range(2):
            for m in range(4):
                sl.loads[8 * i + 4 * d + m] = sl.point_weights[i, d, m] * forces[p, d]


@numba.njit(cache=True, nogil=True)
def slot_motion(sl, u, v):
    """Rail displacement ``u`` and velocity ``v`` (n, 2) at the points from the slots'
    ``now_u``, ``now_v`` (zero at inactive points)."""
    u[:] = 0.0
    v[:] = 0.0
    for i in range(sl.counts[0]):
        p = sl.selected[i]
        for d in range(2):
            au = 0.0
            av = 0.0
            for m in range(4):
                w = sl.point_weights[i, d, m]
                au += w * sl.now_u[8 * i + 4 * d + m]
                av += w * sl.now_v[8 * i + 4 * d + m]
            u[p, d] = au
            v[p, d] = av


def hermite_rows(values: NDArray[np.float64], weights: NDArray[np.float64]) -> NDArray:
    """(2n,) Σ_k w_rk values[4r+k]: slot values combined into the rows of the points."""
    out = np.empty(weights.shape[0])
    kernels.hermite_rows(values, weights, out)
    return out
