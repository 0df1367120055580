"""The Kik–Piotrowski normal contact inside the compiled step (``[contact] normal``) against the
direct KP evaluation of :mod:`turnout.contact.kik_piotrowski`, Hertz, a vertical-shift limit of
the slice blend, and the coupled loop's equilibrium."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from turnout.contact.geometry import SEP
from turnout.contact.kik_piotrowski import kik_piotrowski_patch
from turnout.contact.model import Material, WheelRailContact
from turnout.contact.profiles import Profile
from turnout.contact.sliced_contact import SlicedContact
from turnout.contact.slices import RailSlices
from turnout.contact.wheel_rail import (
    C_B,
    C_DELTA,
    C_N,
    C_X,
    N_WS,
    T_Q,
    T_Y,
    WS_OMEGA,
    WS_PSI,
    WS_Y,
    WS_Z,
)
from turnout.contact.wheelset import local_pose
from turnout.errors import InputError
from turnout.simulation.case import Case, load_case
from turnout.simulation.run import Runner, build_simulation

KP = Material(normal="kik-piotrowski")


def _contacts(
    wheel: Profile, rail: Profile, shift_m: float | None = None
) -> tuple[SlicedContact, SlicedContact]:
    pairs = [(0.0, rail)]
    if shift_m is not None:  # a second slice 1 m on: the same rail lowered by shift_m
        lowered = Profile(rail.y, rail.z + shift_m, rail.name + " lowered", rail.kind)
        pairs.append((1.0, lowered))
    slices = RailSlices.from_pairs(pairs, "rail")
    return SlicedContact(wheel, slices), SlicedContact(wheel, slices, material=KP)


def _state(contact: SlicedContact, approach: float, y: float = 0.0, x: float = 0.0) -> np.ndarray:
    """A wheelset state whose right wheel overlaps the table's tread candidate by ``approach``."""
    ws = np.zeros(N_WS)
    ws[WS_OMEGA] = 30.0 / 0.46
    ws[WS_Y] = y
    layout = contact.layout
    dy, dz0, phi = local_pose(1, y, 0.0, 0.0, layout.wheel_offset, layout.nominal_radius,
                              contact.rail_offset)  # fmt: skip
    geo, _ = contact.geometry(x, dy, phi)
    ws[WS_Z] = geo[0, SEP] - dz0 + approach
    return ws


def test_step_patches_match_the_direct_kp(wheel_profile: Profile, rail_profile: Profile) -> None:
    # the step's window (every 4th sample, ±20 mm, the candidate's radius) against the direct
    # evaluation on the whole 0.05 mm separation: the merged S1002/UIC60 tread patch included
    hertz, kp = _contacts(wheel_profile, rail_profile)
    layout = kp.layout
    dy, _, phi = local_pose(1, 0.0, 0.0, 0.0, layout.wheel_offset, layout.nominal_radius,
                            kp.rail_offset)  # fmt: skip
    for approach in (10e-6, 20e-6, 40e-6, 60e-6):
        cand, total = kp.evaluate(1, 0.0, _state(kp, approach), speed=30.0)
        direct = kik_piotrowski_patch(kp.wheel, kp.sampled_rail(0), dy, phi, approach=approach)
        assert cand[0, C_N] == pytest.approx(direct.load, rel=3e-3)
        assert cand[0, C_B] == pytest.approx(direct.patches[0].b, rel=2e-2)
        assert cand[0, C_DELTA] == pytest.approx(approach, rel=1e-3)
        assert total[T_Q] == pytest.approx(cand[0, C_N], rel=2e-3)  # a tread: Q ≈ N
        # Hertz on the deepest valley's curvatures: narrower and softer (the second valley
        # 8 µm above the first is in the KP patch from ~15 µm on; measured b 5.6 against 8.2 mm
        # at 20 µm, N +7 … +21 %)
        cand_h, _ = hertz.evaluate(1, 0.0, _state(hertz, approach), speed=30.0)
        assert cand[0, C_B] > cand_h[0, C_B]
        assert cand[0, C_N] > 1.05 * cand_h[0, C_N]


