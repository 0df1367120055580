"""The crossing transfer on the through route at 160 km/h: the right wheel rolls from the wing
rail onto the nose with P1- and P2-type peaks; the left wheel runs on its stock rail."""

from __future__ import annotations

import numpy as np
import pytest

from turnout.contact.sc_curves import nose_curves
from turnout.design.sc_profiles import ScProfiles
from turnout.design.turnout import TurnoutDesign
from turnout.report.peaks import crossing_peaks
from turnout.results.simulation import simulation_dataset
from turnout.simulation.case import Case
from turnout.simulation.run import Runner, build_simulation

STATIC_WHEEL_LOAD_N = 44_482 * 9.81 / 8
TIP = nose_curves(TurnoutDesign(), ScProfiles()).x_tip
# the leading axle from 45 m to 48.5 m: over the throat's kink onto the wing rail and the nose;
# the trailing axles stay on the closure rails
CASE = Case(model="turnout", model_set={}, formulation="fe", start_m=45.0, distance_m=3.5, every=2)


@pytest.fixture(scope="module")
def run():
    sim = build_simulation(CASE)
    record = Runner(sim).run()
    return simulation_dataset(record, CASE, sim.vehicle.axle_offsets)


def _body_q(ds, wheel: str, name: str) -> np.ndarray:
    import json

    names = json.loads(ds.attrs["rail_bodies"])
    body = ds["body"].sel(wheel=wheel).values
    q = ds["Q_body"].sel(wheel=wheel).values
    return np.where(body == names.index(name), q, 0.0).sum(axis=1)


def test_right_wheel_moves_from_wing_rail_to_nose(run):
    x = run["wheel_x"].sel(wheel="axle1_right").values
    Q = run["Q"].sel(wheel="axle1_right").values
    wing = _body_q(run, "axle1_right", "through_wing_rail")
    nose = _body_q(run, "axle1_right", "crossing_rail")
    np.testing.assert_allclose(wing + nose, np.where(x > 46.05, Q, wing + nose), atol=1e-6)
    assert np.all(nose[x < TIP] == 0.0)  # no running surface before the tip
    share = nose / np.maximum(Q, 1.0)
    # the wing rail still carries at the chamfer's end, the nose carries alone 0.3 m on
    assert share[(x > TIP) & (x < TIP + 0.04)].max() < 0.05
    assert share[(x > TIP + 0.3) & (Q > 1e3)].min() > 0.99
    shared = (wing > 0.1 * STATIC_WHEEL_LOAD_N) & (nose > 0.1 * STATIC_WHEEL_LOAD_N)
    assert np.any(shared) and TIP < x[shared].min() < TIP + 0.25


def test_crossing_impact_has_p1_and_p2_peaks(run):
    peaks = crossing_peaks(run, "axle1_right", nose_tip_x_m=TIP, window_m=(-0.5, 1.5))
    # an impact behind the tip: P1 (unfiltered) above P2 (below 100 Hz), both well above static
    assert TIP < peaks["P1_x_m"] < TIP + 0.6
    assert peaks["P1_N"] > peaks["P2_N"] > 1.3 * STATIC_WHEEL_LOAD_N
    assert peaks["P1_N"] < 8.0 * STATIC_WHEEL_LOAD_N  # a nominal crossing: no free fall


def test_left_wheel_runs_on_the_stock_rail_and_weight_is_carried(run):
    Q = run["Q"].values
    left = run["Q"].sel(wheel="axle1_left").values
    assert np.all(_body_q(run, "axle1_left", "straight_stock_rail") == left)
    assert np.all(_body_q(run, "axle1_left", "through_check_rail") == 0.0)  # flangeway clear
    # the right wheel's impact rolls the wheelset: the left wheel's load swings about static
    assert left.mean() == pytest.approx(STATIC_WHEEL_LOAD_N, rel=0.05)
    # the rails carry the vehicle's weight on average over the run (vertical momentum)
    assert Q.sum(axis=1).mean() == pytest.approx(44_482 * 9.81, rel=0.02)


def test_each_body_within_reach_has_its_displacement_touched_or_not(run):
    from turnout.results.body_displacement import displacement_per_body

    wheel = "axle1_right"
    x = run["wheel_x"].sel(wheel=wheel).values
    vertical = displacement_per_body(run, wheel, "z")
    wing, nose = vertical["through_wing_rail"], vertical["crossing_rail"]
    # the nose is within reach from its tip: its displacement there, before the wheel loads
    # it, is what the wing rail's load presses it down through the sleepers (fe: ~0.3 mm)
    assert np.isnan(nose[x < TIP - 0.01]).all() and np.isfinite(nose[x > TIP + 0.01]).all()
    unloaded = (x > TIP + 0.005) & (x < TIP + 0.03) & (_body_q(run, wheel, "crossing_rail") == 0)
    assert unloaded.any() and (nose[unloaded] > 0.1e-3).all()
    assert (nose[unloaded] < wing[unloaded]).all()
    # the body carrying the wheel is the one under it in rail_displacement
    u = run["rail_displacement"].sel(wheel=wheel, direction="z").values
    on_nose = _body_q(run, wheel, "crossing_rail") > 0.9 * run["Q"].sel(wheel=wheel).values
    np.testing.assert_allclose(nose[on_nose], u[on_nose], rtol=1e-12)
    lateral = displacement_per_body(run, wheel, "y")["crossing_rail"]
    y = run["rail_displacement"].sel(wheel=wheel, direction="y").values
    np.testing.assert_allclose(lateral[on_nose], y[on_nose], rtol=1e-12)  # right: + outwards
