"""The coupled vehicle–contact–track simulation: one fixed-step loop for every formulation.

Per step t_n → t_n+1 (dt, 1e-5 s by default):

1. the vehicle advances explicitly (symplectic Euler, :meth:`VehicleModel.step`) under the
   wheel–rail forces of t_n, and moves on by V dt;
2. the track formulation gives the rail displacement at the wheels' new contact points without
   the step's forces (:meth:`~turnout.track.base.TrackFormulation.predict`) and, if it is
   implicit, its one-step compliance;
3. the wheel–rail forces at t_n+1 are solved consistently with that response
   (:func:`~turnout.simulation.coupling.solve_wheel_rail`: monolithic, implicit in the track,
   for ``fe``, ``modal``, ``modal-complex`` and ``corunning``; one explicit evaluation on the
   lagged rail for ``cosim``, whose exchange is staggered);
4. the track advances under them, and the rail velocity under each wheel is kept for the next
   step's creepages (a one-step lag in a term that is small beside the wheel's).

The run starts from the static equilibrium of the vehicle on the track: the track is set to its
static state under the wheel forces of the centred wheelsets, each wheelset sits at the height
and roll where its contact forces equal its static wheel loads, and its rolling speed is V over
its rolling radius there, so a run on smooth tangent track has no settling transient.

On a turnout model (one with a ``crossing_rail``) each wheel touches up to two rail bodies with
their real, varying cross-sections (:class:`MultiBodyRunner`, :mod:`~turnout.simulation.rails`,
:mod:`~turnout.simulation.multibody`); on plain line one body per wheel as given by the route.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numba
import numpy as np
from numpy.typing import NDArray

from turnout.contact.model import Material, WheelRailContact, build_contact
from turnout.contact.profiles import (
    Profile,
    inclined,
    manchester_rail,
    manchester_wheel,
    read_simpack_profile,
    with_flange_back,
)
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
    T_FZ,
    T_MX,
    T_MY,
    T_MZ,
    T_Q,
    T_RY,
    T_RZ,
    T_Y,
)
from turnout.design.turnout import TurnoutDesign
from turnout.errors import InputError
from turnout.fe.model import FEModel
from turnout.model import load_model
from turnout.model.registry import design_from
from turnout.simulation.case import Case
from turnout.simulation.coupling import pack_contact_inputs, solve_wheel_rail
from turnout.simulation.irregularity import vertical_irregularity
from turnout.simulation.multibody import PairTables
from turnout.simulation.rails import RouteRails
from turnout.track.base import ContactPoints, TrackFormulation
from turnout.track.moving_load import Route, route_for
from turnout.track.registry import build_formulation
from turnout.vehicle import TrackGeometry, VehicleModel, load_vehicle, static_equilibrium

FloatArray = NDArray[np.float64]
SIDES = np.array([-1, 1] * 4, dtype=np.int64)
"""Wheel order (axle 1 left, axle 1 right, axle 2 left, …): σ = −1 left, +1 right."""
TOLERANCE_N = 1e-3
"""Wheel–rail force residual at which the step's contact solve stops [N]."""


@dataclass
class Simulation:
    """The assembled parts of a run."""

    case: Case
    model: FEModel
    vehicle: VehicleModel
    contact: WheelRailContact
    track: TrackFormulation
    route: Route
    geometry: TrackGeometry
    rails: RouteRails | None = None  # turnout: the bodies within reach of each wheel
    pairs: PairTables | None = None  # turnout: their contact tables


def build_simulation(case: Case, track: TrackFormulation | None = None) -> Simulation:
    """Model, vehicle, contact and track formulation of ``case`` (``track`` if given)."""
    model = load_model(case.model, case.model_set)
    geometry = _vehicle_geometry(case)
    vehicle = VehicleModel.from_parameters(
        load_vehicle(case.vehicle, case.vehicle_set or None), case.speed_m_per_s, geometry
    )
    contact = build_contact(*profiles_of(case), material=Material(friction=case.friction))
    route = route_for(model)
    x = case.start_m + vehicle.axle_offsets
    reach = (float(x.min()) - 1.0, float(x.max()) + case.distance_m + 1.0)
    rails, pairs = _route_rails(case, model, contact, reach)
    if track is None:
        options = case.options
        if case.formulation == "corunning":  # tuned where the wheels run, unless told where
            names = route.rails if rails is None else _bodies_in_reach(rails, reach)
            options = options.along(names, _tuning_positions(model, names, reach))
        track = build_formulation(case.formulation, model, case.dt_s, options)
    return Simulation(case, model, vehicle, contact, track, route, geometry, rails, pairs)


