"""CoRunning: tuning against the FE model, time integration against its own references.

References: the FE model's static stiffness (static analysis) and direct receptance, the static
deflection line under a slowly moving load, and the co-running chains' own closed-form
receptance for a standing harmonic load. The lumped chains have no pinned-pinned resonance, so
the receptance bounds are for the whole 20 Hz – 1 kHz band as fitted (the resonance, ~1.2 kHz,
lies above it and only its skirt enters).
"""

from __future__ import annotations

import numpy as np
import pytest

from turnout.analysis.receptance import receptance
from turnout.analysis.static import static_deflection, stiffness_along
from turnout.design import PlainLineDesign
from turnout.errors import InputError
from turnout.fe.assembly import assemble
from turnout.fe.interpolation import point_map
from turnout.model import build_plain_line, build_turnout
from turnout.track import ContactPoints
from turnout.track.corunning import CoRunning
from turnout.track.corunning_fe import point_receptances, stack
from turnout.track.corunning_model import (
    MB,
    MR,
    MS,
    PARAMETERS,
    log_receptance_gradient,
    receptance_of,
    static_stiffness,
)
from turnout.track.corunning_tuning import TuningTable, tune_corunning
from turnout.track.integrators import GeneralizedAlpha

RAIL = "left_rail"
POSITIONS = np.round(np.arange(9.0, 15.0001, 0.15), 6)  # pads at 0.3 + 0.6 k, mid-spans, quarters
LOAD = np.array([[2.0e4, 1.0e5]])  # 20 kN lateral, 100 kN vertical


@pytest.fixture(scope="module")
def line():
    model = build_plain_line(PlainLineDesign(length=24.0))
    return model, assemble(model)


@pytest.fixture(scope="module")
def table(line) -> TuningTable:
    model, matrices = line
    return tune_corunning(model, rails=[RAIL], positions=POSITIONS, matrices=matrices)


def test_point_receptances_equal_the_direct_analyses(line):
    model, matrices = line
    x = np.array([3.3, 11.7, 12.0, 12.05])
    f = np.array([20.0, 230.0, 1000.0])
    maps = stack([point_map(model, RAIL, x, d) for d in "yz"])
    k, h = point_receptances(matrices, maps, f)
    points = [point_map(model, RAIL, xi, d) for d in "yz" for xi in x]
    direct = receptance(matrices, points, f).values
    np.testing.assert_allclose(h, np.array([direct[:, i, i] for i in range(8)]), rtol=1e-10)
    static = [
        stiffness_along(model, matrices, RAIL, x, direction=d).stiffness_N_per_m for d in "yz"
    ]
    np.testing.assert_allclose(k, np.concatenate(static), rtol=1e-10)


def test_gradient_of_the_closed_form_receptance():
    p = np.array([20.0, 4e8, 1.5e5, 65.0, 3e8, 1e5, 900.0, 1e8, 8e5])
    omega = 2 * np.pi * np.array([30.0, 300.0, 900.0])
    ln_h, gradient = log_receptance_gradient(p, omega)
    np.testing.assert_allclose(ln_h, np.log(receptance_of(p, omega)))
    for i in range(len(PARAMETERS)):
        step = 1e-6 * p[i]
        up, down = p.copy(), p.copy()
        up[i] += step
        down[i] -= step
        numeric = (np.log(receptance_of(up, omega)) - np.log(receptance_of(down, omega))) / (
            2 * step
        )
        np.testing.assert_allclose(gradient[:, i] * p[i], numeric * p[i], rtol=1e-5, atol=1e-9)


def test_static_stiffness_equals_the_fe_stiffness(line, table):
    model, matrices = line
    for j, d in enumerate("yz"):
        fe = stiffness_along(model, matrices, RAIL, POSITIONS, direction=d).stiffness_N_per_m
        # the bound is 0.5 %; by construction it is exact at the tuning positions ...
        np.testing.assert_allclose(table.static_stiffness(RAIL, POSITIONS)[:, j], fe, rtol=1e-10)
        # ... and the linear interpolation stays within 0.5 % between them
        between = 0.5 * (POSITIONS[:-1] + POSITIONS[1:])
        fe = stiffness_along(model, matrices, RAIL, between, direction=d).stiffness_N_per_m
        np.testing.assert_allclose(table.static_stiffness(RAIL, between)[:, j], fe, rtol=5e-3)