def test_the_load_is_continuous_in_the_lateral_shift(
    wheel_profile: Profile, rail_profile: Profile
) -> None:
    # the fixed strided grid and a window that only follows the candidate: no jumps as the
    # wheelset moves across the tread (steps of 0.05 mm; Hertz's own variation as the bound)
    hertz, kp = _contacts(wheel_profile, rail_profile)
    ys = np.linspace(-3e-3, 3e-3, 121)
    for contact in (hertz, kp):
        ws0 = _state(contact, 40e-6)
        loads = []
        for y in ys:
            ws = ws0.copy()
            ws[WS_Y] = y
            loads.append(contact.evaluate(1, 0.0, ws, speed=30.0)[1][T_Q])
        steps = np.abs(np.diff(loads)) / np.mean(loads)
        if contact is hertz:
            bound = steps.max()
        else:
            assert steps.max() < max(3.0 * bound, 0.02)


def test_the_slice_blend_is_exact_for_a_lowered_rail(
    wheel_profile: Profile, rail_profile: Profile
) -> None:
    # between a slice and the same rail 0.1 mm lower, the separation is blended linearly: at
    # x = 0.3 m the rail is 0.03 mm lower everywhere, as one slice lowered by 0.03 mm
    _, blended = _contacts(wheel_profile, rail_profile, 1.0e-4)
    _, single = _contacts(wheel_profile, rail_profile, None)
    lowered = Profile(rail_profile.y, rail_profile.z + 3.0e-5, "lowered", "rail")
    shifted = SlicedContact(wheel_profile, RailSlices.from_pairs([(0.0, lowered)], "r"),
                            material=KP)  # fmt: skip
    ws = _state(single, 40e-6)
    ws[WS_Z] += 3.0e-5  # 40 µm into the lowered rail
    _, total_blend = blended.evaluate(1, 0.3, ws, speed=30.0)
    _, total_shift = shifted.evaluate(1, 0.0, ws, speed=30.0)
    assert total_blend[T_Q] > 1e4
    assert total_blend[T_Q] == pytest.approx(total_shift[T_Q], rel=1e-6)
    assert total_blend[T_Y] == pytest.approx(total_shift[T_Y], rel=1e-5, abs=1e-2)


def test_a_table_alone_refuses_the_kp_contact(contact: WheelRailContact) -> None:
    with pytest.raises(InputError, match="normal"):
        WheelRailContact(contact.table, contact.layout, contact.rail_offset, KP)
    with pytest.raises(InputError, match="normal"):
        Material(normal="winkler")


def test_the_case_key_selects_the_model(tmp_path) -> None:
    path = tmp_path / "c.toml"
    path.write_text('[contact]\nnormal = "kik-piotrowski"\n')
    assert load_case(path).normal == "kik-piotrowski"
    path.write_text('[contact]\nnormal = "kp"\n')
    with pytest.raises(InputError, match=r"contact\.normal"):
        load_case(path)


def test_a_coupled_kp_run_carries_the_weight() -> None:
    # plain line, 0.2 m at 160 km/h with modal: the static start carries each wheel's share
    # with the KP patches as with Hertz; the rails' mean load and its RMS agree with the Hertz
    # run (a stiffer merged tread patch changes the dynamic load little on smooth track)
    short = Case(model_set={"length": 40.0}, start_m=27.0, distance_m=0.2, every=5,
                 formulation="modal")  # fmt: skip
    results = {}
    for normal in ("hertz", "kik-piotrowski"):
        sim = build_simulation(replace(short, normal=normal))
        try:
            results[normal] = np.asarray(Runner(sim).run().Q)
        finally:
            sim.track.close()
    weight = 44_482 * 9.81
    for q in results.values():
        np.testing.assert_allclose(q[0], weight / 8, rtol=2e-4)
    # over 0.2 m the sleeper passing leaves the mean 0.5 % above the weight, the same for both
    total = {k: q.sum(axis=1).mean() for k, q in results.items()}
    assert total["kik-piotrowski"] == pytest.approx(total["hertz"], rel=1e-3)
    dq = results["kik-piotrowski"] - results["hertz"]
    assert math.sqrt(np.mean(dq**2)) < 0.02 * weight / 8


