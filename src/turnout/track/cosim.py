"""FE in co-simulation (Univ. Eiffel's approach): the FE track as a separate solver.

The vehicle (load) side and the track side each have their own integrator and exchange once per
step, staggered, with a one-step lag (the paper's VOCO–Ansys coupling):

1. the load side moves to t_n+1 and asks :meth:`FECoSimulation.predict` for the rail
   displacement at its contact points: it gets the **last exchanged** displacement, the track
   at t_n (re-read at the new points when they moved). That is the whole "prediction" of a
   co-simulation: the load side does not know how the rail will move during the step;
2. it computes the contact forces at t_n+1 from it and hands them to
   :meth:`~FECoSimulation.advance`;
3. the track side integrates t_n → t_n+1 under those forces (FEDirect's generalised-α step,
   one solve) and returns the rail displacement and velocity at the points, which are what the
   load side sees next step.

There is no :meth:`~FECoSimulation.compliance`: the exchange is explicit by nature. The track side
(:class:`~turnout.track.cosim_transport.TrackServer`) lives behind a message interface, either in
this process (``placement="inline"``) or in a worker process (``placement="process"``, the
default: the FE model is pickled to it once, then each request is one raw float64 frame over a
pipe). Both placements run the same arithmetic and give bit-identical results.

Measured on the 12 m plain line (2,088 dofs) with a 500 kg wheel under P = 100 kN on a linear
contact spring k_c at midspan (x = 6.0 m, left rail), Newmark track, velocity-Verlet wheel;
reproduce with ``python -m turnout.track.cosim_study`` (or ``python benchmarks/cosim_lag.py``,
~25 s):

* **Lag.** Against the monolithic coupling of the same load side (FEDirect, contact solved
  implicitly through the compliance, Newmark wheel), k_c = 3·10⁸ N/m, 20 ms after a 10 mm/s
  downward wheel kick, max |ΔF| / max |F − P|:

  ==========  =========  =========
  Δt          error      order
  ==========  =========  =========
  100 µs      7.26 %
  50 µs       3.42 %     1.09
  25 µs       1.66 %     1.04
  12.5 µs     0.81 %     1.03
  ==========  =========  =========

  First order, as a one-step lag must be (the monolithic run is second order). The load side
  sees u_n = u_n+1 − Δt u̇, so the rail is pushed by an extra k_c Δt u̇ along its own velocity:
  the lag is a negative damping k_c Δt at the contact.
* **Stability.** That negative damping has to be outweighed by the track's damping at the
  frequency where the loop goes unstable, so the limit is not the CFL-like Δt < 2/ω_c of an
  explicit contact spring. Newmark's average acceleration is the trapezoidal rule, so the track
  seen from the contact is exactly the FE receptance α(s) at s = (2/Δt)(z − 1)/(z + 1); with the
  velocity-Verlet wheel the staggered loop's characteristic equation is
  1 + k_c [Δt² z / (m (z − 1)²) + z⁻¹ α(s(z))] = 0, and
  :func:`~turnout.track.cosim_study.critical_time_step` finds the Δt at which a root reaches
  |z| = 1 (one complex solve per frequency, ~1 s). The naive estimate 2/ω_c, ω_c = √(k_c/m_eff),
  uses m_eff = the reduced mass of the wheel and the rail's one-step mass β Δt²/c_zz(Δt) (c_zz:
  FEDirect's one-step compliance under the wheel), iterated to consistency in Δt:

  ========  ========  ========  ========  ======  =====
  k_c       Δt_crit   at        2/ω_c     m_eff   ratio
  ========  ========  ========  ========  ======  =====
  1e8 N/m   1.94 ms   265 Hz    3.12 ms   243 kg  1.6
  3e8 N/m   452 µs    442 Hz    1.13 ms   96 kg   2.5
  1e9 N/m   76.3 µs   1.24 kHz  403 µs    41 kg   5.3
  3e9 N/m   55.0 µs   1.93 kHz  175 µs    23 kg   3.2
  1e10 N/m  1.82 µs   16.9 kHz  71 µs     13 kg   39
  ========  ========  ========  ========  ======  =====

  The time-domain runs agree: for k_c ≤ 3e9 N/m, 3,000 steps at 0.9 Δt_crit decay (RMS ratio of
  the last to the second quarter 0.02–0.16) and at 1.1 Δt_crit grow (×27 to ×7·10¹⁴). At
  1e10 N/m the unstable mode is a lightly damped rail mode at 16.8 kHz and grows slowly: ×3.7
  from its minimum over 24,000 steps at 1.2 Δt_crit, ×460 at 1.65 Δt_crit. 2/ω_c is not
  conservative in any case: it misses the limit by 1.6× for a soft contact and by an order of
  magnitude for a stiff one. A Hertz contact under 100 kN (k_c ≈ 1–1.5·10⁹ N/m) is stable here
  for Δt below 75 µs at midspan (1.5e9 N/m: 75.1 µs; 1e9 N/m: 100 µs a quarter span off
  midspan, 118 µs above a sleeper); the paper's 10 µs is well inside, its step being set by the
  contact's accuracy rather than by the coupling.
* **Transport.** A step is one round trip: the reply to ``advance`` carries the rail motion at
  the points' slots (the dofs of their elements' nodes), so the load side re-reads the rail at
  the next step's points itself while they stay on their elements, and asks the track side
  (``evaluate``) only when a point enters a new element (every ~340 steps per axle at
  160 km/h). The load side's part of it is compiled (:class:`CoSimulationKernel`: the Hermite
  map, the re-read, the frames); the pipe is the step's one call back into Python. Both
  processes share one core (the exchange alternates strictly, so they never need two, and a
  hand-over on one core is a local context switch:
  :func:`~turnout.track.cosim_transport._share_a_core`). On the turnout with the 47 m
  extension (24,804 dofs) under 8 moving wheel loads, the kernels alone (``python
  benchmarks/formulations.py --formulations cosim,fe``): 65–67 CPU s per simulated s for both
  processes together against 42 for FEDirect; the difference is the two hand-overs per step
  and the track side's Python around its compiled step. Starting the worker (spawn, imports,
  the model and matrices pickled once) takes ~1 s.
"""

