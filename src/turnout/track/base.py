"""The track contract: what the simulation loop may ask of any track formulation.

A contact point is (rail body, x along the track, lateral offset of the load from the rail's
reference line). Per step the loop asks for the rail motion at the step's contact points
(:meth:`TrackFormulation.predict`, and :meth:`~TrackFormulation.compliance` for the monolithic
coupling), solves the contact, and hands the forces back (:meth:`~TrackFormulation.advance`).
Forces and displacements are (n, 2) arrays with columns (lateral y, vertical z), z positive
downwards; forces are those the wheels exert on the rails [N], displacements in m.

The compiled step
-----------------
The coupled loop (:mod:`turnout.simulation.loop`) runs its steps in one compiled function and
talks to the track through two compiled generic functions, :func:`track_predict` and
:func:`track_advance`, whose implementation numba picks by the type of the formulation's
*kernel state* (a :class:`typing.NamedTuple` of arrays, :meth:`TrackFormulation.kernel`): each
formulation registers its own pair with :func:`register_kernel`, so the loop is compiled (and
cached on disk) once per formulation and never asks which one it has. The points of a call are
the loop's wheel/rail-body *pairs*, always the same number, as arrays: ``body`` (n,) the model's
rail body index (:attr:`~turnout.fe.model.FEModel.rail_names` order), ``x`` (n,) [m] and
``active`` (n,) whether the pair touches (an inactive pair lies on its wheel's other body and
carries no force; a formulation may ignore it or keep a state for it, as co-running does).

* ``track_predict(kernel, body, x, active, u, c) -> int``: ``u`` (n, 2) the load-free
  end-of-step rail displacement at the points, ``c`` (2n, 2n) the one-step compliance (rows
  and columns y₀, z₀, y₁, …; zero where a point is inactive). Returns 1 when ``c`` is the
  compliance (implicit, monolithic coupling), 0 when the formulation exchanges explicitly (the
  loop then evaluates the contact once on ``u``), negative on an error (:data:`KERNEL_OFF_RAIL`:
  a point off its rail body; :data:`KERNEL_NOT_PREPARED`: data :meth:`TrackFormulation.prepare`
  should have made).
* ``track_advance(kernel, body, x, active, forces, u, v) -> int``: integrate the step under
  ``forces`` (n, 2) at the points; ``u``, ``v`` (n, 2) the rail displacement and velocity at the
  points at its end. Returns 0, or a negative error as above.

Before each block of steps the loop calls :meth:`TrackFormulation.prepare` with the bodies and
the stretches of x the pairs will visit, so a formulation that builds data lazily (the FE
influence columns) has it ready; the compiled functions never allocate what outlives a step.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, field
from types import TracebackType
from typing import Any, Self

import numba
import numpy as np
from numba.core import types
from numba.extending import overload
from numpy.typing import NDArray

from turnout.errors import InputError

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

KERNEL_IMPLICIT = 1
"""track_predict's return: the compliance is given (monolithic coupling)."""
KERNEL_EXPLICIT = 0
"""track_predict's return: no compliance; the forces are evaluated on the predicted rail."""
KERNEL_OFF_RAIL = -1
"""A point lies off its rail body."""
KERNEL_NOT_PREPARED = -2
"""A point needs data that :meth:`TrackFormulation.prepare` was not asked to make."""


@dataclass(frozen=True, eq=False)
class ContactPoints:
    """Where the wheels load the rails at one instant.

    Attributes:
        rails: rail body name of each point.
        x: position along the track [m].
        lateral_offset: offset of the load from the rail's reference line [m] (rail roll is
            constrained in the paper's model, so it carries no torque there; kept for models
            that have roll).
    """

    rails: tuple[str, ...]
    x: FloatArray
    lateral_offset: FloatArray = field(default_factory=lambda: np.zeros(0))

    def __post_init__(self) -> None:
        x = self.x
        if not (isinstance(x, np.ndarray) and x.dtype == np.float64 and x.ndim == 1):
            x = np.atleast_1d(np.asarray(x, dtype=float))
            object.__setattr__(self, "x", x)
        if len(self.rails) != x.size:
            raise InputError("rails", self.rails, f"one rail per point ({x.size} points)")
        offset = self.lateral_offset
        if (
            isinstance(offset, np.ndarray)
            and offset.dtype == np.float64
            and offset.shape == x.shape
        ):
            return  # the time-stepping loop's case: arrays as they should be, kept as given
        offset = np.asarray(offset, dtype=float)
        if offset.size == 0:
            offset = np.zeros_like(x)
        object.__setattr__(self, "lateral_offset", np.broadcast_to(offset, x.shape).copy())

    def __len__(self) -> int:
        return int(self.x.size)

    @classmethod
    def single(cls, rail: str, x: float) -> ContactPoints:
        return cls((rail,), np.array([x]))


