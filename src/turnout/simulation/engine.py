"""The coupled run's Python side: the static start and the blocks of compiled steps.

:class:`Loop` owns a run's state (:class:`~turnout.simulation.loop.LoopState`) and its constant
data (:class:`~turnout.simulation.loop.LoopKernel`); it starts the run from the static
equilibrium of vehicle, contact and track, then runs the compiled steps of
:mod:`turnout.simulation.loop` in blocks, between which it prepares the contact tables and the
track's data for the stretch the next block covers, reports progress and lets Ctrl-C end the
run with what it computed. :class:`Record` is what a run recorded.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from turnout.contact.wheel_rail import C_N, C_RADIUS, N_CAND, N_RAIL, N_TOTAL, N_WS, T_Q, T_RY, T_RZ
from turnout.errors import InputError, TurnoutError
from turnout.simulation.loop import (
    ERROR_PAIR,
    ITERATIONS,
    N_COUNTERS,
    OFF_ROUTE,
    OK,
    OUTSIDE,
    REFRESH,
    STEPS,
    TABLES_NOT_PREPARED,
    LoopKernel,
    LoopState,
    Recording,
    RouteKernel,
    contact_inputs,
    evaluate_explicit,
    locate,
    record,
    run_steps,
)
from turnout.simulation.newton import newton_work
from turnout.simulation.pairs import ContactTables
from turnout.simulation.rails import RouteRails
from turnout.simulation.weight import WeightWatch, check_start
from turnout.track.base import (
    KERNEL_NOT_PREPARED,
    POINTS_PER_WHEELSET,
    ContactPoints,
    TrackFormulation,
)
from turnout.vehicle import VehicleModel, static_equilibrium
from turnout.vehicle.layout import WHEELSET_SLICE

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

BLOCK_STEPS = 500
"""Steps per compiled block (5 ms at dt = 1e-5 s: 0.22 m at 160 km/h)."""


@dataclass
class Record:
    """What a run recorded: its :class:`Recording` (``arrays``, whose fields read as the
    record's own: ``record.Q``), the route's body ``names`` the indices refer to, and the
    run's facts; ``stopped`` says why a run ended early by itself (its rails stopped carrying
    the vehicle: :class:`~turnout.simulation.weight.WeightWatch`), '' otherwise."""

    arrays: Recording
    names: tuple[str, ...]
    cpu_s: float = 0.0
    complete: bool = False
    steps_done: int = 0
    contact_iterations: int = 0
    outside_table: int = 0
    stopped: str = ""

    def __getattr__(self, name: str) -> Any:
        if name == "arrays":  # not set yet (copy, pickle)
            raise AttributeError(name)
        return getattr(self.arrays, name)

    @property
    def rails(self) -> list[tuple[str, ...]]:
        """The rail body under each wheel's dominant pair, per record."""
        return [tuple(self.names[int(b)] for b in row) for row in self.arrays.body]

    @property
    def pair_rails(self) -> list[tuple[str, ...]]:
        """The body of each pair ("" where empty), per record."""
        return [
            tuple(self.names[int(b)] if b >= 0 else "" for b in row)
            for row in self.arrays.pair_body
        ]