def test_tuned_receptance_agrees_with_the_fe_receptance_to_1_khz(line, table):
    model, matrices = line
    error = table.error_along(RAIL)
    assert error.band_hz == pytest.approx((20.0, 1000.0))
    # measured: lateral 0.7-1.05 dB and 6-9°, vertical 0.3-0.36 dB and 2.0-2.4°
    assert error.amplitude_rms_db[:, 0].max() < 1.5
    assert error.phase_rms_deg[:, 0].max() < 12.0
    assert error.amplitude_rms_db[:, 1].max() < 0.6
    assert error.phase_rms_deg[:, 1].max() < 4.0
    assert np.abs(error.static_stiffness_error).max() < 1e-10
    # independently of the stored targets: a fresh direct FE solve, on and between sleepers
    f = np.geomspace(20.0, 1000.0, 25)
    x = np.array([11.7, 12.0, 12.15])
    for j, d in enumerate("yz"):
        fe = receptance(matrices, [point_map(model, RAIL, xi, d) for xi in x], f).values
        ratio = table.receptance(RAIL, x, f)[:, j] / np.array([fe[:, i, i] for i in range(3)])
        rms_db = np.sqrt(np.mean((20 * np.log10(np.abs(ratio))) ** 2, axis=-1))
        assert rms_db.max() < 2.0, d


def test_masses_are_bounded_below_by_a_length_of_rail(table):
    p = table.rail(RAIL).parameters
    floor = 0.25 * 60.0  # 0.25 m of 60E1
    assert p[..., [MR, MS, MB]].min() >= floor * (1 - 1e-9)


def run_moving_load(track: CoRunning, x0: float, speed: float, steps: int, record: int):
    points = ContactPoints.single(RAIL, x0)
    track.static(points, LOAD)
    xs, us = [], []
    for i in range(1, steps + 1):
        points = ContactPoints.single(RAIL, x0 + speed * track.dt * i)
        u_free = track.predict(points)
        G = track.compliance(points)
        track.advance(points, LOAD)
        if i % record == 0:
            u = track.state(points).displacement
            np.testing.assert_allclose(u.ravel(), u_free.ravel() + G @ LOAD.ravel(), rtol=1e-12)
            xs.append(float(points.x[0]))
            us.append(u[0])
    return np.array(xs), np.array(us)


def test_slow_moving_load_follows_the_static_deflection_line(line, table):
    model, matrices = line
    track = CoRunning.from_table(table, dt=1e-4)
    # 2 m/s over two sleeper spans: quasi-static (the chains' lowest modes are 15-300 Hz)
    xs, us = run_moving_load(track, 10.05, 2.0, 6000, 500)
    for j, d in enumerate("yz"):
        static = [
            static_deflection(model, matrices, RAIL, x, direction=d, force_N=LOAD[0, j]) for x in xs
        ]
        reference = np.array([s.displacement_m for s in static])
        np.testing.assert_allclose(us[:, j], reference, rtol=0.05)  # the bound
        np.testing.assert_allclose(us[:, j], reference, rtol=0.01)  # measured: ≤ 0.35 %


@pytest.mark.parametrize("scheme", [GeneralizedAlpha.newmark(), GeneralizedAlpha.hht(0.05)])
def test_standing_harmonic_load_reproduces_the_own_receptance(table, scheme):
    frequencies = np.array([50.0, 200.0, 500.0])
    points = ContactPoints((RAIL,) * 3, np.full(3, 12.0))  # one chain per frequency
    dt, duration, tail = 2e-5, 0.15, 0.04  # the slowest transient decays as e^(-127 t)
    track = CoRunning.from_table(table, dt=dt, scheme=scheme)
    track.static(points, np.zeros((3, 2)))
    amplitude = np.array([1e3, 1e4])
    steps = round(duration / dt)
    times, displacements = [], []
    for i in range(1, steps + 1):
        t = i * dt
        forces = np.sin(2 * np.pi * frequencies * t)[:, None] * amplitude
        track.predict(points)
        track.advance(points, forces)
        if t > duration - tail:
            times.append(t)
            displacements.append(track.state(points).displacement)
    t = np.array(times)
    u = np.array(displacements)
    own = track.receptance(points, frequencies)
    for q, f in enumerate(frequencies):
        # F sin ωt → u = Re H sin ωt + Im H cos ωt (per unit force)
        basis = np.column_stack([np.sin(2 * np.pi * f * t), np.cos(2 * np.pi * f * t)])
        for j in range(2):
            (a, b), *_ = np.linalg.lstsq(basis, u[:, q, j] / amplitude[j], rcond=None)
            assert abs((a + 1j * b) / own[q, j, q] - 1) < 0.01, (f, j)


