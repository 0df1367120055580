"""FECoSimulation: placements, the static limit, the one-step lag and the stability limit."""

from __future__ import annotations

import gc
import os
import signal
import time

import numpy as np
import pytest

from turnout.analysis.static import static_deflection
from turnout.design import PlainLineDesign
from turnout.errors import InputError, TurnoutError
from turnout.fe.assembly import assemble
from turnout.fe.interpolation import rail_positions
from turnout.model import build_plain_line
from turnout.track import ContactPoints, FEDirect
from turnout.track.cosim import FECoSimulation
from turnout.track.cosim_study import (
    Wheel,
    critical_time_step,
    explicit_contact_time_step,
    growth_ratio,
    lag_study,
    observed_orders,
    run_staggered,
)

P = 1e5  # wheel load [N]


@pytest.fixture(scope="module")
def line():
    model = build_plain_line(PlainLineDesign(length=12.0))
    return model, assemble(model)


def moving_points(n: int, dt: float, speed: float = 20.0) -> ContactPoints:
    """Two wheels of an axle, one on each rail, moving from x = 4 m."""
    x = 4.0 + speed * n * dt
    return ContactPoints(("left_rail", "right_rail"), np.array([x, x]))


def drive(track, steps: int, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Moving, slightly varying constant load from static equilibrium; (u, v) histories."""
    forces = np.array([[0.0, P], [2e3, P]])
    track.static(moving_points(0, dt), forces)
    u, v = [], []
    for n in range(1, steps + 1):
        points = moving_points(n, dt)
        track.predict(points)
        track.advance(points, forces * (1.0 + 0.1 * np.sin(0.2 * n)))
        state = track.state(points)
        u.append(state.displacement)
        v.append(state.velocity)
    return np.array(u), np.array(v)


def test_contract_flags(line):
    model, matrices = line
    with FECoSimulation(model, 1e-4, placement="inline", matrices=matrices) as cosim:
        assert cosim.name == "cosim" and cosim.implicit is False
        with pytest.raises(NotImplementedError, match="explicitly"):
            cosim.compliance(ContactPoints.single("left_rail", 6.0))
    with pytest.raises(InputError, match="placement"):
        FECoSimulation(model, 1e-4, placement="thread", matrices=matrices)


def test_placements_identical_and_equal_to_fe_direct(line):
    model, matrices = line
    dt, steps = 1e-4, 80
    with FECoSimulation(model, dt, placement="process", matrices=matrices) as remote:
        u_process, v_process = drive(remote, steps, dt)
        # static, then one advance per step; an evaluate only where the wheels enter a new
        # element (within one the rail is re-read from the slot values of the last exchange)
        nodes = rail_positions(model, model.rail("left_rail"))
        path = [moving_points(n, dt).x[0] for n in range(1, steps + 1)]
        elements = np.unique(np.searchsorted(nodes, path, side="right"))
        assert elements.size == 2  # the test crosses one node
        assert remote.exchanges == 1 + steps + elements.size - 1
        # errors raised on the track side come back as the same exception type
        with pytest.raises(InputError, match="position on left_rail"):
            remote.state(ContactPoints.single("left_rail", 50.0))
        with pytest.raises(InputError, match="rail"):
            remote.state(ContactPoints.single("middle_rail", 5.0))
        remote.state(ContactPoints.single("left_rail", 5.0))  # still serving
    with FECoSimulation(model, dt, placement="inline", matrices=matrices) as local:
        u_inline, v_inline = drive(local, steps, dt)
    np.testing.assert_allclose(u_process, u_inline, rtol=0, atol=1e-12 * np.abs(u_inline).max())
    np.testing.assert_allclose(v_process, v_inline, rtol=0, atol=1e-12 * np.abs(v_inline).max())
    # the track side is FEDirect's integrator (one solve instead of one per contact dof)
    u_fe, v_fe = drive(FEDirect(model, dt, matrices=matrices), steps, dt)
    np.testing.assert_allclose(u_inline, u_fe, rtol=0, atol=1e-10 * np.abs(u_fe).max())
    np.testing.assert_allclose(v_inline, v_fe, rtol=0, atol=1e-10 * np.abs(v_fe).max())
    assert np.abs(u_inline[:, :, 1]).max() > 1e-3  # a real deflection under 100 kN


def test_static_and_slowly_moving_load_match_static_deflection(line):
    model, matrices = line
    dt, ramp, speed, x0 = 2e-4, 0.02, 0.5, 5.0
    cosim = FECoSimulation(model, dt, placement="inline", matrices=matrices)
    points = ContactPoints.single("right_rail", x0)
    cosim.static(points, np.array([[0.0, P]]))
    reference = static_deflection(model, matrices, "right_rail", x0, force_N=P).displacement_m
    assert cosim.predict(points)[0, 1] == pytest.approx(reference, rel=1e-9)
    assert np.all(cosim.state(points).velocity == 0.0)

    cosim = FECoSimulation(model, dt, placement="inline", matrices=matrices)  # from rest
    for n in range(1, 301):  # a smooth 20 ms ramp to P, then hold, moving at 0.5 m/s
        t = n * dt
        points = ContactPoints.single("right_rail", x0 + speed * t)
        load = P * 0.5 * (1.0 - np.cos(np.pi * min(t / ramp, 1.0)))
        cosim.advance(points, np.array([[0.0, load]]))
    assert cosim.time == pytest.approx(300 * dt)
    x = x0 + speed * cosim.time
    reference = static_deflection(model, matrices, "right_rail", x, force_N=P).displacement_m
    assert cosim.state(points).displacement[0, 1] == pytest.approx(reference, rel=0.02)


def test_lag_error_is_first_order(line):
    model, matrices = line
    dts = (1e-4, 5e-5, 2.5e-5)
    errors = lag_study(model, Wheel(), dts, 0.02, matrices)
    orders = observed_orders(np.array(dts), errors)
    assert np.all(np.diff(errors) < 0.0)
    assert np.all((orders > 0.7) & (orders < 1.4)), (errors, orders)
    assert 0.005 < errors[-1] < 0.05  # a few per cent of the dynamic force at 25 µs


def test_stability_limit(line):
    model, matrices = line
    wheel = Wheel(contact_stiffness_N_per_m=3e8, mass_kg=500.0)
    dt_crit, f_crit = critical_time_step(model, wheel, matrices=matrices, frequencies=800)
    assert 3e-4 < dt_crit < 6e-4 and 300.0 < f_crit < 600.0  # 0.45 ms at 440 Hz
    # the CFL-like 2/ω_c of an explicit contact spring is not conservative here
    naive, m_eff = explicit_contact_time_step(model, wheel, matrices)
    assert naive > 1.5 * dt_crit and 0.0 < m_eff < wheel.mass_kg
    ratios = {}
    for factor in (0.9, 1.1):
        with FECoSimulation(model, factor * dt_crit, placement="inline", matrices=matrices) as c:
            run = run_staggered(c, wheel, 800)
        ratios[factor] = growth_ratio(run, wheel.load_N)
        if factor < 1.0:
            assert np.abs(run.force_N - P).max() <= 1.01 * np.abs(run.force_N[:20] - P).max()
    assert ratios[0.9] < 0.5 and ratios[1.1] > 100.0, ratios


def test_crashed_worker_raises_instead_of_hanging(line):
    model, matrices = line
    cosim = FECoSimulation(model, 1e-4, matrices=matrices, timeout_s=30.0)
    points = ContactPoints.single("left_rail", 6.0)
    cosim.static(points, np.array([[0.0, P]]))
    os.kill(cosim.channel.process.pid, signal.SIGKILL)
    start = time.monotonic()
    with pytest.raises(TurnoutError, match="died"):
        cosim.advance(points, np.array([[0.0, P]]))
    assert time.monotonic() - start < 5.0
    with pytest.raises(TurnoutError, match="died"):
        cosim.advance(points, np.array([[0.0, P]]))
    cosim.close()


def test_hung_worker_times_out(line):
    model, matrices = line
    cosim = FECoSimulation(model, 1e-4, matrices=matrices, timeout_s=0.5)
    pid = cosim.channel.process.pid
    os.kill(pid, signal.SIGSTOP)
    start = time.monotonic()
    with pytest.raises(TurnoutError, match="no reply"):
        cosim.state(ContactPoints.single("left_rail", 6.0))
    assert time.monotonic() - start < 5.0
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)  # killed and reaped


def test_worker_shuts_down_cleanly(line):
    model, matrices = line
    points = ContactPoints.single("left_rail", 6.0)
    with FECoSimulation(model, 1e-4, matrices=matrices) as cosim:
        pid = cosim.channel.process.pid
        cosim.static(points, np.array([[0.0, P]]))
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)
    with pytest.raises(TurnoutError, match="closed"):
        cosim.advance(points, np.array([[0.0, P]]))
    cosim.close()  # idempotent

    cosim = FECoSimulation(model, 1e-4, matrices=matrices)
    pid = cosim.channel.process.pid
    del cosim
    gc.collect()
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)


def test_a_daemonic_process_is_told_how_to_run_the_track(line, monkeypatch):
    """A stock Dask worker (daemonic under its nanny) may not start the track's process: one
    line with the fix instead of multiprocessing's bare AssertionError."""
    import multiprocessing

    model, matrices = line
    monkeypatch.setitem(multiprocessing.current_process()._config, "daemon", True)
    with pytest.raises(InputError, match=r"placement.*DASK_DISTRIBUTED__WORKER__DAEMON=False"):
        FECoSimulation(model, 1e-5, matrices=matrices)
    with FECoSimulation(model, 1e-5, matrices=matrices, placement="inline") as inline:
        assert inline.placement == "inline"  # the fix it names works there
