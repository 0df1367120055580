"""The coupled vehicle–contact–track loop against independent results on plain line."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from turnout.simulation.case import Case
from turnout.simulation.run import Runner, build_simulation

STATIC_WHEEL_LOAD_N = 44_482 * 9.81 / 8  # the vehicle's weight on 8 wheels (54.55 kN)
SHORT = Case(model_set={"length": 40.0}, start_m=27.0, distance_m=0.4, every=5)
OPTIONS = {"modal-complex": {"coupling_hz": 500.0}}


def _run(case: Case):
    sim = build_simulation(case)
    try:
        return Runner(sim).run()
    finally:
        sim.track.close()


@pytest.fixture(scope="module")
def runs():
    """0.4 m at 160 km/h on a 40 m plain line with every formulation, from static equilibrium."""
    out = {}
    for name in ("fe", "cosim", "modal", "modal-complex", "corunning"):
        out[name] = _run(replace(SHORT, formulation=name, options=OPTIONS.get(name, {})))
    out["corunning-chains"] = _run(
        replace(SHORT, formulation="corunning", options={"variant": "chains"})
    )
    return out


@pytest.mark.parametrize("name", ["fe", "cosim", "modal", "modal-complex", "corunning"])
def test_static_start_carries_the_weight_on_every_wheel(runs, name):
    Q0 = np.asarray(runs[name].Q[0])
    np.testing.assert_allclose(Q0, STATIC_WHEEL_LOAD_N, rtol=2e-4)
    assert Q0.sum() == pytest.approx(44_482 * 9.81, rel=2e-4)
    # no settling transient: the first 50 steps stay within the sleeper-passing variation
    early = np.asarray(runs[name].Q[:11])
    assert np.abs(early - STATIC_WHEEL_LOAD_N).max() < 0.04 * STATIC_WHEEL_LOAD_N


def test_the_whole_weight_stays_on_the_rails(runs):
    """Vertical momentum: over a run the mean total wheel load equals the weight."""
    total = np.asarray(runs["fe"].Q).sum(axis=1)
    assert total.mean() == pytest.approx(44_482 * 9.81, rel=5e-3)


@pytest.mark.parametrize(
    ("name", "q_tolerance", "u_tolerance"),
    [("cosim", 0.002, 0.002), ("modal", 0.02, 0.03), ("modal-complex", 0.02, 0.03),
     ("corunning", 0.03, 0.08)],
)  # fmt: skip
def test_formulations_agree_with_fe(runs, name, q_tolerance, u_tolerance):
    """Q and vertical rail displacement under the leading wheels, RMS relative to fe.

    The co-running chains are independent: they miss the deflection the other wheels cause
    through the sleepers and rails (~8 % of it under a wheel, docs/moving_loads.md), hence its
    wider displacement tolerance."""
    fe, other = runs["fe"], runs[name]
    q_fe, q = np.asarray(fe.Q)[:, :2], np.asarray(other.Q)[:, :2]
    u_fe, u = np.asarray(fe.rail_u)[:, :2, 1], np.asarray(other.rail_u)[:, :2, 1]
    assert np.sqrt(np.mean((q - q_fe) ** 2)) < q_tolerance * STATIC_WHEEL_LOAD_N
    assert np.sqrt(np.mean((u - u_fe) ** 2)) < u_tolerance * np.abs(u_fe).max()


def test_sleeper_passing_shows_in_the_wheel_load(runs):
    """At 160 km/h over 0.6 m sleeper spacing the load varies at 74 Hz by a few percent; the
    co-running chains, tuned at every rail node independently, reproduce most of that
    variation. (The shared-sleeper section, whose parameters are pulled towards their
    neighbour's along the track so that they do not jump between equally good fits, shows
    a tenth of it: 0.2 kN against fe's 3.4 kN here; README, co-running.)"""
    late = slice(len(runs["fe"].Q) // 3, None)  # past the start
    spread = {n: np.ptp(np.asarray(r.Q)[late, 0]) for n, r in runs.items()}
    assert 0.01 * STATIC_WHEEL_LOAD_N < spread["fe"] < 0.15 * STATIC_WHEEL_LOAD_N
    assert spread["corunning-chains"] == pytest.approx(spread["fe"], rel=0.5)


def test_steady_curving_balances_the_cant_deficiency():
    """760 m at 80 km/h with 50 mm cant: the rails' lateral forces on the wheelsets carry
    m (V² κ cos φ − g sin φ) of the whole vehicle once it runs in the full curve."""
    case = Case(
        formulation="corunning",
        options={"positions": np.arange(0.3, 249.0, 1.2)},  # tuned every 2 sleeper spans
        model_set={"length": 250.0},
        geometry={"tangent_length": 30.0, "transition_length": 20.0, "radius": 760.0,
                  "cant": 0.05},
        speed_kmh=80.0, dt_s=1e-4, start_m=28.0, distance_m=200.0, every=10,
    )  # fmt: skip
    record = _run(case)
    Y = np.asarray(record.Y)  # on the rails, + outwards
    sides = np.tile([-1.0, 1.0], 4)
    on_wheelsets = -(Y * sides).sum(axis=1)  # lateral force on the vehicle, + right (inwards)
    x = np.asarray(record.x_front_m)
    settled = x > x[-1] - 80.0  # the last 80 m (3.6 s), 100 m into the full curve
    V, R, phi = 80 / 3.6, 760.0, np.arcsin(0.05 / 1.5)
    expected = 44_482 * (V**2 / R * np.cos(phi) - 9.81 * np.sin(phi))
    assert on_wheelsets[settled].mean() == pytest.approx(expected, rel=0.03)


def test_dipped_joint_p2_converges_with_time_step_and_mesh_and_grows_with_speed():
    """P2 (the peak some ms after the joint) at dt 2e-5 and 1e-5 within 2 %, with 4 and 8 rail
    elements per sleeper span within 3 %, and higher at 160 than at 80 km/h (Jenkins: P2
    grows about linearly with the dip angle times V)."""
    base = Case(
        formulation="fe", model_set={"length": 45.0}, start_m=24.5, distance_m=4.5, every=1,
        irregularities=(
            __import__("turnout.simulation.case", fromlist=["Irregularity"]).Irregularity(
                kind="dipped-joint", position_m=27.0, length_m=1.0, depth_m=1.5e-3),),
    )  # fmt: skip
    peaks = {}
    for speed, dt, per_span in ((160.0, 2e-5, 4), (160.0, 1e-5, 4), (80.0, 2e-5, 4),
                                (160.0, 2e-5, 8)):  # fmt: skip
        mesh = {**base.model_set, "rail_elements_per_span": per_span}
        record = _run(replace(base, speed_kmh=speed, dt_s=dt, model_set=mesh))
        Q = np.asarray(record.Q)[:, 1]
        x = np.asarray(record.x_front_m)
        after = (x > 27.02) & (x < 27.6)  # beyond the P1 peak, before the exit ramp's end
        peaks[(speed, dt, per_span)] = Q[after].max()
    p2 = peaks[(160.0, 1e-5, 4)]
    assert peaks[(160.0, 2e-5, 4)] == pytest.approx(p2, rel=0.02)  # time step
    assert peaks[(160.0, 2e-5, 8)] == pytest.approx(peaks[(160.0, 2e-5, 4)], rel=0.03)  # mesh
    assert p2 > 1.4 * STATIC_WHEEL_LOAD_N
    assert peaks[(80.0, 2e-5, 4)] < p2 - 0.1 * STATIC_WHEEL_LOAD_N


def test_an_interrupted_run_keeps_what_it_computed(tmp_path):
    """Ctrl-C during a run (noticed between the compiled blocks of steps): the record holds
    every step done, flagged incomplete, and the netCDF written from it says so."""
    from turnout.results.netcdf import read_dataset, write_dataset
    from turnout.results.simulation import simulation_dataset

    case = replace(SHORT.with_formulation("corunning"), every=1)
    sim = build_simulation(case)

    def interrupt(done: int, total: int) -> None:
        if done >= 400:
            raise KeyboardInterrupt

    record = Runner(sim).run(interrupt)
    done = record.steps_done
    assert not record.complete and 400 <= done < case.n_steps
    assert len(record.Q) == done + 1  # the static start and every step done
    np.testing.assert_allclose(record.time_s[-1], done * case.dt_s, rtol=1e-12)
    path = write_dataset(simulation_dataset(record, case, sim.vehicle.axle_offsets),
                         tmp_path / "partial.nc")  # fmt: skip
    ds = read_dataset(path)
    assert ds.attrs["complete"] == 0 and ds.sizes["time"] == done + 1
    np.testing.assert_allclose(ds["Q"].isel(time=0), STATIC_WHEEL_LOAD_N, rtol=2e-4)
