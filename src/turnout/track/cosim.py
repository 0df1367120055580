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
  160 km/h). The worker is pinned to one core, so it wakes next to its caches after each
  hand-over. On the turnout with the 47 m extension (24,804 dofs) under 8 moving wheel loads
  (``python benchmarks/formulations.py --formulations cosim,fe``): 136–161 CPU s per simulated
  s for both processes together against 63 inline and 79–99 for FEDirect; each hand-over
  costs both processes a wake-up, which is what separates the placements. Starting the worker
  (spawn, imports, the model and matrices pickled once) takes ~1 s.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass
from types import TracebackType
from typing import NamedTuple

import numba
import numpy as np
from numpy.typing import NDArray

from turnout.errors import InputError
from turnout.fe.assembly import SystemMatrices, assemble
from turnout.fe.model import FEModel
from turnout.track.base import (
    KERNEL_EXPLICIT,
    ContactPoints,
    FloatArray,
    RailState,
    TrackFormulation,
    register_kernel,
)
from turnout.track.cosim_transport import Channel, InlineChannel, ProcessChannel, TrackServer
from turnout.track.integrators import GeneralizedAlpha
from turnout.track.loads import PointMapper
from turnout.track.slots import hermite_rows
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

    Close it (:meth:`close`, or use it as a context manager) to stop a worker process; a
    finaliser also stops it when the object is collected or the interpreter exits.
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
        #: number of request/reply round trips so far (one per step, two if the points move)
        self.exchanges = 0
        self._mapper = PointMapper(model)
        self._last: _Exchange | None = None

    # -- contract -------------------------------------------------------------------------------
    def static(self, points: ContactPoints, forces: FloatArray) -> None:
        self._exchange("static", points, forces)
        self.time = 0.0

    def state(self, points: ContactPoints) -> RailState:
        """The last exchanged rail motion, read at ``points`` (by the track side if they moved)."""
        _, u, v = self._at(points)
        return RailState(u.copy(), v.copy())

    def predict(self, points: ContactPoints) -> FloatArray:
        """The rail displacement the load side works with during the coming step: the last
        exchanged one (the track at the current time t_n), read at ``points``. Unlike the
        implicit formulations it is not completed by a compliance term; the one-step lag is the
        nature of the staggered exchange."""
        return self._at(points)[1].copy()

    def compliance(self, points: ContactPoints) -> FloatArray:
        raise NotImplementedError(
            "co-simulation exchanges explicitly (forces in, rail displacements out, one-step "
            "lag): it has no compliance for a monolithic coupling; use FEDirect ('fe') for that"
        )

    def advance(self, points: ContactPoints, forces: FloatArray) -> None:
        F = np.asarray(forces, dtype=float)
        if F.size != 2 * len(points):
            raise InputError("forces", F.shape, f"an ({len(points)}, 2) array, columns (y, z)")
        self._exchange("advance", points, F.reshape(-1, 2))
        self.time += self.dt

    def worker_cpu_s(self) -> float:
        """CPU time [s] of the track side's worker process so far (0 inline: it is this
        process's own); add it to this process's to get the co-simulation's cost."""
        cpu = getattr(self.channel, "worker_cpu_s", lambda: None)()
        return 0.0 if cpu is None else float(cpu)

    # -- compiled step ---------------------------------------------------------------------------
    def kernel(self, n_points: int = 16) -> CoSimulationKernel:
        """The exchange stays in Python (a pipe to the worker): the compiled step enters it
        once per step through :func:`cosim_predict` and :func:`cosim_advance`."""
        _OWNERS[id(self)] = self
        return CoSimulationKernel(np.array([id(self)], dtype=np.int64))

    def kernel_predict(
        self, body: NDArray[np.int64], x: FloatArray, active: NDArray[np.bool_], u: FloatArray
    ) -> None:
        """:meth:`predict` at the active points into ``u`` (n, 2) (zero elsewhere)."""
        u[:] = 0.0
        u[active] = self.predict(self._active_points(body, x, active))

    def kernel_advance(
        self, body: NDArray[np.int64], x: FloatArray, active: NDArray[np.bool_],
        forces: FloatArray, u: FloatArray, v: FloatArray,
    ) -> None:  # fmt: skip
        """:meth:`advance` under the active points' forces, their rail motion into ``u``, ``v``."""
        points = self._active_points(body, x, active)
        self.advance(points, forces[active])
        state = self.state(points)
        u[:] = 0.0
        v[:] = 0.0
        u[active], v[active] = state.displacement, state.velocity

    def _active_points(
        self, body: NDArray[np.int64], x: FloatArray, active: NDArray[np.bool_]
    ) -> ContactPoints:
        names = self.model.rail_names
        chosen = np.flatnonzero(active)
        rails = tuple(names[int(b)] for b in body[chosen])
        last = self._last
        if (
            last is not None
            and last.points.rails == rails
            and np.array_equal(last.points.x, x[chosen])
        ):
            return last.points  # the points the last exchange was read at
        return ContactPoints(rails, x[chosen].copy())

    # -- life cycle -----------------------------------------------------------------------------
    def close(self) -> None:
        """Stop the track side (the worker process, if any); further calls raise."""
        _OWNERS.pop(id(self), None)
        self.channel.close()

    def __enter__(self) -> FECoSimulation:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    # -- internals ------------------------------------------------------------------------------
    def _exchange(self, kind: str, points: ContactPoints, forces: FloatArray | None) -> None:
        u, v, slot_u, slot_v = self.channel.request(kind, points, forces)
        self.exchanges += 1
        dofs = self._mapper.map(points).dofs.ravel()
        self._last = _Exchange(points, u, v, dofs, slot_u, slot_v)

    def _at(self, points: ContactPoints) -> tuple[ContactPoints, FloatArray, FloatArray]:
        """The last exchanged rail motion at ``points``: re-read from the exchanged slot values
        while every point stays on its element, asked of the track side when one leaves it."""
        last = self._last
        if last is not None and not _same(last.points, points):
            H = self._mapper.map(points)
            if np.array_equal(H.dofs.ravel(), last.dofs):
                u = hermite_rows(last.slot_u, H.weights).reshape(-1, 2)
                v = hermite_rows(last.slot_v, H.weights).reshape(-1, 2)
                last = self._last = _Exchange(points, u, v, last.dofs, last.slot_u, last.slot_v)
        if last is None or not _same(last.points, points):
            self._exchange("evaluate", points, None)
            last = self._last
            assert last is not None
        return last.points, last.u, last.v