def test_static_start_is_an_equilibrium_and_channels_balance(table):
    points = ContactPoints((RAIL, RAIL), np.array([11.0, 12.3]))
    forces = np.array([[1e4, 8e4], [-5e3, 1.2e5]])
    for scheme in (GeneralizedAlpha.newmark(), GeneralizedAlpha.from_spectral_radius(0.8)):
        track = CoRunning.from_table(table, dt=1e-5, scheme=scheme)
        track.static(points, forces)
        before = track.state(points).displacement
        for _ in range(50):
            track.advance(points, forces)
        np.testing.assert_allclose(track.state(points).displacement, before, rtol=1e-10)
        channels = track.channels()
        for name in ("sleeper_force", "ballast_force", "ground_force"):
            np.testing.assert_allclose(channels[name], forces, rtol=1e-8)
        stiffness = static_stiffness(table.parameters_at(points.rails, points.x))
        np.testing.assert_allclose(before, forces / stiffness, rtol=1e-12)
    assert track.n_dofs == 12
    compliance = track.compliance(points)
    assert compliance.shape == (4, 4)
    assert np.count_nonzero(compliance - np.diag(np.diag(compliance))) == 0


@pytest.fixture(scope="module")
def turnout_table():
    model = build_turnout()
    x = np.array([48.0, 48.6, 49.2, 49.8, 50.4])  # sleepers of the crossing panel
    return model, tune_corunning(model, rails=["crossing_rail", "straight_stock_rail"], positions=x)


def test_parameters_vary_continuously_along_the_crossing_rail(turnout_table):
    _, table = turnout_table
    tuning = table.rail("crossing_rail")
    x = np.linspace(tuning.position_m[0], tuning.position_m[-1], 481)
    p = table.parameters_at(["crossing_rail"] * x.size, x)
    np.testing.assert_allclose(p[::120], tuning.parameters, rtol=1e-12)
    # continuous: no step larger than the steepest slope between tuning positions allows
    slope = np.abs(np.diff(tuning.parameters, axis=0)).max(axis=0) / np.diff(tuning.position_m)[0]
    assert np.all(np.abs(np.diff(p, axis=0)) <= slope * (x[1] - x[0]) * (1 + 1e-6))
    # and the masses do change along the rail (Simpack could only switch them between zones;
    # the rail mass itself may sit on its lower bound, a quarter metre of the crossing)
    masses = tuning.parameters[:, 1, [MS, MB]]
    assert np.all(masses.max(axis=0) > 1.1 * masses.min(axis=0))
    assert tuning.parameters[..., MR].min() >= 0.25 * 180.0 * (1 - 1e-9)
    # a load travelling along the crossing rail carries its chain through the changing masses
    track = CoRunning.from_table(table, dt=1e-4)
    track.static(ContactPoints.single("crossing_rail", 48.0), LOAD)
    for i in range(1, 201):
        points = ContactPoints.single("crossing_rail", 48.0 + 0.01 * i)
        track.advance(points, LOAD)
    expected = LOAD / table.static_stiffness("crossing_rail", [50.0])
    np.testing.assert_allclose(track.state(points).displacement, expected, rtol=0.05)


def test_a_point_keeps_its_chain_when_its_rail_body_changes(turnout_table):
    _, table = turnout_table
    track = CoRunning.from_table(table, dt=1e-4)
    track.static(ContactPoints.single("straight_stock_rail", 49.2), LOAD)
    on_stock = track.state(ContactPoints.single("straight_stock_rail", 49.2)).displacement
    crossing = ContactPoints.single("crossing_rail", 49.2)
    for _ in range(1000):  # 0.1 s: the chain settles on the stiffer rail's parameters
        track.advance(crossing, LOAD)
    settled = track.state(crossing).displacement
    expected = LOAD / table.static_stiffness("crossing_rail", [49.2])
    np.testing.assert_allclose(settled, expected, rtol=1e-4)
    assert np.all(settled < on_stock)


