"""The coupled loop on a turnout: each wheel touches up to two rail bodies with their own,
varying cross-sections (:mod:`turnout.simulation.rails`, :mod:`turnout.simulation.multibody`).
:class:`~turnout.simulation.run.Runner` hands a turnout simulation to :class:`MultiBodyRunner`.
"""

from __future__ import annotations

import numpy as np

from turnout.contact.wheel_rail import (
    C_N,
    C_RADIUS,
    C_SPIN,
    C_XIX,
    C_Y,
    N_CAND,
    N_RAIL,
    N_TOTAL,
    N_WS,
    T_Q,
    T_RY,
    T_RZ,
    T_Y,
)
from turnout.errors import InputError
from turnout.simulation.coupling import pack_contact_inputs
from turnout.simulation.multibody import IntArray, side_lookup, solve_pairs
from turnout.simulation.run import (
    SIDES,
    TOLERANCE_N,
    FloatArray,
    Record,
    Runner,
    Simulation,
    _wheelset_forces,
)
from turnout.track.base import ContactPoints
from turnout.vehicle import static_equilibrium


class MultiBodyRunner(Runner):
    """:class:`Runner` on a turnout: each wheel touches up to two rail bodies (pairs).

    Pair p = 2·wheel + slot (the two slots of :meth:`RouteRails.table`: a slot follows a
    running line, either may be empty). The contact points handed to the track are the active
    pairs, or, for ``corunning`` (which needs the same points every step, its chains travelling
    with the slots), all 16, an inactive pair lying on its wheel's other body with zero force.
    Wheel totals (Q, Y, wheelset forces and moments about the axle centre) are the sums over
    the wheel's pairs; per-wheel contact details (normal forces, contact positions, creepages,
    rail motion) are those of its pair carrying the larger Q.
    """

    # a wheel may hang above a lowered switch rail by up to mm, and touch a second body
    # suddenly: larger steps where it does not touch, bounded Newton steps where it does
    _contact_points = 16  # two slots per wheel
    _seat_iterations = 100
    _seat_gap_step = 1e-4
    _seat_max_step = 1e-4

    def __init__(self, sim: Simulation) -> None:
        super().__init__(sim)
        assert sim.rails is not None and sim.pairs is not None
        self.rails, self.tables = sim.rails, sim.pairs
        self.all_points = sim.case.formulation == "corunning"
        self.pair_sides = np.repeat(SIDES, 2)
        self.pair_ws = np.zeros((16, N_WS))
        self.pair_rail0 = np.zeros((16, N_RAIL))
        self.pair_cand = np.zeros((16, 2, N_CAND))
        self.pair_total = np.zeros((16, N_TOTAL))
        self.compliance16 = np.zeros((32, 32))
        self.body = np.zeros(16, dtype=np.int64)
        self.offset = np.zeros(16)
        self.active = np.zeros(16, dtype=bool)
        self.pair_x = np.zeros(16)
        self.wheel_x = np.zeros(8)  # model x of each wheel (rails.wheel_x)
        self.wheel_s = np.zeros(8)  # path coordinate (arc length) of each wheel
        self.curved_route = sim.rails.radius_m is not None
        self._side_tables = (sim.rails.table(0), sim.rails.table(1))
        self._side_body = np.zeros((4, 2), dtype=np.int64)
        self._side_offset = np.zeros((4, 2))
        self._names: tuple[tuple[str, ...], IntArray] | None = None
        self.selected = np.arange(16)
        self._dofs = np.arange(32)
        self._seat_compliance: FloatArray | None = None

    # -- pairs ------------------------------------------------------------------------------
    def points(self, x_front: float) -> ContactPoints:
        """The pairs at ``x_front`` (class docstring); updates the pair arrays."""
        path = x_front + self.offsets
        self.wheel_s[0::2], self.wheel_s[1::2] = path, path
        x = self.wheel_x
        body = self.body.reshape(8, 2)
        offset = self.offset.reshape(8, 2)
        for side in (0, 1):
            x[side::2] = self.rails.wheel_x(side, path) if self.curved_route else path
            t = self._side_tables[side]
            side_lookup(t.x, t.index, t.offset_start, t.offset_end, x[side::2],
                        self._side_body, self._side_offset)  # fmt: skip
            body[side::2], offset[side::2] = self._side_body, self._side_offset
        active = self.body >= 0
        on_rails = active.reshape(8, 2).any(axis=1)
        if not on_rails.all():
            wheel = int(np.nonzero(~on_rails)[0][0])
            raise InputError("wheel position", float(x[wheel]), "on the turnout's rail bodies")
        if not np.array_equal(active, self.active):
            self._refresh = True  # a pair entered or left: new Jacobian blocks
        self.active[:] = active
        # an empty slot lies on the wheel's other body, with zero force
        body[:] = np.where(body >= 0, body, body[:, ::-1])
        self.pair_x[:] = np.repeat(x, 2)
        self.tables.update(self.body, self.pair_x, self.active)
        self.selected = np.arange(16) if self.all_points else np.nonzero(self.active)[0]
        self._dofs = np.stack([2 * self.selected, 2 * self.selected + 1], axis=1).ravel()
        bodies = self.body[self.selected]
        if self._names is None or not np.array_equal(self._names[1], bodies):
            names = self.rails.names
            self._names = (tuple(names[int(b)] for b in bodies), bodies.copy())
        x = self.pair_x[self.selected]
        return ContactPoints(self._names[0], x, np.zeros(x.size))

    def _expand(self, values: FloatArray) -> FloatArray:
        """Per point (n, 2) → per pair (16, 2), zero where no point."""
        out = np.zeros((16, 2))
        out[self.selected] = values
        return out

    def _point_forces(self) -> FloatArray:
        return self.forces.reshape(16, 2)[self.selected]

    def _first_pairs(self) -> IntArray:
        """Each wheel's first active pair (either slot may be the empty one)."""
        return 2 * np.arange(8) + np.where(self.active[0::2], 0, 1)

    def _primary(self, rail: FloatArray) -> FloatArray:
        """The rail state of each wheel's first active pair (its running body at the start)."""
        return rail[self._first_pairs()]

    def _point_totals(self) -> FloatArray:
        return self.pair_total

    def contact(self, points: ContactPoints, predicted: FloatArray, compliance: FloatArray | None):
        """Solve the pairs' forces; ``predicted`` (16, 2) and ``compliance`` (32, 32) per pair."""
        x = self.pair_x[0::2]
        z, slope = self._irregularity(x)
        pack_contact_inputs(
            self.kin.displacement, self.kin.velocity, self.omega_ref, self.speed, self.offset,
            predicted, self.rail_v, z, slope, 2, self.pair_ws, self.pair_rail0,
        )  # fmt: skip
        if compliance is None and self._seat_compliance is not None:
            return self._seated_contact(points, self._seat_compliance)
        implicit = compliance is not None
        t = self.tables
        iterations, outside = solve_pairs(
            t.positions, t.data, t.scalars, t.params, self.active, self.pair_sides, self.speed,
            np.repeat(self._curvature(self.wheel_s), 2), self.pair_x, self.pair_ws, self.pair_rail0,
            compliance if implicit else self.zero_compliance, implicit, self.forces,
            self.pair_cand, self.pair_total, TOLERANCE_N, 20, self.jacobian, self._refresh,
        )  # fmt: skip
        self._refresh = iterations > 2
        self._wheel_totals()
        return iterations, outside

    def _seated_contact(self, points: ContactPoints, c: FloatArray) -> tuple[int, int]:
        """Contact on the static track at the start: each pair's vertical force F solves
        F = G(r + c F) (``self.pair_rail0`` holds r, c (16,) the pairs' static compliance), by
        bisection (G falls as the rail goes down: one root, found robustly where the contact
        is far stiffer than the track)."""
        base = self.pair_rail0.copy()
        lo, hi = np.zeros(16), np.full(16, 1e6)
        outside = 0
        for _ in range(50):
            mid = 0.5 * (lo + hi)
            self.pair_rail0[:, 1] = base[:, 1] + c * mid
            outside = self._evaluate_explicit(points)
            above = self.forces[1::2] > mid
            lo, hi = np.where(above, mid, lo), np.where(above, hi, mid)
        self.pair_rail0[:, 1] = base[:, 1] + c * 0.5 * (lo + hi)
        outside = self._evaluate_explicit(points)
        self._wheel_totals()
        return 0, outside

    def _evaluate_explicit(self, points: ContactPoints) -> int:
        t = self.tables
        _, outside = solve_pairs(
            t.positions, t.data, t.scalars, t.params, self.active, self.pair_sides, self.speed,
            np.repeat(self._curvature(self.wheel_s), 2), self.pair_x, self.pair_ws, self.pair_rail0,
            self.zero_compliance, False, self.forces, self.pair_cand, self.pair_total,
            TOLERANCE_N, 20, self.jacobian, False,
        )  # fmt: skip
        return int(outside)

    def _wheel_totals(self) -> None:
        pairs = self.pair_total.reshape(8, 2, N_TOTAL)
        self.total[:] = pairs.sum(axis=1)
        dominant = np.argmax(pairs[:, :, T_Q], axis=1)
        self.cand[:] = self.pair_cand.reshape(8, 2, 2, N_CAND)[np.arange(8), dominant]

    def step(self) -> tuple[ContactPoints, int, int]:
        sim = self.sim
        sim.vehicle.step(self.q, self.qd, self.x_front, self.wheel_forces, self.dt)
        self.x_front += self.speed * self.dt
        self.time += self.dt
        points = self.points(self.x_front)  # a new pair starts with zero force and velocity
        track = sim.track
        predicted = self._expand(track.predict(points))
        compliance = None
        if track.implicit:
            compliance = self.compliance16
            compliance[:] = 0.0
            compliance[np.ix_(self._dofs, self._dofs)] = track.compliance(points)
        iterations, outside = self.contact(points, predicted, compliance)
        track.advance(points, self._point_forces())
        state = track.state(points)
        self.rail_u, self.rail_v = self._expand(state.displacement), self._expand(state.velocity)
        _wheelset_forces(self.total, self.wheel_forces)
        return points, iterations, outside

    def start(self, iterations: int = 4) -> None:
        """Static equilibrium as :meth:`Runner.start`, each wheel seated on its pairs."""
        sim = self.sim
        points = self.points(self.x_front)
        loads = static_equilibrium(sim.vehicle, self.x_front).wheel_loads.reshape(-1)
        F = np.zeros((16, 2))
        zw = np.zeros((4, 2))
        # the split of a wheel's load between two bodies depends on their deflections, and the
        # contact is far stiffer than the track: each wheel is seated on the rails' static
        # response r = u(F0) + C (F − F0), C the pairs' own static compliance (taken from one
        # static solve with the load on every pair; per pair by bisection, _seated_contact);
        # an outer loop corrects what C leaves out (the pairs' coupling through the sleepers)
        F[:, 1] = np.where(self.active, np.repeat(loads, 2), 0.0)
        sim.track.static(points, F[self.selected])
        u = self._expand(sim.track.state(points).displacement)
        C = np.where(self.active, u[:, 1] / np.where(self.active, F[:, 1], 1.0), 0.0)
        F[:] = 0.0
        F[self._first_pairs(), 1] = loads  # the first guess: each wheel on one active pair
        for _ in range(max(iterations, 40)):
            sim.track.static(points, F[self.selected])
            u = self._expand(sim.track.state(points).displacement)
            rail = u.copy()
            rail[:, 1] -= C * F[:, 1]
            self._seat_compliance = C
            try:
                zw, seated = self._seat_wheelsets(points, rail, loads)
            finally:
                self._seat_compliance = None
            change = float(np.abs(seated - F).max())
            F = seated
            if change < 1.0:
                break
        sim.track.static(points, F[self.selected])
        self.rail_u = self._expand(sim.track.state(points).displacement)
        self.rail_v = np.zeros((16, 2))
        state = static_equilibrium(sim.vehicle, self.x_front, wheel_displacement=zw)
        self.q[:] = state.q
        self.qd[:] = 0.0
        self.forces[:] = F.reshape(-1)
        self.contact(points, self.rail_u, None)
        cand = self.pair_cand.reshape(8, 4, N_CAND)
        radius = np.einsum("wk,wk->w", cand[:, :, C_N], cand[:, :, C_RADIUS])
        radius /= np.maximum(cand[:, :, C_N].sum(axis=1), 1e-300)
        self.omega_ref = self.speed / radius.reshape(4, 2).mean(axis=1)
        self.contact(points, self.rail_u, None)
        _wheelset_forces(self.total, self.wheel_forces)
        self.forces[:] = self.pair_total[:, [T_RY, T_RZ]].reshape(-1)

    def _record(self, record: Record, points: ContactPoints) -> None:
        dominant = np.argmax(self.pair_total.reshape(8, 2, N_TOTAL)[:, :, T_Q], axis=1)
        rail_u = self.rail_u.reshape(8, 2, 2)[np.arange(8), dominant]
        record.time_s.append(self.time)
        record.x_front_m.append(self.x_front)
        record.wheel_x.append(self.wheel_x.copy())
        record.Q.append(self.total[:, T_Q].copy())
        record.Y.append(self.total[:, T_Y].copy())
        record.normal.append(self.cand[:, :, C_N].copy())
        record.contact_y.append(self.cand[:, :, C_Y].copy())
        record.creepage.append(self.cand[:, :, C_XIX : C_SPIN + 1].copy())
        record.rail_u.append(rail_u)
        record.q.append(self.q.copy())
        names = self.rails.names
        carrying = self.body.reshape(8, 2)[np.arange(8), dominant]
        record.rails.append(tuple(names[int(b)] for b in carrying))
        record.pair_Q.append(self.pair_total[:, T_Q].reshape(8, 2).copy())
        record.pair_Y.append(self.pair_total[:, T_Y].reshape(8, 2).copy())
        record.pair_rails.append(
            tuple(names[int(b)] if a else "" for b, a in zip(self.body, self.active, strict=True))
        )
