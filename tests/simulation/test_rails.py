"""Rail bodies within reach of each wheel along the turnout routes, against the design geometry."""

from __future__ import annotations

import math

import numpy as np
import pytest

from turnout.contact.sc_curves import nose_curves, switch_curves
from turnout.contact.wheelset import Layout, gauge_point, local_pose
from turnout.design.plain_line import PlainLineDesign
from turnout.design.sc_profiles import ScProfiles
from turnout.design.turnout import TurnoutDesign
from turnout.errors import InputError
from turnout.model.plain_line import build_plain_line
from turnout.model.turnout import build_turnout
from turnout.simulation.rails import REACH_M, RouteRails, rail_dy

DESIGN = TurnoutDesign()
PARAMS = ScProfiles()
LEFT, RIGHT = 0, 1
CHORD = 1e-5  # the model's straight chords between 0.15 m nodes: h²/8R = 4 µm on R = 760 m


@pytest.fixture(scope="module")
def model():
    return build_turnout(DESIGN)


@pytest.fixture(scope="module")
def through(model):
    return RouteRails.build(model, DESIGN, "through")


@pytest.fixture(scope="module")
def diverging(model):
    return RouteRails.build(model, DESIGN, "diverging")


def _names(rails, side, x):
    return [b.name for b in rails.bodies_at(side, x)]


def _offset(rails, side, x, name):
    return next(b.offset_m for b in rails.bodies_at(side, x) if b.name == name)


def test_nominal_origin_is_the_contact_layout_rail_offset(through):
    # the full head of sc_profiles has its gauge point on the route's gauge line
    head = through.slices("straight_stock_rail").profiles[0]
    assert through.rail_offset_m == pytest.approx(Layout().rail_offset(head), abs=1e-9)
    assert through.rail_offset_m == pytest.approx(0.7535)


def test_through_right_switch_panel(through):
    sw = switch_curves(DESIGN, PARAMS, "straight_switch_rail")
    # at the toe the switch rail carries the route's line and the stock rail lies on it
    assert _names(through, RIGHT, 0.0) == ["straight_switch_rail", "curved_stock_rail"]
    assert _offset(through, RIGHT, 0.0, "straight_switch_rail") == pytest.approx(0.0, abs=1e-9)
    assert _offset(through, RIGHT, 0.0, "curved_stock_rail") == pytest.approx(0.0, abs=1e-9)
    for x in (1.0, 3.0, 5.0, 8.0, 10.0):
        bodies = through.bodies_at(RIGHT, x)
        assert [b.name for b in bodies] == ["straight_switch_rail", "curved_stock_rail"]
        assert bodies[0].offset_m == pytest.approx(0.0, abs=1e-12)
        # the stock rail lies on the field side by the gauge-line distance of the design
        gauge_distance = sw.radius - math.sqrt(sw.radius**2 - x**2)  # d(x) of sc_profiles
        assert bodies[1].offset_m == pytest.approx(gauge_distance, abs=CHORD)
    # the stock rail leaves the reach where its centre line is 75 mm away: x = √(2 (R − e) 75 mm)
    x_out = math.sqrt(2.0 * (DESIGN.radius - DESIGN.track_centre_offset) * REACH_M)
    assert _names(through, RIGHT, x_out - 0.01) == ["straight_switch_rail", "curved_stock_rail"]
    assert _names(through, RIGHT, x_out + 0.01) == ["straight_switch_rail"]
    assert _names(through, RIGHT, 30.0) == ["straight_closure_rail"]
    assert _names(through, RIGHT, 55.0) == ["through_rail_behind"]


def test_through_left_is_the_straight_stock_rail_along_the_switch(through):
    for x in np.linspace(0.0, DESIGN.switch_rail_length, 43):
        bodies = through.bodies_at(LEFT, float(x))
        assert [b.name for b in bodies] == ["straight_stock_rail"]  # the curved one lies open
        assert bodies[0].offset_m == pytest.approx(0.0, abs=1e-12)
    assert _names(through, LEFT, -1.0) == ["front_left_rail"]


