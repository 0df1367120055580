"""Rail cross-sections along the turnout: design curves, slice density, validity, parameters
that do not fit the design."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from turnout.contact.profiles import Profile, inclined
from turnout.contact.sc_curves import GAUGE_POINT_DEPTH, rail_head
from turnout.contact.sc_slices import sc_slices
from turnout.design.sc_profiles import BODY_SIDES, ScProfiles
from turnout.design.turnout import TurnoutDesign
from turnout.errors import InputError
from turnout.model.turnout import turnout_rails

MM = 1e-3
DESIGN = TurnoutDesign()
PARAMS = ScProfiles()
SLICES = sc_slices(DESIGN, PARAMS)
HEAD = rail_head(0.5 * DESIGN.rail_head_width)
SWITCHES = {  # body: radius of the switch rail's own stock rail gauge line offset
    "straight_switch_rail": DESIGN.radius - 0.5 * DESIGN.gauge,
    "curved_switch_rail": DESIGN.radius + 0.5 * DESIGN.gauge,
}


# ------------------------------------------------------------------ the stated curves
def cosine(s: np.ndarray) -> np.ndarray:
    return 0.5 * (1.0 + np.cos(np.pi * np.clip(s, 0.0, 1.0)))


def switch_width(body: str, x: np.ndarray) -> np.ndarray:
    r = SWITCHES[body]
    return np.minimum(PARAMS.switch_toe_width + r - np.sqrt(r**2 - x**2), HEAD.width)


def switch_x_height(body: str) -> float:
    r, d = SWITCHES[body], PARAMS.switch_full_height_width - PARAMS.switch_toe_width
    return math.sqrt(r**2 - (r - d) ** 2)


def cut_head_top(width: float) -> float:
    """Top of the 60E1 head planed to ``width`` by a face leaning 1:20 (before lowering)."""
    y_face = HEAD.gauge_point + width + (HEAD.z - GAUGE_POINT_DEPTH) / 20.0
    inside = HEAD.y <= y_face
    return float(HEAD.z[inside].min())


def switch_top(body: str, x: np.ndarray) -> np.ndarray:
    lowering = PARAMS.switch_toe_lowering * cosine(x / switch_x_height(body))
    natural = np.array([cut_head_top(w) for w in switch_width(body, x)])
    return np.maximum(lowering, natural)


def nose_width(x: np.ndarray) -> np.ndarray:
    half = 0.5 * DESIGN.gauge
    y = DESIGN.radius - np.sqrt((DESIGN.radius + half) ** 2 - x**2)  # diverging left gauge line
    return np.clip(y - half, 0.0, HEAD.width)


X_TIP = DESIGN.crossing_point + DESIGN.nose_offset


def nose_top(x: np.ndarray) -> np.ndarray:
    half, w = 0.5 * DESIGN.gauge, PARAMS.nose_full_height_width
    x_h = math.sqrt((DESIGN.radius + half) ** 2 - (DESIGN.radius - half - w) ** 2)
    lowering = PARAMS.nose_tip_lowering * cosine((x - X_TIP) / (x_h - X_TIP))
    chamfer = np.clip(1.0 - (x - X_TIP) / PARAMS.nose_tip_chamfer_length, 0.0, 1.0)
    lowering = lowering + PARAMS.nose_tip_chamfer * chamfer
    y_mid = np.minimum(HEAD.gauge_point + 0.5 * nose_width(x), HEAD.crown)
    return np.maximum(lowering, np.interp(y_mid, HEAD.y, HEAD.z))


# ------------------------------------------------------------------ measurements
def crossings(profile: Profile, level: float) -> tuple[float, float]:
    """The first and last lateral positions where the profile passes depth ``level``."""
    y, z = profile.y, profile.z - level
    hits = np.nonzero(np.sign(z[:-1]) != np.sign(z[1:]))[0]
    ends = []
    for i in (hits[0], hits[-1]):
        s = z[i] / (z[i] - z[i + 1])
        ends.append(float(y[i] + s * (y[i + 1] - y[i])))
    return ends[0], ends[1]


def top(profile: Profile) -> float:
    return float(profile.z.min())


def machined_width(profile: Profile, natural_top: float) -> float:
    """Width at the gauge point depth of the (rigidly lowered) head it was cut from."""
    shift = top(profile) - natural_top
    left, right = crossings(profile, GAUGE_POINT_DEPTH + shift)
    return right - left


# ------------------------------------------------------------------ tests
def test_every_model_body_has_valid_sorted_slices_in_its_extent() -> None:
    bodies = {body.name: body for body in turnout_rails(DESIGN)}
    assert set(SLICES) == set(bodies)
    assert set(SLICES) <= set(BODY_SIDES)
    for name, slices in SLICES.items():
        x = np.array([p for p, _ in slices])
        assert x.size >= 2
        assert np.all(np.diff(x) > 0.0), name
        assert bodies[name].x[0] - 1e-9 <= x[0] and x[-1] <= bodies[name].x[-1] + 1e-9
        assert x[-1] == pytest.approx(bodies[name].x[-1])
        for _, profile in slices:
            assert isinstance(profile, Profile) and profile.kind == "rail"
            assert np.all(np.diff(profile.y) > 0.0)
            assert np.all(np.isfinite(profile.z))
    assert SLICES["crossing_rail"][0][0] == pytest.approx(X_TIP)


def test_plain_rails_are_the_full_60e1_at_the_running_level() -> None:
    for name in ("straight_stock_rail", "curved_closure_rail", "through_rail_behind"):
        for _, profile in SLICES[name]:
            assert top(profile) == pytest.approx(0.0, abs=1e-12)
            left, right = crossings(profile, GAUGE_POINT_DEPTH)
            assert left == pytest.approx(-0.036, abs=1e-9)
            assert right - left == pytest.approx(0.072, abs=0.1 * MM)


@pytest.mark.parametrize("body", sorted(SWITCHES))
def test_switch_rail_top_and_width_follow_the_stated_curves(body: str) -> None:
    slices = SLICES[body]
    x = np.array([p for p, _ in slices])
    tops = np.array([top(p) for _, p in slices])
    np.testing.assert_allclose(tops, switch_top(body, x), atol=0.05 * MM)
    assert tops[0] == pytest.approx(PARAMS.switch_toe_lowering, abs=0.05 * MM)
    assert np.all(tops[x >= switch_x_height(body)] < 0.05 * MM)  # full height beyond x_h
    widths = np.array([machined_width(p, cut_head_top(w)) for (_, p), w in
                       zip(slices, switch_width(body, x), strict=True)])  # fmt: skip
    np.testing.assert_allclose(widths, switch_width(body, x), atol=0.05 * MM)
    assert widths[0] == pytest.approx(PARAMS.switch_toe_width, abs=0.05 * MM)
    assert widths[-1] == pytest.approx(0.072, abs=0.1 * MM)
    # the running edge stays on the model's gauge line: the head is only lowered there
    for (_, profile), w in zip(slices, switch_width(body, x), strict=True):
        shift = top(profile) - cut_head_top(float(w))
        left, _ = crossings(profile, GAUGE_POINT_DEPTH + shift)
        assert left == pytest.approx(HEAD.gauge_point, abs=0.05 * MM)
    # full height where the head is 50 mm wide (the stated x_h): about 8.1 m for R = 760 m
    assert 7.5 < switch_x_height(body) < 8.8


def test_crossing_nose_top_and_width_follow_the_stated_curves() -> None:
    slices = SLICES["crossing_rail"]
    x = np.array([p for p, _ in slices])
    tops = np.array([top(p) for _, p in slices])
    np.testing.assert_allclose(tops, nose_top(x), atol=0.05 * MM)
    tip_drop = PARAMS.nose_tip_lowering + PARAMS.nose_tip_chamfer
    assert tops[0] == pytest.approx(tip_drop, abs=0.05 * MM)
    assert tops[-1] == pytest.approx(0.0, abs=1e-12)
    tip_width = float(nose_width(np.array(X_TIP)))
    assert tip_width == pytest.approx(
        DESIGN.nose_offset * math.tan(DESIGN.crossing_angle), rel=0.01
    )
    for xi, (_, profile) in zip(x, slices, strict=True):
        w = float(nose_width(np.array(xi)))
        natural = float(np.interp(min(HEAD.gauge_point + 0.5 * w, HEAD.crown), HEAD.y, HEAD.z))
        assert machined_width(profile, natural) == pytest.approx(w, abs=0.05 * MM)
        shift = top(profile) - natural
        left, _ = crossings(profile, GAUGE_POINT_DEPTH + shift)
        assert left == pytest.approx(HEAD.gauge_point, abs=0.05 * MM)  # the through gauge line


def _interpolation_error(x: np.ndarray, values: np.ndarray, curve, fine: np.ndarray) -> float:  # type: ignore[no-untyped-def]
    return float(np.max(np.abs(np.interp(fine, x, values) - curve(fine))))


@pytest.mark.parametrize("body", sorted(SWITCHES))
def test_switch_slices_interpolate_the_curves_within_a_tenth_of_a_millimetre(body: str) -> None:
    slices = SLICES[body]
    x = np.array([p for p, _ in slices])
    fine = np.linspace(x[0], x[-1], 4001)
    tops = np.array([top(p) for _, p in slices])
    assert _interpolation_error(x, tops, lambda s: switch_top(body, s), fine) < 0.1 * MM
    widths = switch_width(body, x)
    assert _interpolation_error(x, widths, lambda s: switch_width(body, s), fine) < 0.1 * MM
    assert len(slices) < 60


def test_nose_slices_interpolate_the_curves_within_a_tenth_of_a_millimetre() -> None:
    slices = SLICES["crossing_rail"]
    x = np.array([p for p, _ in slices])
    fine = np.linspace(x[0], x[-1], 4001)
    tops = np.array([top(p) for _, p in slices])
    assert _interpolation_error(x, tops, nose_top, fine) < 0.1 * MM
    assert _interpolation_error(x, nose_width(x), nose_width, fine) < 0.1 * MM


@pytest.mark.parametrize("body", [*sorted(SWITCHES), "crossing_rail"])
def test_adjacent_slices_have_no_jumps(body: str) -> None:
    """Neighbouring tops differ no more than the steepest design slope allows between them."""
    slices = SLICES[body]
    x = np.array([p for p, _ in slices])
    curve = nose_top if body == "crossing_rail" else (lambda s: switch_top(body, s))
    fine = np.linspace(x[0], x[-1], 20001)
    steepest = float(np.max(np.abs(np.gradient(curve(fine), fine))))
    for (xa, a), (xb, b) in itertools.pairwise(slices):
        assert abs(top(a) - top(b)) <= steepest * (xb - xa) + 0.05 * MM, (body, xa, xb)
        if xb - xa > 1.0:  # the constant stretch after the transition: the same profile
            np.testing.assert_allclose(a.z, b.z, atol=1e-12)
    # the last transition slice is the full head: continuous with the next body
    assert top(slices[-1][1]) == pytest.approx(0.0, abs=1e-9)


def test_switch_profile_is_continuous_into_the_full_head() -> None:
    x, profile = next((x, p) for x, p in SLICES["straight_switch_rail"] if x > 9.0)
    full = SLICES["straight_closure_rail"][0][1]
    y = np.linspace(full.y[0] + 0.002, full.y[-1] - 0.002, 500)
    assert x <= 10.5
    assert np.max(np.abs(np.interp(y, profile.y, profile.z) - np.interp(y, full.y, full.z))) < 0.2
    # and the first nose slice beyond the head width equals the plain head
    last = SLICES["crossing_rail"][-2][1]
    np.testing.assert_allclose(
        np.interp(y, last.y, last.z), np.interp(y, full.y, full.z), atol=1e-5
    )


def test_check_rail_guide_face_at_the_flangeway_with_flared_ends() -> None:
    for name in ("through_check_rail", "diverging_check_rail"):
        x = np.array([p for p, _ in SLICES[name]])
        # the flangeway opens linearly towards both ends by the flare opening
        from_end = np.minimum(x - x[0], x[-1] - x)
        opening = PARAMS.check_flare_opening * np.clip(
            1.0 - from_end / PARAMS.check_flare_length, 0.0, 1.0
        )
        for flare in (
            x[x - x[0] <= PARAMS.check_flare_length],
            x[x[-1] - x <= PARAMS.check_flare_length],
        ):
            assert np.diff(flare).max() <= 0.1 + 1e-9  # sliced along the flares
        for (_, profile), extra in zip(SLICES[name], opening, strict=True):
            left, right = crossings(profile, 0.5 * HEAD.depth)
            face = HEAD.gauge_point - PARAMS.check_flangeway - extra
            assert right == pytest.approx(face, abs=0.02 * MM)
            assert right - left == pytest.approx(PARAMS.check_rail_head_width, abs=0.05 * MM)
            assert top(profile) == pytest.approx(0.0, abs=1e-12)
        assert opening[0] == pytest.approx(PARAMS.check_flare_opening)
        assert opening[len(opening) // 2] == 0.0
    raised = sc_slices(DESIGN, ScProfiles(check_rail_raise=0.02))["through_check_rail"]
    assert top(raised[0][1]) == pytest.approx(-0.02)


def test_wing_rail_raise_ramps_up_to_the_tip_and_back() -> None:
    params = ScProfiles(wing_rail_raise=0.004)
    slices = sc_slices(DESIGN, params)["through_wing_rail"]
    x = np.array([p for p, _ in slices])
    tops = np.array([top(p) for _, p in slices])
    assert tops[0] == pytest.approx(0.0, abs=1e-9) and tops[-1] == pytest.approx(0.0, abs=1e-9)
    at_tip = np.interp(X_TIP, x, tops)
    assert at_tip == pytest.approx(-0.004, abs=0.05 * MM)
    assert np.all(np.diff(tops)[x[1:] <= X_TIP] <= 1e-12)  # rising (z down) up to the tip
    assert sc_slices(DESIGN)["through_wing_rail"][0][1].z.min() == pytest.approx(0.0)


def test_inclination_tilts_every_profile() -> None:
    params = ScProfiles(inclination=1.0 / 40.0)
    tilted = sc_slices(DESIGN, params)
    vertical = SLICES["straight_stock_rail"][0][1]
    expected = inclined(vertical, 1.0 / 40.0)
    np.testing.assert_allclose(tilted["straight_stock_rail"][0][1].y, expected.y, atol=1e-12)
    np.testing.assert_allclose(tilted["straight_stock_rail"][0][1].z, expected.z, atol=1e-12)
    for slices in tilted.values():
        for _, profile in slices:
            assert np.all(np.diff(profile.y) > 0.0)
    # the head leans towards the gauge side: its field side rises, so does the highest point
    assert expected.y[np.argmin(expected.z)] > vertical.y[np.argmin(vertical.z)] + 0.005


def test_the_geometry_follows_the_design() -> None:
    design = TurnoutDesign(nose_offset=0.3)
    slices = sc_slices(design)["crossing_rail"]
    assert slices[0][0] == pytest.approx(design.crossing_point + 0.3)
    linear = sc_slices(DESIGN, ScProfiles(transition="linear"))["straight_switch_rail"]
    x = np.array([p for p, _ in linear])
    x_h = switch_x_height("straight_switch_rail")
    mid = np.interp(0.5 * x_h, x, [top(p) for _, p in linear])
    assert mid == pytest.approx(0.5 * PARAMS.switch_toe_lowering, abs=0.05 * MM)


@pytest.mark.parametrize(
    ("kwargs", "parameter"),
    [
        ({"nose_full_height_width": 0.010}, "nose_full_height_width"),  # the tip is 12 mm wide
        ({"switch_full_height_width": 0.08}, "switch_full_height_width"),  # wider than a head
        ({"wing_rail_raise": 0.003, "wing_raise_ramp": 1.5}, "wing_raise_ramp"),
    ],
)
def test_parameters_that_do_not_fit_the_design_are_refused(
    kwargs: dict[str, object], parameter: str
) -> None:
    with pytest.raises(InputError) as error:
        sc_slices(DESIGN, ScProfiles(**kwargs))  # type: ignore[arg-type]
    assert error.value.parameter == parameter
