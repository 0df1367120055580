"""Compiled generalised forces and time step of the vehicle (numba).

One call computes everything the vehicle needs per step, so a step of the coupled loop costs
one dispatch (~1 µs) plus a few µs of arithmetic; no temporaries beyond two small work arrays.
Array layouts are those of :class:`turnout.vehicle.assembly.VehicleArrays` and
:class:`turnout.vehicle.track_geometry.TrackTables`.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from turnout.vehicle.track_geometry import segment_index, track_state

_N_BODIES = 7
_N_DOFS = 35
_WHEELSET_START = 15
# VehicleArrays.body columns
_BX, _BMASS, _BIXX, _BIZZ, _BH, _BGYRO = range(6)


@numba.njit(cache=True, nogil=True)
def bump_force(delta, table):
    """Bump stop force [N] at deflection ``delta`` [m]: odd, 0 inside the free play, linear
    interpolation of ``table`` (2, n) and the last slope beyond it. Positive for delta > 0."""
    d = abs(delta)
    xs = table[0]
    fs = table[1]
    n = xs.size
    if d <= xs[0]:
        return 0.0
    if n == 1:
        return 0.0
    k = 1
    while k < n - 1 and xs[k] < d:
        k += 1
    force = fs[k - 1] + (fs[k] - fs[k - 1]) * (d - xs[k - 1]) / (xs[k] - xs[k - 1])
    return math.copysign(force, delta)


@numba.njit(cache=True, nogil=True)
def bump_force_array(deltas, table, out):
    """:func:`bump_force` for every element of 1-D ``deltas`` into ``out``."""
    for i in range(deltas.size):
        out[i] = bump_force(deltas[i], table)


@numba.njit(cache=True, nogil=True)
def _track_at_bodies(x_front, body, starts, coef, ts):
    for b in range(_N_BODIES):
        state = track_state(starts, coef, x_front + body[b, _BX])
        for j in range(6):
            ts[b, j] = state[j]


@numba.njit(cache=True, nogil=True)
def _offsets(speed, body, conns, ts, g, gd):
    """Offsets (y, roll, yaw) of each connection's outer body in its frame body's track frame,
    and their rates (speed × d/dx)."""
    for c in range(conns.shape[0]):
        o = conns[c, 0]
        f = conns[c, 1]
        a = body[f, _BX] - body[o, _BX]
        h = body[o, _BH]
        # κ, κ', ψ_t, Ψ, φ_t, φ_t' at the two bodies
        lateral = ts[f, 3] - ts[o, 3] - a * ts[o, 2]  # route's offset from the outer tangent
        d_yaw = ts[o, 2] - ts[f, 2]
        d_roll = ts[o, 4] - ts[f, 4]
        g[c, 0] = -lateral - a * d_yaw + h * d_roll
        g[c, 1] = d_roll
        g[c, 2] = d_yaw
        lateral_rate = ts[f, 2] - ts[o, 2] - a * ts[o, 0]
        yaw_rate = ts[o, 0] - ts[f, 0]
        roll_rate = ts[o, 5] - ts[f, 5]
        gd[c, 0] = speed * (-lateral_rate - a * yaw_rate + h * roll_rate)
        gd[c, 1] = speed * roll_rate
        gd[c, 2] = speed * yaw_rate


@numba.njit(cache=True, nogil=True)
def generalized_forces(
    q, qd, x_front, wheel_forces, speed, gravity, lin_ptr, lin_idx, lin_val, body, conns,
    geo_idx, geo_val, bump_rows, bump_offset, bump_table, starts, coef, out
):  # fmt: skip
    """Write the generalised forces [N, N m] at (q, q̇) with the leading axle at ``x_front``
    into ``out`` (35,). ``wheel_forces`` (4, 5): Fy, Fz, Mx, My, Mz on each wheelset.

    ``lin_*``: K and D in CSR form (``lin_val`` (nnz, 2) holds K, D); ``geo_idx`` (n, 3)
    (connection, dof, offset component) and ``geo_val`` (n, 2) the nonzero K_conn, C_conn
    columns of the outer bodies' (y, roll, yaw).
    """
    if q.size != _N_DOFS or qd.size != _N_DOFS or out.size != _N_DOFS:
        raise ValueError("q, qd and out must have 35 entries")
    if wheel_forces.shape[0] != 4 or wheel_forces.shape[1] != 5:
        raise ValueError("wheel_forces must be (4, 5): Fy, Fz, Mx, My, Mz per wheelset")
    for i in range(_N_DOFS):
        acc = 0.0
        for p in range(lin_ptr[i], lin_ptr[i + 1]):
            j = lin_idx[p]
            acc -= lin_val[p, 0] * q[j] + lin_val[p, 1] * qd[j]
        out[i] = acc
    ts = np.empty((_N_BODIES, 6))
    _track_at_bodies(x_front, body, starts, coef, ts)
    v2 = speed * speed
    for b in range(_N_BODIES):
        kappa, dkappa, roll, droll = ts[b, 0], ts[b, 1], ts[b, 4], ts[b, 5]
        m = body[b, _BMASS]
        s, c = math.sin(roll), math.cos(roll)
        # gravity and centrifugal pseudo-force in the canted, curving frame
        out[5 * b] += m * (gravity * s - v2 * kappa * c)
        out[5 * b + 1] += m * (gravity * c + v2 * kappa * s)
        # the frame's yaw acceleration V² κ' (transitions); spin I_y V/r0 of the wheelsets
        # against the frame's yaw rate V κ and roll rate V φ_t'
        out[5 * b + 4] -= body[b, _BIZZ] * v2 * dkappa
        out[5 * b + 2] -= body[b, _BGYRO] * speed * kappa
        out[5 * b + 4] += body[b, _BGYRO] * speed * droll
    n_conn = conns.shape[0]
    g = np.empty((n_conn, 3))
    gd = np.empty((n_conn, 3))
    _offsets(speed, body, conns, ts, g, gd)
    for p in range(geo_idx.shape[0]):
        cn, i, j = geo_idx[p, 0], geo_idx[p, 1], geo_idx[p, 2]
        out[i] -= geo_val[p, 0] * g[cn, j] + geo_val[p, 1] * gd[cn, j]
    for s in range(bump_rows.shape[0]):
        delta = bump_offset[s, 0] * g[s, 0] + bump_offset[s, 1] * g[s, 1]
        delta += bump_offset[s, 2] * g[s, 2]
        for j in range(_N_DOFS):
            delta += bump_rows[s, j] * q[j]
        force = bump_force(delta, bump_table)
        if force != 0.0:
            for j in range(_N_DOFS):
                out[j] -= force * bump_rows[s, j]
    for w in range(4):
        for k in range(5):
            out[_WHEELSET_START + 5 * w + k] += wheel_forces[w, k]


@numba.njit(cache=True, nogil=True)
def step(
    q, qd, x_front, wheel_forces, dt, inv_mass, speed, gravity, lin_ptr, lin_idx, lin_val,
    body, conns, geo_idx, geo_val, bump_rows, bump_offset, bump_table, starts, coef, jumps, work
):  # fmt: skip
    """Advance (q, q̇) in place by ``dt`` from the leading axle at ``x_front``: semi-implicit
    (symplectic) Euler, q̇ += dt M⁻¹ f(q, q̇); q += dt q̇; then the velocity jumps of bodies
    whose x passed a step of the curvature or of the cant rate during the step."""
    generalized_forces(
        q, qd, x_front, wheel_forces, speed, gravity, lin_ptr, lin_idx, lin_val, body, conns,
        geo_idx, geo_val, bump_rows, bump_offset, bump_table, starts, coef, work
    )  # fmt: skip
    for i in range(_N_DOFS):
        qd[i] += dt * work[i] * inv_mass[i]
        q[i] += dt * qd[i]
    for b in range(_N_BODIES):
        x0 = x_front + body[b, _BX]
        k0 = segment_index(starts, x0)
        k1 = segment_index(starts, x0 + speed * dt)
        for k in range(k0, k1):
            # the frame's yaw rate V κ and roll rate V φ_t' jump; the body's absolute ones
            # do not, so its rates relative to the frame jump the other way (a CoG h above
            # the roll axis also moves laterally with the frame's roll)
            qd[5 * b + 4] -= speed * jumps[k, 0]
            qd[5 * b + 2] -= speed * jumps[k, 1]
            qd[5 * b] -= body[b, _BH] * speed * jumps[k, 1]


# -- packed calls ---------------------------------------------------------------------------
# A numba dispatch costs ~80 ns per array argument; the model's ~20 constant arrays therefore
# travel as three flat arrays (floats, ints, track) and are unpacked as views inside (~0.5 µs,
# mostly the reshapes: still half the cost of passing them one by one).
_HEADER = 8


def pack(speed, gravity, inv_mass, arrays, tables):
    """(floats, ints, track) flat arrays of everything constant in :func:`step`."""
    a = arrays
    header = np.zeros(_HEADER, dtype=np.int64)
    header[:6] = (
        a.lin_idx.size, a.geo_idx.shape[0], a.connections.shape[0], a.bump_rows.shape[0],
        a.bump_table.shape[1], tables.starts.size,
    )  # fmt: skip
    ints = np.concatenate(
        [header, a.lin_ptr, a.lin_idx, a.connections.ravel(), a.geo_idx.ravel()]
    ).astype(np.int64)
    floats = np.concatenate(
        [
            [speed, gravity], inv_mass, a.lin_val.ravel(), a.body.ravel(), a.geo_val.ravel(),
            a.bump_rows.ravel(), a.bump_offset.ravel(), a.bump_table.ravel(),
        ]
    )  # fmt: skip
    track = np.concatenate([tables.starts, tables.coef.ravel(), tables.jumps.ravel()])
    return floats, ints, track


@numba.njit(cache=True, nogil=True)
def unpack(floats, ints, track):
    """Views of the arrays packed by :func:`pack`."""
    nnz, n_geo, n_conn = ints[0], ints[1], ints[2]
    n_bump, n_table, n_starts = ints[3], ints[4], ints[5]
    i = _HEADER
    lin_ptr = ints[i : i + _N_DOFS + 1]
    i += _N_DOFS + 1
    lin_idx = ints[i : i + nnz]
    i += nnz
    conns = ints[i : i + 2 * n_conn].reshape((n_conn, 2))
    i += 2 * n_conn
    geo_idx = ints[i : i + 3 * n_geo].reshape((n_geo, 3))
    speed, gravity = floats[0], floats[1]
    j = 2
    inv_mass = floats[j : j + _N_DOFS]
    j += _N_DOFS
    lin_val = floats[j : j + 2 * nnz].reshape((nnz, 2))
    j += 2 * nnz
    body = floats[j : j + 6 * _N_BODIES].reshape((_N_BODIES, 6))
    j += 6 * _N_BODIES
    geo_val = floats[j : j + 2 * n_geo].reshape((n_geo, 2))
    j += 2 * n_geo
    bump_rows = floats[j : j + _N_DOFS * n_bump].reshape((n_bump, _N_DOFS))
    j += _N_DOFS * n_bump
    bump_offset = floats[j : j + 3 * n_bump].reshape((n_bump, 3))
    j += 3 * n_bump
    bump_table = floats[j : j + 2 * n_table].reshape((2, n_table))
    starts = track[:n_starts]
    coef = track[n_starts : n_starts + 6 * (n_starts + 1)].reshape((n_starts + 1, 6))
    jumps = track[7 * n_starts + 6 :].reshape((n_starts, 2))
    return (
        speed, gravity, inv_mass, lin_ptr, lin_idx, lin_val, body, conns, geo_idx, geo_val,
        bump_rows, bump_offset, bump_table, starts, coef, jumps,
    )  # fmt: skip


@numba.njit(cache=True, nogil=True)
def forces_packed(q, qd, x_front, wheel_forces, floats, ints, track, out):
    """:func:`generalized_forces` with the model's constants packed by :func:`pack`."""
    packed = unpack(floats, ints, track)
    (speed, gravity, _, lin_ptr, lin_idx, lin_val, body, conns, geo_idx, geo_val, bump_rows,
     bump_offset, bump_table, starts, coef, _) = packed  # fmt: skip
    generalized_forces(
        q, qd, x_front, wheel_forces, speed, gravity, lin_ptr, lin_idx, lin_val, body, conns,
        geo_idx, geo_val, bump_rows, bump_offset, bump_table, starts, coef, out
    )  # fmt: skip