def test_crossing_rail_is_stiffer_than_the_stock_rail(turnout_table):
    model, table = turnout_table
    x = table.rail("crossing_rail").position_m
    crossing = table.static_stiffness("crossing_rail", x)[:, 1]
    stock = table.static_stiffness("straight_stock_rail", x)[:, 1]
    assert np.all(crossing > 1.2 * stock)
    # what the table reports is the FE model's own stiffness there
    fe = stiffness_along(model, assemble(model), "crossing_rail", x).stiffness_N_per_m
    np.testing.assert_allclose(crossing, fe, rtol=5e-3)
    errors = table.error_along("crossing_rail")
    assert errors.position_m.shape == (5,) and np.all(np.isfinite(errors.amplitude_rms_db))


def test_table_round_trips_through_a_file(table, tmp_path):
    path = table.save(tmp_path / "corunning.npz")
    loaded = TuningTable.load(path)
    assert list(loaded.rails) == [RAIL] and loaded.model_name == table.model_name
    np.testing.assert_array_equal(loaded.rail(RAIL).parameters, table.rail(RAIL).parameters)
    np.testing.assert_array_equal(loaded.frequency_hz, table.frequency_hz)
    np.testing.assert_array_equal(
        loaded.error_along(RAIL).amplitude_rms_db, table.error_along(RAIL).amplitude_rms_db
    )
    assert loaded.options == table.options
    track = CoRunning(None, 1e-5, table=path)
    points = ContactPoints.single(RAIL, 12.0)
    np.testing.assert_array_equal(track.parameters(points), table.parameters_at([RAIL], [12.0]))


def test_bad_input_is_named(line, table):
    model, matrices = line
    with pytest.raises(InputError, match="no_such_rail"):
        tune_corunning(model, rails=["no_such_rail"], matrices=matrices)
    with pytest.raises(InputError, match="position on left_rail"):
        tune_corunning(model, rails=[RAIL], positions=[12.0, 99.0], matrices=matrices)
    track = CoRunning.from_table(table)
    with pytest.raises(InputError, match="right_rail"):  # not tuned
        track.static(ContactPoints.single("right_rail", 12.0), LOAD)
    with pytest.raises(InputError, match=r"position on left_rail.*tuned range"):
        track.static(ContactPoints.single(RAIL, 16.0), LOAD)
    track.static(ContactPoints.single(RAIL, 12.0), LOAD)
    two = ContactPoints((RAIL, RAIL), np.array([12.0, 13.0]))
    with pytest.raises(InputError, match="number of contact points"):
        track.predict(two)
    with pytest.raises(InputError, match="forces"):
        track.advance(ContactPoints.single(RAIL, 12.0), np.zeros(2))
    with pytest.raises(InputError, match="model"):
        CoRunning(None)
    with pytest.raises(InputError, match="tuned to model 'turnout'"):
        CoRunning(build_turnout(), table=table)
    with pytest.raises(InputError, match="dt"):
        CoRunning.from_table(table, dt=0.0)


def test_cached_tuning_reads_back_the_same_table(line, table, tmp_path):
    from turnout.track.corunning_tuning import cached_tuning

    model, matrices = line
    first = cached_tuning(
        model, rails=[RAIL], positions=POSITIONS, matrices=matrices, cache_dir=tmp_path
    )
    assert len(list(tmp_path.glob("corunning-*.entry"))) == 1
    np.testing.assert_array_equal(first.rail(RAIL).parameters, table.rail(RAIL).parameters)
    again = cached_tuning(
        model, rails=[RAIL], positions=POSITIONS, matrices=matrices, cache_dir=tmp_path
    )
    np.testing.assert_array_equal(again.rail(RAIL).parameters, first.rail(RAIL).parameters)
    assert again.options == first.options  # read back (the tuning time recorded once)
    # other positions or options are another table
    cached_tuning(
        model, rails=[RAIL], positions=POSITIONS[:3], matrices=matrices, cache_dir=tmp_path
    )
    cached_tuning(
        model, rails=[RAIL], positions=POSITIONS, matrices=matrices, cache_dir=tmp_path,
        fmax_hz=800.0,
    )  # fmt: skip
    assert len(list(tmp_path.glob("corunning-*.entry"))) == 3
