"""Rails that do not carry the vehicle (issue 14, item 2): refused before the run where the
curve's cant deficiency is beyond any train's limit, an error at a static start whose wheel
loads do not sum to the weight, and a run whose rails stop carrying it on average ends early,
marked incomplete with the reason (exit 1), never ``complete: true``."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import turnout
from turnout.errors import InputError
from turnout.simulation.case import Case
from turnout.simulation.engine import _arrays
from turnout.simulation.weight import (
    VELOCITY_CHANGE_M_S,
    WeightNotCarriedError,
    WeightWatch,
    check_curving,
    check_start,
)
from turnout.vehicle import TrackGeometry, VehicleModel, load_vehicle, static_equilibrium

REPO = Path(__file__).resolve().parents[2]


def _vehicle(speed_kmh: float, **geometry: float) -> VehicleModel:
    return VehicleModel.from_parameters(
        load_vehicle("manchester"), speed_kmh / 3.6, TrackGeometry(**geometry)
    )


@pytest.mark.parametrize(
    "case",
    [
        Case(geometry={"radius": 760.0}, distance_m=0.05),  # plain line: the case
        Case(geometry={"radius": -760.0}, distance_m=0.05),  # the same, curving left
        Case(model="turnout", model_set={}, route="diverging", start_m=-1.0, distance_m=0.05),
    ],
)
def test_an_uncanted_760_m_curve_at_160_kmh_is_refused_with_the_reason(case: Case) -> None:
    """V²/R = 2.60 m/s² uncompensated, a cant deficiency of 0.397 m: beyond EN 13803's limit
    for tilting trains (0.3 m). Refused before the model is built, naming the speed, the
    lateral acceleration and the speed that fits."""
    from turnout.simulation.run import build_simulation

    with pytest.raises(InputError) as error:
        build_simulation(case)
    assert error.value.parameter == "run.speed_kmh"
    message = str(error.value)
    assert "2.60 m/s²" in message and "0.397 m" in message and "≤ 139 km/h fits" in message


def test_a_curve_within_the_limits_passes() -> None:
    """The shipped steady-curving case (80 km/h, 50 mm cant: 0.15 m of deficiency), and the
    uncanted curve at 120 km/h (1.46 m/s²) are runs; a stretch that ends before the curve
    is not refused for the curve."""
    check_curving(_vehicle(80.0, radius=760.0, cant=0.05, transition_length=20.0), (0, 90), 80)
    check_curving(_vehicle(120.0, radius=760.0), (0.0, 90.0), 120.0)
    check_curving(_vehicle(160.0, radius=760.0, tangent_length=100.0), (0.0, 90.0), 160.0)
    with pytest.raises(InputError) as error:  # a cant excess at walking pace
        check_curving(_vehicle(20.0, radius=300.0, cant=0.6, transition_length=10.0), (0, 90), 20)
    assert error.value.parameter == "track.geometry.cant" and "excess" in str(error.value)


def test_a_start_whose_wheels_do_not_carry_the_weight_says_why() -> None:
    """Where the sum of Q misses the weight by more than 1 %: in a curve beyond the
    conventional limit the message gives the lateral acceleration; on tangent track it
    points at the contact's inputs. A sum within 1 % passes."""
    vehicle = _vehicle(160.0, radius=760.0)
    loads = static_equilibrium(vehicle, 35.0).wheel_loads.reshape(-1)
    check_start(vehicle, 35.0, 1.005 * loads, loads)
    outer_only = np.where(np.arange(8) % 2 == 0, loads, 0.0)
    with pytest.raises(WeightNotCarriedError, match=r"of the vehicle's 436\.4 kN.*2\.60 m/s²"):
        check_start(vehicle, 35.0, outer_only, loads)
    tangent = _vehicle(160.0)
    with pytest.raises(WeightNotCarriedError, match=r"contact\.rail_profile"):
        check_start(tangent, 35.0, 0.5 * loads, static_equilibrium(tangent, 35.0).wheel_loads)


def test_a_wheel_profile_as_the_rail_fails_at_the_start(tmp_path: Path) -> None:
    """A wheel file without its header's type, given as the rail (item 1's header check
    cannot tell): no wheel touches, and the start says so instead of running to the end with
    Q = 0 marked complete."""
    from turnout.simulation.run import Runner, build_simulation

    data = Path(turnout.__file__).parent / "contact" / "data" / "MBench_S1002_v3.prw"
    lines = data.read_text().splitlines(keepends=True)
    rail = tmp_path / "no_type.prr"
    rail.write_text("".join(line for line in lines if not line.strip().startswith("type")))
    runner = Runner(build_simulation(Case(rail_profile=str(rail), distance_m=0.05)))
    with pytest.raises(WeightNotCarriedError, match=r"carries 0\.0 kN.*contact\.rail_profile"):
        runner.start()


def _record(vehicle: VehicleModel, carried: np.ndarray, dt: float = 1e-4):
    """A record of ``carried``'s fraction of the static loads at each row, every ``dt``."""
    n = carried.size
    rec = _arrays(n + 1, 8, vehicle.n_dofs)
    rec.time_s[:n] = dt * np.arange(n)
    rec.x_front_m[:n] = 35.0 + vehicle.speed * rec.time_s[:n]
    loads = static_equilibrium(vehicle, 35.0).wheel_loads.reshape(-1)
    rec.Q[:n] = carried[:, None] * loads
    return rec


def test_a_flying_vehicle_is_found_within_its_first_25_ms() -> None:
    """No support from 0.2 s on: the impulse missing reaches the mass × 0.25 m/s after
    25 ms of flight (g t = 0.25 m/s); a run that carries its weight, with a 30 % oscillation
    at 8 Hz, is never stopped, also when checked block by block."""
    vehicle = _vehicle(160.0)
    watch = WeightWatch(vehicle, (35.0, 80.0))
    t = 1e-4 * np.arange(10_000)
    steady = _record(vehicle, 1.0 + 0.3 * np.sin(2 * np.pi * 8.0 * t))
    for n in range(50, 10_001, 50):
        steady.filled[0] = n
        assert watch.check(steady) == ""
    flying = _record(vehicle, np.where(t < 0.2, 1.0, 0.0))
    watch = WeightWatch(vehicle, (35.0, 80.0))
    found = ""
    for n in range(50, 10_001, 50):
        flying.filled[0] = n
        found = watch.check(flying)
        if found:
            break
    t_found = flying.time_s[n - 1]
    flight = VELOCITY_CHANGE_M_S / vehicle.params.gravity
    assert 0.2 + flight <= t_found <= 0.2 + flight + 0.006, t_found
    assert "stopped carrying the vehicle" in found and "flies or derails" in found


def test_a_run_whose_rails_stop_carrying_it_ends_incomplete_with_the_reason(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The run stops at the block where the watch finds it, is written beside the output
    (NAME.partial.nc) with ``complete`` 0 and the reason, and the command exits 1 with it."""
    from turnout.cli import app

    monkeypatch.setattr(WeightWatch, "check", lambda self, rec: "the rails stopped (test)")
    out = tmp_path / "run.nc"
    args = ["run", str(REPO / "cases" / "plain-line-160.toml"), "--distance-m", "1",
            "--out", str(out)]  # fmt: skip
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 1, result.output
    assert "the rails stopped (test)" in result.stderr and "run.partial.nc" in result.stderr
    partial = turnout.Result.load(tmp_path / "run.partial.nc")
    assert not partial.complete and partial.stopped == "the rails stopped (test)"
    assert int(partial.dataset.attrs["steps"]) == 500  # one block of the 2,250 steps
    assert not out.exists()