@dataclass(frozen=True, eq=False)
class RailState:
    """Rail displacement [m] and velocity [m/s] at contact points, (n, 2): columns (y, z)."""

    displacement: FloatArray
    velocity: FloatArray


POINTS_PER_WHEELSET = 4
"""Contact points the loop gives the track per wheelset: two wheels, two pairs each."""


@dataclass(frozen=True)
class TrackDofs:
    """The size of a formulation's own track model: the paper's Table 3 column "dofs in the
    track model formulation" (:meth:`TrackFormulation.dofs`).

    Attributes:
        count: the model's degrees of freedom in all: its FE dofs, its modal coordinates, or
            ``per_wheelset`` times the vehicle's wheelsets.
        kind: what they are: ``"FE dofs"``, ``"modes"`` or ``"dofs"`` (a model moving with
            the wheelsets).
        per_wheelset: the dofs of the track model that moves with each wheelset (co-running),
            None for a stationary (structural) model.
    """

    count: int
    kind: str
    per_wheelset: int | None = None

    @classmethod
    def moving(cls, per_wheelset: int, n_wheelsets: int) -> TrackDofs:
        """A model of ``per_wheelset`` dofs under each of ``n_wheelsets`` wheelsets."""
        return cls(int(per_wheelset) * int(n_wheelsets), "dofs", int(per_wheelset))

    def text(self) -> str:
        """In words: "24804 FE dofs", "3625 modes", "19 per wheelset (76 in all)"."""
        if self.per_wheelset is not None:
            return f"{self.per_wheelset} per wheelset ({self.count} in all)"
        return f"{self.count} {self.kind}"


class TrackFormulation(ABC):
    """One track model behind the contract; the simulation loop never asks which one it is."""

    #: registry name (``fe``, ``cosim``, ``modal``, ``modal-complex``, ``corunning``)
    name: str = ""
    #: whether :meth:`compliance` is available (monolithic, implicit coupling)
    implicit: bool = True

    def __init__(self, dt: float) -> None:
        self.dt = dt
        self.time = 0.0

    @abstractmethod
    def static(self, points: ContactPoints, forces: FloatArray) -> None:
        """Set the track to static equilibrium under ``forces`` at ``points`` (t = 0)."""

    @abstractmethod
    def state(self, points: ContactPoints) -> RailState:
        """Rail motion at ``points`` now."""

    @abstractmethod
    def predict(self, points: ContactPoints) -> FloatArray:
        """Rail displacement at ``points`` at the end of the coming step if the forces at the
        points were zero there; the actual value is ``predict + compliance @ F``."""

    @abstractmethod
    def compliance(self, points: ContactPoints) -> FloatArray:
        """(2n, 2n) d u(t + Δt) / d F(t + Δt) at the points, ordered (y₀, z₀, y₁, z₁, …).

        Formulations that exchange explicitly raise :class:`NotImplementedError`."""

    @abstractmethod
    def advance(self, points: ContactPoints, forces: FloatArray) -> None:
        """Integrate one step to t + Δt with ``forces`` (n, 2) at ``points`` at t + Δt."""

    def frequency_response(
        self, points: ContactPoints, frequency_hz: FloatArray
    ) -> NDArray[np.complex128]:
        """(n_f, 2n, 2n) receptance [m/N] between the points, rows and columns (y₀, z₀, …):
        the formulation's own frequency response, e^{iωt} convention as the FE receptance."""
        raise NotImplementedError(f"{self.name} has no frequency response of its own")

    # -- size (Table 3) ------------------------------------------------------------------------
    @property
    def dofs_per_wheelset(self) -> int | None:
        """The dofs of the track model that moves with each wheelset (a co-running section:
        the paper's 19 for two rails), None for a stationary (structural) model."""
        return None

    def dofs(self, n_wheelsets: int) -> TrackDofs:
        """The size of the track model this formulation integrates, under a vehicle of
        ``n_wheelsets`` wheelsets (the paper's Table 3). A stationary model says its own (the
        FE dofs of ``fe`` and ``cosim``); the default answers for the others from what they
        expose: :attr:`dofs_per_wheelset` (a model moving with each wheelset), ``n_modes``
        (modal coordinates), or ``n_dofs`` over ``n_points`` (one chain per contact point:
        :data:`POINTS_PER_WHEELSET` points per wheelset)."""
        per_wheelset = self.dofs_per_wheelset
        if per_wheelset is not None:
            return TrackDofs.moving(per_wheelset, n_wheelsets)
        n_modes = getattr(self, "n_modes", None)
        if isinstance(n_modes, int | np.integer):
            return TrackDofs(int(n_modes), "modes")
        n_dofs, n_points = getattr(self, "n_dofs", None), getattr(self, "n_points", None)
        if isinstance(n_dofs, int | np.integer) and isinstance(n_points, int | np.integer):
            if n_points > 0 and n_dofs % n_points == 0:
                per_point = int(n_dofs) // int(n_points)
                return TrackDofs.moving(per_point * POINTS_PER_WHEELSET, n_wheelsets)
        raise NotImplementedError(f"{self.name or type(self).__name__} does not say its dofs")

    def carried_bodies(self, x_left: FloatArray) -> list[list[str]] | None:
        """For a track model moving with the wheelsets: the rail body each of a wheelset's
        :data:`POINTS_PER_WHEELSET` pair slots carries with its left wheel at ``x_left`` (m,)
        [m] ("" none), also where the slot's wheel touches nothing (a co-running section keeps
        the switch rail on board ahead of its toe, and reports its displacement there); None
        for a model whose points are only the pairs (the default)."""
        return None

    def channels(self) -> dict[str, FloatArray]:
        """Extra quantities worth recording (sleeper or ballast forces where modelled)."""
        return {}

    # -- life cycle -------------------------------------------------------------------------
    def close(self) -> None:  # noqa: B027 (a default that does nothing, not an abstract method)
        """Release what the formulation holds outside this process (the co-simulation's worker
        process); the default holds nothing. May be called more than once."""

    def worker_cpu_s(self) -> float:
        """CPU seconds [s] spent so far by the formulation's worker processes (0.0 without any):
        added to this process's CPU time it gives the run's cost."""
        return 0.0

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    # -- the compiled step (module docstring) ----------------------------------------------------
    def kernel(self, n_points: int = 16) -> tuple[Any, ...]:
        """The kernel state (a NamedTuple registered with :func:`register_kernel`) over this
        formulation's own arrays for calls with ``n_points`` points, current after
        :meth:`static`; the compiled step updates them in place, so the Python contract sees
        the state it left."""
        raise NotImplementedError(f"{self.name} has no compiled kernel")

    def prepare(self, body: IntArray, x_min: FloatArray, x_max: FloatArray) -> None:  # noqa: B027
        """Make what the kernel needs for points on model rail bodies ``body`` (m,) within
        ``x_min`` … ``x_max`` (m,) [m] (called before each block of compiled steps)."""


