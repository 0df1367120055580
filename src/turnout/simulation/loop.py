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
arrays, so Python is entered once per block (:class:`~turnout.simulation.engine.Loop`: a few
hundred steps, where the contact tables and the track's lazily built data are prepared for the
stretch the block will cover, progress is reported and Ctrl-C is noticed). The run starts from
the static equilibrium of vehicle, contact and track
(:meth:`~turnout.simulation.engine.Loop.start`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np
from numpy.typing import NDArray

from turnout.contact.wheel_rail import (
    C_N,
    C_SPIN,
    C_XIX,
    C_Y,
    N_TOTAL,
    T_FY,
    T_MZ,
    T_Q,
    T_Y,
)
from turnout.simulation.irregularity import rail_irregularity
from turnout.simulation.newton import NewtonWork, evaluate_pairs, solve_pair_forces
from turnout.simulation.pairs import ContactKernel, pair_window
from turnout.track.base import (
    KERNEL_IMPLICIT,
    track_advance,
    track_predict,
)
from turnout.vehicle.kernels import step_packed
from turnout.vehicle.layout import WHEELSET_SLICE
from turnout.vehicle.track_geometry import track_state

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

TOLERANCE_N = 1e-3
"""Wheel–rail force residual at which the step's contact solve stops [N]."""
MAX_ITERATIONS = 20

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
    (``ids``, ``xs``, kept while ``window_body`` and x stay), contact inputs and outputs, the
    rail forces (y, z per pair), the force solve's work (:class:`NewtonWork`), the track's
    predicted displacement and compliance, the rail motion at the end of the step; per wheel
    its side table's interval (``side_interval``), the totals over its pairs and the pair
    that carries the larger Q (``dominant``).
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
    window_body: IntArray
    side_interval: IntArray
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
    bodies); per wheel and slot ``pair_Q``, ``pair_Y`` [N] and ``pair_u`` (y, z) [m], the rail
    displacement of the slot's body at the wheel's x (the track's at every pair, touched or
    not; an empty slot repeats the other's); per pair ``pair_body`` (−1: none).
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
    pair_u: FloatArray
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
def _slots_at(tx, tindex, tstart, tend, x, body, offset, p, k):
    """Bodies and offsets of the two slots of the wheel at ``x`` into pairs p, p + 1, from the
    table's interval holding ``x`` (``k`` the last step's: kept while ``x`` stays in it);
    returns the interval."""
    last = tx.size - 1
    if not (0 <= k < last and tx[k] <= x < tx[k + 1]):
        k = np.searchsorted(tx, x, side="right") - 1
    for j in range(2):
        if k < 0 or k >= last or tindex[k, j] < 0:
            body[p + j] = -1
            offset[p + j] = 0.0
        else:
            w = (x - tx[k]) / (tx[k + 1] - tx[k])
            body[p + j] = tindex[k, j]
            offset[p + j] = tstart[k, j] + w * (tend[k, j] - tstart[k, j])
    return k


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
        k = st.side_interval[w]
        if side == 0:
            k = _slots_at(r.x0, r.index0, r.start0, r.end0, x, st.body, st.offset, p, k)
        else:
            k = _slots_at(r.x1, r.index1, r.start1, r.end1, x, st.body, st.offset, p, k)
        st.side_interval[w] = k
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
            q = p + j
            st.model_body[q] = r.model_body[st.body[q]]
            st.pair_x[q] = x
            kept = st.window_body[q] == st.body[q] and st.ids[q, 0] >= 0 and st.ids[q, 1] >= 0
            if kept and (st.xs[q, 0] == st.xs[q, 1] or st.xs[q, 0] <= x < st.xs[q, 1]):
                continue  # the same two slices as the last step
            if pair_window(lk.contact, st.body[q], x, st.ids[q], st.xs[q]):
                st.window_body[q] = st.body[q]
            else:
                st.window_body[q] = -1
                if st.active[q]:
                    st.counters[ERROR_PAIR] = q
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
        st.pair_x, st.ws, st.rail0, st.cand, st.total, nw.g, nw.geo, nw.work, nw.kp,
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
            for c in range(2):
                rec.pair_u[i, w, k, c] = st.rail_u[p, c]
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


__all__ = [
    "LoopKernel",
    "LoopState",
    "Recording",
    "RouteKernel",
    "contact_inputs",
    "evaluate_explicit",
    "locate",
    "record",
    "run_steps",
    "step",
]
