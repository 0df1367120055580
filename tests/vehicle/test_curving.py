"""Curving: steady state on a 760 m curve, the transition, and free flight through the frames."""

from __future__ import annotations

import math

import numpy as np
import pytest

from turnout.vehicle import (
    TrackGeometry,
    VehicleModel,
    dof_index,
    load_vehicle,
    static_equilibrium,
)
from turnout.vehicle import layout as lay
from turnout.vehicle.track_geometry import HEADING, HEADING_INTEGRAL, ROLL

G = 9.81
RADIUS = 760.0
SPEED = 80 / 3.6
CANT = 0.05  # m: cant deficiency 0.33 m/s² at 80 km/h
CURVE = TrackGeometry(tangent_length=30.0, transition_length=60.0, radius=RADIUS, cant=CANT)
X_IN_CURVE = 200.0  # leading axle position with the whole vehicle in the circular curve


@pytest.fixture(scope="module")
def curving(manchester):
    model = VehicleModel.from_parameters(manchester, SPEED, CURVE)
    return model, static_equilibrium(model, X_IN_CURVE)


def test_lateral_wheelset_forces_balance_the_cant_deficiency(curving, manchester):
    _, state = curving
    needed = manchester.total_mass * (SPEED**2 / RADIUS - G * CANT / 1.5)
    total = state.wheelset_forces[:, 0].sum()  # rails on wheelsets, towards the centre (+y)
    assert total == pytest.approx(needed, rel=1e-2)
    roll = math.asin(CANT / 1.5)  # exactly: m (V²κ cos φ − g sin φ)
    exact = manchester.total_mass * (SPEED**2 / RADIUS * math.cos(roll) - G * math.sin(roll))
    assert total == pytest.approx(exact, rel=1e-9)
    # each bogie carries half of the car body besides itself and its wheelsets
    per_bogie = (manchester.car_body.mass / 2 + manchester.bogie_frame.mass + 2 * 1813.0) / 44482
    np.testing.assert_allclose(state.wheelset_forces[[0, 2], 0] + state.wheelset_forces[[1, 3], 0],
                               per_bogie * exact, rtol=1e-9)  # fmt: skip
    vertical = manchester.total_mass * (G * math.cos(roll) + SPEED**2 / RADIUS * math.sin(roll))
    assert state.total_wheel_load == pytest.approx(vertical, rel=1e-9)
    loads = state.wheel_loads
    assert np.all(loads[:, 0] > loads[:, 1])  # cant deficiency loads the outer (left) wheels


def test_bogie_and_wheelset_yaw_in_the_curve(curving, manchester):
    _, state = curving
    p, s = manchester.primary, manchester.secondary
    a, half = manchester.layout.wheelbase / 2, manchester.layout.bogie_centre_distance / 2
    # the car body is a chord between the bogie frames, yawed ∓κ·9.5 against them; with the
    # wheelsets held radial the secondary yaw stiffness turns each bogie towards the chord
    k_secondary = 2 * s.kx * s.semi_spacing**2 + 2 * s.yaw_stiffness
    k_primary = 4 * p.kx * p.semi_spacing**2 + 4 * p.ky * a**2
    yaw = k_secondary * half / RADIUS / (k_secondary + k_primary)
    q = state.q
    assert q[dof_index("bogie_1", "yaw")] == pytest.approx(-yaw, rel=1e-6)
    assert q[dof_index("bogie_2", "yaw")] == pytest.approx(yaw, rel=1e-6)
    assert abs(q[dof_index("car_body", "yaw")]) < 1e-12
    # the rails hold each wheelset radial against the primary yaw stiffness 2 kx b²:
    # relative yaw of the leading wheelset to its bogie is κ a − ψ_bogie
    k_wheelset = 2 * p.kx * p.semi_spacing**2
    moments = state.wheelset_forces[:, 4]
    kappa_a = a / RADIUS
    relative = [kappa_a + yaw, -kappa_a + yaw, kappa_a - yaw, -kappa_a - yaw]
    expected = k_wheelset * np.array(relative)
    np.testing.assert_allclose(moments, expected, rtol=1e-6)


def test_versine_offsets_in_the_curve(curving, manchester):
    model, state = curving
    q = state.q
    # the bogie centre lies inside the chord of its axles, the car body inside that of its
    # bogies: lateral displacements relative to the track are the versine minus the
    # (outward) suspension deflection, which stays inside the bump stops' free play here
    a = manchester.layout.wheelbase / 2
    bogie_y = q[dof_index("bogie_1", "y")]
    lateral_load = (16000 + 2615) * (SPEED**2 / RADIUS * math.cos(0.0333) - G * 0.0333)
    assert 0.0 < bogie_y < a * a / (2 * RADIUS)
    assert bogie_y == pytest.approx(a * a / (2 * RADIUS) - lateral_load / (4 * 3.884e6), abs=3e-4)
    deflection = model.bump_stop_deflection(q, X_IN_CURVE)
    assert np.all(deflection < 0) and np.all(np.abs(deflection) < 0.025)
    np.testing.assert_allclose(deflection[0], deflection[1], rtol=1e-9)