def test_crossing_panel_wing_rail_and_nose(through):
    nose = nose_curves(DESIGN, PARAMS)
    tip = nose.x_tip
    # before the tip only the wing rail carries the wheel (no nose running surface yet)
    assert _names(through, RIGHT, tip - 0.05) == ["through_wing_rail"]
    for x in (tip + 0.001, tip + 0.1, tip + 0.3):
        bodies = through.bodies_at(RIGHT, x)
        assert [b.name for b in bodies] == ["crossing_rail", "through_wing_rail"]
        assert bodies[0].offset_m == pytest.approx(0.0, abs=1e-12)
        # wing rail centre = nose flank + flangeway + half head = nose width + flangeway; the
        # model offsets the wing line in y, the nose flank is the gauge circle: 36 mm·(1/cos θ
        # − 1) = 0.07 mm apart at θ = 1:16
        width = float(nose.width(np.array(x)))
        assert bodies[1].offset_m - width == pytest.approx(DESIGN.wing_flangeway, abs=1e-4)
    assert _offset(through, RIGHT, tip + 0.001, "through_wing_rail") == pytest.approx(
        0.0523, abs=2e-4
    )  # 12.3 mm tip width + 40 mm flangeway
    # the wing rail joins the closure rail's line at the throat (its body starts on the node
    # grid 0.5 mm after the design's throat: 1:16 × 0.5 mm = 0.03 mm)
    start = through.slices("through_wing_rail").x_range[0]
    assert abs(start - DESIGN.knuckle_position) < 1e-3
    assert _names(through, RIGHT, start) == ["through_wing_rail"]
    assert _offset(through, RIGHT, start, "through_wing_rail") == pytest.approx(0.0, abs=1e-4)
    assert _names(through, RIGHT, tip + 1.0) == ["crossing_rail"]


def test_check_rail_on_the_other_side_at_the_crossing(through):
    x = DESIGN.crossing_point
    bodies = through.bodies_at(LEFT, x)
    assert [b.name for b in bodies] == ["straight_stock_rail", "through_check_rail"]
    check = bodies[1]
    profile = through.slices("through_check_rail").profile_at(x)
    face = float(profile.y[profile.z < 0.02].max())  # beside it the flangeway floor, deeper
    # working face (side-local, from the route's rail origin) at the check flangeway inside the
    # running rail's gauge line (−head/2)
    gauge_line = -0.5 * DESIGN.rail_head_width
    assert check.offset_m + face == pytest.approx(gauge_line - PARAMS.check_flangeway, abs=2e-5)
    assert _names(through, LEFT, x - DESIGN.check_rail_before - 0.1) == ["straight_stock_rail"]
    assert _names(through, LEFT, x + DESIGN.check_rail_after + 0.1) == ["straight_stock_rail"]


def test_at_most_two_bodies_and_offsets_continuous(through, diverging):
    x = np.arange(-5.0, DESIGN.length - 0.001, 0.002)
    for rails in (through, diverging):
        for side in (LEFT, RIGHT):
            index, offset = rails.table(side).lookup(x)
            assert index.shape == (x.size, 2)
            assert np.all((index >= 0).any(axis=1))  # a body carries the wheel everywhere
            assert np.all(np.abs(offset) <= REACH_M + 1e-9)
            for body in range(len(rails.names)):
                on = np.where(index == body, offset, np.nan).max(axis=1, initial=-np.inf)
                both = np.isfinite(on[:-1]) & np.isfinite(on[1:])
                # the steepest flare is the wing rail's 1:16 (crossing angle): 0.125 mm per 2 mm
                assert np.all(np.abs(np.diff(on)[both]) <= 0.07 * 0.002 + 1e-9), rails.names[body]


def test_table_agrees_with_bodies_at(through, diverging):
    rng = np.random.default_rng(1)
    x = np.concatenate([rng.uniform(-2.0, DESIGN.length, 300), [0.0, 10.0, 46.9, 47.0]])
    for rails in (through, diverging):
        for side in (LEFT, RIGHT):
            table = rails.table(side)
            index, offset = table.lookup(x)
            for k, xk in enumerate(x):
                bodies = rails.bodies_at(side, float(xk))
                slot = {int(i): j for j, i in enumerate(index[k]) if i >= 0}
                assert sorted(slot) == sorted(b.slices_index for b in bodies)
                for b in bodies:
                    assert table.names[b.slices_index] == b.name
                    assert offset[k, slot[b.slices_index]] == pytest.approx(b.offset_m, abs=CHORD)


