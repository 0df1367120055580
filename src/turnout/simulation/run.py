"""A coupled run's parts from its case, and the run: :func:`build_simulation`, :class:`Runner`.

The parts are the FE model, the vehicle on its route geometry, the route's rail bodies within
reach of each wheel (:class:`~turnout.simulation.rails.RouteRails`: on a turnout up to two per
wheel with their real, varying cross-sections; on plain line and on a model read from an
Abaqus deck one per wheel with the case's rail profile), their contact tables
(:class:`~turnout.simulation.pairs.ContactTables`) and the track formulation. The run itself
is the one compiled loop of :mod:`turnout.simulation.loop`, the same for every formulation and
track.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from turnout.contact.model import Material
from turnout.contact.profiles import (
    Profile,
    ProfileKindError,
    inclined,
    manchester_rail,
    manchester_wheel,
    read_simpack_profile,
    with_flange_back,
)
from turnout.contact.wheelset import Layout
from turnout.design.turnout import TurnoutDesign
from turnout.errors import InputError
from turnout.fe.model import FEModel
from turnout.model import load_model
from turnout.model.registry import design_from
from turnout.simulation.case import Case
from turnout.simulation.engine import Loop, Record, record_bytes
from turnout.simulation.irregularity import irregularity_rows
from turnout.simulation.pairs import ContactTables
from turnout.simulation.rails import RouteRails
from turnout.simulation.weight import check_curving
from turnout.track.base import TrackFormulation
from turnout.track.corunning_section import SectionSlots
from turnout.track.moving_load import route_for
from turnout.track.registry import build_formulation
from turnout.validation import MAX_RESULT_BYTES, require_result_size
from turnout.vehicle import TrackGeometry, VehicleModel, load_vehicle

FloatArray = NDArray[np.float64]

FINE_DDY_M, FINE_N_PHI = 5.0e-5, 81
"""Contact table grid of a route whose bodies have one cross-section each (0.05 mm × 0.5 mrad,
as :func:`~turnout.contact.model.build_contact`): two tables, so the finer grid costs nothing;
the turnout's sliced bodies keep :class:`~turnout.contact.sliced_contact.SlicedContact`'s grid
(0.1 mm × 2 mrad) for their ~70 tables' memory."""


@dataclass
class RunParts:
    """The assembled parts of a run."""

    case: Case
    model: FEModel
    vehicle: VehicleModel
    track: TrackFormulation
    geometry: TrackGeometry
    rails: RouteRails
    tables: ContactTables


def build_simulation(case: Case, track: TrackFormulation | None = None) -> RunParts:
    """Model, vehicle, route, contact tables and track formulation of ``case`` (``track`` if
    given)."""
    geometry = _vehicle_geometry(case)
    vehicle = VehicleModel.from_parameters(
        load_vehicle(case.vehicle, case.vehicle_set or None), case.speed_m_per_s, geometry
    )
    _check_record_size(case, vehicle)
    check_curving(vehicle, _reach(case, vehicle), case.speed_kmh)
    model = load_model(case.model, case.model_set)
    wheel, rail = profiles_of(case)
    layout = Layout()
    reach = _reach(case, vehicle)
    rails = _route_rails(case, model, rail, layout)
    _check_on_rails(case, vehicle, rails)
    tables = _contact_tables(case, rails, wheel, layout, reach)
    if track is None:
        slots = rails.section_slots(rails.section_grid(model, reach))
        options = case.options.along(
            names := _bodies_in_reach(rails, reach),
            _tuning_positions(model, names, reach),
            slots,
        )
        track = build_formulation(case.formulation, model, case.dt_s, options)
    return RunParts(case, model, vehicle, track, geometry, rails, tables)


def section_slots(case: Case) -> SectionSlots:
    """What the co-running section of ``case``'s wheelsets carries along its route, at the
    positions where it is tuned (:meth:`RouteRails.section_slots`)."""
    model = load_model(case.model, case.model_set)
    rails = _route_rails(case, model, profiles_of(case)[1], Layout())
    vehicle = VehicleModel.from_parameters(
        load_vehicle(case.vehicle, case.vehicle_set or None), case.speed_m_per_s,
        _vehicle_geometry(case),
    )  # fmt: skip
    reach = _reach(case, vehicle)
    return rails.section_slots(rails.section_grid(model, reach))


def _check_record_size(case: Case, vehicle: VehicleModel) -> None:
    """The run's record within :data:`~turnout.validation.MAX_RESULT_BYTES`, checked before
    the model is built (``output.every`` = 1 over millions of steps would fill the memory
    after hours)."""
    n_wheels, n = 2 * int(vehicle.axle_offsets.size), case.n_steps
    nbytes = record_bytes(n, case.every, n_wheels, vehicle.n_dofs)
    fits = math.ceil(case.every * nbytes / MAX_RESULT_BYTES)
    require_result_size(
        "output.every", case.every, nbytes,
        f"recording every {case.every} of {n:,} time steps", f"output.every ≥ {fits} fits",
    )  # fmt: skip


