"""``turnout.Result``: file round trip, clear errors for files that are not runs, peaks per
wheel and rail body, figures on the caller's axes."""

from __future__ import annotations

import pytest
from matplotlib.figure import Figure
from synthetic_runs import BUMP, SPIKE, STATIC_N, SWITCH, synthetic_run

import turnout
from turnout.errors import InputError
from turnout.report.peaks import PanelPeaks, WheelPeaks


def result(**kwargs) -> turnout.Result:
    ds = synthetic_run(**kwargs)
    ds.attrs.update({"complete": 1, "cpu_s_per_simulated_s": 12.5, "steps": 100})
    return turnout.Result(ds)


def test_save_and_load_round_trip(tmp_path):
    run = result()
    path = run.save(tmp_path / "sub" / "run.nc")
    assert path == tmp_path / "sub" / "run.nc"
    assert [p.name for p in path.parent.iterdir()] == ["run.nc"]  # no temporary left
    again = turnout.Result.load(path)
    assert again.complete and again.cpu_s_per_simulated_s == 12.5
    assert again.formulation == "fe" and again.wheels == run.wheels
    assert (again.dataset["Q_body"].values == run.dataset["Q_body"].values).all()
    assert "git_revision" in again.dataset.attrs  # provenance added on writing
    assert again.peaks("crossing") == run.peaks("crossing")


def test_load_refuses_missing_and_foreign_files(tmp_path):
    with pytest.raises(InputError, match=r"result.*missing\.nc.*an existing netCDF"):
        turnout.Result.load(tmp_path / "missing.nc")
    text = tmp_path / "notes.nc"
    text.write_text("not a netCDF file")
    with pytest.raises(InputError, match=r"result.*notes\.nc.*netCDF file written by turnout"):
        turnout.Result.load(text)
    other = tmp_path / "other.nc"
    synthetic_run().drop_vars(["Q", "Q_body"]).to_netcdf(other, engine="h5netcdf")
    with pytest.raises(InputError, match="not a coupled run"):
        turnout.Result.load(other)
    with pytest.raises(InputError, match="dataset"):
        turnout.Result("a dataset")  # type: ignore[arg-type]


def test_crossing_peaks_per_wheel_and_rail_body():
    peaks = result().peaks("crossing")
    assert isinstance(peaks, PanelPeaks) and peaks.panel == "crossing"
    assert peaks.span_m == pytest.approx((46.4, 49.4))
    right = peaks["axle1_right"]
    assert isinstance(right, WheelPeaks) and right.wheel == "axle1_right"
    assert right.P1_N == pytest.approx(STATIC_N + SPIKE["amplitude_N"], abs=1.5e3)
    assert right.P1_x_m == pytest.approx(SPIKE["x_m"], abs=0.01)
    assert right.P2_N == pytest.approx(STATIC_N + BUMP["amplitude_N"], rel=0.02)
    assert right.P2_x_m == pytest.approx(BUMP["x_m"], abs=0.03)
    # the spike falls where the wheel rides on wing rail and nose, half on each
    assert set(right.bodies) == {"through_wing_rail", "crossing_rail"}
    wing = right.bodies["through_wing_rail"]
    assert wing.P1_N == pytest.approx(0.5 * (STATIC_N + SPIKE["amplitude_N"]), rel=0.02)
    assert wing.P1_x_m == pytest.approx(SPIKE["x_m"], abs=0.05)
    nose = right.bodies["crossing_rail"]
    assert nose.P2_N == pytest.approx(STATIC_N + BUMP["amplitude_N"], rel=0.05)
    # the left wheel: its static load, half on its stock rail and half on the check rail
    left = peaks["axle1_left"]
    assert left.P1_N == pytest.approx(STATIC_N)
    assert set(left.bodies) == {"straight_stock_rail", "through_check_rail"}
    assert left.bodies["through_check_rail"].P1_N == pytest.approx(0.5 * STATIC_N)
    assert peaks.to_dict()["wheels"]["axle1_right"]["bodies"]["crossing_rail"]["P2_N"] > 0


def test_switch_peaks_and_a_run_that_misses_the_panels():
    switch = result().peaks("switch")
    assert switch.span_m == (0.0, 25.0)
    assert switch["axle1_right"].P1_N == pytest.approx(STATIC_N + SWITCH["amplitude_N"], rel=1e-3)
    assert switch["axle1_right"].P1_x_m == pytest.approx(SWITCH["x_m"], abs=0.01)
    plain = result(start_m=27.0, end_m=27.3, per_body=False).peaks("crossing")
    assert all(p.P1_N is None and p.P2_N is None and not p.bodies for p in plain.wheels.values())
    with pytest.raises(InputError, match="panel"):
        result().peaks("nose")


def test_plot_forces_draws_on_the_axes_given():
    figure = Figure()
    axes = figure.subplots(1, 2)
    assert result().plot_forces(ax=axes[0], wheel="axle1_right") is figure
    assert axes[0].get_lines() and not axes[1].get_lines()
    assert "axle1 right" in axes[0].get_ylabel()
    own = result().plot_forces(wheel="axle2_left", variable="Y", xlim=(40.0, 50.0))
    assert isinstance(own, Figure) and own is not figure
    axle = result().plot_axle(2)
    assert len(axle.axes) == 2
    with pytest.raises(InputError, match="axle"):
        result().plot_axle(5)
