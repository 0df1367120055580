"""The coupled run on the turnout: each wheel on up to two rail bodies with their real sections."""

from __future__ import annotations

import numpy as np
import pytest

from turnout.results.simulation import simulation_dataset
from turnout.simulation.case import Case
from turnout.simulation.run import Runner, build_simulation

STATIC_WHEEL_LOAD_N = 44_482 * 9.81 / 8
# through route, 160 km/h: the leading right wheel hands over from the curved stock rail to the
# rising straight switch rail near x = 7.0 … 7.4 m (sc_profiles' switch rail top reaches the
# wheel there); the 25 m front extension keeps the trailing axle (−21.56 m) on the model
CASE = Case(model="turnout", model_set={}, formulation="fe", start_m=6.8, distance_m=1.4, every=20)


@pytest.fixture(scope="module")
def run():
    sim = build_simulation(CASE)
    return sim, Runner(sim).run()


def test_static_start_carries_the_weight_on_every_wheel(run):
    _, record = run
    np.testing.assert_allclose(record.Q[0], STATIC_WHEEL_LOAD_N, rtol=2e-4)
    np.testing.assert_allclose(np.asarray(record.pair_Q[0]).sum(axis=1), record.Q[0], rtol=1e-12)


def test_right_wheel_hands_over_from_stock_rail_to_switch_rail(run):
    _, record = run
    x = np.asarray(record.x_front_m)
    bodies = record.pair_rails[-1][2:4]  # axle 1 right: the stock rail keeps the front's slot
    assert bodies == ("curved_stock_rail", "straight_switch_rail")
    pair_q = np.asarray(record.pair_Q)[:, 1, ::-1]  # (switch rail, stock rail)
    both = (pair_q > 0.1 * STATIC_WHEEL_LOAD_N).all(axis=1)
    assert both.any()  # shared between the two bodies somewhere
    share = pair_q[:, 0] / pair_q.sum(axis=1)
    assert share[x < 6.9].max() < 0.05  # on the stock rail first
    assert share[x > 7.6].min() > 0.95  # on the switch rail once it has risen
    assert np.corrcoef(x, share)[0, 1] > 0.7
    window = (x > 6.95) & (x < 7.5)
    assert np.all(np.diff(share[window]) > -0.05)  # grows across the handover


def test_total_wheel_load_stays_near_static(run):
    _, record = run
    Q = np.asarray(record.Q)
    # the handover (a drop of the wheel by some 0.4 mm onto the switch rail) peaks at +18 %
    assert np.abs(Q - STATIC_WHEEL_LOAD_N).max() < 0.2 * STATIC_WHEEL_LOAD_N
    assert np.abs(Q.mean(axis=0) - STATIC_WHEEL_LOAD_N).max() < 0.05 * STATIC_WHEEL_LOAD_N
    assert Q.sum(axis=1).mean() == pytest.approx(44_482 * 9.81, rel=0.01)


def test_left_wheels_touch_one_body(run):
    sim, record = run
    pair_q = np.asarray(record.pair_Q)
    assert np.all(pair_q[:, 0::2, 1] == 0.0)
    assert all(rails[2 * w + 1] == "" for rails in record.pair_rails for w in range(0, 8, 2))
    ds = simulation_dataset(record, CASE, sim.vehicle.axle_offsets)
    assert ds["Q_body"].dims == ("time", "wheel", "body_slot")
    np.testing.assert_allclose(ds["Q_body"].sum("body_slot"), ds["Q"], rtol=1e-12)


@pytest.mark.parametrize("formulation", ["fe", "corunning"])
def test_static_start_shares_a_wheel_between_two_bodies(formulation):
    """At x = 7.1 m the right wheel rests on both the stock and the switch rail; seated on the
    static track, its Q over both equals its static load (corunning's independent chains leave
    the switch rail undeflected by the stock rail's load, so its split differs from fe's)."""
    from dataclasses import replace

    from turnout.contact.wheel_rail import T_Q

    sim = build_simulation(
        replace(CASE.with_formulation(formulation), start_m=7.1, distance_m=0.01)
    )
    runner = Runner(sim)
    runner.start()
    pair_q = runner.loop.state.total[:, T_Q].reshape(8, 2)
    assert (pair_q[1] > 0.1 * STATIC_WHEEL_LOAD_N).all()
    np.testing.assert_allclose(pair_q.sum(axis=1), STATIC_WHEEL_LOAD_N, rtol=1e-3)