# -- the compiled contract (module docstring) -------------------------------------------------
def track_predict(kernel, body, x, active, u, c):
    """Compiled: load-free end-of-step rail displacement and compliance (module docstring)."""
    raise NotImplementedError("compiled only: called from a numba function")


def track_advance(kernel, body, x, active, forces, u, v):
    """Compiled: one step under ``forces``; rail motion at the points (module docstring)."""
    raise NotImplementedError("compiled only: called from a numba function")


def is_kernel_state(numba_type: Any, state: type) -> bool:
    """Whether ``numba_type`` (a type numba infers) is that of a kernel state of class ``state``
    (for ``@overload`` typers dispatching on it, as :func:`register_kernel` does)."""
    return isinstance(numba_type, types.BaseNamedTuple) and (
        getattr(numba_type, "instance_class", None) is state
    )


def register_kernel(state: type, predict: Callable[..., Any], advance: Callable[..., Any]) -> None:
    """Make the compiled ``predict`` and ``advance`` (numba functions with the signatures of
    :func:`track_predict` and :func:`track_advance`) the implementation for kernel states of
    the NamedTuple class ``state``."""

    def matches(kernel: Any) -> bool:
        return is_kernel_state(kernel, state)

    @overload(track_predict, jit_options={"nogil": True})
    def _predict(kernel, body, x, active, u, c):
        if matches(kernel):
            return lambda kernel, body, x, active, u, c: predict(kernel, body, x, active, u, c)
        return None

    @overload(track_advance, jit_options={"nogil": True})
    def _advance(kernel, body, x, active, forces, u, v):
        if matches(kernel):
            return lambda kernel, body, x, active, forces, u, v: advance(
                kernel, body, x, active, forces, u, v
            )
        return None


@numba.njit(cache=True, nogil=True)
def predict_kernel(kernel, body, x, active, u, c):
    """:func:`track_predict` callable from Python (the formulations' Python contract)."""
    return track_predict(kernel, body, x, active, u, c)


@numba.njit(cache=True, nogil=True)
def advance_kernel(kernel, body, x, active, forces, u, v):
    """:func:`track_advance` callable from Python (the formulations' Python contract)."""
    return track_advance(kernel, body, x, active, forces, u, v)