from __future__ import annotations

import weakref
from typing import NamedTuple

import numba
import numpy as np
from numpy.typing import NDArray

from turnout.errors import InputError
from turnout.fe.assembly import SystemMatrices, assemble
from turnout.fe.model import FEModel
from turnout.track.base import (
    KERNEL_EXPLICIT,
    KERNEL_OFF_RAIL,
    ContactPoints,
    FloatArray,
    RailState,
    TrackDofs,
    TrackFormulation,
    advance_kernel,
    register_kernel,
)
from turnout.track.cosim_transport import (
    KINDS,
    Channel,
    InlineChannel,
    ProcessChannel,
    TrackServer,
)
from turnout.track.integrators import GeneralizedAlpha
from turnout.track.loads import MapperTables, PointMapper, map_point
from turnout.track.points import PointArrays, point_arrays
from turnout.validation import require_choice, require_positive

PLACEMENTS = ("process", "inline")


class FECoSimulation(TrackFormulation):
    """The FE track in co-simulation: staggered explicit exchange with a one-step lag.

    Args:
        model: the FE track model (sent to the track side once).
        dt: the common time step of both sides [s].
        scheme: the track side's integrator (Newmark's average acceleration by default).
        placement: ``process`` (a worker process behind a pipe) or ``inline`` (same process).
        matrices: M, C, K if already assembled (else assembled here, once).
        timeout_s: ``process`` only: longest wait for a reply before the worker is declared hung.
        start_method: ``process`` only: ``spawn`` (default) or ``forkserver``.

    Close it (:meth:`close`, or use it as a context manager, as every formulation) to stop a
    worker process; a finaliser also stops it when the object is collected or the interpreter
    exits.
    """

    name = "cosim"
    implicit = False

    def __init__(
        self,
        model: FEModel,
        dt: float = 1e-5,
        *,
        scheme: GeneralizedAlpha | None = None,
        placement: str = "process",
        matrices: SystemMatrices | None = None,
        timeout_s: float = 120.0,
        start_method: str = "spawn",
    ) -> None:
        super().__init__(require_positive("dt", dt))
        self.placement = require_choice("placement", placement, PLACEMENTS)
        self.model = model
        self.scheme = scheme or GeneralizedAlpha.newmark()
        matrices = matrices or assemble(model)
        self.channel: Channel
        if placement == "inline":
            self.channel = InlineChannel(TrackServer(model, dt, self.scheme, matrices))
        else:
            self.channel = ProcessChannel(
                model,
                dt,
                self.scheme,
                matrices,
                timeout_s=timeout_s,
                start_method=start_method,
            )
        self._exchanged = 0  # round trips made from Python (the kernel counts its own)
        self._mapper = PointMapper(model)
        self._kernel: CoSimulationKernel | None = None

    # -- contract -------------------------------------------------------------------------------
    def dofs(self, n_wheelsets: int) -> TrackDofs:
        """The FE model's dofs, integrated on the track side (Table 3)."""
        return TrackDofs(int(self.model.dofs.n_dofs), "FE dofs")

    def static(self, points: ContactPoints, forces: FloatArray) -> None:
        _, _, slot_u, slot_v = self.channel.request("static", points, forces)
        self._exchanged += 1
        k = self.kernel(len(points))
        dofs = self._mapper.map(points).dofs.ravel()
        _keep_exchanged(k, dofs, slot_u, slot_v)
        self.time = 0.0

    def state(self, points: ContactPoints) -> RailState:
        """The last exchanged rail motion, read at ``points`` (by the track side if they moved)."""
        u, v = self._read(points)
        return RailState(u, v)

    def predict(self, points: ContactPoints) -> FloatArray:
        """The rail displacement the load side works with during the coming step: the last
        exchanged one (the track at the current time t_n), read at ``points``. Unlike the
        implicit formulations it is not completed by a compliance term; the one-step lag is the
        nature of the staggered exchange."""
        return self._read(points)[0]

    def compliance(self, points: ContactPoints) -> FloatArray:
        raise NotImplementedError(
            "co-simulation exchanges explicitly (forces in, rail displacements out, one-step "
            "lag): it has no compliance for a monolithic coupling; use FEDirect ('fe') for that"
        )

    def advance(self, points: ContactPoints, forces: FloatArray) -> None:
        F = np.asarray(forces, dtype=float)
        if F.size != 2 * len(points):
            raise InputError("forces", F.shape, f"an ({len(points)}, 2) array, columns (y, z)")
        n = len(points)
        arrays = self._arrays(points)
        self._mapper.map(points)  # raises, naming a point off its rail
        F = np.ascontiguousarray(F.reshape(-1, 2))
        advance_kernel(self.kernel(n), *arrays, F, np.empty((n, 2)), np.empty((n, 2)))
        self.time += self.dt

    @property
    def exchanges(self) -> int:
        """Request/reply round trips so far (one per step, two when a point enters another
        element)."""
        k = self._kernel
        return self._exchanged + (int(k.counts[2]) if k is not None else 0)

    def worker_cpu_s(self) -> float:
        """CPU time [s] of the track side's worker process so far (0 inline: it is this
        process's own); add it to this process's to get the co-simulation's cost."""
        cpu = getattr(self.channel, "worker_cpu_s", lambda: None)()
        return 0.0 if cpu is None else float(cpu)

    # -- compiled step ---------------------------------------------------------------------------
    def kernel(self, n_points: int = 16) -> CoSimulationKernel:
        """The compiled exchange's state; the frames go over the channel through a callback
        (the one Python call of a step)."""
        k = self._kernel
        if k is None or k.selected.size < n_points:
            if k is not None:
                self._exchanged += int(k.counts[2])
            _OWNERS[id(self)] = self
            n = n_points
            self._kernel = k = CoSimulationKernel(
                np.array([id(self)], dtype=np.int64), self._mapper.tables,
                np.zeros(n, np.int64), np.zeros((n, 2, 4), np.int64), np.zeros((n, 2, 4)),
                np.full(8 * n, -1, np.int64), np.zeros(8 * n), np.zeros(8 * n),
                np.zeros(3, np.int64), np.zeros(2 + 5 * n), np.zeros(20 * n),
            )  # fmt: skip
        return k

    def _arrays(self, points: ContactPoints) -> PointArrays:
        return point_arrays(self.model.rail_names, points)

    def _read(self, points: ContactPoints) -> tuple[FloatArray, FloatArray]:
        n = len(points)
        arrays = self._arrays(points)
        u, v = np.empty((n, 2)), np.empty((n, 2))
        if cosim_read(self.kernel(n), *arrays, u, v) < 0:
            self._mapper.map(points)  # raises, naming the point off its rail
        return u, v

    # -- life cycle -----------------------------------------------------------------------------
    def close(self) -> None:
        """Stop the track side (the worker process, if any); further calls raise."""
        self.channel.close()  # the kernel's callback then meets the closed channel's error


