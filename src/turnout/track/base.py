"""The track contract: what the simulation loop may ask of any track formulation.

A contact point is (rail body, x along the track, lateral offset of the load from the rail's
reference line). Per step the loop asks for the rail motion at the step's contact points
(:meth:`TrackFormulation.predict`, and :meth:`~TrackFormulation.compliance` for the monolithic
coupling), solves the contact, and hands the forces back (:meth:`~TrackFormulation.advance`).
Forces and displacements are (n, 2) arrays with columns (lateral y, vertical z), z positive
downwards; forces are those the wheels exert on the rails [N], displacements in m.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from turnout.errors import InputError

FloatArray = NDArray[np.float64]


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