def test_kp_and_hertz_see_the_same_first_touch_on_the_nose(wheel_profile: Profile) -> None:
    # the 1:15's crossing nose, widening 10 mm between slices: the aligned blend of the two
    # slices' separations puts the KP's deepest point where the tables' blend puts the Hertz
    # candidate (heights blended at fixed η put it up to 326 µm off); sweep along the nose
    from turnout.contact.sc_slices import sc_slices
    from turnout.design.turnout import TurnoutDesign

    nose = RailSlices.from_pairs(sc_slices(TurnoutDesign())["crossing_rail"], "crossing_rail")
    hertz = SlicedContact(wheel_profile, nose)
    kp = SlicedContact(wheel_profile, nose, material=KP)
    for x in np.linspace(46.95, 47.55, 13):
        ws = _state(hertz, 50e-6, x=float(x))
        cand_h, _ = hertz.evaluate(1, float(x), ws, speed=44.4)
        cand_k, _ = kp.evaluate(1, float(x), ws, speed=44.4)
        assert 0.9 * 50e-6 < cand_h[0, C_DELTA] <= 50e-6  # normal: the vertical × cos γ
        assert cand_k[0, C_DELTA] == pytest.approx(cand_h[0, C_DELTA], abs=2e-6)
        assert cand_k[0, C_N] > 0.5 * cand_h[0, C_N]


@pytest.mark.parametrize("normal", ["hertz", "kik-piotrowski"])
def test_a_yawed_wheel_touches_the_section_at_its_lead(
    wheel_profile: Profile, rail_profile: Profile, normal: str
) -> None:
    # on a rail dropping 10 mm per metre, a wheelset yawed by 10 mrad touches 7.5 mm behind the
    # axle on the tread: the section there, 75 µm lower than under the axle (an exact check:
    # a vertical shift is blended exactly), against one slice lowered by the same amount
    drop = 0.01
    lowered = Profile(rail_profile.y, rail_profile.z + drop, "lowered", "rail")
    material = Material(normal=normal)
    ramp = SlicedContact(wheel_profile, RailSlices.from_pairs([(0.0, rail_profile),
                                                                 (1.0, lowered)], "ramp"),
                         material=material)  # fmt: skip
    ws = _state(ramp, 40e-6, x=0.5)
    ws[WS_PSI] = 0.01
    _, total = ramp.evaluate(1, 0.5, ws, speed=30.0)
    # the candidate's lead (Hertz reports it; a KP patch's own lead is its load centroid's)
    hertz = SlicedContact(wheel_profile, ramp.slices)
    lead = hertz.evaluate(1, 0.5, ws, speed=30.0)[0][0, C_X]
    assert lead == pytest.approx(-0.0075, rel=0.05)

    def single(shift: float) -> np.ndarray:
        profile = Profile(rail_profile.y, rail_profile.z + shift, "shifted", "rail")
        contact = SlicedContact(wheel_profile, RailSlices.from_pairs([(0.0, profile)], "one"),
                                material=material)  # fmt: skip
        return contact.evaluate(1, 0.0, ws, speed=30.0)[1]

    assert total[T_Q] == pytest.approx(single(drop * (0.5 + lead))[T_Q], rel=1e-4)
    # the section under the axle lies 75 µm lower: there the wheel would carry less
    assert single(0.5 * drop)[T_Q] < 0.5 * total[T_Q]
