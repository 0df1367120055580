"""The coupled vehicle–contact–track step, compiled end to end (numba, ``nogil``).

Per step t_n → t_n+1 (dt, 1e-5 s by default), in :func:`step`:

1. the vehicle advances explicitly (symplectic Euler, :mod:`turnout.vehicle.kernels`) under the
   wheel–rail forces of t_n, and moves on by V dt;
2. each wheel finds its x on its rail line (on the diverging route ρ sin(s/R)) and the rail
   bodies within its reach (:class:`~turnout.simulation.rails.SideTable`): two *pairs* per wheel,
   pair p = 2·wheel + slot, either slot may be empty (an empty slot lies on the wheel's other
   body with zero force); plain line is one body per wheel, the second slot empty;
3. the track formulation gives the rail displacement at the pairs without the step's forces
   and, if it is implicit, its one-step compliance (:func:`~turnout.track.base.track_predict`,
   the formulation's own compiled kernel);
4. the pair forces at t_n+1 are solved consistently with that response
   (:func:`~turnout.simulation.newton.solve_pair_forces`: monolithic, implicit in the track;
   one explicit evaluation on the lagged rail for ``cosim``, whose exchange is staggered);
5. the track advances under them (:func:`~turnout.track.base.track_advance`), and the rail
   velocity at each pair is kept for the next step's creepages (a one-step lag in a term that
   is small beside the wheel's); wheel totals are the sums over a wheel's pairs.

:func:`run_steps` runs a block of steps and records every ``every``-th into preallocated
arrays, so Python is entered once per block (:class:`Loop`: a few hundred steps, where the
contact tables and the track's lazily built data are prepared for the stretch the block will
cover, progress is reported and Ctrl-C is noticed). The run starts from the static equilibrium
of vehicle, contact and track (:meth:`Loop.start`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, NamedTuple

import numba
import numpy as np
from numpy.typing import NDArray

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
    T_FY,
    T_MZ,
    T_Q,
    T_RY,
    T_RZ,
    T_Y,
)
from turnout.errors import InputError, TurnoutError
from turnout.simulation.irregularity import rail_irregularity
from turnout.simulation.newton import NewtonWork, evaluate_pairs, newton_work, solve_pair_forces
from turnout.simulation.pairs import ContactKernel, ContactTables, pair_window
from turnout.simulation.rails import RouteRails
from turnout.track.base import (
    KERNEL_IMPLICIT,
    KERNEL_NOT_PREPARED,
    ContactPoints,
    TrackFormulation,
    track_advance,
    track_predict,
)
from turnout.vehicle import VehicleModel, static_equilibrium
from turnout.vehicle.kernels import step_packed
from turnout.vehicle.layout import WHEELSET_SLICE
from turnout.vehicle.track_geometry import track_state

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

TOLERANCE_N = 1e-3
"""Wheel–rail force residual at which the step's contact solve stops [N]."""
MAX_ITERATIONS = 20
BLOCK_STEPS = 500
"""Steps per compiled block (5 ms at dt = 1e-5 s: 0.22 m at 160 km/h)."""

# run_steps / step status
OK = 0
OFF_ROUTE = -10  # a wheel has no rail body within reach
TABLES_NOT_PREPARED = -11  # a contact table the block needs was not built
# counters
STEPS, ITERATIONS, OUTSIDE, REFRESH, ERROR_PAIR = range(5)
N_COUNTERS = 5


class RouteKernel(NamedTuple):
    """Where each wheel is and which bodies it can touch: axle offsets [m], the route's
    radius (inf: straight) and each side's rail line radius ρ, the two sides' body tables
    (:class:`~turnout.simulation.rails.SideTable` arrays), route body → model rail index."""

    axle_offsets: FloatArray
    radius: float
    rho: FloatArray
    x0: FloatArray
    index0: IntArray
    start0: FloatArray
    end0: FloatArray
    x1: FloatArray
    index1: IntArray
    start1: FloatArray
    end1: FloatArray
    model_body: IntArray