def test_slots_follow_the_running_lines(through, diverging):
    """A body keeps its slot while in reach, and a welded successor takes its predecessor's
    slot, so a co-running chain travels along each running line."""

    def slot_of(rails: RouteRails, side: int, x: float, name: str) -> int:
        index, _ = rails.table(side).lookup(np.array([x]))
        return [rails.names[i] if i >= 0 else "" for i in index[0]].index(name)

    # the front plain rail continues as the stock rail, the closure rail as the wing rail, the
    # nose as the rail behind the crossing
    for before, after, x in [
        ("front_right_rail", "curved_stock_rail", 0.0),
        ("straight_closure_rail", "through_wing_rail", 46.05),
        ("crossing_rail", "through_rail_behind", 51.9),
    ]:
        assert slot_of(through, RIGHT, x - 0.01, before) == slot_of(through, RIGHT, x + 0.01, after)
    # the switch rail enters the other slot and keeps it once the stock rail has left
    s = slot_of(through, RIGHT, 1.0, "straight_switch_rail")
    assert s != slot_of(through, RIGHT, 1.0, "curved_stock_rail")
    assert slot_of(through, RIGHT, 15.0, "straight_switch_rail") == s
    for rails in (through, diverging):
        for side in (LEFT, RIGHT):
            table = rails.table(side)
            for k in range(1, table.x.size - 1):
                for j in range(2):
                    b = table.index[k, j]
                    if b >= 0 and b in table.index[k - 1]:
                        assert table.index[k - 1, j] == b, (rails.route, side, table.x[k])


def test_diverging_route(diverging):
    sw = switch_curves(DESIGN, PARAMS, "curved_switch_rail")
    for x in (2.0, 5.0, 9.0):
        bodies = diverging.bodies_at(LEFT, x)
        assert [b.name for b in bodies] == ["curved_switch_rail", "straight_stock_rail"]
        assert bodies[0].offset_m == pytest.approx(0.0, abs=CHORD)
        gauge_distance = sw.radius - math.sqrt(sw.radius**2 - x**2)  # d(x) of sc_profiles
        assert bodies[1].offset_m == pytest.approx(gauge_distance, abs=CHORD)
        assert _names(diverging, RIGHT, x) == ["curved_stock_rail"]  # straight switch open
    nose = nose_curves(DESIGN, PARAMS)
    x = nose.x_tip + 0.1
    bodies = diverging.bodies_at(LEFT, x)
    assert [b.name for b in bodies] == ["crossing_rail", "diverging_wing_rail"]
    width = float(nose.width(np.array(x)))
    assert bodies[1].offset_m - width == pytest.approx(DESIGN.wing_flangeway, abs=1e-4)
    assert _names(diverging, RIGHT, DESIGN.crossing_point) == [
        "curved_stock_rail",
        "diverging_check_rail",
    ]
    assert _names(diverging, LEFT, 55.0) == ["diverging_rail_behind"]
    assert diverging.bodies_at(LEFT, DESIGN.length + 1.0) == []


def test_slices(through):
    nose = through.slices("crossing_rail")
    assert nose.x_range[0] == pytest.approx(nose_curves(DESIGN, PARAMS).x_tip)
    switch = through.slices("straight_switch_rail")
    assert len(switch) > 2 and switch.x_range == pytest.approx((0.0, DESIGN.switch_rail_length))
    # the switch rail toe is lowered; its gauge face is on the route's gauge line
    toe = switch.profiles[0]
    assert float(toe.z.min()) == pytest.approx(PARAMS.switch_toe_lowering, abs=1e-4)
    assert len(through.slices_list()) == len(through.names)
    with pytest.raises(InputError):
        through.slices("curved_switch_rail")  # open on the through route