_OWNERS: weakref.WeakValueDictionary[int, FECoSimulation] = weakref.WeakValueDictionary()
"""The co-simulations a compiled step may call back, by handle (id)."""
EVALUATE, ADVANCE = (float(KINDS.index(kind)) for kind in ("evaluate", "advance"))


class CoSimulationKernel(NamedTuple):
    """The load side's part of the exchange, compiled: ``handle`` of the co-simulation (the
    callback's key), the Hermite map of the active points (``selected``, ``point_dofs``,
    ``point_weights``), the last exchange's slot dofs and rail motion there (``last_dofs``,
    ``slot_u``, ``slot_v``), ``counts`` (active points, slots of the last exchange,
    exchanges made), and the request and reply frames (:mod:`~turnout.track.cosim_transport`)."""

    handle: NDArray[np.int64]
    mapper: MapperTables
    selected: NDArray[np.int64]
    point_dofs: NDArray[np.int64]
    point_weights: FloatArray
    last_dofs: NDArray[np.int64]
    slot_u: FloatArray
    slot_v: FloatArray
    counts: NDArray[np.int64]
    frame: FloatArray
    reply: FloatArray


def _exchange_callback(handle: int, frame: FloatArray, reply: FloatArray) -> int:
    return _OWNERS[handle].channel.exchange(frame, reply)