class LoopKernel(NamedTuple):
    """Everything constant in a run: ``constants`` (dt [s], V [m/s]), ``every``, the pairs'
    sides σ, the vehicle's packed arrays, the route's curvature tables, the irregularities
    (kind, position, half length, depth, rail: 0 both, 1 left, 2 right), route and contact."""

    constants: FloatArray
    every: int
    sides: IntArray
    vehicle: tuple[FloatArray, IntArray, FloatArray, FloatArray]
    curve_starts: FloatArray
    curve_coef: FloatArray
    irregularity: FloatArray
    route: RouteKernel
    contact: ContactKernel


class LoopState(NamedTuple):
    """The run's state, updated in place (n_a axles, n_w = 2 n_a wheels, n_p = 2 n_w pairs).

    ``clock`` = (time [s], leading axle's arc length x_front [m]); per pair: route ``body``,
    ``model_body``, ``offset`` [m] of its profile origin, ``active``, model x, slice window
    (``ids``, ``xs``), contact inputs and outputs, the rail forces (y, z per pair) and the
    Jacobian blocks of the force solve, the track's predicted displacement and compliance, the
    rail motion at the end of the step; per wheel the totals over its pairs and the pair that
    carries the larger Q (``dominant``).
    """

    clock: FloatArray
    q: FloatArray
    qd: FloatArray
    wheel_forces: FloatArray
    omega_ref: FloatArray
    wheel_s: FloatArray
    wheel_x: FloatArray
    body: IntArray
    model_body: IntArray
    offset: FloatArray
    active: NDArray[np.bool_]
    pair_x: FloatArray
    ids: IntArray
    xs: FloatArray
    curvature: FloatArray
    irr_z: FloatArray
    irr_slope: FloatArray
    ws: FloatArray
    rail0: FloatArray
    cand: FloatArray
    total: FloatArray
    forces: FloatArray
    newton: NewtonWork
    predicted: FloatArray
    compliance: FloatArray
    rail_u: FloatArray
    rail_v: FloatArray
    wheel_total: FloatArray
    dominant: IntArray
    counters: IntArray


class Recording(NamedTuple):
    """What a run records, row by row (``filled`` [0] rows of the preallocated ones filled).

    Per wheel (axle 1 left, axle 1 right, …): ``Q``, ``Y`` [N], per contact candidate (tread,
    flange) ``normal`` [N], ``contact_y`` [m], ``creepage`` (ξx, ξy, spin), ``rail_u`` (y, z)
    [m] under the wheel's dominant pair, ``body`` its rail body (index into the route's
    bodies); per wheel and slot ``pair_Q``, ``pair_Y`` [N]; per pair ``pair_body`` (−1: none).
    """

    time_s: FloatArray
    x_front_m: FloatArray
    wheel_x: FloatArray
    Q: FloatArray
    Y: FloatArray
    normal: FloatArray
    contact_y: FloatArray
    creepage: FloatArray
    rail_u: FloatArray
    q: FloatArray
    body: IntArray
    pair_Q: FloatArray
    pair_Y: FloatArray
    pair_body: IntArray
    filled: IntArray


# -- compiled step ----------------------------------------------------------------------------
@numba.njit(cache=True, nogil=True)
def pack_contact_inputs(
    disp, vel, omega_ref, speed, offset, pred, rail_v, irr_z, irr_slope, per_wheel, ws, rail0
):  # fmt: skip
    """Contact inputs of each point p of wheel w = p // ``per_wheel`` (wheels axle-major, left
    then right): the wheelset's pose and rates (``disp``, ``vel`` (n_a, 5) in y, z, roll, pitch,
    yaw), rolling speed ``omega_ref`` − pitch rate, and the rail state: dy = σ·``offset`` +
    predicted u_y (the body's lateral offset, side-local, :func:`~turnout.simulation.rails.
    rail_dy`), dz = predicted u_z + the wheel's irregularity, rates lagged by one step."""
    for p in range(ws.shape[0]):
        w = p // per_wheel
        a = w // 2
        sigma = -1.0 if w % 2 == 0 else 1.0
        ws[p, 0] = disp[a, 0]
        ws[p, 1] = disp[a, 1]
        ws[p, 2] = disp[a, 2]
        ws[p, 3] = disp[a, 4]
        ws[p, 4] = 0.0
        ws[p, 5] = vel[a, 0]
        ws[p, 6] = vel[a, 1]
        ws[p, 7] = vel[a, 2]
        ws[p, 8] = vel[a, 4]
        ws[p, 9] = omega_ref[a] - vel[a, 3]
        rail0[p, 0] = sigma * offset[p] + pred[p, 0]
        rail0[p, 1] = pred[p, 1] + irr_z[w]
        rail0[p, 2] = 0.0
        rail0[p, 3] = rail_v[p, 0]
        rail0[p, 4] = rail_v[p, 1] + speed * irr_slope[w]


