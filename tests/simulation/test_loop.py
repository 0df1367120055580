"""The compiled coupled step: blocks entered from Python, the GIL released, the force solve's
tolerance, plain line as one rail body per wheel."""

from __future__ import annotations

import math

import numpy as np
import pytest

from turnout.contact.wheel_rail import T_RY, T_RZ
from turnout.simulation.case import Case
from turnout.simulation.engine import BLOCK_STEPS, _recording
from turnout.simulation.loop import TOLERANCE_N, run_steps
from turnout.simulation.run import Runner, build_simulation
from turnout.track.base import advance_kernel, predict_kernel

SHORT = Case(model_set={"length": 40.0}, start_m=27.0, distance_m=0.6, every=5)


def test_compiled_entry_points_release_the_gil():
    """Dask workers keep their heartbeat while a run steps (numba's nogil)."""
    for function in (run_steps, predict_kernel, advance_kernel):
        assert function.targetoptions.get("nogil") is True, function.py_func.__name__


def test_python_is_entered_once_per_block():
    calls = []
    case = SHORT.with_formulation("corunning")
    record = Runner(build_simulation(case)).run(lambda done, total: calls.append(done))
    assert record.complete and record.steps_done == case.n_steps
    assert len(calls) == math.ceil(case.n_steps / BLOCK_STEPS)
    assert calls[-1] == case.n_steps


@pytest.mark.parametrize("formulation", ["fe", "corunning"])
def test_track_and_vehicle_see_the_same_forces_within_the_tolerance(formulation):
    """The forces handed to the track and those the contact puts on the vehicle (an update
    may be accepted without a further evaluation when its residual bound is below the
    tolerance) agree within twice the solve's tolerance after every block of steps, on a
    track whose wheel loads vary (sleeper passing)."""
    runner = Runner(build_simulation(SHORT.with_formulation(formulation)))
    loop = runner.loop
    loop.start()
    st, lk = loop.state, loop.kernel
    rec = _recording(SHORT.n_steps, st)
    worst = 0.0
    for _ in range(SHORT.n_steps // 100):
        loop._prepare(float(st.clock[1]), float(st.clock[1]) + 0.1)
        assert run_steps(lk, st, rec, loop.track.kernel(loop.n_pairs), 100) == 0
        on_vehicle = st.total[:, [T_RY, T_RZ]][st.active]
        on_track = st.forces.reshape(-1, 2)[st.active]
        worst = max(worst, float(np.abs(on_vehicle - on_track).max()))
    assert worst <= 2.0 * TOLERANCE_N


def test_plain_line_is_one_body_per_wheel():
    record = Runner(build_simulation(SHORT)).run()
    pair_body = np.asarray(record.pair_body).reshape(len(record.Q), 8, 2)
    assert (pair_body[:, :, 0] >= 0).all() and (pair_body[:, :, 1] == -1).all()
    assert {r for rails in record.rails for r in rails} == {"left_rail", "right_rail"}
