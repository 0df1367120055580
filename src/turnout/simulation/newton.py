"""The wheel–rail forces of a step, consistent with the track's end-of-step response (compiled).

At the end of a step the rail under pair i is at u_i = p_i + Σ_j C_ij F_j (the track's load-free
prediction and its one-step compliance), and the contact gives the rail forces F = G(u) from
the wheels' poses. The implicit (monolithic) coupling solves F = G(p + C F) by Newton's method
over the *active* pairs, with the contact's Jacobian dG/du taken by finite differences (per pair
a 2 × 2 block: lateral and vertical rail displacement) and kept over steps while it serves:
with |dG/du · C| ~ 1e-3 at the time steps of vehicle–track simulation an outdated Jacobian
costs no extra iteration, and the loop refreshes it when a solve needs more than two or a pair
enters or leaves. The Newton matrix I − J C is inverted once per step. With an explicit
(staggered) track, such as the co-simulation, it is one evaluation on the predicted rail.
"""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np
from numpy.typing import NDArray

from turnout.contact.geometry import N_FIELDS
from turnout.contact.kp_step import KPSurfaces, KPWork, kp_work
from turnout.contact.sliced_contact import window_wheel_contact
from turnout.contact.wheel_rail import N_RAIL, RAIL_DY, RAIL_DZ, T_RY, T_RZ

FloatArray = NDArray[np.float64]

STEP_M = 1e-9
"""Finite-difference step of the rail displacement [m] (the Hertz approach is ~70 µm)."""


class NewtonWork(NamedTuple):
    """Scratch and kept state of :func:`solve_pair_forces` for n pairs: ``jac`` (n, 2, 2)
    the pairs' dG/du blocks, ``inverse`` (2n, 2n) of the Newton matrix I − J C over the
    active pairs (``chosen`` [: counts[0]]) and ``norm`` [0] = ‖J C‖∞, all kept between
    refreshes; the last step's forces and active pairs (``previous``, ``previous_active``,
    valid where ``counts`` [1] is 1); work arrays."""

    jac: FloatArray
    inverse: FloatArray
    chosen: NDArray[np.int64]
    counts: NDArray[np.int64]
    previous: FloatArray
    previous_active: NDArray[np.bool_]
    norm: FloatArray
    rail: FloatArray
    shifted: FloatArray
    g: FloatArray
    probe: FloatArray
    residual: FloatArray
    geo: FloatArray
    work: FloatArray
    kp: KPWork


def newton_work(n_pairs: int, surfaces: KPSurfaces) -> NewtonWork:
    """Scratch for ``n_pairs`` pairs on ``surfaces`` (the contact's, for its KP scratch)."""
    return NewtonWork(
        np.zeros((n_pairs, 2, 2)), np.zeros((2 * n_pairs, 2 * n_pairs)),
        np.zeros(n_pairs, np.int64), np.zeros(2, np.int64), np.zeros(2 * n_pairs),
        np.zeros(n_pairs, np.bool_), np.zeros(1), np.zeros((n_pairs, N_RAIL)),
        np.zeros((n_pairs, N_RAIL)), np.zeros(2 * n_pairs), np.zeros(2 * n_pairs),
        np.zeros(2 * n_pairs), np.zeros((2, N_FIELDS)), np.zeros((2, N_FIELDS)),
        kp_work(surfaces),
    )  # fmt: skip


@numba.njit(cache=True, nogil=True)
def evaluate_pairs(
    ck, ids, xs, active, sides, speed, curvature, x, ws, rail, cand, total, g, geo, work, kw
):  # fmt: skip
    """Contact of every active pair (inactive: zero); rail forces (y, z per pair) into ``g``
    (2n,). ``ids``, ``xs`` (n, 2): each pair's slice window (:func:`~turnout.simulation.pairs.
    pair_window`); ``geo``, ``work``, ``kw``: scratch of :func:`window_wheel_contact`. Returns the
    number of pairs whose pose fell outside the tables' grid."""
    grid = ck.grid
    outside = 0
    for i in range(sides.size):
        if not active[i]:
            cand[i] = 0.0
            total[i] = 0.0
            g[2 * i] = 0.0
            g[2 * i + 1] = 0.0
            continue
        status = window_wheel_contact(
            xs[i, 0], xs[i, 1], ck.store[ids[i, 0]], ck.store[ids[i, 1]], grid[0], grid[1],
            grid[2], grid[3], ck.htab, ck.hdu, ck.ftab, ck.params, ck.surfaces, ids[i, 0],
            ids[i, 1], sides[i], speed, curvature[i], x[i], ws[i], rail[i], cand[i], total[i],
            geo, work, kw,
        )  # fmt: skip
        if status & 1:
            outside += 1
        g[2 * i] = total[i, T_RY]
        g[2 * i + 1] = total[i, T_RZ]
    return outside


@numba.njit(cache=True, nogil=True)
def _displace(rail0, compliance, forces, chosen, m, rail):
    """rail = rail0 + C F over the chosen pairs (their 2m rows)."""
    for a in range(m):
        i = chosen[a]
        for r in range(2):
            acc = 0.0
            row = 2 * i + r
            for b in range(m):
                j = chosen[b]
                acc += compliance[row, 2 * j] * forces[2 * j]
                acc += compliance[row, 2 * j + 1] * forces[2 * j + 1]
            if r == 0:
                rail[i, RAIL_DY] = rail0[i, RAIL_DY] + acc
            else:
                rail[i, RAIL_DZ] = rail0[i, RAIL_DZ] + acc


