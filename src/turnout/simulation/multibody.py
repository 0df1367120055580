"""Multi-body wheel–rail contact for the coupled run on a turnout (compiled part and tables).

Each wheel has two *slots* (pairs), each holding a rail body within reach or none
(:class:`~turnout.simulation.rails.SideTable`), pair p = 2·wheel + slot. A pair's contact
is that of :func:`~turnout.contact.sliced_contact.sliced_wheel_contact` on its body's varying
cross-section: per pair a *window* holds the contact tables of the two slices around its x,
copied when the pair enters another slice interval (or another body), so the compiled solve
sees one (n_pairs, 2, n_phi, n_dy, 2, N_FIELDS) array. All bodies share one (Δy, φ) grid:
Δy covers the centred wheel ± ``half_range`` widened by the bodies' offsets within the run's
reach (a body at offset o lies o further towards the field side: the wheel's Δy to its
profile origin is o smaller). Tables are built lazily (per body, per slice) and cached.

:func:`solve_pairs` is :func:`~turnout.simulation.coupling.solve_wheel_rail` over pairs with an
``active`` mask: an inactive pair has no contact and zero force.
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

from turnout.contact.geometry import N_FIELDS
from turnout.contact.hertz import hertz_table
from turnout.contact.model import Material
from turnout.contact.profiles import Profile
from turnout.contact.sliced_contact import SlicedContact, sliced_wheel_contact
from turnout.contact.wheel_rail import RAIL_DY, RAIL_DZ, T_RY, T_RZ
from turnout.contact.wheelset import Layout
from turnout.simulation.rails import RouteRails

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
_STEP_M = 1e-9
"""Finite-difference step of the rail displacement [m] (as :mod:`~turnout.simulation.coupling`)."""


class PairTables:
    """Contact tables of every body of ``rails`` and the per-pair slice windows."""

    def __init__(
        self,
        rails: RouteRails,
        wheel: Profile,
        layout: Layout,
        material: Material,
        offset_range: tuple[float, float] = (0.0, 0.0),
        n_pairs: int = 16,
        half_range: float = 0.02,
    ) -> None:
        self.rails = rails
        centre = layout.wheel_offset - rails.rail_offset_m
        lo = centre - half_range - max(offset_range[1], 0.0)
        hi = centre + half_range - min(offset_range[0], 0.0)
        self.contacts = [
            SlicedContact(
                wheel,
                rails.slices(name),
                layout,
                material,
                rail_offset=rails.rail_offset_m,
                dy_range=(lo, hi),
            )
            for name in rails.names
        ]
        first = self.contacts[0].table(0)
        htab, hdu = hertz_table()
        self.scalars = (first.dy0, first.ddy, first.phi0, first.dphi, htab, hdu)
        self.params = self.contacts[0].params
        self.positions = np.zeros((n_pairs, 2))
        self.positions[:, 1] = 1.0
        self.data = np.zeros((n_pairs, 2, *first.data.shape))
        self.body = np.full(n_pairs, -1, dtype=np.int64)
        self.lo = np.full(n_pairs, np.inf)
        self.hi = np.full(n_pairs, -np.inf)
        self._stale = np.zeros(n_pairs, dtype=np.int64)

    def update(self, body: IntArray, x: FloatArray, active: NDArray[np.bool_]) -> None:
        """Windows of the active pairs (``body`` index into ``rails.names``) at ``x``."""
        n = stale_pairs(active, body, x, self.body, self.lo, self.hi, self._stale)
        for p in self._stale[:n].tolist():
            contact = self.contacts[int(body[p])]
            positions = contact.slices.positions
            if positions.size == 1:
                self.data[p, 0] = self.data[p, 1] = contact.table(0).data
                self.positions[p] = (-1e9, 1e9)
                self.lo[p], self.hi[p] = -np.inf, np.inf
            else:
                i = int(np.searchsorted(positions, x[p], side="right")) - 1
                i = min(max(i, 0), positions.size - 2)
                self.data[p, 0] = contact.table(i).data
                self.data[p, 1] = contact.table(i + 1).data
                self.positions[p] = positions[i : i + 2]
                self.lo[p] = -np.inf if i == 0 else positions[i]
                self.hi[p] = np.inf if i == positions.size - 2 else positions[i + 1]
            self.body[p] = body[p]

    @property
    def tables_built(self) -> int:
        """How many slice tables have been built so far."""
        return sum(len(c._tables) for c in self.contacts)


@numba.njit(cache=True)
def side_lookup(tx, tindex, tstart, tend, xq, body, offset):
    """:meth:`~turnout.simulation.rails.SideTable.lookup` into ``body`` (n, 2) and ``offset``
    (n, 2) for the positions ``xq`` (n,) (the table's arrays first): compiled, per step."""
    last = tx.size - 1
    for i in range(xq.size):
        k = np.searchsorted(tx, xq[i], side="right") - 1
        if k < 0 or k >= last:
            for j in range(2):
                body[i, j] = -1
                offset[i, j] = 0.0
            continue
        w = (xq[i] - tx[k]) / (tx[k + 1] - tx[k])
        for j in range(2):
            b = tindex[k, j]
            body[i, j] = b
            offset[i, j] = tstart[k, j] + w * (tend[k, j] - tstart[k, j]) if b >= 0 else 0.0


@numba.njit(cache=True)
def stale_pairs(active, body, x, held, lo, hi, out):
    """Pairs whose slice window must be refreshed into ``out``; returns how many."""
    n = 0
    for p in range(active.size):
        if active[p] and (body[p] != held[p] or x[p] < lo[p] or x[p] >= hi[p]):
            out[n] = p
            n += 1
    return n


@numba.njit(cache=True)
def _evaluate_pairs(
    positions, data, scalars, params, active, sides, speed, curvature, x, ws, rail, cand,
    total, geo, work, g,
):  # fmt: skip
    dy0, ddy, phi0, dphi, htab, hdu = scalars
    outside = 0
    for i in range(sides.size):
        if not active[i]:
            cand[i] = 0.0
            total[i] = 0.0
            g[2 * i] = 0.0
            g[2 * i + 1] = 0.0
            continue
        status = sliced_wheel_contact(
            positions[i], data[i], dy0, ddy, phi0, dphi, htab, hdu, params, sides[i], speed,
            curvature[i], x[i], ws[i], rail[i], cand[i], total[i], geo, work,
        )  # fmt: skip
        if status & 1:
            outside += 1
        g[2 * i] = total[i, T_RY]
        g[2 * i + 1] = total[i, T_RZ]
    return outside


@numba.njit(cache=True)
def solve_pairs(
    positions, data, scalars, params, active, sides, speed, curvature, x, ws, rail0,
    compliance, implicit, forces, cand, total, tolerance_n, max_iterations, jac, refresh,
):  # fmt: skip
    """:func:`~turnout.simulation.coupling.solve_wheel_rail` over wheel/body pairs on sliced
    rails (module docstring); returns (iterations, pairs outside the tables' grid)."""
    n = sides.size
    geo = np.empty((2, N_FIELDS))
    work = np.empty((2, 2, 2, N_FIELDS))
    rail = rail0.copy()
    g = np.empty(2 * n)
    if not implicit:
        outside = _evaluate_pairs(
            positions, data, scalars, params, active, sides, speed, curvature, x, ws, rail,
            cand, total, geo, work, g,
        )  # fmt: skip
        forces[:] = g
        return 0, outside
    if refresh:
        u = compliance @ forces
        for i in range(n):
            rail[i, RAIL_DY] = rail0[i, RAIL_DY] + u[2 * i]
            rail[i, RAIL_DZ] = rail0[i, RAIL_DZ] + u[2 * i + 1]
        _evaluate_pairs(
            positions, data, scalars, params, active, sides, speed, curvature, x, ws, rail,
            cand, total, geo, work, g,
        )  # fmt: skip
        jac[:] = 0.0
        probe = np.empty(2 * n)
        for axis, column in ((RAIL_DY, 0), (RAIL_DZ, 1)):
            shifted = rail.copy()
            for i in range(n):
                shifted[i, axis] += _STEP_M
            _evaluate_pairs(
                positions, data, scalars, params, active, sides, speed, curvature, x, ws,
                shifted, cand, total, geo, work, probe,
            )  # fmt: skip
            for i in range(n):
                for r in range(2):
                    jac[2 * i + r, 2 * i + column] = (probe[2 * i + r] - g[2 * i + r]) / _STEP_M
    system = np.eye(2 * n) - jac @ compliance
    iterations = 0
    outside = 0
    while iterations < max_iterations:
        iterations += 1
        u = compliance @ forces
        for i in range(n):
            rail[i, RAIL_DY] = rail0[i, RAIL_DY] + u[2 * i]
            rail[i, RAIL_DZ] = rail0[i, RAIL_DZ] + u[2 * i + 1]
        outside = _evaluate_pairs(
            positions, data, scalars, params, active, sides, speed, curvature, x, ws, rail,
            cand, total, geo, work, g,
        )  # fmt: skip
        residual = forces - g
        if np.max(np.abs(residual)) <= tolerance_n:
            break
        forces -= np.linalg.solve(system, residual)
    return iterations, outside


__all__ = ["PairTables", "side_lookup", "solve_pairs"]