def _vehicle_geometry(case: Case) -> TrackGeometry:
    """The vehicle's route: the case's geometry, or on the diverging route the turnout's
    curve from the switch toe on (no cant, no transition: a tangential turnout)."""
    if case.route == "through" or case.geometry:
        return TrackGeometry(**case.geometry)
    _, design = design_from(case.model, case.model_set)
    if not isinstance(design, TurnoutDesign):
        raise InputError("track.route", case.route, "'through' on a plain line")
    return TrackGeometry(radius=design.radius)


def _route_rails(
    case: Case, model: FEModel, contact: WheelRailContact, reach: tuple[float, float]
) -> tuple[RouteRails | None, PairTables | None]:
    """The route's bodies and their contact tables on a turnout model, else None."""
    if "crossing_rail" not in model.rail_names or case.model.endswith(".inp"):
        if case.route != "through":
            raise InputError("track.route", case.route, "'through' (no turnout design here)")
        return None, None
    _, design = design_from(case.model, case.model_set)
    rails = RouteRails.build(model, design, case.route)
    lo, hi = 0.0, 0.0
    for side in (0, 1):
        table = rails.table(side)
        k = np.nonzero((table.x[1:] > reach[0]) & (table.x[:-1] < reach[1]))[0]
        used = table.index[k] >= 0
        for offsets in (table.offset_start[k], table.offset_end[k]):
            if used.any():
                lo, hi = min(lo, float(offsets[used].min())), max(hi, float(offsets[used].max()))
    wheel = profiles_of(case)[0]
    pairs = PairTables(rails, wheel, contact.layout, Material(friction=case.friction), (lo, hi))
    return rails, pairs


def _bodies_in_reach(rails: RouteRails, reach: tuple[float, float]) -> tuple[str, ...]:
    found: set[int] = set()
    for side in (0, 1):
        table = rails.table(side)
        k = np.nonzero((table.x[1:] > reach[0]) & (table.x[:-1] < reach[1]))[0]
        found.update(int(i) for i in table.index[k].ravel() if i >= 0)
    return tuple(rails.names[i] for i in sorted(found))


def _tuning_positions(
    model: FEModel, rails: Sequence[str], reach: tuple[float, float]
) -> dict[str, FloatArray]:
    """Co-running tuning positions: the rail nodes of each rail of the route within the stretch
    the wheels reach. Nodes lie above the sleepers and at fractions of the span, so the
    stiffness variation between sleepers (the sleeper-passing excitation) is sampled where it
    peaks, not smoothed by an unrelated grid."""
    out = {}
    for rail in rails:
        s = model.coords[model.rail(rail).nodes, 0]
        inside = s[(s >= reach[0] - 0.6) & (s <= reach[1] + 0.6)]
        if inside.size:
            out[rail] = inside
    return out


def profiles_of(case: Case) -> tuple[Profile, Profile]:
    """Wheel and rail profiles of ``case``: its files or the bundled S1002 and UIC60, the
    wheel with its flange back face (:func:`with_flange_back`, for check rails), the
    rail inclined by ``case.rail_inclination`` (the bundled rail comes inclined 1:40 and is
    set upright first)."""
    wheel = with_flange_back(
        read_simpack_profile(case.wheel_profile, "wheel")
        if case.wheel_profile
        else manchester_wheel()
    )
    if case.rail_profile:
        upright = read_simpack_profile(case.rail_profile, "rail")
    else:
        upright = inclined(manchester_rail(), -1.0 / 40.0)
    rail = inclined(upright, case.rail_inclination) if case.rail_inclination else upright
    return wheel, rail