@numba.njit(cache=True, nogil=True)
def step_packed(q, qd, x_front, wheel_forces, dt, floats, ints, track, work):
    """:func:`step` with the model's constants packed by :func:`pack`."""
    packed = unpack(floats, ints, track)
    (speed, gravity, inv_mass, lin_ptr, lin_idx, lin_val, body, conns, geo_idx, geo_val,
     bump_rows, bump_offset, bump_table, starts, coef, jumps) = packed  # fmt: skip
    step(
        q, qd, x_front, wheel_forces, dt, inv_mass, speed, gravity, lin_ptr, lin_idx, lin_val,
        body, conns, geo_idx, geo_val, bump_rows, bump_offset, bump_table, starts, coef,
        jumps, work
    )  # fmt: skip


@numba.njit(cache=True, nogil=True)
def run_packed(q, qd, x_front, wheel_forces, dt, n_steps, floats, ints, track, work):
    """``n_steps`` of :func:`step` under constant ``wheel_forces``; returns the final x_front."""
    packed = unpack(floats, ints, track)
    (speed, gravity, inv_mass, lin_ptr, lin_idx, lin_val, body, conns, geo_idx, geo_val,
     bump_rows, bump_offset, bump_table, starts, coef, jumps) = packed  # fmt: skip
    x = x_front
    for _ in range(n_steps):
        step(
            q, qd, x, wheel_forces, dt, inv_mass, speed, gravity, lin_ptr, lin_idx, lin_val,
            body, conns, geo_idx, geo_val, bump_rows, bump_offset, bump_table, starts, coef,
            jumps, work
        )  # fmt: skip
        x += speed * dt
    return x