def test_bump_stops_carry_the_excess_at_high_speed(manchester):
    speed = 130 / 3.6
    model = VehicleModel.from_parameters(manchester, speed, TrackGeometry(radius=RADIUS))
    state = static_equilibrium(model, 100.0)
    q = state.q
    delta_stop = model.bump_stop_deflection(q, 100.0)
    assert np.all(delta_stop < -0.025)  # the car body rests on the outer stops
    s = manchester.secondary
    car, bogie = manchester.car_body, manchester.bogie_frame
    for i, name in enumerate(("bogie_1", "bogie_2")):
        # lateral relative displacement at the spring height, from that at the stop height
        relative_roll = q[dof_index("car_body", "roll")] - q[dof_index(name, "roll")]
        delta_spring = delta_stop[i] + relative_roll * (s.height - manchester.bump_stop.height)
        carried = 2 * s.ky * delta_spring + float(model.bump_stop_force(delta_stop[i]))
        assert carried == pytest.approx(-car.mass * speed**2 / RADIUS / 2, rel=1e-9)
    assert bogie.mass > 0


def test_transition_run_settles_on_the_static_curving_state(curving):
    # wheelsets held on the track centre line, the bodies run from the static state on the
    # tangent through the transition into the curve: no drift, the curving state of the
    # static solver is where they settle
    model, curved = curving
    state = static_equilibrium(model, 0.0)
    q, qd = state.q.copy(), np.zeros(model.n_dofs)
    dt, x = 2e-4, 0.0
    wheelsets = lay.WHEELSET_SLICE
    n = round(290.0 / (SPEED * dt))  # 13 s: the lightly damped sway has died out
    for _ in range(n):
        model.step(q, qd, x, state.wheelset_forces, dt)
        q[wheelsets] = 0.0
        qd[wheelsets] = 0.0
        x += SPEED * dt
    final = static_equilibrium(model, x)
    np.testing.assert_allclose(q[:15], final.q[:15], atol=1e-5)
    assert final.q[0] == pytest.approx(curved.q[0], rel=1e-9)


def test_free_flight_through_transition_keeps_the_vehicle_rigid():
    # no gravity, no wheel forces: the vehicle flies on straight and level while the route
    # curves and cants under it; seen from the track frames every body's relative yaw, roll
    # and lateral position follow the route (−ψ_t, −φ_t, −Y − h φ_t) and no spring deflects:
    # a check of the pseudo-forces, the frames' relative geometry and the rate jumps together
    params = load_vehicle("manchester", {"gravity": 1e-9})
    geometry = TrackGeometry(tangent_length=1.0, transition_length=30.0, radius=RADIUS, cant=0.06)
    model = VehicleModel.from_parameters(params, SPEED, geometry)
    q, qd = np.zeros(model.n_dofs), np.zeros(model.n_dofs)
    dt = 1e-4
    x = model.run(q, qd, 0.0, round(37.56 / (SPEED * dt)), dt)  # rear axle 15 m in
    track = geometry.tables().evaluate(x + model.body_offsets)
    h = lay.body_heights(params)
    yaw, roll = -track[:, HEADING], -track[:, ROLL]
    lateral = -track[:, HEADING_INTEGRAL] - h * track[:, ROLL]
    assert np.max(np.abs(lateral)) > 0.35  # the route has moved 0.39 m under the front
    np.testing.assert_allclose(q[lay.ROLL :: 5], roll, rtol=1e-3, atol=1e-6)
    np.testing.assert_allclose(q[lay.YAW :: 5], yaw, rtol=1e-3, atol=1e-6)
    np.testing.assert_allclose(q[lay.Y :: 5], lateral, rtol=1e-3, atol=5e-5)
    assert np.max(np.abs(model.bump_stop_deflection(q, x))) < 5e-5


def test_curvature_step_makes_the_relative_yaw_rate_jump(manchester):
    # a curvature step (zero-length transition, as at a switch toe): the frame's yaw rate
    # jumps by V κ, a body's absolute yaw rate does not
    geometry = TrackGeometry(tangent_length=0.0005, radius=RADIUS)
    model = VehicleModel.from_parameters(manchester, SPEED, geometry)
    q, qd = np.zeros(model.n_dofs), np.zeros(model.n_dofs)
    model.step(q, qd, 0.0, np.zeros((4, 5)), 1e-4)
    assert qd[dof_index("wheelset_1", "yaw")] == pytest.approx(-SPEED / RADIUS, rel=1e-6)
    assert qd[dof_index("wheelset_2", "yaw")] == 0.0


def test_route_from_nodes_equals_the_geometry(manchester):
    # a general piecewise-linear route (TrackTables.from_nodes) runs the same as TrackGeometry
    from turnout.vehicle.track_geometry import TrackTables

    tables = TrackTables.from_nodes(*CURVE.nodes())
    a = VehicleModel.from_parameters(manchester, SPEED, CURVE)
    b = VehicleModel.from_parameters(manchester, SPEED, tables)
    q = np.linspace(-1e-3, 1e-3, 35)
    for x in (0.0, 50.0, 75.0, 150.0):
        np.testing.assert_array_equal(a.generalized_forces(q, q, x), b.generalized_forces(q, q, x))
    assert static_equilibrium(b, X_IN_CURVE).total_wheel_load == pytest.approx(
        static_equilibrium(a, X_IN_CURVE).total_wheel_load, rel=1e-12
    )