@numba.njit(cache=True, nogil=True)
def solve_pair_forces(
    ck, ids, xs, active, sides, speed, curvature, x, ws, rail0, compliance, implicit, forces,
    cand, total, tolerance_n, max_iterations, nw, refresh,
):  # fmt: skip
    """Rail forces ``forces`` (2n,) (y, z per pair; the initial guess on entry; zero for
    inactive pairs) with F = G(rail0 + C F); fills ``cand`` (n, 2, N_CAND) and ``total``
    (n, N_TOTAL) at the solution. ``rail0`` (n, N_RAIL): the rail state without the step's
    forces; ``nw``: :class:`NewtonWork`, whose Jacobian blocks and Newton matrix are remade
    at the initial guess if ``refresh`` (they must be whenever the active pairs change).
    Returns (iterations, pairs outside the tables' grid)."""
    n = sides.size
    rail, g, geo, work = nw.rail, nw.g, nw.geo, nw.work
    rail[:] = rail0
    if not implicit:
        outside = evaluate_pairs(
            ck, ids, xs, active, sides, speed, curvature, x, ws, rail, cand, total, g, geo, work,
            nw.kp,
        )  # fmt: skip
        forces[:] = g
        return 0, outside
    chosen = nw.chosen
    m = 0
    same = nw.counts[1] == 1
    for i in range(n):
        same = same and active[i] == nw.previous_active[i]
        nw.previous_active[i] = active[i]
        if active[i]:
            chosen[m] = i
            m += 1
        else:
            forces[2 * i] = 0.0
            forces[2 * i + 1] = 0.0
    # the guess: the forces extrapolated over the step from the last two (they vary smoothly
    # between steps of 10 µs), where the same pairs were active in the last step
    for a in range(m):
        for r in range(2):
            j = 2 * chosen[a] + r
            now = forces[j]
            if same:
                forces[j] = 2.0 * now - nw.previous[j]
            nw.previous[j] = now
    nw.counts[1] = 1
    if refresh or m != nw.counts[0]:
        nw.counts[0] = m
        _refresh(ck, ids, xs, active, sides, speed, curvature, x, ws, rail0, compliance,
                 forces, cand, total, nw, m)  # fmt: skip
    inverse, residual = nw.inverse, nw.residual
    iterations = 0
    outside = 0
    while iterations < max_iterations:
        iterations += 1
        _displace(rail0, compliance, forces, chosen, m, rail)
        outside = evaluate_pairs(
            ck, ids, xs, active, sides, speed, curvature, x, ws, rail, cand, total, g, geo, work,
            nw.kp,
        )  # fmt: skip
        largest = 0.0
        for a in range(m):
            i = chosen[a]
            for r in range(2):
                residual[2 * a + r] = forces[2 * i + r] - g[2 * i + r]
                largest = max(largest, abs(residual[2 * a + r]))
        if largest <= tolerance_n:
            break
        change = 0.0
        for a in range(m):
            i = chosen[a]
            for r in range(2):
                acc = 0.0
                for b in range(2 * m):
                    acc += inverse[2 * a + r, b] * residual[b]
                forces[2 * i + r] -= acc
                change = max(change, abs(acc))
        # after this update the residual is (J − J_kept) C ΔF: with the kept Jacobian off by
        # no more than itself, at most ‖J C‖ |ΔF| (twice that for the step's change of C);
        # below the tolerance the update is the solution and a further evaluation would only
        # confirm it (its contact details are those of the guess, within the tolerance)
        if 2.0 * nw.norm[0] * change <= tolerance_n:
            break
    return iterations, outside


@numba.njit(cache=True, nogil=True)
def _refresh(
    ck, ids, xs, active, sides, speed, curvature, x, ws, rail0, compliance, forces, cand, total,
    nw, m,
):  # fmt: skip
    """The pairs' dG/du blocks at the current guess, by finite differences, and the inverse
    of I − J C over the ``m`` chosen pairs (kept until the next refresh: an outdated one only
    slows the iteration by the change of J C, ~1e-3 of it)."""
    rail, shifted, g, probe, jac = nw.rail, nw.shifted, nw.g, nw.probe, nw.jac
    chosen = nw.chosen
    _displace(rail0, compliance, forces, chosen, m, rail)
    evaluate_pairs(
        ck, ids, xs, active, sides, speed, curvature, x, ws, rail, cand, total, g, nw.geo,
        nw.work, nw.kp,
    )  # fmt: skip
    for column, axis in ((0, RAIL_DY), (1, RAIL_DZ)):
        shifted[:] = rail
        for a in range(m):
            shifted[chosen[a], axis] += STEP_M
        evaluate_pairs(
            ck, ids, xs, active, sides, speed, curvature, x, ws, shifted, cand, total, probe,
            nw.geo, nw.work, nw.kp,
        )  # fmt: skip
        for a in range(m):
            i = chosen[a]
            for r in range(2):
                jac[i, r, column] = (probe[2 * i + r] - g[2 * i + r]) / STEP_M
    system = np.eye(2 * m)
    for a in range(m):
        i = chosen[a]
        for r in range(2):
            for b in range(m):
                j = chosen[b]
                for s in range(2):
                    system[2 * a + r, 2 * b + s] -= (
                        jac[i, r, 0] * compliance[2 * i, 2 * j + s]
                        + jac[i, r, 1] * compliance[2 * i + 1, 2 * j + s]
                    )
    nw.inverse[: 2 * m, : 2 * m] = np.linalg.inv(system)
    largest = 0.0
    for a in range(2 * m):  # ‖J C‖∞ = ‖I − system‖∞
        row = 0.0
        for b in range(2 * m):
            row += abs(system[a, b] - (1.0 if a == b else 0.0))
        largest = max(largest, row)
    nw.norm[0] = largest


__all__ = ["STEP_M", "NewtonWork", "evaluate_pairs", "newton_work", "solve_pair_forces"]