# not nogil: its object-mode block (the exchange with the track process) takes the GIL in any
# case, and numba warns that nogil cannot apply to it; its callers below release the GIL
@numba.njit(cache=True)
def _exchange(k, kind, body, x, forces):
    """Send the active points (and their ``forces`` for an advance), keep the reply's rail
    motion at their slots."""
    n = k.counts[0]
    f = k.frame
    f[0] = kind
    f[1] = n
    for i in range(n):
        p = k.selected[i]
        f[2 + i] = body[p]
        f[2 + n + i] = x[p]
        f[2 + 2 * n + i] = 0.0
        f[2 + 3 * n + 2 * i] = forces[p, 0]
        f[2 + 3 * n + 2 * i + 1] = forces[p, 1]
    words = 2 + 5 * n
    with numba.objmode(got="int64"):
        got = _exchange_callback(k.handle[0], f[:words], k.reply)
    slots = 8 * n
    start = 4 * n  # after u and v at the points
    for s in range(slots):
        k.slot_u[s] = k.reply[start + s]
        k.slot_v[s] = k.reply[start + slots + s]
        k.last_dofs[s] = k.point_dofs[s // 8, (s // 4) % 2, s % 4]
    k.counts[1] = slots
    k.counts[2] += 1
    return got


@numba.njit(cache=True, nogil=True)
def _map_active(k, body, x, active):
    """Hermite maps of the active points; whether their slots are the last exchange's."""
    n = 0
    for p in range(active.size):
        if active[p]:
            if not map_point(k.mapper, body[p], x[p], k.point_dofs[n], k.point_weights[n]):
                return -1
            k.selected[n] = p
            n += 1
    k.counts[0] = n
    if 8 * n != k.counts[1]:
        return 0
    for s in range(8 * n):
        if k.last_dofs[s] != k.point_dofs[s // 8, (s // 4) % 2, s % 4]:
            return 0
    return 1


@numba.njit(cache=True, nogil=True)
def _motion(k, u, v):
    """Rail motion at the active points from the last exchange's slot values."""
    u[:] = 0.0
    v[:] = 0.0
    for i in range(k.counts[0]):
        p = k.selected[i]
        for d in range(2):
            for m in range(4):
                w = k.point_weights[i, d, m]
                u[p, d] += w * k.slot_u[8 * i + 4 * d + m]
                v[p, d] += w * k.slot_v[8 * i + 4 * d + m]


@numba.njit(cache=True, nogil=True)
def cosim_read(k, body, x, active, u, v):
    """The last exchanged rail motion at the points: re-read from the slot values while every
    point stays on its element, asked of the track side (an ``evaluate``) when one leaves it."""
    same = _map_active(k, body, x, active)
    if same < 0:
        return KERNEL_OFF_RAIL
    if same == 0:
        _exchange(k, EVALUATE, body, x, np.zeros((body.size, 2)))
    _motion(k, u, v)
    return 0


@numba.njit(cache=True, nogil=True)
def cosim_predict(k, body, x, active, u, c):
    """The compiled contract's prediction: the last exchanged rail displacement (explicit)."""
    c[:] = 0.0
    v = np.empty_like(u)
    status = cosim_read(k, body, x, active, u, v)
    return status if status < 0 else KERNEL_EXPLICIT


@numba.njit(cache=True, nogil=True)
def cosim_advance(k, body, x, active, forces, u, v):
    """The compiled contract's step: one exchange with the track side."""
    if _map_active(k, body, x, active) < 0:
        return KERNEL_OFF_RAIL
    _exchange(k, ADVANCE, body, x, forces)
    _motion(k, u, v)
    return 0


@numba.njit(cache=True, nogil=True)
def _keep_exchanged(k, dofs, slot_u, slot_v):
    """Keep a Python-side exchange's slots (``dofs``, rail motion there)."""
    n = dofs.size
    k.last_dofs[:n] = dofs
    k.slot_u[:n] = slot_u
    k.slot_v[:n] = slot_v
    k.counts[1] = n


register_kernel(CoSimulationKernel, cosim_predict, cosim_advance)