def _check_on_rails(case: Case, vehicle: VehicleModel, rails: RouteRails) -> None:
    """Every axle on the model's rails from the first step to the last, checked before any
    step (a run that would leave them fails here, not after its whole distance)."""
    lo = max(float(rails.table(side).x[0]) for side in (0, 1))
    hi = min(float(rails.table(side).x[-1]) for side in (0, 1))
    behind, ahead = float(vehicle.axle_offsets.min()), float(vehicle.axle_offsets.max())
    where = f"the model's rails run from {lo:.2f} to {hi:.2f} m along the route"
    if case.start_m + behind < lo:
        raise InputError(
            "run.start_m", case.start_m,
            f"≥ {lo - behind:.2f} m, so that the last axle ({-behind:.2f} m behind the first) "
            f"starts on the rails: {where}",
        )  # fmt: skip
    if case.start_m + ahead + case.distance_m > hi:
        raise InputError(
            "run.distance_m", case.distance_m,
            f"≤ {hi - case.start_m - ahead:.2f} m from start_m = {case.start_m:g} m, so that the "
            f"leading axle ends on the rails: {where}",
        )  # fmt: skip


def _reach(case: Case, vehicle: VehicleModel) -> tuple[float, float]:
    """The stretch of the route [m of arc length] the wheels reach in ``case``, 1 m spare."""
    x = case.start_m + vehicle.axle_offsets
    return float(x.min()) - 1.0, float(x.max()) + case.distance_m + 1.0


def _vehicle_geometry(case: Case) -> TrackGeometry:
    """The vehicle's route: the case's geometry, or on the diverging route the turnout's
    curve from the switch toe on (no cant, no transition: a tangential turnout)."""
    if case.route == "through" or case.geometry:
        return TrackGeometry(**case.geometry)
    _, design = design_from(case.model, case.model_set)
    if not isinstance(design, TurnoutDesign):
        raise InputError("track.route", case.route, "'through' on a plain line")
    return TrackGeometry(radius=design.radius)


def _route_rails(case: Case, model: FEModel, rail: Profile, layout: Layout) -> RouteRails:
    """The route's bodies: the turnout's sections on a turnout model built from its design,
    else one body per wheel with the case's rail profile."""
    if not case.model.endswith(".inp"):
        _, design = design_from(case.model, case.model_set)
        if isinstance(design, TurnoutDesign):  # also a window of it without the crossing
            return RouteRails.build(model, design, case.route)
    if case.route != "through":
        raise InputError("track.route", case.route, "'through' (no turnout design here)")
    sides = route_for(model).sides
    return RouteRails.along(model, sides, rail, rail_offset=layout.rail_offset(rail))


def _contact_tables(
    case: Case, rails: RouteRails, wheel: Profile, layout: Layout, reach: tuple[float, float]
) -> ContactTables:
    """The tables on one (Δy, φ) grid wide enough for every body's offset within ``reach``."""
    lo, hi = 0.0, 0.0
    for side in (0, 1):
        table = rails.table(side)
        k = np.nonzero((table.x[1:] > reach[0]) & (table.x[:-1] < reach[1]))[0]
        used = table.index[k] >= 0
        for offsets in (table.offset_start[k], table.offset_end[k]):
            if used.any():
                lo, hi = min(lo, float(offsets[used].min())), max(hi, float(offsets[used].max()))
    material = Material(
        friction=case.friction,
        tangential=case.tangential,
        traction_bound=case.traction_bound,
        normal=case.normal,
    )
    if all(len(rails.slices(name)) == 1 for name in rails.names):
        return ContactTables(
            rails, wheel, layout, material, (lo, hi), ddy=FINE_DDY_M, n_phi=FINE_N_PHI
        )
    return ContactTables(rails, wheel, layout, material, (lo, hi))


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
        _profile_file("contact.wheel_profile", case.wheel_profile, "wheel")
        if case.wheel_profile
        else manchester_wheel()
    )
    if case.rail_profile:
        upright = _profile_file("contact.rail_profile", case.rail_profile, "rail")
    else:
        upright = inclined(manchester_rail(), -1.0 / 40.0)
    rail = inclined(upright, case.rail_inclination) if case.rail_inclination else upright
    return wheel, rail


def _profile_file(parameter: str, path: str, kind: str) -> Profile:
    """The ``kind`` profile of file ``path``: a header that says it is the other kind (a wheel
    file given as the rail, which would run to the end with no contact) is an error naming
    ``parameter``; a file without a header type is read as ``kind``."""
    try:
        return read_simpack_profile(path, expected=kind)
    except ProfileKindError as error:
        raise InputError(parameter, path, f"a {kind} profile ({error})") from None


class Runner:
    """Runs :class:`RunParts`: the static start, then ``case.n_steps`` compiled steps."""

    def __init__(self, sim: RunParts) -> None:
        self.sim = sim
        case = sim.case
        self.loop = Loop(
            sim.vehicle, sim.rails, sim.tables, sim.track, tuple(sim.model.rail_names),
            dt=case.dt_s, start_m=case.start_m, n_steps=case.n_steps, every=case.every,
            irregularity=irregularity_rows(case.irregularities),
        )  # fmt: skip

    def start(self) -> None:
        """The static equilibrium alone (:meth:`Loop.start`)."""
        self.loop.start()

    def run(self, progress: Callable[[int, int], None] | None = None) -> Record:
        """Start from static equilibrium and step ``case.n_steps`` times, recording every
        ``case.every``-th step; Ctrl-C ends the run early with what was computed so far."""
        return self.loop.run(progress)


__all__ = ["Record", "RunParts", "Runner", "build_simulation", "profiles_of", "section_slots"]