@dataclass
class Record:
    """What a run recorded, every ``case.every`` steps (time first)."""

    time_s: list[float] = field(default_factory=list)
    x_front_m: list[float] = field(default_factory=list)
    wheel_x: list[FloatArray] = field(default_factory=list)  # (8,) model x [m] (turnout only)
    Q: list[FloatArray] = field(default_factory=list)  # (8,) vertical force on the rail [N]
    Y: list[FloatArray] = field(default_factory=list)  # (8,) lateral, + outwards [N]
    normal: list[FloatArray] = field(default_factory=list)  # (8, 2) N per contact [N]
    contact_y: list[FloatArray] = field(default_factory=list)  # (8, 2) lateral position [m]
    creepage: list[FloatArray] = field(default_factory=list)  # (8, 2, 3) ξx, ξy, spin
    rail_u: list[FloatArray] = field(default_factory=list)  # (8, 2) rail y, z under wheel [m]
    q: list[FloatArray] = field(default_factory=list)  # (35,) vehicle displacements
    rails: list[tuple[str, ...]] = field(default_factory=list)
    # turnout only: per wheel and body slot (primary, second) Q, Y [N] and body ("" none)
    pair_Q: list[FloatArray] = field(default_factory=list)  # (8, 2)
    pair_Y: list[FloatArray] = field(default_factory=list)  # (8, 2)
    pair_rails: list[tuple[str, ...]] = field(default_factory=list)  # 16: wheel-major
    cpu_s: float = 0.0
    complete: bool = False
    steps_done: int = 0
    contact_iterations: int = 0
    outside_table: int = 0


