"""The vehicle as a multibody model: 7 rigid bodies × 5 dofs in track-following frames.

Conventions (see :mod:`~turnout.vehicle.layout` and :mod:`~turnout.vehicle.track_geometry`):
x along the route (travel direction), y to the right, z down; SI units; dof index
5 · body + (y, z, roll, pitch, yaw) with bodies (car_body, bogie_1, bogie_2, wheelset_1 … 4);
each body's dofs are relative to the track frame at its own x = x_front + offset, x_front
being the leading axle's position. Speed V is constant. The wheel–rail forces come in as
``wheel_forces`` (4, 5): per wheelset (front to rear) the resultant force Fy, Fz [N] and
moment Mx, My, Mz [N m] about its CoG (the axle centre) that the rails exert ON the wheelset,
in that wheelset's track frame (so Fz < 0 carries the wheelset: the rails push up). These are
exactly the generalised forces of the wheelset's dofs (y, z, roll, pitch, yaw);
:func:`turnout.vehicle.wheels.wheelset_resultants` sums per-wheel contact forces into them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from turnout.errors import InputError
from turnout.validation import require_non_negative
from turnout.vehicle import kernels
from turnout.vehicle import layout as lay
from turnout.vehicle.assembly import VehicleArrays, build_arrays
from turnout.vehicle.parameters import VehicleParameters
from turnout.vehicle.track_geometry import TrackGeometry, TrackTables

FloatArray = NDArray[np.float64]

# numba dispatchers, typed loosely: their stubs declare no parameters
_forces: Any = kernels.forces_packed
_step: Any = kernels.step_packed
_run: Any = kernels.run_packed


@dataclass(frozen=True, eq=False)
class WheelsetKinematics:
    """Motion of the four wheelsets relative to their track frames (views into q and q̇).

    Attributes:
        x_offset: (4,) axle x relative to the leading axle [m] (0, −2.56, −19, −21.56).
        displacement: (4, 5) y, z [m], roll, pitch (spin perturbation), yaw [rad].
        velocity: (4, 5) their rates [m/s, rad/s]; the total spin rate is −V/r0 + pitch rate.
    """

    x_offset: FloatArray
    displacement: FloatArray
    velocity: FloatArray

    @property
    def lateral(self) -> FloatArray:
        return self.displacement[:, lay.Y]

    @property
    def vertical(self) -> FloatArray:
        return self.displacement[:, lay.Z]

    @property
    def roll(self) -> FloatArray:
        return self.displacement[:, lay.ROLL]

    @property
    def yaw(self) -> FloatArray:
        return self.displacement[:, lay.YAW]

    @property
    def spin(self) -> FloatArray:
        """Spin perturbation angle (the pitch dof) [rad]."""
        return self.displacement[:, lay.PITCH]


class VehicleModel:
    """Constant matrices, the compiled force function and the time step of one vehicle."""

    def __init__(
        self,
        params: VehicleParameters,
        speed: float,
        geometry: TrackGeometry | TrackTables | None = None,
    ) -> None:
        self.params = params
        self.speed = require_non_negative("speed", speed)
        self.geometry = geometry if geometry is not None else TrackGeometry.tangent()
        self.arrays: VehicleArrays = build_arrays(params, self.speed)
        # a TrackTables (TrackTables.from_nodes) is any piecewise-linear route
        self.tables: TrackTables = (
            self.geometry.tables() if isinstance(self.geometry, TrackGeometry) else self.geometry
        )
        self._inv_mass = 1.0 / self.arrays.mass
        self._work = np.zeros(lay.N_DOFS)
        self._no_wheel_forces = np.zeros((4, 5))
        self._packed = kernels.pack(
            self.speed, params.gravity, self._inv_mass, self.arrays, self.tables
        )

    @classmethod
    def from_parameters(
        cls,
        params: VehicleParameters,
        speed: float,
        geometry: TrackGeometry | TrackTables | None = None,
    ) -> VehicleModel:
        """The model at constant forward ``speed`` [m/s] on ``geometry`` (tangent by default)."""
        return cls(params, speed, geometry)

    def with_geometry(self, geometry: TrackGeometry | TrackTables) -> VehicleModel:
        """The same vehicle and speed on another route."""
        return VehicleModel(self.params, self.speed, geometry)

    # -- structure -----------------------------------------------------------------------
    n_dofs = lay.N_DOFS
    dof_names = lay.dof_names()
    bodies = lay.BODIES
    wheelset_slice = lay.WHEELSET_SLICE

    @staticmethod
    def dof_index(body: str, dof: str) -> int:
        """Global index of ``dof`` of ``body`` (e.g. ``("bogie_1", "yaw")``)."""
        return lay.dof_index(body, dof)

    @property
    def mass_diagonal(self) -> FloatArray:
        """(35,) masses [kg] and principal inertias [kg m²] in dof order (M is diagonal)."""
        return self.arrays.mass

    @property
    def mass_matrix(self) -> FloatArray:
        return np.diag(self.arrays.mass)

    @property
    def stiffness(self) -> FloatArray:
        """K = K_susp + K_geo (35, 35) [N/m, N, N m/rad]."""
        return self.arrays.stiffness

    @property
    def damping(self) -> FloatArray:
        """D = C_susp + G (35, 35): dampers and wheelset gyroscopic coupling."""
        return self.arrays.damping

    @property
    def body_offsets(self) -> FloatArray:
        """(7,) CoG x of each body relative to the leading axle [m]."""
        return self.arrays.body[:, 0].copy()

    @property
    def axle_offsets(self) -> FloatArray:
        """(4,) axle x relative to the leading axle [m]: 0, −2.56, −19, −21.56 (Manchester)."""
        return self.arrays.body[3:, 0].copy()

    # -- dynamics ------------------------------------------------------------------------
    def generalized_forces(
        self, q: ArrayLike, qd: ArrayLike, x_front: float, wheel_forces: ArrayLike | None = None
    ) -> FloatArray:
        """Generalised forces f (35,) [N, N m]: M q̈ = f (M diagonal: q̈ = f / mass_diagonal).

        f = −K q − D q̇ (suspension, geometric stiffness, gyroscopic) + bump stops + gravity
        and curving pseudo-forces in each body's canted, curving frame + the suspension forces
        of the frames' relative geometry (versines, yaw and cant differences between bodies
        at different x) + ``wheel_forces`` (4, 5) on the wheelset dofs. The velocity jumps at
        steps of curvature or cant rate are not forces; :meth:`step` applies them.
        """
        q_, qd_ = _vector(q, "q"), _vector(qd, "qd")
        wf = self._wheel_forces(wheel_forces)
        out = np.empty(lay.N_DOFS)
        _forces(q_, qd_, float(x_front), wf, *self._packed, out)
        return out

    def accelerations(
        self, q: ArrayLike, qd: ArrayLike, x_front: float, wheel_forces: ArrayLike | None = None
    ) -> FloatArray:
        """q̈ = M⁻¹ f (35,)."""
        return self.generalized_forces(q, qd, x_front, wheel_forces) * self._inv_mass

    def step(
        self, q: FloatArray, qd: FloatArray, x_front: float, wheel_forces: FloatArray, dt: float
    ) -> None:
        """Advance q, q̇ (float64 (35,), updated IN PLACE) by ``dt`` [s] from time t_n, where the
        leading axle is at ``x_front`` and the rails exert ``wheel_forces`` (4, 5).

        Semi-implicit (symplectic) Euler: q̇ ← q̇ + dt M⁻¹ f(q, q̇); q ← q + dt q̇. First order
        in q̇ for forces that depend on q̇, second order in q; energy is conserved to O(dt)
        fluctuations without drift. Stable for ω_max dt < 2 (ω_max of the vehicle with its
        contact stiffness: :func:`turnout.vehicle.modes.critical_time_step`; a wheelset on
        2 × 1e9 N/m has ω ≈ 1 050 rad/s, so dt = 1e-5 s is 1/200 of the limit).
        """
        _step(q, qd, x_front, wheel_forces, dt, *self._packed, self._work)

    def run(
        self,
        q: FloatArray,
        qd: FloatArray,
        x_front: float,
        n_steps: int,
        dt: float,
        wheel_forces: FloatArray | None = None,
    ) -> float:
        """``n_steps`` of :meth:`step` in one compiled loop under constant ``wheel_forces``;
        returns the final x_front [m]."""
        wf = self._wheel_forces(wheel_forces)
        args = (float(x_front), wf, float(dt), int(n_steps), *self._packed, self._work)
        return float(_run(q, qd, *args))

    def wheelset_kinematics(self, q: FloatArray, qd: FloatArray) -> WheelsetKinematics:
        """Wheelset motion relative to the track frames.

        The arrays are views of ``q`` and ``q̇``: :meth:`step` updates those in place, so one
        call before the loop gives arrays that stay current at no cost per step (do not
        write to them). Axle x positions are ``x_front + x_offset``.
        """
        s = lay.WHEELSET_SLICE
        return WheelsetKinematics(self.arrays.body[3:, 0], q[s].reshape(4, 5), qd[s].reshape(4, 5))

    def bump_stop_deflection(self, q: ArrayLike, x_front: float) -> FloatArray:
        """(2,) car body minus bogie lateral displacement at each bump stop [m]."""
        q_ = _vector(q, "q")
        a = self.arrays
        offsets = np.empty((a.connections.shape[0], 3))
        rates = np.empty_like(offsets)
        ts = np.empty((lay.N_BODIES, 6))
        kernels._track_at_bodies(float(x_front), a.body, self.tables.starts, self.tables.coef, ts)
        kernels._offsets(self.speed, a.body, a.connections, ts, offsets, rates)
        return a.bump_rows @ q_ + np.sum(a.bump_offset * offsets[:2], axis=1)

    def bump_stop_force(self, deflection: ArrayLike) -> FloatArray:
        """Bump stop force [N] at ``deflection`` [m] (odd; > 0 pushes the car body left)."""
        d = np.asarray(deflection, dtype=float)
        out = np.empty(d.size)
        kernels.bump_force_array(np.ascontiguousarray(d.reshape(-1)), self.arrays.bump_table, out)
        return out.reshape(d.shape)

    def _wheel_forces(self, wheel_forces: ArrayLike | None) -> FloatArray:
        if wheel_forces is None:
            return self._no_wheel_forces
        wf = np.ascontiguousarray(wheel_forces, dtype=float)
        if wf.shape != (4, 5):
            raise InputError("wheel_forces", wf.shape, "shape (4, 5): Fy, Fz, Mx, My, Mz")
        return wf


def _vector(values: ArrayLike, name: str) -> FloatArray:
    v = np.ascontiguousarray(values, dtype=float)
    if v.shape != (lay.N_DOFS,):
        raise InputError(name, v.shape, f"shape ({lay.N_DOFS},)")
    return v


__all__ = ["VehicleModel", "WheelsetKinematics"]