@pytest.mark.parametrize("side", [LEFT, RIGHT])
def test_rail_dy_puts_the_body_origin_at_its_offset(side):
    sigma = (-1, 1)[side]
    layout = Layout()
    b, r0, y_rail = layout.wheel_offset, layout.nominal_radius, 0.7535
    nominal = local_pose(sigma, 0.001, 0.0, 0.0, b, r0, y_rail)[0]
    for offset, u_y in ((0.03, 0.0), (0.03, 0.002), (-0.01, -0.001)):
        rail = (float(rail_dy(side, offset, u_y)), 0.0, 0.0)
        dy = local_pose(sigma, 0.001, 0.0, 0.0, b, r0, y_rail, rail)[0]
        # side-local: the wheel seen from a rail origin further out by offset + σ·u_y
        assert dy == pytest.approx(nominal - offset - sigma * u_y, abs=1e-12)


def test_plain_line_one_body_per_side():
    design = PlainLineDesign()
    rails = RouteRails.build(build_plain_line(design), design)
    assert rails.rail_offset_m == pytest.approx(0.5 * design.rail_centre_distance)
    for side, name in ((LEFT, "left_rail"), (RIGHT, "right_rail")):
        for x in (0.0, 10.0, 30.0):
            assert [(b.name, b.offset_m) for b in rails.bodies_at(side, x)] == [(name, 0.0)]
        head = rails.slices(name).profiles[0]
        assert gauge_point(head) == pytest.approx(-0.5 * design.rail_head_width, abs=1e-9)
    with pytest.raises(InputError):
        RouteRails.build(build_plain_line(design), design, "diverging")


@pytest.mark.parametrize(
    ("route", "side", "wing"),
    [("through", RIGHT, "through_wing_rail"), ("diverging", LEFT, "diverging_wing_rail")],
)
def test_wheel_rolls_from_the_wing_rail_onto_the_nose_without_losing_support(
    through, diverging, route, side, wing
):
    """The wheel's rolling height over the crossing (the smallest gap to any body within reach,
    S1002 on the design's sections, the wheelset centred or 4–7 mm off) never drops: the nose
    takes the wheel 0.05–0.25 m behind its tip, where the flaring wing rail still carries it,
    after a descent of 1.5–3 mm, the kink of a nominal crossing. A design that lowers the nose
    too far drops the wheel into free flight instead (module docstring of sc_profiles)."""
    from turnout.contact.profiles import manchester_wheel
    from turnout.contact.sliced_contact import SlicedContact

    rails = through if route == "through" else diverging
    layout = Layout()
    tip = nose_curves(DESIGN, PARAMS).x_tip
    x = np.arange(tip - 0.8, tip + 0.6, 0.01)
    contact = {}
    for shift in (-0.004, 0.0, 0.004, 0.007):  # + towards the nose's running side
        gaps: dict[str, np.ndarray] = {}
        for k, xk in enumerate(x):
            for body in rails.bodies_at(side, float(xk)):
                if body.name not in contact:
                    contact[body.name] = SlicedContact(
                        manchester_wheel(), rails.slices(body.name), layout,
                        rail_offset=rails.rail_offset_m, half_range=0.2,
                    )  # fmt: skip
                dy = layout.wheel_offset - rails.rail_offset_m - body.offset_m + shift
                sep = contact[body.name].direct(float(xk), dy)[:, 0].min()
                gaps.setdefault(body.name, np.full(x.size, np.inf))[k] = sep
        height = np.min(list(gaps.values()), axis=0)  # the wheel's descent [m]
        assert np.all(np.isfinite(height)), shift
        step = np.diff(height)  # per cm; > 0: the wheel falls
        assert step.max() < 0.1 * MM_PER_CM, shift  # no drop: at most 10 mrad down
        assert -step.min() < 0.45 * MM_PER_CM, shift  # rises on the nose below 45 mrad
        on_nose = np.nonzero(gaps["crossing_rail"] <= gaps[wing])[0][0]
        assert tip + 0.05 <= x[on_nose] <= tip + 0.25, shift  # the fragile tip carries none
        assert np.isfinite(gaps[wing][on_nose])  # the wing still carries there
        if abs(shift) <= 0.004:  # 7 mm off, the wheel starts on its flange root (higher)
            assert 1.5e-3 <= height.max() - height.min() <= 3.0e-3, shift


MM_PER_CM = 1e-3  # 0.1 mm per 1 cm step is a slope of 10 mrad