@numba.njit(cache=True)
def _wheel_x(x_front, offsets, lo, hi, out):
    """x of each wheel (two per axle) into ``out``; whether all lie in [lo, hi)."""
    inside = True
    for w in range(out.size):
        out[w] = x_front + offsets[w // 2]
        inside = inside and lo[w] <= out[w] < hi[w]
    return inside


@numba.njit(cache=True)
def _wheelset_forces(total, out):
    for a in range(out.shape[0]):
        for c, t in enumerate((T_FY, T_FZ, T_MX, T_MY, T_MZ)):
            out[a, c] = total[2 * a, t] + total[2 * a + 1, t]


class Runner:
    """Steps a :class:`Simulation`; :meth:`run` records and survives interruption."""

    _contact_points = 8  # one per wheel
    _seat_iterations = 30
    _seat_gap_step = 2e-5  # [m] down per seating iteration where a wheel does not touch yet
    _seat_max_step = np.inf  # [m] largest seating step

    def __new__(cls, sim: Simulation) -> Runner:
        if cls is Runner and sim.pairs is not None:  # a turnout: several bodies per wheel
            from turnout.simulation.turnout_runner import MultiBodyRunner

            return super().__new__(MultiBodyRunner)
        return super().__new__(cls)

    def __init__(self, sim: Simulation) -> None:
        self.sim = sim
        case = sim.case
        self.dt = case.dt_s
        self.speed = case.speed_m_per_s
        self.offsets = np.asarray(sim.vehicle.axle_offsets, dtype=float)
        self.args = sim.contact.kernel_args()
        self.ws = np.zeros((8, N_WS))
        self.rail0 = np.zeros((8, N_RAIL))
        self.cand = np.zeros((8, 2, N_CAND))
        self.total = np.zeros((8, N_TOTAL))
        n = self._contact_points
        self.forces = np.zeros(2 * n)  # rail forces (y, z) of each contact point
        self.rail_v = np.zeros((n, 2))
        self.rail_u = np.zeros((n, 2))
        self.wheel_forces = np.zeros((4, 5))
        self.zero_compliance = np.zeros((2 * n, 2 * n))
        self.jacobian = np.zeros((2 * n, 2 * n))
        self._refresh = True
        self._zero_offset = np.zeros(8)
        self.curved = not np.isinf(sim.geometry.radius)
        self._rails: tuple[tuple[str, ...], FloatArray, FloatArray] | None = None
        self._lo, self._hi = np.zeros(8), np.zeros(8)
        self.x_front = case.start_m
        self.time = 0.0
        self.q = np.zeros(sim.vehicle.n_dofs)
        self.qd = np.zeros(sim.vehicle.n_dofs)
        self.kin = sim.vehicle.wheelset_kinematics(self.q, self.qd)
        self.omega_ref = np.full(4, self.speed / sim.contact.layout.nominal_radius)

    # -- per step ---------------------------------------------------------------------------
    def points(self, x_front: float) -> ContactPoints:
        """The wheels' contact points: rail body from the route, x of the axle."""
        x = np.empty(8)
        held = self._rails
        inside = _wheel_x(x_front, self.offsets, self._lo, self._hi, x)
        if held is None or not inside:
            held = self._rails = self._route_rails(x)
            self._lo, self._hi = held[1], held[2]
        return ContactPoints(held[0], x, self._zero_offset)

    def _route_rails(self, x: FloatArray) -> tuple[tuple[str, ...], FloatArray, FloatArray]:
        """Rail of each wheel and the stretch [lo, hi) of x over which it stays the same."""
        rails: list[str] = []
        lo, hi = np.empty(8), np.empty(8)
        for w, xw in enumerate(x):
            side = self.sim.route.sides[w % 2]
            starts = [s for s, _ in side]
            k = int(np.searchsorted(starts, xw, side="right")) - 1
            rails.append(side[k][1])
            lo[w] = starts[k]
            hi[w] = starts[k + 1] if k + 1 < len(starts) else np.inf
        return tuple(rails), lo, hi

    def _irregularity(self, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        irr = self.sim.case.irregularities
        if not irr:
            return self._zero_offset, self._zero_offset
        z, slope = np.zeros(8), np.zeros(8)
        for side in (0, 1):
            z[side::2], slope[side::2] = vertical_irregularity(irr, x[side::2], side)
        return z, slope

    def _curvature(self, x: FloatArray) -> FloatArray:
        return self.sim.geometry.curvature(x) if self.curved else self._zero_offset

    def contact(self, points: ContactPoints, predicted: FloatArray, compliance: FloatArray | None):
        """Solve the step's wheel–rail forces at ``points`` given the track's response."""
        z, slope = self._irregularity(points.x)
        pack_contact_inputs(
            self.kin.displacement, self.kin.velocity, self.omega_ref, self.speed,
            self._zero_offset, predicted, self.rail_v, z, slope, 1, self.ws, self.rail0,
        )  # fmt: skip
        implicit = compliance is not None
        iterations, outside = solve_wheel_rail(
            self.args, SIDES, self.speed, self._curvature(points.x), self.ws, self.rail0,
            compliance if implicit else self.zero_compliance, implicit, self.forces,
            self.cand, self.total, TOLERANCE_N, 20, self.jacobian, self._refresh,
        )  # fmt: skip
        self._refresh = iterations > 2  # the Jacobian no longer serves: take a new one
        return iterations, outside

    def step(self) -> tuple[ContactPoints, int, int]:
        sim = self.sim
        sim.vehicle.step(self.q, self.qd, self.x_front, self.wheel_forces, self.dt)
        self.x_front += self.speed * self.dt
        self.time += self.dt
        points = self.points(self.x_front)
        track = sim.track
        predicted = track.predict(points)
        compliance = track.compliance(points) if track.implicit else None
        iterations, outside = self.contact(points, predicted, compliance)
        track.advance(points, self.forces.reshape(-1, 2))
        state = track.state(points)
        self.rail_u, self.rail_v = state.displacement, state.velocity
        _wheelset_forces(self.total, self.wheel_forces)
        return points, iterations, outside

    # -- static start -----------------------------------------------------------------------
    def start(self, iterations: int = 4) -> None:
        """Static equilibrium of vehicle, contact and track (see the module docstring)."""
        sim = self.sim
        points = self.points(self.x_front)
        loads = static_equilibrium(sim.vehicle, self.x_front).wheel_loads.reshape(-1)
        F = np.zeros((8, 2))
        F[:, 1] = loads
        zw = np.zeros((4, 2))
        for _ in range(iterations):
            sim.track.static(points, F)
            rail = sim.track.state(points).displacement
            zw, F = self._seat_wheelsets(points, rail, loads)
        sim.track.static(points, F)
        self.rail_u = sim.track.state(points).displacement
        self.rail_v = np.zeros((8, 2))
        state = static_equilibrium(sim.vehicle, self.x_front, wheel_displacement=zw)
        self.q[:] = state.q
        self.qd[:] = 0.0
        self.forces[:] = F.reshape(-1)
        # rolling speeds that make the centred wheels roll without longitudinal creep
        self.contact(points, self.rail_u, None)
        radius = np.einsum("wk,wk->w", self.cand[:, :, C_N], self.cand[:, :, C_RADIUS])
        radius /= np.maximum(self.cand[:, :, C_N].sum(axis=1), 1e-300)
        self.omega_ref = self.speed / radius.reshape(4, 2).mean(axis=1)
        self.contact(points, self.rail_u, None)
        _wheelset_forces(self.total, self.wheel_forces)
        self.forces[:] = self.total[:, [T_RY, T_RZ]].reshape(-1)

    def _seat_wheelsets(
        self, points: ContactPoints, rail: FloatArray, loads: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """Wheelset z and roll (y = yaw = 0) where each wheel's Q equals its static load on
        the rail displaced by ``rail``; returns the wheels' vertical displacements (4, 2) and
        the rail forces (8, 2)."""
        s = self.sim.vehicle.params.wheelset.contact_semi_spacing
        disp = self.kin.displacement
        disp[:] = 0.0
        # start just below the rails' deflected tops: Hertz approach ~ 70 µm under 55 kN
        disp[:, 1] = self._primary(rail)[:, 1].reshape(4, 2).mean(axis=1) + 5e-5
        for _ in range(self._seat_iterations):
            self.contact(points, rail, None)
            residual = self.total[:, T_Q] - loads
            if np.max(np.abs(residual)) < 1e-6 * loads.max():
                break
            # dQ/dz of each wheel from a small drop of the whole wheelset
            base = self.total[:, T_Q].copy()
            disp[:, 1] += 1e-7
            self.contact(points, rail, None)
            disp[:, 1] -= 1e-7
            k = (self.total[:, T_Q] - base) / 1e-7
            # Newton where the wheel touches; 20 µm further down where it does not yet
            dz = np.where(k > 0.0, -residual / np.where(k > 0.0, k, 1.0), self._seat_gap_step)
            dz = np.clip(dz, -self._seat_max_step, self._seat_max_step).reshape(4, 2)
            disp[:, 1] += dz.mean(axis=1)
            disp[:, 2] += (dz[:, 1] - dz[:, 0]) / (2.0 * s)
        self.contact(points, rail, None)
        zw = np.stack([disp[:, 1] - s * disp[:, 2], disp[:, 1] + s * disp[:, 2]], axis=1)
        return zw.copy(), self._point_totals()[:, [T_RY, T_RZ]].copy()

    def _primary(self, rail: FloatArray) -> FloatArray:
        """Per wheel (8, 2): the rail state under each wheel's primary contact."""
        return rail

    def _point_totals(self) -> FloatArray:
        """Contact totals per contact point of the solve (per wheel here)."""
        return self.total

    # -- the whole run ----------------------------------------------------------------------
    def run(self, progress: Callable[[int, int], None] | None = None) -> Record:
        """Start from static equilibrium and step ``case.n_steps`` times, recording every
        ``case.every``-th step; Ctrl-C ends the run early with what was computed so far."""
        case = self.sim.case
        record = Record()
        self.start()
        points = self.points(self.x_front)
        self._record(record, points)
        cpu = time.process_time()
        side = self.sim.track.worker_cpu_s
        cpu_side = side()
        n = case.n_steps
        try:
            for i in range(1, n + 1):
                points, iterations, outside = self.step()
                record.contact_iterations += iterations
                record.outside_table += outside
                record.steps_done = i
                if i % case.every == 0 or i == n:
                    self._record(record, points)
                if progress is not None and (i % 200 == 0 or i == n):
                    progress(i, n)
            record.complete = True
        except KeyboardInterrupt:
            record.complete = False
        finally:
            record.cpu_s = time.process_time() - cpu + side() - cpu_side
        return record

    def _record(self, record: Record, points: ContactPoints) -> None:
        record.time_s.append(self.time)
        record.x_front_m.append(self.x_front)
        record.Q.append(self.total[:, T_Q].copy())
        record.Y.append(self.total[:, T_Y].copy())
        record.normal.append(self.cand[:, :, C_N].copy())
        record.contact_y.append(self.cand[:, :, C_Y].copy())
        record.creepage.append(self.cand[:, :, C_XIX : C_SPIN + 1].copy())
        record.rail_u.append(np.asarray(self.rail_u, dtype=float).copy())
        record.q.append(self.q.copy())
        record.rails.append(points.rails)