_OWNERS: weakref.WeakValueDictionary[int, FECoSimulation] = weakref.WeakValueDictionary()
"""The co-simulations a compiled step may call back, by handle (id)."""


class CoSimulationKernel(NamedTuple):
    """The compiled step's handle of an :class:`FECoSimulation` (:meth:`~FECoSimulation.kernel`)."""

    handle: NDArray[np.int64]


def _predict_callback(handle: int, body, x, active, u) -> int:
    _OWNERS[handle].kernel_predict(body, x, active, u)
    return KERNEL_EXPLICIT


def _advance_callback(handle: int, body, x, active, forces, u, v) -> int:
    _OWNERS[handle].kernel_advance(body, x, active, forces, u, v)
    return 0


@numba.njit(cache=True)
def cosim_predict(k, body, x, active, u, c):
    """The compiled contract's prediction: the last exchanged rail displacement (explicit)."""
    c[:] = 0.0
    with numba.objmode(status="int64"):
        status = _predict_callback(k.handle[0], body, x, active, u)
    return status


@numba.njit(cache=True)
def cosim_advance(k, body, x, active, forces, u, v):
    """The compiled contract's step: one exchange with the track side."""
    with numba.objmode(status="int64"):
        status = _advance_callback(k.handle[0], body, x, active, forces, u, v)
    return status


register_kernel(CoSimulationKernel, cosim_predict, cosim_advance)


@dataclass(frozen=True)
class _Exchange:
    """The rail motion of the last exchange: at its points, and at their slots."""

    points: ContactPoints
    u: FloatArray
    v: FloatArray
    dofs: NDArray[np.int64]
    slot_u: FloatArray
    slot_v: FloatArray


def _same(a: ContactPoints, b: ContactPoints) -> bool:
    return a is b or (
        a.rails == b.rails
        and np.array_equal(a.x, b.x)
        and np.array_equal(a.lateral_offset, b.lateral_offset)
    )