class Loop:
    """Steps a run's parts: the static start (:meth:`start`), then blocks of compiled steps
    (:meth:`run`). ``rails`` and ``tables`` are the route's bodies and their contact tables,
    ``track`` the formulation, ``irregularity`` rows as :class:`LoopKernel` wants them."""

    _seat_iterations = 100
    _seat_gap_step = 1e-4  # [m] down per seating iteration where a wheel does not touch yet
    _seat_max_step = 1e-4  # [m] largest seating step (a wheel may touch a second body suddenly)

    def __init__(
        self,
        vehicle: VehicleModel,
        rails: RouteRails,
        tables: ContactTables,
        track: TrackFormulation,
        model_rails: tuple[str, ...],
        *,
        dt: float,
        start_m: float,
        n_steps: int,
        every: int,
        irregularity: FloatArray,
    ) -> None:
        self.vehicle, self.rails, self.tables, self.track = vehicle, rails, tables, track
        self.dt, self.n_steps, self.every = dt, n_steps, every
        self.model_rails = model_rails
        speed = vehicle.speed
        offsets = np.ascontiguousarray(vehicle.axle_offsets, dtype=float)
        n_axles = offsets.size
        n_wheels = 2 * n_axles
        n_pairs = 2 * n_wheels
        self.n_pairs = n_pairs
        t0, t1 = rails.table(0), rails.table(1)
        radius = rails.radius_m
        e = rails.rail_offset_m
        rho = np.array([np.inf, np.inf]) if radius is None else np.array([radius + e, radius - e])
        route = RouteKernel(
            offsets, math.inf if radius is None else float(radius), rho,
            t0.x, t0.index, t0.offset_start, t0.offset_end,
            t1.x, t1.index, t1.offset_start, t1.offset_end,
            np.array([model_rails.index(n) for n in rails.names], dtype=np.int64),
        )  # fmt: skip
        floats, ints, packed_track = vehicle._packed
        sides = np.repeat(np.tile([-1, 1], n_axles), 2).astype(np.int64)
        tables_ = vehicle.tables
        self.kernel = LoopKernel(
            np.array([dt, speed]), int(every), sides,
            (floats, ints, packed_track, np.zeros(vehicle.n_dofs)),
            tables_.starts, tables_.coef,
            np.ascontiguousarray(irregularity, dtype=float).reshape(-1, 5), route, tables.kernel,
        )  # fmt: skip
        n = vehicle.n_dofs
        self.state = LoopState(
            np.array([0.0, start_m]), np.zeros(n), np.zeros(n), np.zeros((n_axles, 5)),
            np.full(n_axles, speed / 0.46), np.zeros(n_wheels), np.zeros(n_wheels),
            np.zeros(n_pairs, np.int64), np.zeros(n_pairs, np.int64), np.zeros(n_pairs),
            np.zeros(n_pairs, bool), np.zeros(n_pairs), np.zeros((n_pairs, 2), np.int64),
            np.zeros((n_pairs, 2)), np.full(n_pairs, -1, np.int64), np.full(n_wheels, -1, np.int64),
            np.zeros(n_pairs), np.zeros(n_wheels), np.zeros(n_wheels),
            np.zeros((n_pairs, N_WS)), np.zeros((n_pairs, N_RAIL)),
            np.zeros((n_pairs, 2, N_CAND)), np.zeros((n_pairs, N_TOTAL)), np.zeros(2 * n_pairs),
            newton_work(n_pairs, tables.kernel.surfaces), np.zeros((n_pairs, 2)),
            np.zeros((2 * n_pairs, 2 * n_pairs)), np.zeros((n_pairs, 2)), np.zeros((n_pairs, 2)),
            np.zeros((n_wheels, N_TOTAL)),
            np.zeros(n_wheels, np.int64), np.zeros(N_COUNTERS, np.int64),
        )  # fmt: skip
        self.state.omega_ref[:] = speed / tables.contacts[0].layout.nominal_radius
        self._seat_compliance: FloatArray | None = None

    # -- the parts' Python side ---------------------------------------------------------------
    def _locate(self) -> None:
        """:func:`locate` with the tables the position needs; errors named."""
        st = self.state
        for _ in range(2):
            status = locate(self.kernel, st)
            if status == TABLES_NOT_PREPARED:
                self._prepare(st.clock[1], st.clock[1])
                continue
            break
        self._check(status)

    def _check(self, status: int) -> None:
        st = self.state
        if status == OK:
            return
        if status == OFF_ROUTE:
            w = int(st.counters[ERROR_PAIR])
            raise InputError("wheel position", float(st.wheel_x[w]), "on the model's rail bodies")
        if status < 0 and status != TABLES_NOT_PREPARED:
            # the track's own message: its Python contract at the same points
            self.track.predict(self.points())
        raise TurnoutError(f"internal: the compiled step stopped with status {status}")

    def points(self) -> ContactPoints:
        """Every pair as a contact point (an inactive one lies on its wheel's other body)."""
        st = self.state
        names = tuple(self.model_rails[int(b)] for b in st.model_body)
        return ContactPoints(names, st.pair_x.copy())

    def _prepare(self, x_lo: float, x_hi: float) -> None:
        """Contact tables and track data for the leading axle between ``x_lo`` and ``x_hi``."""
        route = self.kernel.route
        bodies, lo, hi = [], [], []
        for side, table in ((0, self.rails.table(0)), (1, self.rails.table(1))):
            for offset in route.axle_offsets:
                s = np.array([x_lo + offset, x_hi + offset])
                x = self.rails.wheel_x(side, s)
                a, b = float(x.min()), float(x.max())
                k0 = max(int(np.searchsorted(table.x, a, side="right")) - 1, 0)
                k1 = min(int(np.searchsorted(table.x, b, side="right")), table.index.shape[0])
                for k in range(k0, k1):
                    for body in table.index[k]:
                        if body >= 0:
                            bodies.append(int(body))
                            lo.append(max(a, float(table.x[k])))
                            hi.append(min(b, float(table.x[k + 1])))
        if not bodies:
            return
        body, x_min, x_max = np.array(bodies), np.array(lo), np.array(hi)
        self.tables.prepare(body, x_min, x_max)
        self.track.prepare(route.model_body[body], x_min, x_max)

    def _contact(self, rail_u: FloatArray) -> int:
        """Contact on the rail displaced by ``rail_u`` (n_p, 2), explicit: on the static track
        (seated, :meth:`_seated_contact`) while the start sets the seat compliance."""
        contact_inputs(self.kernel, self.state, np.ascontiguousarray(rail_u))
        if self._seat_compliance is not None:
            return self._seated_contact(self._seat_compliance)
        return int(evaluate_explicit(self.kernel, self.state))

    def _seated_contact(self, c: FloatArray) -> int:
        """Contact on the static track at the start: each pair's vertical force F solves
        F = G(r + c F) (``rail0`` holds r, c (n_p,) the pairs' static compliance), by
        bisection (G falls as the rail goes down: one root, found robustly where the contact
        is far stiffer than the track)."""
        st = self.state
        base = st.rail0.copy()
        lo, hi = np.zeros(self.n_pairs), np.full(self.n_pairs, 1e6)
        for _ in range(50):
            mid = 0.5 * (lo + hi)
            st.rail0[:, 1] = base[:, 1] + c * mid
            evaluate_explicit(self.kernel, st)
            above = st.forces[1::2] > mid
            lo, hi = np.where(above, mid, lo), np.where(above, hi, mid)
        st.rail0[:, 1] = base[:, 1] + c * 0.5 * (lo + hi)
        return int(evaluate_explicit(self.kernel, st))

    # -- static start -------------------------------------------------------------------------
    def start(self) -> None:
        """Static equilibrium of vehicle, contact and track.

        The track is set to its static state under the wheel forces, each wheelset sits at the
        height and roll where its pairs' contact forces equal its static wheel loads, and its
        rolling speed is V over its rolling radius there, so a run on smooth track has no
        settling transient. The split of a wheel's load between two bodies depends on their
        deflections, and the contact is far stiffer than the track: each wheel is seated on
        the rails' static response r = u(F0) + C (F − F0), C the pairs' own static compliance
        (from one static solve with the load on every pair; per pair by bisection), and an
        outer loop corrects what C leaves out (the pairs' coupling through the sleepers).
        """
        st, track, vehicle = self.state, self.track, self.vehicle
        self._locate()
        points = self.points()
        active = st.active.copy()
        loads = static_equilibrium(vehicle, float(st.clock[1])).wheel_loads.reshape(-1)
        F = np.zeros((self.n_pairs, 2))
        F[:, 1] = np.where(active, np.repeat(loads, 2), 0.0)
        track.static(points, F)
        u = track.state(points).displacement
        C = np.where(active, u[:, 1] / np.where(active, F[:, 1], 1.0), 0.0)
        first = 2 * np.arange(loads.size) + np.where(active[0::2], 0, 1)
        F[:] = 0.0
        F[first, 1] = loads  # the first guess: each wheel on its first active pair
        zw = np.zeros((loads.size // 2, 2))
        for _ in range(40):
            track.static(points, F)
            rail = track.state(points).displacement.copy()
            rail[:, 1] -= C * F[:, 1]
            self._seat_compliance = C
            try:
                zw, seated = self._seat_wheelsets(rail, loads, first)
            finally:
                self._seat_compliance = None
            change = float(np.abs(seated - F).max())
            F = seated
            if change < 1.0:
                break
        track.static(points, F)
        st.rail_u[:] = track.state(points).displacement
        st.rail_v[:] = 0.0
        state = static_equilibrium(vehicle, float(st.clock[1]), wheel_displacement=zw)
        st.q[:] = state.q
        st.qd[:] = 0.0
        self._contact(st.rail_u)
        check_start(vehicle, float(st.clock[1]), st.wheel_total[:, T_Q], loads)
        cand = st.cand.reshape(loads.size, 4, N_CAND)
        radius = np.einsum("wk,wk->w", cand[:, :, C_N], cand[:, :, C_RADIUS])
        radius /= np.maximum(cand[:, :, C_N].sum(axis=1), 1e-300)
        st.omega_ref[:] = vehicle.speed / radius.reshape(-1, 2).mean(axis=1)
        self._contact(st.rail_u)
        st.forces[:] = st.total[:, [T_RY, T_RZ]].reshape(-1)
        st.counters[REFRESH] = 1

    def _seat_wheelsets(
        self, rail: FloatArray, loads: FloatArray, first: IntArray
    ) -> tuple[FloatArray, FloatArray]:
        """Wheelset z and roll (y = yaw = 0) where each wheel's Q equals its static load on
        the rail displaced by ``rail``; returns the wheels' vertical displacements (n_a, 2)
        and the pairs' rail forces (n_p, 2)."""
        st = self.state
        s = self.vehicle.params.wheelset.contact_semi_spacing
        n_axles = loads.size // 2
        disp = st.q[WHEELSET_SLICE].reshape(n_axles, 5)
        disp[:] = 0.0
        # start just below the rails' deflected tops: Hertz approach ~ 70 µm under 55 kN
        disp[:, 1] = rail[first, 1].reshape(n_axles, 2).mean(axis=1) + 5e-5
        for _ in range(self._seat_iterations):
            self._contact(rail)
            Q = st.wheel_total[:, T_Q]
            residual = Q - loads
            if np.max(np.abs(residual)) < 1e-6 * loads.max():
                break
            # dQ/dz of each wheel from a small drop of the whole wheelset
            base = Q.copy()
            disp[:, 1] += 1e-7
            self._contact(rail)
            disp[:, 1] -= 1e-7
            k = (st.wheel_total[:, T_Q] - base) / 1e-7
            # Newton where the wheel touches; further down where it does not yet
            dz = np.where(k > 0.0, -residual / np.where(k > 0.0, k, 1.0), self._seat_gap_step)
            dz = np.clip(dz, -self._seat_max_step, self._seat_max_step).reshape(n_axles, 2)
            disp[:, 1] += dz.mean(axis=1)
            disp[:, 2] += (dz[:, 1] - dz[:, 0]) / (2.0 * s)
        self._contact(rail)
        zw = np.stack([disp[:, 1] - s * disp[:, 2], disp[:, 1] + s * disp[:, 2]], axis=1)
        return zw.copy(), st.total[:, [T_RY, T_RZ]].copy()

    # -- the whole run ------------------------------------------------------------------------
    def run(self, progress: Callable[[int, int], None] | None = None) -> Record:
        """Start from static equilibrium and step ``n_steps`` times in compiled blocks,
        recording every ``every``-th step; Ctrl-C (between blocks) ends the run early with
        what was computed so far, flagged incomplete, and so do rails that stop carrying the
        vehicle (the record's ``stopped`` says why)."""
        self.start()
        n = self.n_steps
        x0 = float(self.state.clock[1])
        watch = WeightWatch(self.vehicle, (x0, x0 + n * self.vehicle.speed * self.dt))
        stopped = ""
        rec = _recording(n // self.every + 1, self.state)
        record(self.state, rec)  # the static start
        st, lk, track = self.state, self.kernel, self.track
        run_steps(lk, st, rec, track.kernel(self.n_pairs), 0)  # compiled (or loaded) untimed
        cpu = time.process_time()
        worker = track.worker_cpu_s()
        complete = False
        try:
            done = 0
            while done < n:
                block = min(BLOCK_STEPS, n - done)
                x_now = float(st.clock[1])
                self._prepare(x_now, x_now + (block + 1) * lk.constants[1] * self.dt)
                kernel = track.kernel(self.n_pairs)
                status = run_steps(lk, st, rec, kernel, block)
                done = int(st.counters[STEPS])
                if status == KERNEL_NOT_PREPARED or status == TABLES_NOT_PREPARED:
                    # a stretch the block reached beyond the prepared one: make it, go on
                    self._prepare(float(st.clock[1]), float(st.clock[1]) + 0.01)
                    continue
                self._check(status)
                stopped = watch.check(rec)
                if stopped:
                    break
                if progress is not None:
                    progress(done, n)
            complete = not stopped
        except KeyboardInterrupt:
            complete = False
        finally:
            cpu_s = time.process_time() - cpu + track.worker_cpu_s() - worker
        if done % self.every != 0:
            record(st, rec)  # the last step done
        _label_carried(rec, track, self.rails.names)
        return _record(rec, self.rails.names, cpu_s, complete, st, stopped)


def _label_carried(rec: Recording, track: TrackFormulation, names: tuple[str, ...]) -> None:
    """Name the body of an untouched pair where the track model carries one there (a
    co-running section's switch rail ahead of its toe): its recorded displacement is that
    body's, so the per-body displacement shows it."""
    n = int(rec.filled[0])
    carried = track.carried_bodies(rec.wheel_x[:n, 0::2].reshape(-1))
    if carried is None or n == 0:
        return
    index = {name: i for i, name in enumerate(names)}
    n_axles = rec.wheel_x.shape[1] // 2
    slots = np.array([[index.get(b, -1) for b in row] for row in carried], dtype=np.int64)
    slots = slots.reshape(n, n_axles * POINTS_PER_WHEELSET)
    empty = rec.pair_body[:n] < 0
    rec.pair_body[:n][empty] = slots[empty]


def record_bytes(n_steps: int, every: int, n_wheels: int, n_dofs: int) -> int:
    """Memory [bytes] of the record of a run of ``n_steps`` recording every ``every``-th step
    with ``n_wheels`` wheels and ``n_dofs`` vehicle dofs (what :func:`_recording` allocates),
    known before the run."""
    per_row = sum(a.nbytes for a in _arrays(1, n_wheels, n_dofs)[:-1])
    return per_row * (n_steps // every + 3)


def _recording(rows: int, st: LoopState) -> Recording:
    return _arrays(rows + 2, st.wheel_x.size, st.q.size)


def _arrays(rows: int, n_w: int, n_q: int) -> Recording:
    return Recording(
        np.zeros(rows), np.zeros(rows), np.zeros((rows, n_w)), np.zeros((rows, n_w)),
        np.zeros((rows, n_w)), np.zeros((rows, n_w, 2)), np.zeros((rows, n_w, 2)),
        np.zeros((rows, n_w, 2, 3)), np.zeros((rows, n_w, 2)), np.zeros((rows, n_q)),
        np.zeros((rows, n_w), np.int64), np.zeros((rows, n_w, 2)), np.zeros((rows, n_w, 2)),
        np.zeros((rows, 2 * n_w), np.int64), np.zeros((rows, n_w, 2, 2)), np.zeros(1, np.int64),
    )  # fmt: skip


def _record(
    rec: Recording,
    names: tuple[str, ...],
    cpu_s: float,
    complete: bool,
    st: LoopState,
    stopped: str = "",
) -> Record:
    n = int(rec.filled[0])
    arrays = Recording._make([*(a[:n].copy() for a in rec[:-1]), np.array([n])])
    return Record(
        arrays, names, cpu_s, complete, steps_done=int(st.counters[STEPS]),
        contact_iterations=int(st.counters[ITERATIONS]), outside_table=int(st.counters[OUTSIDE]),
        stopped=stopped,
    )  # fmt: skip


__all__ = ["Loop", "Record", "record_bytes"]
