"""Flange back on a check rail: the contact search sees the face it touches, and the normal
approach grows with the lateral overlap as the design geometry says."""

from __future__ import annotations

import math

import numpy as np
import pytest

from turnout.contact.geometry import GAMMA, SEP
from turnout.contact.profiles import FLANGE_BACK_LEAN, manchester_wheel, with_flange_back
from turnout.contact.sc_curves import rail_head
from turnout.contact.sc_slices import check_profile
from turnout.contact.sliced_contact import SlicedContact
from turnout.contact.slices import RailSlices
from turnout.design.sc_profiles import ScProfiles

PARAMS = ScProfiles()
HEAD = rail_head(0.036)


def _approach(contact: SlicedContact, dy: float) -> float:
    """Normal approach [m] of the flank candidate at lateral pose ``dy`` (≤ 0: apart)."""
    geo, _ = contact.geometry(0.0, dy)
    if not np.isfinite(geo[1, SEP]):
        return -math.inf
    return -float(geo[1, SEP]) * math.cos(float(geo[1, GAMMA]))


def test_flange_back_touches_the_working_corner_where_the_geometry_says():
    wheel = with_flange_back(manchester_wheel())
    original = manchester_wheel()
    # the added face rises from the profile's first point, leaning 1:10, to 30 mm above the tread
    assert wheel.y[0] == pytest.approx(original.y[0] - FLANGE_BACK_LEAN * (original.z[0] + 0.03))
    assert with_flange_back(wheel) is wheel  # already has one
    profile = check_profile(HEAD, "check", PARAMS)
    slices = RailSlices.from_pairs([(0.0, profile), (1.0, profile)], "check")
    contact = SlicedContact(wheel, slices, dy_range=(-0.02, 0.0))
    # the corner (radius r, centre at face − r, r below the top) has the face's 84° tangent at
    # (face − r (1 − sin θ), r (1 − cos θ)); the flange back is at that height there
    theta = math.atan(1.0 / FLANGE_BACK_LEAN)
    face = HEAD.gauge_point - PARAMS.check_flangeway
    r = PARAMS.check_corner_radius
    y_corner = face - r * (1.0 - math.sin(theta))
    z_corner = r * (1.0 - math.cos(theta))
    y_back = original.y[0] - FLANGE_BACK_LEAN * (original.z[0] - z_corner)
    dy_touch = y_corner - y_back  # wheel origin in the rail's axes at first touch
    dy = dy_touch + np.array([0.2e-3, 0.0, -0.1e-3, -0.2e-3, -0.3e-3])  # towards the check rail
    approach = np.array([_approach(contact, d) for d in dy])
    assert approach[0] < 0.0  # apart
    assert approach[1] == pytest.approx(0.0, abs=20e-6)
    # deeper by the lateral overlap times sin θ (the normal 6° from the horizontal)
    slope = np.diff(approach[1:]) / np.diff(-dy[1:])
    np.testing.assert_allclose(slope, math.sin(theta), rtol=0.1)