@numba.njit(cache=True, nogil=True)
def _slots_at(tx, tindex, tstart, tend, x, body, offset, p):
    """Bodies and offsets of the two slots of the wheel at ``x`` into pairs p, p + 1."""
    last = tx.size - 1
    k = np.searchsorted(tx, x, side="right") - 1
    for j in range(2):
        if k < 0 or k >= last or tindex[k, j] < 0:
            body[p + j] = -1
            offset[p + j] = 0.0
        else:
            w = (x - tx[k]) / (tx[k + 1] - tx[k])
            body[p + j] = tindex[k, j]
            offset[p + j] = tstart[k, j] + w * (tend[k, j] - tstart[k, j])


@numba.njit(cache=True, nogil=True)
def locate(lk, st):
    """Wheel positions, the pairs' bodies, activity and slice windows at ``st.clock[1]``.
    Returns OK, OFF_ROUTE (the wheel in ``counters[ERROR_PAIR]`` has no body) or
    TABLES_NOT_PREPARED."""
    r = lk.route
    x_front = st.clock[1]
    changed = False
    for w in range(st.wheel_x.size):
        side = w % 2
        s = x_front + r.axle_offsets[w // 2]
        st.wheel_s[w] = s
        x = s
        if r.radius < math.inf and s > 0.0:
            x = r.rho[side] * math.sin(s / r.radius)
        st.wheel_x[w] = x
        p = 2 * w
        if side == 0:
            _slots_at(r.x0, r.index0, r.start0, r.end0, x, st.body, st.offset, p)
        else:
            _slots_at(r.x1, r.index1, r.start1, r.end1, x, st.body, st.offset, p)
        if st.body[p] < 0 and st.body[p + 1] < 0:
            st.counters[ERROR_PAIR] = w
            return OFF_ROUTE
        for j in range(2):
            active = st.body[p + j] >= 0
            if active != st.active[p + j]:
                changed = True
            st.active[p + j] = active
        # an empty slot lies on the wheel's other body, with zero force
        for j in range(2):
            if st.body[p + j] < 0:
                st.body[p + j] = st.body[p + 1 - j]
            st.model_body[p + j] = r.model_body[st.body[p + j]]
            st.pair_x[p + j] = x
            if not pair_window(lk.contact, st.body[p + j], x, st.ids[p + j], st.xs[p + j]):
                if st.active[p + j]:
                    st.counters[ERROR_PAIR] = p + j
                    return TABLES_NOT_PREPARED
    if changed:
        st.counters[REFRESH] = 1  # a pair entered or left: new Jacobian blocks
    return OK


@numba.njit(cache=True, nogil=True)
def contact_inputs(lk, st, rail_u):
    """The pairs' wheelset poses and rail states (``rail_u`` (n_p, 2) the rail displacement,
    ``st.rail_v`` its velocity), with irregularities and the route's curvature."""
    for w in range(st.wheel_x.size):
        st.irr_z[w], st.irr_slope[w] = rail_irregularity(lk.irregularity, st.pair_x[2 * w], w % 2)
        kappa = track_state(lk.curve_starts, lk.curve_coef, st.wheel_s[w])[0]
        st.curvature[2 * w] = kappa
        st.curvature[2 * w + 1] = kappa
    n_ws = st.omega_ref.size
    ws = st.q[WHEELSET_START : WHEELSET_START + 5 * n_ws].reshape((n_ws, 5))
    wv = st.qd[WHEELSET_START : WHEELSET_START + 5 * n_ws].reshape((n_ws, 5))
    pack_contact_inputs(
        ws, wv, st.omega_ref, lk.constants[1], st.offset, rail_u, st.rail_v, st.irr_z,
        st.irr_slope, 2, st.ws, st.rail0,
    )  # fmt: skip


@numba.njit(cache=True, nogil=True)
def wheel_totals(st):
    """Per wheel: the sum over its pairs, the dominant pair; the wheelsets' resultants."""
    for w in range(st.wheel_total.shape[0]):
        a, b = 2 * w, 2 * w + 1
        for f in range(N_TOTAL):
            st.wheel_total[w, f] = st.total[a, f] + st.total[b, f]
        st.dominant[w] = b if st.total[b, T_Q] > st.total[a, T_Q] else a
    for a in range(st.wheel_forces.shape[0]):
        for c in range(5):
            st.wheel_forces[a, c] = (
                st.wheel_total[2 * a, T_FY + c] + st.wheel_total[2 * a + 1, T_FY + c]
            )


@numba.njit(cache=True, nogil=True)
def evaluate_explicit(lk, st):
    """Contact forces on the rail state in ``st.rail0`` (no track response); totals."""
    nw = st.newton
    outside = evaluate_pairs(
        lk.contact, st.ids, st.xs, st.active, lk.sides, lk.constants[1], st.curvature,
        st.pair_x, st.ws, st.rail0, st.cand, st.total, nw.g, nw.geo, nw.work,
    )  # fmt: skip
    st.forces[:] = nw.g
    wheel_totals(st)
    return outside


@numba.njit(cache=True, nogil=True)
def step(lk, st, track):
    """One coupled step (module docstring); returns OK or a negative status."""
    dt, speed = lk.constants[0], lk.constants[1]
    floats, ints, packed_track, work = lk.vehicle
    step_packed(st.q, st.qd, st.clock[1], st.wheel_forces, dt, floats, ints, packed_track, work)
    st.clock[1] += speed * dt
    st.clock[0] += dt
    status = locate(lk, st)
    if status < 0:
        return status
    kind = track_predict(track, st.model_body, st.pair_x, st.active, st.predicted, st.compliance)
    if kind < 0:
        return kind
    contact_inputs(lk, st, st.predicted)
    iterations, outside = solve_pair_forces(
        lk.contact, st.ids, st.xs, st.active, lk.sides, speed, st.curvature, st.pair_x, st.ws,
        st.rail0, st.compliance, kind == KERNEL_IMPLICIT, st.forces, st.cand, st.total,
        TOLERANCE_N, MAX_ITERATIONS, st.newton, st.counters[REFRESH] != 0,
    )  # fmt: skip
    st.counters[REFRESH] = 1 if iterations > 2 else 0  # the Jacobian no longer serves
    n = st.active.size
    status = track_advance(
        track, st.model_body, st.pair_x, st.active, st.forces.reshape((n, 2)), st.rail_u, st.rail_v
    )
    if status < 0:
        return status
    wheel_totals(st)
    st.counters[STEPS] += 1
    st.counters[ITERATIONS] += iterations
    st.counters[OUTSIDE] += outside
    return OK


@numba.njit(cache=True, nogil=True)
def record(st, rec):
    """Append the current state to ``rec``."""
    i = rec.filled[0]
    if i >= rec.time_s.size:
        return
    rec.time_s[i] = st.clock[0]
    rec.x_front_m[i] = st.clock[1]
    for w in range(st.wheel_x.size):
        d = st.dominant[w]
        rec.wheel_x[i, w] = st.wheel_x[w]
        rec.Q[i, w] = st.wheel_total[w, T_Q]
        rec.Y[i, w] = st.wheel_total[w, T_Y]
        rec.body[i, w] = st.body[d]
        for k in range(2):
            rec.normal[i, w, k] = st.cand[d, k, C_N]
            rec.contact_y[i, w, k] = st.cand[d, k, C_Y]
            for c in range(3):
                rec.creepage[i, w, k, c] = st.cand[d, k, C_XIX + c]
            rec.rail_u[i, w, k] = st.rail_u[d, k]
            p = 2 * w + k
            rec.pair_Q[i, w, k] = st.total[p, T_Q]
            rec.pair_Y[i, w, k] = st.total[p, T_Y]
            rec.pair_body[i, p] = st.body[p] if st.active[p] else -1
    rec.q[i] = st.q
    rec.filled[0] = i + 1


@numba.njit(cache=True, nogil=True)
def run_steps(lk, st, rec, track, n_steps):
    """Up to ``n_steps`` steps, recording every ``lk.every``-th (counted over the run);
    returns OK or the first negative status (the state is that of the last step done)."""
    for _ in range(n_steps):
        status = step(lk, st, track)
        if status < 0:
            return status
        if st.counters[STEPS] % lk.every == 0:
            record(st, rec)
    return OK


WHEELSET_START = WHEELSET_SLICE.start
assert C_SPIN == C_XIX + 2 and T_MZ == T_FY + 4  # the record's and the totals' layouts


# -- Python driver ----------------------------------------------------------------------------
@dataclass
class Record:
    """What a run recorded: its :class:`Recording` (``arrays``, whose fields read as the
    record's own: ``record.Q``), the route's body ``names`` the indices refer to, and the
    run's facts."""

    arrays: Recording
    names: tuple[str, ...]
    cpu_s: float = 0.0
    complete: bool = False
    steps_done: int = 0
    contact_iterations: int = 0
    outside_table: int = 0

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
            np.zeros((n_pairs, 2)), np.zeros(n_pairs), np.zeros(n_wheels), np.zeros(n_wheels),
            np.zeros((n_pairs, N_WS)), np.zeros((n_pairs, N_RAIL)),
            np.zeros((n_pairs, 2, N_CAND)), np.zeros((n_pairs, N_TOTAL)), np.zeros(2 * n_pairs),
            newton_work(n_pairs), np.zeros((n_pairs, 2)), np.zeros((2 * n_pairs, 2 * n_pairs)),
            np.zeros((n_pairs, 2)), np.zeros((n_pairs, 2)), np.zeros((n_wheels, N_TOTAL)),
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
        what was computed so far, flagged incomplete."""
        self.start()
        n = self.n_steps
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
                if progress is not None:
                    progress(done, n)
            complete = True
        except KeyboardInterrupt:
            complete = False
        finally:
            cpu_s = time.process_time() - cpu + track.worker_cpu_s() - worker
        if done % self.every != 0:
            record(st, rec)  # the last step done
        return _record(rec, self.rails.names, cpu_s, complete, st)


def _recording(rows: int, st: LoopState) -> Recording:
    rows += 2
    n_w = st.wheel_x.size
    return Recording(
        np.zeros(rows), np.zeros(rows), np.zeros((rows, n_w)), np.zeros((rows, n_w)),
        np.zeros((rows, n_w)), np.zeros((rows, n_w, 2)), np.zeros((rows, n_w, 2)),
        np.zeros((rows, n_w, 2, 3)), np.zeros((rows, n_w, 2)), np.zeros((rows, st.q.size)),
        np.zeros((rows, n_w), np.int64), np.zeros((rows, n_w, 2)), np.zeros((rows, n_w, 2)),
        np.zeros((rows, 2 * n_w), np.int64), np.zeros(1, np.int64),
    )  # fmt: skip


def _record(
    rec: Recording, names: tuple[str, ...], cpu_s: float, complete: bool, st: LoopState
) -> Record:
    n = int(rec.filled[0])
    arrays = Recording._make([*(a[:n].copy() for a in rec[:-1]), np.array([n])])
    return Record(
        arrays, names, cpu_s, complete, steps_done=int(st.counters[STEPS]),
        contact_iterations=int(st.counters[ITERATIONS]), outside_table=int(st.counters[OUTSIDE]),
    )  # fmt: skip


__all__ = ["Loop", "Record", "Recording", "run_steps", "step"]
